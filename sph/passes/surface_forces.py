"""The pieces of the gather pass `surface_forces` (the surface tension of the scene's model),
expanded by the gather loop of sph/passes/loops.py into each scene's step.
"""

DOC = '''
Surface tension of the scene's model (sph/terms/surface_tension.py), added to acc of fluid particles; needs
colour_pairs and colour_finish first. Not pair-symmetric (curvature fits are per particle): a gather per
particle. csf_lsq_balanced acts on every fluid particle with 2 (2D) or 4 (3D) surface neighbours, the
fewest its curvature fit takes (the whole surface band), in the tangent basis of the smoothed normal of
its surface neighbours, and adds sigma kappa_i g_i, g_i = sum_j m_j (1/rho_i^2 + 1/rho_j^2) grad W_ij
(fluid and wall j): the pressure gradient's operator.
csf_lsq and csf_lsq_balanced sum everything in one branch-free loop over i's neighbours, the least-squares
sums in the global frame (projected on i's tangent basis after it), after a count of i's surface neighbours
that lets the particles with too few for a fit skip it. Against two loops, the smoothed normal first and the
sums in the tangent basis second (14f28e8), both in one process, alternated (droplet_3d at R/dx 10, 1 thread):
3.63 -> 2.37 ms (-35 %); droplet_2d at R/dx 20: 0.15 ms, +10 % (its particles have fewer neighbours and a
branch per surface neighbour costs less there than the terms it skips).
'''

PIECES = {
    "loop": "gather",
    "args": ("pos, rho, irho, mass, fl, nhat, nmag, wsurf, start, lo, cell, ncell, xref, wx, nbs, nbl, nbf, cap, prm, "
             "acc"),
    "doc": DOC,
    "setup": '''
h = prm[I_h]
sigma = prm[I_SIGMA]
cw = SW / H ** DIM
cg = SG / H ** (DIM + 1)
clw = SW / H ** (DIM + 2)
''',
    "i": '''
w_i = wsurf[i]
if fl[i] == 0.0 or (w_i <= 0.0 and ST != CSF_LSQ_BALANCED):
    continue
nh = _near(pos, xref, fl, i, OTHERS, buf, ws, start, lo, cell, ncell, L, H2, wx, nbs, nbl, nbf)
nxi = nhat[0, i]
nyi = nhat[1, i]
nzi = nhat[2, i] if DIM == 3 else 0.0
s = 0.0
if ST == CSF_MORRIS_2000 or ST == COLOUR_FIELD_MUELLER_2003:
    div = 0.0
    shep = 0.0
    lapc = 0.0
    for k in range(nh):
        j = buf[k]
        dx, dy, dz, r2 = _sep(pos, i, j, L)
        r = math.sqrt(r2)
        q = r / H
        mj = mass[j]
        if ST == CSF_MORRIS_2000:
            w_j = wsurf[j]
            if w_j > 0.0:
                Vj = w_j * mj * irho[j]
                dnx = nhat[0, j] - nxi
                dny = nhat[1, j] - nyi
                dnz = nhat[2, j] - nzi if DIM == 3 else 0.0
                div += Vj * _grad(r, q, cg, H) * (dnx * dx + dny * dy + dnz * dz)
                shep += Vj * cw * W_F(q)
        elif fl[j] > 0.0:
            lapc += mj * irho[j] * clw * (W_D2F(q) + (DIM - 1) * W_DF(q) / q)
    if ST == CSF_MORRIS_2000:
        s = csf_morris_2000(div, shep, w_i, sigma, nmag[i], rho[i])
    else:
        # and i's own term, V_i lap W(0) = V_i clw D f''(0) (f'(q)/q -> f''(0) as q -> 0): without it lap(c)
        # is positive in the bulk (sum_j V_j lap W_ij = 0 there, and lap W(0) < 0), and at the surface too
        lapc += mass[i] * irho[i] * clw * DIM * W_D2F(0.0)
        s = colour_field_mueller_2003(lapc, w_i, sigma, rho[i])
else:
    # csf_lsq, csf_lsq_balanced: one loop over the neighbours, the least-squares sums as the global-frame
    # tensors A = sum_j wq_j r_ij r_ij^T and B = sum_j wq_j nhat_j r_ij^T (wq_j = w_j V_j f(q_ij)), projected
    # on the tangent basis of i's normal after it (csf_lsq_tangent_sums); so the balanced force's smoothed
    # normal, which that basis needs, is summed in the same loop
    gbx = 0.0  # csf_lsq_balanced: g_i
    gby = 0.0
    gbz = 0.0
    if ST == CSF_LSQ_BALANCED:
        # no curvature fit below 2 / 4 surface neighbours (csf_lsq_curvature_2d / _3d): counted first, so that
        # the particles inside the drop skip the loop below
        nsn = 0
        for k in range(nh):
            nsn += int(wsurf[buf[k]] > 0.0)
        if nsn < (4 if DIM == 3 else 2):
            continue
        # the normal of i's surface neighbours, sum_j w_j f(q_ij) nhat_j (i included): below the surface row
        # i's own colour gradient is small and its direction is lattice noise
        nxi *= w_i
        nyi *= w_i
        nzi *= w_i
    axx = 0.0
    axy = 0.0
    axz = 0.0
    ayy = 0.0
    ayz = 0.0
    azz = 0.0
    bxx = 0.0
    bxy = 0.0
    bxz = 0.0
    byx = 0.0
    byy = 0.0
    byz = 0.0
    bzx = 0.0
    bzy = 0.0
    bzz = 0.0
    ns = w_i  # surface number density sum, self term f(0) = 1
    nsn = 0   # surface neighbours
    for k in range(nh):
        j = buf[k]
        dx, dy, dz, r2 = _sep(pos, i, j, L)
        r = math.sqrt(r2)
        q = r / H
        mj = mass[j]
        if ST == CSF_LSQ_BALANCED:
            gb = _grad(r, q, cg, H) * mj * (irho[i] * irho[i] + irho[j] * irho[j])
            gbx += gb * dx
            gby += gb * dy
            gbz += gb * dz
        w_j = wsurf[j]
        fq = W_F(q)
        ns += w_j * fq
        nsn += int(w_j > 0.0)  # branch-free: w_j = 0 off the surface, its terms add 0
        njx = nhat[0, j]
        njy = nhat[1, j]
        njz = nhat[2, j] if DIM == 3 else 0.0
        if ST == CSF_LSQ_BALANCED:
            nxi += w_j * fq * njx
            nyi += w_j * fq * njy
            nzi += w_j * fq * njz
        wq = w_j * mj * irho[j] * fq
        ex = wq * dx  # wq r_ij
        ey = wq * dy
        axx += ex * dx
        axy += ex * dy
        ayy += ey * dy
        bxx += njx * ex
        bxy += njx * ey
        byx += njy * ex
        byy += njy * ey
        if DIM == 3:
            ez = wq * dz
            axz += ex * dz
            ayz += ey * dz
            azz += ez * dz
            bxz += njx * ez
            byz += njy * ez
            bzx += njz * ex
            bzy += njz * ey
            bzz += njz * ez
    if ST == CSF_LSQ_BALANCED:
        nn = math.sqrt(nxi * nxi + nyi * nyi + nzi * nzi)
        if nn == 0.0:
            continue
        nxi /= nn
        nyi /= nn
        nzi /= nn
    # the tangent basis of particle i
    t1x = -nyi
    t1y = nxi
    t1z = 0.0
    t2x = 0.0
    t2y = 0.0
    t2z = 0.0
    if DIM == 3:
        if abs(nxi) < 0.9:
            t1x, t1y, t1z = 1.0 - nxi * nxi, -nxi * nyi, -nxi * nzi
        else:
            t1x, t1y, t1z = -nyi * nxi, 1.0 - nyi * nyi, -nyi * nzi
        tn = 1.0 / math.sqrt(t1x * t1x + t1y * t1y + t1z * t1z)
        t1x *= tn
        t1y *= tn
        t1z *= tn
        t2x = nyi * t1z - nzi * t1y
        t2y = nzi * t1x - nxi * t1z
        t2z = nxi * t1y - nyi * t1x
    a11, a12, a22, b11, b12, b21, b22 = csf_lsq_tangent_sums(axx, axy, axz, ayy, ayz, azz, bxx, bxy, bxz, byx, byy,
                                                             byz, bzx, bzy, bzz, t1x, t1y, t1z, t2x, t2y, t2z)
    if DIM == 2:
        kappa = csf_lsq_curvature_2d(a11, b11, nsn)
    else:
        kappa = csf_lsq_curvature_3d(a11, a12, a22, b11, b12, b21, b22, nsn)
    if ST == CSF_LSQ_BALANCED:
        sb = csf_lsq_balanced(kappa, (DIM - 1) / h, sigma, prm[I_SOFF] * prm[I_DX], DIM)
        acc[0, i] += sb * gbx
        acc[1, i] += sb * gby
        if DIM == 3:
            acc[2, i] += sb * gbz
        continue
    s = csf_lsq(kappa, (DIM - 1) / h, w_i, sigma, prm[I_DNORM], H ** (DIM - 1), mass[i], ns)
acc[0, i] += s * nxi
acc[1, i] += s * nyi
if DIM == 3:
    acc[2, i] += s * nzi
''',
}
