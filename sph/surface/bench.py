"""Benchmark: HistoPyramid marching cubes vs VTK flying edges vs scikit-image, and particles->mesh.

Run ``python -m sph.surface.bench`` (prints one table).  Volumes are float32 n^3 fields, a sum
of smooth Gaussian blobs times a gentle wave (separable, so cheap to build at 512^3), contoured
at one iso level; all three codes produce a welded mesh with normals.  Times are medians over a
few repeats after a warm-up (JIT compile excluded and reported separately).  Threads: Numba via
``numba.set_num_threads`` (workqueue layer, OMP_WAIT_POLICY=passive), VTK via vtkSMPTools with
the STDThread backend (VTK_SMP_BACKEND_IN_USE must be set before vtk is imported; done here);
scikit-image is single-threaded.  The particle benchmark meshes 1 M particles (a 100^3 lattice
block, colour-field defaults) and compares with pysplashsurf if it is installed.

Algorithm under test: Dyken et al., "High-speed marching cubes using HistoPyramids", CGF 27(8)
2008; hand-written rather than VTK because the HistoPyramid is the point of the package.
"""
import os

os.environ.setdefault("VTK_SMP_BACKEND_IN_USE", "STDThread")
os.environ.setdefault("OMP_WAIT_POLICY", "passive")
os.environ.setdefault("NUMBA_THREADING_LAYER", "workqueue")

import statistics  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402


def blob_field(n, seed=0):
    """float32 n^3 field: 6 Gaussian blobs (separable) times (1 + 0.15 sin sin sin)."""
    rng = np.random.default_rng(seed)
    x = np.linspace(0.0, 1.0, n, dtype=np.float32)
    f = np.zeros((n, n, n), dtype=np.float32)
    for _ in range(6):
        c = rng.uniform(0.25, 0.75, 3)
        s = rng.uniform(0.12, 0.22)
        g = [np.exp(-((x - ci) ** 2) / (s * s)).astype(np.float32) for ci in c]
        f += g[0][:, None, None] * g[1][None, :, None] * g[2][None, None, :]
    w = [(1 + 0.15 * np.sin(2 * np.pi * 5 * x)).astype(np.float32)] * 3
    f *= w[0][:, None, None] * w[1][None, :, None] * w[2][None, None, :]
    return f


def _median_time(fn, repeats):
    ts = []
    out = None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts), out


def run_bench(sizes=(128, 256, 512), threads=(1, 2), iso=0.5, repeats=3, particles=1_000_000,
              skimage_max=512, verbose=True):
    """Time this code, VTK flying edges and skimage; returns a dict of results (seconds)."""
    import numba
    import pyvista as pv
    import vtk
    from skimage.measure import marching_cubes as sk_mc

    from .marching_cubes import marching_cubes

    res = {"volumes": [], "particles": None, "numba_threads_max": numba.config.NUMBA_NUM_THREADS}
    t0 = time.perf_counter()
    marching_cubes(blob_field(16), iso)
    res["jit_or_cache_load_s"] = time.perf_counter() - t0
    say = print if verbose else (lambda *a, **k: None)
    say("first call (JIT compile or cache load): %.2f s" % res["jit_or_cache_load_s"])
    say("%-6s %-3s %12s %10s %10s %10s %10s %9s %9s %8s" % ("n^3", "thr", "triangles", "hp_s", "vtkFE_s",
        "skimage_s", "hp_Mtri/s", "FE/hp", "sk/hp", "hp_nw_s"))
    for n in sizes:
        f = blob_field(n)
        img = pv.ImageData(dimensions=f.shape[::-1])        # C-order array = Fortran order of (z,y,x)
        img.point_data["v"] = f.ravel()
        sk_t = None
        if n <= skimage_max:
            sk_t, sk_out = _median_time(lambda: sk_mc(f, iso), 1 if n >= 512 else repeats)
        for nt in threads:
            if nt > numba.config.NUMBA_NUM_THREADS:
                continue
            numba.set_num_threads(nt)
            vtk.vtkSMPTools.Initialize(nt)
            reps = max(1, repeats - 1) if n >= 512 else repeats
            hp_t, (v, t, _) = _median_time(lambda: marching_cubes(f, iso), reps)
            nw_t, _ = _median_time(lambda: marching_cubes(f, iso, weld=False), reps)
            fe_t, m = _median_time(lambda: img.contour([iso], scalars="v", method="flying_edges",
                                                       compute_normals=True, compute_scalars=False), reps)
            assert m.n_cells == len(t), (m.n_cells, len(t))
            row = dict(n=n, threads=nt, triangles=int(len(t)), vertices=int(len(v)), hp_s=hp_t,
                       hp_soup_s=nw_t, vtk_flying_edges_s=fe_t, skimage_s=sk_t,
                       hp_tri_per_s=len(t) / hp_t, vtk_tri_per_s=len(t) / fe_t,
                       fe_over_hp=fe_t / hp_t, sk_over_hp=(sk_t / hp_t) if sk_t else None)
            res["volumes"].append(row)
            say("%-6d %-3d %12d %10.3f %10.3f %10s %10.1f %9.2f %9s %8.3f" % (
                n, nt, len(t), hp_t, fe_t, "%.3f" % sk_t if sk_t else "-", len(t) / hp_t / 1e6,
                fe_t / hp_t, "%.1f" % (sk_t / hp_t) if sk_t else "-", nw_t))
        del img, f
    if particles:
        res["particles"] = bench_particles(particles, max(threads), verbose)
    return res


def bench_particles(n_particles=1_000_000, nthreads=2, verbose=True):
    """Particles-to-mesh time for a lattice block of ``n_particles``; pysplashsurf if installed."""
    import numba

    from .api import surface_from_particles

    say = print if verbose else (lambda *a, **k: None)
    numba.set_num_threads(min(nthreads, numba.config.NUMBA_NUM_THREADS))
    k = int(round(n_particles ** (1 / 3)))
    dx = 0.01
    g = (np.arange(k) + 0.5) * dx
    pts = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
    pts += np.random.default_rng(0).normal(0, 0.05 * dx, pts.shape)   # not a perfect lattice
    surface_from_particles(pts[:1000], dx)                              # warm-up
    t_ours, mesh = _median_time(lambda: surface_from_particles(pts, dx), 2)
    out = dict(particles=len(pts), threads=nthreads, ours_s=t_ours, ours_triangles=mesh.n_cells,
               pysplashsurf=None)
    say("particles->mesh: %d particles, %d threads: this code %.2f s (%d triangles; colour field, "
        "spacing 0.5 dx, support 2 dx, iso 0.5)" % (len(pts), nthreads, t_ours, mesh.n_cells))
    try:
        import pysplashsurf
    except ImportError:
        out["pysplashsurf"] = "not installed (pip install pysplashsurf failed or was not tried)"
        say("pysplashsurf: not installed")
        return out
    r = dx / 2
    kw = dict(particle_radius=r, rest_density=1000.0, smoothing_length=2.0, cube_size=1.0,
              iso_surface_threshold=0.6)
    try:
        pysplashsurf.reconstruct_surface(pts[:1000].astype(np.float64), **kw)
        t_ss, rec = _median_time(lambda: pysplashsurf.reconstruct_surface(pts.astype(np.float64), **kw), 2)
        try:
            ntri = len(rec.mesh.triangles)
        except Exception:  # API differs across versions
            ntri = -1
        out["pysplashsurf"] = dict(seconds=t_ss, triangles=ntri, settings=kw,
                                   threads="rayon default (all cores the process sees)")
        say("pysplashsurf %s: %.2f s (%s triangles; radius dx/2, smoothing 2 r, cube 1 r = 0.5 dx, "
            "threshold 0.6; all cores)" % (getattr(pysplashsurf, "__version__", "?"), t_ss, ntri))
    except Exception as exc:  # report, do not fail the benchmark
        out["pysplashsurf"] = "installed but failed: %r" % (exc,)
        say("pysplashsurf failed: %r" % (exc,))
    return out


if __name__ == "__main__":
    run_bench()
