"""Shapes from geometry (sph/shapes.py): a 2D polygon of fluid and a box obstacle of wall particles inside
the domain, a 3D closed surface mesh of fluid; and their bad input (a self-intersecting polygon, a polygon
in 3D, a mesh that is not closed or missing, an obstacle without its max): exit 2 naming the key."""
import numpy as np
import pytest

from sph.scene import scene_from_dict
from sph.state import build_particles

TANK = {"case": {"name": "shapes", "dim": 2, "length_scale": 1.0},
        "geometry": {"domain_min": [0.0, 0.0], "domain_max": [1.0, 0.5], "walls": ["x-", "x+", "y-"],
                     "fluid": [{"kind": "polygon", "vertices": [[0.0, 0.0], [0.4, 0.0], [0.4, 0.3], [0.0, 0.4]]}],
                     "obstacles": [{"kind": "box", "min": [0.6, 0.0], "max": [0.7, 0.1]}]},
        "numerics": {"resolution": 50.0, "t_end": 1.0}}


def test_polygon_fluid_and_box_obstacle():
    P = build_particles(scene_from_dict(TANK, name="shapes"))
    f = P.fl > 0
    x, y = P.pos
    assert f.sum() == round(0.4 * 0.35 / 0.02**2)  # the trapezoid's area in lattice cells
    assert np.all(y[f] <= 0.4 - 0.25 * x[f] + 1e-12)
    inside = (x > 0.6) & (x < 0.7) & (y > 0.0) & (y < 0.1)
    assert inside.sum() == 25 and not f[inside].any()  # 5 x 5 lattice points, all wall


def test_mesh_fluid(tmp_path):
    import pyvista as pv

    pv.Sphere(radius=0.2, center=(0.5, 0.5, 0.5), theta_resolution=60, phi_resolution=60).save(tmp_path / "ball.stl")
    d = {"case": {"name": "ball", "dim": 3, "length_scale": 1.0},
         "geometry": {"domain_min": [0.0] * 3, "domain_max": [1.0] * 3, "fluid": [{"kind": "mesh", "file": str(tmp_path / "ball.stl")}]},
         "numerics": {"resolution": 25.0, "t_end": 1.0}}
    P = build_particles(scene_from_dict(d, name="ball"))
    r = np.sqrt(((P.pos - 0.5) ** 2).sum(axis=0))
    f = P.fl > 0
    # the lattice points of the ball, up to the facets' distance from the sphere (R (1 - cos(pi/60)) < 3e-4 m)
    assert np.all(r[f] <= 0.2 + 1e-9)
    g = (np.arange(25) + 0.5) * 0.04
    lattice = np.sqrt(((np.stack(np.meshgrid(g, g, g)) - 0.5) ** 2).sum(axis=0))
    assert P.n_fluid >= (lattice < 0.2 - 3e-4).sum() and P.n_fluid <= (lattice <= 0.2).sum()

    # the same surface with its faces the other way round (normals inwards, as some CAD exports): the same ball
    # (it filled the box outside the sphere)
    pv.read(tmp_path / "ball.stl").flip_faces().save(tmp_path / "flipped.stl")
    d["geometry"]["fluid"][0]["file"] = str(tmp_path / "flipped.stl")
    Q = build_particles(scene_from_dict(d, name="ball"))
    assert np.array_equal(Q.pos[:, Q.fl > 0], P.pos[:, f])


BASE = """
[case]
name = "shapes"
dim = DIM
length_scale = 1.0
[geometry]
domain_min = LO
domain_max = HI
[numerics]
resolution = 10.0
t_end = 0.01
"""
BOX2 = '[[geometry.fluid]]\nkind = "box"\nmin = [0.0, 0.0]\nmax = [0.5, 0.5]\n'
BAD = [
    ("self_intersecting", 2, '[[geometry.fluid]]\nkind = "polygon"\nvertices = [[0, 0], [0.4, 0.3], [0.4, 0], [0, 0.3]]\n',
     ["fluid[0].vertices", "intersects itself"]),
    ("polygon_in_3d", 3, '[[geometry.fluid]]\nkind = "polygon"\nvertices = [[0, 0], [0.4, 0], [0.4, 0.3]]\n',
     ["fluid[0].kind", "for 2D scenes"]),
    ("open_mesh", 3, '[[geometry.fluid]]\nkind = "mesh"\nfile = "open.stl"\n', ["fluid[0].file", "not a closed surface"]),
    ("missing_mesh", 3, '[[geometry.fluid]]\nkind = "mesh"\nfile = "nope.stl"\n', ["fluid[0].file", "file not found"]),
    ("obstacle_without_max", 2, BOX2 + '[[geometry.obstacles]]\nkind = "box"\nmin = [0.6, 0.0]\n',
     ["obstacles[0].max", "expected 2 finite numbers"]),
    ("obstacle_polygon_self_intersecting", 2,
     BOX2 + '[[geometry.obstacles]]\nkind = "polygon"\nvertices = [[0.6, 0], [0.9, 0.3], [0.9, 0], [0.6, 0.3]]\n',
     ["obstacles[0].vertices", "intersects itself"]),
]


@pytest.mark.parametrize("name,dim,blocks,words", BAD, ids=[b[0] for b in BAD])
def test_bad_shapes(name, dim, blocks, words, tmp_path, rejected):
    import pyvista as pv

    pv.Sphere().clip("z").save(tmp_path / "open.stl")
    text = BASE.replace("DIM", str(dim)).replace("LO", str([0.0] * dim)).replace("HI", str([1.0] * dim)) + blocks
    (tmp_path / "scene.toml").write_text(text)
    out = tmp_path / "out"
    rejected(["run", str(tmp_path / "scene.toml"), "--out", str(out), "--quiet"], out, words)


def test_a_mesh_of_overlapping_or_nested_shells(tmp_path):
    """Two overlapping spheres in one STL (CAD's overlapping bodies) are their union: VTK's inside test alone lost
    26 % of it (a new user's obstacle with fluid placed inside it, session 24); a shell wholly inside another is a
    cavity."""
    import pyvista as pv

    from sph.shapes import inside_mesh, read_mesh

    def sphere(r, c=(0.0, 0.0, 0.0)):
        return pv.Sphere(radius=r, center=c, theta_resolution=40, phi_resolution=40)

    g = np.mgrid[-0.06:0.11:0.01, -0.06:0.061:0.01, -0.06:0.061:0.01].reshape(3, -1)
    r0, r1 = np.linalg.norm(g, axis=0), np.linalg.norm(g - np.array([[0.05], [0.0], [0.0]]), axis=0)
    far = (np.abs(r0 - 0.05) > 0.003) & (np.abs(r1 - 0.05) > 0.003)  # off the faceted surfaces
    (sphere(0.05) + sphere(0.05, (0.05, 0.0, 0.0))).triangulate().save(tmp_path / "two.stl")
    got = inside_mesh(g, read_mesh(str(tmp_path / "two.stl")))
    assert np.array_equal(got[far], ((r0 < 0.05) | (r1 < 0.05))[far])
    (sphere(0.05) + sphere(0.03)).triangulate().save(tmp_path / "hollow.stl")
    got = inside_mesh(g, read_mesh(str(tmp_path / "hollow.stl")))
    far = (np.abs(r0 - 0.05) > 0.003) & (np.abs(r0 - 0.03) > 0.003)
    assert np.array_equal(got[far], ((r0 < 0.05) & (r0 > 0.03))[far])


def test_a_broken_stl_is_one_line(tmp_path, capfd):
    """An unreadable STL gave ~25 lines of VTK's errors, then "has no surface cells" (a new user's, session 24)."""
    from sph.shapes import read_mesh

    (tmp_path / "bad.stl").write_text("solid x\nfoo bar\n")
    with pytest.raises(ValueError, match=r"bad\.stl: not a readable surface mesh \(VTK's \.stl reader failed"):
        read_mesh(str(tmp_path / "bad.stl"))
    assert "ERROR" not in capfd.readouterr().err


@pytest.mark.parametrize("where", ["fluid", "obstacles"])
def test_an_unreadable_mesh_in_a_scene_is_one_line_on_fd_2(where, tmp_path, capfd):
    """A text file named .vtp as a mesh block or obstacle: sph run's one line, VTK's reason in it, and nothing
    else on stderr (VTK's logger wrote ~12 lines to fd 2 itself, past Python's sys.stderr)."""
    from sph.cli import main

    (tmp_path / "bad.vtp").write_text("solid x\nfoo bar\n")
    blocks = f'[[geometry.{where}]]\nkind = "mesh"\nfile = "bad.vtp"\n'
    if where == "obstacles":
        blocks = '[[geometry.fluid]]\nkind = "box"\nmin = [0.0, 0.0, 0.0]\nmax = [0.5, 0.5, 0.5]\n' + blocks
    (tmp_path / "scene.toml").write_text(BASE.replace("DIM", "3").replace("LO", str([0.0] * 3))
                                         .replace("HI", str([1.0] * 3)) + blocks)
    out = tmp_path / "out"
    assert main(["run", str(tmp_path / "scene.toml"), "--out", str(out), "--quiet"]) == 2
    err = capfd.readouterr().err
    assert len(err.strip().splitlines()) == 1, err
    assert f"{where}[0].file" in err and "bad.vtp: not a readable surface mesh (VTK's .vtp reader failed on it: " \
        "Error parsing XML" in err, err
    assert not out.exists()
