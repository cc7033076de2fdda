"""Particles to a scalar field on a node grid, two ways.

``method="count"`` (the lecture deck's): count particles per voxel (voxel = grid cell of size
``spacing``), then node potential = mean of the 2^d voxels around the node, normalised by the
expected count of a full voxel, (spacing/dx)^d, so the fluid is ~1 and the outside 0.
Defaults: spacing = 2 dx (about 8 particles per full voxel in 3D), iso = 0.5.

``method="colour"``: kernel-smoothed colour field sampled on the nodes,
``C(x) = sum_j V_j W(|x - x_j|, H)`` with V_j = m_j / rho_j (default dx^d, the lattice volume)
and the poly6 kernel of Mueller, Charypar & Gross (SCA 2003),
``W(r, H) = 315 / (64 pi H^9) (H^2 - r^2)^3`` in 3D, ``4 / (pi H^8) (H^2 - r^2)^3`` in 2D,
for r < H (no square root needed).  This is the SPH level set of splashsurf
(Loeschner et al.), Phi = -c + sum_j V_j W.  Defaults: support H = 2 dx, spacing = 0.5 dx,
iso = 0.5 (C is ~1 inside and drops through 0.5 about dx/2 outside the last particle layer, i.e.
at the boundary of the particles' own volumes dx^d, so the mesh volume ~ N dx^d).

Both are Numba kernels: the voxel count is a serial O(N) scatter (a few ms per million
particles); the colour field scatters each particle onto the nodes inside its support, in
parallel over x-slabs of width >= 2 supports processed in two passes (even, odd slabs), so no
two threads ever write the same node.  Hand-written rather than VTK because it feeds the
HistoPyramid extractor (Dyken et al. 2008) that is the point of this package.
"""
import math

import numpy as np
from numba import njit, prange

from .grid import check_grid_bytes

COLOUR_SPACING, COLOUR_ISO, COLOUR_SUPPORT = 0.5, 0.5, 2.0   # in units of dx
COUNT_SPACING, COUNT_ISO = 2.0, 0.5


@njit(cache=True)
def _voxel_counts(pts, org, sp, vox):
    d = pts.shape[1]
    for p in range(pts.shape[0]):
        ok = True
        idx = np.zeros(3, dtype=np.int64)
        for a in range(d):
            q = int(math.floor((pts[p, a] - org[a]) / sp))
            if q < 0 or q >= vox.shape[a]:
                ok = False
            idx[a] = q
        if ok:
            vox[idx[0], idx[1], idx[2]] += 1


@njit(parallel=True, cache=True)
def _node_average(vox, scale, out, dim):
    """out[i,j,k] = scale * mean of the 2^dim voxels around node (i,j,k) (missing voxels = 0)."""
    nx, ny, nz = out.shape
    vx, vy, vz = vox.shape
    w = scale / (2.0 ** dim)
    for i in prange(nx):
        for j in range(ny):
            for k in range(nz):
                s = 0.0
                for a in range(max(i - 1, 0), min(i + 1, vx)):
                    for b in range(max(j - 1, 0), min(j + 1, vy)):
                        for c in range(max(k - 1, 0), min(k + 1, vz)):
                            s += vox[a, b, c]
                out[i, j, k] = s * w


@njit(cache=True)
def _slab_sort(pts, org0, sp, width, nslab):
    """Counting sort of particles by x-slab (slab = ``width`` nodes); returns (order, start)."""
    n = pts.shape[0]
    sl = np.empty(n, dtype=np.int64)
    cnt = np.zeros(nslab + 1, dtype=np.int64)
    for p in range(n):
        s = int((pts[p, 0] - org0) / sp) // width
        s = min(max(s, 0), nslab - 1)
        sl[p] = s
        cnt[s + 1] += 1
    for s in range(nslab):
        cnt[s + 1] += cnt[s]
    fill = cnt[:-1].copy()
    order = np.empty(n, dtype=np.int64)
    for p in range(n):
        order[fill[sl[p]]] = p
        fill[sl[p]] += 1
    return order, cnt


@njit(parallel=True, cache=True)
def _colour_scatter(pts, vol, org, sp, H, out, order, start, parity):
    nx, ny, nz = out.shape
    d = pts.shape[1]
    H2 = H * H
    norm = 315.0 / (64.0 * np.pi * H ** 9) if d == 3 else 4.0 / (np.pi * H ** 8)
    nslab = start.shape[0] - 1
    for si in prange((nslab - parity + 1) // 2):
        s = 2 * si + parity
        for q in range(start[s], start[s + 1]):
            p = order[q]
            x = (pts[p, 0] - org[0]) / sp
            y = (pts[p, 1] - org[1]) / sp
            z = (pts[p, 2] - org[2]) / sp if d == 3 else 0.0
            r = H / sp
            vw = vol[p] * norm
            k0 = max(int(math.ceil(z - r)), 0)
            k1 = min(int(math.floor(z + r)), nz - 1) + 1
            for i in range(max(int(math.ceil(x - r)), 0), min(int(math.floor(x + r)), nx - 1) + 1):
                dx2 = (i - x) * (i - x)
                for j in range(max(int(math.ceil(y - r)), 0), min(int(math.floor(y + r)), ny - 1) + 1):
                    dxy = dx2 + (j - y) * (j - y)
                    if dxy >= r * r:
                        continue
                    if d == 3:  # k over the support's whole width, u = 0 beyond it: a loop of fixed length,
                        for k in range(k0, k1):  # no branch, vectorised (droplet_3d at 10: 6.6 -> 4.3 ms)
                            q2 = (dxy + (k - z) * (k - z)) * sp * sp
                            u = max(H2 - q2, 0.0)
                            out[i, j, k] += vw * u * u * u
                    else:
                        u = H2 - dxy * sp * sp
                        out[i, j, 0] += vw * u * u * u


def particle_grid(points, dx, spacing, pad, max_bytes=None):
    """Origin and node shape of a grid of ``spacing`` around ``points`` padded by ``pad``."""
    lo = points.min(axis=0) - pad
    hi = points.max(axis=0) + pad
    shape = tuple(int(s) for s in np.ceil((hi - lo) / spacing).astype(np.int64) + 1)
    check_grid_bytes(shape, field_itemsize=4, include_field=True, max_bytes=max_bytes)
    return lo, shape


def particle_field(points, dx, spacing=None, method="colour", support=None, volumes=None, max_bytes=None):
    """Scalar field of ``points`` (N, d), d = 2 or 3, with particle spacing ``dx``.

    Returns ``(field float32 of shape (nx, ny[, nz]), origin (d,), spacing, default iso)``.
    Raises ``GridTooLargeError`` (before allocating) if the grid would not fit in memory.
    """
    pts = np.ascontiguousarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] not in (2, 3) or len(pts) == 0:
        raise ValueError("points must be a non-empty (N, 2) or (N, 3) array, got shape %s" % (pts.shape,))
    if not np.all(np.isfinite(pts)):
        raise ValueError("points contain NaN or infinite coordinates")
    dx = float(dx)
    if not dx > 0:
        raise ValueError("particle spacing dx must be positive, got %r" % dx)
    d = pts.shape[1]
    if method == "count":
        sp = float(spacing) if spacing is not None else COUNT_SPACING * dx
        if not sp > 0:
            raise ValueError("grid spacing must be positive, got %r" % sp)
        org, shape = particle_grid(pts, dx, sp, 2 * sp, max_bytes)
        vshape = tuple(s - 1 for s in shape) + ((1,) if d == 2 else ())
        vox = np.zeros(vshape, dtype=np.int32)
        _voxel_counts(pts, org, sp, vox)
        out = np.zeros(tuple(shape) + ((1,) if d == 2 else ()), dtype=np.float32)
        _node_average(vox, (dx / sp) ** d, out, d)
        return (out[..., 0] if d == 2 else out), org, sp, COUNT_ISO
    if method not in ("colour", "color"):
        raise ValueError("method must be 'colour' or 'count', got %r" % (method,))
    sp = float(spacing) if spacing is not None else COLOUR_SPACING * dx
    if not sp > 0:
        raise ValueError("grid spacing must be positive, got %r" % sp)
    H = float(support) if support is not None else COLOUR_SUPPORT * dx
    org, shape = particle_grid(pts, dx, sp, H + 2 * sp, max_bytes)
    vol = (np.full(len(pts), dx ** d) if volumes is None
           else np.ascontiguousarray(np.broadcast_to(volumes, (len(pts),)), dtype=np.float64))
    out = np.zeros(tuple(shape) + ((1,) if d == 2 else ()), dtype=np.float32)
    width = 2 * int(math.ceil(H / sp)) + 2           # nodes per slab: slabs s and s+2 never overlap
    nslab = max(1, -(-shape[0] // width))
    order, start = _slab_sort(pts, org[0], sp, width, nslab)
    org3 = np.zeros(3)
    org3[:d] = org
    for parity in (0, 1):
        _colour_scatter(pts, vol, org3, sp, H, out, order, start, parity)
    return (out[..., 0] if d == 2 else out), org, sp, COLOUR_ISO
