"""Cell classification: marching-cubes case per cell and crossing-edge mask per node.

Algorithm: Lorensen & Cline 1987 (case index from corner signs); this is the base level of the
HistoPyramid of Dyken, Ziegler, Theobalt & Seidel, "High-speed marching cubes using
HistoPyramids", Computer Graphics Forum 27(8), 2008.  Conventions (bit order, inside = ``f >= iso``)
are documented in ``lut.py``.  Hand-written rather than VTK: the HistoPyramid needs these arrays.

One fused pass over the field writes

* ``cases[i, j, k]`` (uint8, one per cell): ``sum((f[corner_c] >= iso) << c)``;
* ``emask[i, j, k]`` (uint8, one per node): bit a (a = 0, 1, 2) set when the edge from node
  ``(i, j, k)`` to its +a neighbour has corners of different sign.  The welded mesh has one vertex
  per set bit (the global edge id is (node, axis)).

Each cell row along k reads only the 4 new corner values at k+1 and reuses the 4 at k; the
first pyramid reduction (2x2x2 sums) is accumulated in the same pass.  (``classify_3d`` is the
dense reference classification, kept for the generic pyramid and the tests.)

**Packed classification** (used by ``marching_cubes``): ``pack_signs_3d`` stores the signs
``f >= iso`` of each node x-row (axis 2, contiguous) as uint64 words, bit ``k % 64`` of word
``k // 64`` (one streaming pass over the field, the only pass that reads all of it).
``count_cells_3d`` then works on 64 cells at a time: with the 4 node rows of a cell row
(``r0`` = (i, j), ``r1`` = (i+1, j), ``r2`` = (i+1, j+1), ``r3`` = (i, j+1), corners 0-3 of
``lut.CORNERS``) and the same rows shifted by one node (corners 4-7), a cell is *active*
(neither case 0 nor 255) where ``OR`` of the 8 words is set and ``AND`` is not.  Only active
cells are visited (count trailing zeros); their case gives ``TRI_COUNT`` -- the base level of
the triangle HistoPyramid -- summed into uint16 counts per 64-cell word (level 1) and int32
counts per cell row (level 2).  Crossing edges per node row and axis are popcounts of
``r0 ^ r1`` (x), ``r0 ^ r3`` (y) and ``r0 ^ (r0 >> 1)`` (z): the base and level 1 of the edge
(vertex) pyramid.  Empty regions therefore cost one word operation per 64 cells, which is what
makes the pass cheap (the same effect as the row trimming of flying edges).
"""
import numpy as np
from numba import njit, prange

from ._bits import ctz, popc

U0 = np.uint64(0)
U1 = np.uint64(1)
ALL = np.uint64(0xFFFFFFFFFFFFFFFF)
MAGIC = np.uint64(0x0102040810204080)   # 8 bytes of 0/1 -> 8 bits (byte q -> bit q)


@njit(inline="always")
def lowmask(n):
    """uint64 with the lowest ``n`` bits set (n may be <= 0 or >= 64)."""
    if n >= 64:
        return ALL
    if n <= 0:
        return U0
    return (U1 << np.uint64(n)) - U1


@njit(inline="always")
def shifted(bits, i, j, w):
    """Signs of nodes k+1 for the 64 positions of word ``w`` (bit 63 from the next word; every
    row has one extra zero word at the end, so no bounds test is needed)."""
    return (bits[i, j, w] >> U1) | (bits[i, j, w + 1] << np.uint64(63))


@njit(inline="always")
def cell_case(r0, r1, r2, r3, h0, h1, h2, h3, t):
    """Case index of the cell at bit ``t`` from the 4 node-row words and their shifted words."""
    c = ((r0 >> t) & U1) | (((r1 >> t) & U1) << U1) | (((r2 >> t) & U1) << np.uint64(2)) \
        | (((r3 >> t) & U1) << np.uint64(3)) | (((h0 >> t) & U1) << np.uint64(4)) \
        | (((h1 >> t) & U1) << np.uint64(5)) | (((h2 >> t) & U1) << np.uint64(6)) \
        | (((h3 >> t) & U1) << np.uint64(7))
    return np.int64(c)


@njit(parallel=True, cache=True)
def pack_signs_3d(f, iso, bits):
    """``bits[i, j, w]`` bit q = ``f[i, j, 64 w + q] >= iso``; padding bits and the extra last
    word of each row (``bits.shape[2] = ceil(nz / 64) + 1``) are 0."""
    nx, ny, nz = f.shape
    nw = bits.shape[2] - 1
    for i in prange(nx):
        buf = np.zeros(nw * 64, dtype=np.uint8)   # one 0/1 byte per node (vectorised compare)
        b64 = buf.view(np.uint64)
        for j in range(ny):
            row = f[i, j]
            for k in range(nz):
                buf[k] = row[k] >= iso
            for w in range(nw):
                acc = U0
                for q in range(8):
                    acc |= ((b64[8 * w + q] * MAGIC) >> np.uint64(56)) << np.uint64(8 * q)
                bits[i, j, w] = acc
            bits[i, j, nw] = U0


@njit(parallel=True, cache=True)
def count_cells_3d(bits, nz, tri_count, wcnt, rows, ecnt, erows):
    """Triangle counts per 64-cell word (``wcnt``, uint16) and cell row (``rows``, int32), and
    crossing edges per node row and axis (``ecnt`` (nx, ny, 3), int32) and per node row
    (``erows`` (nx, ny), int32), from packed signs."""
    nx, ny, nw1 = bits.shape
    nw = nw1 - 1
    for i in prange(nx):
        i1 = min(i + 1, nx - 1)      # last plane: neighbour = itself, so x-crossings are 0
        for j in range(ny):
            cells = i < nx - 1 and j < ny - 1
            j1 = min(j + 1, ny - 1)
            e0 = U0
            e1 = U0
            e2 = U0
            tsum = 0
            for w in range(nw):
                cm = lowmask(nz - 1 - 64 * w)
                r0 = bits[i, j, w]
                r1 = bits[i1, j, w]
                r2 = bits[i1, j1, w]
                r3 = bits[i, j1, w]
                h0 = (r0 >> U1) | (bits[i, j, w + 1] << np.uint64(63))
                e0 += popc(r0 ^ r1)
                e1 += popc(r0 ^ r3)
                e2 += popc((r0 ^ h0) & cm)
                if cells:
                    h1 = (r1 >> U1) | (bits[i1, j, w + 1] << np.uint64(63))
                    h2 = (r2 >> U1) | (bits[i1, j1, w + 1] << np.uint64(63))
                    h3 = (r3 >> U1) | (bits[i, j1, w + 1] << np.uint64(63))
                    act = ((r0 | r1 | r2 | r3 | h0 | h1 | h2 | h3)
                           & ~(r0 & r1 & r2 & r3 & h0 & h1 & h2 & h3) & cm)
                    cnt = 0
                    while act != U0:
                        t = ctz(act)
                        cnt += tri_count[cell_case(r0, r1, r2, r3, h0, h1, h2, h3, t)]
                        act &= act - U1
                    wcnt[i, j, w] = cnt
                    tsum += cnt
            if cells:
                rows[i, j] = tsum
            ecnt[i, j, 0] = e0
            ecnt[i, j, 1] = e1
            ecnt[i, j, 2] = e2
            erows[i, j] = e0 + e1 + e2


@njit(parallel=True, cache=True)
def classify_3d(f, iso, cases, emask, tri1, edge1, tri_count, edge_count):
    """Fill ``cases`` (f.shape - 1), ``emask`` (f.shape) and the pyramids' level 1 in one pass.

    ``tri1[a, b, c]`` = triangles in cells (2a..2a+1, 2b..2b+1, 2c..2c+1) and ``edge1`` the same
    for crossing edges of nodes (the first build-up step, fused so the base is not re-read).
    Threads own pairs of i-planes, so the level-1 sums have no write conflicts.
    """
    nx, ny, nz = f.shape
    for a in prange((nx + 1) // 2):
        if a < tri1.shape[0]:
            tri1[a, :, :] = 0
        edge1[a, :, :] = 0
        for i in range(2 * a, min(2 * a + 2, nx)):
            for j in range(ny):
                if i < nx - 1 and j < ny - 1:
                    b0 = np.uint8(f[i, j, 0] >= iso)
                    b1 = np.uint8(f[i + 1, j, 0] >= iso)
                    b2 = np.uint8(f[i + 1, j + 1, 0] >= iso)
                    b3 = np.uint8(f[i, j + 1, 0] >= iso)
                    for k in range(nz - 1):
                        b4 = np.uint8(f[i, j, k + 1] >= iso)
                        b5 = np.uint8(f[i + 1, j, k + 1] >= iso)
                        b6 = np.uint8(f[i + 1, j + 1, k + 1] >= iso)
                        b7 = np.uint8(f[i, j + 1, k + 1] >= iso)
                        c = (b0 | (b1 << 1) | (b2 << 2) | (b3 << 3)
                             | (b4 << 4) | (b5 << 5) | (b6 << 6) | (b7 << 7))
                        m = (b0 ^ b1) | ((b0 ^ b3) << 1) | ((b0 ^ b4) << 2)
                        cases[i, j, k] = c
                        emask[i, j, k] = m
                        if m != 0:   # most cells are empty: skip the level-1 read-modify-write
                            tri1[a, j >> 1, k >> 1] += tri_count[c]
                            edge1[a, j >> 1, k >> 1] += edge_count[m]
                        elif c != 0 and c != 255:
                            tri1[a, j >> 1, k >> 1] += tri_count[c]
                        b0, b1, b2, b3 = b4, b5, b6, b7
                    m = (b0 ^ b1) | ((b0 ^ b3) << 1)
                    emask[i, j, nz - 1] = m
                    if m != 0:
                        edge1[a, j >> 1, (nz - 1) >> 1] += edge_count[m]
                else:  # last node planes i = nx-1 or j = ny-1: only some edges exist
                    for k in range(nz):
                        b = f[i, j, k] >= iso
                        m = 0
                        if i < nx - 1 and (f[i + 1, j, k] >= iso) != b:
                            m |= 1
                        if j < ny - 1 and (f[i, j + 1, k] >= iso) != b:
                            m |= 2
                        if k < nz - 1 and (f[i, j, k + 1] >= iso) != b:
                            m |= 4
                        emask[i, j, k] = m
                        if m != 0:
                            edge1[a, j >> 1, k >> 1] += edge_count[m]


@njit(parallel=True, cache=True)
def classify_2d(f, iso, cases, emask):
    """2D version: ``cases`` shape (nx-1, ny-1, 1), ``emask`` shape (nx, ny, 1) (bits x, y).

    Square corners 0 (i,j), 1 (i+1,j), 2 (i+1,j+1), 3 (i,j+1) as in ``lut.SQ_CORNERS``.
    """
    nx, ny = f.shape
    for i in prange(nx):
        i1 = min(i + 1, nx - 1)
        for j in range(ny):
            j1 = min(j + 1, ny - 1)
            b0 = np.uint8(f[i, j] >= iso)
            b1 = np.uint8(f[i1, j] >= iso)
            b2 = np.uint8(f[i1, j1] >= iso)
            b3 = np.uint8(f[i, j1] >= iso)
            emask[i, j, 0] = (b0 ^ b1) | ((b0 ^ b3) << 1)   # clamped neighbours give 0 on the border
            if i < nx - 1 and j < ny - 1:
                cases[i, j, 0] = b0 | (b1 << 1) | (b2 << 2) | (b3 << 3)
