"""The device side of a scene's step: what sph.cuda.scheme adds to the CPU step's header and templates
(a template: its CONFIG block is replaced by the scene's constants, as for sph/passes/).

On the device every neighbour pass is a gather: one thread per particle i (a grid-stride loop), over
the particles j of the 3^d cells around i's own, writing only to i. So no pair writes to j and no
atomics in the sums (the CPU's pair-symmetric half stencil writes to j; a gather evaluates each pair
twice, once from each side, with the formulas of sph/terms/ on side i). The sums are deterministic:
j runs in cell order, the order of the sort (sph.cuda.stages).

The helpers below shadow those of sph/passes/cells.py that take arrays (_home, _hits, _sep,
_pressure, _density): the CPU ones are @njit, which a CUDA kernel can call (numba-cuda compiles them
for the device) but the CUDA simulator cannot (it hands them its fake arrays). Scalar @njit
functions (sph/terms/, sph.kernels, sph.eos, min_image, wrap_cell, _run, _grad) are called as they are.
"""
# ==== CONFIG (replaced by sph.cuda.scheme) ====
from sph.passes._defaults import *  # noqa: F403
from sph.passes.cells import ALL, NROW, NSX, OTHERS, _grad, _run  # noqa: F401
from sph.passes.walls import _wall_particle  # noqa: F401
from numba import cuda
CAP, CACHE = 256, False
# ==== END CONFIG ====


@cuda.jit(device=True)
def _pressure(rho, prm):
    if EOS == TAIT:
        return tait(rho, prm[I_RHO0], prm[I_C0], prm[I_GAMMA], prm[I_PB])
    return ideal_gas(rho, prm[I_RHO0], prm[I_C0], prm[I_GAMMA], prm[I_PB])


@cuda.jit(device=True)
def _density(p, prm):
    if EOS == TAIT:
        return tait_inverse(p, prm[I_RHO0], prm[I_C0], prm[I_GAMMA], prm[I_PB])
    return ideal_gas_inverse(p, prm[I_RHO0], prm[I_C0], prm[I_GAMMA], prm[I_PB])


@cuda.jit(device=True)
def _home(pos, i, lo, cell, ncell):
    """Cell coordinates of particle i, clamped to the grid (lo, cell, ncell: tuples)."""
    cx = min(max(int((pos[0, i] - lo[0]) / cell[0]), 0), ncell[0] - 1)
    cy = min(max(int((pos[1, i] - lo[1]) / cell[1]), 0), ncell[1] - 1)
    cz = 0
    if DIM == 3:
        cz = min(max(int((pos[2, i] - lo[2]) / cell[2]), 0), ncell[2] - 1)
    return cx, cy, cz


@cuda.jit(device=True)
def _sep(pos, i, j, L):
    """r_i - r_j by components (minimum image on periodic axes) and |r_ij|^2."""
    dx = min_image(pos[0, i] - pos[0, j], L[0], PX)
    dy = min_image(pos[1, i] - pos[1, j], L[1], PY)
    dz = 0.0
    if DIM == 3:
        dz = min_image(pos[2, i] - pos[2, j], L[2], PZ)
    return dx, dy, dz, dx * dx + dy * dy + dz * dz


@cuda.jit(device=True)
def _hits(pos, xref, fl, i, which, buf, ws, start, lo, cell, ncell, L, H2, wx):
    """Neighbours j of particle i with |r_ij| < H into buf (a thread's local array of CAP), in cell
    order; returns their number, at most CAP (pair_rates counts the neighbours of every fluid particle,
    nnb, and the step stops when one has CAP - 1 or more: sph.cuda.simulation). The whole 3^d cells: the
    CPU's x windows (xref, ws, wx: sph/passes/cells.py) walk from the previous particle of a thread, which
    on the device is another cell's."""
    cx, cy, cz = _home(pos, i, lo, cell, ncell)
    nh = 0
    for row in range(NROW):
        for sx in range(NSX):
            k0, k1 = _run(row, sx, cx, cy, cz, ncell)
            for j in range(start[k0], start[k1]):
                dx, dy, dz, r2 = _sep(pos, i, j, L)
                keep = r2 < H2
                if which == OTHERS:
                    keep = keep and j != i
                elif which != ALL:
                    keep = keep and fl[j] > 0.0
                if keep and nh < CAP:
                    buf[nh] = j
                    nh += 1
    return nh


@cuda.jit(device=True)
def _near(pos, xref, fl, i, which, buf, ws, start, lo, cell, ncell, L, H2, wx, nbs, nbl, nbf):
    """The CPU's gathers take their neighbours from a list built at each sort (sph/passes/cells.py); the
    device sorts at every evaluation and searches the cells (_hits)."""
    return _hits(pos, xref, fl, i, which, buf, ws, start, lo, cell, ncell, L, H2, wx)


@cuda.jit(cache=CACHE)
def wall_extrapolation(pos, vel, rho, p, prr, irho, fl, start, fstart, lo, cell, ncell, xref, wx, lstart, lidx,
                       prm):
    """sph/passes/walls.py's pass with one thread per wall particle (the CPU's walks blocks of particles).
    Its x windows start afresh for every particle; the caller passes wx = inf (the device's cells are not
    sorted by x within a cell), so they hold the whole runs, and as the list all particles (lstart = start,
    lidx = 0..n-1)."""
    ws = cuda.local.array(2 * NROW + 3, np.int64)  # as the CPU's: windows, the fluid count's cell and count
    ws[2 * NROW + 1] = -1
    n = rho.shape[0]
    for w in range(cuda.grid(1), n, cuda.gridsize(1)):
        if fl[w] == 0.0:
            ws[2 * NROW] = -1
            _wall_particle(pos, vel, rho, p, prr, irho, fl, fstart, lo, cell, ncell, xref, wx, lstart, lidx, prm, w,
                           ws)


@cuda.jit(cache=CACHE)
def colour_pairs(pos, mass, irho, fl, start, lo, cell, ncell, prm, nsum, ssum):
    """Gather form of sph/passes/colour_pairs.py: n_i = sum_j fl_j V_j grad W_ij (fluid j), and with SHIFT
    Sun's sum_j (1 + R (W_ij/W(dx))^4) V_j grad W_ij (all j), for each fluid particle i (walls: 0)."""
    H = prm[I_H]
    H2 = H * H
    L = prm[I_L:I_L + 3]
    cg = SG / H ** (DIM + 1)
    iw_dx = 1.0 / W_F(prm[I_DX] / H)
    n = fl.shape[0]
    for i in range(cuda.grid(1), n, cuda.gridsize(1)):
        ax = 0.0
        ay = 0.0
        az = 0.0
        if fl[i] == 0.0:  # a wall's sums are unread: colour_finish gives walls 0 (times fl)
            for k in range(DIM):
                nsum[k, i] = 0.0
                if SHIFT:
                    ssum[k, i] = 0.0
            continue
        cx, cy, cz = _home(pos, i, lo, cell, ncell)
        bx = 0.0
        by = 0.0
        bz = 0.0
        for row in range(NROW):
            for sx in range(NSX):
                k0, k1 = _run(row, sx, cx, cy, cz, ncell)
                for j in range(start[k0], start[k1]):
                    dx, dy, dz, r2 = _sep(pos, i, j, L)
                    if r2 >= H2 or j == i:
                        continue
                    r = math.sqrt(r2)
                    q = r / H
                    F = _grad(r, q, cg, H)
                    vj = mass[j] * irho[j]
                    gi = F * fl[j] * vj
                    ax += gi * dx
                    ay += gi * dy
                    az += gi * dz
                    if SHIFT:
                        fs = sun_2017(F, W_F(q) * iw_dx)
                        bx += fs * vj * dx
                        by += fs * vj * dy
                        bz += fs * vj * dz
        nsum[0, i] = ax
        nsum[1, i] = ay
        if DIM == 3:
            nsum[2, i] = az
        if SHIFT:
            ssum[0, i] = bx
            ssum[1, i] = by
            if DIM == 3:
                ssum[2, i] = bz


@cuda.jit(cache=CACHE)
def pair_rates(pos, vel, rho, prr, irho, mass, fl, start, lo, cell, ncell, prm, bs, grho, cvis, acc, drho, nnb):
    """Gather form of sph/passes/pair_rates.py: side i of each pair's pressure, viscosity, artificial
    viscosity, continuity and density diffusion, added to acc (from init_rates) and drho of fluid i;
    nnb_i: the neighbours of i (for the CAP check of _hits). bs: sph.terms.density_diffusion's
    series_coefficients(1/gamma)."""
    H = prm[I_H]
    H2 = H * H
    L = prm[I_L:I_L + 3]
    cg = SG / H ** (DIM + 1)
    h = prm[I_h]
    eta2 = 0.01 * h * h
    veta = prm[I_VETA] * h
    veta2 = veta * veta
    deta = prm[I_DETA] * h
    deta2 = deta * deta
    c0 = prm[I_C0]
    nu = prm[I_NU]
    alpha = prm[I_ALPHA]
    ddiff = 2.0 * prm[I_DELTA] * h * c0
    cl = SL / H ** (DIM + 2)
    rho0 = prm[I_RHO0]
    B = rho0 * c0 * c0 / prm[I_GAMMA]
    inv_B = 1.0 / B
    inv_c02 = 1.0 / (c0 * c0)
    a = 1.0 / prm[I_GAMMA]
    gx = prm[I_G]
    gy = prm[I_G + 1]
    gz = prm[I_G + 2]
    n = fl.shape[0]
    for i in range(cuda.grid(1), n, cuda.gridsize(1)):
        if fl[i] == 0.0:
            continue
        cx, cy, cz = _home(pos, i, lo, cell, ncell)
        ui = vel[0, i]
        vi = vel[1, i]
        wi = vel[2, i] if DIM == 3 else 0.0
        rhoi = rho[i]
        irhoi = irho[i]
        pri = prr[i]
        pwi = pri  # p_i/rho_i^2 in i's wall pairs (wall_suction "none": floored at p_b/rho_i^2)
        if not WALL_SUCTION:
            pwi = pri + wall_pair_floor(pri, prm[I_PB] * irhoi * irhoi)
        cvi = cvis[i] if VISC_CORR else 1.0
        gix = grho[0, i]
        giy = grho[1, i]
        giz = grho[DIM - 1, i] if DIM == 3 else 0.0
        ax = 0.0
        ay = 0.0
        az = 0.0
        dr = 0.0
        nn = 0
        for row in range(NROW):
            for sx in range(NSX):
                k0, k1 = _run(row, sx, cx, cy, cz, ncell)
                for j in range(start[k0], start[k1]):
                    dx, dy, dz, r2 = _sep(pos, i, j, L)
                    if r2 >= H2 or j == i:
                        continue
                    nn += 1
                    r = math.sqrt(r2)
                    q = r / H
                    F = _grad(r, q, cg, H)
                    mj = mass[j]
                    fj = fl[j]
                    uj = vel[0, j]
                    vj = vel[1, j]
                    wj = vel[2, j] if DIM == 3 else 0.0
                    fp = symmetric_pressure(F, pri if fj != 0.0 else pwi, prr[j])  # walls: prr >= p_b / rho^2
                    gxp = fp * dx
                    gyp = fp * dy
                    gzp = fp * dz
                    vr = (ui - fj * uj) * dx + (vi - fj * vj) * dy + (wi - fj * wj) * dz
                    ie = 0.0
                    if ART_VISC or VISC == ESPANOL_REVENGA_2003:
                        ie = 1.0 / (r2 + eta2)
                    if ART_VISC:  # walls at rest (no slip) or at their ghost velocity (free slip)
                        vra = vr if NO_SLIP else (ui - uj) * dx + (vi - vj) * dy + (wi - wj) * dz
                        fa = monaghan_1992(F, vra, ie, h, alpha, c0, rhoi, rho[j])
                        gxp += fa * dx
                        gyp += fa * dy
                        gzp += fa * dz
                    if VISC == MUELLER_2003:
                        li = mueller_2003(nu, cl, L_D2F(q), L_DF(q), q, DIM) * mj * irho[j]
                        ax += mj * gxp + li * (uj - ui)
                        ay += mj * gyp + li * (vj - vi)
                        az += mj * gzp + li * (wj - wi)
                    else:
                        cv = 0.0
                        if VISC == MORRIS_1997:
                            cv = morris_1997(F, nu, irhoi, irho[j], r2, veta2)
                            if VISC_CORR:
                                cv *= fatehi_2011_pair(cvi, cvis[j], 1.0, fj)
                        hx = gxp + cv * (ui - uj)
                        hy = gyp + cv * (vi - vj)
                        hz = gzp + cv * (wi - wj)
                        if VISC == ESPANOL_REVENGA_2003:
                            wv = (ui - uj) * dx + (vi - vj) * dy + (wi - wj) * dz
                            cc = espanol_revenga_2003(F, nu, irhoi, irho[j], ie, wv, DIM)
                            hx += cc * dx
                            hy += cc * dy
                            hz += cc * dz
                        ax += mj * hx
                        ay += mj * hy
                        az += mj * hz
                    if not DENSITY_SUM:
                        dri = mj * F * vr
                        if DIFFUSION != 0:
                            d_i = molteni_2009(rhoi, rho[j])
                            if DIFFUSION == FOURTAKAS_2019:
                                dp_h = -rho0 * (gx * dx + gy * dy + gz * dz)
                                if EOS == TAIT:
                                    x = dp_h * inv_B
                                    if abs(x) < SERIES_X:
                                        odd = binomial_odd(x, bs[0], bs[2], bs[4])
                                        even = binomial_even(x, bs[1], bs[3], bs[5])
                                        d_i += fourtakas_2019(rho0, even, odd)
                                    else:  # beyond the series (the CPU's second pass): pow
                                        d_i += rho0 * ((1.0 + x) ** a - 1.0)
                                else:
                                    d_i += dp_h * inv_c02
                            if DIFFUSION == ANTUONO_2010:
                                gd = (gix + grho[0, j]) * dx + (giy + grho[1, j]) * dy
                                if DIM == 3:
                                    gd += (giz + grho[2, j]) * dz
                                d_i -= antuono_2010(gd)
                            dfi = fj * ddiff * F * dualsphysics_eta(r2, deta2)  # fluid pairs only
                            dri += dfi * d_i * mj * irho[j]
                        dr += dri
        acc[0, i] += ax
        acc[1, i] += ay
        if DIM == 3:
            acc[2, i] += az
        drho[i] += dr
        nnb[i] = nn
