"""sph-validate's SPH solver (README.md). Importing it sets the threading defaults of its Numba loops."""
import ctypes
import os
import sys


def _load_tbb():
    """Load oneTBB (the `tbb` dependency) by its path: pip installs libtbb.so.12 into <prefix>/lib, which the
    loader of a venv's Python does not search, and Numba's TBB layer opens the library by name (an already
    loaded one is found). True when it is loaded."""
    if not sys.platform.startswith("linux"):
        return False
    for d in dict.fromkeys((sys.prefix, sys.base_prefix)):
        path = os.path.join(d, "lib", "libtbb.so.12")
        if os.path.exists(path):
            try:
                ctypes.CDLL(path, mode=ctypes.RTLD_GLOBAL)
                return True
            except OSError:
                return False
    return False


# The threading layer: oneTBB (the `tbb` dependency, loaded here) unless NUMBA_THREADING_LAYER says otherwise,
# GNU OpenMP where TBB cannot be loaded. Measured (session 9, the bench tank on 2 threads, 3 runs alone and 2 runs
# beside a second such process, /work/out-lead/s9/layer.log): at 1.7k particles TBB takes 0.20-0.37 ms per step
# alone and 0.17-0.19 ms beside the other process, GNU OpenMP with the spin below 0.36-0.60 and 0.42-0.56 ms; at 12k
# 0.98-1.07 / 1.26-1.47 ms against 1.44-1.58 / 1.62-1.69 ms (TBB's idle workers neither spin on a shared core nor
# cost a wake-up per region). Session 10: `sph validate --quick` under TBB gives the same table to the digit as
# under GNU OpenMP (31 rows), in the same time (141-153 s against 154 s warm; its runs take one thread each); the
# a/dx 160 dam break on 2 threads 10.0 against 8.9 M particle-steps/s (README, "Speed"). (A failure met while trying
# it is not TBB's: tests/test_time_loop.py's tank3d, compiled loop vs Python stages to the bit, fails with GNU
# OpenMP too, at 34c9b58 as well, in `pytest -n 2` from an empty cache beside test_checkpoint.py, test_golden.py
# and test_threads.py; it passes alone and from a warm cache. Session 10 found a likely cause: a step module
# compiled in the process and the same module loaded from Numba's cache differ by rounding (droplet_3d: colour_pairs'
# normals, 6e-16 of acc after one evaluation; two fresh compiles agree to the bit, as do two cache loads), and two
# pytest workers on one empty cache can give a process some functions of each kind.)
# Numba's layer choices that take TBB first where it loads (numba/np/ufunc/parallel.py: _launch_threads)
TBB_FIRST = ("tbb", "default", "safe", "threadsafe", "forksafe")
TBB_LOADED = False
if "NUMBA_THREADING_LAYER" not in os.environ:
    TBB_LOADED = _load_tbb()
    os.environ["NUMBA_THREADING_LAYER"] = "tbb" if TBB_LOADED else "omp"
elif os.environ["NUMBA_THREADING_LAYER"] in TBB_FIRST:
    TBB_LOADED = _load_tbb()

# With GNU OpenMP (NUMBA_THREADING_LAYER=omp, or no TBB): a short spin: a thread that finishes a parallel region
# waits actively for 1000 spins (~50 us) before it sleeps. A Verlet step launches 6 parallel regions back to back;
# on this kind of 2-core VM waking a sleeping thread takes ~70 us (OMP_WAIT_POLICY=passive) and the workqueue
# layer ~150 us per launch, ~1 ms per step of a 9 ms step, while an unbounded spin (libgomp's default 300000 spins,
# OMP_WAIT_POLICY=active) takes a shared core from other work. GNU OpenMP is not fork-safe: process
# pools here use "spawn" (validation/sweep.py). Set either variable to override.
# Measured (session 8, bench tank at rest, 2 threads, /work/out-lead/s8/spin2*.log; the dam break at a/dx 160
# through the impact, `sph.bench_flow.flow`): on a host with nothing else running GOMP_SPINCOUNT=30000 makes 2
# threads 1.5-2x faster (0.39-0.44 -> 0.21 ms per step at 1.7k particles, 1.4-1.8 -> 1.0 ms at 12k, 3.0-4.4 -> 2.1-2.4
# ms at 34k; the a/dx 160 flow 5.9 -> 8.4 M fluid particle-steps/s), but with one other 2-thread process on the
# cores it makes them 12-20x slower (0.56 -> 11 ms at 1.7k, 1.7 -> 12 ms at 12k): so 1000 stays the default, and
# 30000 is for a machine a run has to itself (README, "Speed").
os.environ.setdefault("GOMP_SPINCOUNT", "1000")
