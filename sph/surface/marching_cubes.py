"""Marching cubes over HistoPyramids (Numba), plus a naive per-cell oracle.

Algorithms: W. E. Lorensen & H. E. Cline, "Marching cubes", SIGGRAPH 1987 (case tables in
``lut.py``); C. Dyken et al., "High-speed marching cubes using HistoPyramids", Computer Graphics
Forum 27(8), 2008 (stream compaction/expansion in ``histopyramid.py``).

Pipeline of :func:`marching_cubes` (all passes prange over x-planes, rows along the contiguous
axis 2; see ``classify.py`` and the row-pyramid notes in ``histopyramid.py``):

1. ``pack_signs_3d``: node signs ``f >= iso`` packed 64 per uint64 word (the only full read
   of the field).  ``count_cells_3d``: active cells (not case 0/255) found 64 at a time with
   word operations; triangle counts of the active cells (the base level, ``TRI_COUNT[case]``)
   summed per 64-cell word (level 1, uint16) and per cell row (level 2); crossing edges per
   node row and axis (levels 1/2 of the vertex pyramid) by popcount.
2. Quadtree levels over the row counts up to the totals, which size the outputs exactly; an
   exclusive prefix (down-sweep) gives each row's first output: stream compaction with the
   pyramid.  ``tri_descend``/``soup_by_walk`` keep the per-output top-down walk (tests).
3. Vertices: each node row writes its crossing x-, y-, z-edges (in k order) from its offset,
   ``x = x0 + t (x1 - x0)`` with ``t = (iso - f0) / (f1 - f0)``.  Normals: the field gradient by
   central differences (one-sided on the border) at both edge ends, interpolated with the same
   t, ``n = -grad f / |grad f|`` (points to lower values).
4. Welded mesh: vertex id of edge (node row, axis, k) = offset of (row, axis) in the vertex
   pyramid + popcount of that row's crossing word below k (a bit-level rank); each cell row
   walks its active cells and writes its triangles from its offset.  Every vertex is made once,
   and triangles index them: no hashing, sorting or atomics.  The soup (``weld=False``) is the
   same walk writing 3 vertices per triangle.

Thread chunks are contiguous ranges of x-planes with about equal output; the output positions
come from the pyramid only, so the result is bit-identical for any thread count (tested).
Hand-written rather than VTK: the HistoPyramid is the point of this package (VTK's filters are
used only as references in the tests and the benchmark).
"""
import time

import numba
import numpy as np
from numba import njit, prange

from ._bits import ctz, popc
from .classify import U0, U1, cell_case, count_cells_3d, lowmask, pack_signs_3d, shifted
from .grid import alloc, check_grid_bytes
from .histopyramid import RowPyramids, tri_descend
# the tables are frozen into the cached machine code, and Numba's cache keys on this file, not lut.py: a change
# of the tables needs a change here (session 26: the fan starts of 20 cases)
from .lut import EDGE_AXIS, EDGE_ORIGIN, TRI_COUNT, TRI_TABLE

CHUNK = 4096  # outputs per traversal chunk (one top-down walk per chunk, then advance)


@njit(inline="always")
def _dfdx(f, i, j, k, axis):
    """Derivative of f along ``axis`` at node (i, j, k), in index units."""
    n = f.shape[axis]
    p = (i, j, k)[axis]
    if axis == 0:
        lo, hi = max(i - 1, 0), min(i + 1, n - 1)
        return (f[hi, j, k] - f[lo, j, k]) / (hi - lo)
    if axis == 1:
        lo, hi = max(j - 1, 0), min(j + 1, n - 1)
        return (f[i, hi, k] - f[i, lo, k]) / (hi - lo)
    lo, hi = max(k - 1, 0), min(k + 1, n - 1)
    return (f[i, j, hi] - f[i, j, lo]) / (hi - lo) + 0 * p


@njit(inline="always")
def _edge_vertex(f, iso, i, j, k, axis, sp, org, pts, nrm, o, want_normals):
    """Write the vertex (and normal) on the ``axis``-edge of node (i, j, k) into row ``o``."""
    i1, j1, k1 = i + (axis == 0), j + (axis == 1), k + (axis == 2)
    f0 = f[i, j, k]
    f1 = f[i1, j1, k1]
    t = (iso - f0) / (f1 - f0)
    pts[o, 0] = org[0] + sp[0] * (i + (t if axis == 0 else 0.0))
    pts[o, 1] = org[1] + sp[1] * (j + (t if axis == 1 else 0.0))
    pts[o, 2] = org[2] + sp[2] * (k + (t if axis == 2 else 0.0))
    if want_normals:
        gx = ((1 - t) * _dfdx(f, i, j, k, 0) + t * _dfdx(f, i1, j1, k1, 0)) / sp[0]
        gy = ((1 - t) * _dfdx(f, i, j, k, 1) + t * _dfdx(f, i1, j1, k1, 1)) / sp[1]
        gz = ((1 - t) * _dfdx(f, i, j, k, 2) + t * _dfdx(f, i1, j1, k1, 2)) / sp[2]
        g = np.sqrt(gx * gx + gy * gy + gz * gz)
        s = -1.0 / g if g > 0 else 0.0
        nrm[o, 0] = gx * s
        nrm[o, 1] = gy * s
        nrm[o, 2] = gz * s


EDGE_SLOT = np.array([0, 1, 2, 3, 0, 1, 2, 3, 4, 5, 6, 7], dtype=np.int64)
EDGE_DK = np.array([0, 0, 0, 0, 1, 1, 1, 1, 0, 0, 0, 0], dtype=np.int64)


@njit(inline="always")
def _case_at(bits, nz, i, j, k):
    """Case of cell (i, j, k) from the packed signs (used by the per-triangle walk)."""
    w = k >> 6
    t = np.uint64(k & 63)
    return cell_case(bits[i, j, w], bits[i + 1, j, w], bits[i + 1, j + 1, w], bits[i, j + 1, w],
                     shifted(bits, i, j, w), shifted(bits, i + 1, j, w),
                     shifted(bits, i + 1, j + 1, w), shifted(bits, i, j + 1, w), t)


@njit(parallel=True, cache=True)
def _emit_soup(f, iso, sp, org, pts, nrm, want_normals, bits, nz, rows, tpre, bounds):
    """Triangle soup by row compaction: cell row (i, j) writes triangles tpre[i, j] + 0, 1, ..."""
    nx, ny, nw = bits.shape[0], bits.shape[1], bits.shape[2] - 1
    for ci in prange(len(bounds) - 1):
        for i in range(bounds[ci], bounds[ci + 1]):
            for j in range(ny - 1):
                if rows[i, j] == 0:
                    continue
                tt = tpre[i, j]
                for w in range(nw):
                    r0, r1, r2, r3 = bits[i, j, w], bits[i + 1, j, w], bits[i + 1, j + 1, w], bits[i, j + 1, w]
                    h0, h1 = shifted(bits, i, j, w), shifted(bits, i + 1, j, w)
                    h2, h3 = shifted(bits, i + 1, j + 1, w), shifted(bits, i, j + 1, w)
                    act = ((r0 | r1 | r2 | r3 | h0 | h1 | h2 | h3)
                           & ~(r0 & r1 & r2 & r3 & h0 & h1 & h2 & h3) & lowmask(nz - 1 - 64 * w))
                    while act != U0:
                        t = ctz(act)
                        k = 64 * w + np.int64(t)
                        case = cell_case(r0, r1, r2, r3, h0, h1, h2, h3, t)
                        for tl in range(TRI_COUNT[case]):
                            for v in range(3):
                                e = TRI_TABLE[case, 3 * tl + v]
                                _edge_vertex(f, iso, i + EDGE_ORIGIN[e, 0], j + EDGE_ORIGIN[e, 1],
                                             k + EDGE_ORIGIN[e, 2], EDGE_AXIS[e], sp, org, pts, nrm,
                                             3 * tt + v, want_normals)
                            tt += 1
                        act &= act - U1


@njit(parallel=True, cache=True)
def _emit_soup_walk(f, iso, sp, org, total, pts, nrm, want_normals, bits, nz, wcnt, flat, off, shapes):
    """Triangle soup with one independent top-down pyramid walk per triangle (reference)."""
    for q in prange(total):
        i, j, k, loc = tri_descend(q, bits, nz, wcnt, flat, off, shapes, TRI_COUNT)
        case = _case_at(bits, nz, i, j, k)
        for v in range(3):
            e = TRI_TABLE[case, 3 * loc + v]
            _edge_vertex(f, iso, i + EDGE_ORIGIN[e, 0], j + EDGE_ORIGIN[e, 1], k + EDGE_ORIGIN[e, 2],
                         EDGE_AXIS[e], sp, org, pts, nrm, 3 * q + v, want_normals)


@njit(inline="always")
def _row_vertices(f, iso, sp, org, pts, nrm, want_normals, bits, nz, i, j, axis, o):
    """Vertices on the ``axis``-edges of node row (i, j) in k order from id ``o``; returns next id.
    Called with a literal ``axis`` so that each copy is specialised after inlining."""
    for w in range(bits.shape[2] - 1):
        if axis == 0:
            x = bits[i, j, w] ^ bits[i + 1, j, w]
        elif axis == 1:
            x = bits[i, j, w] ^ bits[i, j + 1, w]
        else:
            x = (bits[i, j, w] ^ shifted(bits, i, j, w)) & lowmask(nz - 1 - 64 * w)
        while x != U0:
            k = 64 * w + np.int64(ctz(x))
            _edge_vertex(f, iso, i, j, k, axis, sp, org, pts, nrm, o, want_normals)
            o += 1
            x &= x - U1
    return o


@njit(parallel=True, cache=True)
def _emit_vertices(f, iso, sp, org, pts, nrm, want_normals, bits, nz, ecnt, epre, bounds):
    """One vertex per crossing edge; node row (i, j) writes x-, then y-, then z-edges from epre[i, j]."""
    nx, ny, nw = bits.shape[0], bits.shape[1], bits.shape[2] - 1
    for ci in prange(len(bounds) - 1):
        for i in range(bounds[ci], bounds[ci + 1]):
            for j in range(ny):
                o = epre[i, j]
                if ecnt[i, j, 0]:
                    o = _row_vertices(f, iso, sp, org, pts, nrm, want_normals, bits, nz, i, j, 0, o)
                if ecnt[i, j, 1]:
                    o = _row_vertices(f, iso, sp, org, pts, nrm, want_normals, bits, nz, i, j, 1, o)
                if ecnt[i, j, 2]:
                    o = _row_vertices(f, iso, sp, org, pts, nrm, want_normals, bits, nz, i, j, 2, o)


@njit(parallel=True, cache=True)
def _emit_faces(faces, bits, nz, rows, tpre, ecnt, epre, bounds):
    """Welded triangles by row compaction.  Vertex id of edge (node row, axis, k) = offset of that
    (row, axis) in the vertex pyramid + popcount of its crossing word below k (a bit-level rank)."""
    nx, ny, nw = bits.shape[0], bits.shape[1], bits.shape[2] - 1
    for ci in prange(len(bounds) - 1):
        sw = np.empty(8, dtype=np.uint64)
        run = np.empty(8, dtype=np.int64)
        for i in range(bounds[ci], bounds[ci + 1]):
            for j in range(ny - 1):
                if rows[i, j] == 0:
                    continue
                tt = tpre[i, j]
                # slots: x-edges of rows (i,j) / (i,j+1), y-edges of (i+1,j) / (i,j), z-edges of
                # r0..r3; edges 0-3 at k, 4-7 the same slots at k+1, 8-11 the z slots
                run[0] = epre[i, j]
                run[1] = epre[i + 1, j] + ecnt[i + 1, j, 0]
                run[2] = epre[i, j + 1]
                run[3] = epre[i, j] + ecnt[i, j, 0]
                run[4] = epre[i, j] + ecnt[i, j, 0] + ecnt[i, j, 1]
                run[5] = epre[i + 1, j] + ecnt[i + 1, j, 0] + ecnt[i + 1, j, 1]
                run[6] = epre[i + 1, j + 1] + ecnt[i + 1, j + 1, 0] + ecnt[i + 1, j + 1, 1]
                run[7] = epre[i, j + 1] + ecnt[i, j + 1, 0] + ecnt[i, j + 1, 1]
                for w in range(nw):
                    cm = lowmask(nz - 1 - 64 * w)
                    r0, r1, r2, r3 = bits[i, j, w], bits[i + 1, j, w], bits[i + 1, j + 1, w], bits[i, j + 1, w]
                    h0, h1 = shifted(bits, i, j, w), shifted(bits, i + 1, j, w)
                    h2, h3 = shifted(bits, i + 1, j + 1, w), shifted(bits, i, j + 1, w)
                    act = ((r0 | r1 | r2 | r3 | h0 | h1 | h2 | h3)
                           & ~(r0 & r1 & r2 & r3 & h0 & h1 & h2 & h3) & cm)
                    sw[0] = r0 ^ r1
                    sw[1] = r1 ^ r2
                    sw[2] = r3 ^ r2
                    sw[3] = r0 ^ r3
                    sw[4] = (r0 ^ h0) & cm
                    sw[5] = (r1 ^ h1) & cm
                    sw[6] = (r2 ^ h2) & cm
                    sw[7] = (r3 ^ h3) & cm
                    while act != U0:
                        t = ctz(act)
                        below = (U1 << t) - U1
                        case = cell_case(r0, r1, r2, r3, h0, h1, h2, h3, t)
                        for tl in range(TRI_COUNT[case]):
                            for v in range(3):
                                e = TRI_TABLE[case, 3 * tl + v]
                                s = EDGE_SLOT[e]
                                x = sw[s]
                                vid = run[s] + np.int64(popc(x & below))
                                if EDGE_DK[e]:
                                    vid += np.int64((x >> t) & U1)
                                faces[tt, v] = vid
                            tt += 1
                        act &= act - U1
                    for s in range(8):
                        run[s] += np.int64(popc(sw[s]))


def _plane_chunks(work, nchunks):
    """Split planes 0..len(work) into ``nchunks`` contiguous ranges of about equal work."""
    cum = np.concatenate([[0], np.cumsum(work, dtype=np.float64)])
    cuts = np.searchsorted(cum, np.linspace(0.0, cum[-1], nchunks + 1)[1:-1])
    return np.unique(np.concatenate([[0], cuts, [len(work)]])).astype(np.int64)


@njit(cache=True)
def marching_cubes_naive(f, iso, sp, org):
    """Reference oracle: serial loop over all cells in C order, triangle soup (n, 3, 3)."""
    nx, ny, nz = f.shape
    cases = np.zeros((max(nx - 1, 0), max(ny - 1, 0), max(nz - 1, 0)), dtype=np.uint8)
    n = 0
    for i in range(nx - 1):
        for j in range(ny - 1):
            for k in range(nz - 1):
                c = 0
                for q in range(8):
                    a, b, d = (0, 1, 1, 0, 0, 1, 1, 0)[q], (0, 0, 1, 1, 0, 0, 1, 1)[q], (0, 0, 0, 0, 1, 1, 1, 1)[q]
                    if f[i + a, j + b, k + d] >= iso:
                        c |= 1 << q
                cases[i, j, k] = c
                n += TRI_COUNT[c]
    pts = np.empty((3 * n, 3), dtype=np.float64)
    nrm = np.empty((1, 3), dtype=np.float64)
    t = 0
    for i in range(nx - 1):
        for j in range(ny - 1):
            for k in range(nz - 1):
                c = cases[i, j, k]
                for tl in range(TRI_COUNT[c]):
                    for v in range(3):
                        e = TRI_TABLE[c, 3 * tl + v]
                        _edge_vertex(f, iso, i + EDGE_ORIGIN[e, 0], j + EDGE_ORIGIN[e, 1], k + EDGE_ORIGIN[e, 2],
                                     EDGE_AXIS[e], sp, org, pts, nrm, 3 * t + v, False)
                    t += 1
    return pts.reshape(n, 3, 3)


def _as_field(field, ndim):
    f = np.asarray(field)
    if f.ndim != ndim:
        raise ValueError("expected a %dD field, got shape %s" % (ndim, f.shape))
    if f.dtype not in (np.float32, np.float64):
        f = f.astype(np.float64)
    return np.ascontiguousarray(f)


def _vec(v, n, name):
    a = np.broadcast_to(np.asarray(v, dtype=np.float64), (n,)).copy()
    if name == "spacing" and np.any(a <= 0):
        raise ValueError("spacing must be positive, got %s" % (a,))
    return a


def marching_cubes(field, iso=0.0, spacing=1.0, origin=0.0, weld=True, normals=True, max_bytes=None):
    """Iso-surface of ``field`` at ``iso`` by HistoPyramid marching cubes.

    Parameters
    ----------
    field : (nx, ny, nz) array, node values; node (i, j, k) is at ``origin + spacing * (i, j, k)``.
    iso : float, iso level; the inside is ``field >= iso``.
    spacing, origin : float or 3 floats (length units).
    weld : bool, share vertices between triangles (indexed, closed mesh) or emit a soup.
    normals : bool, compute vertex normals from the field gradient (else ``None``).
    max_bytes : int, memory limit for the grid check (see ``grid.check_grid_bytes``).

    Returns
    -------
    verts : (nv, 3) float32, faces : (nt, 3) int32 (counter-clockwise seen from outside),
    vnormals : (nv, 3) float32 or None.
    """
    f = _as_field(field, 3)
    sp, org = _vec(spacing, 3, "spacing"), _vec(origin, 3, "origin")
    check_grid_bytes(f.shape, include_field=False, max_bytes=max_bytes)
    empty = (np.zeros((0, 3), np.float32), np.zeros((0, 3), np.int32),
             np.zeros((0, 3), np.float32) if normals else None)
    if min(f.shape) < 2:
        return empty
    iso = f.dtype.type(iso)
    tick = _Stages()
    hp = classify_packed(f, iso, tick)
    if hp.ntri == 0:
        return empty
    tpre = hp.tri.prefix()
    nch = 4 * numba.get_num_threads()
    nx, ny, nw = hp.bits.shape[0], hp.bits.shape[1], hp.bits.shape[2] - 1
    cbounds = _plane_chunks(hp.rows.sum(axis=1) + ny * nw / 8.0, nch)
    if not weld:
        pts = alloc((3 * hp.ntri, 3), np.float32)
        nrm = alloc((3 * hp.ntri if normals else 1, 3), np.float32)
        tick("prefix + chunks")
        _emit_soup(f, iso, sp, org, pts, nrm, normals, hp.bits, hp.nz, hp.rows, tpre, cbounds)
        faces = np.arange(3 * hp.ntri, dtype=np.int32).reshape(-1, 3)
        tick("soup")
        return pts, faces, (nrm if normals else None)
    epre = hp.edg.prefix()
    pts = alloc((hp.nvert, 3), np.float32)
    nrm = alloc((hp.nvert if normals else 1, 3), np.float32)
    vbounds = _plane_chunks(hp.erows.sum(axis=1) + ny * nw / 8.0, nch)
    tick("prefix + chunks")
    _emit_vertices(f, iso, sp, org, pts, nrm, normals, hp.bits, hp.nz, hp.ecnt, epre, vbounds)
    tick("vertices + normals")
    faces = alloc((hp.ntri, 3), np.int32)
    _emit_faces(faces, hp.bits, hp.nz, hp.rows, tpre, hp.ecnt, epre, cbounds)
    tick("faces (welded)")
    return pts, faces, (nrm if normals else None)


#: set to a dict to record per-stage wall times (seconds) of the last ``marching_cubes`` call
STAGE_TIMES = None


class _Stages:
    """Stage timer for ``STAGE_TIMES`` (no-op unless it is a dict)."""

    def __init__(self):
        self.on = isinstance(STAGE_TIMES, dict)
        if self.on:
            STAGE_TIMES.clear()
            self.t = time.perf_counter()

    def __call__(self, name):
        if self.on:
            t = time.perf_counter()
            STAGE_TIMES[name] = STAGE_TIMES.get(name, 0.0) + t - self.t
            self.t = t


def classify_packed(f, iso, tick=None):
    """Packed signs, levels 1-2 of both pyramids and their quadtrees (``RowPyramids``)."""
    tick = tick or (lambda name: None)
    nx, ny, nz = f.shape
    nw = (nz + 63) // 64
    bits = alloc((nx, ny, nw + 1), np.uint64)          # + one zero word per row
    pack_signs_3d(f, iso, bits)
    tick("pack signs")
    wcnt = alloc((nx - 1, ny - 1, nw), np.uint16)
    rows = alloc((nx - 1, ny - 1), np.int32)
    ecnt = alloc((nx, ny, 3), np.int32)
    erows = alloc((nx, ny), np.int32)
    count_cells_3d(bits, nz, TRI_COUNT, wcnt, rows, ecnt, erows)
    tick("count cells + edges")
    hp = RowPyramids(bits, nz, wcnt, rows, ecnt, erows)
    tick("quadtree levels")
    return hp


def soup_by_walk(field, iso, spacing=1.0, origin=0.0, normals=True):
    """Triangle soup with one top-down pyramid walk per triangle (reference for the tests)."""
    f = _as_field(field, 3)
    sp, org = _vec(spacing, 3, "spacing"), _vec(origin, 3, "origin")
    iso = f.dtype.type(iso)
    hp = classify_packed(f, iso)
    pts = np.empty((3 * hp.ntri, 3), dtype=np.float32)
    nrm = np.empty((3 * hp.ntri if normals else 1, 3), dtype=np.float32)
    if hp.ntri:
        _emit_soup_walk(f, iso, sp, org, hp.ntri, pts, nrm, normals, *hp.tri_args())
    return pts, (nrm if normals else None)
