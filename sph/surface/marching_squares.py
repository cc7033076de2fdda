"""Marching squares over a quadtree HistoPyramid (2D free-surface lines).

Algorithms: marching squares, the 2D analogue of Lorensen & Cline 1987 (table ``lut.SQ_*``);
quadtree HistoPyramid of Dyken et al., Computer Graphics Forum 27(8), 2008: the 2D base
(nx-1, ny-1, 1) goes through the same 3D pyramid code, whose third axis then has one element, so
every level sums 2x2 children.  Vertices: ``x = x0 + t (x1 - x0)``, ``t = (iso - f0)/(f1 - f0)``
on each crossing edge; welded ids = rank of the owner node in the edge pyramid (see
``marching_cubes.py``).  Segments run counter-clockwise around the inside (``f >= iso``).
Hand-written rather than VTK: the HistoPyramid is the point of this package.
"""
import numpy as np
from numba import njit, prange

from .classify import classify_2d
from .grid import check_grid_bytes
from .histopyramid import HistoPyramid, advance, descend, rank
from .lut import EDGE_COUNT, SQ_EDGE_AXIS, SQ_EDGE_ORIGIN, SQ_SEG_COUNT, SQ_SEG_TABLE
from .marching_cubes import CHUNK, _as_field, _vec


@njit(inline="always")
def _vertex2(f, iso, i, j, axis, sp, org, pts, o):
    i1, j1 = i + (axis == 0), j + (axis == 1)
    f0 = f[i, j]
    t = (iso - f0) / (f[i1, j1] - f0)
    pts[o, 0] = org[0] + sp[0] * (i + (t if axis == 0 else 0.0))
    pts[o, 1] = org[1] + sp[1] * (j + (t if axis == 1 else 0.0))


@njit(parallel=True, cache=True)
def _emit_soup2(f, iso, sp, org, total, pts, base, lut, flat, off, shapes, L):
    for s in prange(total):   # the textbook traversal: one top-down walk per segment
        node = np.empty((L + 1, 3), dtype=np.int64)
        cur = np.empty(L + 1, dtype=np.int64)
        loc = descend(s, node, cur, base, lut, flat, off, shapes, L)
        i, j = node[0, 0], node[0, 1]
        case = base[i, j, 0]
        for v in range(2):
            e = SQ_SEG_TABLE[case, 2 * loc + v]
            _vertex2(f, iso, i + SQ_EDGE_ORIGIN[e, 0], j + SQ_EDGE_ORIGIN[e, 1], SQ_EDGE_AXIS[e],
                     sp, org, pts, 2 * s + v)


@njit(parallel=True, cache=True)
def _emit_vertices2(f, iso, sp, org, total, pts, base, lut, flat, off, shapes, L):
    nchunk = (total + CHUNK - 1) // CHUNK
    for ci in prange(nchunk):
        k0 = ci * CHUNK
        k1 = min(total, k0 + CHUNK)
        node = np.empty((L + 1, 3), dtype=np.int64)
        cur = np.empty(L + 1, dtype=np.int64)
        loc = descend(k0, node, cur, base, lut, flat, off, shapes, L)
        t = k0
        while True:
            i, j = node[0, 0], node[0, 1]
            m = base[i, j, 0]
            r = 0
            for axis in range(2):
                if (m >> axis) & 1:
                    if r >= loc and t < k1:
                        _vertex2(f, iso, i, j, axis, sp, org, pts, t)
                        t += 1
                    r += 1
            if t >= k1:
                break
            advance(node, cur, base, lut, flat, off, shapes, L)
            loc = 0


@njit(parallel=True, cache=True)
def _emit_lines2(total, lines, base, lut, flat, off, shapes, L, ebase, elut, eflat, eoff, eshapes, eL):
    for s in prange(total):
        node = np.empty((L + 1, 3), dtype=np.int64)
        cur = np.empty(L + 1, dtype=np.int64)
        loc = descend(s, node, cur, base, lut, flat, off, shapes, L)
        i, j = node[0, 0], node[0, 1]
        case = base[i, j, 0]
        for v in range(2):
            e = SQ_SEG_TABLE[case, 2 * loc + v]
            a, b, ax = i + SQ_EDGE_ORIGIN[e, 0], j + SQ_EDGE_ORIGIN[e, 1], SQ_EDGE_AXIS[e]
            lines[s, v] = (rank(a, b, 0, ebase, elut, eflat, eoff, eshapes, eL)
                           + elut[ebase[a, b, 0] & ((1 << ax) - 1)])


def marching_squares(field, iso=0.0, spacing=1.0, origin=0.0, weld=True, max_bytes=None):
    """Iso-line of a 2D ``field`` (nx, ny): returns ``verts`` (nv, 2) float32, ``lines`` (ns, 2) int32.

    Node (i, j) is at ``origin + spacing * (i, j)``; inside is ``field >= iso``; segments are
    oriented counter-clockwise around the inside.  ``weld=False`` gives a segment soup.
    """
    f = _as_field(field, 2)
    sp, org = _vec(spacing, 2, "spacing"), _vec(origin, 2, "origin")
    check_grid_bytes(f.shape, include_field=False, max_bytes=max_bytes)
    if min(f.shape) < 2:
        return np.zeros((0, 2), np.float32), np.zeros((0, 2), np.int32)
    iso = f.dtype.type(iso)
    cases = np.empty((f.shape[0] - 1, f.shape[1] - 1, 1), dtype=np.uint8)
    emask = np.empty(f.shape + (1,), dtype=np.uint8)
    classify_2d(f, iso, cases, emask)
    seg = HistoPyramid(cases, SQ_SEG_COUNT)
    if seg.total == 0:
        return np.zeros((0, 2), np.float32), np.zeros((0, 2), np.int32)
    if not weld:
        pts = np.empty((2 * seg.total, 2), dtype=np.float32)
        _emit_soup2(f, iso, sp, org, seg.total, pts, *seg.args())
        return pts, np.arange(2 * seg.total, dtype=np.int32).reshape(-1, 2)
    edg = HistoPyramid(emask, EDGE_COUNT)
    pts = np.empty((edg.total, 2), dtype=np.float32)
    _emit_vertices2(f, iso, sp, org, edg.total, pts, *edg.args())
    lines = np.empty((seg.total, 2), dtype=np.int32)
    _emit_lines2(seg.total, lines, *seg.args(), *edg.args())
    return pts, lines
