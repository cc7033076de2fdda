"""Free-surface meshes from SPH particles: marching cubes / squares over HistoPyramids.

Dyken, Ziegler, Theobalt & Seidel, "High-speed marching cubes using HistoPyramids", Computer
Graphics Forum 27(8), 2008; Lorensen & Cline, "Marching cubes", SIGGRAPH 1987.  Hand-written
rather than VTK because the HistoPyramid is the point of this package; VTK and scikit-image
serve as references in the tests and ``bench.py``.

Modules: ``lut`` (case tables), ``classify`` (base level), ``histopyramid`` (build/traverse/rank),
``marching_cubes`` / ``marching_squares`` (extraction, naive oracle), ``particles`` (fields),
``mesh_checks``, ``api`` (PolyData), ``cli`` (``sph surface``), ``bench``.
"""
from .api import estimate_dx, surface_from_field, surface_from_particles
from .grid import GridTooLargeError
from .marching_cubes import marching_cubes
from .marching_squares import marching_squares
from .mesh_checks import check_mesh, check_polyline
from .particles import particle_field

__all__ = ["GridTooLargeError", "check_mesh", "check_polyline", "estimate_dx", "marching_cubes",
           "marching_squares", "particle_field", "surface_from_field", "surface_from_particles"]
