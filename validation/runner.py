"""One SPH validation run: scene -> `sph.run.run_scene` with the case's analysis -> metrics, gates and
a results row (validation/rows.py), cached under runs/sph/<case>/<run_key>/.
"""
import hashlib
import json
import os
from pathlib import Path

from sph.io import read_json
from sph.scene import load_scene

from . import cases, gates, rows
from .analysis import run_analysed

REPO = Path(__file__).resolve().parents[1]


def runs_root():
    return Path(os.environ.get("SPH_RUNS_DIR", REPO / "runs"))


# What can change an SPH run's result or its cached row: the solver (every module under sph/, its
# subpackages included: the surface mesher writes the run's surface files when output.surface is
# set), its defaults, and the case analysis and row (not the sweep, the report, the distribution or
# the OpenFOAM side, whose edits must not invalidate every cached run), with the analyses split out of
# cases.py (cavity, taylor_couette: an edit of theirs kept the cached runs' tables) and the experimental data
# the analyses compare with.
RESULT_SOURCES = ("runner.py", "analysis.py", "cases.py", "cavity.py", "taylor_couette.py", "metrics.py",
                  "analytic.py", "references.py", "gates.py", "rows.py")


def source_files():
    """The files whose bytes `solver_source_hash` hashes, in a fixed order."""
    solver = sorted((REPO / "sph").rglob("*.py"), key=lambda p: p.relative_to(REPO).as_posix())
    data = sorted((REPO / "validation" / "references" / "experimental").glob("*.csv"))
    return solver + [REPO / "sph" / "defaults.toml"] + [REPO / "validation" / f for f in RESULT_SOURCES] + data


def solver_source_hash():
    h = hashlib.sha256()
    for p in source_files():
        h.update(p.read_bytes())
    return h.hexdigest()[:12]


def run_key(scene):
    """Hash of the checked scene and the solver source: a changed input reruns, an unchanged one not."""
    blob = json.dumps({"scene": scene.to_dict(), "src": solver_source_hash()}, sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def run_sph(scene_path, overrides=None, out_root=None, progress=True, force=False):
    """Run one SPH case (cached by run_key) and return its results row."""
    scene = load_scene(scene_path, overrides or {})
    key = run_key(scene)
    out = Path(out_root or runs_root()) / "sph" / scene.name / key
    summary_path = out / "summary.json"
    if summary_path.exists() and not force:
        cached = read_json(summary_path)
        if "row" in cached:
            return cached["row"]

    def gates_and_row(summary, metrics):
        res = scene["numerics"]["resolution"]
        g = gates.evaluate(gates.load_gates(scene), metrics, res) if summary["status"] == "ok" else []
        return {"gates": g, "row": rows.sph_row(key, scene, summary, metrics, g, out)}

    summary, _ = run_analysed(scene, out, cases.analysis_for(scene), annotate=gates_and_row, progress=progress)
    return summary["row"]
