"""Ring packings (sph.ring_packing): circle/sphere obstacles with packing = "rings" have their walls on rings
R -/+ (k + 1/2) dx, an annulus fluid block its fluid on rings between them; the layout (radii, counts, volumes,
spacing), no fluid in a ring obstacle, the wall pass finding every ring wall particle of a rotating circle,
lattice scenes unchanged, and bad input (exit 2, the key named, nothing written)."""
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial import cKDTree

from sph import ring_packing
from sph.integrate import Simulation
from sph.scene import load_scene, scene_from_dict, wall_layer_count
from sph.state import FLUID, build_particles, mass_factor

CASE = Path(__file__).resolve().parents[1] / "cases" / "taylor_couette_2d.toml"


def _min_spacing(pts):
    return cKDTree(pts.T).query(pts.T, k=2)[0][:, 1].min()


def _radii(pts, c):
    return np.sqrt(((pts - np.asarray(c, dtype=float)[:, None]) ** 2).sum(axis=0))


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("R", [2.3, 7.0, 20.0])
def test_wall_rings_and_annulus_layout(dim, R):
    """Wall rings at R - (k + 1/2) dx (inside) and 2R + (k + 1/2) dx (outside), the annulus R <= r <= 2R on rings
    at R + (k + 1/2) dr between them; each ring round(2 pi r/dx) points (a shell round(4 pi r^2/dx^2)); the
    volumes sum to the annulus' (shell's) exactly, from dx/2 inside the innermost ring; no two points closer
    than 0.8 dx."""
    dx, layers, c = 1.0, 3, [0.3, -0.2, 0.1][:dim]
    inner = ring_packing.wall_rings(c, R, True, layers, dx)
    fluid = ring_packing.annulus(c, R, 2 * R, dx)
    outer = ring_packing.wall_rings(c, 2 * R, False, layers, dx)
    m = round(R / dx)
    expect = [R - (np.arange(layers) + 0.5) * dx, R + (np.arange(m) + 0.5) * R / m,
              2 * R + (np.arange(layers) + 0.5) * dx]
    expect[0] = expect[0][expect[0] > 0]
    for (p, v), radii in zip((inner, fluid, outer), expect):
        r = _radii(p, c)
        got, counts = np.unique(np.round(r, 9), return_counts=True)
        assert np.allclose(got, np.sort(radii), rtol=0, atol=1e-9)
        per = np.round(2 * np.pi * got / dx) if dim == 2 else np.round(4 * np.pi * got**2 / dx**2)
        assert np.array_equal(counts, np.maximum(per, 1))
    vol = sum(v.sum() for _, v in (inner, fluid, outer))
    lo, hi = max(expect[0].min() - 0.5 * dx, 0.0), 2 * R + layers * dx  # no ring at r <= 0: the centre stays empty
    exact = np.pi * (hi**2 - lo**2) if dim == 2 else 4 / 3 * np.pi * (hi**3 - lo**3)
    assert abs(vol / exact - 1) < 1e-12
    assert abs(fluid[1].sum() / (np.pi * 3 * R**2 if dim == 2 else 4 / 3 * np.pi * 7 * R**3) - 1) < 1e-12
    assert _min_spacing(np.concatenate([inner[0], fluid[0], outer[0]], axis=1)) > 0.8 * dx


@pytest.mark.parametrize("resolution", [10.0, 20.0])
def test_taylor_couette_case_on_rings(resolution):
    """The case's particles: fluid rings R1 + (k + 1/2) dx, k < gap/dx; wall rings R1 - (k + 1/2) dx and
    R2 + (k + 1/2) dx, k < the wall layers; volumes (mass s / rho0) summing to the whole annulus; no lattice
    point left; no two particles closer than 0.9 dx."""
    scene = load_scene(CASE, {"numerics.resolution": resolution})
    dx, R1, R2 = scene.dx, 1e-3, 2e-3
    P = build_particles(scene)
    layers = wall_layer_count(scene["geometry"]["wall_layers"], scene.H, dx)
    r = _radii(P.pos, [0.0, 0.0])
    k = np.arange(round((R2 - R1) / dx))
    assert np.allclose(np.unique(np.round(r[P.tag == FLUID] / dx, 6)), (R1 / dx + k + 0.5), rtol=0, atol=1e-6)
    walls = np.concatenate([R1 / dx - np.arange(layers) - 0.5, R2 / dx + np.arange(layers) + 0.5])
    assert np.allclose(np.unique(np.round(r[P.tag != FLUID] / dx, 6)), np.sort(walls), rtol=0, atol=1e-6)
    vol = P.mass * mass_factor(scene) / scene["fluid"]["rho0"]
    exact = np.pi * ((R2 + layers * dx) ** 2 - (R1 - layers * dx) ** 2)
    assert abs(vol.sum() / exact - 1) < 1e-12
    assert _min_spacing(P.pos) > 0.9 * dx


def _disc_scene(inside, packing, omega=2.0, fluid=None):
    """A box of fluid around a disc of radius 0.2 (inside = false: inside a circle of radius 0.3), rotating at
    omega about (0.5, 0.5); the box's walls on its four faces."""
    ob = {"kind": "ellipse", "center": [0.5, 0.5], "semi_axes": [0.2, 0.2] if inside else [0.3, 0.3],
          "angular_velocity": omega, "inside": inside}
    if packing is not None:
        ob["packing"] = packing
    return scene_from_dict({
        "case": {"name": "disc", "dim": 2, "length_scale": 1.0},
        "geometry": {"domain_min": [0.0, 0.0], "domain_max": [1.0, 1.0], "walls": ["x-", "x+", "y-", "y+"],
                     "fluid": fluid or [{"kind": "box", "min": [0.0, 0.0], "max": [1.0, 1.0]}], "obstacles": [ob]},
        "fluid": {"nu": 0.01},
        "physics": {"viscosity": "morris_1997", "density": "summation", "eos": "ideal_gas"},
        "numerics": {"resolution": 20.0, "t_end": 0.01, "integrator": "kdk"}})


@pytest.mark.parametrize("inside", [True, False], ids=["disc", "outer_circle"])
def test_lattice_packing_is_the_default(inside):
    """packing = "lattice" on an obstacle builds the very particles of a scene without the key."""
    a, b = build_particles(_disc_scene(inside, None)), build_particles(_disc_scene(inside, "lattice"))
    for k, v in a.arrays().items():
        assert np.array_equal(v, getattr(b, k)), k


@pytest.mark.parametrize("inside", [True, False], ids=["disc", "outer_circle"])
def test_no_fluid_in_a_ring_obstacle(inside):
    """A box of lattice fluid and a ring obstacle: no fluid point on the obstacle's side of the circle (nor a
    lattice point in the domain there); a ring-packed fluid ellipse loses its points there too."""
    R = 0.2 if inside else 0.3
    for fluid in (None, [{"kind": "ellipse", "center": [0.5, 0.5], "semi_axes": [0.45, 0.45], "packing": "rings"}]):
        scene = _disc_scene(inside, "rings", fluid=fluid)
        P = build_particles(scene)
        r = _radii(P.pos, [0.5, 0.5])
        in_domain = np.all((P.pos >= 0.0) & (P.pos <= 1.0), axis=0)
        wall_side = (r <= R) if inside else (r > R)
        assert not (wall_side & (P.tag == FLUID)).any()
        assert np.allclose(np.abs(r[in_domain & wall_side] - R) % scene.dx, 0.5 * scene.dx, rtol=0, atol=1e-9)
        assert (in_domain & ~wall_side & (P.tag == FLUID)).sum() > 100


@pytest.mark.parametrize("inside", [True, False], ids=["disc", "outer_circle"])
def test_rotating_ring_walls_ghost_velocity(inside):
    """Fluid at rest beside a rotating ring-packed circle: every ring wall particle within reach of fluid
    (its rings at R -/+ (k + 1/2) dx, the wall pass's membership test r <= R or r > R) takes 2 Omega x r_s,
    r_s = R r/|r| the surface point nearest it; the face walls and the fluid stay at rest."""
    omega = 2.0
    sim = Simulation(_disc_scene(inside, "rings", omega))
    sim.initialise()
    P, s = sim.P, sim.scene
    R = 0.2 if inside else 0.3
    d = P.pos - 0.5
    r = _radii(P.pos, [0.5, 0.5])
    wall = P.tag != FLUID
    in_domain = np.all((P.pos >= 0.0) & (P.pos <= 1.0), axis=0)
    ring = wall & in_domain
    assert np.all((r[ring] <= R) if inside else (r[ring] > R))
    near = ring & (np.abs(r - R) < s.H - 0.5 * s.dx)
    two = R + np.array([0.5, 1.5]) * (s.dx if not inside else -s.dx)  # the two rings nearest the circle
    assert near.sum() == np.round(2 * np.pi * two / s.dx).sum()
    ghost = 2 * omega * R / r * np.stack([-d[1], d[0]])
    assert np.allclose(P.vel[:, near], ghost[:, near], rtol=0, atol=1e-12)
    assert np.all(P.vel[:, wall & ~in_domain] == 0.0) and np.all(P.vel[:, P.tag == FLUID] == 0.0)


BASE = """
[case]
name = "rings"
dim = 2
length_scale = 1.0
[geometry]
domain_min = [0.0, 0.0]
domain_max = [1.0, 1.0]
walls = ["x-", "x+", "y-", "y+"]
[[geometry.fluid]]
kind = "annulus"
center = [0.5, 0.5]
radii = [0.2, 0.35]
packing = "rings"
[[geometry.obstacles]]
kind = "ellipse"
center = [0.5, 0.5]
semi_axes = [0.2, 0.2]
packing = "rings"
[numerics]
resolution = 20.0
t_end = 0.01
"""


def _edit(old, new):
    assert old in BASE, old
    return BASE.replace(old, new, 1)


BAD = [
    ("obstacle_packing_unknown", _edit('semi_axes = [0.2, 0.2]\npacking = "rings"', 'semi_axes = [0.2, 0.2]\npacking = "hex"'),
     ["obstacles[0].packing", "expected one of ['lattice', 'rings']"]),
    ("rings_on_an_ellipse", _edit('semi_axes = [0.2, 0.2]\npacking = "rings"', 'semi_axes = [0.2, 0.1]\npacking = "rings"'),
     ["obstacles[0].packing", "circle or sphere", "[0.2, 0.1]"]),
    ("rings_on_a_box", _edit('kind = "ellipse"\ncenter = [0.5, 0.5]\nsemi_axes = [0.2, 0.2]', 'kind = "box"\nmin = [0.4, 0.4]\nmax = [0.6, 0.6]'),
     ["obstacles[0].packing", "circle or sphere", "'box'"]),
    ("outer_rings_beyond_the_domain", _edit('semi_axes = [0.2, 0.2]\npacking = "rings"', 'semi_axes = [0.45, 0.45]\ninside = false\npacking = "rings"'),
     ["obstacles[0].packing", "3 ring walls", "beyond the domain"]),
    ("annulus_radii_reversed", _edit("radii = [0.2, 0.35]", "radii = [0.35, 0.2]"), ["fluid[0].radii", "R_in < R_out"]),
    ("annulus_radius_negative", _edit("radii = [0.2, 0.35]", "radii = [-0.1, 0.35]"), ["fluid[0].radii", "0 <= R_in"]),
    ("annulus_radii_length", _edit("radii = [0.2, 0.35]", "radii = [0.35]"), ["fluid[0].radii", "[R_in, R_out]"]),
    ("annulus_radii_missing", _edit("radii = [0.2, 0.35]\n", ""), ["fluid[0].radii", "missing"]),
    ("annulus_packing_unknown", _edit('radii = [0.2, 0.35]\npacking = "rings"', 'radii = [0.2, 0.35]\npacking = "hex"'),
     ["fluid[0].packing", "expected one of"]),
    ("annulus_outside_the_domain", _edit("radii = [0.2, 0.35]", "radii = [0.2, 0.55]"), ["fluid[0]", "outside the domain"]),
    ("annulus_unknown_key", _edit("radii = [0.2, 0.35]", "radii = [0.2, 0.35]\nsemi_axes = [0.1, 0.1]"),
     ["fluid[0].semi_axes", "unknown key"]),
]


def test_base_scene_is_good(tmp_path):
    (tmp_path / "scene.toml").write_text(BASE)
    P = build_particles(load_scene(tmp_path / "scene.toml"))
    assert P.n_fluid == len(ring_packing.annulus([0.5, 0.5], 0.2, 0.35, 0.05)[1])


def test_annulus_on_the_lattice(tmp_path):
    """kind = "annulus" with packing = "lattice": the lattice points R_in <= r <= R_out, volume dx^2 each."""
    (tmp_path / "scene.toml").write_text(BASE.replace('radii = [0.2, 0.35]\npacking = "rings"', "radii = [0.2, 0.35]")
                                         .replace('semi_axes = [0.2, 0.2]\npacking = "rings"', "semi_axes = [0.1, 0.1]"))
    scene = load_scene(tmp_path / "scene.toml")
    P = build_particles(scene)
    lat = (np.arange(20) + 0.5) * scene.dx
    x, y = np.meshgrid(lat, lat, indexing="ij")
    r = np.hypot(x - 0.5, y - 0.5)
    fluid = P.pos[:, P.tag == FLUID]
    assert P.n_fluid == ((r >= 0.2) & (r <= 0.35)).sum() > 100
    rf = _radii(fluid, [0.5, 0.5])
    assert rf.min() >= 0.2 and rf.max() <= 0.35
    assert np.allclose(P.mass[P.tag == FLUID] * mass_factor(scene), scene["fluid"]["rho0"] * scene.dx**2, rtol=1e-14)


@pytest.mark.parametrize("name,text,words", BAD, ids=[b[0] for b in BAD])
def test_bad_ring_input(name, text, words, tmp_path, rejected):
    scene = tmp_path / "scene.toml"
    scene.write_text(text)
    out = tmp_path / "out"
    rejected(["run", str(scene), "--out", str(out), "--quiet"], out, words, prefix="sph run: error: ")
