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
    assert summarise([dict(row, gates_json="[]")]) == []
    assert "no gate was evaluated" in capsys.readouterr().err
    gate = {"metric": "m_x", "op": "<=", "threshold": 1.0, "value": 0.5, "passed": True, "resolution": 15.0,
            "reason": "r", "slow": False, "known_failure": None}
    assert summarise([dict(row, gates_json=json.dumps([gate]))]) == []
    assert "gates all pass (1 evaluated)" in capsys.readouterr().err
