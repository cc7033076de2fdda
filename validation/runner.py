"""One SPH validation run: scene -> `sph.run.run_scene` with the case's analysis -> metrics, gates and
a results row (the contract of `reports.build`: run_key, case, solver, settings, resolution, n, steps,
wall_time_s, compile_time_s, status, status_reason, m_* metrics, gates_json, run_dir, versions,
git_commit, machine, timestamp).
"""
import datetime as _dt
import hashlib
import json
import os
import platform
import subprocess
from pathlib import Path

from sph import io
from sph.run import run_scene
from sph.scene import load_scene

from . import cases, gates

REPO = Path(__file__).resolve().parents[1]


def runs_root():
    return Path(os.environ.get("SPH_RUNS_DIR", REPO / "runs"))


# What can change an SPH run's result: the solver and the case analysis (not the sweep, the report,
# the distribution or the OpenFOAM side, whose edits must not invalidate every cached run).
RESULT_SOURCES = ("runner.py", "cases.py", "metrics.py", "analytic.py", "references.py", "gates.py")


def solver_source_hash():
    h = hashlib.sha256()
    for p in sorted((REPO / "sph").glob("*.py")) + [REPO / "validation" / f for f in RESULT_SOURCES]:
        h.update(p.read_bytes())
    h.update((REPO / "sph" / "defaults.toml").read_bytes())
    return h.hexdigest()[:12]


def run_key(scene):
    """Hash of the checked scene and the solver source: a changed input reruns, an unchanged one not."""
    blob = json.dumps({"scene": scene.to_dict(), "src": solver_source_hash()}, sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def versions():
    import numba
    import numpy

    return {"python": platform.python_version(), "numba": numba.__version__, "numpy": numpy.__version__}


def git_commit():
    try:
        return subprocess.run(["git", "-C", str(REPO), "rev-parse", "--short", "HEAD"], capture_output=True,
                              text=True, timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return ""


def machine():
    return f"{platform.node()} {platform.machine()} {os.cpu_count()} cores"


def run_sph(scene_path, overrides=None, out_root=None, progress=True, force=False):
    """Run one SPH case (cached by run_key) and return its results row."""
    scene = load_scene(scene_path, overrides or {})
    key = run_key(scene)
    out = Path(out_root or runs_root()) / "sph" / scene.name / key
    summary_path = out / "summary.json"
    if summary_path.exists() and not force:
        cached = json.loads(summary_path.read_text())
        if "row" in cached:
            return cached["row"]
    analysis = cases.analysis_for(scene)
    summary, sim = run_scene(scene, out, observers=[analysis] if analysis else [], progress=progress)
    metrics = {}
    if summary["status"] == "ok" and analysis is not None:
        files, metrics = analysis.finish()
        cases.write_files(out, files)
    res = scene["numerics"]["resolution"]
    gate_results = gates.evaluate(gates.load_gates(scene), metrics, res) if summary["status"] == "ok" else []
    row = {
        "run_key": key, "case": scene.name, "solver": "sph",
        "settings": json.dumps({k: v for k, v in scene.overrides.items() if k != "numerics.resolution"},
                               sort_keys=True),
        "resolution": res, "n": summary["n_fluid"], "steps": summary["steps"],
        "wall_time_s": summary["wall_time_s"], "compile_time_s": summary["compile_time_s"],
        "status": summary["status"], "status_reason": summary["status_reason"],
        **{k: float(v) for k, v in metrics.items()},
        "gates_json": json.dumps(gate_results), "run_dir": str(out), "versions": json.dumps(versions()),
        "git_commit": git_commit(), "machine": machine(),
        "timestamp": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
    }
    summary["metrics"] = metrics
    summary["gates"] = gate_results
    summary["row"] = row
    io.write_json(summary_path, summary)
    return row
