"""Benchmarks of whole steps as runs take them (sph bench, after the per-term tables of sph.bench):

- scaling: ms per step and fluid particle-steps per second of the compiled time loop (sph.stepper:
  chunks of steps, as run() takes them) for the bench tank (sph.bench.tank_scene: a block of fluid
  collapsing in a tank, Wendland C2, Tait, delta-SPH, Verlet) at N = 1k, 10k, 100k, 1M fluid particles
  in 2D and 1k, 10k, 100k in 3D, on 1 and 2 threads; and the fixed cost of a step, the intercept a of
  the fit ms/step = a + b N (least squares weighted by 1/ms, so each point counts by its relative
  error and the small N set the intercept; scipy.optimize.curve_fit, with its standard error).
- flow: cases/dam_break_2d.toml at a/dx = 160 (51k fluid particles) through the impact on the far wall
  (t = 0.3 s; the front reaches it at t ~ 0.22 s), with delta_eta = 0.1 as cases/dam_break_2d_long.toml
  sets it for the runs past the impact (without it a/dx = 160 stops at t = 0.235 s on the density guard
  rail, measured), timed per window of simulated time (collapse, surge, impact), with run() as `sph run`
  takes it; --quick: a/dx = 40. Rates are given per fluid particle and per particle (fluid + wall).
- small_flow: the same at a/dx = 20 (1,658 particles), on 1 and on 2 threads as set, alternated.
Each figure is the median of `blocks` blocks of timed steps after a warm-up.
"""
import math
import statistics
import time
from pathlib import Path

import numba
import numpy as np

from .bench_scenes import SETS, tank_scene, tank_scene_3d
from .guards import Unstable
from .integrate import Simulation, run
from .scene import load_scene
from .threads import threads_for

DAM = Path(__file__).resolve().parents[1] / "cases" / "dam_break_2d.toml"
N_2D = (1_000, 10_000, 100_000, 1_000_000)
N_3D = (1_000, 10_000, 100_000)
WINDOWS = (0.0, 0.1, 0.2, 0.3)  # s: collapse, surge, impact (dam_break_2d)


def time_steps(sim, threads, blocks=5, min_seconds=0.2, steps=None):
    """(wall, cpu): median seconds per step of the compiled loop over `blocks` blocks of at least
    min_seconds each (or of `steps` steps: the same stretch of the flow for two solvers), in wall time and in CPU time of the process (all its threads; on a shared host
    the CPU time of one thread is what a step costs when the process is not waiting for a core)."""
    numba.set_num_threads(threads)
    if hasattr(sim, "stepper"):
        def advance(n):
            sim.stepper.advance(n, 2**62)
    else:  # a solver from before the compiled loop (a before/after comparison): Simulation.step()
        def advance(n):
            for _ in range(n):
                sim.step()
    t0 = time.perf_counter()
    advance(3)  # warm-up (and the block size)
    n = steps or max(1, int(min_seconds / max((time.perf_counter() - t0) / 3, 1e-9)))
    per, cpu = [], []
    for _ in range(blocks):
        s0, t0, c0 = sim.steps, time.perf_counter(), time.process_time()
        advance(n)
        per.append((time.perf_counter() - t0) / (sim.steps - s0))
        cpu.append((time.process_time() - c0) / (sim.steps - s0))
    return statistics.median(per), statistics.median(cpu)


def fit_fixed_cost(ns, ms):
    """(a, b, standard error of a): ms/step = a + b N, weighted by 1/ms (module docstring)."""
    from scipy.optimize import curve_fit

    ns, ms = np.asarray(ns, dtype=float), np.asarray(ms, dtype=float)
    p, cov = curve_fit(lambda n, a, b: a + b * n, ns, ms, p0=(ms.min(), ms.max() / ns.max()), sigma=ms)
    return float(p[0]), float(p[1]), float(math.sqrt(cov[0, 0]))


def scaling(n_2d=N_2D, n_3d=N_3D, threads=(1, 2), blocks=5, log=print):
    """{"rows": [...], "fits": [...]}: ms/step and rates per (dim, N, threads), and each fixed cost."""
    
    rows = []
    max_t = numba.config.NUMBA_NUM_THREADS
    for dim, ns in ((2, n_2d), (3, n_3d)):
        for n in ns:
            scene = tank_scene(n, SETS["dambreak"]) if dim == 2 else tank_scene_3d(n)
            sim = Simulation(scene)
            sim.initialise()
            for th in (t for t in threads if t <= max_t):
                s, c = time_steps(sim, th, blocks)
                rows.append({"dim": dim, "n_fluid": sim.P.n_fluid, "n_total": sim.P.n, "threads": th,
                             "ms_per_step": s * 1e3, "rate": sim.P.n_fluid / s, "rate_all": sim.P.n / s,
                             "cpu_ms_per_step": c * 1e3})
                log(f"  {dim}D n_fluid={sim.P.n_fluid:8d} (+{sim.P.n - sim.P.n_fluid} wall) threads={th}: "
                    f"{s * 1e3:9.3f} ms/step  {sim.P.n_fluid / s / 1e6:6.2f} M fluid particle-steps/s "
                    f"({sim.P.n / s / 1e6:.2f} M with walls)  "
                    f"(CPU {c * 1e3:.3f} ms/step)")
    fits = []
    for dim in (2, 3):
        for th in threads:
            r = [x for x in rows if x["dim"] == dim and x["threads"] == th]
            if len(r) == 2:  # a line through two points: no error, nothing to fit (--quick's 3D)
                log(f"  {dim}D threads={th}: fixed cost per step not fitted (2 sizes; it needs 3 or more)")
            for clock in ("ms_per_step", "cpu_ms_per_step") if len(r) >= 3 else ():
                a, b, ea = fit_fixed_cost([x["n_total"] for x in r], [x[clock] for x in r])
                fits.append({"dim": dim, "threads": th, "clock": clock[:-12] or "wall", "fixed_us": a * 1e3,
                             "fixed_us_stderr": ea * 1e3, "ns_per_particle_step": b * 1e6})
                log(f"  {dim}D threads={th} ({fits[-1]['clock']}): fixed cost per step {a * 1e3:.1f} +- "
                    f"{ea * 1e3:.1f} us, {b * 1e6:.1f} ns per particle (fluid + wall) and step")
    return {"rows": rows, "fits": fits}


def flow(resolution=160.0, windows=WINDOWS, threads=2, log=print, as_set=False):
    """The dam break through the impact: fluid particle-steps per second in each window of simulated
    time and over the whole run, steps and sorts per window; `threads` available, of which the run uses
    as many as `sph run` would (sph.threads.threads_for: one below 10k particles with TBB, 20k with GNU
    OpenMP), or all of them with as_set."""
    scene = load_scene(DAM, {"numerics.resolution": resolution, "numerics.t_end": windows[-1],
                             "physics.delta_eta": 0.1})  # as dam_break_2d_long (module docstring)
    sim = Simulation(scene)
    threads = min(threads, numba.config.NUMBA_NUM_THREADS)
    used = threads if as_set else threads_for(sim.P.n, threads)
    numba.set_num_threads(used)
    sim.initialise()
    marks = []

    def mark(s):
        marks.append((s.t, s.steps, s.sorts, time.perf_counter()))

    t0 = time.perf_counter()
    stopped = None
    try:
        run(sim, output_times=windows[1:], on_output=mark)
    except Unstable as e:  # a guard rail: the rates up to it, and the reason said, not a traceback
        mark(sim)
        stopped = str(e)
    nf = sim.P.n_fluid
    out = {"resolution": resolution, "n_fluid": nf, "n_wall": sim.P.n - nf, "threads": threads, "threads_used": used,
           "wall_s": time.perf_counter() - t0, "steps": sim.steps, "windows": [], "stopped": stopped}
    for (ta, na, sa, wa), (tb, nb, sb, wb) in zip(marks, marks[1:]):
        w = {"t0": ta, "t1": tb, "steps": nb - na, "sorts_per_step": (sb - sa) / max(nb - na, 1),
             "ms_per_step": (wb - wa) / max(nb - na, 1) * 1e3, "rate": nf * (nb - na) / (wb - wa),
             "rate_all": sim.P.n * (nb - na) / (wb - wa)}
        out["windows"].append(w)
        log(f"  dam break a/dx={resolution:g} t {ta:.2f}-{tb:.2f} s: {w['steps']} steps, "
            f"{w['ms_per_step']:.3f} ms/step, {w['rate'] / 1e6:.2f} M fluid particle-steps/s "
            f"({w['rate_all'] / 1e6:.2f} M with walls), {w['sorts_per_step']:.2f} sorts/step")
    out["rate"] = nf * (marks[-1][1] - marks[0][1]) / (marks[-1][3] - marks[0][3])
    out["rate_all"] = out["rate"] * sim.P.n / nf
    log(f"  dam break a/dx={resolution:g}, {nf} fluid + {out['n_wall']} wall, {used} of {threads} threads: "
        f"{out['rate'] / 1e6:.2f} M fluid particle-steps/s ({out['rate_all'] / 1e6:.2f} M with walls) over "
        f"t = 0-{marks[-1][0]:g} s ({sim.steps} steps)")
    if stopped:
        log(f"  dam break a/dx={resolution:g}: STOPPED before t = {windows[-1]:g} s: {stopped}")
    return out


def small_flow(resolution=20.0, threads=(1, 2), repeats=2, log=print):
    """The dam break at a/dx = 20 (800 fluid + 858 wall particles: issue 16's small case) through the impact on
    each thread count as set (not sph.threads.threads_for, which puts it on one), the counts alternated
    `repeats` times: {threads: the runs' flow() results}, and a line each with the median rate per particle
    (fluid + wall, as the issue counts them) and per fluid particle."""
    runs = {th: [] for th in threads if th <= numba.config.NUMBA_NUM_THREADS}
    for _ in range(repeats):
        for th in runs:
            runs[th].append(flow(resolution, threads=th, log=lambda s: None, as_set=True))
    for th, rs in runs.items():
        r = rs[0]
        for x in rs:
            if x["stopped"]:
                log(f"  dam break a/dx={resolution:g} on {th} thread(s): STOPPED: {x['stopped']}")
        log(f"  dam break a/dx={resolution:g}, {r['n_fluid']} fluid + {r['n_wall']} wall, {th} thread(s) set: "
            f"{statistics.median(x['rate_all'] for x in rs) / 1e6:.2f} M particle-steps/s with walls "
            f"({statistics.median(x['rate'] for x in rs) / 1e6:.2f} M fluid), median of {len(rs)} runs of "
            f"t = 0-{WINDOWS[-1]:g} s ({r['steps']} steps)")
    return runs
