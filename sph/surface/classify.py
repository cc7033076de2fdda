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
first pyramid reduction (2x2x2 sums) is accumulated in the same pass.
"""
import numpy as np
from numba import njit, prange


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
