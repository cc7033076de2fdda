import os

os.environ.setdefault("NUMBA_THREADING_LAYER", "omp")  # as sph/__init__.py, before numba is imported
os.environ.setdefault("GOMP_SPINCOUNT", "1000")
os.environ.setdefault("SPH_CACHE_DIR", os.path.join(os.path.dirname(__file__), "..", ".sph_cache"))
os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")
