"""`sph validate`: the validation sweep, the results table and the report.

For every case: an SPH resolution sweep, a sweep over the settings that matter for cost and accuracy
(kernel, viscosity model, density diffusion, CFL coefficient) at the base resolution, the interFoam
resolution sweep, then sweep-level metrics (observed convergence order, SPH front against interFoam),
gates, rows appended to `results/results.parquet` and the HTML report rebuilt. Runs execute in local
processes (`--jobs`); a run whose inputs have not changed is read from its cache folder, not rerun.
"""
import argparse
import json
import math
import multiprocessing
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from . import gates as gates_mod
from reports.fmt import fmt_time

from .jobs import CASES_DIR, FULL, QUICK, execute, plan_jobs, planned, unplanned_jobs, was_cached
from .metrics import observed_order, rms
from .runner import REPO

TABLE = REPO / "results" / "results.parquet"
# seconds of the stability maps (validation.stability, warm cache, one thread), full / quick: where they go
# in the sweep's longest-first order (run_local's tail). Quick: 11.5 s measured (session 9); full: not
# measured, the quick figure scaled by its 2.4x the runs, 2x the resolution and 2x the time (~16x a run)
MAPS_EST_S = {False: 460.0, True: 12.0}


def sweep_metrics(rows):
    """Sweep-level rows' additions: observed order per case and metric, SPH front vs interFoam, SPH impact
    time, peak and impulse vs interFoam."""
    df = pd.DataFrame(rows)
    extra = {}
    if df.empty:
        return extra
    base = df[(df["status"] == "ok") & (df["settings"] == "{}")]
    for (case, solver), g in base.groupby(["case", "solver"]):
        for col in [c for c in g.columns if c.startswith("m_") and ("l2" in c or "rms" in c or "rel_err" in c)]:
            gg = g[["resolution", col]].dropna()
            if len(gg) >= 2:
                extra[(case, solver, "order:" + col)] = observed_order(gg["resolution"], gg[col].abs())
    extra.update(impact_vs_interfoam(base))
    # SPH dam-break front against the finest interFoam front, over T <= 3
    foam = base[(base["solver"] == "interfoam") & (base["case"] == "dam_break_2d")]
    if not foam.empty:
        ref = foam.sort_values("resolution").iloc[-1]
        ref_csv = Path(ref["run_dir"]) / "series.csv"
        if not ref_csv.exists():  # a cluster run whose outputs stayed on a worker's disk
            print(f"sph validate: m_front_rms_vs_interfoam not computed: {ref_csv} is not on this machine "
                  "(use a shared runs/ folder with --scheduler)", file=sys.stderr)
            return extra
        fs = pd.read_csv(ref_csv)
        for _, r in base[(base["solver"] == "sph") & (base["case"] == "dam_break_2d")].iterrows():
            p = Path(r["run_dir"]) / "series.csv"
            if not p.exists():
                continue
            ss = pd.read_csv(p)
            Tq = fs["T"][fs["T"] <= 3.0]
            v = rms(np.interp(Tq, ss["T"], ss["Z"]) - np.interp(Tq, fs["T"], fs["Z"]))
            extra[(r["run_key"], "m_front_rms_vs_interfoam")] = v
    return extra


# the first impact's measures that each SPH impact run is set beside interFoam's (validation.metrics.impact_metrics)
IMPACT_VS_FOAM = ("time", "peak", "impulse")


def impact_vs_interfoam(base):
    """{(run key, m_impact_<q>_vs_interfoam_s<k>): (SPH - interFoam) / interFoam} for each SPH run of a case
    with impact metrics, against that case's finest ok interFoam run (q: time, peak, impulse)."""
    extra = {}
    if "solver" not in base or base.empty:
        return extra
    for case, g in base.groupby("case"):
        foam = g[g["solver"] == "interfoam"]
        cols = [c for c in g.columns if c.startswith("m_impact_") and c.split("_")[2] in IMPACT_VS_FOAM
                and "_rel_err_" not in c]
        if foam.empty or not cols:
            continue
        ref = foam.sort_values("resolution").iloc[-1]
        for _, r in g[g["solver"] == "sph"].iterrows():
            for c in cols:                                 # m_impact_<q>_s<k>
                v, v0 = r.get(c), ref.get(c)
                if isinstance(v, float) and isinstance(v0, float) and math.isfinite(v) and math.isfinite(v0) and v0:
                    q, k = c.removeprefix("m_impact_").rsplit("_", 1)
                    extra[(r["run_key"], f"m_impact_{q}_vs_interfoam_{k}")] = (v - v0) / v0
    return extra


def apply_sweep_metrics(rows, extra):
    """Fold the sweep metrics into the rows and (re)evaluate gates that need them."""
    from sph.scene import load_scene

    per_run = {}
    for key, v in extra.items():
        if len(key) == 2:                                  # (run key, metric); order metrics are (case, solver, name)
            per_run.setdefault(key[0], {})[key[1]] = v
    for row in rows:
        row.update(per_run.get(row["run_key"], {}))
        if row["status"] != "ok":
            continue
        if row["solver"] != "sph":  # an OpenFOAM reference's own gates (solver = "icofoam" in the gates file)
            if row["settings"] == "{}" and (CASES_DIR / f"{row['case']}.toml").exists():
                scene = load_scene(CASES_DIR / f"{row['case']}.toml", {"numerics.resolution": row["resolution"]})
                metrics = {k: v for k, v in row.items() if k.startswith("m_") and isinstance(v, float)}
                row["gates_json"] = json.dumps(gates_mod.evaluate(gates_mod.load_gates(scene), metrics,
                                                                  row["resolution"], solver=row["solver"]))
            continue
        scene = load_scene(CASES_DIR / f"{row['case']}.toml", {"numerics.resolution": row["resolution"]})
        gl = gates_mod.load_gates(scene)
        metrics = {k: v for k, v in row.items() if k.startswith("m_") and isinstance(v, float)}
        res = gates_mod.evaluate(gl, metrics, row["resolution"]) if row["settings"] == "{}" else []
        for g in gl:  # order gates: evaluated on the finest run they name, over the resolutions they name
            if g["metric"].startswith("order:") and row["settings"] == "{}" and \
                    math.isclose(row["resolution"], max(g.get("resolutions", [row["resolution"]]))):
                v = named_order(rows, row["case"], g["metric"].removeprefix("order:"), g["resolutions"])
                ok = None if v is None or not math.isfinite(v) else bool(gates_mod.OPS[g["op"]](v, g["threshold"]))
                res.append({"metric": g["metric"], "op": g["op"], "threshold": g["threshold"], "value": v,
                            "passed": ok, "resolution": row["resolution"], "reason": g["reason"],
                            "slow": g["slow"]})
                row[g["metric"].replace("order:", "m_order_")] = v if v is not None else float("nan")
        row["gates_json"] = json.dumps(res)
    return rows


def named_order(rows, case, metric, resolutions):
    """The observed order of |metric| over exactly the resolutions an order gate names (the case's ok SPH runs
    at the base settings), or None when one of them has no finite value: a gate naming 10 and 20 was fitted over
    10, 20 and 40 (a new user's, session 24)."""
    at = {float(r["resolution"]): r.get(metric) for r in rows
          if r["case"] == case and r["solver"] == "sph" and r["settings"] == "{}" and r["status"] == "ok"}
    vals = [at.get(float(res)) for res in resolutions]
    if any(not isinstance(v, float) or not math.isfinite(v) for v in vals):
        return None
    return observed_order(resolutions, np.abs(vals))


def append_rows(rows, table=TABLE):
    """Append rows whose run is not in the table yet; old rows stay (history across commits). A row of a run
    already there (same run_key and timestamp: read from the run's cache) replaces it: its gates and sweep
    metrics are this sweep's (a gates file edited since was shown with its old verdict, session 24)."""
    table = Path(table)
    table.parent.mkdir(parents=True, exist_ok=True)
    if not rows:  # nothing ran: an empty table would break the next sweep's and the report's reads
        return 0
    new = pd.DataFrame(rows).drop_duplicates(["run_key", "timestamp"], keep="last")
    n_new = len(new)
    if table.exists():
        old = pd.read_parquet(table)
        fresh = set(zip(new["run_key"], new["timestamp"]))
        again = [(k, t) in fresh for k, t in zip(old["run_key"], old["timestamp"])]
        n_new -= sum(again)
        df = pd.concat([old[[not a for a in again]], new], ignore_index=True)
    else:
        df = new
    tmp = table.with_suffix(".tmp.parquet")
    df.to_parquet(tmp, index=False)
    os.replace(tmp, table)
    return n_new


def output_problem(table, report):
    """Why the sweep could not write its results table or its report there ("" when it can): asked before any
    run (a folder given as --table, or a file as --report, was a traceback after every run, the table appended
    and no report)."""
    from reports.site import check_out
    from reports.table import ReportInputError

    table = Path(table)
    if table.is_dir():
        return f"--table {table} is a folder; give the table's file (e.g. {table / 'results.parquet'})"
    above = next((p for p in table.parents if p.exists()), None)
    if above is not None and not above.is_dir():
        return f"--table {table}: cannot create it, {above} is not a folder"
    if table.exists():
        import pyarrow.parquet as pq

        try:
            cols = pq.read_schema(table).names  # the footer only, not the rows
        except Exception as e:  # noqa: BLE001  pyarrow's errors, an unreadable file
            return f"--table {table} is not a results table ({type(e).__name__}: {e})"
        missing = [c for c in ("run_key", "timestamp") if c not in cols]
        if missing:
            return f"--table {table} is not a results table (no column {', '.join(missing)})"
    try:
        check_out(Path(report))
    except ReportInputError as e:
        return f"--report: {e}"
    return ""


def main_validate(argv=None):
    ap = argparse.ArgumentParser(prog="sph validate", description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true",
                    help="every case at its quick resolutions (one or two; <= 15 min on 2 cores)")
    ap.add_argument("--cases", nargs="*", default=None, help="only these cases")
    ap.add_argument("--jobs", type=int, default=max(1, (os.cpu_count() or 2) // 1),
                    help="parallel runs (default: the machine's cores)")
    ap.add_argument("--no-foam", action="store_true", help="skip interFoam runs")
    ap.add_argument("--table", default=str(TABLE), help="results table (Parquet) the rows are added to "
                    "(default: results/results.parquet)")
    ap.add_argument("--report", default=str(REPO / "reports" / "site"), help="report folder, replaced as a whole "
                    "(default: reports/site)")
    ap.add_argument("--no-stability", action="store_true", help="skip the stability maps")
    ap.add_argument("--scheduler", default=None, help="Dask scheduler address (see validation.distributed)")
    ap.add_argument("--out-root", default=None, help="with --scheduler: runs folder on the workers (a shared path)")
    args = ap.parse_args(argv)
    known = {p.stem for p in CASES_DIR.glob("*.toml") if not p.stem.startswith("_") and ".gates" not in p.name}
    if args.cases == []:  # `--cases` with no name ran the whole sweep
        print(f"sph validate: error: --cases names no case; expected some of {sorted(known)}", file=sys.stderr)
        return 2
    if args.cases:
        args.cases = list(dict.fromkeys(args.cases))  # a name given twice: its runs once (an unplanned case ran twice)
        bad = [c for c in args.cases if c not in known]
        if bad:
            hint = ""
            if bad[0].endswith(".toml"):  # a scene file's path: --cases takes the names of cases/*.toml
                stem = Path(bad[0]).stem
                hint = (f" (--cases takes case names: {stem})" if stem in known else
                        " (--cases takes the names of cases/*.toml: put the scene and its gates file in cases/)")
            print(f"sph validate: error: unknown case {bad[0]!r}{hint}; expected some of {sorted(known)}",
                  file=sys.stderr)
            return 2
    if args.jobs < 1:
        print("sph validate: error: --jobs must be >= 1", file=sys.stderr)
        return 2
    if args.out_root and not args.scheduler:  # it was ignored: the runs went to runs/ without a word
        print("sph validate: error: --out-root is the workers' runs folder of a --scheduler sweep; a local sweep's "
              "runs go to $SPH_RUNS_DIR (default runs/)", file=sys.stderr)
        return 2
    problem = output_problem(args.table, args.report)
    if problem:
        print(f"sph validate: error: {problem}", file=sys.stderr)
        return 2
    names = sorted(args.cases) if args.cases else sorted(known)
    from sph.scene import load_scene

    from .cases import analysis_for

    for c in names:  # every scene, its analysis and its gates file checked before anything runs
        try:
            scene = load_scene(CASES_DIR / f"{c}.toml")
            analysis_for(scene)
            gates_mod.load_gates(scene)
        except ValueError as e:  # sph.scene.SceneError (the analysis's too), validation.gates.GateFileError
            print(f"sph validate: error: {e}", file=sys.stderr)
            return 2
    with_foam = not args.no_foam
    if with_foam:
        from .openfoam import available

        ok, why = available()
        if not ok:
            print(f"sph validate: interFoam runs SKIPPED: {why}", file=sys.stderr)
            with_foam = False
    jobs = plan_jobs(QUICK if args.quick else FULL, args.cases, with_foam)
    for c in names:
        if not planned(c):
            extra = unplanned_jobs(c, args.quick)
            print(f"sph validate: {c} is in no plan of validation/jobs.py: its SPH runs at resolution "
                  f"{', '.join(f'{j.resolution:g}' for j in extra)} (its scene's and its gates'), no OpenFOAM "
                  "reference", file=sys.stderr)
            jobs += extra
    if not jobs:
        print(f"sph validate: error: nothing to run for {', '.join(names)}", file=sys.stderr)
        return 2
    if args.cases and not args.no_stability:
        print("sph validate: stability maps not run with --cases (a sweep of every case runs them)", file=sys.stderr)
    est = (sum(j.est_s for j in jobs) + (0 if args.no_stability or args.cases else MAPS_EST_S[args.quick])) / \
        (1 if args.scheduler else args.jobs)
    where = "one worker (divide by the workers)" if args.scheduler else f"{args.jobs} process(es)"
    modules = {k for k in compile_groups(jobs).values() if k is not None}
    from sph import scheme

    todo = sum(1 for k in modules if not scheme.is_compiled(k))
    print(f"sph validate: {len(jobs)} runs ({'quick' if args.quick else 'full'}), expected about "
          f"{fmt_time(est + todo * COMPILE_S)} on {where}, of which {fmt_time(todo * COMPILE_S)} compiling "
          f"{todo} of the {len(modules)} step modules (then the report)", file=sys.stderr)
    t0 = time.perf_counter()
    maps = None if args.no_stability or args.cases else Path(args.table).parent / "stability"
    tail = None
    from sph.run import sigterm_as_ctrl_c

    with sigterm_as_ctrl_c() as term:  # as Ctrl-C
        try:
            if args.scheduler:
                from .distributed import ClusterError, run_on_cluster

                try:
                    rows = run_on_cluster(jobs, args.scheduler, out_root=args.out_root)
                except ClusterError as e:  # an unreachable scheduler was a traceback after 60 s
                    print(f"sph validate: error: {e}; nothing written", file=sys.stderr)
                    return 2
                if maps is not None:
                    stability_maps(maps, args.quick)
            else:
                tail = Tail(stability_maps, (maps, args.quick), MAPS_EST_S[args.quick]) if maps else None
                rows = run_local(jobs, args.jobs, tail)
        except KeyboardInterrupt:  # SIGTERM died with no word and left --jobs' worker processes running, orphaned
            print(f"\nsph validate: {'terminated (SIGTERM)' if term else 'interrupted'}: {args.table} and the report "
                  "are not touched; the runs that finished are kept in their cache folders, so the same command "
                  "again runs only the others", file=sys.stderr)
            return 143 if term else 130
    rows = apply_sweep_metrics(rows, sweep_metrics(rows))
    n_new = append_rows(rows, args.table)
    print(f"sph validate: {len(rows)} runs in {time.perf_counter() - t0:.0f} s, {n_new} new rows in {args.table}",
          file=sys.stderr)
    failed = summarise(rows, quick=args.quick, with_foam=with_foam)
    if tail is not None and tail.error is not None:
        print(f"sph validate: stability maps FAILED: {tail.error!r}", file=sys.stderr)
        failed.append("stability maps")
    from reports.build import build_report

    build_report(args.table, args.report)
    return 0 if not failed else 1


# wall seconds a step module's first compile adds to a sweep on this 2-core host (session 12: the quick sweep took
# 367 s with its 11 modules to compile, 118-119 s with them cached)
COMPILE_S = 22.0


def _stop_workers(ex):
    """Terminate a ProcessPoolExecutor's worker processes (the executor has no public way before Python 3.14):
    a sweep stopped by SIGTERM, which reaches the sweep's process alone, left its workers running forever."""
    for proc in list((getattr(ex, "_processes", None) or {}).values()):
        if proc.is_alive():
            proc.terminate()


def compile_groups(jobs):
    """{job index: the step module it compiles or loads (sph.scheme.step_key), or None (OpenFOAM, or a scene
    that does not load: its run reports why)}."""
    from sph import scheme
    from sph.scene import load_scene

    keys = {}
    for i, j in enumerate(jobs):
        try:
            keys[i] = scheme.step_key(load_scene(j.scene_path, j.overrides)) if j.solver == "sph" else None
        except Exception:  # noqa: BLE001  the run itself says what is wrong with its scene
            keys[i] = None
    return keys


class CompileOrder:
    """The order of a sweep's runs on a pool of workers: a step module that is not compiled yet is compiled
    by one run only (its "lead": the cheapest run of the module, so the others wait least) while the runs
    that share it wait for the lead to finish and then load it from the cache (two workers compiling the
    same module at once each pay 15-25 s of CPU for one result); of the runs that may start, the one with
    the most work behind it goes first (a lead counts the whole module's runs: longest work first keeps
    the last worker from finishing alone). `compiled(key)` says which modules are in the cache already."""

    def __init__(self, jobs, keys, compiled):
        self.est = [j.est_s for j in jobs]
        self.waiting = {}  # key -> indices held until the key's lead finishes
        self.lead_of = {}  # lead index -> key
        ready = []
        groups = {}
        for i, k in keys.items():
            if k is None or compiled(k):
                ready.append(i)
            else:
                groups.setdefault(k, []).append(i)
        self.work = {i: self.est[i] for i in range(len(jobs))}
        for k, idx in groups.items():
            lead = min(idx, key=lambda i: (self.est[i], i))
            self.lead_of[lead] = k
            self.work[lead] = sum(self.est[i] for i in idx)
            self.waiting[k] = [i for i in idx if i != lead]
            ready.append(lead)
        self.ready = ready

    def next_work(self):
        """The work behind the run next() would start (seconds), or None when none may start."""
        return max((self.work[i] for i in self.ready), default=None)

    def next(self):
        """The index of the next run to start, or None while every remaining one waits (or none is left)."""
        if not self.ready:
            return None
        i = max(self.ready, key=lambda i: (self.work[i], -i))
        self.ready.remove(i)
        return i

    def done(self, i):
        """Run i finished: the runs that waited for its compile may start."""
        k = self.lead_of.pop(i, None)
        if k is not None:
            self.ready += self.waiting.pop(k)


def stability_maps(out_root, quick, threads=None):
    """The stability maps of cases/hard (validation.stability) into out_root, on `threads` threads."""
    from .stability import make_maps

    if threads is not None:
        import numba

        numba.set_num_threads(max(1, min(threads, numba.config.NUMBA_NUM_THREADS)))
    t = time.perf_counter()
    print("sph validate: stability maps (cases/hard)", file=sys.stderr)
    make_maps(out_root, quick=quick)
    print(f"sph validate: stability maps done ({time.perf_counter() - t:.1f} s)", file=sys.stderr)


@dataclass
class Tail:
    """A job run once beside a sweep's runs (the stability maps): fn(*args, threads=...), about est_s seconds;
    run_local fills in its error (an exception it raised, which does not stop the runs) or None."""
    fn: object
    args: tuple
    est_s: float
    error: BaseException | None = None


def run_local(jobs, n_jobs, tail=None):
    """Rows of `jobs` run on n_jobs local processes. tail (a Tail) runs once besides them with threads= the
    runs' threads, on the first free worker whose next run has less work behind it than the tail's est_s (or
    none ready): in the longest-first order of the runs, so it does not run alone after them."""
    threads = max(1, (os.cpu_count() or 1) // n_jobs)
    rows = []
    t0 = time.perf_counter()
    cached = [was_cached(j, None) for j in jobs]  # what the progress lines mark as read back, not run
    if n_jobs == 1:
        progress = [0.0, sum(j.est_s for j in jobs)]
        for k, j in enumerate(jobs):
            rows.append(execute(j, threads=threads))
            _progress(k + 1, len(jobs), j, rows[-1], t0, progress, j.est_s, cached[k])
        if tail is not None:
            try:
                tail.fn(*tail.args, threads=threads)
            except Exception as exc:  # noqa: BLE001  reported with the gates, after the rows are kept
                tail.error = exc
        return rows
    from sph import scheme

    order = CompileOrder(jobs, compile_groups(jobs), scheme.is_compiled)
    w = [j.est_s + (COMPILE_S if i in order.lead_of else 0.0) for i, j in enumerate(jobs)]
    progress = [0.0, sum(w)]
    # spawn: the GNU OpenMP runtime of the solver's threads is not fork-safe
    with ProcessPoolExecutor(max_workers=n_jobs, mp_context=multiprocessing.get_context("spawn")) as ex:
        futs = {}
        pending = [tail] if tail is not None else []

        def fill():
            while len(futs) < n_jobs:
                work = order.next_work()
                if pending and (work is None or work < pending[0].est_s):
                    t = pending.pop()
                    futs[ex.submit(t.fn, *t.args, threads=threads)] = None
                    continue
                i = order.next()
                if i is None:
                    return
                futs[ex.submit(execute, jobs[i], None, threads)] = i

        try:
            fill()
            while futs:
                f = next(as_completed(futs))
                i = futs.pop(f)
                if i is None:
                    tail.error = f.exception()
                else:
                    rows.append(f.result())
                    order.done(i)
                    _progress(len(rows), len(jobs), jobs[i], rows[-1], t0, progress, w[i], cached[i])
                fill()
        except BaseException:  # Ctrl-C, SIGTERM: the workers' runs stop with the sweep (the cache keeps the done)
            _stop_workers(ex)
            raise
    return rows


def _progress(done, total, job, row, t0, work, w, cached=False):
    """A finished run's line. work: [estimated seconds of the runs done, left], moved by this run's w (its
    jobs.Job.est_s, plus COMPILE_S where it compiled its module); the ETA is the work left at the sweep's pace.
    cached: the row was read from the run's cache folder (its wall time is the run's, when it ran)."""
    wall = time.perf_counter() - t0
    work[0] += w
    work[1] -= w
    eta = wall * max(work[1], 0.0) / work[0] if work[0] > 0 else wall / done * (total - done)
    took = f"cached: {row['wall_time_s']:.1f} s when it ran" if cached else f"{row['wall_time_s']:.1f} s"
    print(f"[{done}/{total}] {job.label}: {row['status']} ({took})  elapsed {wall:.0f} s, "
          f"ETA {eta:.0f} s", file=sys.stderr)


def unevaluated(rows, quick=False, with_foam=True):
    """(failures, skipped): lines for the gates of this sweep's cases that no run of it evaluated: a gate at a
    resolution the sweep did not run is a failure (a new user's gate at 40 was dropped without a word, the sweep
    saying "gates all pass"); a slow gate in a quick sweep is expected (make validate runs it), and an OpenFOAM
    gate without OpenFOAM runs is skipped, said, never passed."""
    from sph.scene import load_scene

    failed, skipped = [], []
    ran = {}
    for r in rows:
        if r.get("settings", "{}") == "{}":
            ran.setdefault((r["case"], r["solver"]), set()).add(float(r["resolution"]))
    for case in sorted({r["case"] for r in rows}):
        if not (CASES_DIR / f"{case}.toml").exists():
            continue
        for g in gates_mod.load_gates(load_scene(CASES_DIR / f"{case}.toml")):
            if quick and g["slow"]:
                continue
            need = gates_mod.resolutions(g)
            have = ran.get((case, g["solver"]), set())
            where = f"{g['solver']} {case}: {g['metric']}" + (f" at resolution {need[-1]:g}" if len(need) == 1 else "")
            if g["solver"] != "sph" and not with_foam:
                skipped.append(f"{where}: SKIPPED, no OpenFOAM runs in this sweep")
            elif (need and not set(need) <= have) or not have:
                missing = sorted(set(need) - have) if need else []
                failed.append(f"{where}: NOT EVALUATED: this sweep ran no {g['solver']} run at resolution "
                              f"{', '.join(f'{x:g}' for x in missing) or 'any'} (it ran "
                              f"{', '.join(f'{x:g}' for x in sorted(have)) or 'none'}; validation/jobs.py's plans) "
                              f"({g['reason']})")
    return failed, skipped


def summarise(rows, quick=False, with_foam=True):
    """Print every gate that failed or that no run evaluated (unevaluated), then the known failures
    (validation.gates); returns the failures (known failures are not among them)."""
    failed, known, n_gates = [], [], 0
    for r in rows:
        res = json.loads(r.get("gates_json") or "[]")
        n_gates += len(res)
        where = f"{r['solver']} {r['case']} @ {r['resolution']:g}: "
        failed += [where + f for f in gates_mod.failures(res)]
        known += [where + f for f in gates_mod.known(res)]
        if r["status"] != "ok":
            failed.append(where + f"{r['status']}: {r['status_reason'][:200]}")
    lost, skipped = unevaluated(rows, quick, with_foam)
    failed += lost
    for line in skipped:
        print("sph validate: gate " + line, file=sys.stderr)
    if not failed and n_gates == 0:  # e.g. a quick sweep of a case whose gates are at the full sweep's resolutions
        print("sph validate: no gate was evaluated: none of these runs is at a gated resolution (the case files' "
              "*.gates.toml; some are in the full sweep only)", file=sys.stderr)
        return failed
    print("sph validate: gates " + (f"all pass ({n_gates} evaluated)" if not failed else f"{len(failed)} failing:")
          + (f" ({len(known)} known failures, listed below)" if known else ""), file=sys.stderr)
    for f in failed:
        print("  FAIL " + f, file=sys.stderr)
    for f in known:
        print("  KNOWN FAIL " + f, file=sys.stderr)
    return failed
