"""Particles -> field -> mesh: resting block volume, 2D lines, PolyData output, CLI."""
import os

import numpy as np
import pytest
import pyvista as pv

from sph.surface import check_mesh, check_polyline, surface_from_particles
from sph.surface.cli import main_surface


def block(n=(20, 16, 12), dx=0.01):
    axes = [(np.arange(k) + 0.5) * dx for k in n]
    return np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, len(n))


def _mesh_arrays(mesh):
    return np.asarray(mesh.points), mesh.regular_faces


def test_resting_block_volume_colour():
    # colour field, poly6 support 2 dx, spacing 0.5 dx, iso 0.5 (the defaults)
    dx = 0.01
    pts = block(dx=dx)
    mesh = surface_from_particles(pts, dx)
    c = check_mesh(*_mesh_arrays(mesh))
    assert c["closed"] and c["manifold"] and c["euler"] == 2
    assert c["volume"] == pytest.approx(len(pts) * dx ** 3, rel=0.03)
    assert "Normals" in mesh.point_data


def test_resting_block_count_method_closed():
    dx = 0.01
    mesh = surface_from_particles(block(dx=dx), dx, method="count")   # spacing 2 dx, iso 0.5
    c = check_mesh(*_mesh_arrays(mesh))
    assert c["closed"] and c["euler"] == 2
    assert c["volume"] == pytest.approx(20 * 16 * 12 * dx ** 3, rel=0.10)


def test_radius_and_soup_options():
    dx = 0.02
    pts = block((8, 8, 8), dx)
    a = surface_from_particles(pts, dx / 2, is_radius=True)
    b = surface_from_particles(pts, dx, weld=False)
    assert a.n_cells == b.n_cells and b.n_points == 3 * b.n_cells


def test_2d_free_surface_line():
    dx = 0.01
    pts = block((30, 20), dx)
    line = surface_from_particles(pts, dx)
    assert line.n_lines > 0 and line.n_cells == line.n_lines
    c = check_polyline(np.asarray(line.points)[:, :2], line.lines.reshape(-1, 3)[:, 1:])
    assert c["closed"]
    assert c["area"] == pytest.approx(30 * 20 * dx * dx, rel=0.03)
    pts3 = np.c_[pts, np.full(len(pts), 0.25)]      # 2D case stored with a constant z
    line3 = surface_from_particles(pts3, dx)
    assert np.allclose(np.asarray(line3.points)[:, 2], 0.25) and line3.n_lines == line.n_lines


def test_vtp_written_and_read(tmp_path):
    mesh = surface_from_particles(block((6, 6, 6), 0.1), 0.1)
    p = tmp_path / "s.vtp"
    mesh.save(str(p))
    back = pv.read(str(p))
    assert back.n_cells == mesh.n_cells and back.n_points == mesh.n_points


# ---- CLI ----------------------------------------------------------------------------------------
@pytest.fixture()
def particles_vtp(tmp_path):
    p = tmp_path / "particles.vtp"
    pv.PolyData(block((10, 8, 6), 0.01)).save(str(p))
    return p


@pytest.mark.parametrize("ext", [".vtp", ".vtu", ".vtk"])
def test_cli_good_input(tmp_path, ext, capsys):
    pts = block((10, 8, 6), 0.01)
    src = tmp_path / ("p" + ext)
    data = pv.PolyData(pts)
    (data.cast_to_unstructured_grid() if ext == ".vtu" else data).save(str(src))
    out = tmp_path / "surface.vtp"
    args = [str(src), "--out", str(out)] + (["--dx", "0.01"] if ext != ".vtk" else [])
    assert main_surface(args) == 0
    mesh = pv.read(str(out))
    assert mesh.n_cells > 0
    c = check_mesh(np.asarray(mesh.points), mesh.regular_faces)
    # a 10x8x6 block is mostly edges and corners (rounded by the kernel): 10 % band here
    assert c["closed"] and c["volume"] == pytest.approx(480 * 1e-6, rel=0.10)
    assert [f for f in os.listdir(tmp_path) if f.startswith(".surface-")] == []


def test_cli_count_method_and_radius(tmp_path, particles_vtp):
    out = tmp_path / "s.vtp"
    assert main_surface([str(particles_vtp), "--out", str(out), "--radius", "0.005", "--method", "count",
                         "--spacing", "0.02", "--iso", "0.4"]) == 0
    assert pv.read(str(out)).n_cells > 0


def _bad(tmp_path, args, capsys, expect):
    rc = main_surface(args)
    err = capsys.readouterr().err
    assert rc == 2
    assert expect in err, err
    assert not any(n.endswith(".vtp") and n.startswith(("out", ".surface-")) for n in os.listdir(tmp_path))


def test_cli_missing_file(tmp_path, capsys):
    _bad(tmp_path, [str(tmp_path / "nope.vtp"), "--out", str(tmp_path / "out.vtp")], capsys, "not found")


def test_cli_no_points(tmp_path, capsys):
    p = tmp_path / "empty.vtp"
    pv.PolyData().save(str(p))
    _bad(tmp_path, [str(p), "--out", str(tmp_path / "out.vtp")], capsys, "no points")


def test_cli_negative_spacing(tmp_path, particles_vtp, capsys):
    _bad(tmp_path, [str(particles_vtp), "--out", str(tmp_path / "out.vtp"), "--spacing", "-0.1"], capsys,
         "--spacing must be a positive")


def test_cli_missing_output_dir(tmp_path, particles_vtp, capsys):
    _bad(tmp_path, [str(particles_vtp), "--out", str(tmp_path / "nodir" / "out.vtp")], capsys,
         "output directory does not exist")
    assert not (tmp_path / "nodir").exists()


def test_cli_unreadable_file(tmp_path, capfd):
    """One line with VTK's reason, and nothing else on fd 2 (VTK's logger wrote ~12 lines there itself)."""
    p = tmp_path / "garbage.vtp"
    p.write_text("this is not VTK")
    rc = main_surface([str(p), "--out", str(tmp_path / "out.vtp")])
    err = capfd.readouterr().err
    assert rc == 2 and len(err.strip().splitlines()) == 1, err
    assert "cannot read particle file" in err and "reader failed on it: Error parsing XML" in err, err
    assert not any(n.endswith(".vtp") and n.startswith(("out", ".surface-")) for n in os.listdir(tmp_path))


def test_cli_too_large_grid(tmp_path, capsys):
    p = tmp_path / "far.vtp"
    pv.PolyData(np.array([[0.0, 0, 0], [100.0, 100, 100]])).save(str(p))
    _bad(tmp_path, [str(p), "--out", str(tmp_path / "out.vtp"), "--dx", "1e-4"], capsys, "bytes")


def test_cli_bad_option(tmp_path, particles_vtp, capsys):
    _bad(tmp_path, [str(particles_vtp), "--out", str(tmp_path / "out.vtp"), "--method", "magic"], capsys,
         "invalid choice")


def test_cli_meshes_the_fluid_of_a_run_particle_file(tmp_path, capsys):
    """`sph run`'s particle files hold the walls too (point data tag != 0): the free surface is the fluid's,
    so those points are left out (and said), unless --with-walls."""
    dx = 0.01
    f = block((20, 10), dx)
    wall = np.stack(np.meshgrid((np.arange(-3, 23) + 0.5) * dx, -(np.arange(3) + 0.5) * dx, indexing="ij"),
                    -1).reshape(-1, 2)
    pts = np.vstack([f, wall])
    mesh = pv.PolyData(np.c_[pts, np.zeros(len(pts))])
    mesh.point_data["tag"] = np.r_[np.zeros(len(f)), np.ones(len(wall))].astype(np.int32)
    src, out = tmp_path / "particles_0000.vtp", tmp_path / "s.vtp"
    mesh.save(src)
    assert main_surface([str(src), "--out", str(out)]) == 0
    assert "78 wall particles left out" in capsys.readouterr().out
    assert pv.read(out).bounds[2] > -0.1 * dx  # the fluid's bottom, not the walls'
    assert main_surface([str(src), "--out", str(out), "--with-walls"]) == 0
    assert pv.read(out).bounds[2] < -2.5 * dx


def test_cli_takes_dx_from_the_run(tmp_path, capsys):
    """A particle file `sph run` wrote is meshed with its run's dx (its field data, or the run folder's
    summary.json for a file without it), not a guess from the points: once a 3D flow has moved, the median
    nearest-neighbour distance is well below dx, and the mesh breaks into blobs. Other files: the guess, said."""
    dx = 0.01
    pts = block((12, 10, 8), dx) * np.array([1.0, 1.0, 0.7])  # squeezed: the nearest neighbours 0.7 dx apart
    src, out = tmp_path / "particles" / "particles_0001.vtp", tmp_path / "s.vtp"
    src.parent.mkdir()
    pv.PolyData(pts).save(src)
    assert main_surface([str(src), "--out", str(out)]) == 0
    assert "dx=0.007 (estimated" in capsys.readouterr().out
    (tmp_path / "summary.json").write_text('{"dx": 0.01}')
    assert main_surface([str(src), "--out", str(out)]) == 0
    assert "dx=0.01 (the run's, from " + str(tmp_path / "summary.json") in capsys.readouterr().out
    poly = pv.PolyData(pts)
    poly.field_data["dx"] = np.array([0.02])
    poly.save(src)
    assert main_surface([str(src), "--out", str(out)]) == 0
    assert "dx=0.02 (the run's, from the file)" in capsys.readouterr().out
    assert main_surface([str(src), "--out", str(out), "--dx", "0.01"]) == 0
    assert "dx=0.01 (--dx)" in capsys.readouterr().out


def test_run_particle_files_carry_dx(tmp_path):
    from sph.run import run_scene
    from sph.scene import scene_from_dict

    d = {"case": {"name": "dx_tank", "dim": 2, "length_scale": 0.1},
         "geometry": {"domain_min": [0.0, 0.0], "domain_max": [0.2, 0.15], "walls": ["x-", "x+", "y-"],
                      "fluid": [{"kind": "box", "min": [0.0, 0.0], "max": [0.2, 0.1]}]},
         "physics": {"c0": 15.0, "gravity": [0.0, -9.81], "artificial_viscosity": 0.02},
         "numerics": {"resolution": 10.0, "t_end": 0.002}, "output": {"interval": 0.001, "surface": True}}
    scene = scene_from_dict(d, name="dx_tank")
    run_scene(scene, tmp_path, progress=False)
    f = pv.read(tmp_path / "particles" / "particles_0002.vtp")
    assert float(f.field_data["dx"][0]) == scene.dx
    # the file's masses: `sph surface` meshes it with the run's volumes m/rho, as the run's own surface (with dx^d
    # a ring-packed drop's volume came out +1.6 % where the run's was -0.3 %)
    assert np.array_equal(f["mass"][f["tag"] == 0], np.full(int((f["tag"] == 0).sum()), 1000.0 * scene.dx ** 2))
    out = tmp_path / "again.vtp"
    assert main_surface([str(tmp_path / "particles" / "particles_0002.vtp"), "--out", str(out)]) == 0
    own = pv.read(tmp_path / "surface" / "surface_0002.vtp")
    again = pv.read(out)
    assert again.n_cells == own.n_cells and np.allclose(again.points, own.points, rtol=0, atol=1e-12)
    assert (out.stat().st_mode & 0o777) == (tmp_path / "summary.json").stat().st_mode & 0o777  # not 0600


def test_cli_says_when_the_volumes_and_dx_disagree(tmp_path, capsys):
    """--dx 10x the spacing of a file with mass and rho meshed 8 triangles of a ball without a word (a new user's,
    session 24): a note names the spacing the volumes imply, and the no-surface error does too."""
    g = np.mgrid[-0.1:0.1:0.01, -0.1:0.1:0.01, -0.1:0.1:0.01].reshape(3, -1).T
    g = g[np.linalg.norm(g, axis=1) < 0.08]
    p = pv.PolyData(g)
    p["mass"], p["rho"] = np.full(len(g), 1e-3), np.full(len(g), 1000.0)
    p.save(str(tmp_path / "ball.vtp"))
    out = str(tmp_path / "s.vtp")
    main_surface([str(tmp_path / "ball.vtp"), "--out", out, "--dx", "0.1"])
    err = capsys.readouterr().err
    assert "volumes mass / rho imply a spacing of 0.01" in err and "not dx = 0.1 (--dx)" in err
    assert main_surface([str(tmp_path / "ball.vtp"), "--out", out, "--dx", "0.01"]) == 0
    assert "imply" not in capsys.readouterr().err


def test_cli_refuses_a_time_series_naming_its_last_file(tmp_path, capsys):
    """`sph surface particles.pvd` meshed the series' first frame, walls and fluid together, and said neither (a new
    user's, session 26): a .pvd is refused, exit 2, nothing written, naming its last particle file."""
    from sph import io

    (tmp_path / "particles").mkdir()
    for k, t in enumerate((0.0, 0.5)):
        pv.PolyData(np.c_[block((4, 4), 0.01), np.zeros(16)]).save(tmp_path / "particles" / f"particles_{k:04d}.vtp")
    io.write_pvd(tmp_path / "particles.pvd", [(0.0, "particles/particles_0000.vtp"),
                                              (0.5, "particles/particles_0001.vtp")])
    out = tmp_path / "s.vtp"
    assert main_surface([str(tmp_path / "particles.pvd"), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "is a time series (ParaView .pvd, 2 files)" in err
    assert "the last is %s (t = 0.5 s)" % (tmp_path / "particles" / "particles_0001.vtp") in err
    assert not out.exists()
