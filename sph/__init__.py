"""sph-validate's SPH solver (README.md). Importing it sets the threading defaults of its Numba loops."""
import os

# GNU OpenMP with a short spin: a thread that finishes a parallel region waits actively for 1000 spins
# (~50 us) before it sleeps. A step launches ~8 parallel regions back to back; on this kind of 2-core VM
# waking a sleeping thread takes ~70 us (OMP_WAIT_POLICY=passive) and the workqueue layer ~150 us per
# launch, ~1 ms per step of a 9 ms step, while an unbounded spin (libgomp's default 300000 spins,
# OMP_WAIT_POLICY=active) takes a shared core from other work. GNU OpenMP is not fork-safe: process
# pools here use "spawn" (validation/sweep.py). Set either variable to override.
os.environ.setdefault("NUMBA_THREADING_LAYER", "omp")
os.environ.setdefault("GOMP_SPINCOUNT", "1000")
