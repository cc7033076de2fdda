"""physics.body_force in the wall pressure: Adami et al. (2012)'s p_w = (sum p_f W + (g - a_w).sum rho_f r_wf W) /
sum W takes the fluid's whole body acceleration, gravity and body force (sph/passes/walls.py). A tank at rest
under body_force = (0, -9.81) and none of gravity is held by its floor as under gravity: before, the floor's
wall particles read 4298 Pa against 4945 with gravity after 1 s (a helper's probe, session 25), and at the first
evaluation only the fluid's own pressure."""
import copy

import numpy as np

from sph.integrate import Simulation
from sph.scene import scene_from_dict

TANK = {  # tests/test_run_folder.py's tank (its step module is shared), at rest from a uniform state
    "case": {"name": "body_force_tank", "dim": 2, "length_scale": 0.1},
    "geometry": {"domain_min": [0.0, 0.0], "domain_max": [0.2, 0.15], "walls": ["x-", "x+", "y-"],
                 "fluid": [{"kind": "box", "min": [0.0, 0.0], "max": [0.2, 0.1]}]},
    "initial": {"field": "uniform"},
    "physics": {"c0": 15.0, "gravity": [0.0, -9.81], "artificial_viscosity": 0.02},
    "numerics": {"resolution": 10.0, "t_end": 0.01},
}


def _evaluated(physics):
    d = copy.deepcopy(TANK)
    d["physics"].update(physics)
    sim = Simulation(scene_from_dict(d, name="body_force_tank"))
    sim.initialise()
    return sim


def test_a_body_force_holds_the_floor_as_gravity_does():
    g = _evaluated({})
    f = _evaluated({"gravity": "none", "body_force": [0.0, -9.81]})
    assert np.array_equal(g.P.ids, f.P.ids)
    wall = g.P.fl == 0
    floor = wall & (g.P.pos[1] < 0) & (g.P.p > 0)  # the floor's wall particles with fluid near
    assert floor.sum() > 10
    # rho0 g times about a kernel support: the floor holds the water up
    assert (g.P.p[floor] > 0.5 * 1000.0 * 9.81 * g.scene.dx).all()
    np.testing.assert_allclose(f.P.p[wall], g.P.p[wall], rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(f.acc, g.acc, rtol=0, atol=1e-12 * np.abs(g.acc).max())
