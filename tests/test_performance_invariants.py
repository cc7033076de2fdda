"""The performance work must not change the numbers: the optimised sort/evaluate/update give the same
acc, drho, p, rho and wall p/rho/ghost velocity as a frozen copy of the pre-optimisation solver
(tests/perf_reference), to 1e-12 of each field's magnitude, on small scenes covering every code path
the benchmark touches: a walled 2D tank with gravity, Tait, fourtakas_2019 and artificial viscosity
(and with morris_1997, the benchmark's set); a periodic box with morris_1997 and summation density
(kdk); a 2D drop with csf_morris_2000 and sun_2017 shifting (symplectic); a 3D tank periodic in y.

Particles are jittered (positions, velocities, densities) so that every term is non-zero, then one
evaluation and a few steps are compared particle by particle (matched by id).
"""
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent / "perf_reference"))
from reference import RefSimulation  # noqa: E402

from sph.integrate import Simulation  # noqa: E402
from sph.scene import scene_from_dict  # noqa: E402
from sph.state import build_particles  # noqa: E402

RTOL = 1e-12
STEPS = 3

TANK = {
    "case": {"name": "inv_tank", "dim": 2, "length_scale": 0.1},
    "geometry": {"domain_min": [0.0, 0.0], "domain_max": [0.3, 0.2], "walls": ["x-", "x+", "y-"],
                 "fluid": [{"kind": "box", "min": [0.0, 0.0], "max": [0.1, 0.15]}]},
    "physics": {"eos": "tait", "c0": 15.0, "density": "continuity", "density_diffusion": "fourtakas_2019",
                "artificial_viscosity": 0.02, "gravity": [0.0, -9.81]},
    "numerics": {"resolution": 30.0, "t_end": 1.0},
}
TANK_MORRIS = {**TANK, "case": {**TANK["case"], "name": "inv_tank_morris"},
               "fluid": {"nu": 1e-3},
               "physics": {**TANK["physics"], "artificial_viscosity": 0.0, "viscosity": "morris_1997"}}
BOX = {
    "case": {"name": "inv_box", "dim": 2, "length_scale": 0.1},
    "fluid": {"nu": 1e-2},
    "geometry": {"domain_min": [0.0, 0.0], "domain_max": [0.1, 0.1], "periodic": [True, True],
                 "fluid": [{"kind": "box", "min": [0.0, 0.0], "max": [0.1, 0.1]}]},
    "physics": {"density": "summation", "viscosity": "morris_1997", "body_force": [1.0, 0.0]},
    "numerics": {"resolution": 25.0, "integrator": "kdk", "t_end": 1.0},
}
DROP = {
    "case": {"name": "inv_drop", "dim": 2, "length_scale": 0.01},
    "fluid": {"nu": 1e-5, "sigma": 0.07},
    "geometry": {"domain_min": [-0.01, -0.01], "domain_max": [0.01, 0.01],
                 "fluid": [{"kind": "ellipse", "center": [0.0, 0.0], "semi_axes": [0.005, 0.004],
                            "packing": "rings"}]},
    "physics": {"surface_tension": "csf_morris_2000", "shifting": "sun_2017", "viscosity": "morris_1997",
                "density_diffusion": "molteni_2009"},
    "numerics": {"resolution": 25.0, "integrator": "symplectic", "t_end": 1.0},
}
TANK3D = {
    "case": {"name": "inv_tank3d", "dim": 3, "length_scale": 0.1},
    "fluid": {"nu": 1e-4},
    "geometry": {"domain_min": [0.0, 0.0, 0.0], "domain_max": [0.2, 0.1, 0.15], "periodic": [False, True, False],
                 "walls": ["x-", "x+", "z-"],
                 "fluid": [{"kind": "box", "min": [0.0, 0.0, 0.0], "max": [0.1, 0.1, 0.1]}]},
    "physics": {"eos": "tait", "c0": 15.0, "density_diffusion": "fourtakas_2019", "viscosity": "mueller_2003",
                "artificial_viscosity": 0.02, "gravity": [0.0, 0.0, -9.81], "wall_slip": "free_slip"},
    "numerics": {"resolution": 12.0, "t_end": 1.0},
}
SCENES = {"tank": TANK, "tank_morris": TANK_MORRIS, "box": BOX, "drop": DROP, "tank3d": TANK3D}


def _jittered(scene, seed=1):
    P = build_particles(scene)
    rng = np.random.default_rng(seed)
    f = P.fl > 0
    nf = int(f.sum())
    dx = scene.dx
    lo = np.array(scene["geometry"]["domain_min"])
    hi = np.array(scene["geometry"]["domain_max"])
    pos = P.pos[:, f] + rng.uniform(-0.15, 0.15, (scene.dim, nf)) * dx
    P.pos[:, f] = np.clip(pos, lo[:, None] + 1e-3 * dx, hi[:, None] - 1e-3 * dx)
    P.vel[:, f] = rng.normal(0.0, 0.05, (scene.dim, nf))
    P.rho[f] *= 1.0 + rng.uniform(-2e-3, 2e-3, nf)
    return P


def _by_id(sim, a):
    order = np.argsort(sim.P.ids)
    return a[..., order]


def _same(name, new, ref, new_sim, ref_sim):
    a = _by_id(new_sim, np.asarray(new, dtype=np.float64))
    b = _by_id(ref_sim, np.asarray(ref, dtype=np.float64))
    assert a.shape == b.shape, name
    scale = np.max(np.abs(b)) if b.size else 0.0
    err = np.max(np.abs(a - b)) if b.size else 0.0
    assert err <= RTOL * max(scale, 1e-300), f"{name}: max |new - ref| = {err:.3g}, |ref| max = {scale:.3g}"


def _compare(new, ref, what):
    assert np.array_equal(np.sort(new.P.ids), np.sort(ref.P.ids))
    wall = _by_id(ref, ref.P.fl) == 0.0
    fields = {"acc": (new.acc, ref.acc), "drho": (new.drho, ref.drho), "p": (new.P.p, ref.P.p),
              "rho": (new.P.rho, ref.P.rho), "pos": (new.P.pos, ref.P.pos), "vel": (new.P.vel, ref.P.vel)}
    if ref.has_st or ref.has_shift:
        fields.update(nhat=(new.nhat, ref.nhat), nmag=(new.nmag, ref.nmag), shift=(new.shift, ref.shift))
    for name, (a, b) in fields.items():
        _same(f"{what} {name}", a, b, new, ref)
    if wall.any():  # wall extrapolation separately, so a wall error is not hidden by the fluid's scale
        for name, (a, b) in {"p": (new.P.p, ref.P.p), "rho": (new.P.rho, ref.P.rho),
                             "vel": (new.P.vel, ref.P.vel)}.items():
            aw = _by_id(new, a)[..., wall]
            bw = _by_id(ref, b)[..., wall]
            scale = max(np.max(np.abs(bw)), 1e-300)
            err = np.max(np.abs(aw - bw))
            assert err <= RTOL * scale, f"{what} wall {name}: max |new - ref| = {err:.3g}, |ref| max = {scale:.3g}"


@pytest.mark.parametrize("name", list(SCENES))
def test_same_numbers_as_reference(name):
    scene = scene_from_dict(SCENES[name], name=name)
    P = _jittered(scene)
    new = Simulation(scene, P.copy())
    ref = RefSimulation(scene, P.copy())
    new.initialise()
    ref.initialise()
    _compare(new, ref, f"{name} evaluate")
    for k in range(STEPS):
        new.step()
        ref.step()
        assert new.dt == ref.dt
        _compare(new, ref, f"{name} step {k + 1}")


@pytest.mark.parametrize("threads", [1, 2])
def test_threads_do_not_change_numbers(threads):
    """The pair pass works on strips that depend on the particles only, never on the thread count."""
    import numba

    scene = scene_from_dict(TANK_MORRIS, name="threads")
    P = _jittered(scene)
    ref = RefSimulation(scene, P.copy())
    ref.initialise()
    old = numba.get_num_threads()
    numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
    try:
        new = Simulation(scene, P.copy())
        new.initialise()
        new.step()
        ref.step()
    finally:
        numba.set_num_threads(old)
    _compare(new, ref, f"threads={threads}")
