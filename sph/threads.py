"""How many Numba threads a run uses when the scene leaves it to the solver (numerics.threads = 0).

A parallel region costs a fixed ~10-70 us to wake the other thread on this kind of 2-core VM
(sph/__init__.py), and a step has ~10 of them, so a small run is faster on one thread, and two small
runs of a sweep then use the two cores. A run of n particles (fluid + wall) uses
min(available, 1 + n // PARALLEL_MIN_PARTICLES) threads: one below the threshold, where two threads
start to pay. Measured on this host idle (issue 16, dam_break_2d, Python loop): 2 threads slower than 1
at 1.7k and 4.9k particles (fluid + wall), even at 16k (3.13 vs 2.88 ms), 1.8x faster at 58k. With the
compiled loop (`sph bench --steps-only`, bench tank, load ~1 on the 2 cores): 1 thread 0.19 / 1.32 /
12.8 ms per step at 1.7k / 12.3k / 107k particles, 2 threads 0.51 / 1.53 / 7.9 ms; the fits give
2 threads a fixed 0.42 ms per step (the regions' wake-ups) and 67 ns per particle against 116 ns on one,
so they break even near 16k-20k particles: the threshold is 20k with GNU OpenMP. With oneTBB (the default
layer, sph/__init__.py) a region costs less: session 10, the bench tank (`sph.bench_flow.time_steps`, best of 2
blocks of 5, 2 runs, /work/out-lead/s10/layer/be.log) 1 thread against 2 at 4.3k / 6.7k / 10.1k / 14.5k particles:
0.42 / 0.71-0.73 / 1.03-1.06 / 1.43-1.49 ms against 0.48-0.51 / 0.77-0.84 / 0.94-1.06 / 1.10-1.12 ms (GNU
OpenMP in the same session: 0.62-0.87 / 1.04-1.22 / 1.33-1.39 / 1.53-1.68 ms on 2 threads): they break even near
10k, the threshold there.
The environment variable SPH_PARALLEL_MIN_PARTICLES overrides the threshold (0: always all threads).
"""
import os

PARALLEL_MIN_PARTICLES = {"tbb": 10_000, "omp": 20_000}  # by threading layer (module docstring)


def parallel_min_particles():
    """The threshold: $SPH_PARALLEL_MIN_PARTICLES, else PARALLEL_MIN_PARTICLES of the threading layer
    (ValueError naming the variable if it is not a non-negative integer)."""
    v = os.environ.get("SPH_PARALLEL_MIN_PARTICLES")
    if v is None or v == "":
        return PARALLEL_MIN_PARTICLES["tbb" if os.environ.get("NUMBA_THREADING_LAYER") == "tbb" else "omp"]
    try:
        n = int(v)
    except ValueError:
        n = -1
    if n < 0:
        raise ValueError(f"SPH_PARALLEL_MIN_PARTICLES = {v!r}: expected a non-negative integer of particles")
    return n


def threads_for(n_particles, available):
    """Threads for a run of n_particles with `available` threads (module docstring)."""
    per = parallel_min_particles()
    if per == 0:
        return max(1, available)
    return max(1, min(available, 1 + n_particles // per))
