"""Public entry points: particles or fields to ``pyvista.PolyData`` free-surface meshes.

Pipeline: particles -> scalar field (``particles.py``: voxel count or poly6 colour field) ->
marching cubes (3D) or marching squares (2D) over HistoPyramids (Dyken et al., Computer
Graphics Forum 27(8), 2008; case tables after Lorensen & Cline 1987, ``lut.py``) -> PolyData
with triangles (3D) or line segments (2D) and point array ``"Normals"`` (3D), writable as .vtp.
Hand-written rather than VTK: the HistoPyramid is the point of this package.
"""
import numpy as np
import pyvista as pv

from .marching_cubes import marching_cubes
from .marching_squares import marching_squares
from .particles import particle_field


def mesh_to_polydata(verts, faces, normals=None):
    """Triangles (n, 3) -> PolyData (no copy of the connectivity beyond VTK's own)."""
    v = np.asarray(verts, dtype=np.float32)
    if len(faces) == 0:
        return pv.PolyData()
    mesh = pv.PolyData.from_regular_faces(v, np.asarray(faces, dtype=np.int64))
    if normals is not None:
        mesh.point_data["Normals"] = np.asarray(normals, dtype=np.float32)
    return mesh


def lines_to_polydata(verts2, lines, z=0.0):
    """2D segments -> PolyData in the plane z = ``z``."""
    if len(lines) == 0:
        return pv.PolyData()
    v = np.zeros((len(verts2), 3), dtype=np.float32)
    v[:, :2] = verts2
    v[:, 2] = z
    cells = np.hstack([np.full((len(lines), 1), 2, dtype=np.int64), np.asarray(lines, dtype=np.int64)])
    return pv.PolyData(v, lines=cells.ravel())


def surface_from_field(field, iso, spacing=1.0, origin=0.0, weld=True, normals=True, max_bytes=None):
    """Iso-surface (3D field) or iso-line (2D field) of a node field as PolyData."""
    f = np.asarray(field)
    if f.ndim == 2:
        v, s = marching_squares(f, iso, spacing, origin, weld=weld, max_bytes=max_bytes)
        return lines_to_polydata(v, s)
    v, t, n = marching_cubes(f, iso, spacing, origin, weld=weld, normals=normals, max_bytes=max_bytes)
    return mesh_to_polydata(v, t, n)


def surface_from_particles(points, radius_or_dx, spacing=None, iso=None, method="colour", weld=True,
                           *, is_radius=False, support=None, volumes=None, normals=True, max_bytes=None):
    """Free-surface mesh of a particle set.

    Parameters
    ----------
    points : (N, 3) or (N, 2) array of positions (length units).  3D points whose z is constant
        are treated as a 2D case (free-surface *line* in that plane).
    radius_or_dx : particle spacing dx (or particle radius dx/2 with ``is_radius=True``).
    spacing : grid spacing (length units); default 0.5 dx for "colour", 2 dx for "count".
    iso : iso level; default 0.5 (colour field ~1 inside, fill fraction ~1 inside for "count").
    method : "colour" (poly6 colour field, support 2 dx, smooth) or "count" (voxel counts
        averaged onto nodes, the lecture deck's method).
    weld : indexed mesh with vertices shared between cells (closed, manifold) or a triangle soup.
    support : colour-kernel support radius H (default 2 dx); volumes: V_j = m_j/rho_j (default dx^d).

    Returns
    -------
    pyvista.PolyData: triangles (3D, with point array "Normals") or line segments (2D).
    """
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] not in (2, 3):
        raise ValueError("points must have shape (N, 2) or (N, 3), got %s" % (pts.shape,))
    if len(pts) == 0:
        raise ValueError("no particles given")
    dx = 2.0 * float(radius_or_dx) if is_radius else float(radius_or_dx)
    z = None
    if pts.shape[1] == 3 and np.ptp(pts[:, 2]) == 0.0:
        z, pts = float(pts[0, 2]), pts[:, :2]
    field, org, sp, iso0 = particle_field(pts, dx, spacing, method, support, volumes, max_bytes)
    level = iso0 if iso is None else float(iso)
    if pts.shape[1] == 2:
        v, s = marching_squares(field, level, sp, org, weld=weld, max_bytes=max_bytes)
        return lines_to_polydata(v, s, 0.0 if z is None else z)
    v, t, n = marching_cubes(field, level, sp, org, weld=weld, normals=normals, max_bytes=max_bytes)
    return mesh_to_polydata(v, t, n)


def estimate_dx(points, sample=20000, seed=0):
    """Particle spacing estimate: median nearest-neighbour distance of a random sample."""
    from scipy.spatial import cKDTree

    pts = np.asarray(points, dtype=np.float64)
    if pts.shape[1] == 3 and np.ptp(pts[:, 2]) == 0.0:
        pts = pts[:, :2]
    if len(pts) < 2:
        raise ValueError("need at least 2 particles to estimate the particle spacing; give --dx")
    tree = cKDTree(pts)
    rng = np.random.default_rng(seed)
    idx = rng.choice(len(pts), size=min(sample, len(pts)), replace=False)
    d, _ = tree.query(pts[idx], k=2)
    dx = float(np.median(d[:, 1]))
    if not dx > 0:
        raise ValueError("could not estimate the particle spacing (duplicate points); give --dx")
    return dx
