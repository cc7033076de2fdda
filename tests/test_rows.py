"""validation/rows.py: one results-row contract for SPH, interFoam and failed jobs; the run key's sources
(validation/runner.py). No run needed."""
import json
import sys
from pathlib import Path

from sph.kernels import support_radius
from sph.scene import load_scene
from validation import rows
from validation.jobs import Job

CASES = Path(__file__).resolve().parents[1] / "cases"


def _summary(n_fluid=100, steps=7):
    return {"n_fluid": n_fluid, "steps": steps, "wall_time_s": 1.5, "compile_time_s": 0.5, "status": "ok",
            "status_reason": ""}


def test_sph_row_has_every_column_and_h_and_support_radius():
    scene = load_scene(CASES / "poiseuille_2d.toml", {"numerics.resolution": 10.0, "numerics.h_over_dx": 1.5})
    r = rows.sph_row("abc", scene, _summary(), {"m_l2_steady": 0.25}, [], "/tmp/x")
    assert set(rows.COLUMNS) <= set(r)
    assert r["h"] == scene.h and r["H"] == support_radius(scene["numerics"]["kernel"], scene.h) and r["H"] > r["h"]
    assert json.loads(r["settings"]) == {"numerics.h_over_dx": 1.5}       # the resolution has its own column
    assert r["m_l2_steady"] == 0.25 and r["n"] == 100 and r["steps"] == 7 and r["run_dir"] == "/tmp/x"
    assert json.loads(r["gates_json"]) == [] and "numba" in json.loads(r["versions"])


def test_provenance_is_the_same_for_every_solver():
    scene = load_scene(CASES / "poiseuille_2d.toml", {"numerics.resolution": 10.0})
    s = rows.sph_row("abc", scene, _summary(), {}, [], "")
    f = rows.row(run_key="def", case="poiseuille_2d", solver="interfoam", resolution=10.0, status="ok")
    failed = rows.failed_row(Job("poiseuille_2d", "sph", 10.0, (("numerics.cfl", 0.1),)), "ValueError: x")
    for r in (f, failed):
        assert set(rows.COLUMNS) <= set(r) and r["git_commit"] == s["git_commit"] and r["machine"] == s["machine"]
    assert s["machine"].endswith(" cores")
    assert s["git_commit"] == "" or len(s["git_commit"].removesuffix("-dirty")) == 40  # the full hash (-dirty: edited)
    assert failed["status"] == "failed" and failed["run_key"].startswith("failed-poiseuille_2d-sph-10-")
    assert json.loads(failed["settings"]) == {"numerics.cfl": 0.1} and f["settings"] == "{}"


def test_run_key_hashes_every_solver_module_in_subpackages_too():
    from validation.runner import REPO, source_files

    files = set(source_files())
    solver = set((REPO / "sph").rglob("*.py"))
    assert any(p.parent != REPO / "sph" for p in solver)                        # sph/surface/ at least
    assert solver <= files and REPO / "sph" / "defaults.toml" in files
    assert REPO / "validation" / "analysis.py" in files and REPO / "validation" / "rows.py" in files


def test_git_commit_marks_a_changed_tree(tmp_path, monkeypatch):
    """A row made from edited, uncommitted code says so: its commit hash gets git describe's "-dirty"."""
    import subprocess

    from validation import rows as rows_mod

    git = ["git", "-C", str(tmp_path), "-c", "user.name=t", "-c", "user.email=t@t"]
    subprocess.run(["git", "init", "-q", str(tmp_path)], check=True)
    (tmp_path / "a.py").write_text("x = 1\n")
    subprocess.run(git + ["add", "a.py"], check=True)
    subprocess.run(git + ["commit", "-qm", "a"], check=True)
    monkeypatch.setattr(rows_mod, "REPO", tmp_path)
    clean = rows_mod.git_commit()
    assert len(clean) == 40
    (tmp_path / "new.txt").write_text("untracked: not a change of the code\n")
    assert rows_mod.git_commit() == clean
    (tmp_path / "a.py").write_text("x = 2\n")
    assert rows_mod.git_commit() == clean + "-dirty"


def test_run_key_hashes_every_suite_module_a_run_imports_and_the_reference_data():
    """Every validation module a run reaches through its imports (validation.runner -> analysis -> cases -> ...),
    and the experimental data the analyses compare with, is in the run key: cavity.py and taylor_couette.py, split
    out of cases.py, were not, so an edit of their analysis kept the cached runs' metrics and tables (probe 7)."""
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from test_structure import import_graph

    from validation.runner import REPO, source_files

    g, seen, todo = import_graph(), set(), ["validation.runner"]
    while todo:
        m = todo.pop()
        if m not in seen:
            seen.add(m)
            todo += [t for t in g.get(m, ()) if t.startswith("validation.")]
    files = set(source_files())
    missing = sorted(m for m in seen if REPO / (m.replace(".", "/") + ".py") not in files)
    assert not missing, missing
    data = set((REPO / "validation" / "references" / "experimental").glob("*.csv"))
    assert data and data <= files, sorted(p.name for p in data - files)
