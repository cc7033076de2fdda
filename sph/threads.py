"""How many Numba threads a run uses when the scene leaves it to the solver (numerics.threads = 0).

A parallel region costs a fixed ~10-70 us to wake the other thread on this kind of 2-core VM
(sph/__init__.py), and a Verlet step has 6 of them (11 before session 25, when np.zeros and array expressions in
the guard rails' reductions were regions of their own), so a small run is faster on one thread, and two small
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

The threshold was measured on the bench tank (2D, no surface tension) on one host; a 3D drop with surface
tension and shifting does ~50x its work per particle, and where two threads break even depends on the host.
So a run the threshold puts on one thread while more are available is timed (`ThreadTrial`): once a chunk
of its compiled steps takes more than TRY_MS per step, it tries all the threads against one and keeps the
faster. The thread count never changes the numbers (tests/test_threads.py), only the time. Session 22's
host (an Intel Xeon at 2.0 GHz, 2 cores, oneTBB, idle; ms per step on 1 / 2 threads, alternated in one
process): droplet_3d at R/dx 10 (4,389 particles) 17.6 / 10.3, at 8 (2,271) 9.6 / 5.4; dam_break_3d at 8
(13,268) 6.0 / 3.8; taylor_green_2d at 50 (2,500) 5.7 / 3.1; dam_break_2d at 40 (4,898) 1.23 / 0.76, at 20
(1,658) 0.46 / 0.38; couette_2d at 20 (520) 0.67 / 0.49: two threads paid at every size here.
"""
import os

from . import TBB_FIRST, TBB_LOADED

PARALLEL_MIN_PARTICLES = {"tbb": 10_000, "omp": 20_000}  # by threading layer (module docstring)


def parallel_min_particles():
    """The threshold: $SPH_PARALLEL_MIN_PARTICLES, else PARALLEL_MIN_PARTICLES of the threading layer
    (ValueError naming the variable if it is not a non-negative integer)."""
    v = os.environ.get("SPH_PARALLEL_MIN_PARTICLES")
    if v is None or v == "":
        layer = os.environ.get("NUMBA_THREADING_LAYER")
        return PARALLEL_MIN_PARTICLES["tbb" if layer == "tbb" or (layer in TBB_FIRST and TBB_LOADED) else "omp"]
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


TRY_MS = 0.3  # one thread's ms per step from which a run tries all threads (below 0.3 ms a run is short anyway)


def thread_trial(setting, run_threads, available):
    """The ThreadTrial of a run with numerics.threads = `setting` that threads_for gave `run_threads` of the
    caller's `available`, or None: only a run left to the solver (0) and put on one thread while more are
    available (one that threads_for gave several keeps them)."""
    return ThreadTrial(available) if setting == 0 and run_threads == 1 < available else None


class ThreadTrial:
    """Threads by measurement for a run below the particle threshold with `available` > 1 threads
    (numerics.threads = 0): `after_chunk(steps, seconds)` after each chunk of compiled steps. It watches
    the chunks on one thread; once one took more than TRY_MS per step, the chunks alternate between
    `available` threads and one until each has TRIALS timed chunks, and the run goes on with the faster
    (the least seconds per step of each: noise only slows a chunk). After RECHECK_S seconds of chunks it
    tries again (what else the machine runs may have changed: two threads lose where a core is busy).
    Chunks shorter than MIN_S, and the one that compiled the time loop, are not timed. `threads` is the count in
    use; `ms_per_step` the last trial's figures ({} when none ran); `trials` how many trials ran; `steps` the steps
    each count ran; `record` what summary.json says of it."""

    TRIALS = 2
    MIN_S = 0.03
    RECHECK_S = 20.0

    def __init__(self, available):
        self.available = available
        self.threads = 1
        self.state = "watch"  # watch -> trial -> done -> trial (after RECHECK_S) -> done ...
        self.samples = {1: [], available: []}
        self.best = {}
        self.trials = 0
        self.since = 0.0
        self.kept = None  # the count a finished trial chose
        self.steps = {}
        self._use(1)

    @property
    def ms_per_step(self):
        return {k: 1e3 * v for k, v in self.best.items()}

    def _use(self, k):
        import numba

        self.threads = k
        numba.set_num_threads(k)

    def after_chunk(self, steps, seconds):
        """A chunk of `steps` steps took `seconds` (None: not timed, the chunk that compiled the time loop)."""
        if steps > 0:
            self.steps[self.threads] = self.steps.get(self.threads, 0) + steps
        if steps <= 0 or seconds is None or seconds < self.MIN_S:
            return
        per = seconds / steps
        if self.state == "watch":
            if per * 1e3 <= TRY_MS:
                return
            self.state = "trial"
        elif self.state == "done":
            self.since += seconds
            if self.since < self.RECHECK_S:
                return
            self.state = "trial"
            self.samples = {1: [], self.available: []}
        self.samples[self.threads].append(per)
        if all(len(v) >= self.TRIALS for v in self.samples.values()):
            self.best = {k: min(v) for k, v in self.samples.items()}
            self.kept = min(self.best, key=lambda k: (self.best[k], k))
            self._use(self.kept)
            self.state = "done"
            self.trials += 1
            self.since = 0.0
        else:
            self._use(self.available if self.threads == 1 else 1)

    def record(self, steps):
        """summary.json's keys for a run with this trial that took `steps` steps in this process (a chunk it stopped
        in, unstable or interrupted, never reached after_chunk: its steps count on the threads in use).
        threads_trial: "not needed" (no chunk took over TRY_MS per step: one thread throughout), "done", or "under
        way" (the run ended inside a trial, a first one or a recheck); threads: the count kept (1 when not needed,
        the last finished trial's choice, None while the first trial was under way: no verdict yet)."""
        by = dict(self.steps)
        if steps > sum(by.values()):
            by[self.threads] = by.get(self.threads, 0) + steps - sum(by.values())
        state = {"watch": "not needed", "trial": "under way", "done": "done"}[self.state]
        return {"threads": 1 if state == "not needed" else self.kept, "threads_trial": state,
                "threads_trial_ms_per_step": self.ms_per_step, "threads_steps": dict(sorted(by.items()))}
