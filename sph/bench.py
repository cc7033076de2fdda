"""Solver benchmark: particle-steps per second, cost per pair, compile times, cost of each physics term.

``python -m sph.bench [--json FILE] [--quick] [--steps-only]`` (``sph bench --json FILE``) prints the
whole-step tables of sph.bench_flow (ms/step over N in 2D and 3D with the fixed cost per step, the dam
break through its impact), then one table per term, and optionally writes everything as JSON. The case is a 2D dam-break-like tank: a block of fluid on the
floor of a tank about 3 times as long (walls x-, x+, y-, empty space above and beside the block),
Wendland C2, h = 1.3 dx, Tait EOS, morris_1997 viscosity, gravity, Verlet. Two density sets:

- ``dambreak``: continuity + fourtakas_2019 diffusion (the realistic set);
- ``continuity``: the plain continuity equation.

Rates are *fluid* particle-steps per second of ``Simulation.step()`` (update + sort + evaluate + the
guard-rail reductions), medians over blocks of steps after a warm-up, at 1 and 2 Numba threads.
Particles are re-sorted when one has moved SKIN H / 2 since the last sort (sph.cells.SKIN); the
benchmark's steps start from rest and sort rarely, so each rate is also measured with a sort forced
every step ("(sorted)"), the bound for a fast flow (a developed dam break sorts about every 5 steps).
Candidates are the (i, j) the pair pass evaluates (half stencil, x windows), in contiguous runs.
The cost per pair is the time of a step (and of the interactions pass) divided by the number of
unordered pairs closer than the support radius with at least one fluid particle, counted once.
Compile times are measured in subprocesses with empty cache directories (SPH_CACHE_DIR and
NUMBA_CACHE_DIR, so nothing of sph's own kernels is reused either) and again with the same (now
warm) directories. Threads: GNU OpenMP with a short spin (sph/__init__.py sets the defaults).
"""
import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numba
import numpy as np
from numba import njit, prange

from .bench_scenes import SETS, tank_scene
from .integrate import Simulation
from .state import build_particles
from .timestep import time_step

# the cost of leaving terms out: same particles, plain continuity
TERM_SETS = {
    "pressure+viscosity": dict(density="continuity", density_diffusion="none", gravity="none"),
    "+gravity": dict(density="continuity", density_diffusion="none", gravity=[0.0, -9.81]),
    "+surface_tension": dict(density="continuity", density_diffusion="none", gravity=[0.0, -9.81],
                             surface_tension="csf_lsq"),
}


@njit(cache=True, parallel=True)
def _count_pairs(pos, fl, start, lo, cell, ncell, H):
    """Unordered pairs (i < j) with |r_ij| < H and at least one fluid particle, counted once."""
    n = pos.shape[1]
    pairs = np.zeros(n, dtype=np.int64)
    for i in prange(n):
        cx = min(max(int((pos[0, i] - lo[0]) / cell[0]), 0), ncell[0] - 1)
        cy = min(max(int((pos[1, i] - lo[1]) / cell[1]), 0), ncell[1] - 1)
        for oy in range(-1, 2):
            y = cy + oy
            if y < 0 or y >= ncell[1]:
                continue
            for ox in range(-1, 2):
                x = cx + ox
                if x < 0 or x >= ncell[0]:
                    continue
                k = x + ncell[0] * y
                for j in range(start[k], start[k + 1]):
                    if j <= i or (fl[i] == 0.0 and fl[j] == 0.0):
                        continue
                    dx = pos[0, i] - pos[0, j]
                    dy = pos[1, i] - pos[1, j]
                    if dx * dx + dy * dy < H * H:
                        pairs[i] += 1
    return pairs.sum()


def _candidates(sim):
    """Candidates (i, j) the pair pass evaluates (half stencil, x windows with their padding: the step's
    own _pair_run) and the number of contiguous runs they come in, for the current cells; 2D, x not
    periodic."""
    pair_run, JR, NSCR = sim.mod._pair_run, sim.mod.JR, sim.mod.NSCR

    @njit
    def count(px, py, start, lo, cell, ncell, L, H, wx):
        tot = 0
        runs = 0
        nx = ncell[0]
        ws = np.zeros((1, NSCR), np.int64)
        for c in range(start.shape[0] - 1):
            cx = c % nx
            cy = c // nx
            ws[:] = 0
            for i in range(start[c], start[c + 1]):
                for row in range(2):
                    pair_run(row, 0, i, c, cx, cy, 0, start, ncell, px[i], py[i], 0.0, lo, cell, L, H, wx, px, ws, 0)
                    tot += ws[0, JR + 1] - ws[0, JR]
                    runs += ws[0, JR + 1] > ws[0, JR]
        return tot, runs

    G = sim.grid
    return count(sim.P.pos[0], sim.P.pos[1], sim.start, G.lo, G.cell, G.ncell, G.length, sim.cells.H, sim.x_window())


def _prepared(scene, particles=None):
    sim = Simulation(scene, particles.copy() if particles is not None else None)
    sim.initialise()
    for _ in range(2):
        sim.step()
    return sim


def _step_rate(sim, threads, blocks, steps):
    """Median seconds per Simulation.step() over `blocks` blocks of `steps` steps."""
    numba.set_num_threads(threads)
    sim.step()
    per = []
    for _ in range(blocks):
        t0 = time.perf_counter()
        for _ in range(steps):
            sim.step()
        per.append((time.perf_counter() - t0) / steps)
    return statistics.median(per), per


def _stage_profile(sim, threads, steps):
    """Median seconds per stage of Simulation.advance(): update (the Verlet update with the
    guard-rail reductions and the displacement, one pass), sort, density/EOS, walls, normals,
    interactions, stats (max |a| after the evaluation)."""
    numba.set_num_threads(threads)
    rows = []
    for _ in range(steps):
        t = {}
        dt, _ = time_step(sim.scene, sim.stats["umax"], sim.stats["amax"])
        sim.dt = dt
        sim.advance(dt, timings=t)
        rows.append(t)
    return {k: statistics.median(r.get(k, 0.0) for r in rows) for k in rows[0]}


_COMPILE_SNIPPET = """
import time, json, sys
t0 = time.perf_counter()
from sph.bench import tank_scene, SETS
from sph.integrate import Simulation
t1 = time.perf_counter()
sim = Simulation(tank_scene(2000, SETS["dambreak"]))
sim.initialise()
sim.step()
t2 = time.perf_counter()
print(json.dumps({"import_s": t1 - t0, "compile_and_first_step_s": t2 - t1}))
"""


def compile_times():
    """Cold (empty SPH_CACHE_DIR and NUMBA_CACHE_DIR) and warm (same directories) start, in subprocesses."""
    out = {}
    with tempfile.TemporaryDirectory(prefix="sph_bench_cache_") as d:
        env = dict(os.environ, SPH_CACHE_DIR=os.path.join(d, "sph"), NUMBA_CACHE_DIR=os.path.join(d, "numba"))
        for label in ("cold", "warm"):
            t0 = time.perf_counter()
            r = subprocess.run([sys.executable, "-c", _COMPILE_SNIPPET], env=env, capture_output=True,
                               text=True, check=True)
            wall = time.perf_counter() - t0
            res = json.loads(r.stdout.strip().splitlines()[-1])
            res["process_s"] = wall
            out[label] = res
    return out


def run_bench(n_fluid=(50_000, 100_000), threads=(1, 2), blocks=5, steps=5, compile=True, log=print):
    """All benchmark numbers as a dict (see the module docstring)."""
    max_threads = numba.config.NUMBA_NUM_THREADS
    threads = [t for t in threads if t <= max_threads]
    res = {"machine": {"python": sys.version.split()[0], "numba": numba.__version__, "numpy": np.__version__,
                       "cpu": platform.processor() or platform.machine(), "cores": os.cpu_count(),
                       "numba_threads_max": max_threads, "threading_layer": os.environ.get("NUMBA_THREADING_LAYER"),
                       "gomp_spincount": os.environ.get("GOMP_SPINCOUNT"),
                       "omp_wait_policy": os.environ.get("OMP_WAIT_POLICY"),
                       "loadavg_at_start": os.getloadavg()},
           "method": {"blocks": blocks, "steps_per_block": steps, "statistic": "median over blocks",
                      "rate_unit": "fluid particle-steps per second of Simulation.step()"},
           "cases": [], "terms": None, "compile": None}
    old_threads = numba.get_num_threads()
    try:
        for n in n_fluid:
            for set_name, phys in SETS.items():
                scene = tank_scene(n, phys)
                sim = _prepared(scene)
                nf, nt = sim.P.n_fluid, sim.P.n
                G = sim.grid
                npair = _count_pairs(sim.P.pos, sim.P.fl, sim.start, G.lo, G.cell, G.ncell, scene.H)
                ncand, nruns = _candidates(sim)
                case = {"n_fluid_target": n, "set": set_name, "n_fluid": nf, "n_total": nt,
                        "n_wall": nt - nf, "pairs": int(npair), "candidates": int(ncand),
                        "pairs_per_fluid": npair / nf, "candidates_per_particle": ncand / nt,
                        "runs_per_particle": nruns / nt, "threads": {}}
                for th in threads:
                    s0, k0 = sim.sorts, sim.steps
                    med, per = _step_rate(sim, th, blocks, steps)
                    sorts = (sim.sorts - s0) / (sim.steps - k0)
                    sim.resort_always = True
                    med_sort, _ = _step_rate(sim, th, blocks, steps)
                    sim.resort_always = False
                    prof = _stage_profile(sim, th, steps)
                    case["threads"][str(th)] = {
                        "step_s": med, "step_s_blocks": per, "rate": nf / med,
                        "step_s_best": min(per), "rate_best_block": nf / min(per),
                        "ns_per_pair_step": med / npair * 1e9,
                        "ns_per_pair_interactions": prof["interactions"] / npair * 1e9,
                        "sorts_per_step": sorts, "step_s_sort_every_step": med_sort,
                        "rate_sort_every_step": nf / med_sort, "stages_s": prof}
                    log(f"  {set_name:10s} n_fluid={nf:7d} threads={th}: {nf / med / 1e6:6.2f} M particle-steps/s"
                        f"  ({med * 1e3:.2f} ms/step, {sorts:.2f} sorts/step); sorting every step "
                        f"{nf / med_sort / 1e6:.2f} M/s")
                res["cases"].append(case)
        # the cost of each term, on the same particles (the largest case), 2 threads (or the most available)
        th = max(threads)
        n = max(n_fluid)
        P = build_particles(tank_scene(n, TERM_SETS["+gravity"]))
        # the sets' blocks alternate (forward, then backward), so that a slower stretch of a noisy host falls on
        # every set alike: measured one set after another, "+gravity" came out at 0.64x the set without it
        sims = {name: _prepared(tank_scene(n, phys), P) for name, phys in TERM_SETS.items()}
        per = {name: [] for name in sims}
        for b in range(blocks):
            for name in (list(sims) if b % 2 == 0 else list(sims)[::-1]):
                per[name] += _step_rate(sims[name], th, 1, steps)[1]
        terms = {}
        for name, sim in sims.items():
            med = statistics.median(per[name])
            terms[name] = {"step_s": med, "stages_s": _stage_profile(sim, th, steps)}
            log(f"  terms {name:20s}: {med * 1e3:.2f} ms/step")
        base = terms["pressure+viscosity"]["step_s"]
        for v in terms.values():
            v["ratio"] = v["step_s"] / base
        res["terms"] = {"threads": th, "n_fluid": n, "sets": terms}
    finally:
        numba.set_num_threads(old_threads)
    if compile:
        res["compile"] = compile_times()
    res["machine"]["loadavg_at_end"] = os.getloadavg()
    return res


def format_table(res):
    lines = []
    stages = ["update", "sort", "density_eos", "walls", "normals", "interactions", "stats"]
    lines.append(f"{'case':<22}{'thr':>4}{'M p-steps/s':>12}{'(sorted)':>10}{'ms/step':>9}{'ns/pair':>9}{'ns/pair int':>12}  "
                 + " ".join(f"{s[:6]:>6}" for s in stages) + "  (ms)")
    for c in res["cases"]:
        for th, r in c["threads"].items():
            name = f"{c['set']} {c['n_fluid'] // 1000}k"
            lines.append(f"{name:<22}{th:>4}{r['rate'] / 1e6:>12.2f}{r['rate_sort_every_step'] / 1e6:>10.2f}"
                         f"{r['step_s'] * 1e3:>9.2f}"
                         f"{r['ns_per_pair_step']:>9.2f}{r['ns_per_pair_interactions']:>12.2f}  "
                         + " ".join(f"{r['stages_s'].get(s, 0.0) * 1e3:>6.2f}" for s in stages))
    for c in res["cases"][:2]:
        sorts = ", ".join(f"{r['sorts_per_step']:.2f}" for r in c["threads"].values())
        lines.append(f"  {c['set']} {c['n_fluid']}: {c['n_wall']} wall particles, {c['pairs_per_fluid']:.1f} pairs "
                     f"per fluid particle; the pair pass evaluates {c['candidates_per_particle']:.1f} candidates "
                     f"per particle in {c['runs_per_particle']:.2f} runs; sorts per step {sorts}")
    t = res["terms"]
    if t:
        lines.append(f"terms ({t['n_fluid']} fluid, {t['threads']} threads, same particles):")
        for name, v in t["sets"].items():
            lines.append(f"  {name:<22}{v['step_s'] * 1e3:>8.2f} ms/step  x{v['ratio']:.3f}  "
                         + " ".join(f"{s[:6]}={v['stages_s'].get(s, 0.0) * 1e3:.2f}" for s in stages))
    if res["compile"]:
        for k, v in res["compile"].items():
            lines.append(f"compile {k}: {v['compile_and_first_step_s']:.2f} s to the first step "
                         f"(import {v['import_s']:.2f} s, process {v['process_s']:.2f} s)")
    m = res["machine"]
    lines.append(f"load average (1 min) at start {m['loadavg_at_start'][0]:.2f}, at end "
                 f"{m.get('loadavg_at_end', (float('nan'),))[0]:.2f} on {m['cores']} cores (other processes share them)")
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(prog="sph bench", description=__doc__.split("\n")[0])
    ap.add_argument("--json", help="write the results as JSON to this file")
    ap.add_argument("--quick", action="store_true",
                    help="the term tables at 100k only, fewer repeats, no compile timing; the step tables at "
                         "1k-100k in 2D and 1k-10k in 3D, the flow at a/dx 40")
    ap.add_argument("--no-compile", action="store_true", help="skip the compile-time subprocesses")
    ap.add_argument("--no-surface", action="store_true", help="skip the free-surface (marching cubes) benchmark")
    ap.add_argument("--device", choices=("cpu", "cuda"), default="cpu",
                    help="cuda: particle-steps/s on the GPU beside the CPU (sph/cuda/bench.py)")
    ap.add_argument("--steps-only", action="store_true",
                    help="only the whole-step tables (sph.bench_flow: scaling over N, the dam break flow)")
    a, rest = ap.parse_known_args(argv)
    if a.json and not Path(a.json).resolve().parent.is_dir():  # said now, not after the benchmarks' minutes
        ap.error(f"--json {a.json}: its folder {Path(a.json).resolve().parent} does not exist")
    if a.device == "cuda":
        from .cuda.bench import main as cuda_bench

        return cuda_bench(rest + (["--json", a.json] if a.json else []) + (["--quick"] if a.quick else []))
    if rest:
        ap.error(f"unrecognized arguments: {' '.join(rest)}")
    from . import bench_flow

    print("whole steps (compiled loop): ms/step over N, fixed cost = intercept of ms/step vs N", flush=True)
    steps = {"scaling": bench_flow.scaling(n_2d=bench_flow.N_2D[:3] if a.quick else bench_flow.N_2D,
                                           n_3d=bench_flow.N_3D[:2] if a.quick else bench_flow.N_3D,
                                           blocks=3 if a.quick else 5)}
    steps["flow"] = bench_flow.flow(resolution=40.0 if a.quick else 160.0)
    steps["small_flow"] = bench_flow.small_flow()
    if a.steps_only:
        if a.json:
            from .io import write_json

            write_json(a.json, {"steps": steps})
        return 0
    kw = dict(n_fluid=(100_000,), blocks=3, steps=3, compile=False) if a.quick else {}
    if a.no_compile:
        kw["compile"] = False
    res = run_bench(**kw)
    print(format_table(res), flush=True)
    out = {"solver": res, "steps": steps}
    if not a.no_surface:
        from .surface.bench import run_bench as surface_bench

        print("\nfree surface: HistoPyramid marching cubes vs VTK flying edges vs skimage", flush=True)
        out["surface"] = surface_bench(sizes=(128, 256) if a.quick else (128, 256, 512),
                                       particles=0 if a.quick else 1_000_000)
    if a.json:
        from .io import write_json

        write_json(a.json, out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
