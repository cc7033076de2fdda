"""The SPH right-hand side, written once for every configuration and specialised by `sph.scheme`.

`sph.scheme` copies this file into a cache directory with the CONFIG block replaced by constants for
one scene (dimension, periodic axes, the terms present, the kernel). Numba treats module globals as
compile-time constants, so `if VISC == MORRIS:` and `for k in range(DIM)` are resolved when compiling:
the step contains only the scene's terms, and the generated file is a real module, so `cache=True`
keeps it compiled across processes (closures are not cacheable, numba#6264).

Equations (r_ij = r_i - r_j, grad W_ij = F_ij r_ij with F_ij = W'(r)/r, V_j = m_j/rho_j):
- continuity  drho_i/dt = sum_j m_j (v_i - v_j).grad W_ij                               (Monaghan 1992)
- delta-SPH   + delta h c0 sum_j 2 (rho_i - rho_j + rho^H_ji) F_ij V_j, fluid pairs     (Molteni & Colagrossi
  2009; rho^H_ji = rho0((1 + rho0 g.(r_j - r_i)/B)^(1/gamma) - 1) in Fourtakas et al. 2019, 0 in Molteni)
  antuono     Antuono et al. 2010 / Marrone et al. 2011: psi_ij = 2 (rho_j - rho_i) r_ji/r^2 - (<grad rho>_i +
  _2010       <grad rho>_j) (renormalised gradients, density_gradient), i.e. the Molteni term plus
              -delta h c0 sum_j V_j F_ij (g_i + g_j).r_ij: zero for a linear density field, so it holds a tank at rest
- pressure    a_i = -sum_j m_j (p_i/rho_i^2 + p_j/rho_j^2) grad W_ij
- viscosity   Mueller et al. 2003: a_i = nu sum_j V_j (v_j - v_i) lap W_ij
              Morris et al. 1997:  a_i = nu sum_j m_j (rho_i + rho_j)/(rho_i rho_j) r_ij.grad W_ij/(r^2 + 0.01 h^2) v_ij
- artificial  Monaghan 1992: Pi_ij = -alpha c0 mu_ij / rho_ij, mu_ij = h v_ij.r_ij/(r^2 + 0.01 h^2) if v_ij.r_ij < 0
- surface     n_i = sum_j V_j grad W_ij (colour gradient, c = 1 in the fluid);
  tension     CSF (Morris 2000): kappa_i = -sum_j w_j V_j (nhat_j - nhat_i).grad W_ij / sum_j w_j V_j W_ij,
              a_i = w_i sigma kappa_i n_i / rho_i, with w a ramp from 0 at |n| h = threshold to 1 at twice it
              (Morris uses a step; see _surface_weight).
              csf_lsq (the drops' model): kappa from a least-squares fit of the tangential derivative of
              nhat over the surface neighbours, kappa = -tr(grad_t nhat) (exact for a circle/sphere as
              dx -> 0; the Shepard-normalised divergence above overestimates it ~2x over one surface layer),
              and the force sigma kappa A_i on each surface particle, A_i = 1/n_s its share of the surface,
              n_s = sum_j w_j f(q_ij) / (I H^(d-1)) the surface number density (I: sph.scheme.
              surface_kernel_integral); |kappa| <= (d - 1)/h.
              Mueller et al. 2003: a_i = -sigma lap(c)_i n_i/|n_i| / rho_i, lap(c)_i = sum_j V_j lap W_ij.
- shifting    Sun et al. 2017 (see colour_finish), applied to positions after each step.
- walls       Adami, Hu & Adams 2012: p_w = (sum_f p_f W_wf + g.sum_f rho_f r_wf W_wf)/sum_f W_wf,
              clipped below at p_b, rho_w from the inverse EOS, ghost velocity 2 v_w - vtilde (no slip) or vtilde (free slip).
"""
import math

import numpy as np
from numba import njit, prange

from sph.eos import ideal_gas, ideal_gas_inverse, tait, tait_inverse
from sph.neighbours import min_image, wrap_cell

# ==== CONFIG (replaced by sph.scheme) ====
DIM = 2
PX, PY, PZ = False, False, False
EOS = 0                   # 0 tait, 1 ideal gas
DENSITY_SUM = False
DIFFUSION = 0             # 0 none, 1 molteni_2009, 2 fourtakas_2019, 3 antuono_2010
VISC = 2                  # 0 none, 1 mueller_2003, 2 morris_1997
ART_VISC = False
GRAVITY = True
BODY = False
ST = 0                    # 0 none, 1 csf_morris_2000, 2 colour_field_mueller_2003, 3 csf_lsq
NO_SLIP = True
SHIFT = False
from sph.kernels import wendland_c2_f as W_F, wendland_c2_df as W_DF, wendland_c2_d2f as W_D2F
from sph.kernels import wendland_c2_df as G_DF
from sph.kernels import wendland_c2_df as L_DF, wendland_c2_d2f as L_D2F
SW, SG, SL = 2.228169203286535, 2.228169203286535, 2.228169203286535
# ==== END CONFIG ====

MUELLER, MORRIS = 1, 2
CSF, CMUELLER, CSF_LSQ = 1, 2, 3
NROW = 9 if DIM == 3 else 3   # neighbour rows of cells (y, z offsets)
NSX = 3 if PX else 1           # runs of cells per row: 1 (cx-1..cx+1 adjacent) unless x wraps
NCHUNK = 256                   # pair loops run prange over this many blocks of particles (one scratch buffer each)
ALL, OTHERS, FLUID_J = 0, 1, 2  # which j a neighbour search keeps (besides |r_ij| < H)
# Wendland C2 gradient: f'(q)/r = -20 (1 - q)^3 / H, no division by r (other kernels: G_DF(q) / r)
from sph.kernels import wendland_c2_df as _wendland_c2_df  # noqa: E402
GRAD_WENDLAND = G_DF is _wendland_c2_df
# Floating-point licence of the pair loops: reassociation (vectorised sums over neighbours), contraction
# (FMA), reciprocals, signed zeros. Not nnan/ninf/afn: NaN and inf still propagate to the guard rails.
# The sums differ from strict left-to-right order by ~1e-16 relative per term
# (tests/test_performance_invariants.py: within 1e-12 of the pre-optimisation results).
PAIR_MATH = {"reassoc", "contract", "arcp", "nsz"}
# indices into the parameter vector `prm` (see sph.scheme.PARAMS)
I_H, I_h, I_RHO0, I_C0, I_GAMMA, I_PB, I_NU, I_ALPHA, I_DELTA, I_SIGMA, I_THR = range(11)
I_G, I_F, I_L = 11, 14, 17
I_DX, I_SHIFT, I_SHIFT_FS, I_DNORM = 20, 21, 22, 23



@njit(inline="always")
def _pressure(rho, prm):
    if EOS == 0:
        return tait(rho, prm[I_RHO0], prm[I_C0], prm[I_GAMMA], prm[I_PB])
    return ideal_gas(rho, prm[I_RHO0], prm[I_C0], prm[I_GAMMA], prm[I_PB])


@njit(inline="always")
def _density(p, prm):
    if EOS == 0:
        return tait_inverse(p, prm[I_RHO0], prm[I_C0], prm[I_GAMMA], prm[I_PB])
    return ideal_gas_inverse(p, prm[I_RHO0], prm[I_C0], prm[I_GAMMA], prm[I_PB])


@njit(inline="always")
def _pow1m_odd(x, b0, b2, b4):
    """Odd part of (1 + x)^a - 1 for |x| < SERIES_X by the binomial series to x^6 (b_k: _series_coefficients),
    0 beyond. With _pow1m_even: (1 + x)^a - 1 = even + odd and (1 - x)^a - 1 = even - odd, so both signs of a
    pair cost one evaluation (truncation < 1e-19 relative; more accurate than pow(1 + x, a) - 1, which loses
    ~1e-16 absolute). Pairs beyond the series get pow in a second pass of the pair loop (a pow call in the
    loop would keep it from vectorising). Hydrostatic corrections over one support have x = rho0 g r / B ~ 1e-4.
    (Two scalar functions, not one returning a pair: see pair_rates on aliases.)"""
    if abs(x) < SERIES_X:
        y = x * x
        return x * (b0 + y * (b2 + y * b4))
    return 0.0


@njit(inline="always")
def _pow1m_even(x, b1, b3, b5):
    """Even part of (1 + x)^a - 1 for |x| < SERIES_X, 0 beyond (see _pow1m_odd)."""
    if abs(x) < SERIES_X:
        y = x * x
        return y * (b1 + y * (b3 + y * b5))
    return 0.0


@njit(inline="always")
def _series_coefficients(a):
    """b_k of (1 + x)^a - 1 = sum_k b_k x^k, k = 1..6: b_1 = a, b_k = b_(k-1) (a - k + 1) / k."""
    b = np.empty(6)
    b[0] = a
    for k in range(1, 6):
        b[k] = b[k - 1] * (a - k) / (k + 1)
    return b


SERIES_X = 1e-3


@njit(inline="always")
def _surface_weight(nmag, thr):
    """0 below |n| = thr, 1 above 2 thr, linear between: surface terms switch on smoothly, so a particle
    whose neighbourhood opens does not get a sudden force (a threshold step pumps energy into the drop)."""
    x = nmag / thr - 1.0
    return 0.0 if x <= 0.0 else (1.0 if x >= 1.0 else x)


@njit(inline="always")
def _home(pos, i, lo, cell, ncell):
    """Cell coordinates of particle i (clamped to the grid, as in sph.neighbours.cell_ids)."""
    cx = min(max(int((pos[0, i] - lo[0]) / cell[0]), 0), ncell[0] - 1)
    cy = min(max(int((pos[1, i] - lo[1]) / cell[1]), 0), ncell[1] - 1)
    cz = 0
    if DIM == 3:
        cz = min(max(int((pos[2, i] - lo[2]) / cell[2]), 0), ncell[2] - 1)
    return cx, cy, cz


@njit(inline="always")
def _run(row, sx, cx, cy, cz, ncell):
    """Cells [k0, k1) of the sx-th run of neighbour row `row` (y offset row % 3 - 1, z offset row // 3 - 1)
    of the cell (cx, cy, cz). Cells are numbered x fastest, so cx-1..cx+1 of a row are adjacent and one
    run, unless the row wraps periodically in x: then 3 runs of one cell (ox = -1, 0, 1). The runs visit
    the cells in the order of the 3^d loop ox, oy, oz (x fastest), so sums keep their order."""
    y = wrap_cell(cy + row % 3 - 1, ncell[1], PY)
    z = 0
    if DIM == 3:
        z = wrap_cell(cz + row // 3 - 1, ncell[2], PZ)
    if y < 0 or z < 0:
        return 0, 0
    nx = ncell[0]
    base = nx * (y + ncell[1] * z)
    if not PX or (cx >= 1 and cx <= nx - 2):
        if sx > 0:
            return 0, 0
        return base + max(cx - 1, 0), base + min(cx + 1, nx - 1) + 1
    x = wrap_cell(cx + sx - 1, nx, PX)
    return base + x, base + x + 1


@njit(inline="always")
def _hits(pos, fl, i, which, buf, start, lo, cell, ncell, L, H2):
    """Neighbours j of particle i with |r_ij| < H into buf, in cell order; returns their number.
    which: ALL (j = i too), OTHERS (j != i) or FLUID_J (fluid j). Branch-free: every candidate is
    stored, and the count advances only for a neighbour (a data-dependent branch per candidate costs
    more than the store; about a third of the candidates of the 3^d cells are neighbours)."""
    cx, cy, cz = _home(pos, i, lo, cell, ncell)
    xi = pos[0, i]
    yi = pos[1, i]
    zi = pos[2, i] if DIM == 3 else 0.0
    nh = 0
    for row in range(NROW):
        for sx in range(NSX):
            k0, k1 = _run(row, sx, cx, cy, cz, ncell)
            for j in range(start[k0], start[k1]):
                dx = min_image(xi - pos[0, j], L[0], PX)
                dy = min_image(yi - pos[1, j], L[1], PY)
                dz = 0.0
                if DIM == 3:
                    dz = min_image(zi - pos[2, j], L[2], PZ)
                r2 = dx * dx + dy * dy + dz * dz
                buf[nh] = j
                if which == ALL:
                    nh += r2 < H2
                elif which == OTHERS:
                    nh += (r2 < H2) & (j != i)
                else:
                    nh += (r2 < H2) & (fl[j] > 0.0)
    return nh


@njit(inline="always")
def _sep(pos, i, j, L):
    """r_i - r_j by components (minimum image on periodic axes) and |r_ij|^2."""
    dx = min_image(pos[0, i] - pos[0, j], L[0], PX)
    dy = min_image(pos[1, i] - pos[1, j], L[1], PY)
    dz = 0.0
    if DIM == 3:
        dz = min_image(pos[2, i] - pos[2, j], L[2], PZ)
    return dx, dy, dz, dx * dx + dy * dy + dz * dz


@njit(inline="always")
def _grad(r, q, cg, H):
    """F = W'(r)/r = cg f'(q) / r."""
    if GRAD_WENDLAND:
        t = 1.0 - q
        return (-20.0 * cg / H) * (t * t * t)
    return cg * G_DF(q) / r


@njit(inline="always")
def _block(t, n):
    """Particles [i0, i1) of block t of NCHUNK."""
    nc = min(NCHUNK, n)
    return t * n // nc, (t + 1) * n // nc


@njit(cache=True, parallel=True)
def equation_of_state(rho, fl, p, prr, irho, prm):
    """p = EOS(rho) for fluid particles, with p / rho^2 and 1 / rho for the pair loops."""
    for i in prange(rho.shape[0]):
        if fl[i] > 0.0:
            r = rho[i]
            pi = _pressure(r, prm)
            p[i] = pi
            prr[i] = pi / (r * r)
            irho[i] = 1.0 / r


@njit(cache=True, parallel=True, fastmath=PAIR_MATH)
def density_summation(pos, mass, fl, rho, p, prr, irho, start, lo, cell, ncell, cap, prm):
    """rho_i = sum_j m_j W_ij over fluid and wall particles, for fluid i; then its EOS (as equation_of_state)."""
    H = prm[I_H]
    H2 = H * H
    L = prm[I_L:I_L + 3]
    cw = SW / H ** DIM
    n = rho.shape[0]
    for t in prange(min(NCHUNK, n)):
        buf = np.empty(cap, dtype=np.int64)
        i0, i1 = _block(t, n)
        for i in range(i0, i1):
            if fl[i] == 0.0:
                continue
            nh = _hits(pos, fl, i, ALL, buf, start, lo, cell, ncell, L, H2)
            s = 0.0
            for k in range(nh):
                j = buf[k]
                dx, dy, dz, r2 = _sep(pos, i, j, L)
                s += mass[j] * W_F(math.sqrt(r2) / H)
            r = cw * s
            rho[i] = r
            pi = _pressure(r, prm)
            p[i] = pi
            prr[i] = pi / (r * r)
            irho[i] = 1.0 / r


@njit(cache=True, parallel=True)
def wall_extrapolation(pos, vel, rho, p, prr, irho, fl, start, fstart, lo, cell, ncell, prm):
    """Adami et al. 2012 wall pressure, density and ghost velocity, for wall particles (with p / rho^2
    and 1 / rho). A wall particle with no fluid particle in its 3^d cells (fstart: fluid prefix count
    per cell) takes the no-neighbour values directly."""
    H = prm[I_H]
    H2 = H * H
    L = prm[I_L:I_L + 3]
    gx, gy, gz = prm[I_G], prm[I_G + 1], prm[I_G + 2]
    n = rho.shape[0]
    for w in prange(n):
        if fl[w] > 0.0:
            continue
        cx, cy, cz = _home(pos, w, lo, cell, ncell)
        nfl = 0
        for row in range(NROW):
            for sx in range(NSX):
                k0, k1 = _run(row, sx, cx, cy, cz, ncell)
                nfl += fstart[k1] - fstart[k0]
        sw = 0.0
        spw = 0.0
        srx = 0.0
        sry = 0.0
        srz = 0.0
        svx = 0.0
        svy = 0.0
        svz = 0.0
        if nfl > 0:
            for row in range(NROW):
                for sx in range(NSX):
                    k0, k1 = _run(row, sx, cx, cy, cz, ncell)
                    for j in range(start[k0], start[k1]):
                        if fl[j] == 0.0:
                            continue
                        dx, dy, dz, r2 = _sep(pos, w, j, L)
                        if r2 >= H2:
                            continue
                        wq = W_F(math.sqrt(r2) / H)
                        sw += wq
                        spw += p[j] * wq
                        rw = rho[j] * wq
                        srx += rw * dx
                        sry += rw * dy
                        svx += vel[0, j] * wq
                        svy += vel[1, j] * wq
                        if DIM == 3:
                            srz += rw * dz
                            svz += vel[2, j] * wq
        if sw > 0.0:
            pw = spw
            if GRAVITY:
                pw += gx * srx + gy * sry + gz * srz
            pw /= sw
            if pw < prm[I_PB]:
                pw = prm[I_PB]  # no suction from a wall: a free surface beside it would stick and climb
            p[w] = pw
            rw = _density(pw, prm)
            rho[w] = rw
            sgn = -1.0 if NO_SLIP else 1.0
            vel[0, w] = sgn * svx / sw
            vel[1, w] = sgn * svy / sw
            if DIM == 3:
                vel[2, w] = sgn * svz / sw
        else:
            pw = prm[I_PB]
            rw = prm[I_RHO0]
            p[w] = pw
            rho[w] = rw
            for k in range(DIM):
                vel[k, w] = 0.0
        prr[w] = pw / (rw * rw)
        irho[w] = 1.0 / rw


@njit(cache=True, parallel=True)
def init_rates(fl, prm, acc, drho):
    """acc = gravity + body force for fluid particles, 0 for walls; drho = 0: the pair pass adds to these."""
    gx, gy, gz = prm[I_G], prm[I_G + 1], prm[I_G + 2]
    fx, fy, fz = prm[I_F], prm[I_F + 1], prm[I_F + 2]
    for i in prange(fl.shape[0]):
        ax = 0.0
        ay = 0.0
        az = 0.0
        if fl[i] > 0.0:
            if GRAVITY:
                ax += gx
                ay += gy
                az += gz
            if BODY:
                ax += fx
                ay += fy
                az += fz
        acc[0, i] = ax
        acc[1, i] = ay
        if DIM == 3:
            acc[2, i] = az
        drho[i] = 0.0


NFROW = 5 if DIM == 3 else 2  # rows of cells of the half stencil (see _frun)
VW = 4  # the vector width LLVM chooses for pair_rates' inner loop (4 doubles, AVX2/AVX-512 at 256 bit)


JR = 2 * NFROW  # scratch row of a strip (pair_rates): [window lo of each row, window hi of each row, j0, j1]
NSCR = JR + 2


@njit(inline="always")
def _frun(row, sx, i, c, cx, cy, cz, start, ncell, ws, s):
    """Particles [j0, j1) of the sx-th run of row `row` of the half stencil of particle i in cell c, into
    ws[s, JR], ws[s, JR + 1] (ws: the scratch rows of pair_rates, s: the strip).

    The half stencil holds each unordered pair of neighbouring cells once: row 0 is the own cell after i
    and the cell x+1; the other rows are the cells x-1..x+1 of the rows (y+1, z) and, in 3D, (y-1..y+1,
    z+1). Those cells are adjacent in memory (cells are numbered x fastest), so a run is one contiguous
    range of particles, unless x wraps periodically: then runs of one cell."""
    nx = ncell[0]
    j0 = 0
    j1 = 0
    if row == 0:
        if sx == 0:
            j0 = i + 1
            j1 = start[c + 2] if cx + 1 < nx else start[c + 1]
        elif PX and sx == 1 and cx + 1 == nx:
            j0 = start[c - cx]
            j1 = start[c - cx + 1]
    else:
        oy = 1
        oz = 0
        if DIM == 3 and row > 1:
            oy = row - 3
            oz = 1
        y = wrap_cell(cy + oy, ncell[1], PY)
        z = 0
        if DIM == 3:
            z = wrap_cell(cz + oz, ncell[2], PZ)
        if y >= 0 and z >= 0:
            base = nx * (y + ncell[1] * z)
            if not PX or (cx >= 1 and cx <= nx - 2):
                if sx == 0:
                    j0 = start[base + max(cx - 1, 0)]
                    j1 = start[base + min(cx + 1, nx - 1) + 1]
            else:
                x = wrap_cell(cx + sx - 1, nx, PX)
                j0 = start[base + x]
                j1 = start[base + x + 1]
    ws[s, JR] = j0
    ws[s, JR + 1] = j1


@njit(inline="always")
def _window(row, xi, wx, px, ws, s):
    """The candidates of run [j0, j1) = ws[s, JR], ws[s, JR + 1] of half-stencil row `row` that the pair pass
    evaluates, x not periodic; written back to ws[s, JR], ws[s, JR + 1].

    Rows were sorted by x at the last sort (sph.neighbours.sort_cells_by_x): keep the window
    |x_j - x_i| < wx, wx = H + 2 (max displacement since), which holds every neighbour; i moves right
    within its cell, so the ends move right too (ws[s, row], ws[s, NFROW + row]: this cell's ends per row, start
    at 0). Then pad to a multiple of the vector width VW with candidates of the run outside the window:
    they are beyond the support (F = 0, exact zeros) and the vector loop needs no scalar remainder (not
    below i + 1 in row 0, which would count a pair twice)."""
    j0 = ws[s, JR]
    j1 = ws[s, JR + 1]
    lo = j0
    if row > 0:
        lo = max(ws[s, row], j0)
        while lo < j1 and px[lo] <= xi - wx:
            lo += 1
        ws[s, row] = lo
    hi = max(ws[s, NFROW + row], lo)
    while hi < j1 and px[hi] < xi + wx:
        hi += 1
    ws[s, NFROW + row] = hi
    pad = (lo - hi) & (VW - 1)
    up = min(pad, j1 - hi)
    down = min(pad - up, lo - j0) if row > 0 else 0
    ws[s, JR] = lo - down
    ws[s, JR + 1] = hi + up


@njit(inline="always")
def _pair_run(row, rx, i, c, cx, cy, cz, start, ncell, xi, wx, px, ws, s):
    """The candidates [ws[s, JR], ws[s, JR + 1]) of run rx of half-stencil row `row` for particle i: _frun,
    then (x not periodic) its x window, _window. The pair passes' inner loops run over them."""
    _frun(row, rx, i, c, cx, cy, cz, start, ncell, ws, s)
    if not PX:
        _window(row, xi, wx, px, ws, s)


@njit(inline="always")
def _grad_masked(r, q, cg, H):
    """F = W'(r)/r, and 0 for r >= H without a branch (Wendland: t = max(1 - q, 0))."""
    if GRAD_WENDLAND:
        t = max(1.0 - q, 0.0)
        return (-20.0 * cg / H) * (t * t * t)
    return cg * G_DF(q) / r


@njit(cache=True, parallel=True, fastmath=PAIR_MATH)
def pair_rates(pos, vel, rho, prr, irho, mass, fl, start, ncell, strips, prm, wx, grho, acc, drho):
    """Pressure, viscosity, artificial viscosity, continuity and density diffusion: each pair once.

    Pair-symmetric: the pair (i, j) is evaluated once, from the half stencil of i (see _frun), and its
    terms are added to i and, with the mass m_i in place of m_j and the sign of r_ij reversed, to j
    (the equations in the module docstring are symmetric or antisymmetric in i, j; the δ-SPH term
    takes its hydrostatic correction for each side). Fluid particles get the sum; walls get nothing
    (their acc and drho stay 0). The candidates of a run are contiguous in memory and every term
    carries the factor F_ij, which is 0 beyond the support, so the inner loop has no branch and
    vectorises, including the updates of j.

    The cells may be a few steps old (sph.integrate.SKIN): cells of (1 + SKIN) H hold every pair
    while no particle has moved SKIN H / 2, and the x windows are widened to wx = H + 2 (max
    displacement since the sort), as a row's order by x may be that much out of date.

    Races: pairs write to the cells of i's row (y in 2D, z in 3D) and the next one. `strips` (cell
    boundaries of whole rows, sph.neighbours.strips) are processed even ones in parallel, then odd ones:
    two strips of one phase never write to the same particle. The strips depend on the particles only,
    so the sums are the same for any number of threads. acc, drho come in from init_rates.

    Aliases: Numba marks the array arguments of a prange body `noalias` for LLVM only if the body makes
    no alias of its own (numba/parfors/parfor_lowering.py: has_aliases), and without it LLVM guards the
    vector loop with run-time overlap checks of every stored array against every loaded one, at each run
    (measured: 10.0 ms of this pass on 1 thread with them, 6.2 ms without). So in the body: no inlined
    helper returns a tuple and no view of an array is taken (either counts as an alias): _frun and _window
    write into scratch[s, :], an array made outside the body and indexed with the strip, and the series
    come as two scalar functions (NUMBA_DEBUG_ARRAY_OPT=1 prints "No aliases found" for each pass).

    Cost (sph.bench, 100k fluid particles in 2D, h = 1.3 dx: 10 pairs per particle, 22.3 candidates in 1.96
    runs): ~50 vector instructions per 4 candidates at ~2 per cycle, 2.6 ns per candidate on one thread,
    plus ~1.5 ms of window and loop set-up per 100k particles. What limits it: 45 % of the candidates are
    neighbours (the x windows are 2H wide over rows of (1 + SKIN) H), and sqrt and the viscosity's
    division are not (measured: removing either changes nothing)."""
    H = prm[I_H]
    h = prm[I_h]
    iH = 1.0 / H
    L = prm[I_L:I_L + 3]
    eta2 = 0.01 * h * h
    c0 = prm[I_C0]
    nu = prm[I_NU]
    alpha = prm[I_ALPHA]
    ddiff = 2.0 * prm[I_DELTA] * h * c0
    cg = SG / H ** (DIM + 1)
    cl = SL / H ** (DIM + 2)
    rho0 = prm[I_RHO0]
    B = rho0 * c0 * c0 / prm[I_GAMMA]
    inv_B = 1.0 / B
    inv_c02 = 1.0 / (c0 * c0)
    a = 1.0 / prm[I_GAMMA]
    bs = _series_coefficients(a)
    b0, b1, b2, b3, b4, b5 = bs[0], bs[1], bs[2], bs[3], bs[4], bs[5]
    gx, gy, gz = prm[I_G], prm[I_G + 1], prm[I_G + 2]
    nx = ncell[0]
    ny = ncell[1]
    ns = strips.shape[0] - 1
    ax_ = acc[0]
    ay_ = acc[1]
    az_ = acc[DIM - 1]
    px = pos[0]
    py = pos[1]
    pz = pos[DIM - 1]
    vx = vel[0]
    vy = vel[1]
    vz = vel[DIM - 1]
    gxr = grho[0]  # renormalised density gradients (antuono_2010)
    gyr = grho[1]
    gzr = grho[DIM - 1]
    scratch = np.zeros((ns, NSCR), dtype=np.int64)  # per strip: x windows and the current run (_frun, _window)
    for phase in range(2):
        for s2 in prange((ns - phase + 1) // 2):
            s = 2 * s2 + phase
            for c in range(strips[s], strips[s + 1]):
                if start[c + 1] == start[c]:
                    continue
                cx = c % nx
                cy = (c // nx) % ny
                cz = c // (nx * ny) if DIM == 3 else 0
                for k in range(2 * NFROW):
                    scratch[s, k] = 0
                for i in range(start[c], start[c + 1]):
                    xi = px[i]
                    yi = py[i]
                    zi = pz[i] if DIM == 3 else 0.0
                    fi = fl[i]
                    ui = vx[i]
                    vi = vy[i]
                    wi = vz[i] if DIM == 3 else 0.0
                    uci = fi * ui  # velocity of i in the continuity equation (walls: 0)
                    vci = fi * vi
                    wci = fi * wi
                    rhoi = rho[i]
                    irhoi = irho[i]
                    pri = prr[i]
                    mi = mass[i]
                    gix = gxr[i]
                    giy = gyr[i]
                    giz = gzr[i] if DIM == 3 else 0.0
                    ax = 0.0
                    ay = 0.0
                    az = 0.0
                    dr = 0.0
                    nbig = 0
                    for row in range(NFROW):
                        for sx in range(NSX):
                            _pair_run(row, sx, i, c, cx, cy, cz, start, ncell, xi, wx, px, scratch, s)
                            j0 = scratch[s, JR]
                            j1 = scratch[s, JR + 1]
                            for jj in range(j1 - j0):
                                # an unsigned index: no negative-index wrap, so the loads and the updates
                                # of j are contiguous and the loop vectorises
                                j = np.uint64(j0) + np.uint64(jj)
                                dx = min_image(xi - px[j], L[0], PX)
                                dy = min_image(yi - py[j], L[1], PY)
                                dz = 0.0
                                if DIM == 3:
                                    dz = min_image(zi - pz[j], L[2], PZ)
                                r2 = dx * dx + dy * dy + dz * dz
                                r = math.sqrt(r2)
                                q = r * iH
                                F = _grad_masked(r, q, cg, H)
                                mj = mass[j]
                                fj = fl[j]
                                uj = vx[j]
                                vj = vy[j]
                                wj = vz[j] if DIM == 3 else 0.0
                                # pressure: a_i = -m_j F (p_i/rho_i^2 + p_j/rho_j^2) r_ij, a_j = -(m_i/m_j) of it
                                fp = -F * (pri + prr[j])
                                gxp = fp * dx
                                gyp = fp * dy
                                gzp = fp * dz
                                vr = (uci - fj * uj) * dx + (vci - fj * vj) * dy + (wci - fj * wj) * dz
                                if ART_VISC or VISC == MORRIS:
                                    ie = 1.0 / (r2 + eta2)
                                if ART_VISC:
                                    mu = h * min(vr, 0.0) * ie
                                    fa = F * alpha * c0 * mu * 2.0 / (rhoi + rho[j])
                                    gxp += fa * dx
                                    gyp += fa * dy
                                    gzp += fa * dz
                                # viscosity. Morris: a_i = m_j cv (v_i - v_j), a_j = -m_i cv (v_i - v_j);
                                # Mueller: a_i = nu lap W_ij V_j (v_j - v_i), a_j = nu lap W_ij V_i (v_i - v_j)
                                if VISC == MUELLER:
                                    lapn = nu * cl * (L_D2F(q) + (DIM - 1) * L_DF(q) / q)
                                    li = lapn * mj * irho[j]
                                    lj = lapn * mi * irhoi
                                    ax += mj * gxp + li * (uj - ui)
                                    ay += mj * gyp + li * (vj - vi)
                                    az += mj * gzp + li * (wj - wi)
                                    gxj = mi * gxp + lj * (uj - ui)
                                    gyj = mi * gyp + lj * (vj - vi)
                                    gzj = mi * gzp + lj * (wj - wi)
                                else:
                                    cv = 0.0
                                    if VISC == MORRIS:
                                        cv = F * nu * (irhoi + irho[j]) * r2 * ie
                                    hx = gxp + cv * (ui - uj)
                                    hy = gyp + cv * (vi - vj)
                                    hz = gzp + cv * (wi - wj)
                                    ax += mj * hx
                                    ay += mj * hy
                                    az += mj * hz
                                    gxj = mi * hx
                                    gyj = mi * hy
                                    gzj = mi * hz
                                ax_[j] -= fj * gxj
                                ay_[j] -= fj * gyj
                                if DIM == 3:
                                    az_[j] -= fj * gzj
                                if not DENSITY_SUM:
                                    Fv = F * vr
                                    dri = mj * Fv
                                    drj = mi * Fv
                                    if DIFFUSION != 0:
                                        d_i = rhoi - rho[j]
                                        d_j = -d_i
                                        if DIFFUSION == 2:
                                            dp_h = -rho0 * (gx * dx + gy * dy + gz * dz)
                                            if EOS == 0:
                                                x = dp_h * inv_B
                                                odd = _pow1m_odd(x, b0, b2, b4)
                                                even = _pow1m_even(x, b1, b3, b5)
                                                d_i += rho0 * (even + odd)
                                                d_j += rho0 * (even - odd)
                                                nbig += (abs(x) >= SERIES_X) & (F != 0.0)
                                            else:
                                                d_i += dp_h * inv_c02
                                                d_j -= dp_h * inv_c02
                                        if DIFFUSION == 3:
                                            gd = (gix + gxr[j]) * dx + (giy + gyr[j]) * dy
                                            if DIM == 3:
                                                gd += (giz + gzr[j]) * dz
                                            d_i -= 0.5 * gd
                                            d_j += 0.5 * gd
                                        dfi = fi * fj * ddiff * F  # fluid pairs only
                                        dri += dfi * d_i * mj * irho[j]
                                        drj += dfi * d_j * mi * irhoi
                                    dr += dri
                                    drho[j] += fj * drj
                    if DIFFUSION == 2 and EOS == 0 and not DENSITY_SUM and nbig > 0:
                        # pairs whose hydrostatic correction is beyond the series: pow, the rare case
                        for row in range(NFROW):
                            for sx in range(NSX):
                                _frun(row, sx, i, c, cx, cy, cz, start, ncell, scratch, s)
                                for j in range(scratch[s, JR], scratch[s, JR + 1]):
                                    dx = min_image(xi - px[j], L[0], PX)
                                    dy = min_image(yi - py[j], L[1], PY)
                                    dz = 0.0
                                    if DIM == 3:
                                        dz = min_image(zi - pz[j], L[2], PZ)
                                    r2 = dx * dx + dy * dy + dz * dz
                                    x = -rho0 * (gx * dx + gy * dy + gz * dz) * inv_B
                                    if r2 < H * H and abs(x) >= SERIES_X:
                                        r = math.sqrt(r2)
                                        dfi = fi * fl[j] * ddiff * _grad(r, r * iH, cg, H)
                                        dr += dfi * rho0 * ((1.0 + x) ** a - 1.0) * mass[j] * irho[j]
                                        drho[j] += dfi * rho0 * ((1.0 - x) ** a - 1.0) * mi * irhoi
                    if fi > 0.0:
                        ax_[i] += ax
                        ay_[i] += ay
                        if DIM == 3:
                            az_[i] += az
                        drho[i] += dr


@njit(cache=True, parallel=True, fastmath=PAIR_MATH)
def colour_pairs(pos, mass, irho, fl, start, ncell, strips, prm, wx, nsum, ssum):
    """Colour gradient n_i = sum_j V_j grad W_ij over fluid j into nsum, and with SHIFT the sum of Sun
    et al. 2017 over fluid and wall j, sum_j (1 + R (W_ij/W(dx))^4) V_j grad W_ij, R = 0.2, into ssum.

    Each pair once, in the loop of pair_rates (half stencil, x windows, strips in two phases: see there,
    also on aliases): grad W_ji = -grad W_ij, so the pair adds V_j F_ij r_ij to i and -V_i F_ij r_ij to
    j. nsum, ssum are 0 on entry; colour_finish turns the sums into normals, weights and the shift."""
    H = prm[I_H]
    iH = 1.0 / H
    L = prm[I_L:I_L + 3]
    cg = SG / H ** (DIM + 1)
    iw_dx = 1.0 / W_F(prm[I_DX] / H)
    nx = ncell[0]
    ny = ncell[1]
    ns = strips.shape[0] - 1
    px = pos[0]
    py = pos[1]
    pz = pos[DIM - 1]
    nsx = nsum[0]
    nsy = nsum[1]
    nsz = nsum[DIM - 1]
    ssx = ssum[0]
    ssy = ssum[1]
    ssz = ssum[DIM - 1]
    scratch = np.zeros((ns, NSCR), dtype=np.int64)
    for phase in range(2):
        for s2 in prange((ns - phase + 1) // 2):
            s = 2 * s2 + phase
            for c in range(strips[s], strips[s + 1]):
                if start[c + 1] == start[c]:
                    continue
                cx = c % nx
                cy = (c // nx) % ny
                cz = c // (nx * ny) if DIM == 3 else 0
                for k in range(2 * NFROW):
                    scratch[s, k] = 0
                for i in range(start[c], start[c + 1]):
                    xi = px[i]
                    yi = py[i]
                    zi = pz[i] if DIM == 3 else 0.0
                    fi = fl[i]
                    vi = mass[i] * irho[i]
                    ax = 0.0
                    ay = 0.0
                    az = 0.0
                    bx = 0.0
                    by = 0.0
                    bz = 0.0
                    for row in range(NFROW):
                        for rx in range(NSX):
                            _pair_run(row, rx, i, c, cx, cy, cz, start, ncell, xi, wx, px, scratch, s)
                            j0 = scratch[s, JR]
                            j1 = scratch[s, JR + 1]
                            for jj in range(j1 - j0):
                                j = np.uint64(j0) + np.uint64(jj)
                                dx = min_image(xi - px[j], L[0], PX)
                                dy = min_image(yi - py[j], L[1], PY)
                                dz = 0.0
                                if DIM == 3:
                                    dz = min_image(zi - pz[j], L[2], PZ)
                                r = math.sqrt(dx * dx + dy * dy + dz * dz)
                                q = r * iH
                                F = _grad_masked(r, q, cg, H)
                                fj = fl[j]
                                vj = mass[j] * irho[j]
                                gi = F * fj * vj  # colour of fluid j seen by i
                                gj = F * fi * vi
                                ax += gi * dx
                                ay += gi * dy
                                az += gi * dz
                                nsx[j] -= gj * dx
                                nsy[j] -= gj * dy
                                if DIM == 3:
                                    nsz[j] -= gj * dz
                                if SHIFT:
                                    wr = W_F(q) * iw_dx
                                    wr *= wr
                                    fs = F * (1.0 + 0.2 * wr * wr)
                                    bx += fs * vj * dx
                                    by += fs * vj * dy
                                    bz += fs * vj * dz
                                    ssx[j] -= fs * vi * dx
                                    ssy[j] -= fs * vi * dy
                                    if DIM == 3:
                                        ssz[j] -= fs * vi * dz
                    nsx[i] += ax
                    nsy[i] += ay
                    if DIM == 3:
                        nsz[i] += az
                    if SHIFT:
                        ssx[i] += bx
                        ssy[i] += by
                        if DIM == 3:
                            ssz[i] += bz


@njit(cache=True, parallel=True)
def colour_finish(fl, prm, nhat, nmag, wsurf, shift):
    """From the sums of colour_pairs (in nhat, shift): |n|, the unit normal nhat (into the fluid), the
    surface weight w(|n|) of the surface tension (wsurf), 0 for walls.

    With SHIFT, the direction of the particle shift of Sun et al. 2017 (delta+-SPH):
    shift_i = -(2h)^2 sum_j (1 + R (W_ij/W(dx))^4) V_j grad W_ij, with its normal component removed where
    |n| h > the free-surface threshold (the surface may not be shifted across itself). The step applies
    dr_i = C (|u|max dt / h) shift_i, i.e. Sun's CFL Ma (2h)^2 for C = 1."""
    h = prm[I_h]
    thr = prm[I_THR] / h
    for i in prange(fl.shape[0]):
        f = fl[i]
        nx = f * nhat[0, i]
        ny = f * nhat[1, i]
        nz = f * nhat[2, i] if DIM == 3 else 0.0
        m = math.sqrt(nx * nx + ny * ny + nz * nz)
        nmag[i] = m
        wsurf[i] = _surface_weight(m, thr) * f if ST != 0 else 0.0
        inv = 1.0 / m if m > 0.0 else 0.0
        nhat[0, i] = nx * inv
        nhat[1, i] = ny * inv
        if DIM == 3:
            nhat[2, i] = nz * inv
        if SHIFT:
            c = -4.0 * h * h * f
            sx = c * shift[0, i]
            sy = c * shift[1, i]
            sz = c * shift[2, i] if DIM == 3 else 0.0
            if m * h > prm[I_SHIFT_FS]:
                d = sx * nhat[0, i] + sy * nhat[1, i]
                if DIM == 3:
                    d += sz * nhat[2, i]
                sx -= d * nhat[0, i]
                sy -= d * nhat[1, i]
                if DIM == 3:
                    sz -= d * nhat[2, i]
            shift[0, i] = sx
            shift[1, i] = sy
            if DIM == 3:
                shift[2, i] = sz


@njit(cache=True, parallel=True, fastmath=PAIR_MATH)
def surface_forces(pos, rho, irho, mass, fl, nhat, nmag, wsurf, start, lo, cell, ncell, cap, prm, acc):
    """Surface tension of the scene's model (module docstring), added to acc of fluid particles; needs
    colour_pairs and colour_finish first. Not pair-symmetric (curvature fits are per particle): a gather per
    particle."""
    H = prm[I_H]
    h = prm[I_h]
    H2 = H * H
    L = prm[I_L:I_L + 3]
    sigma = prm[I_SIGMA]
    cw = SW / H ** DIM
    cg = SG / H ** (DIM + 1)
    clw = SW / H ** (DIM + 2)
    n = rho.shape[0]
    for t in prange(min(NCHUNK, n)):
        buf = np.empty(cap, dtype=np.int64)
        i0, i1 = _block(t, n)
        for i in range(i0, i1):
            w_i = wsurf[i]
            if fl[i] == 0.0 or w_i <= 0.0:
                continue
            nh = _hits(pos, fl, i, OTHERS, buf, start, lo, cell, ncell, L, H2)
            nxi = nhat[0, i]
            nyi = nhat[1, i]
            nzi = nhat[2, i] if DIM == 3 else 0.0
            div = 0.0
            shep = 0.0
            lapc = 0.0
            # csf_lsq: tangent basis of particle i and the least-squares sums of its surface neighbours
            t1x = -nyi
            t1y = nxi
            t1z = 0.0
            t2x = 0.0
            t2y = 0.0
            t2z = 0.0
            if ST == CSF_LSQ and DIM == 3:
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
            a11 = 0.0
            a12 = 0.0
            a22 = 0.0
            b11 = 0.0
            b12 = 0.0
            b21 = 0.0
            b22 = 0.0
            ns = w_i  # surface number density sum, self term f(0) = 1
            nsn = 0   # surface neighbours
            for k in range(nh):
                j = buf[k]
                dx, dy, dz, r2 = _sep(pos, i, j, L)
                r = math.sqrt(r2)
                q = r / H
                mj = mass[j]
                if ST == CSF:
                    w_j = wsurf[j]
                    if w_j > 0.0:
                        Vj = w_j * mj * irho[j]
                        dnx = nhat[0, j] - nxi
                        dny = nhat[1, j] - nyi
                        dnz = nhat[2, j] - nzi if DIM == 3 else 0.0
                        div += Vj * _grad(r, q, cg, H) * (dnx * dx + dny * dy + dnz * dz)
                        shep += Vj * cw * W_F(q)
                elif ST == CMUELLER:
                    if fl[j] > 0.0:
                        lapc += mj * irho[j] * clw * (W_D2F(q) + (DIM - 1) * W_DF(q) / q)
                elif ST == CSF_LSQ:
                    w_j = wsurf[j]
                    if w_j > 0.0:
                        fq = W_F(q)
                        ns += w_j * fq
                        nsn += 1
                        wq = w_j * mj * irho[j] * fq
                        dnx = nhat[0, j] - nxi
                        dny = nhat[1, j] - nyi
                        dnz = nhat[2, j] - nzi if DIM == 3 else 0.0
                        s1 = -(dx * t1x + dy * t1y + dz * t1z)  # (r_j - r_i).t1
                        n1 = dnx * t1x + dny * t1y + dnz * t1z
                        a11 += wq * s1 * s1
                        b11 += wq * n1 * s1
                        if DIM == 3:
                            s2 = -(dx * t2x + dy * t2y + dz * t2z)
                            n2 = dnx * t2x + dny * t2y + dnz * t2z
                            a12 += wq * s1 * s2
                            a22 += wq * s2 * s2
                            b12 += wq * n1 * s2
                            b21 += wq * n2 * s1
                            b22 += wq * n2 * s2
            s = 0.0
            if ST == CSF:
                if shep > 0.0:
                    kappa = -div / shep
                    s = w_i * sigma * kappa * nmag[i] / rho[i]
            elif ST == CSF_LSQ:
                kappa = 0.0
                if DIM == 2:
                    if nsn >= 2 and a11 > 0.0:
                        kappa = -b11 / a11
                else:
                    det = a11 * a22 - a12 * a12
                    if nsn >= 4 and det > 1e-6 * (a11 + a22) ** 2:
                        kappa = -(b11 * a22 - b12 * a12 - b21 * a12 + b22 * a11) / det
                # a surface resolved by particles cannot bend on a radius below h: a lone or torn-off
                # particle's fit is noise, so |kappa| is capped at (d - 1)/h
                kmax = (DIM - 1) / h
                kappa = min(max(kappa, -kmax), kmax)
                # area share of particle i: 1 / (surface number density), n_s = ns / (H^(d-1) I_(d-1))
                s = w_i * sigma * kappa * prm[I_DNORM] * H ** (DIM - 1) / (mass[i] * ns)
            elif ST == CMUELLER:
                s = -w_i * sigma * lapc / rho[i]
            acc[0, i] += s * nxi
            acc[1, i] += s * nyi
            if DIM == 3:
                acc[2, i] += s * nzi


DET_MIN = 1e-3  # density_gradient: det A below this (a particle with almost no neighbours) is not inverted


@njit(cache=True, parallel=True, fastmath=PAIR_MATH)
def density_gradient(pos, mass, rho, irho, fl, start, lo, cell, ncell, cap, prm, grho):
    """Renormalised density gradient of each fluid particle for the antuono_2010 diffusion (Antuono et al.
    2010, Marrone et al. 2011): <grad rho>_i = A_i^-1 sum_j V_j (rho_j - rho_i) grad W_ij with
    A_i = sum_j V_j grad W_ij (x) (r_j - r_i) = -sum_j V_j F_ij r_ij (x) r_ij (the identity for a full
    support), over fluid and wall j; a half support at a free surface has det A ~ 1/4, a corner ~ 1/16, still
    invertible. Where det A_i < DET_MIN (a particle with almost no neighbours) the gradient is taken without
    the renormalisation. Walls get 0."""
    H = prm[I_H]
    H2 = H * H
    L = prm[I_L:I_L + 3]
    cg = SG / H ** (DIM + 1)
    n = rho.shape[0]
    for t in prange(min(NCHUNK, n)):
        buf = np.empty(cap, dtype=np.int64)
        i0, i1 = _block(t, n)
        for i in range(i0, i1):
            for k in range(DIM):
                grho[k, i] = 0.0
            if fl[i] == 0.0:
                continue
            nh = _hits(pos, fl, i, OTHERS, buf, start, lo, cell, ncell, L, H2)
            rhoi = rho[i]
            sx = 0.0
            sy = 0.0
            sz = 0.0
            axx = 0.0
            axy = 0.0
            axz = 0.0
            ayy = 0.0
            ayz = 0.0
            azz = 0.0
            for k in range(nh):
                j = buf[k]
                dx, dy, dz, r2 = _sep(pos, i, j, L)
                r = math.sqrt(r2)
                VF = mass[j] * irho[j] * _grad(r, r / H, cg, H)
                d = (rho[j] - rhoi) * VF
                sx += d * dx
                sy += d * dy
                sz += d * dz
                axx -= VF * dx * dx
                axy -= VF * dx * dy
                ayy -= VF * dy * dy
                if DIM == 3:
                    axz -= VF * dx * dz
                    ayz -= VF * dy * dz
                    azz -= VF * dz * dz
            if DIM == 2:
                det = axx * ayy - axy * axy
                if det > DET_MIN:
                    grho[0, i] = (ayy * sx - axy * sy) / det
                    grho[1, i] = (axx * sy - axy * sx) / det
                else:
                    grho[0, i] = sx
                    grho[1, i] = sy
            else:
                c00 = ayy * azz - ayz * ayz
                c01 = axz * ayz - axy * azz
                c02 = axy * ayz - axz * ayy
                det = axx * c00 + axy * c01 + axz * c02
                if det > DET_MIN:
                    c11 = axx * azz - axz * axz
                    c12 = axy * axz - axx * ayz
                    c22 = axx * ayy - axy * axy
                    grho[0, i] = (c00 * sx + c01 * sy + c02 * sz) / det
                    grho[1, i] = (c01 * sx + c11 * sy + c12 * sz) / det
                    grho[2, i] = (c02 * sx + c12 * sy + c22 * sz) / det
                else:
                    grho[0, i] = sx
                    grho[1, i] = sy
                    grho[2, i] = sz
