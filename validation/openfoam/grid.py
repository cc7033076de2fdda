"""Structured grid for the interFoam cases and the initial volume fraction alpha.water.

The mesh is one blockMesh hex block whose grid lines are known here, so the initial alpha can be
written from Python in blockMesh's cell order (x fastest, then y, then z). Along each axis the block is
split into sections at every box edge of the scene's fluid blocks (multi-section `simpleGrading`), so
the initial fluid edges of boxes fall on cell faces whatever the resolution; each section holds
round(length / dx) cells, dx = case.length_scale / resolution.

A 2D scene becomes one cell thick in z (front and back patches `empty`).

alpha is the fluid's area (2D) or volume (3D) fraction of each cell: exact for boxes (product of the
per-axis overlaps), sub-sampled on an s^dim lattice of cell points for ellipses (s = 8 by default).
Overlapping blocks are combined with max(), which is exact when blocks do not overlap.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

AXES = "xyz"


@dataclass
class Grid:
    """Tensor-product grid: `lines[ax]` are the face coordinates along axis ax (3 axes, m)."""

    lines: list
    dim: int
    sections: list          # per axis: list of (length_fraction, cell_fraction, n_cells)

    @property
    def shape(self):
        return tuple(len(l) - 1 for l in self.lines)

    @property
    def n_cells(self):
        return int(np.prod(self.shape))

    @property
    def lo(self):
        return [l[0] for l in self.lines]

    @property
    def hi(self):
        return [l[-1] for l in self.lines]

    def centres_1d(self, ax):
        l = self.lines[ax]
        return 0.5 * (l[1:] + l[:-1])

    def cell_centres(self):
        """(n_cells, 3) cell centres in blockMesh order (x fastest)."""
        c = np.meshgrid(*(self.centres_1d(a) for a in range(3)), indexing="ij")
        return np.stack([g.ravel(order="F") for g in c], axis=1)

    def cell_volumes(self):
        """(n_cells,) cell volumes (2D: areas times the one-cell thickness), m^3."""
        d = np.meshgrid(*(np.diff(self.lines[a]) for a in range(3)), indexing="ij")
        return (d[0] * d[1] * d[2]).ravel(order="F")

    def cell_sizes(self):
        """(3,) smallest cell size per axis."""
        return np.array([np.diff(l).min() for l in self.lines])


def build_grid(lo, hi, dx, dim, breakpoints=None):
    """Grid over [lo, hi] (dim values each) with spacing about dx, split at `breakpoints[ax]`.

    2D grids get a third axis of one cell, thickness dx, centred on z = 0.
    """
    lines, sections = [], []
    for ax in range(3):
        if ax >= dim:
            lines.append(np.array([-0.5 * dx, 0.5 * dx]))
            sections.append([(1.0, 1.0, 1)])
            continue
        a, b = float(lo[ax]), float(hi[ax])
        tol = 1e-9 * max(abs(a), abs(b), b - a)
        cuts = sorted({float(p) for p in (breakpoints or [[]] * 3)[ax] if a + tol < p < b - tol})
        edges = [a] + cuts + [b]
        seg_n = [max(1, int(round((e1 - e0) / dx))) for e0, e1 in zip(edges[:-1], edges[1:])]
        n_tot = sum(seg_n)
        pts = [np.linspace(e0, e1, n + 1)[:-1] for e0, e1, n in zip(edges[:-1], edges[1:], seg_n)]
        lines.append(np.concatenate(pts + [np.array([b])]))
        sections.append([((e1 - e0) / (b - a), n / n_tot, n)
                         for e0, e1, n in zip(edges[:-1], edges[1:], seg_n)])
    return Grid(lines=lines, dim=dim, sections=sections)


def box_breakpoints(blocks, dim):
    """Per-axis coordinates of the box blocks' faces (ellipses add none)."""
    bp = [[] for _ in range(3)]
    for b in blocks:
        if b["kind"] == "box":
            for ax in range(dim):
                bp[ax] += [b["min"][ax], b["max"][ax]]
    return bp


def _overlap_1d(lines, a, b):
    """Fraction of each interval [lines[i], lines[i+1]] inside [a, b]."""
    l0, l1 = lines[:-1], lines[1:]
    return np.clip(np.minimum(l1, b) - np.maximum(l0, a), 0.0, None) / (l1 - l0)


def box_fraction(grid, bmin, bmax):
    """Exact volume fraction of each cell inside the axis-aligned box (dim axes; 2D: z ignored)."""
    f = []
    for ax in range(3):
        if ax < grid.dim:
            f.append(_overlap_1d(grid.lines[ax], bmin[ax], bmax[ax]))
        else:
            f.append(np.ones(grid.shape[ax]))
    g = np.meshgrid(*f, indexing="ij")
    return (g[0] * g[1] * g[2]).ravel(order="F")


def ellipse_fraction(grid, center, semi_axes, samples=8):
    """Volume fraction inside the ellipse/ellipsoid, from samples^dim points per cell.

    Only cells that the ellipse's bounding box touches are sampled; the rest are 0. Sample points sit at
    the centres of a samples^dim sub-lattice of each cell (midpoint rule), so the error of the total
    volume falls like (dx/samples)^2 per cut cell.
    """
    dim = grid.dim
    frac = np.zeros(grid.shape)
    rng = []
    for ax in range(3):
        if ax >= dim:
            rng.append(np.arange(grid.shape[ax]))
            continue
        l = grid.lines[ax]
        i0 = max(0, np.searchsorted(l, center[ax] - semi_axes[ax], side="right") - 1)
        i1 = min(len(l) - 1, np.searchsorted(l, center[ax] + semi_axes[ax], side="left"))
        rng.append(np.arange(i0, i1))
    u = (np.arange(samples) + 0.5) / samples           # sub-lattice in [0, 1]
    # per axis: (n_cells_in_range, samples) normalised coordinates (x - c) / s
    q = []
    for ax in range(dim):
        l = grid.lines[ax]
        idx = rng[ax]
        pts = l[idx, None] + np.diff(l)[idx, None] * u[None, :]
        q.append(((pts - center[ax]) / semi_axes[ax]) ** 2)
    if dim == 2:
        r2 = q[0][:, None, :, None] + q[1][None, :, None, :]        # (nx, ny, s, s)
        inside = (r2 <= 1.0).mean(axis=(2, 3))
        frac[np.ix_(rng[0], rng[1], rng[2])] = inside[:, :, None]
    else:
        r2 = (q[0][:, None, None, :, None, None] + q[1][None, :, None, None, :, None]
              + q[2][None, None, :, None, None, :])
        inside = (r2 <= 1.0).mean(axis=(3, 4, 5))
        frac[np.ix_(rng[0], rng[1], rng[2])] = inside
    return frac.ravel(order="F")


def alpha_field(grid, blocks, samples=8):
    """alpha.water per cell (blockMesh order) for the scene's [[geometry.fluid]] blocks."""
    alpha = np.zeros(grid.n_cells)
    for b in blocks:
        if b["kind"] == "box":
            f = box_fraction(grid, b["min"], b["max"])
        elif b["kind"] == "ellipse":
            f = ellipse_fraction(grid, b["center"], b["semi_axes"], samples)
        else:
            raise ValueError(f"unknown fluid block kind {b['kind']!r}")
        alpha = np.maximum(alpha, f)
    return alpha


def fluid_volume(grid, alpha):
    """Total fluid volume (3D) or area (2D, per the one-cell thickness) of an alpha field."""
    vol = float(np.sum(alpha * grid.cell_volumes()))
    if grid.dim == 2:
        vol /= grid.lines[2][-1] - grid.lines[2][0]
    return vol
