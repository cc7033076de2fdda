"""Uniform cell grid for neighbour search: cells of at least the support radius H, counting sort,
periodic axes.

Particles are reordered by cell (counting sort, O(N)) and by x within each cell, so that the particles
of a cell are contiguous in memory, a row of cells is sorted by x, and the loops of the step's passes
(sph/passes/) read neighbours in order. A particle's neighbours lie in the 3^d cells around its own; on a
periodic axis the cell index wraps and the pair distance takes the minimum image.
`sph.cells.Cells` makes the cells (1 + SKIN) H wide and re-sorts only when a particle has moved
SKIN H / 2 since the last sort.
"""
from dataclasses import dataclass

import llvmlite.ir as llir
import numba
import numpy as np
from numba import njit, prange, types
from numba.core import cgutils
from numba.extending import intrinsic

# the cells' margin: (1 + SKIN) H wide (sph.cells); 0.1 costs ~20 % more candidates in the pair pass and saves most
# sorts (sph.bench)
SKIN = 0.1
PERIODIC_MIN_CELLS = 3  # along a periodic axis: a particle's 3 cells must be distinct (no pair counted twice)


@dataclass
class Grid:
    lo: np.ndarray        # (3,) grid origin, m
    cell: np.ndarray      # (3,) cell size, m (>= H)
    ncell: np.ndarray     # (3,) int64 cells per axis (1 on unused axes)
    periodic: np.ndarray  # (3,) bool
    length: np.ndarray    # (3,) periodic length, m
    dim: int

    @property
    def n_cells(self):
        return int(np.prod(self.ncell))


def make_grid(lo, hi, H, periodic, dim):
    """Grid over [lo, hi] with cells of at least H; a periodic axis needs at least 3 cells."""
    lo3 = np.zeros(3)
    hi3 = np.ones(3)
    lo3[:dim], hi3[:dim] = lo, hi
    per = np.zeros(3, dtype=np.bool_)
    per[:dim] = periodic
    length = hi3 - lo3
    ncell = np.maximum(np.floor(length / H).astype(np.int64), 1)
    ncell[dim:] = 1
    for k in range(dim):
        if per[k] and ncell[k] < PERIODIC_MIN_CELLS:
            raise ValueError(f"periodic axis {'xyz'[k]}: length {length[k]:g} m holds fewer than "
                             f"{PERIODIC_MIN_CELLS} neighbour cells of {H:g} m (each at least the kernel's support "
                             "radius)")
    cell = length / ncell
    if ncell.prod() > 2**31:
        raise ValueError(f"neighbour grid of {ncell[:dim].tolist()} cells is too large")
    return Grid(lo=lo3, cell=cell, ncell=ncell, periodic=per, length=length, dim=dim)


def cell_ids(pos, lo, cell, ncell):
    """Linear cell index cx + nx (cy + ny cz) of each particle; positions are clamped to the grid.
    (Python, not @njit(cache=True): a cached njit caller of the parallel cell_ids_into crashed when loaded
    from the cache in a later process, on this code before and after the split.)"""
    out = np.empty(pos.shape[1], dtype=np.int64)
    cell_ids_into(pos, lo, cell, ncell, out)
    return out


@njit(cache=True)
def counting_sort(cid, n_cells):
    """Stable counting sort: permutation `order` (sorted -> old index) and `start` (n_cells + 1)."""
    n = cid.shape[0]
    start = np.empty(n_cells + 1, dtype=np.int64)
    order = np.empty(n, dtype=np.int64)
    counting_sort_into(cid, np.ones(n), start, np.empty_like(start), np.empty_like(start), order)
    return order, start


@njit(cache=True, parallel=True)
def cell_ids_into(pos, lo, cell, ncell, out):
    """cell_ids into a preallocated array."""
    dim, n = pos.shape
    for i in prange(n):
        c = 0
        stride = 1
        for k in range(dim):
            ck = int((pos[k, i] - lo[k]) / cell[k])
            if ck < 0:
                ck = 0
            elif ck >= ncell[k]:
                ck = ncell[k] - 1
            c += ck * stride
            stride *= ncell[k]
        out[i] = c


@njit(cache=True)
def counting_sort_into(cid, fl, start, fstart, fill, order):
    """counting_sort into preallocated arrays (start, fstart, fill: n_cells + 1), also the prefix count of
    fluid particles per cell (fstart: fluid particles in cells [k0, k1) = fstart[k1] - fstart[k0]).
    Returns the largest number of particles in one cell."""
    n = cid.shape[0]
    n_cells = start.shape[0] - 1
    start[:] = 0
    fstart[:] = 0
    for i in range(n):
        c = cid[i] + 1
        start[c] += 1
        if fl[i] > 0.0:
            fstart[c] += 1
    most = 0
    for c in range(n_cells):
        most = max(most, start[c + 1])
        start[c + 1] += start[c]
        fstart[c + 1] += fstart[c]
    fill[:] = start
    for i in range(n):
        c = cid[i]
        order[fill[c]] = i
        fill[c] += 1
    return most


@njit(cache=True, parallel=True)
def sort_cells_by_x(order, start, pos):
    """Within each cell, order its particles by x (insertion sort of `order`, stable; the particles of
    the last step's order are nearly sorted, so this is O(N)). A row of cells is then sorted by x as a
    whole, and the pair pass cuts each run of candidates to the window |x_j - x_i| < H."""
    n_cells = start.shape[0] - 1
    for c in prange(n_cells):
        for k in range(start[c] + 1, start[c + 1]):
            o = order[k]
            x = pos[0, o]
            m = k - 1
            while m >= start[c] and pos[0, order[m]] > x:
                order[m + 1] = order[m]
                m -= 1
            order[m + 1] = o


@njit(cache=True, parallel=True)
def permute_state(order, pos, vel, vel_prev, rho, rho_prev, mass, tag, fl, ids,
                  pos2, vel2, vel_prev2, rho2, rho_prev2, mass2, tag2, fl2, ids2):
    """x2[..., i] = x[..., order[i]] for the particle state, in one pass."""
    dim, n = pos.shape
    for i in prange(n):
        o = order[i]
        for k in range(dim):
            pos2[k, i] = pos[k, o]
            vel2[k, i] = vel[k, o]
            vel_prev2[k, i] = vel_prev[k, o]
        rho2[i] = rho[o]
        rho_prev2[i] = rho_prev[o]
        mass2[i] = mass[o]
        tag2[i] = tag[o]
        fl2[i] = fl[o]
        ids2[i] = ids[o]


N_STRIPS = 32  # strips of the pair-symmetric pass (sph/passes/pair_rates.py), 2 phases of 16
numba.get_num_threads()  # starts the threading layer, which defines the symbols chunksize() calls


@intrinsic
def chunksize(typingctx, n):
    """numba.set_parallel_chunksize(n) in compiled code, returning the previous chunk size: the parallel
    loops after it hand out n iterations at a time to the threads that are free (0: Numba's default, an
    equal share of the iterations to each thread, in order). Numba's own set_parallel_chunksize calls
    the threading layer through a ctypes pointer, which keeps a function that calls it out of the cache;
    this calls the layer's C functions by name, as Numba's parallel loops themselves do
    (numba/parfors/parfor_lowering.py), so it caches."""
    def codegen(context, builder, sig, args):
        u = llir.IntType(types.uintp.bitwidth)
        get = cgutils.get_or_insert_function(builder.module, llir.FunctionType(u, []), "get_parallel_chunksize")
        put = cgutils.get_or_insert_function(builder.module, llir.FunctionType(llir.VoidType(), [u]),
                                             "set_parallel_chunksize")
        old = builder.call(get, [])
        builder.call(put, [context.cast(builder, args[0], sig.args[0], types.uintp)])
        return context.cast(builder, old, types.uintp, types.intp)
    return types.intp(n), codegen


@intrinsic
def threads(typingctx):
    """numba.get_num_threads() in compiled code: the threads the parallel loops after it use. Numba's own
    calls the layer through a ctypes pointer, which keeps a function that calls it out of the cache; this
    calls the layer's C function by name (as chunksize), so it caches."""
    def codegen(context, builder, sig, args):  # declared as Numba's parallel loops declare it (one module)
        u = llir.IntType(types.intp.bitwidth)
        get = cgutils.get_or_insert_function(builder.module, llir.FunctionType(u, []), "get_num_threads")
        return builder.call(get, [])
    return types.intp(), codegen


if numba.config.DISABLE_JIT:  # NUMBA_DISABLE_JIT=1 (Python debugging, the CUDA simulator's CPU reference)
    def chunksize(n):
        """Python: the chunk size is the threading layer's (no parallel loops run)."""
        return 0

    def threads():
        """Python: numba.get_num_threads()."""
        return numba.get_num_threads()


@njit(cache=True)
def strips(start, ncell, dim, periodic_slow, target):
    """Cell boundaries of about `target` strips of whole rows of the slowest axis (y in 2D, z in 3D) with
    equal particle counts, for the two-phase pair-symmetric pass. Every strip has at least one row (an
    empty strip would put its two neighbours, which write into each other's first row, in one phase),
    and on a periodic slowest axis their number is even (the last strip writes into the first) or 1."""
    nslow = ncell[dim - 1]
    row = 1
    for k in range(dim - 1):
        row *= ncell[k]
    ns = max(min(target, nslow), 1)
    if periodic_slow and ns % 2 == 1:
        ns = max(ns - 1, 1)
    n = start[-1]
    out = np.empty(ns + 1, dtype=np.int64)
    out[0] = 0
    r = 0
    for k in range(1, ns):
        goal = (k * n) // ns
        r = max(r + 1, 1)
        while r < nslow - (ns - k) and start[r * row] < goal:
            r += 1
        out[k] = r * row
    out[ns] = nslow * row
    return out


@njit(inline="always", cache=True)
def wrap_cell(c, n, periodic):
    """Neighbour cell index along one axis, -1 when outside a non-periodic grid."""
    if c < 0:
        return c + n if periodic else -1
    if c >= n:
        return c - n if periodic else -1
    return c


@njit(inline="always", cache=True)
def min_image(d, length, periodic):
    if periodic:
        if d > 0.5 * length:
            return d - length
        if d < -0.5 * length:
            return d + length
    return d


@njit(inline="always", cache=True)
def wrap(x, lo, length, periodic):
    """A coordinate moved back into [lo, lo + length) on a periodic axis (by at most one length)."""
    if periodic:
        if x < lo:
            return x + length
        if x >= lo + length:
            return x - length
    return x


@njit(cache=True)
def neighbour_pairs(pos, start, lo, cell, ncell, periodic, length, H):
    """All ordered pairs (i, j), i != j, with |r_ij| < H, for particles sorted by cell (tests, tools)."""
    dim, n = pos.shape
    H2 = H * H
    out_i = []
    out_j = []
    for i in range(n):
        ci = np.zeros(3, dtype=np.int64)
        for k in range(dim):
            ci[k] = min(max(int((pos[k, i] - lo[k]) / cell[k]), 0), ncell[k] - 1)
        zr = 1 if dim == 3 else 0
        for oz in range(-zr, zr + 1):
            cz = wrap_cell(ci[2] + oz, ncell[2], periodic[2]) if dim == 3 else 0
            if cz < 0:
                continue
            for oy in range(-1, 2):
                cy = wrap_cell(ci[1] + oy, ncell[1], periodic[1])
                if cy < 0:
                    continue
                for ox in range(-1, 2):
                    cx = wrap_cell(ci[0] + ox, ncell[0], periodic[0])
                    if cx < 0:
                        continue
                    c = cx + ncell[0] * (cy + ncell[1] * cz)
                    for j in range(start[c], start[c + 1]):
                        if j == i:
                            continue
                        r2 = 0.0
                        for k in range(dim):
                            d = min_image(pos[k, i] - pos[k, j], length[k], periodic[k])
                            r2 += d * d
                        if r2 < H2:
                            out_i.append(i)
                            out_j.append(j)
    return np.array(out_i, dtype=np.int64), np.array(out_j, dtype=np.int64)
