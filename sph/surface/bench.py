"""Benchmark: HistoPyramid marching cubes vs VTK flying edges vs scikit-image, and particles->mesh.

Run ``python -m sph.surface.bench`` (prints one table).  Volumes are float32 n^3 fields, a sum
of smooth Gaussian blobs times a gentle wave (separable, so cheap to build at 512^3), contoured
at one iso level; all three codes produce a welded mesh with normals.  Times are medians over a
repeats (>= 3) after one warm-up run each (JIT compile excluded and reported separately);
``python -m sph.surface.bench --sizes 256 512 --particles 0`` for the volumes only.  Threads: Numba via
``numba.set_num_threads`` (the layer sph/__init__.py sets), VTK via vtkSMPTools with
the STDThread backend (VTK_SMP_BACKEND_IN_USE must be set before vtk is imported; done here);
scikit-image is single-threaded.  The particle benchmark meshes 1 M particles (a 100^3 lattice
block, colour-field defaults) and compares with pysplashsurf if it is installed.

Algorithm under test: Dyken et al., "High-speed marching cubes using HistoPyramids", CGF 27(8)
2008; hand-written rather than VTK because the HistoPyramid is the point of the package.
"""
import os

os.environ.setdefault("VTK_SMP_BACKEND_IN_USE", "STDThread")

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


def _median_time(fn, repeats, warmup=1):
    """Median wall time of ``repeats`` calls after ``warmup`` untimed calls; (seconds, last output)."""
    out = None
    for _ in range(warmup):
        out = fn()
    ts = []
    for _ in range(max(1, repeats)):
        t0 = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts), out


def _vtk_threads(vtk, nt):
    """Set the vtkSMPTools thread count; returns (backend, threads VTK reports)."""
    smp = vtk.vtkSMPTools
    if hasattr(smp, "SetBackend"):
        smp.SetBackend("STDThread")
    smp.Initialize(nt)
    backend = smp.GetBackend() if hasattr(smp, "GetBackend") else "?"
    est = smp.GetEstimatedNumberOfThreads() if hasattr(smp, "GetEstimatedNumberOfThreads") else -1
    return backend, est


def run_bench(sizes=(128, 256, 512), threads=(1, 2), iso=0.5, repeats=3, particles=1_000_000,
              skimage_max=512, verbose=True):
    """Time this code (1 and 2 threads), VTK flying edges (1 and 2 threads) and skimage.

    Every timing is the median of ``repeats`` (>= 3) runs after one warm-up run.  Returns a dict:
    ``volumes`` is a list of rows (seconds, triangles per second, ratios), plus the threading
    layer, VTK's SMP backend and the load average before/after (the machine may be shared).
    """
    import numba
    import pyvista as pv
    import vtk
    from skimage.measure import marching_cubes as sk_mc

    from .marching_cubes import marching_cubes

    from numba.np.ufunc import parallel as _npar

    if not getattr(_npar, "_is_initialized", True):   # numba was imported before this module set
        numba.config.THREADING_LAYER = os.environ["NUMBA_THREADING_LAYER"]   # the env; not launched yet
    repeats = max(3, int(repeats))
    res = {"volumes": [], "particles": None, "numba_threads_max": numba.config.NUMBA_NUM_THREADS,
           "repeats": repeats, "loadavg_before": os.getloadavg()}
    t0 = time.perf_counter()
    marching_cubes(blob_field(16), iso)
    res["jit_or_cache_load_s"] = time.perf_counter() - t0
    res["numba_threading_layer"] = numba.threading_layer()
    say = print if verbose else (lambda *a, **k: None)
    say("first call (JIT compile or cache load): %.2f s; numba layer %s; median of %d after 1 warm-up"
        % (res["jit_or_cache_load_s"], res["numba_threading_layer"], repeats))
    hdr = ("n^3", "thr", "triangles", "hp_s", "vtkFE_s", "skimage_s", "hp_Mtri/s", "FE_Mtri/s",
           "sk_Mtri/s", "FE/hp", "sk/hp", "hp_soup_s")
    say("%-5s %-3s %10s %9s %9s %9s %9s %9s %9s %7s %7s %9s" % hdr)
    for n in sizes:
        f = blob_field(n)
        img = pv.ImageData(dimensions=f.shape[::-1])        # C-order array = Fortran order of (z,y,x)
        img.point_data["v"] = f.ravel()
        sk_t = None
        if n <= skimage_max:
            sk_t, _ = _median_time(lambda: sk_mc(f, iso), repeats)
        for nt in threads:
            if nt > numba.config.NUMBA_NUM_THREADS:
                continue
            numba.set_num_threads(nt)
            backend, vtk_nt = _vtk_threads(vtk, nt)
            hp_t, (v, t, _) = _median_time(lambda: marching_cubes(f, iso), repeats)
            nw_t, _ = _median_time(lambda: marching_cubes(f, iso, weld=False), repeats)
            fe_t, m = _median_time(lambda: img.contour([iso], scalars="v", method="flying_edges",
                                                       compute_normals=True, compute_scalars=False), repeats)
            assert m.n_cells == len(t), (m.n_cells, len(t))
            ntri = int(len(t))
            row = dict(n=n, threads=nt, triangles=ntri, vertices=int(len(v)), hp_s=hp_t,
                       hp_soup_s=nw_t, vtk_flying_edges_s=fe_t, skimage_s=sk_t,
                       hp_tri_per_s=ntri / hp_t, vtk_tri_per_s=ntri / fe_t,
                       skimage_tri_per_s=(ntri / sk_t) if sk_t else None,
                       fe_over_hp=fe_t / hp_t, sk_over_hp=(sk_t / hp_t) if sk_t else None,
                       vtk_backend=backend, vtk_threads=vtk_nt)
            res["volumes"].append(row)
            say("%-5d %-3d %10d %9.4f %9.4f %9s %9.1f %9.1f %9s %7.2f %7s %9.4f" % (
                n, nt, ntri, hp_t, fe_t, "%.4f" % sk_t if sk_t else "-", ntri / hp_t / 1e6,
                ntri / fe_t / 1e6, "%.1f" % (ntri / sk_t / 1e6) if sk_t else "-", fe_t / hp_t,
                "%.1f" % (sk_t / hp_t) if sk_t else "-", nw_t))
        del img, f
    res["vtk_backend"] = res["volumes"][-1]["vtk_backend"] if res["volumes"] else None
    res["loadavg_after"] = os.getloadavg()
    say("load average before/after: %s / %s (2-core machine; other jobs inflate 2-thread times)"
        % tuple("%.2f" % x[0] for x in (res["loadavg_before"], res["loadavg_after"])))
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


def main(argv=None):
    import argparse

    ap = argparse.ArgumentParser(prog="python -m sph.surface.bench", description=__doc__.split("\n")[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[128, 256, 512])
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--repeats", type=int, default=3, help="timed runs per entry (>= 3), after 1 warm-up")
    ap.add_argument("--particles", type=int, default=1_000_000, help="0 skips the particle benchmark")
    a = ap.parse_args(argv)
    return run_bench(sizes=tuple(a.sizes), threads=tuple(a.threads), repeats=a.repeats, particles=a.particles)


if __name__ == "__main__":
    main()
