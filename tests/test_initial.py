"""Initial fields by name (sph/initial.py): the Taylor-Green vortex's velocity and pressure (through the
inverse EOS), a fluid block's own velocity, fluid particles from a CSV or VTP file; and their bad input
(a field that does not exist, a file with a missing column, a NaN, a particle outside the domain): one
line naming [initial] and the key, exit 2, nothing written."""
import numpy as np
import pandas as pd
import pytest

from sph.scene import load_scene, scene_from_dict
from sph.state import build_particles

TGV = {"case": {"name": "tgv", "dim": 2, "length_scale": 1.0},
       "geometry": {"domain_min": [0.0, 0.0], "domain_max": [1.0, 1.0], "periodic": [True, True],
                    "fluid": [{"kind": "box", "min": [0.0, 0.0], "max": [1.0, 1.0]}]},
       "physics": {"eos": "ideal_gas", "c0": 10.0},
       "initial": {"field": "taylor_green", "U": 0.5},
       "numerics": {"resolution": 20.0, "t_end": 1.0}}


def test_taylor_green_field():
    scene = scene_from_dict(TGV, name="tgv")
    P = build_particles(scene)
    x, y = P.pos
    k = 2 * np.pi
    assert np.allclose(P.vel[0], 0.5 * np.sin(k * x) * np.cos(k * y), rtol=0, atol=1e-14)
    assert np.allclose(P.vel[1], -0.5 * np.cos(k * x) * np.sin(k * y), rtol=0, atol=1e-14)
    p = 0.25 * 1000.0 * 0.25 * (np.cos(2 * k * x) + np.cos(2 * k * y))
    assert np.allclose(P.rho, 1000.0 + p / 100.0, rtol=1e-14)  # ideal gas: rho = rho0 + p / c0^2
    assert abs(P.vel[0].mean()) < 1e-12 and abs(P.vel[1].mean()) < 1e-12


@pytest.mark.parametrize("kernel, h_over_dx", [("wendland_c2", 1.3), ("quintic_spline", 1.0), ("cubic_spline", 1.6)])
def test_lattice_mass_sums_to_rest_density(kernel, h_over_dx):
    """physics.particle_mass = "lattice": sum_j m_j W_ij over the periodic lattice (a direct pair sum here,
    minimum image) is rho0 at every particle; with "dx" it is rho0 times the kernel's lattice sum, != 1."""
    from sph import kernels

    base = dict(TGV, numerics=dict(TGV["numerics"], kernel=kernel, h_over_dx=h_over_dx))
    sums = {}
    for mass in ("dx", "lattice"):
        d = dict(base, physics=dict(TGV["physics"], particle_mass=mass))
        scene = scene_from_dict(d, name="tgv")
        P = build_particles(scene)
        sep = P.pos[:, :, None] - P.pos[:, None, :]
        sep -= np.round(sep)  # minimum image, unit box
        r = np.sqrt((sep**2).sum(axis=0))
        name = kernels.KERNEL_SETS[kernel][0]
        f = np.vectorize(kernels.shape_functions(name)[0])
        W = kernels.sigma(name, 2) / scene.H**2 * f(np.minimum(r / scene.H, 1.0))
        sums[mass] = W @ P.mass
    assert np.allclose(sums["lattice"], 1000.0, rtol=1e-12, atol=0)
    assert abs(sums["dx"].mean() / 1000.0 - 1.0) > 1e-5  # the deficit (or excess) the choice removes


def test_block_velocity_and_hydrostatic_default():
    d = {"case": {"name": "blk", "dim": 2, "length_scale": 1.0},
         "geometry": {"domain_min": [0.0, 0.0], "domain_max": [1.0, 1.0], "walls": ["y-"],
                      "fluid": [{"kind": "box", "min": [0.0, 0.0], "max": [0.5, 0.5], "velocity": [1.0, -2.0]},
                                {"kind": "box", "min": [0.6, 0.0], "max": [1.0, 0.5]}]},
         "physics": {"gravity": [0.0, -9.81]},
         "numerics": {"resolution": 10.0, "t_end": 1.0}}
    P = build_particles(scene_from_dict(d, name="blk"))
    f = P.fl > 0
    left = f & (P.pos[0] < 0.5)
    assert np.all(P.vel[0, left] == 1.0) and np.all(P.vel[1, left] == -2.0)
    assert np.all(P.vel[:, ~left] == 0.0)
    assert np.all(P.rho[f] > 1000.0)  # hydrostatic: compressed below the surface
    d["initial"] = {"field": "uniform"}
    P = build_particles(scene_from_dict(d, name="blk"))
    assert np.all(P.rho == 1000.0)


@pytest.mark.parametrize("g", [[0.0, -9.81], [9.81, 0.0]])
def test_hydrostatic_below_the_column_top(g):
    """A block stacked on another (a wet bed under a dam's column, either listed first) starts with the
    pressure of the whole column above it, as one block of the same shape would; a drop above a gap keeps
    its own columns, in free fall (rho0: test_a_body_resting_on_nothing_starts_in_free_fall). Boxes are given as
    (across, height) with gravity along -y or, rotated, along +x, on the floor face of the tank."""
    def to_xy(a, z):  # (across, height) -> (x, y): height along -g
        return (a, z) if g[1] else (1.0 - z, a)

    def box(lo, hi):
        (x0, y0), (x1, y1) = to_xy(*lo), to_xy(*hi)
        return {"kind": "box", "min": [min(x0, x1), min(y0, y1)], "max": [max(x0, x1), max(y0, y1)]}

    def rho_at(blocks, a, z):  # rho of the fluid particle nearest (across, height)
        d = {"case": {"name": "stack", "dim": 2, "length_scale": 1.0},
             "geometry": {"domain_min": [0.0, 0.0], "domain_max": [1.0, 1.0], "fluid": blocks,
                          "walls": ["y-"] if g[1] else ["x+"]},
             "physics": {"gravity": g}, "numerics": {"resolution": 10.0, "t_end": 1.0}}
        P = build_particles(scene_from_dict(d, name="stack"))
        f = P.fl > 0
        return P.rho[f][np.argmin(np.linalg.norm(P.pos[:, f] - np.array(to_xy(a, z))[:, None], axis=0))]

    drop = box([0.8, 0.5], [1.0, 0.7])
    one = [box([0.0, 0.0], [0.3, 0.6]), box([0.3, 0.0], [1.0, 0.2]), drop]  # an L: the column and the bed
    for stacked in ([box([0.0, 0.0], [1.0, 0.2]), box([0.0, 0.2], [0.3, 0.6]), drop],
                    [box([0.0, 0.2], [0.3, 0.6]), drop, box([0.0, 0.0], [1.0, 0.2])]):
        for a, z in ((0.15, 0.05), (0.15, 0.25), (0.5, 0.05), (0.9, 0.55)):
            assert rho_at(stacked, a, z) == rho_at(one, a, z)
    assert rho_at(one, 0.15, 0.05) > rho_at(one, 0.5, 0.05) > 1000.0  # depth 0.55 against 0.15 m
    assert rho_at(one, 0.9, 0.05) == rho_at(one, 0.5, 0.05)  # the bed under the drop: the gap parts them
    assert rho_at(one, 0.9, 0.55) == 1000.0  # the drop, on nothing: in free fall


@pytest.mark.parametrize("dim", [2, 3])
def test_a_body_resting_on_nothing_starts_in_free_fall(dim):
    """A block released above a tank's floor, or a drop above a pool, falls freely: p = 0, rho0 (as "uniform"
    starts it), where the hydrostatic start gave it rho0 g depth below its top and it rang, +-4.9 kPa in a
    0.3 m block at c0 = 20 before it landed (session 26). A body that rests on a wall or an obstacle, partly
    (overhanging) too, or on a pool, keeps rho0 g depth; so does any body along a periodic gravity axis."""
    from sph.initial import density_from_pressure

    def box(lo, hi):  # (across, height) -> the box, across extruded over y in 3D, height along -g
        return {"kind": "box", "min": [lo[0]] + [0.0] * (dim - 2) + [lo[1]],
                "max": [hi[0]] + [1.0] * (dim - 2) + [hi[1]]}

    def built(blocks, obstacles=(), periodic=False):
        walls = [] if periodic else ["x-", "x+", "y-" if dim == 2 else "z-"]
        d = {"case": {"name": "fall", "dim": dim, "length_scale": 1.0},
             "geometry": {"domain_min": [0.0] * dim, "domain_max": [1.0] * dim, "walls": walls,
                          "periodic": [False] * (dim - 1) + [periodic], "fluid": blocks,
                          "obstacles": list(obstacles)},
             "physics": {"gravity": [0.0] * (dim - 1) + [-9.81]}, "numerics": {"resolution": 10.0, "t_end": 1.0}}
        scene = scene_from_dict(d, name="fall")
        P = build_particles(scene)
        f = P.fl > 0
        return scene, P.pos[-1, f], P.rho[f]

    def hydrostatic(blocks, top, **kw):  # rho0 g (top - z) in every particle of a level-topped body
        scene, z, rho = built(blocks, **kw)
        return np.array_equal(rho, density_from_pressure(scene, 1000.0 * 9.81 * (top - z))) and np.all(z < top)

    block = box([0.3, 0.5], [0.7, 0.8])
    assert np.all(built([block])[2] == 1000.0)  # in the air above the floor
    assert hydrostatic([box([0.3, 0.0], [0.7, 0.3])], 0.3)  # on the floor
    pool = box([0.0, 0.0], [1.0, 0.2])
    drop = {"kind": "ellipse", "center": [0.5] * (dim - 1) + [0.5], "semi_axes": [0.15] * dim}
    _, z, rho = built([pool, drop])
    assert np.all(rho[z > 0.2] == 1000.0) and np.array_equal(rho[z < 0.2], built([pool])[2])
    shelf = box([0.2, 0.3], [0.6, 0.4])  # an obstacle the block rests on, or overhangs, or hangs above
    assert hydrostatic([box([0.2, 0.4], [0.6, 0.7])], 0.7, obstacles=[shelf])
    assert hydrostatic([box([0.4, 0.4], [0.8, 0.7])], 0.7, obstacles=[shelf])
    assert np.all(built([box([0.2, 0.5], [0.6, 0.7])], obstacles=[shelf])[2] == 1000.0)
    assert hydrostatic([box([0.0, 0.5], [1.0, 0.8])], 0.8, periodic=True)  # no floor: unchanged


@pytest.mark.parametrize("dim", [2, 3])
def test_hydrostatic_under_a_submerged_obstacle(dim):
    """Fluid under a submerged obstacle (a box, a disc or sphere) starts at rho0 g (z_s - z), z_s the free
    surface of its body, as beside it: its column's top was the obstacle's underside, 245 Pa under a box 0.5 m
    deep against 5150 Pa beside it (2D, resolution 20; session 26), and the floor under it rang 2.9-12.1 kPa.
    Two tanks parted by a wall take each its own level; a closed box full of fluid (no free surface) starts at
    rho0 g (z_lid - z), under a plate too (it took the plate's underside there); a column pressed against a lid
    above its body's surface keeps its own column's top."""
    from sph.initial import density_from_pressure

    def box(lo, hi):  # (across, height) -> the box, across on every horizontal axis
        return {"kind": "box", "min": [lo[0]] * (dim - 1) + [lo[1]], "max": [hi[0]] * (dim - 1) + [hi[1]]}

    def built(blocks, obstacles, lid=False):  # (pos, rho, rho0 g (top - z) through the inverse EOS)
        walls = ["x-", "x+"] + (["y-", "y+", "z-"] if dim == 3 else ["y-"]) + (["yz"[dim - 2] + "+"] if lid else [])
        d = {"case": {"name": "sub", "dim": dim, "length_scale": 1.0},
             "geometry": {"domain_min": [0.0] * dim, "domain_max": [1.0] * dim, "walls": walls, "fluid": blocks,
                          "obstacles": obstacles},
             "physics": {"gravity": [0.0] * (dim - 1) + [-9.81]}, "numerics": {"resolution": 10.0, "t_end": 1.0}}
        scene = scene_from_dict(d, name="sub")
        P = build_particles(scene)
        f = P.fl > 0
        return P.pos[:, f], P.rho[f], lambda top: density_from_pressure(scene, 1000.0 * 9.81 * (top - P.pos[-1, f]))

    tank, plate = box([0.0, 0.0], [1.0, 0.8]), box([0.3, 0.3], [0.7, 0.4])
    sphere = {"kind": "ellipse", "center": [0.5] * (dim - 1) + [0.4], "semi_axes": [0.2] * dim}
    for obstacle in (plate, sphere):
        pos, rho, hydrostatic = built([tank], [obstacle])
        assert np.any((pos[-1] < 0.2) & np.all(np.abs(pos[:-1] - 0.5) < 0.1, axis=0))  # fluid under it
        assert np.array_equal(rho, hydrostatic(0.8))
    wall = {"kind": "box", "min": [0.4] + [0.0] * (dim - 1), "max": [0.6] + [1.0] * (dim - 1)}
    left, right = dict(plate, max=[0.35] + plate["max"][1:]), dict(plate, min=[0.65] + plate["min"][1:])
    left["min"], right["max"] = [0.1] + plate["min"][1:], [0.9] + plate["max"][1:]
    pos, rho, hydrostatic = built([box([0.0, 0.0], [1.0, 0.5]), dict(box([0.0, 0.5], [1.0, 0.8]),
                                   max=[0.4] + [1.0] * (dim - 2) + [0.8])], [wall, left, right])
    assert np.array_equal(rho, hydrostatic(np.where(pos[0] < 0.5, 0.8, 0.5)))
    pos, rho, hydrostatic = built([box([0.0, 0.0], [1.0, 1.0])], [plate], lid=True)  # full: no free surface
    under = (pos[-1] < 0.3) & np.all((pos[:-1] > 0.3) & (pos[:-1] < 0.7), axis=0)
    # p = 0 at the lid, under the plate as beside it (it started from the plate's underside: 1.7 kPa, not 8.6)
    assert under.any() and np.array_equal(rho, hydrostatic(1.0))
    column = box([0.0, 0.0], [0.3, 1.0])
    pos, rho, hydrostatic = built([column, box([0.3, 0.0], [1.0, 0.2])], [], lid=True)  # a dam column at a lid
    inside = np.all(pos[:-1] < 0.3, axis=0)
    assert np.allclose(rho[inside], hydrostatic(1.0)[inside], rtol=1e-12, atol=0)


def test_hydrostatic_below_a_sloped_top():
    """A block whose top is not level (a polygon's tilted surface: a sloshing tank started from rest) starts at
    rho0 g depth below its own column's top, the column's highest particle + dx/2, not below the block's
    highest point: the surface particles at the low end started at rho0 g 0.05 m = 490 Pa (a new user's,
    session 26), where a level box's surface particles start at rho0 g dx/2."""
    from sph.initial import density_from_pressure

    d = {"case": {"name": "slope", "dim": 2, "length_scale": 1.0},
         "geometry": {"domain_min": [0.0, 0.0], "domain_max": [1.0, 0.8], "walls": ["x-", "x+", "y-"],
                      "fluid": [{"kind": "polygon", "vertices": [[0.0, 0.0], [1.0, 0.0], [1.0, 0.475],
                                                                 [0.0, 0.525]]}]},
         "physics": {"gravity": [0.0, -9.81], "c0": 25.0}, "numerics": {"resolution": 40.0, "t_end": 1.0}}
    scene = scene_from_dict(d, name="slope")
    P = build_particles(scene)
    f = P.fl > 0
    x, y, rho = P.pos[0, f], P.pos[1, f], P.rho[f]
    dx = scene.dx
    col = np.rint(x / dx - 0.5).astype(int)
    top = np.array([y[col == c].max() for c in range(40)])[col] + 0.5 * dx  # each column's own top
    assert np.ptp(top) > 0.04  # the surface does slope, by 0.05 m
    assert np.allclose(rho, density_from_pressure(scene, 1000.0 * 9.81 * (top - y)), rtol=1e-12, atol=0)


@pytest.mark.parametrize("kind", ["csv", "vtp"])
def test_particle_file(kind, tmp_path):
    pos = np.array([[0.15, 0.25, 0.35], [0.15, 0.15, 0.25]])
    vel = np.array([[1.0, 0.0, -1.0], [0.5, 0.0, 0.0]])
    rho = np.array([1000.0, 1001.0, 999.0])
    path = tmp_path / f"fluid.{kind}"
    if kind == "csv":
        pd.DataFrame({"x": pos[0], "y": pos[1], "u": vel[0], "v": vel[1], "rho": rho}).to_csv(path, index=False)
    else:
        import pyvista as pv

        mesh = pv.PolyData(np.vstack([pos, np.zeros(3)]).T)
        mesh.point_data["velocity"] = np.vstack([vel, np.zeros(3)]).T
        mesh.point_data["rho"] = rho
        mesh.save(path)
    d = {"case": {"name": "file", "dim": 2, "length_scale": 1.0}, "initial": {"file": str(path)},
         "geometry": {"domain_min": [0.0, 0.0], "domain_max": [1.0, 1.0], "walls": ["y-"]},
         "numerics": {"resolution": 10.0, "t_end": 1.0}}
    P = build_particles(scene_from_dict(d, name="file"))
    f = P.fl > 0
    assert P.n_fluid == 3 and P.n > 3
    assert np.allclose(P.pos[:, f], pos) and np.allclose(P.vel[:, f], vel) and np.allclose(P.rho[f], rho)
    # beside a block elsewhere in the domain (its 4 lattice points): both kept
    d["geometry"]["fluid"] = [{"kind": "box", "min": [0.6, 0.6], "max": [0.8, 0.8]}]
    assert build_particles(scene_from_dict(d, name="file")).n_fluid == 3 + 4


SCENE = """
[case]
name = "init"
dim = 2
length_scale = 1.0
[geometry]
domain_min = [0.0, 0.0]
domain_max = [1.0, 1.0]
walls = ["y-"]
[numerics]
resolution = 10.0
t_end = 0.01
[initial]
"""
BAD = [
    ("unknown_field", 'field = "vortex"\n[[geometry.fluid]]\nkind = "box"\nmin = [0.0, 0.0]\nmax = [0.5, 0.5]\n', None,
     ["[initial] field", "expected one of"]),
    ("missing_column", 'file = "p.csv"\n', "x,y,u\n0.1,0.1,0.0\n", ["[initial] file", "missing columns ['v']"]),
    ("nan", 'file = "p.csv"\n', "x,y,u,v\n0.1,0.1,0.0,0.0\n0.2,nan,0.0,0.0\n", ["[initial] file", "not finite", "row 1"]),
    ("outside", 'file = "p.csv"\n', "x,y,u,v\n0.1,0.1,0.0,0.0\n1.5,0.1,0.0,0.0\n", ["[initial] file", "outside the domain on axis x"]),
    ("no_file", 'file = "missing.csv"\n', None, ["[initial] file", "file not found"]),
    ("wrong_suffix", 'file = "p.txt"\n', "x,y,u,v\n", ["[initial] file", "expected a .csv or .vtp"]),
    # the file's particles on top of a block's (the lattice point (0.05, 0.05) is the block's too)
    ("overlaps_a_block", 'file = "p.csv"\n[[geometry.fluid]]\nkind = "box"\nmin = [0.0, 0.0]\nmax = [0.5, 0.5]\n',
     "x,y,u,v\n0.05,0.05,0.0,0.0\n0.8,0.8,0.0,0.0\n", ["[initial] file", "1 of the 2 particles", "not both"]),
    # a helper's probe: each of these ran (exit 0, or went unstable with a pairing note) or gave a pathless message
    ("not_a_number", 'file = "p.csv"\n', "x,y,u,v,rho\n0.1,0.1,0.0,0.0,abc\n",
     ["[initial] file", "p.csv: column 'rho' is not a number at row 0"]),
    ("semicolons", 'file = "p.csv"\n', "x;y;u;v\n0.1;0.1;0.0;0.0\n", ["separated by commas", "header reads ['x;y;u;v']"]),
    ("two_at_one_point", 'file = "p.csv"\n', "x,y,u,v\n0.1,0.1,0.0,0.0\n0.3,0.3,0.0,0.0\n0.1,0.1,0.0,0.0\n",
     ["[initial] file", "2 particles lie on another one (first at rows 0 and 2)"]),
    ("finer_than_dx", 'file = "p.csv"\n', "x,y,u,v\n" + "".join(f"{0.3 + 0.025 * i},{0.3 + 0.025 * j},0.0,0.0\n"
                                                              for i in range(12) for j in range(12)),
     ["[initial] file", "times as dense as a lattice of dx = 0.1 m", "numerics.resolution"]),
    ("in_an_obstacle", 'file = "p.csv"\n[[geometry.obstacles]]\nkind = "box"\nmin = [0.4, 0.4]\nmax = [0.6, 0.6]\n',
     "x,y,u,v\n0.1,0.1,0.0,0.0\n0.45,0.55,0.0,0.0\n", ["[initial] file", "1 of the 2 particles", "obstacles[0]",
                                                         "row 1"]),
]


def test_particle_file_header_with_spaces(tmp_path):
    """"x, y, u, v" (cases/README's own spelling of the columns) reads as x, y, u, v (was: missing columns)."""
    (tmp_path / "p.csv").write_text("x, y, u, v\n0.15, 0.25, 1.0, 0.0\n0.75, 0.25, 0.0, 0.0\n")
    (tmp_path / "scene.toml").write_text(SCENE + 'file = "p.csv"\n')
    P = build_particles(load_scene(tmp_path / "scene.toml"))
    f = P.fl > 0
    assert P.n_fluid == 2 and np.allclose(np.sort(P.pos[0, f]), [0.15, 0.75]) and P.vel[0, f].max() == 1.0


@pytest.mark.parametrize("name,initial,csv,words", BAD, ids=[b[0] for b in BAD])
def test_bad_initial(name, initial, csv, words, tmp_path, rejected):
    if csv is not None:
        (tmp_path / ("p.txt" if name == "wrong_suffix" else "p.csv")).write_text(csv)
    (tmp_path / "scene.toml").write_text(SCENE + initial)
    out = tmp_path / "out"
    rejected(["run", str(tmp_path / "scene.toml"), "--out", str(out), "--quiet"], out, words)


@pytest.mark.parametrize("dim,packing", [(2, "rings"), (2, "lattice"), (3, "rings")])
def test_polar_drop_shape(dim, packing):
    """r = R (1 + eps cos 3 theta) (3D: R (1 + eps P_3(cos theta))): the fluid's volume is the shape's
    (pi R^2 (1 + eps^2/2); 4/3 pi R^3 (1 + 3 eps^2/7) to second order), and the droplet analysis' multipole
    amplitude reads eps back."""
    from validation.cases import mode_amplitude

    R, eps = 0.01, 0.05
    d = {"case": {"name": "polar", "dim": dim, "length_scale": R},
         "geometry": {"domain_min": [-0.02] * dim, "domain_max": [0.02] * dim,
                      "fluid": [{"kind": "polar", "center": [0.0] * dim, "radius": R, "mode": 3, "amplitude": eps,
                                 "packing": packing}]},
         "numerics": {"resolution": 20.0 if dim == 2 else 12.0, "t_end": 1.0}}
    P = build_particles(scene_from_dict(d, name="polar"))
    f = P.fl > 0
    vol = P.mass[f].sum() / 1000.0
    exact = np.pi * R**2 * (1 + eps**2 / 2) if dim == 2 else 4 / 3 * np.pi * R**3 * (1 + 3 * eps**2 / 7)
    assert abs(vol / exact - 1) < (1e-4 if packing == "rings" else 5e-3)
    x = P.pos[:, f]
    c = (x * P.mass[f]).sum(axis=1, keepdims=True) / P.mass[f].sum()
    assert abs(mode_amplitude(x - c, P.mass[f], 3, R) / eps - 1) < 0.03


def test_taylor_green_analysis_reads_the_amplitude():
    """The taylor_green analysis projects the velocity on the mode: U exactly at t = 0, and the decay fit
    recovers a known rate from an exact exponential."""
    import types

    from validation.cases import TaylorGreen
    from validation.metrics import taylor_green_metrics

    scene = scene_from_dict(TGV, name="tgv")
    P = build_particles(scene)
    tg = TaylorGreen(scene)
    tg.observe(types.SimpleNamespace(P=P, t=0.0))
    assert abs(tg.rows[0]["amplitude"] - 0.5) < 1e-12
    nu, k = 0.01, 2 * np.pi
    t = np.linspace(0.0, 2.0, 21)
    rate = 2 * nu * k * k
    m = taylor_green_metrics(pd.DataFrame({"t": t, "amplitude": 0.5 * np.exp(-rate * t), "umax": np.exp(-rate * t),
                                           "ekin": np.exp(-2 * rate * t)}), nu, k)
    assert max(abs(m[f"m_decay_{q}_rel_err"]) for q in ("amplitude", "umax", "ekin")) < 1e-12


def _vtp(path, n=2, z=None, **arrays):
    """A VTP file of n points at (0.15 + 0.2 k, 0.25(, z_k)) with the given point data."""
    import pyvista as pv

    pts = np.zeros((n, 3))
    pts[:, 0], pts[:, 1] = 0.15 + 0.2 * np.arange(n), 0.25
    if z is not None:
        pts[:, 2] = z
    mesh = pv.PolyData(pts)
    for name, a in arrays.items():
        mesh.point_data[name] = a
    mesh.save(path)


# a helper's probe of a user's own VTP files: each gave numpy's words without the file or the array, or ran
BAD_VTP = [
    ("rho_with_3_components", dict(velocity=np.zeros((2, 3)), rho=np.full((2, 3), 1000.0)),
     ["p.vtp: point data 'rho' has 3 components, need 1"]),
    ("velocity_not_numbers", dict(velocity=np.array(["a", "b"])), ["p.vtp: point data 'velocity' is not numbers"]),
    ("tag_not_numbers", dict(velocity=np.zeros((2, 3)), tag=np.array(["fluid", "wall"])),
     ["p.vtp: point data 'tag' is not numbers"]),
    ("points_off_the_plane", dict(velocity=np.zeros((2, 3)), z=[0.0, 0.3]),
     ["p.vtp: its points' z spans [0, 0.3]", "a 2D scene"]),
]


@pytest.mark.parametrize("name,arrays,words", BAD_VTP, ids=[b[0] for b in BAD_VTP])
def test_bad_initial_vtp(name, arrays, words, tmp_path, rejected):
    _vtp(tmp_path / "p.vtp", **arrays)
    (tmp_path / "scene.toml").write_text(SCENE + 'file = "p.vtp"\n')
    out = tmp_path / "out"
    rejected(["run", str(tmp_path / "scene.toml"), "--out", str(out), "--quiet"], out, ["[initial] file"] + words)


def test_initial_vtp_that_is_no_vtp_is_one_line(tmp_path, capfd):
    """A file named .vtp that VTK's reader cannot parse (a CSV renamed): one line saying so (was VTK's ~25
    logged lines, then 'no point data velocity', as if the file were read), exit 2, nothing written."""
    from sph.cli import main

    (tmp_path / "p.vtp").write_text("x,y,u,v\n0.15,0.25,0.0,0.0\n")
    (tmp_path / "scene.toml").write_text(SCENE + 'file = "p.vtp"\n')
    out = tmp_path / "out"
    assert main(["run", str(tmp_path / "scene.toml"), "--out", str(out), "--quiet"]) == 2
    err = capfd.readouterr().err
    assert len(err.strip().splitlines()) == 1, err
    assert "p.vtp: not a readable VTP file" in err and not out.exists()


def test_initial_vtp_on_a_plane_of_its_own(tmp_path):
    """A 2D scene takes a VTP whose points all lie at one z (a slice saved at z = 0.5): its x, y."""
    _vtp(tmp_path / "p.vtp", velocity=np.ones((2, 3)), z=[0.5, 0.5])
    (tmp_path / "scene.toml").write_text(SCENE + 'file = "p.vtp"\n')
    P = build_particles(load_scene(tmp_path / "scene.toml"))
    assert P.n_fluid == 2 and np.allclose(np.sort(P.pos[0, P.fl > 0]), [0.15, 0.35])


def test_bodies_join_across_a_periodic_axis():
    """A body of fluid is connected across a periodic axis: a block that leans through the wrap on a column
    standing on the floor rests (it started in free fall, p = 0, where rho0 g (0.5 - z) is its state, 1.7 kPa
    deep), and fluid under a plate whose only way to the free surface is through the wrap (an L-shaped
    obstacle in a periodic channel) takes that surface's top (it took the plate's underside: 1.7 kPa against
    4.7); a body in the air across the wrap still falls freely (rho0)."""
    from sph.initial import density_from_pressure

    def built(blocks, obstacles=()):
        d = {"case": {"name": "wrap", "dim": 2, "length_scale": 1.0},
             "geometry": {"domain_min": [0.0, 0.0], "domain_max": [1.0, 1.0], "walls": ["y-"],
                          "periodic": [True, False], "fluid": blocks, "obstacles": list(obstacles)},
             "physics": {"gravity": [0.0, -9.81]}, "numerics": {"resolution": 20.0, "t_end": 1.0}}
        scene = scene_from_dict(d, name="wrap")
        P = build_particles(scene)
        f = P.fl > 0
        return P.pos[:, f], P.rho[f], lambda top: density_from_pressure(scene, 1000.0 * 9.81 * (top - P.pos[1, f]))

    def box(lo, hi):
        return {"kind": "box", "min": lo, "max": hi}

    pos, rho, hydrostatic = built([box([0.0, 0.0], [0.2, 0.5]), box([0.9, 0.3], [1.0, 0.5])])
    assert np.any(pos[0] > 0.9) and np.array_equal(rho, hydrostatic(0.5))
    plate, wall = box([0.5, 0.3], [1.0, 0.35]), box([0.4, 0.0], [0.5, 0.35])
    pos, rho, hydrostatic = built([box([0.0, 0.0], [1.0, 0.6])], [plate, wall])
    assert np.any((pos[0] > 0.5) & (pos[1] < 0.3)) and np.array_equal(rho, hydrostatic(0.6))
    pos, rho, _ = built([box([0.0, 0.5], [0.2, 0.7]), box([0.9, 0.5], [1.0, 0.7])])
    assert np.all(rho == 1000.0)
