"""The half-stencil runs and x windows of the pair-symmetric passes (a template pasted into each scene's
step by sph.scheme; the loop itself: sph/passes/loops.py, PAIR).
"""
# ==== CONFIG (replaced by sph.scheme) ====
from sph.passes._defaults import *  # noqa: F403
from sph.passes.cells import GRAD_WENDLAND  # noqa: F401
# ==== END CONFIG ====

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
def _row_halfwidth(row, yi, zi, cy, cz, glo, gcell, L, H, wx):
    """Half-width of the x window of half-stencil row `row` (see _frun) for particle i at (yi, zi) in cell
    row (cy, cz) of the last sort; -1.0 where the row's cells are beyond the support.

    Row 0 (i's own cell row): wx. The other rows lie beyond a face of i's cell row, d = the distance (y, z) of
    i from them, less the largest displacement since the sort, disp = (wx - H) / 2 (their particles may have
    moved that far out of their cells; i's own position is the current one, its offset in its cell taken by
    the minimum image on periodic axes). A neighbour j of such a row has |x_j - x_i| < sqrt(H^2 - d^2), the
    chord of the support at d: that, widened by 2 disp as wx is for the rows' x order (_window). In 2D the
    row y+1 over cells (1 + SKIN) H high keeps on average ~70 % of the 2H window, in 3D the rows (y+1, z),
    (y, z+1) as much and the diagonal ones (y +-1, z+1) ~40 %. d is taken 1e-9 H smaller still, for a particle
    that its sort's rounding put into the next cell; where d <= 0 (a particle at its cell's face) the row keeps
    the whole window."""
    if row == 0:
        return wx
    disp = 0.5 * (wx - H)
    oy = 1
    oz = 0
    if DIM == 3 and row > 1:
        oy = row - 3
        oz = 1
    d2 = 0.0
    if oy != 0:
        e = min_image(yi - glo[1] - (cy + 0.5) * gcell[1], L[1], PY) + 0.5 * gcell[1]  # y_i above its cell's floor
        d = (gcell[1] - e if oy > 0 else e) - disp - 1e-9 * H
        if d > 0.0:
            d2 += d * d
    if DIM == 3 and oz != 0:
        e = min_image(zi - glo[2] - (cz + 0.5) * gcell[2], L[2], PZ) + 0.5 * gcell[2]
        d = gcell[2] - e - disp - 1e-9 * H
        if d > 0.0:
            d2 += d * d
    if d2 >= H * H:
        return -1.0
    return math.sqrt(H * H - d2) + 2.0 * disp


@njit(inline="always")
def _window(row, xi, w, px, ws, s):
    """The candidates of run [j0, j1) = ws[s, JR], ws[s, JR + 1] of half-stencil row `row` that the pair pass
    evaluates, x not periodic; written back to ws[s, JR], ws[s, JR + 1]. w: the row's half-width
    (_row_halfwidth; < 0: no candidates).

    Rows were sorted by x at the last sort (sph.neighbours.sort_cells_by_x), and no particle has moved more
    than disp since, so x_k <= x_m + 2 disp for k < m in a row: the window, from k0 the first with
    x_k > x_i - w to the first k1 with x_k >= x_i + w, holds every j with |x_j - x_i| < w - 2 disp (which
    holds every neighbour of the row). Its ends are walked from where they were for the previous particle of
    the cell (ws[s, row], ws[s, NFROW + row], 0 at a new cell), forward or back: w varies from one particle to
    the next, so the ends need not move right. Then pad to a multiple of the vector width VW with candidates
    of the run outside the window: they are beyond the support (F = 0, exact zeros) and the vector loop
    needs no scalar remainder (not below i + 1 in row 0, which would count a pair twice)."""
    j0 = ws[s, JR]
    j1 = ws[s, JR + 1]
    if w < 0.0:
        ws[s, JR + 1] = j0
        return
    lo = j0
    if row > 0:
        lo = min(max(ws[s, row], j0), j1)
        t = xi - w
        if lo > j0 and px[lo - 1] > t:
            while lo > j0 and px[lo - 1] > t:
                lo -= 1
        else:
            while lo < j1 and px[lo] <= t:
                lo += 1
        ws[s, row] = lo
    hi = min(max(ws[s, NFROW + row], lo), j1)
    t = xi + w
    if hi > lo and px[hi - 1] >= t:
        while hi > lo and px[hi - 1] >= t:
            hi -= 1
    else:
        while hi < j1 and px[hi] < t:
            hi += 1
    ws[s, NFROW + row] = hi
    pad = (lo - hi) & (VW - 1)
    up = min(pad, j1 - hi)
    down = min(pad - up, lo - j0) if row > 0 else 0
    ws[s, JR] = lo - down
    ws[s, JR + 1] = hi + up


@njit(inline="always")
def _pair_run(row, rx, i, c, cx, cy, cz, start, ncell, xi, yi, zi, glo, gcell, L, H, wx, px, ws, s):
    """The candidates [ws[s, JR], ws[s, JR + 1]) of run rx of half-stencil row `row` for particle i at
    (xi, yi, zi): _frun, then (x not periodic) its x window, _window, of the row's _row_halfwidth. The pair
    passes' inner loops run over them."""
    _frun(row, rx, i, c, cx, cy, cz, start, ncell, ws, s)
    if not PX:
        _window(row, xi, _row_halfwidth(row, yi, zi, cy, cz, glo, gcell, L, H, wx), px, ws, s)


@njit(inline="always")
def _fluid_near(fstart, cx, cy, cz, ncell):
    """Number of fluid particles in the 3^d cells around cell (cx, cy, cz) (fstart: the fluid prefix count
    per cell of the last sort), a superset of its half stencil. 0: every pair of the cell's particles is
    between walls, and a pair pass whose terms carry f_i or f_j adds exact zeros for it (a scalar out, no
    tuple: see pair_rates' DOC on aliases)."""
    nx = ncell[0]
    n = 0
    for oz in range(-1 if DIM == 3 else 0, 2 if DIM == 3 else 1):
        z = 0
        if DIM == 3:
            z = wrap_cell(cz + oz, ncell[2], PZ)
        if z < 0:
            continue
        for oy in range(-1, 2):
            y = wrap_cell(cy + oy, ncell[1], PY)
            if y < 0:
                continue
            base = nx * (y + ncell[1] * z)
            if not PX or (cx >= 1 and cx <= nx - 2):
                n += fstart[base + min(cx + 1, nx - 1) + 1] - fstart[base + max(cx - 1, 0)]
            else:
                for ox in range(-1, 2):
                    x = wrap_cell(cx + ox, nx, PX)
                    n += fstart[base + x + 1] - fstart[base + x]
    return n


@njit(inline="always")
def _grad_masked(r, q, cg, H):
    """F = W'(r)/r, and 0 for r >= H without a branch (Wendland: t = max(1 - q, 0))."""
    if GRAD_WENDLAND:
        t = max(1.0 - q, 0.0)
        return (-20.0 * cg / H) * (t * t * t)
    return cg * G_DF(q) / r

