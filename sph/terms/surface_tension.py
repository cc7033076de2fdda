"""Surface tension from the colour field (c = 1 in the fluid), on the normals n_i = sum_j V_j grad W_ij
(pass colour_pairs) and their unit vectors nhat (colour_finish); w_i is the surface weight.

- CSF (Morris 2000): kappa_i = -sum_j w_j V_j (nhat_j - nhat_i).grad W_ij / sum_j w_j V_j W_ij,
  a_i = w_i sigma kappa_i |n_i| nhat_i / rho_i (Morris switches with a step; here the ramp surface_weight).
- csf_lsq (the drops' model): kappa from a least-squares fit of the tangential derivative of nhat over the
  surface neighbours, kappa = -tr(grad_t nhat) (exact for a circle/sphere as dx -> 0; the
  Shepard-normalised divergence above overestimates it ~2x over one surface layer), and the force
  sigma kappa A_i on each surface particle, A_i = 1/n_s its share of the surface, n_s = sum_j w_j
  f(q_ij) / (I H^(d-1)) the surface number density (I: sph.kernels.surface_kernel_integral);
  |kappa| <= (d - 1)/h.
- csf_lsq_balanced: the csf_lsq curvature, optionally taken to a surface d = surface_offset dx outside the
  surface particles' centres (kappa/(1 + kappa d/(D-1)): exact for a circle and a sphere; default d = 0),
  and the force in the discretisation of the pressure gradient (the balanced-force idea of Francois et
  al. 2006): a_i = sigma kappa_i sum_j m_j (1/rho_i^2 + 1/rho_j^2) grad W_ij, i.e. the symmetric pressure
  gradient of a uniform -sigma kappa_i, on every fluid particle with surface neighbours (the whole band
  that sees the missing neighbours). With p = sigma kappa the two cancel particle by particle: the
  Laplace jump is the free surface's pressure condition, p - sigma kappa = 0 there.
- Mueller, Charypar & Gross 2003: a_i = -sigma lap(c)_i nhat_i / rho_i, lap(c)_i = sum_j V_j lap W_ij over the
  fluid j, i included (lap W(0) < 0: the sum is ~0 in the bulk and negative at the surface, a pull inwards).
"""
from numba import njit


@njit(inline="always")
def surface_weight(nmag, thr):
    """0 below |n| = thr, 1 above 2 thr, linear between: surface terms switch on smoothly, so a particle
    whose neighbourhood opens does not get a sudden force (a threshold step pumps energy into the drop)."""
    x = nmag / thr - 1.0
    return 0.0 if x <= 0.0 else (1.0 if x >= 1.0 else x)


@njit(inline="always")
def csf_morris_2000(div, shep, w_i, sigma, nmag_i, rho_i):
    """|a_i| along nhat_i: w_i sigma kappa |n_i| / rho_i, kappa = -div/shep (0 without surface neighbours)."""
    s = 0.0
    if shep > 0.0:
        kappa = -div / shep
        s = w_i * sigma * kappa * nmag_i / rho_i
    return s


@njit(inline="always")
def csf_lsq_curvature_2d(a11, b11, nsn):
    """kappa = -b11/a11 of the 1D least-squares fit d nhat.t / ds (two surface neighbours at least)."""
    kappa = 0.0
    if nsn >= 2 and a11 > 0.0:
        kappa = -b11 / a11
    return kappa


@njit(inline="always")
def csf_lsq_curvature_3d(a11, a12, a22, b11, b12, b21, b22, nsn):
    """kappa = -tr(B A^-1) of the 2D least-squares fit of the tangential derivative of nhat (four surface
    neighbours at least, A not near singular)."""
    kappa = 0.0
    det = a11 * a22 - a12 * a12
    if nsn >= 4 and det > 1e-6 * (a11 + a22) ** 2:
        kappa = -(b11 * a22 - b12 * a12 - b21 * a12 + b22 * a11) / det
    return kappa


@njit(inline="always")
def _mat_vec3(mxx, mxy, mxz, myx, myy, myz, mzx, mzy, mzz, vx, vy, vz):
    """M v for the 3 x 3 matrix M (rows mx*, my*, mz*), as a tuple."""
    return (mxx * vx + mxy * vy + mxz * vz, myx * vx + myy * vy + myz * vz, mzx * vx + mzy * vy + mzz * vz)


@njit(inline="always")
def _dot3(u, v):
    return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]


@njit(inline="always")
def csf_lsq_tangent_sums(axx, axy, axz, ayy, ayz, azz, bxx, bxy, bxz, byx, byy, byz, bzx, bzy, bzz,
                         t1x, t1y, t1z, t2x, t2y, t2z):
    """The sums of the least-squares fit in the tangent basis (t1, t2) of nhat_i, from their global-frame
    tensors A = sum_j wq_j r_ij r_ij^T (symmetric) and B = sum_j wq_j nhat_j r_ij^T: a_kl = t_k.A.t_l =
    sum_j wq_j (r_ji.t_k)(r_ji.t_l) and b_kl = -t_k.B.t_l = sum_j wq_j ((nhat_j - nhat_i).t_k)(r_ji.t_l)
    (nhat_i.t_k = 0). Returns (a11, a12, a22, b11, b12, b21, b22); in 2D t2 = 0 and only a11, b11 count."""
    t1 = (t1x, t1y, t1z)
    t2 = (t2x, t2y, t2z)
    a1 = _mat_vec3(axx, axy, axz, axy, ayy, ayz, axz, ayz, azz, t1x, t1y, t1z)  # A t1
    a2 = _mat_vec3(axx, axy, axz, axy, ayy, ayz, axz, ayz, azz, t2x, t2y, t2z)  # A t2
    b1 = _mat_vec3(bxx, byx, bzx, bxy, byy, bzy, bxz, byz, bzz, t1x, t1y, t1z)  # B^T t1
    b2 = _mat_vec3(bxx, byx, bzx, bxy, byy, bzy, bxz, byz, bzz, t2x, t2y, t2z)  # B^T t2
    return _dot3(t1, a1), _dot3(t1, a2), _dot3(t2, a2), -_dot3(b1, t1), -_dot3(b1, t2), -_dot3(b2, t1), -_dot3(b2, t2)


@njit(inline="always")
def csf_lsq(kappa, kmax, w_i, sigma, dnorm, hd1, m_i, ns):
    """|a_i| along nhat_i: w_i sigma kappa A_i / m_i, A_i = I H^(d-1) / ns (dnorm = I, hd1 = H^(d-1)), with
    |kappa| <= kmax = (d - 1)/h: a surface resolved by particles cannot bend on a radius below h (a lone
    or torn-off particle's fit is noise)."""
    kappa = min(max(kappa, -kmax), kmax)
    return w_i * sigma * kappa * dnorm * hd1 / (m_i * ns)


@njit(inline="always")
def csf_lsq_balanced(kappa, kmax, sigma, d, dim):
    """The factor sigma kappa of a_i = sigma kappa g_i: kappa capped at kmax = (D - 1)/h, then taken from
    the surface particles' centres to the surface a distance d outside, kappa/(1 + kappa d/(D - 1))."""
    kappa = min(max(kappa, -kmax), kmax)
    return sigma * kappa / (1.0 + kappa * d / (dim - 1))


@njit(inline="always")
def colour_field_mueller_2003(lapc, w_i, sigma, rho_i):
    """|a_i| along nhat_i: -w_i sigma lap(c)_i / rho_i."""
    return -w_i * sigma * lapc / rho_i

