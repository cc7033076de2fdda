"""The results row: one contract for every run the suite records (SPH, interFoam, a failed job).

Columns (what `reports.build` reads; `results/results.parquet` holds one row per run):
run_key, case, solver ("sph" | "interfoam" | "icofoam"), settings (JSON of the overrides besides the resolution),
resolution (particles or cells per case.length_scale), n (fluid particles or cells), steps,
wall_time_s, compile_time_s, status ("ok" | "unstable" | "failed"), status_reason, m_<metric> (floats),
gates_json, run_dir, versions (JSON), git_commit (full hash; "-dirty" after it for changed tracked files),
machine ("<host> <arch> <N> cores"), timestamp (UTC, ISO 8601), and for SPH rows h (smoothing length, m) and H
(kernel support radius H = kappa h, m).
"""
import datetime as _dt
import hashlib
import json
import os
import platform
import subprocess
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

#: every row has these (metrics and the SPH-only h, H come on top)
COLUMNS = ("run_key", "case", "solver", "settings", "resolution", "n", "steps", "wall_time_s", "compile_time_s",
           "status", "status_reason", "gates_json", "run_dir", "versions", "git_commit", "machine", "timestamp")


def git_commit():
    """The full hash of the checkout's HEAD, with "-dirty" after it when tracked files differ from it (git
    describe's mark: the row's code is not that commit's); "" outside a git checkout."""
    try:
        p = subprocess.run(["git", "-C", str(REPO), "rev-parse", "HEAD"], capture_output=True, text=True,
                           timeout=10)
        if p.returncode != 0:
            return ""
        d = subprocess.run(["git", "-C", str(REPO), "status", "--porcelain", "--untracked-files=no"],
                           capture_output=True, text=True, timeout=10)
        return p.stdout.strip() + ("-dirty" if d.returncode == 0 and d.stdout.strip() else "")
    except (OSError, subprocess.SubprocessError):
        return ""


def machine():
    return f"{platform.node()} {platform.machine()} {os.cpu_count()} cores"


def timestamp():
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")


def sph_versions():
    import numba
    import numpy

    return {"python": platform.python_version(), "numba": numba.__version__, "numpy": numpy.__version__}


def settings_json(settings):
    """The settings column: the overrides besides the resolution, as sorted JSON."""
    return json.dumps({k: v for k, v in dict(settings).items() if k != "numerics.resolution"}, sort_keys=True)


def row(*, run_key, case, solver, resolution, status, settings=None, n=0, steps=0, wall_time_s=0.0,
        compile_time_s=0.0, status_reason="", metrics=None, gates=(), run_dir="", versions=None, **extra):
    """A results row with its provenance (commit, machine, time) filled in; `extra`: added columns."""
    r = {"run_key": run_key, "case": case, "solver": solver, "settings": settings_json(settings or {}),
         "resolution": resolution, "n": n, "steps": steps, "wall_time_s": wall_time_s,
         "compile_time_s": compile_time_s, "status": status, "status_reason": status_reason}
    r.update(metrics or {})
    r.update(extra)
    r.update({"gates_json": json.dumps(list(gates)), "run_dir": str(run_dir),
              "versions": json.dumps(versions or {}), "git_commit": git_commit(), "machine": machine(),
              "timestamp": timestamp()})
    return r


def sph_row(run_key, scene, summary, metrics, gates, run_dir):
    """The row of a finished SPH run (`summary`: the summary.json of `sph.run.run_scene`)."""
    return row(run_key=run_key, case=scene.name, solver="sph", settings=scene.overrides,
               resolution=scene["numerics"]["resolution"], n=summary["n_fluid"], steps=summary["steps"],
               wall_time_s=summary["wall_time_s"], compile_time_s=summary["compile_time_s"],
               status=summary["status"], status_reason=summary["status_reason"],
               metrics={k: float(v) for k, v in metrics.items()}, gates=gates, run_dir=run_dir,
               versions=sph_versions(), h=scene.h, H=scene.H)


def failed_row(job, reason, wall_time_s=0.0):
    """The row of a job (validation.jobs.Job) that raised or was lost: says why, never a missing row."""
    tag = hashlib.sha256(repr(tuple(job.settings)).encode()).hexdigest()[:6]
    return row(run_key=f"failed-{job.case}-{job.solver}-{job.resolution:g}-{tag}", case=job.case,
               solver=job.solver, settings=job.settings, resolution=job.resolution, wall_time_s=wall_time_s,
               status="failed", status_reason=reason)
