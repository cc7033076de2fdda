"""Marching cubes over HistoPyramids (Numba), plus a naive per-cell oracle.

Algorithms: W. E. Lorensen & H. E. Cline, "Marching cubes", SIGGRAPH 1987 (case tables in
``lut.py``); C. Dyken et al., "High-speed marching cubes using HistoPyramids", Computer Graphics
Forum 27(8), 2008 (stream compaction/expansion in ``histopyramid.py``).

Pipeline of :func:`marching_cubes`:

1. ``classify_3d``: case per cell and crossing-edge mask per node (one pass over the field).
2. Triangle pyramid over the cases (count = ``TRI_COUNT[case]``); for a welded mesh also an
   edge pyramid over the node masks (count = number of crossing edges owned by the node).
   The top elements give the exact numbers of triangles and vertices; outputs are allocated once.
3. Vertices: per output (prange over chunks) walk the pyramid to its cell/node and local index
   and interpolate on the edge, ``x = x0 + t (x1 - x0)`` with ``t = (iso - f0) / (f1 - f0)``.
   Normals: the field gradient by central differences (one-sided on the border) at both edge
   ends, interpolated with the same t, ``n = -grad f / |grad f|`` (points to lower values).
4. Welded mesh: vertex id of global edge (node, axis) = rank of the node in the edge pyramid +
   crossing edges of lower axis at that node (rank = level-1 offset from a down-sweep of the
   pyramid + at most 7 sibling counts), so vertices shared by neighbouring cells are
   emitted once and triangles index them; no hashing, sorting or atomics.

Output order is deterministic (pyramid order), independent of the thread count.
Hand-written rather than VTK: the HistoPyramid is the point of this package (VTK's filters are
used only as references in the tests and the benchmark).
"""
import numpy as np
from numba import njit, prange

from .classify import classify_3d
from .grid import check_grid_bytes
from .histopyramid import HistoPyramid, advance, descend, rank1
from .lut import EDGE_AXIS, EDGE_COUNT, EDGE_ORIGIN, TRI_COUNT, TRI_TABLE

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


@njit(parallel=True, cache=True)
def _emit_soup(f, iso, sp, org, total, pts, nrm, want_normals, base, lut, flat, off, shapes, L):
    nchunk = (total + CHUNK - 1) // CHUNK
    for ci in prange(nchunk):
        k0 = ci * CHUNK
        k1 = min(total, k0 + CHUNK)
        node = np.empty((L + 1, 3), dtype=np.int64)
        cur = np.empty(L + 1, dtype=np.int64)
        loc = descend(k0, node, cur, base, lut, flat, off, shapes, L)
        t = k0
        while True:
            i, j, k = node[0, 0], node[0, 1], node[0, 2]
            case = base[i, j, k]
            for tl in range(loc, TRI_COUNT[case]):
                if t >= k1:
                    break
                for v in range(3):
                    e = TRI_TABLE[case, 3 * tl + v]
                    _edge_vertex(f, iso, i + EDGE_ORIGIN[e, 0], j + EDGE_ORIGIN[e, 1], k + EDGE_ORIGIN[e, 2],
                                 EDGE_AXIS[e], sp, org, pts, nrm, 3 * t + v, want_normals)
                t += 1
            if t >= k1:
                break
            advance(node, cur, base, lut, flat, off, shapes, L)
            loc = 0


@njit(parallel=True, cache=True)
def _emit_vertices(f, iso, sp, org, total, pts, nrm, want_normals, base, lut, flat, off, shapes, L):
    """One vertex per crossing edge, in edge-pyramid order (base = node edge masks)."""
    nchunk = (total + CHUNK - 1) // CHUNK
    for ci in prange(nchunk):
        k0 = ci * CHUNK
        k1 = min(total, k0 + CHUNK)
        node = np.empty((L + 1, 3), dtype=np.int64)
        cur = np.empty(L + 1, dtype=np.int64)
        loc = descend(k0, node, cur, base, lut, flat, off, shapes, L)
        t = k0
        while True:
            i, j, k = node[0, 0], node[0, 1], node[0, 2]
            m = base[i, j, k]
            r = 0
            for axis in range(3):
                if (m >> axis) & 1:
                    if r >= loc and t < k1:
                        _edge_vertex(f, iso, i, j, k, axis, sp, org, pts, nrm, t, want_normals)
                        t += 1
                    r += 1
            if t >= k1:
                break
            advance(node, cur, base, lut, flat, off, shapes, L)
            loc = 0


@njit(parallel=True, cache=True)
def _emit_indexed(total, faces, base, lut, flat, off, shapes, L,
                  ebase, elut, eflat, eoff, eshapes, eL, epre):
    """Triangles as vertex ids: id(edge) = rank(owner node) + lower-axis crossings at that node."""
    nchunk = (total + CHUNK - 1) // CHUNK
    for ci in prange(nchunk):
        k0 = ci * CHUNK
        k1 = min(total, k0 + CHUNK)
        node = np.empty((L + 1, 3), dtype=np.int64)
        cur = np.empty(L + 1, dtype=np.int64)
        cache = np.empty(12, dtype=np.int64)
        loc = descend(k0, node, cur, base, lut, flat, off, shapes, L)
        t = k0
        while True:
            i, j, k = node[0, 0], node[0, 1], node[0, 2]
            case = base[i, j, k]
            cache[:] = -1
            for tl in range(loc, TRI_COUNT[case]):
                if t >= k1:
                    break
                for v in range(3):
                    e = TRI_TABLE[case, 3 * tl + v]
                    if cache[e] < 0:
                        a = i + EDGE_ORIGIN[e, 0]
                        b = j + EDGE_ORIGIN[e, 1]
                        c = k + EDGE_ORIGIN[e, 2]
                        ax = EDGE_AXIS[e]
                        cache[e] = (rank1(a, b, c, epre, ebase, elut, eoff, eshapes)
                                    + elut[ebase[a, b, c] & ((1 << ax) - 1)])
                    faces[t, v] = cache[e]
                t += 1
            if t >= k1:
                break
            advance(node, cur, base, lut, flat, off, shapes, L)
            loc = 0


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
    cases = np.empty(tuple(s - 1 for s in f.shape), dtype=np.uint8)
    emask = np.empty(f.shape, dtype=np.uint8)
    tri1 = np.empty(HistoPyramid.level1_shape(cases.shape), dtype=np.int32)
    edge1 = np.empty(HistoPyramid.level1_shape(emask.shape), dtype=np.int32)
    classify_3d(f, iso, cases, emask, tri1, edge1, TRI_COUNT, EDGE_COUNT)
    tri = HistoPyramid(cases, TRI_COUNT, tri1)
    if tri.total == 0:
        return empty
    if not weld:
        pts = np.empty((3 * tri.total, 3), dtype=np.float32)
        nrm = np.empty((3 * tri.total if normals else 1, 3), dtype=np.float32)
        _emit_soup(f, iso, sp, org, tri.total, pts, nrm, normals, *tri.args())
        faces = np.arange(3 * tri.total, dtype=np.int32).reshape(-1, 3)
        return pts, faces, (nrm if normals else None)
    edg = HistoPyramid(emask, EDGE_COUNT, edge1)
    pts = np.empty((edg.total, 3), dtype=np.float32)
    nrm = np.empty((edg.total if normals else 1, 3), dtype=np.float32)
    _emit_vertices(f, iso, sp, org, edg.total, pts, nrm, normals, *edg.args())
    faces = np.empty((tri.total, 3), dtype=np.int32)
    _emit_indexed(tri.total, faces, *tri.args(), *edg.args(), edg.prefix_level1())
    return pts, faces, (nrm if normals else None)
