"""`make bench-peers`: PySPH 1.0b2's own 2D dam break beside the same scene in this project (issue 16).

Runs `pysph run dam_break_2d --openmp --tf T` (PySPH's example as shipped, its default scheme wcsph) and
`sph run cases/peers/pysph_dam_break_2d.toml` (the same geometry, particle count, end time, c0 and alpha;
the scene's header lists what still differs) one after the other, alternated (P, S, P, S, ...), each as a
whole process (wall clock from start to exit, startup and output included), both on the same threads
(OMP_NUM_THREADS = NUMBA_NUM_THREADS, OMP_WAIT_POLICY=passive). One short untimed run of each first
warms PySPH's compiled-extension cache (~/.pysph/source) and this project's Numba cache ($SPH_CACHE_DIR).

Printed and written (out/bench_peers/: runs.csv, fronts.csv, summary.json):
- the median whole-process time of each code and the ratio PySPH / this project;
- particle-steps per second = particles (fluid + wall) x steps / time-stepping wall, PySPH's steps and
  counts read from its log (`dam_break_2d.log`: "No of particles", the last "iteration N"), its
  time-stepping wall from `dam_break_2d.info` ("cpu_time", the wall clock of its solver loop); ours from
  summary.json (wall_time_s - compile_time_s);
- the front error of both against Martin & Moyce 1952 (validation.metrics.front_metrics), with one
  front for both: Z = (largest x of any fluid particle + dx/2 - wall face)/a at each output. PySPH's
  particle files (.npz) hold object arrays that need pickle to load, so they are not read; its own
  post-processing writes results.npz (T = t sqrt(2g/a), x_max; plain arrays, read with
  allow_pickle=False), whose x_max is that front (its inner wall layer at x = 0, the wall face at dx/2).
  Ours also gives the suite's bed front (validation.cases.DamBreak, fluid within 3 dx of the bed).

Exit codes (tools/bench_peers.sh: 10, 11, 12 for the install): 0 the comparison ran (the ratio is
reported, not gated); 2 a bad argument; 13 a run failed (its command, exit status and log named).
"""
import argparse
import json
import math
import os
import re
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pandas as pd

REPO = Path(__file__).resolve().parents[1]
SCENE = REPO / "cases" / "peers" / "pysph_dam_break_2d.toml"
EXAMPLE = "dam_break_2d"
RUN_FAILED = 13


class RunFailed(Exception):
    pass


# ---- reading PySPH's outputs ------------------------------------------------------------------------
def parse_pysph_log(text):
    """{n_<array>: count, n_particles, steps, t_end} from PySPH's application log: the "No of particles"
    block (one "  name: count" line per array, then "  Total: count") and the last "Writing output at time
    t, iteration N" line (the final step writes an output, so N is the number of steps)."""
    counts, block = {}, False
    for line in text.splitlines():
        if line.startswith("No of particles"):
            block = True
            continue
        m = re.match(r"\s+(\w+):\s*(\d+)\s*$", line) if block else None
        if m:
            counts[m.group(1)] = int(m.group(2))
            if m.group(1) == "Total":
                block = False
        elif block and counts:
            block = False
    writes = re.findall(r"Writing output at time ([0-9.eE+-]+), iteration (\d+)", text)
    if "Total" not in counts or not writes:
        raise ValueError("PySPH log: no 'No of particles' block with a Total, or no 'iteration N' output line")
    out = {f"n_{k}": v for k, v in counts.items() if k != "Total"}
    out.update(n_particles=counts["Total"], steps=int(writes[-1][1]), t_end=float(writes[-1][0]))
    return out


def parse_pysph_info(text):
    """(completed, time-stepping wall in s) from PySPH's .info JSON ("cpu_time" is its solver loop's
    wall clock, the "Run took" of its log)."""
    info = json.loads(text)
    return bool(info.get("completed")), float(info["cpu_time"])


def pysph_front(run_dir):
    """(T, Z) of PySPH's own post-processing (results.npz: t already T = t sqrt(2g/a), x_max with a = 1 m)."""
    with np.load(Path(run_dir) / "results.npz", allow_pickle=False) as d:
        return d["t"].astype(float), d["x_max"].astype(float)


# ---- reading this project's outputs -----------------------------------------------------------------
def pvd_times(pvd):
    """[(t, file)] of a particles.pvd collection."""
    root = ET.parse(pvd).getroot()
    return [(float(d.get("timestep")), Path(pvd).parent / d.get("file")) for d in root.iter("DataSet")]


def ours_front(run_dir, scene):
    """(T, Z) with PySPH's front: the largest x of any fluid particle + dx/2 from the wall face, over a,
    at each output of particles.pvd."""
    import pyvista as pv

    from sph.state import FLUID

    a, dx = scene["case"]["length_scale"], scene.dx
    g = float(np.linalg.norm(scene.vector("physics", "gravity")))
    x0 = scene["geometry"]["domain_min"][0]
    T, Z = [], []
    for t, f in pvd_times(Path(run_dir) / "particles.pvd"):
        poly = pv.read(f)
        x = np.asarray(poly.points[:, 0])[np.asarray(poly.point_data["tag"]) == FLUID]
        T.append(t * math.sqrt(2 * g / a))
        Z.append((x.max() + 0.5 * dx - x0) / a)
    return np.array(T), np.array(Z)


# ---- the runs -------------------------------------------------------------------------------------------
def loadavg():
    try:
        return float(Path("/proc/loadavg").read_text().split()[0])
    except (OSError, ValueError, IndexError):
        return float("nan")


def timed(cmd, env, log):
    """Run cmd as a whole process, stdout+stderr into log; (wall s, load before, load after)."""
    load0 = loadavg()
    t0 = time.perf_counter()
    with open(log, "w") as f:
        rc = subprocess.run(cmd, env=env, stdout=f, stderr=subprocess.STDOUT, cwd=REPO).returncode
    wall = time.perf_counter() - t0
    if rc != 0:
        raise RunFailed(f"{' '.join(map(str, cmd))} exited {rc} (log: {log})")
    return wall, load0, loadavg()


def run_pysph(venv, run_dir, t_end, env):
    log = Path(f"{run_dir}.out")
    wall, l0, l1 = timed([str(venv / "bin" / "pysph"), "run", EXAMPLE, "--openmp", "--tf", repr(t_end),
                          "-d", str(run_dir)], env, log)
    try:
        parsed = parse_pysph_log((run_dir / f"{EXAMPLE}.log").read_text())
        completed, stepping = parse_pysph_info((run_dir / f"{EXAMPLE}.info").read_text())
    except (OSError, ValueError, KeyError) as e:
        raise RunFailed(f"PySPH's outputs in {run_dir} unreadable: {e}") from e
    if not completed:
        raise RunFailed(f"PySPH's {run_dir}/{EXAMPLE}.info says the run did not complete")
    return {"wall_s": wall, "load_before": l0, "load_after": l1, "stepping_s": stepping,
            "steps": parsed["steps"], "particles": parsed["n_particles"], "t_end": parsed["t_end"]}


def run_ours(scene_path, run_dir, env, threads, t_end=None):
    cmd = [sys.executable, "-m", "sph.cli", "run", str(scene_path), "--out", str(run_dir), "--quiet",
           "--set", f"numerics.threads={threads}"]
    if t_end is not None:
        cmd += ["--set", f"numerics.t_end={t_end!r}"]
    wall, l0, l1 = timed(cmd, env, Path(f"{run_dir}.out"))
    try:
        s = json.loads((run_dir / "summary.json").read_text())
    except (OSError, ValueError) as e:
        raise RunFailed(f"{run_dir}/summary.json unreadable: {e}") from e
    if s["status"] != "ok":
        raise RunFailed(f"{run_dir}: status {s['status']} ({s.get('status_reason', '')})")
    return {"wall_s": wall, "load_before": l0, "load_after": l1,
            "stepping_s": s["wall_time_s"] - s["compile_time_s"], "compile_s": s["compile_time_s"],
            "steps": s["steps"], "particles": s["n_fluid"] + s["n_wall"], "t_end": s["t"],
            "threads": s["threads"], "bed_front": s["metrics"]}


def summarise(runs):
    """Per code (pysph, sph): median whole-process wall, median time-stepping wall, median particle-steps
    per second, steps, particles; and the ratio median wall PySPH / median wall here."""
    runs = runs.assign(particle_steps_per_s=runs.particles * runs.steps / runs.stepping_s)
    table = runs.groupby("code").agg(
        runs=("wall_s", "size"), wall_s=("wall_s", "median"), stepping_s=("stepping_s", "median"),
        particle_steps_per_s=("particle_steps_per_s", "median"), steps=("steps", "median"),
        particles=("particles", "median"), load_min=("load_before", "min"), load_max=("load_after", "max"))
    ratio = float(table.loc["pysph", "wall_s"] / table.loc["sph", "wall_s"])
    return table, ratio


def extension_files():
    """The compiled extensions in PySPH's cache (~/.pysph/source): the warm-up compiled iff this grows."""
    return sorted(str(p) for p in (Path.home() / ".pysph" / "source").rglob("*.so"))


def git_commit():
    r = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=REPO, capture_output=True, text=True)
    return r.stdout.strip() if r.returncode == 0 else ""


def thread_env(threads):
    env = dict(os.environ)
    env.update(OMP_NUM_THREADS=str(threads), NUMBA_NUM_THREADS=str(threads), OMP_WAIT_POLICY="passive")
    return env


def main(argv=None):
    ap = argparse.ArgumentParser(prog="bench_peers", description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3, help="timed runs of each code, alternated (default 3)")
    ap.add_argument("--threads", type=int, default=2, help="threads of both codes (default 2)")
    ap.add_argument("--venv", default=str(REPO / ".peers" / "pysph"), help="PySPH's venv (tools/bench_peers.sh)")
    ap.add_argument("--out", default=str(REPO / "out" / "bench_peers"), help="result folder")
    args = ap.parse_args(argv)
    venv, out = Path(args.venv), Path(args.out)
    if args.repeats < 1 or args.threads < 1:
        print("bench_peers: error: --repeats and --threads must be >= 1", file=sys.stderr)
        return 2
    if not (venv / "bin" / "pysph").exists():
        print(f"bench_peers: error: --venv {venv}: no bin/pysph (run tools/bench_peers.sh)", file=sys.stderr)
        return 2
    from sph.scene import load_scene

    scene = load_scene(SCENE, [f"numerics.threads={args.threads}"])
    t_end = scene["numerics"]["t_end"]
    out.mkdir(parents=True, exist_ok=True)
    env = thread_env(args.threads)
    rows, fronts = [], []
    try:
        print(f"bench_peers: warming both caches (one short run each), then {args.repeats} x (PySPH, this project), "
              f"{args.threads} threads, t_end = {t_end} s", file=sys.stderr)
        before = extension_files()
        warm = {"pysph_warmup_s": run_pysph(venv, out / "pysph_warmup", 0.01, env)["wall_s"],
                "pysph_cache_was_warm": extension_files() == before,
                "sph_warmup_s": run_ours(SCENE, out / "sph_warmup", env, args.threads, t_end=0.0175)["wall_s"]}
        for k in range(args.repeats):
            for code in ("pysph", "sph"):
                d = out / f"{code}_{k}"
                r = run_pysph(venv, d, t_end, env) if code == "pysph" else run_ours(SCENE, d, env, args.threads)
                T, Z = pysph_front(d) if code == "pysph" else ours_front(d, scene)
                fronts.append(pd.DataFrame({"code": code, "repeat": k, "T": T, "Z": Z}))
                rows.append({"code": code, "repeat": k, **{q: v for q, v in r.items() if q != "bed_front"}})
                if code == "sph":
                    rows[-1].update({f"bed_{q}": v for q, v in r["bed_front"].items()})
                print(f"bench_peers: {code} run {k}: {r['wall_s']:.2f} s (load {r['load_before']:.2f} -> "
                      f"{r['load_after']:.2f})", file=sys.stderr)
    except RunFailed as e:
        print(f"bench_peers: a run failed: {e}", file=sys.stderr)
        return RUN_FAILED
    from validation.metrics import front_metrics

    runs = pd.DataFrame(rows)
    fronts = pd.concat(fronts, ignore_index=True)
    table, ratio = summarise(runs)
    last = fronts[fronts.repeat == args.repeats - 1]
    errors = {c: front_metrics(f["T"], f["Z"]) for c, f in last.groupby("code")}
    for c, e in errors.items():
        table.loc[c, "front_rms"], table.loc[c, "front_rms_shifted"] = e["m_front_rms"], e["m_front_rms_shifted"]
    runs.to_csv(out / "runs.csv", index=False)
    fronts.to_csv(out / "fronts.csv", index=False)
    summary = {"ratio_pysph_over_sph": ratio, "threads": args.threads, "t_end_s": t_end, **warm,
               "cpus": os.cpu_count(), "commit": git_commit(),
               "codes": table.reset_index().to_dict(orient="records"), "front_errors": errors,
               "scene": str(SCENE.relative_to(REPO)), "pysph_example": EXAMPLE}
    (out / "summary.json").write_text(json.dumps(summary, indent=1))
    show = table.assign(Mpsteps_per_s=table.particle_steps_per_s / 1e6)[
        ["runs", "wall_s", "stepping_s", "steps", "particles", "Mpsteps_per_s", "front_rms", "front_rms_shifted",
         "load_min", "load_max"]]
    print(show.to_string(float_format="{:.4g}".format))
    print(f"whole process: PySPH {table.loc['pysph', 'wall_s']:.2f} s, this project {table.loc['sph', 'wall_s']:.2f} s "
          f"(medians of {args.repeats}): ratio {ratio:.2f}x; results in {out}")
    print(f"both caches warm for the timed runs (warm-ups: PySPH {warm['pysph_warmup_s']:.1f} s, its compiled "
          f"extensions {'already' if warm['pysph_cache_was_warm'] else 'built then, not'} in ~/.pysph/source before; "
          f"this project {warm['sph_warmup_s']:.1f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
