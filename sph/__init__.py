"""sph-validate's SPH solver (README.md). Importing it sets the threading defaults of its Numba loops."""
import os

# GNU OpenMP with a short spin: a thread that finishes a parallel region waits actively for 1000 spins
# (~50 us) before it sleeps. A step launches ~8 parallel regions back to back; on this kind of 2-core VM
# waking a sleeping thread takes ~70 us (OMP_WAIT_POLICY=passive) and the workqueue layer ~150 us per
# launch, ~1 ms per step of a 9 ms step, while an unbounded spin (libgomp's default 300000 spins,
# OMP_WAIT_POLICY=active) takes a shared core from other work. GNU OpenMP is not fork-safe: process
# pools here use "spawn" (validation/sweep.py). Set either variable to override.
# Measured (session 8, bench tank at rest, 2 threads, /work/out-lead/s8/spin2*.log; the dam break at a/dx 160
# through the impact, `sph.bench_flow.flow`): on a host with nothing else running GOMP_SPINCOUNT=30000 makes 2
# threads 1.5-2x faster (0.39-0.44 -> 0.21 ms per step at 1.7k particles, 1.4-1.8 -> 1.0 ms at 12k, 3.0-4.4 -> 2.1-2.4
# ms at 34k; the a/dx 160 flow 5.9 -> 8.4 M fluid particle-steps/s), but with one other 2-thread process on the
# cores it makes them 12-20x slower (0.56 -> 11 ms at 1.7k, 1.7 -> 12 ms at 12k): so 1000 stays the default, and
# 30000 is for a machine a run has to itself (README, "Speed").
os.environ.setdefault("NUMBA_THREADING_LAYER", "omp")
os.environ.setdefault("GOMP_SPINCOUNT", "1000")
