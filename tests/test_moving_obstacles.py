"""Moving obstacles (sph.moving_obstacles): a wall block whose surface moves along itself, its particles
staying put. The Couette channel with its top plate an obstacle box moving at u0 is the same run as with the
face y+ moving (cases/couette_2d.toml), and both follow the start-up series within the couette gates' budget;
a rotating disc's ghost velocities are 2 Omega x r; a scene without moving obstacles pays nothing; bad input
exits 2 naming the key."""
from pathlib import Path

import numpy as np
import pytest

from sph import models
from sph.integrate import Simulation, run
from sph.scene import load_scene, scene_from_dict
from sph.state import FLUID, build_particles, wall_thickness
from validation import cases, metrics
from validation.gates import load_gates

CASES = Path(__file__).resolve().parents[1] / "cases"
COUETTE = CASES / "couette_2d.toml"


def _couette_pair():
    """cases/couette_2d.toml (to its steady state: 1877 steps, about a second), and the same channel with its top plate an obstacle box (the lattice
    rows of the face's wall, inside a domain that reaches their top) moving at the face's u0."""
    over = {"output.particles": False}
    face = load_scene(COUETTE, over)
    L = face["geometry"]["domain_max"][1]
    top = L + wall_thickness(face)
    u0 = face["geometry"]["wall_velocity"]["y+"]
    box = load_scene(COUETTE, {**over, "geometry.domain_max": [face["geometry"]["domain_max"][0], top],
                               "geometry.walls": ["y-"], "geometry.wall_velocity": {},
                               "geometry.obstacles": [{"kind": "box", "min": [0.0, L],
                                                       "max": [face["geometry"]["domain_max"][0], top],
                                                       "velocity": u0}]})
    return face, box


def test_couette_plate_as_a_moving_box_equals_the_moving_face():
    face, box = _couette_pair()
    assert models.switches(face)["MOVING_WALLS"] and not models.switches(face)["MOVING_OBSTACLES"]
    assert models.switches(box)["MOVING_OBSTACLES"] and not models.switches(box)["MOVING_WALLS"]
    gates = {g["metric"]: g["threshold"] for g in load_gates(face)}
    u0 = face["geometry"]["wall_velocity"]["y+"][0]
    out = {}
    for name, scene in (("face", face), ("box", box)):
        sim = Simulation(scene)
        observer = cases.Couette(face)  # the face's u0, nu, L: the series the analysis compares with
        run(sim, output_times=metrics.PROBE_TIMES, on_output=observer.observe)
        _, m = observer.finish()
        order = np.argsort(sim.P.ids)
        out[name] = (sim, sim.P.vel[:, order], sim.P.pos[:, order], m)
    (fs, fv, fp, fm), (bs, bv, bp, bm) = out["face"], out["box"]
    assert fs.steps == bs.steps and fs.t == bs.t
    fluid = build_particles(face).tag == FLUID
    assert np.abs(fv[:, fluid] - bv[:, fluid]).max() <= 1e-12 * u0  # measured: 0 (bit for bit)
    assert np.abs(fp[:, fluid] - bp[:, fluid]).max() <= 1e-12 * face.dx
    assert len(gates) == len(metrics.PROBE_TIMES) + 1  # every probe time and the steady line
    for k, threshold in gates.items():  # the couette gates (L2 / u0 <= 0.5 % at 20 across)
        assert fm[k] <= threshold and bm[k] <= threshold, (k, fm[k], bm[k])


def _disc(inside=True, omega=2.0, **extra):
    """A square box of fluid at rest around a disc of radius 0.2 (or, inside = false, inside a circle of
    radius 0.45: the wall fills the box outside it), rotating at omega about the centre (0.5, 0.5)."""
    ob = {"kind": "ellipse", "center": [0.5, 0.5], "semi_axes": [0.2, 0.2] if inside else [0.45, 0.45],
          "angular_velocity": omega, **extra}
    if not inside:
        ob["inside"] = False
    return scene_from_dict({
        "case": {"name": "disc", "dim": 2, "length_scale": 1.0},
        "geometry": {"domain_min": [0.0, 0.0], "domain_max": [1.0, 1.0], "walls": ["x-", "x+", "y-", "y+"],
                     "fluid": [{"kind": "box", "min": [0.0, 0.0], "max": [1.0, 1.0]}], "obstacles": [ob]},
        "fluid": {"nu": 0.01},
        "physics": {"viscosity": "morris_1997", "density": "summation", "eos": "ideal_gas"},
        "numerics": {"resolution": 20.0, "t_end": 0.01, "integrator": "kdk"}})


@pytest.mark.parametrize("inside", [True, False], ids=["disc", "outer_circle"])
def test_rotating_circle_ghost_velocity(inside):
    """Fluid at rest: the circle's wall particles within reach of fluid take 2 Omega x r_s (r_s = R r/|r|:
    the surface point nearest the particle), tangential to the circle; the face walls, and the fluid, stay
    at rest."""
    omega = 2.0
    sim = Simulation(_disc(inside, omega))
    sim.initialise()
    P, s = sim.P, sim.scene
    r = P.pos - 0.5
    R = 0.2 if inside else 0.45
    rr = np.sqrt((r**2).sum(axis=0))
    wall = P.tag != FLUID
    in_domain = np.all((P.pos >= 0.0) & (P.pos <= 1.0), axis=0)
    circle = wall & in_domain & ((rr <= R) if inside else (rr > R))
    assert ((P.tag == FLUID) == (in_domain & ((rr > R) if inside else (rr <= R)))).all()
    near = circle & (np.abs(rr - R) < s.H - 0.5 * s.dx)
    assert near.sum() > 20
    ghost = 2 * omega * R / rr * np.stack([-r[1], r[0]])
    assert np.allclose(P.vel[:, near], ghost[:, near], rtol=0, atol=1e-12)
    assert np.all(P.vel[:, wall & ~in_domain] == 0.0) and np.all(P.vel[:, P.tag == FLUID] == 0.0)


def test_static_obstacles_pay_nothing():
    """A scene whose obstacles do not move (or set zero velocities) has MOVING_OBSTACLES off and no slot
    in prm; a translating box fills one slot: shape, side, min, max, V, Omega."""
    still = _disc(omega=0.0, velocity=[0.0, 0.0])
    assert models.switches(still)["MOVING_OBSTACLES"] is False
    assert not models.value(models.params(still), "obstacle_motion").any()
    _, box = _couette_pair()
    slot = models.value(models.params(box), "obstacle_motion")[:14]
    ob = box["geometry"]["obstacles"][0]
    assert list(slot[:2]) == [1.0, 1.0] and list(slot[2:4]) == ob["min"] and list(slot[5:7]) == ob["max"]
    assert list(slot[8:10]) == ob["velocity"] and not slot[11:].any()


BASE = """
[case]
name = "moving"
dim = DIM
length_scale = 1.0
[geometry]
domain_min = LO
domain_max = HI
periodic = PER
walls = WALLS
[[geometry.fluid]]
kind = "box"
min = LO
max = [0.5, 0.5FLUIDZ]
[numerics]
resolution = 10.0
t_end = 0.01
"""
BAD = [
    ("box_not_spanning", 2, '[[geometry.obstacles]]\nkind = "box"\nmin = [0.6, 0.6]\nmax = [0.9, 0.9]\nvelocity = [1.0, 0.0]\n',
     ["obstacles[0].velocity", "normal to the box's faces x"]),
    ("box_normal_component", 2, '[[geometry.obstacles]]\nkind = "box"\nmin = [0.0, 0.8]\nmax = [1.0, 1.0]\nvelocity = [1.0, 0.5]\n',
     ["obstacles[0].velocity", "normal to the box's faces y"]),
    ("box_rotating", 2, '[[geometry.obstacles]]\nkind = "box"\nmin = [0.0, 0.8]\nmax = [1.0, 1.0]\nangular_velocity = 1.0\n',
     ["obstacles[0].angular_velocity", "cannot rotate"]),
    ("ellipse_rotating", 2, '[[geometry.obstacles]]\nkind = "ellipse"\ncenter = [0.7, 0.7]\nsemi_axes = [0.1, 0.2]\nangular_velocity = 1.0\n',
     ["obstacles[0].angular_velocity", "equal semi_axes"]),
    ("disc_translating", 2, '[[geometry.obstacles]]\nkind = "ellipse"\ncenter = [0.7, 0.7]\nsemi_axes = [0.1, 0.1]\nvelocity = [1.0, 0.0]\n',
     ["obstacles[0].velocity", "cannot translate"]),
    ("polygon_moving", 2, '[[geometry.obstacles]]\nkind = "polygon"\nvertices = [[0.6, 0.6], [0.9, 0.6], [0.8, 0.9]]\nangular_velocity = 1.0\n',
     ["obstacles[0].angular_velocity", "'polygon' obstacle cannot move"]),
    ("angular_velocity_vector_in_2d", 2, '[[geometry.obstacles]]\nkind = "ellipse"\ncenter = [0.7, 0.7]\nsemi_axes = [0.1, 0.1]\nangular_velocity = [0.0, 0.0, 1.0]\n',
     ["obstacles[0].angular_velocity", "a finite number"]),
    ("angular_velocity_number_in_3d", 3, '[[geometry.obstacles]]\nkind = "ellipse"\ncenter = [0.7, 0.7, 0.7]\nsemi_axes = [0.1, 0.1, 0.1]\nangular_velocity = 1.0\n',
     ["obstacles[0].angular_velocity", "3 finite numbers"]),
    ("velocity_length", 2, '[[geometry.obstacles]]\nkind = "box"\nmin = [0.0, 0.8]\nmax = [1.0, 1.0]\nvelocity = [1.0]\n',
     ["obstacles[0].velocity", "expected 2 finite numbers"]),
    ("inside_not_bool", 2, '[[geometry.obstacles]]\nkind = "ellipse"\ncenter = [0.7, 0.7]\nsemi_axes = [0.1, 0.1]\ninside = "no"\n',
     ["obstacles[0].inside", "true or false"]),
    ("ellipse_semi_axes", 2, '[[geometry.obstacles]]\nkind = "ellipse"\ncenter = [0.7, 0.7]\nsemi_axes = [0.1, 0.0]\n',
     ["obstacles[0].semi_axes", "> 0"]),
    ("free_slip", 2, '[physics]\nwall_slip = "free_slip"\n[[geometry.obstacles]]\nkind = "ellipse"\ncenter = [0.7, 0.7]\nsemi_axes = [0.1, 0.1]\nangular_velocity = 1.0\n',
     ["obstacles[0]", "no_slip"]),
    ("too_many", 2, "".join(f'[[geometry.obstacles]]\nkind = "ellipse"\ncenter = [0.{k}, 0.8]\nsemi_axes = [0.05, 0.05]\n'
                            f'angular_velocity = 1.0\n' for k in range(1, 6)),
     ["obstacles[4]", "at most 4"]),
]


@pytest.mark.parametrize("name,dim,blocks,words", BAD, ids=[b[0] for b in BAD])
def test_bad_moving_obstacles(name, dim, blocks, words, tmp_path, rejected):
    text = (BASE.replace("DIM", str(dim)).replace("LO", str([0.0] * dim)).replace("HI", str([1.0] * dim))
            .replace("PER", "[true, false]" if dim == 2 else "[true, false, false]")
            .replace("WALLS", str(["y-", "y+"] + (["z-", "z+"] if dim == 3 else [])).replace("'", '"'))
            .replace("FLUIDZ", ", 0.5" if dim == 3 else "") + blocks)
    (tmp_path / "scene.toml").write_text(text)
    out = tmp_path / "out"
    rejected(["run", str(tmp_path / "scene.toml"), "--out", str(out), "--quiet"], out, words)


def test_rotating_sphere_ghost_velocity_3d():
    """3D: a sphere rotating about a tilted axis in a closed box; fluid at rest, its wall particles within
    reach of fluid take 2 Omega x r_s (r_s = R r/|r|), the faces' walls 0."""
    omega = np.array([1.0, -2.0, 0.5])
    s = scene_from_dict({
        "case": {"name": "sphere", "dim": 3, "length_scale": 1.0},
        "geometry": {"domain_min": [0.0] * 3, "domain_max": [1.0] * 3, "walls": ["x-", "x+", "y-", "y+", "z-", "z+"],
                     "fluid": [{"kind": "box", "min": [0.0] * 3, "max": [1.0] * 3}],
                     "obstacles": [{"kind": "ellipse", "center": [0.5] * 3, "semi_axes": [0.3] * 3,
                                    "angular_velocity": list(omega)}]},
        "fluid": {"nu": 0.01},
        "physics": {"viscosity": "morris_1997", "density": "summation", "eos": "ideal_gas"},
        "numerics": {"resolution": 10.0, "t_end": 0.01, "integrator": "kdk"}})
    sim = Simulation(s)
    sim.initialise()
    P = sim.P
    r = P.pos - 0.5
    rr = np.sqrt((r**2).sum(axis=0))
    sphere = (P.tag != FLUID) & np.all((P.pos >= 0.0) & (P.pos <= 1.0), axis=0)
    near = sphere & (rr > 0.3 - s.H + 0.5 * s.dx)
    assert near.sum() > 50 and np.all(rr[sphere] <= 0.3)
    assert np.all(P.vel[:, (P.tag != FLUID) & ~sphere] == 0.0)  # the faces' walls at rest
    ghost = 2 * np.cross(omega, (0.3 * r / rr).T).T
    assert np.allclose(P.vel[:, near], ghost[:, near], rtol=0, atol=1e-12)
