"""Shapes from geometry, for fluid blocks and wall obstacles: 2D polygons and 3D closed surface meshes.

polygon  vertices [[x, y], ...] in order (closed implicitly); inside test by matplotlib.path (even-odd
         rule, points on the boundary count as inside within 1e-9 m); refused when it has fewer than 3
         vertices, no area, or two edges that cross (a self-intersecting outline has no inside).
mesh     a closed triangulated surface in a file (STL, VTP, OBJ, PLY: anything pyvista.read opens), in the
         scene's units (m); inside test by VTK's signed-distance point selection (pyvista
         select_interior_points); refused when the surface has open edges (not closed) or no cells.
A well-kept library does each inside test; what is written here is the checks and their messages.
"""
from functools import lru_cache
from pathlib import Path

import numpy as np

from .io import read_vtk


def polygon_problem(vertices):
    """Why a polygon cannot be filled (a message), or None."""
    v = np.asarray(vertices, dtype=float)
    if v.ndim != 2 or v.shape[1] != 2 or len(v) < 3:
        return "needs at least 3 vertices [x, y]"
    n = len(v)
    a, b = v, np.roll(v, -1, axis=0)  # edge k runs a[k] -> b[k]
    i, j = np.triu_indices(n, 2)
    keep = ~((i == 0) & (j == n - 1))  # the first and last edges share a vertex
    i, j = i[keep], j[keep]

    def orient(p, q, r):
        return np.sign((q[:, 0] - p[:, 0]) * (r[:, 1] - p[:, 1]) - (q[:, 1] - p[:, 1]) * (r[:, 0] - p[:, 0]))

    cross = (orient(a[i], b[i], a[j]) * orient(a[i], b[i], b[j]) < 0) & \
            (orient(a[j], b[j], a[i]) * orient(a[j], b[j], b[i]) < 0)
    if cross.any():
        k = int(np.flatnonzero(cross)[0])
        return f"intersects itself (edges {i[k]} and {j[k]} cross)"
    x, y = v[:, 0], v[:, 1]
    if abs(0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)) <= 1e-14 * max(1.0, np.ptp(v) ** 2):
        return "has no area"
    return None


def inside_polygon(pts, vertices):
    """Which of the points (2, n) lie inside the polygon (or on its boundary)."""
    from matplotlib.path import Path as MplPath

    path = MplPath(np.asarray(vertices, dtype=float))  # the radius' sign that grows the outline depends on its orientation
    return path.contains_points(pts.T, radius=1e-9) | path.contains_points(pts.T, radius=-1e-9)


def read_mesh(path):
    """The triangulated surface in `path` (pyvista.PolyData); ValueError if unreadable, empty or open.
    Read once per file version: the scene check, the bounds and the fill all ask for it."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"{path}: file not found")
    return _read_mesh(str(path.resolve()), path.stat().st_mtime_ns)


@lru_cache(maxsize=8)
def _read_mesh(name, mtime_ns):
    import pyvista as pv

    path = Path(name)
    try:
        mesh = read_vtk(path)
    except ValueError as e:
        raise ValueError(f"{path}: not a readable surface mesh ({e})") from None
    if not isinstance(mesh, pv.PolyData):
        mesh = mesh.extract_surface(algorithm="dataset_surface")
    if mesh.n_cells == 0:
        raise ValueError(f"{path}: has no surface cells")
    mesh = mesh.triangulate().clean()
    if mesh.n_open_edges > 0:
        raise ValueError(f"{path}: not a closed surface ({mesh.n_open_edges} open edges)")
    # the inside test follows the faces' orientation: a surface whose normals point inwards (a common CAD / STL
    # export) filled the box outside it. VTK orients each closed surface's faces outwards (vtkPolyDataNormals)
    return mesh.compute_normals(auto_orient_normals=True, consistent_normals=True, split_vertices=False,
                                cell_normals=True, point_normals=False)


def _inside_shell(cloud, shell):
    if hasattr(cloud, "select_interior_points"):
        return np.asarray(cloud.select_interior_points(shell)["selected_points"], dtype=bool)
    return np.asarray(cloud.select_enclosed_points(shell)["SelectedPoints"], dtype=bool)  # pyvista < 0.47


def inside_mesh(pts, mesh):
    """Which of the points (3, n) lie inside the closed surface `mesh`. A mesh of several closed shells is tested
    shell by shell (VTK's test holds for one shell that does not cross itself): inside the union of the shells,
    but those that lie wholly inside another, which are its cavities (a hollow body). Two overlapping spheres in
    one STL, as CAD exports overlapping bodies, lost 26 % of their inside and had fluid placed in them (a new
    user's, session 24)."""
    import pyvista as pv

    cloud = pv.PolyData(np.ascontiguousarray(pts.T))
    bodies = mesh.split_bodies() if mesh.n_cells else []
    if len(bodies) <= 1:
        return _inside_shell(cloud, mesh)
    shells = [b.extract_surface(algorithm="dataset_surface") for b in bodies]
    inside = [_inside_shell(cloud, sh) for sh in shells]
    holes = []
    for k, sh in enumerate(shells):  # a cavity: every vertex inside another shell
        v = pv.PolyData(np.ascontiguousarray(sh.points))
        holes.append(any(_inside_shell(v, o).all() for j, o in enumerate(shells) if j != k))
    solid = np.any([m for m, h in zip(inside, holes) if not h], axis=0)
    hollow = np.any([m for m, h in zip(inside, holes) if h] or [np.zeros(cloud.n_points, bool)], axis=0)
    return solid & ~hollow


def bounds(block):
    """(lo, hi) of a polygon or mesh block, m."""
    if block["kind"] == "polygon":
        v = np.asarray(block["vertices"], dtype=float)
        return v.min(axis=0), v.max(axis=0)
    b = read_mesh(block["file"]).bounds
    return np.array(b[0::2]), np.array(b[1::2])
