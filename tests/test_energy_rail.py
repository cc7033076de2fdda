"""The energy rail (sph.guards.check_energy, in sph.run's outputs): a scene with no energy input stops as unstable
where E_k + E_p exceeds (1 + ENERGY_CREATED) of its value at t = 0 (a helper's probe, session 25: the five-minute
tank with neither artificial viscosity nor density diffusion at resolution 40 grew E_k + E_p by 21 % and ended "ok";
with the rail it stops at t = 4.05 s at 1.052)."""
import copy
import json
from types import SimpleNamespace

import numpy as np
import pytest

from sph import guards
from sph.guards import Unstable, check_energy, energy_inputs, mechanical_energy
from sph.scene import load_scene, scene_from_dict

TANK = {  # tests/test_run_folder.py's tank (its step module is shared)
    "case": {"name": "energy_tank", "dim": 2, "length_scale": 0.1},
    "geometry": {"domain_min": [0.0, 0.0], "domain_max": [0.2, 0.15], "walls": ["x-", "x+", "y-"],
                 "fluid": [{"kind": "box", "min": [0.0, 0.0], "max": [0.2, 0.1]}]},
    "physics": {"c0": 15.0, "gravity": [0.0, -9.81], "artificial_viscosity": 0.02},
    "numerics": {"resolution": 10.0, "t_end": 0.01},
    "output": {"interval": 0.001},
}


@pytest.mark.parametrize("case, inputs", [
    ("dam_break_2d", []), ("taylor_green_2d", []), ("dam_break_3d", []), ("poiseuille_2d", ["physics.body_force"]),
    ("couette_2d", ["geometry.wall_velocity"]), ("cavity_2d", ["geometry.wall_velocity"]),
    ("droplet_2d", ["physics.surface_tension"]), ("taylor_couette_2d", ["a moving obstacle"])])
def test_the_shipped_cases_energy_inputs(case, inputs):
    assert energy_inputs(load_scene(f"cases/{case}.toml")) == inputs


def test_a_block_pressure_and_gravity_along_a_periodic_axis_are_inputs():
    d = copy.deepcopy(TANK)
    d["geometry"]["fluid"][0]["pressure"] = 100.0
    assert energy_inputs(scene_from_dict(d, name="t")) == ["a fluid block's pressure"]


def test_mechanical_energy_and_the_rail():
    scene = scene_from_dict(copy.deepcopy(TANK), name="t")
    P = SimpleNamespace(fl=np.array([1.0, 1.0, 0.0]), mass=np.array([2.0, 1.0, 5.0]),
                        vel=np.array([[3.0, 0.0, 9.0], [4.0, 0.0, 9.0]]), pos=np.array([[0.1, 0.1, 0.1], [0.5, 1.0, 2.0]]))
    sim = SimpleNamespace(P=P, scene=scene, lo=np.zeros(3), length=np.array([0.2, 0.15, 0.0]), dim=2, steps=7, t=0.25)
    e = 0.5 * 2.0 * 25.0 + 9.81 * (2.0 * 0.5 + 1.0 * 1.0)  # the wall particle (fl 0) counts for nothing
    assert mechanical_energy(sim) == pytest.approx(e, rel=1e-14)
    check_energy(sim, e, e / (1.0 + guards.ENERGY_CREATED) * 1.001)  # within the rail
    with pytest.raises(Unstable) as info:
        check_energy(sim, e, e / (1.0 + guards.ENERGY_CREATED) * 0.999)
    assert info.value.info["quantity"] == "energy" and info.value.info["step"] == 7
    # gravity pointing up (+y): heights from the top of the domain, the corner gravity points to
    up = scene_from_dict(dict(copy.deepcopy(TANK), physics=dict(TANK["physics"], gravity=[0.0, 9.81])), name="t")
    assert mechanical_energy(dict_sim(sim, up)) == pytest.approx(25.0 + 9.81 * (2.0 * (0.15 - 0.5) + (0.15 - 1.0)))


def dict_sim(sim, scene):
    return SimpleNamespace(**dict(vars(sim), scene=scene))


def test_a_run_that_creates_energy_stops_unstable_with_its_last_good_state(monkeypatch, tmp_path):
    """E_k + E_p as a run would measure it, 1.2 x its first value from the third output on: the run stops there,
    unstable, quantity energy, its last good state the second output's."""
    import sph.run as run_mod
    from sph.run import run_scene

    calls = []

    def growing(sim):
        calls.append(sim.t)
        return 1.0 if len(calls) < 3 else 1.2

    monkeypatch.setattr(run_mod, "mechanical_energy", growing)
    summary, _ = run_scene(scene_from_dict(copy.deepcopy(TANK), name="energy_tank"), tmp_path, progress=False)
    assert summary["status"] == "unstable" and summary["unstable"]["quantity"] == "energy"
    assert summary["unstable"]["value"] == pytest.approx(1.2) and summary["metrics"] == {}
    assert summary["last_good_t"] == pytest.approx(calls[1]) and (tmp_path / "last_good.vtp").exists()
    saved = json.loads((tmp_path / "summary.json").read_text())
    assert saved["status"] == "unstable"


@pytest.mark.parametrize("g", [-9.81, 9.81])
def test_the_stability_monitor_measures_the_rails_energies(g):
    """validation.stability.monitor's E_k and E_p (its energy_ratio) are the energy rail's, to the bit: it measured
    E_p from domain_min itself, negative for gravity up (+y) where the rail's heights start at the top."""
    from sph.device import new_simulation
    from validation.stability.monitor import StabilityMonitor

    scene = scene_from_dict(dict(copy.deepcopy(TANK), physics=dict(TANK["physics"], gravity=[0.0, g])), name="t")
    sim = new_simulation(scene)
    sim.initialise()
    sim.P.vel[:, sim.P.fl > 0] = [[0.3], [0.1]]
    monitor = StabilityMonitor(scene)
    monitor.observe(sim)
    (row,) = monitor.rows
    assert row["ekin"] == guards.kinetic_energy(sim) > 0 and row["epot"] == guards.potential_energy(sim) > 0
    assert row["ekin"] + row["epot"] == mechanical_energy(sim)
