"""Neighbour machinery of the per-particle passes (a template: sph.scheme pastes it into each scene's step,
where DIM, PX, PY, PZ and the kernels are constants).

A particle's neighbours lie in the 3^d cells around its own (cells of (1 + SKIN) H, sph.neighbours); a
gather pass visits them in `_run`s of adjacent cells and keeps |r_ij| < H (`_hits`). The EOS of the
scene is `_pressure` / `_density` (sph/eos.py).
"""
# ==== CONFIG (replaced by sph.scheme) ====
from sph.passes._defaults import *  # noqa: F403
# ==== END CONFIG ====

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
# (tests/test_golden.py: within 1e-12 of the pre-optimisation results).
PAIR_MATH = {"reassoc", "contract", "arcp", "nsz"}


@njit(inline="always")
def _pressure(rho, prm):
    if EOS == TAIT:
        return tait(rho, prm[I_RHO0], prm[I_C0], prm[I_GAMMA], prm[I_PB])
    return ideal_gas(rho, prm[I_RHO0], prm[I_C0], prm[I_GAMMA], prm[I_PB])


@njit(inline="always")
def _density(p, prm):
    if EOS == TAIT:
        return tait_inverse(p, prm[I_RHO0], prm[I_C0], prm[I_GAMMA], prm[I_PB])
    return ideal_gas_inverse(p, prm[I_RHO0], prm[I_C0], prm[I_GAMMA], prm[I_PB])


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
def _gather_cell(xref, i, ws, lo, cell, ncell):
    """The cell (cx, cy, cz) whose 3^d cells a gather visits for particle i, and whether its x windows
    (_xwindow; none when x is periodic) start afresh: i's cell at the last sort (xref = pos_ref, the sorted
    positions: its 3^d cells hold every neighbour, as for the pair passes, periodic axes too, where the
    cells wrap), fresh when it is not the cell of the previous particle of this block (ws[2 NROW])."""
    cx, cy, cz = _home(xref, i, lo, cell, ncell)
    c = cx + ncell[0] * (cy + ncell[1] * cz)
    fresh = ws[2 * NROW] != c
    ws[2 * NROW] = c
    return cx, cy, cz, fresh


@njit(inline="always")
def _xwindow(row, j0, j1, xi_ref, wx, xref, lidx, ws, fresh):
    """Candidates [a, b) of the run [j0, j1) of neighbour row `row`, x not periodic: the window
    |xref_j - xref_i| < wx, wx = H + 2 (max displacement since the last sort), which holds every neighbour
    (a row of cells is sorted by xref; the pair passes' _window, sph/passes/pairs.py). Walked forward from
    the previous particle of the same cell (ws[row], ws[NROW + row]), whose xref is not larger. lidx: None
    (the run's particles are j0..j1-1) or the list whose entries j0..j1-1 are the run's particles (in order)."""
    a = j0 if fresh else ws[row]
    b = j0 if fresh else ws[NROW + row]
    if lidx is None:
        while a < j1 and xref[0, a] <= xi_ref - wx:
            a += 1
        b = max(a, b)
        while b < j1 and xref[0, b] < xi_ref + wx:
            b += 1
    else:
        while a < j1 and xref[0, lidx[a]] <= xi_ref - wx:
            a += 1
        b = max(a, b)
        while b < j1 and xref[0, lidx[b]] < xi_ref + wx:
            b += 1
    ws[row] = a
    ws[NROW + row] = b
    return a, b


@njit(inline="always")
def _keep(pos, fl, i, j, xi, yi, zi, which, L, H2):
    """1 when j is a neighbour of i (at xi, yi, zi) that `which` keeps: |r_ij| < H, and j != i (OTHERS) or
    j fluid (FLUID_J); else 0 (an int, no branch)."""
    dx = min_image(xi - pos[0, j], L[0], PX)
    dy = min_image(yi - pos[1, j], L[1], PY)
    dz = 0.0
    if DIM == 3:
        dz = min_image(zi - pos[2, j], L[2], PZ)
    r2 = dx * dx + dy * dy + dz * dz
    if which == ALL:
        return int(r2 < H2)
    if which == OTHERS:
        return int((r2 < H2) & (j != i))
    return int((r2 < H2) & (fl[j] > 0.0))


@njit(inline="always")
def _hits(pos, xref, fl, i, which, buf, ws, start, lo, cell, ncell, L, H2, wx):
    """Neighbours j of particle i with |r_ij| < H into buf, in increasing j (cell order); returns their
    number. which: ALL (j = i too), OTHERS (j != i) or FLUID_J (fluid j). The candidates: the 3^d cells of
    _gather_cell, each row cut to its x window (_xwindow; ws: a block's windows; in 3D the window keeps
    ~2/3 of a row's candidates). Branch-free: every candidate is stored, and the count advances only for a
    neighbour (a data-dependent branch per candidate costs more than the store)."""
    xi = pos[0, i]
    yi = pos[1, i]
    zi = pos[2, i] if DIM == 3 else 0.0
    cx, cy, cz, fresh = _gather_cell(xref, i, ws, lo, cell, ncell)
    nh = 0
    for row in range(NROW):
        for sx in range(NSX):
            k0, k1 = _run(row, sx, cx, cy, cz, ncell)
            j0 = start[k0]
            j1 = start[k1]
            if not PX:
                j0, j1 = _xwindow(row, j0, j1, xref[0, i], wx, xref, None, ws, fresh)
            for j in range(j0, j1):
                buf[nh] = j
                nh += _keep(pos, fl, i, j, xi, yi, zi, which, L, H2)
    return nh


# The neighbour list of the gather passes (Verlet 1967): at each sort, every fluid particle's neighbours
# within R = H + margin (the cells' margin: sph.cells.Cells.margin) of the sorted positions, in the order
# _hits visits them. Until the next sort no particle moves margin / 2, so a pair closer than H now was
# closer than R then, and the list holds every neighbour: a gather tests ~1.3^d (R/H)^d candidates per
# neighbour instead of its cells' ~5 (3D). nbf: [state, R, entries needed, evaluations since the sort];
# state LIST_STALE after a sort, LIST_OK once built, LIST_SHORT when nbl was too short (Python grows it:
# sph.cells.Cells.grow_list), LIST_IDLE when the last cells served too few evaluations to pay for a build
# (sph.cells.LIST_MIN_EVALS), LIST_OFF (no list: a grid of one cell per axis, or the CUDA path); the
# gathers search the cells but in LIST_OK. Periodic axes too: _hits visits the cells of i's sorted position
# (_gather_cell), as the build did.
from sph.cells import LIST_OFF, LIST_OK, LIST_SHORT, LIST_STALE  # noqa: E402,F401


@njit(inline="always")
def list_due(nbf):
    """Counts an evaluation of the gathers (nbf[3]); True when the list is to be built (LIST_STALE)."""
    nbf[3] += 1.0
    return nbf[0] == LIST_STALE


@njit(cache=True, parallel=True)
def build_list(xref, fl, start, lo, cell, ncell, cap, prm, nbs, nbl, nbf):
    """The neighbour list (above) into nbs (offsets, n + 1) and nbl (entries): the neighbours of fluid i
    within R are nbl[nbs[i]:nbs[i + 1]] (i included); none for wall particles. Two searches, a count and
    a fill, in blocks of particles; nbf[0] = LIST_SHORT (nbf[2]: the entries needed) when nbl is short."""
    L = prm[I_L:I_L + 3]
    R = nbf[1]
    n = xref.shape[1]
    nc = min(NCHUNK, n)
    for fill in range(2):
        for t in prange(nc):
            buf = np.empty(cap, dtype=np.int64)
            ws = np.full(2 * NROW + 1, -1, dtype=np.int64)
            i0, i1 = _block(t, n)
            for i in range(i0, i1):
                if fl[i] == 0.0:
                    if fill == 0:
                        nbs[i + 1] = 0
                    continue
                nh = _hits(xref, xref, fl, i, ALL, buf, ws, start, lo, cell, ncell, L, R * R, R)
                if fill == 0:
                    nbs[i + 1] = nh
                else:
                    k0 = nbs[i]
                    for k in range(nh):
                        nbl[k0 + k] = buf[k]
        if fill == 0:
            nbs[0] = 0
            for i in range(n):
                nbs[i + 1] += nbs[i]
            if nbs[n] > nbl.shape[0]:
                nbf[0] = LIST_SHORT
                nbf[2] = nbs[n]
                return
    nbf[0] = LIST_OK


@njit(inline="always")
def _near(pos, xref, fl, i, which, buf, ws, start, lo, cell, ncell, L, H2, wx, nbs, nbl, nbf):
    """_hits, from the neighbour list when it is built (the same j in the same order, so the same sums to
    the bit), else from the cells."""
    if nbf[0] != LIST_OK:
        return _hits(pos, xref, fl, i, which, buf, ws, start, lo, cell, ncell, L, H2, wx)
    xi = pos[0, i]
    yi = pos[1, i]
    zi = pos[2, i] if DIM == 3 else 0.0
    nh = 0
    for k in range(nbs[i], nbs[i + 1]):
        j = nbl[k]
        buf[nh] = j
        nh += _keep(pos, fl, i, j, xi, yi, zi, which, L, H2)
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

