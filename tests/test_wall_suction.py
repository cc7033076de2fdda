"""physics.wall_suction: a fluid particle's own pressure in its pairs with wall particles ("fluid_tension", the
default: Adami et al. 2012's pair) or floored at p_background there ("none", sph.terms.walls.wall_pair_floor).
On a tank in tension (a block at -2 kPa, so the floor row stays below p_b = 0 with its hydrostatic part), one
evaluation: the floor pulls its row down with "fluid_tension" and not with "none", and particles beyond a kernel
support from every wall feel the same force either way."""
import copy

import numpy as np

from sph.integrate import Simulation
from sph.scene import scene_from_dict

TANK = {  # tests/test_run_folder.py's tank (its step module is shared), the block in tension
    "case": {"name": "suction_tank", "dim": 2, "length_scale": 0.1},
    "geometry": {"domain_min": [0.0, 0.0], "domain_max": [0.2, 0.15], "walls": ["x-", "x+", "y-"],
                 "fluid": [{"kind": "box", "min": [0.0, 0.0], "max": [0.2, 0.1], "pressure": -2000.0}]},
    "physics": {"c0": 15.0, "gravity": [0.0, -9.81], "artificial_viscosity": 0.02},
    "numerics": {"resolution": 10.0, "t_end": 0.01},
}


def _acc(suction):
    d = copy.deepcopy(TANK)
    d["physics"]["wall_suction"] = suction
    sim = Simulation(scene_from_dict(d, name="suction_tank"))
    sim.initialise()
    return sim


def test_the_floor_pulls_a_tension_row_only_with_fluid_tension():
    a, b = _acc("fluid_tension"), _acc("none")
    assert np.array_equal(a.P.ids, b.P.ids)
    P, dx, H = a.P, a.scene.dx, a.scene.H
    f = P.fl > 0
    x, y = P.pos
    floor_row = f & (y < dx) & (x > H) & (x < 0.2 - H)
    assert (P.p[floor_row] < 0).all()  # in tension: -2 kPa + rho g depth
    dy = b.acc[1] - a.acc[1]
    assert (dy[floor_row] > 1.0).all()  # the floor's pull on the row, m/s^2: gone with "none"
    inner = f & (y > H) & (x > H) & (x < 0.2 - H)  # beyond a support from every wall: no wall pair
    # the same up to rounding: the two passes are different code, and the pair pass's fastmath may reassociate
    # their sums differently (1e-13 m/s^2 in a fresh cache; equal to the bit when one of them was cached)
    scale = np.abs(a.acc[:, f]).max()
    assert np.abs(a.acc[:, inner] - b.acc[:, inner]).max() <= 1e-12 * scale
    assert np.abs(a.drho - b.drho).max() <= 1e-12 * np.abs(a.drho).max()  # the floor changes only the pressure force


def test_a_tension_particle_through_a_wall_names_wall_suction():
    """The escape guard's line is followed by one naming physics.wall_suction when the particle that went
    through a wall was in tension (p < p_background); not for a particle at positive pressure, an open face,
    or with wall_suction = "none"."""
    from types import SimpleNamespace

    from sph.run import wall_suction_hint

    scene = scene_from_dict(copy.deepcopy(TANK), name="suction_tank")
    sim = SimpleNamespace(P=SimpleNamespace(ids=np.array([4, 9]), p=np.array([10.0, -6378.0])))
    info = {"quantity": "escape", "face": "x+", "ids": [9]}
    assert 'physics.wall_suction = "none"' in wall_suction_hint(scene, sim, info)
    assert wall_suction_hint(scene, sim, dict(info, ids=[4])) == ""
    assert wall_suction_hint(scene, sim, dict(info, face="y+")) == ""  # open: left the domain
    d = copy.deepcopy(TANK)
    d["physics"]["wall_suction"] = "none"
    assert wall_suction_hint(scene_from_dict(d, name="suction_tank"), sim, info) == ""
