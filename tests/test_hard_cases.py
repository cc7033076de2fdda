"""Hard cases (cases/hard/): each meets its stability criteria at its CI size, or is a documented expected
failure whose detection is what is tested; and every guard rail of Simulation.check() can be forced.

Each hard scene runs once at its `[ci]` size (validation/stability.py `run_case`); a stable one must pass
every [[criterion]] of its `<name>.stability.toml`; an expected failure must stop with status
"unstable", the expected guard rail in summary.json (quantity, step, time, particle ids), the reason
naming them, and last_good.vtp written.
"""
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from sph.integrate import Simulation
from sph.run import run_scene
from sph.scene import load_scene
from validation.stability import HARD, load_criteria, run_case

REPO = Path(__file__).resolve().parents[1]
SCENES = sorted(p.stem for p in HARD.glob("*.toml") if not p.name.endswith(".stability.toml"))
DAM = REPO / "cases" / "dam_break_2d.toml"
ENV = {**os.environ, "NUMBA_NUM_THREADS": "1"}


def test_at_least_eight_hard_scenes_each_with_criteria():
    assert len(SCENES) >= 8
    for name in SCENES:
        c = load_criteria(HARD / f"{name}.toml")
        load_scene(HARD / f"{name}.toml", c["ci"])  # the scene and its CI overrides are valid
        if c["expect"] == "stable":
            assert len(c["criterion"]) >= 3, name
        assert all(cr["reason"] for cr in c["criterion"])


def _assert_detected(summary, out, quantity):
    assert summary["status"] == "unstable"
    u = summary["unstable"]
    assert u["quantity"] == quantity, summary["status_reason"]
    assert u["step"] > 0 and u["t"] > 0
    reason = summary["status_reason"]
    assert f"step {u['step']}" in reason and "t = " in reason
    if quantity != "dt_collapse":
        assert u["ids"] and all(isinstance(i, int) for i in u["ids"])
        assert f"particle id {u['ids'][0]}" in reason
    assert (Path(out) / "last_good.vtp").is_file()
    assert summary["last_good_t"] is not None and summary["last_good_t"] <= u["t"]
    on_disk = json.loads((Path(out) / "summary.json").read_text())
    assert on_disk["status"] == "unstable" and on_disk["unstable"]["quantity"] == quantity


@pytest.mark.parametrize("name", SCENES)
def test_hard_case(name, tmp_path):
    out = tmp_path / name
    summary, metrics, results, crit = run_case(HARD / f"{name}.toml", out)
    if crit["expect"] == "stable":
        assert summary["status"] == "ok", summary["status_reason"]
        failed = [f"{r['metric']} = {r['value']:.4g} (need {r['op']} {r['threshold']}: {r['reason']})"
                  for r in results if not r["ok"]]
        assert not failed, f"{name}: " + "; ".join(failed)
    else:
        _assert_detected(summary, out, crit["expected_quantity"])


def test_expected_failure_through_the_cli(tmp_path):
    """`sph run` of the expected failure exits 3 and leaves summary.json (unstable) and last_good.vtp."""
    out = tmp_path / "inviscid"
    r = subprocess.run([sys.executable, "-m", "sph.cli", "run", str(HARD / "dam_break_inviscid.toml"),
                        "--set", "numerics.resolution=20", "--out", str(out), "--quiet"],
                       cwd=REPO, env=ENV, capture_output=True, text=True, timeout=300)
    assert r.returncode == 3, r.stderr
    assert "UNSTABLE" in r.stderr and "density error" in r.stderr
    summary = json.loads((out / "summary.json").read_text())
    _assert_detected(summary, out, "density_error")


def test_droplet_with_too_low_c0_is_caught_by_the_density_guard(tmp_path):
    """The measured failure of droplet_high_sigma's first design (c0 = 4 m/s): the tips clump and the
    density guard rail fires before anything non-finite happens. c0 = 4 is marginal (max density error
    0.195-0.22 against the rail's 0.2, at t = 0.26 s; runs of the pair-symmetric solver have ended both
    ways), so the test takes c0 = 3, which fires at t = 0.03 s."""
    out = tmp_path / "drop_c0_3"
    summary, *_ = run_case(HARD / "droplet_high_sigma.toml", out, overrides={"physics.c0": 3.0})
    _assert_detected(summary, out, "density_error")
    assert summary["unstable"]["value"] > 0.2


# ---- each guard rail, forced --------------------------------------------------------------------
def _small_dam(**over):
    ov = {"numerics.resolution": 10.0, "numerics.t_end": 0.05, "output.interval": 0.005, **over}
    return load_scene(DAM, ov)


def _inject(step, action):
    def on_step(sim):
        if sim.steps == step:
            action(sim)
    return on_step


def _fluid(sim, key=None):
    f = np.flatnonzero(sim.P.fl > 0)
    return f if key is None else f[np.argmin(key(sim.P.pos[:, f]))]


def test_guard_nonfinite(tmp_path):
    def nan_velocity(sim):
        sim.P.vel[0, _fluid(sim)[0]] = np.nan

    sc = _small_dam()
    summary, sim = run_scene(sc, tmp_path, progress=False, on_step=_inject(30, nan_velocity))
    _assert_detected(summary, tmp_path, "nonfinite")
    assert summary["unstable"]["step"] == 31


def test_guard_nonfinite_acceleration(tmp_path):
    """A NaN that only the evaluation sees (a wall particle's position: walls are not in the state's
    reductions) stops the step that computes it, as a non-finite acceleration of a fluid neighbour."""
    def nan_wall(sim):
        w = np.flatnonzero(sim.P.fl == 0)
        sim.P.pos[0, w[np.argmin(sim.P.pos[1, w] ** 2 + sim.P.pos[0, w] ** 2)]] = np.nan  # the corner x- y-

    sc = _small_dam()
    summary, sim = run_scene(sc, tmp_path, progress=False, on_step=_inject(30, nan_wall))
    _assert_detected(summary, tmp_path, "nonfinite")
    assert summary["unstable"]["step"] == 31
    assert "non-finite acceleration" in summary["status_reason"]
    i = np.flatnonzero(sim.P.ids == summary["unstable"]["ids"][0])[0]
    assert sim.P.fl[i] > 0 and not np.isfinite(sim.acc[:, i]).all()


def test_guard_escape_through_a_wall(tmp_path):
    ids = {}

    def kick_into_wall(sim):  # the fluid particle nearest the x- wall, at 1000 m/s towards it
        i = _fluid(sim, key=lambda x: x[0])
        ids["id"] = int(sim.P.ids[i])
        sim.P.vel[0, i] = -1000.0

    summary, sim = run_scene(_small_dam(), tmp_path, progress=False, on_step=_inject(30, kick_into_wall))
    _assert_detected(summary, tmp_path, "escape")
    assert summary["unstable"]["face"] == "x-" and summary["unstable"]["ids"] == [ids["id"]]
    assert "went through the wall x-" in summary["status_reason"]


def test_guard_density_error(tmp_path):
    ids = {}

    def compress(sim):  # +50 % density on one particle (both leapfrog levels)
        i = _fluid(sim)[5]
        ids["id"] = int(sim.P.ids[i])
        sim.P.rho[i] *= 1.5
        sim.rho_prev[i] *= 1.5

    summary, sim = run_scene(_small_dam(), tmp_path, progress=False, on_step=_inject(30, compress))
    _assert_detected(summary, tmp_path, "density_error")
    assert summary["unstable"]["ids"] == [ids["id"]] and summary["unstable"]["value"] > 0.4


def test_guard_dt_collapse_through_the_cli(tmp_path):
    """dt_collapse = 0.97: the step falls below 0.97 dt0 as the surge accelerates (dt ~ h/(c0 + |u|))."""
    out = tmp_path / "dt"
    r = subprocess.run([sys.executable, "-m", "sph.cli", "run", str(DAM), "--set", "numerics.resolution=10",
                        "--set", "numerics.t_end=0.1", "--set", "numerics.dt_collapse=0.97", "--out", str(out),
                        "--quiet"], cwd=REPO, env=ENV, capture_output=True, text=True, timeout=300)
    assert r.returncode == 3, r.stderr
    summary = json.loads((out / "summary.json").read_text())
    _assert_detected(summary, out, "dt_collapse")
    assert "time step collapsed" in summary["status_reason"] and "limit: cfl" in summary["status_reason"]


def test_guard_rails_also_run_on_output_steps():
    """A step shortened to land on an output time is checked too (a bad state must not be written as an
    output or kept as the last good state), but its short dt is not a collapse."""
    from sph.integrate import Unstable

    sim = Simulation(_small_dam())
    sim.initialise()
    sim.step()
    sim.step(t_stop=sim.t + 1e-9)  # dt = 1e-9 s < dt_collapse x dt0 = 1e-7 s: an output step, not a collapse
    assert sim.dt_limit == "output" and sim.dt < 1e-3 * sim.dt0
    sim.P.vel[1, _fluid(sim)[0]] = np.inf
    with pytest.raises(Unstable) as e:
        sim.step(t_stop=sim.t + 1e-6)
    assert sim.dt_limit == "output" and e.value.info["quantity"] == "nonfinite"
