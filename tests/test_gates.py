"""The gate files' contract (validation/gates.py): a known failure is still evaluated and still fails, is
listed apart from the failures, and is an error the day it passes; an unknown key is refused."""
import pytest

from validation import gates


def _gate(**kw):
    g = {"metric": "m_err", "op": "abs<=", "threshold": 0.05, "resolution": 20.0, "slow": False,
         "reason": "why 5 %", "solver": "sph"}
    g.update(kw)
    return g


def test_known_failure_is_listed_apart_and_strict():
    plain, known = _gate(), _gate(metric="m_peak", known_failure="acoustic peak")
    res = gates.evaluate([plain, known], {"m_err": 0.01, "m_peak": 5.0}, 20.0)
    assert [r["passed"] for r in res] == [True, False]  # still evaluated, still a failure
    assert gates.failures(res) == []
    assert gates.known(res) == ["m_peak = 5.0 not abs<= 0.05 at resolution 20 (why 5 %) [known: acoustic peak]"]
    res = gates.evaluate([plain, known], {"m_err": 0.5, "m_peak": 0.01}, 20.0)  # the known one passes now
    fails = gates.failures(res)
    assert len(fails) == 2 and "remove its known_failure" in fails[1] and gates.known(res) == []
    res = gates.evaluate([known], {}, 20.0)  # not evaluated is a failure, known or not
    assert len(gates.failures(res)) == 1


def test_unknown_gate_key_refused(tmp_path):
    from sph.scene import load_scene

    (tmp_path / "c.toml").write_text((__import__("pathlib").Path(__file__).parents[1] / "cases" /
                                      "poiseuille_2d.toml").read_text())
    (tmp_path / "poiseuille_2d.gates.toml").write_text(
        '[[gate]]\nmetric = "m_x"\nop = "<="\nthreshold = 1\nreason = "r"\nknown_fail = "typo"\n')
    scene = load_scene(tmp_path / "c.toml")
    with pytest.raises(gates.GateFileError, match="known_fail"):
        gates.load_gates(scene)


def test_the_sweep_summary_says_when_no_gate_was_evaluated(capsys):
    """A quick sweep of a case whose gates sit at the full sweep's resolutions evaluated none, and said "gates
    all pass"; it now says that none was evaluated, and otherwise how many were."""
    import json

    from validation.sweep import summarise

    row = {"solver": "sph", "case": "droplet_rest_2d", "resolution": 15.0, "status": "ok", "status_reason": ""}
    assert summarise([dict(row, gates_json="[]")], quick=True) == []  # its gates are slow: the full sweep's
    assert "no gate was evaluated" in capsys.readouterr().err
    gate = {"metric": "m_x", "op": "<=", "threshold": 1.0, "value": 0.5, "passed": True, "resolution": 15.0,
            "reason": "r", "slow": False, "known_failure": None}
    assert summarise([dict(row, gates_json=json.dumps([gate]))], quick=True) == []
    assert "gates all pass (1 evaluated)" in capsys.readouterr().err


POIS = __import__("pathlib").Path(__file__).parents[1] / "cases" / "poiseuille_2d.toml"
GATE = '[[gate]]\nmetric = "m_l2_steady"\nop = "<="\nthreshold = 0.03\nresolution = 10.0\nreason = "r"\n'


@pytest.mark.parametrize("text, match", [
    (GATE.replace("threshold = 0.03", 'threshold = "0.03"'), r"gate\[0\]\.threshold: '0\.03' is not a number"),
    (GATE.replace("threshold = 0.03", "threshold = true"), r"threshold: True is not a number"),
    (GATE.replace("resolution = 10.0", 'resolution = "10"'), r"resolution: '10' is not a positive number"),
    (GATE.replace('op = "<="', 'op = "<"'), r"gate\[0\]\.op: '<'"),
    (GATE.replace('metric = "m_l2_steady"', 'metric = "l2_steady"'), r"metric: 'l2_steady' is not a metric name"),
    (GATE + 'solver = "interFoam"\n', r"solver: 'interFoam'; expected one of"),
    (GATE + 'slow = "no"\n', r"slow: 'no'; expected true or false"),
    (GATE.replace("[[gate]]", "[[gates]]"), r"unknown table or key 'gates'"),
    (GATE.replace('metric = "m_l2_steady"', 'metric = "order:m_l2_steady"'), r"an order gate needs two or more"),
    (GATE + "resolution = \n", r"not valid TOML"),
])
def test_a_bad_gates_file_names_the_gate_and_key(tmp_path, text, match):
    """A new user's gates files (session 24): a string threshold crashed after the runs, `threshold = true` passed
    as 1.0, and [[gates]], solver = "interFoam" or slow = "no" were taken silently; each is a GateFileError now."""
    from sph.scene import load_scene

    (tmp_path / "poiseuille_2d.toml").write_text(POIS.read_text())
    (tmp_path / "poiseuille_2d.gates.toml").write_text(text)
    with pytest.raises(gates.GateFileError, match=match):
        gates.load_gates(load_scene(tmp_path / "poiseuille_2d.toml"))


def test_a_gate_on_a_metric_the_run_lacks_says_so():
    res = gates.evaluate([_gate(metric="m_l2_stedy")], {"m_l2_steady": 0.01, "m_linf_steady": 0.02}, 20.0)
    (line,) = gates.failures(res)
    assert "m_l2_stedy: NOT EVALUATED at resolution 20: the run has no such metric (did you mean m_l2_steady" in line
    (line,) = gates.failures(gates.evaluate([_gate()], {"m_err": float("nan")}, 20.0))
    assert "NOT EVALUATED" in line and "its value is nan" in line


def test_sweep_checks_gates_files_before_running(tmp_path, monkeypatch, capsys):
    """sph validate refuses a bad gates file up front (exit 2, nothing run or written), not after its runs."""
    from validation import sweep

    (tmp_path / "mine_2d.toml").write_text(POIS.read_text().replace('name = "poiseuille_2d"', 'name = "mine_2d"'))
    (tmp_path / "mine_2d.gates.toml").write_text(GATE.replace("threshold = 0.03", 'threshold = "0.03"'))
    monkeypatch.setattr(sweep, "CASES_DIR", tmp_path)
    monkeypatch.setattr(sweep, "run_local", lambda *a, **k: pytest.fail("ran"))
    table = tmp_path / "results" / "results.parquet"
    assert sweep.main_validate(["--cases", "mine_2d", "--no-foam", "--table", str(table)]) == 2
    assert "mine_2d.gates.toml: gate[0].threshold" in capsys.readouterr().err and not table.exists()


def test_a_case_in_no_plan_runs_at_its_scene_and_gate_resolutions(tmp_path, monkeypatch):
    """A new user's case, accepted by `--cases` and then run at no resolution (an empty results table, then a
    traceback): it runs at its scene's resolution and every resolution its gates name (quick: not the slow ones)."""
    from validation import jobs

    (tmp_path / "mine_2d.toml").write_text(POIS.read_text().replace('name = "poiseuille_2d"', 'name = "mine_2d"'))
    (tmp_path / "mine_2d.gates.toml").write_text(
        GATE + GATE.replace("resolution = 10.0", "resolution = 40.0") + "slow = true\n"
        + GATE.replace('metric = "m_l2_steady"', 'metric = "order:m_l2_steady"').replace(
            "resolution = 10.0", "resolutions = [10.0, 30.0]"))
    monkeypatch.setattr(jobs, "CASES_DIR", tmp_path)
    assert not jobs.planned("mine_2d") and jobs.planned("poiseuille_2d")
    assert [j.resolution for j in jobs.unplanned_jobs("mine_2d", quick=True)] == [10.0, 20.0, 30.0]
    assert [j.resolution for j in jobs.unplanned_jobs("mine_2d", quick=False)] == [10.0, 20.0, 30.0, 40.0]


def _row(res, v, key, ts="t1", gates_json="[]", case="mine_2d"):
    return {"case": case, "solver": "sph", "resolution": res, "settings": "{}", "status": "ok", "status_reason": "",
            "m_l2_steady": v, "run_key": key, "timestamp": ts, "gates_json": gates_json}


def test_order_gate_fits_the_resolutions_it_names():
    from validation.sweep import named_order

    rows = [_row(10.0, 0.04, "a"), _row(20.0, 0.01, "b"), _row(40.0, 0.008, "c")]
    assert named_order(rows, "mine_2d", "m_l2_steady", [10.0, 20.0]) == pytest.approx(2.0)
    assert named_order(rows, "mine_2d", "m_l2_steady", [10.0, 80.0]) is None


def test_gates_at_resolutions_the_sweep_did_not_run_are_failures(tmp_path, monkeypatch):
    from validation import sweep

    (tmp_path / "mine_2d.toml").write_text(POIS.read_text().replace('name = "poiseuille_2d"', 'name = "mine_2d"'))
    (tmp_path / "mine_2d.gates.toml").write_text(
        GATE + GATE.replace("resolution = 10.0", "resolution = 40.0") + 'solver = "icofoam"\n')
    monkeypatch.setattr(sweep, "CASES_DIR", tmp_path)
    failed, skipped = sweep.unevaluated([_row(20.0, 0.01, "b")], quick=False, with_foam=False)
    assert len(failed) == 1 and "sph mine_2d: m_l2_steady at resolution 10: NOT EVALUATED" in failed[0]
    assert "(it ran 20;" in failed[0]
    assert skipped == ["icofoam mine_2d: m_l2_steady at resolution 40: SKIPPED, no OpenFOAM runs in this sweep"]
    assert sweep.unevaluated([_row(10.0, 0.01, "a")], quick=False, with_foam=False)[0] == []


def test_a_cached_run_carries_this_sweeps_gates_into_the_table(tmp_path):
    """A run read back from its cache has its old timestamp; its row in the table is replaced by this sweep's (with
    the gates of the gates file as it is now), not kept with the verdict of a gates file since edited."""
    import json

    import pandas as pd

    from validation.sweep import append_rows

    table = tmp_path / "results.parquet"
    assert append_rows([], table) == 0 and not table.exists()  # nothing ran: no empty table
    assert append_rows([_row(10.0, 0.015, "a", gates_json=json.dumps([{"passed": True}]))], table) == 1
    assert append_rows([_row(10.0, 0.015, "a", gates_json=json.dumps([{"passed": False}])),
                        _row(20.0, 0.005, "b")], table) == 1
    df = pd.read_parquet(table)
    assert len(df) == 2 and json.loads(df[df.run_key == "a"].gates_json.iloc[0]) == [{"passed": False}]


def test_sweep_checks_the_analysis_fits_before_running(tmp_path, monkeypatch, capsys):
    from validation import sweep

    (tmp_path / "mine_2d.toml").write_text(POIS.read_text().replace('name = "poiseuille_2d"', 'name = "mine_2d"')
                                           .replace("length_scale = 0.001", "length_scale = 0.0005"))
    monkeypatch.setattr(sweep, "CASES_DIR", tmp_path)
    monkeypatch.setattr(sweep, "run_local", lambda *a, **k: pytest.fail("ran"))
    assert sweep.main_validate(["--cases", "mine_2d", "--no-foam", "--table", str(tmp_path / "r.parquet")]) == 2
    assert 'analysis = "poiseuille"' in capsys.readouterr().err


def test_the_dam_break_gates_files_say_the_front_window_the_metric_uses():
    """dam_break_2d_long.gates.toml said its front and height were measured over T <= 3.3; the metrics take T <= 3
    (validation.metrics.FRONT_T_MAX, tau <= 3/sqrt(2))."""
    import re
    from pathlib import Path

    from validation.metrics import FRONT_T_MAX

    for path in sorted((Path(__file__).resolve().parents[1] / "cases").glob("dam_break*.gates.toml")):
        for t in re.findall(r"\bT <= ([\d.]+)", path.read_text()):
            assert float(t) == FRONT_T_MAX, (path.name, t)
