"""The half-stencil runs and x windows of the pair-symmetric passes (a template pasted into each scene's
step by sph.scheme; the loop itself: sph/passes/pair_loop.py).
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

