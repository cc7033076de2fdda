"""Bad input: malformed scene files, command lines and particle files each give one clear error naming the
problem, exit code 2, and write nothing (the --out folder / file does not exist afterwards)."""
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from sph.cli import main

REPO = Path(__file__).resolve().parents[1]

GOOD = """
[case]
name = "tiny"
dim = 2
length_scale = 0.1

[geometry]
domain_min = [0.0, 0.0]
domain_max = [0.4, 0.3]
walls = ["x-", "x+", "y-"]

[[geometry.fluid]]
kind = "box"
min = [0.0, 0.0]
max = [0.1, 0.2]

[physics]
c0 = 15.0
artificial_viscosity = 0.02
gravity = [0.0, -9.81]

[numerics]
resolution = 10.0
t_end = 0.01
"""


PROBE = '\n[[output.probes]]\nname = "p1"\nkind = "pressure"\npoint = [0.0, 0.05]\n'


OBSTACLE = """
[[geometry.obstacles]]
kind = "box"
min = {}
max = {}
"""


def _edit(text, old, new):
    assert old in text, old
    return text.replace(old, new, 1)


def _with_analysis(name):
    """The command line of a run of the scene with validation.analysis = name."""
    return lambda s, o: ["run", str(s), "--set", f'validation.analysis="{name}"', "--out", str(o)]


# (id, scene text, expected words in the message)
SCENES = [
    ("unknown_key", _edit(GOOD, "t_end = 0.01", "t_end = 0.01\nfrobnicate = 1"), ["[numerics] frobnicate", "unknown key"]),
    ("unknown_section", GOOD + "\n[solver]\nfast = true\n", ["[solver]", "unknown section"]),
    ("wrong_type", _edit(GOOD, "c0 = 15.0", 'c0 = "fast"'), ["[physics] c0", "expected a number"]),
    ("negative_resolution", _edit(GOOD, "resolution = 10.0", "resolution = -10.0"), ["resolution", "must be > 0"]),
    ("negative_length_scale_dx", _edit(GOOD, "length_scale = 0.1", "length_scale = -0.1"), ["length_scale", "must be > 0"]),
    ("h_below_dx", _edit(GOOD, "t_end = 0.01", "t_end = 0.01\nh_over_dx = 0.8"), ["h_over_dx", "h must be >= dx"]),
    ("fluid_outside_domain", _edit(GOOD, "max = [0.1, 0.2]", "max = [0.5, 0.2]"), ["fluid[0]", "outside the domain on axis x"]),
    ("missing_t_end", _edit(GOOD, "t_end = 0.01", ""), ["t_end", "required"]),
    ("nan_value", _edit(GOOD, "c0 = 15.0", "c0 = nan"), ["[physics] c0", "finite"]),
    ("inf_in_vector", _edit(GOOD, "gravity = [0.0, -9.81]", "gravity = [0.0, -inf]"), ["gravity", "finite"]),
    ("empty_geometry", _edit(GOOD, '[[geometry.fluid]]\nkind = "box"\nmin = [0.0, 0.0]\nmax = [0.1, 0.2]\n', ""),
     ["geometry.fluid", "at least one"]),
    ("wrong_vector_dimension", _edit(GOOD, "gravity = [0.0, -9.81]", "gravity = [0.0, 0.0, -9.81]"),
     ["gravity", "expected 2 components"]),
    ("domain_wrong_dimension", _edit(GOOD, "domain_max = [0.4, 0.3]", "domain_max = [0.4, 0.3, 0.1]"),
     ["domain_max", "expected 2 numbers"]),
    ("unknown_kernel", _edit(GOOD, "t_end = 0.01", 't_end = 0.01\nkernel = "gaussian"'), ["kernel", "expected one of", "gaussian"]),
    ("periodic_axis_with_wall", _edit(GOOD, 'walls = ["x-", "x+", "y-"]', 'walls = ["x-", "x+", "y-"]\nperiodic = [true, false]'),
     ["walls", "periodic axis"]),
    ("unknown_particle_mass", _edit(GOOD, "c0 = 15.0", 'c0 = 15.0\nparticle_mass = "exact"'),
     ["[physics] particle_mass", "expected one of", "exact"]),
    ("transport_velocity_with_continuity", _edit(GOOD, "c0 = 15.0", 'c0 = 15.0\ntransport_velocity = "adami_2013"\ntransport_pressure = 1e5'),
     ["[physics] transport_velocity", "needs physics.density"]),
    ("transport_velocity_without_pressure",
     _edit(_edit(GOOD, "c0 = 15.0", 'c0 = 15.0\ndensity = "summation"\ntransport_velocity = "adami_2013"'),
           "t_end = 0.01", 't_end = 0.01\nintegrator = "kdk"'), ["[physics] transport_pressure", "must be > 0"]),
    ("negative_transport_pressure", _edit(GOOD, "c0 = 15.0", "c0 = 15.0\ntransport_pressure = -1.0"),
     ["[physics] transport_pressure", "must be >= 0"]),
    ("unknown_device", _edit(GOOD, "t_end = 0.01", 't_end = 0.01\ndevice = "gpu"'), ["[numerics] device", "expected one of", "gpu"]),
    ("kdk_with_continuity", _edit(GOOD, "t_end = 0.01", 't_end = 0.01\nintegrator = "kdk"'), ["integrator", "kdk needs"]),
    ("invalid_toml", _edit(GOOD, "c0 = 15.0", "c0 = = 15"), ["not valid TOML"]),
    ("box_missing_max", _edit(GOOD, "max = [0.1, 0.2]\n", ""), ["fluid[0].max", "missing"]),
    ("unknown_fluid_kind", _edit(GOOD, 'kind = "box"', 'kind = "blob"'), ["fluid[0].kind", "expected one of"]),
    ("fluid_holds_no_particle", _edit(GOOD, "max = [0.1, 0.2]", "max = [0.001, 0.001]"),
     ["[geometry] fluid", "hold no particle", "numerics.resolution = 10"]),
    ("fluid_block_without_kind", _edit(GOOD, 'kind = "box"\n', ""), ["fluid[0].kind", "missing"]),
    ("ring_drop_under_gravity", _edit(GOOD, 'kind = "box"\nmin = [0.0, 0.0]\nmax = [0.1, 0.2]',
                                      'kind = "ellipse"\ncenter = [0.2, 0.1]\nsemi_axes = [0.05, 0.05]\npacking = "rings"'),
     ["fluid[0].packing", "without gravity", "lattice"]),
    ("surface_tension_without_sigma", _edit(GOOD, "c0 = 15.0", 'c0 = 15.0\nsurface_tension = "csf_morris_2000"'),
     ["sigma", "must be > 0"]),
    ("negative_viscosity_eta", _edit(GOOD, "c0 = 15.0", "c0 = 15.0\nviscosity_eta = -0.1"),
     ["[physics] viscosity_eta", "must be >= 0"]),
    ("negative_delta_eta", _edit(GOOD, "c0 = 15.0", "c0 = 15.0\ndelta_eta = -0.1"), ["[physics] delta_eta", "must be >= 0"]),
    ("negative_surface_offset", _edit(GOOD, "c0 = 15.0", "c0 = 15.0\nsurface_offset = -0.5"),
     ["[physics] surface_offset", "must be >= 0"]),
    ("unknown_viscosity_correction", _edit(GOOD, "c0 = 15.0", 'c0 = 15.0\nviscosity_correction = "tensor"'),
     ["viscosity_correction", "expected one of", "tensor"]),
    ("bad_case_name", _edit(GOOD, 'name = "tiny"', 'name = "Tiny Tank"'), ["[case] name", "letters"]),
    ("negative_checkpoint_seconds", GOOD + "\n[output]\ncheckpoint_seconds = -1.0\n", ["checkpoint_seconds", "must be >= 0"]),
    ("negative_wall_layers", _edit(GOOD, 'walls = ["x-", "x+", "y-"]', 'walls = ["x-", "x+", "y-"]\nwall_layers = -2'),
     ["wall_layers", "must be >= 0"]),
    ("unknown_wall_face", _edit(GOOD, 'walls = ["x-", "x+", "y-"]', 'walls = ["x-", "z+"]'), ["walls", "unknown face 'z+'"]),
    ("polar_mode_1", _edit(GOOD, 'kind = "box"\nmin = [0.0, 0.0]\nmax = [0.1, 0.2]',
                           'kind = "polar"\ncenter = [0.1, 0.1]\nradius = 0.05\nmode = 1\namplitude = 0.1'),
     ["fluid[0].mode", "integer >= 2"]),
    ("polar_amplitude_too_large", _edit(GOOD, 'kind = "box"\nmin = [0.0, 0.0]\nmax = [0.1, 0.2]',
                                        'kind = "polar"\ncenter = [0.1, 0.1]\nradius = 0.05\nmode = 3\namplitude = 1.5'),
     ["fluid[0].amplitude", "< 1"]),
    ("probe_outside_domain", GOOD + PROBE.replace("[0.0, 0.05]", "[0.5, 0.05]"),
     ["output] probes[0].point", "outside the domain on axis x"]),
    ("probe_unknown_kind", GOOD + PROBE.replace('"pressure"', '"velocity"'), ["probes[0].kind", "expected one of"]),
    ("probe_missing_point", GOOD + PROBE.replace("point = [0.0, 0.05]\n", ""), ["probes[0].point", "missing"]),
    ("probe_unknown_key", GOOD + PROBE + "radius = 0.01\n", ["probes[0].radius", "unknown key"]),
    ("probe_same_name", GOOD + PROBE + PROBE,
     ["probes[1].name", "used by another probe"]),
    ("wall_velocity_not_a_wall", _edit(GOOD, 'walls = ["x-", "x+", "y-"]', 'walls = ["x-", "x+", "y-"]\nwall_velocity = { "y+" = [1.0, 0.0] }'),
     ["wall_velocity.y+", "not one of geometry.walls"]),
    ("wall_velocity_wrong_length", _edit(GOOD, 'walls = ["x-", "x+", "y-"]', 'walls = ["x-", "x+", "y-"]\nwall_velocity = { "y-" = [1.0, 0.0, 0.0] }'),
     ["wall_velocity.y-", "expected 2 finite numbers"]),
    ("wall_velocity_normal_component", _edit(GOOD, 'walls = ["x-", "x+", "y-"]', 'walls = ["x-", "x+", "y-"]\nwall_velocity = { "y-" = [1.0, 0.5] }'),
     ["wall_velocity.y-", "tangential", "normal component"]),
    ("wall_velocity_not_numbers", _edit(GOOD, 'walls = ["x-", "x+", "y-"]', 'walls = ["x-", "x+", "y-"]\nwall_velocity = { "y-" = "fast" }'),
     ["wall_velocity.y-", "expected 2 finite numbers"]),
    ("wall_velocity_two_faces_at_an_edge", _edit(GOOD, 'walls = ["x-", "x+", "y-"]', 'walls = ["x-", "x+", "y-"]\nwall_velocity = { "y-" = [1.0, 0.0], "x-" = [0.0, 1.0] }'),
     ["wall_velocity", "meet at an edge"]),
    ("wall_velocity_free_slip", _edit(_edit(GOOD, 'walls = ["x-", "x+", "y-"]', 'walls = ["x-", "x+", "y-"]\nwall_velocity = { "y-" = [1.0, 0.0] }'),
                                      "c0 = 15.0", 'c0 = 15.0\nwall_slip = "free_slip"'),
     ["wall_velocity", "no_slip"]),
    ("probe_wrong_dimension", GOOD + PROBE.replace("[0.0, 0.05]", "[0.0, 0.05, 0.0]"), ["probes[0].point", "expected 2"]),
    # Wendland C2 at h = 1.3 dx: a support of 2.6 dx needs 3 layers
    ("wall_layers_below_the_support", _edit(GOOD, 'walls = ["x-", "x+", "y-"]', 'walls = ["x-", "x+", "y-"]\nwall_layers = 2'),
     ["wall_layers", "2.6 dx", "at least 3"]),
    ("dt_collapse_not_below_1", _edit(GOOD, "t_end = 0.01", "t_end = 0.01\ndt_collapse = 2.0"), ["dt_collapse", "must be < 1"]),
    ("block_pressure_below_the_eos", _edit(GOOD, "max = [0.1, 0.2]", "max = [0.1, 0.2]\npressure = -1e6"),
     ["fluid[0].pressure", "density reaches 0"]),
    ("obstacle_without_a_lattice_point", GOOD + OBSTACLE.format("[0.301, 0.101]", "[0.304, 0.104]"),
     ["obstacles[0]", "no lattice point", "no wall particle"]),
    ("obstacle_outside_the_domain", GOOD + OBSTACLE.format("[0.5, 0.1]", "[0.6, 0.2]"), ["obstacles[0]", "no lattice point"]),
    ("periodic_axis_too_short",  # 3 cells of the neighbour grid needed: the message says how to get them
     _edit(_edit(_edit(GOOD, 'walls = ["x-", "x+", "y-"]', 'walls = ["y-"]\nperiodic = [true, false]'),
                 "domain_max = [0.4, 0.3]", "domain_max = [0.05, 0.3]"), "max = [0.1, 0.2]", "max = [0.05, 0.2]"),
     ["[geometry] periodic", "axis x", "fewer than 3 cells", "numerics.resolution at least 17.1"]),
    ("obstacle_across_a_periodic_boundary",
     _edit(GOOD, 'walls = ["x-", "x+", "y-"]', 'walls = ["y-"]\nperiodic = [true, false]') + OBSTACLE.format("[0.35, 0.1]", "[0.45, 0.2]"),
     ["obstacles[0]", "periodic axis x", "not wrapped"]),
]


def _run_main(argv, capsys):
    code = main(argv)
    err = capsys.readouterr().err
    return code, err


@pytest.mark.parametrize("name,text,words", SCENES, ids=[s[0] for s in SCENES])
def test_bad_scene(name, text, words, tmp_path, rejected):
    scene = tmp_path / "scene.toml"
    scene.write_text(text)
    out = tmp_path / "out"
    rejected(["run", str(scene), "--out", str(out), "--quiet"], out, words, prefix="sph run: error: ")


def test_good_scene_is_good(tmp_path):
    """The table's base scene is valid: each bad case is bad for its one edit."""
    from sph.scene import load_scene

    (tmp_path / "scene.toml").write_text(GOOD)
    load_scene(tmp_path / "scene.toml")


def test_missing_scene_file(tmp_path, capsys):
    code, err = _run_main(["run", str(tmp_path / "nope.toml"), "--out", str(tmp_path / "out")], capsys)
    assert code == 2 and "nope.toml" in err and "file not found" in err
    assert not (tmp_path / "out").exists()


def test_scene_path_that_is_a_folder(tmp_path, capsys):
    """`sph run cases/` (a folder): one line and exit 2, not an IsADirectoryError traceback (a new user's)."""
    (tmp_path / "cases").mkdir()
    code, err = _run_main(["run", str(tmp_path / "cases"), "--out", str(tmp_path / "out")], capsys)
    assert code == 2 and "is a folder, not a scene file" in err and "Traceback" not in err
    assert not (tmp_path / "out").exists()


@pytest.fixture
def good_scene(tmp_path):
    p = tmp_path / "scene.toml"
    p.write_text(GOOD)
    return p


CLI = [
    ("no_scene", lambda s, o: ["run", "--out", str(o)], ["scene file is required"]),
    ("set_without_equals", lambda s, o: ["run", str(s), "--set", "numerics.cfl", "--out", str(o)],
     ["numerics.cfl", "expected section.key=value"]),
    ("set_without_section", lambda s, o: ["run", str(s), "--set", "cfl=0.1", "--out", str(o)], ["expected section.key=value"]),
    ("set_unknown_key", lambda s, o: ["run", str(s), "--set", "numerics.speed=2", "--out", str(o)],
     ["[numerics] speed", "unknown key"]),
    ("set_bad_value", lambda s, o: ["run", str(s), "--set", "numerics.cfl=-1", "--out", str(o)],
     ["--set numerics.cfl", "cfl", "must be > 0"]),  # blamed on --set, not on the file
    ("set_bad_type", lambda s, o: ["run", str(s), "--set", "numerics.resolution=abc", "--out", str(o)],
     ["--set numerics.resolution", "expected a number"]),
    # an analysis that does not fit the scene: refused before the run, not a traceback after it
    ("analysis_droplet_without_surface_tension",
     _with_analysis("droplet"),
     ["analysis = \"droplet\"", "surface_tension"]),
    ("analysis_couette_without_moving_wall",
     _with_analysis("couette"),
     ["analysis = \"couette\"", "wall_velocity"]),
    ("analysis_taylor_couette_without_cylinders",
     _with_analysis("taylor_couette"),
     ["analysis = \"taylor_couette\"", "obstacles"]),
    ("resume_without_checkpoint", lambda s, o: ["run", "--resume", str(o.parent)], ["no checkpoint"]),
    ("resume_with_set", lambda s, o: ["run", "--resume", str(o.parent), "--set", "numerics.cfl=0.1"], ["--set numerics.cfl", "may change only numerics.t_end and numerics.max_steps"]),
    ("resolution_too_large", lambda s, o: ["run", str(s), "--set", "numerics.resolution=1e6", "--out", str(o)],
     ["[numerics] resolution", "lattice points", "GiB of memory", "GiB available"]),
    ("unknown_command", lambda s, o: ["frobnicate", str(s)], ["unknown command 'frobnicate'", "usage: sph"]),
    ("set_fluid_block_outside", lambda s, o: ["run", str(s), "--set", 'geometry.fluid=[{kind="box",min=[0.0,0.0],max=[0.5,0.1]}]',
                                              "--out", str(o)],
     ["--set geometry.fluid", "fluid[0]", "outside the domain"]),  # a key inside the list: blamed on its --set
    ("set_obstacle_without_a_wall", lambda s, o: ["run", str(s), "--set", 'geometry.obstacles=[{kind="box",min=[0.5,0.1],max=[0.6,0.2]}]',
                                                  "--out", str(o)],
     ["--set geometry.obstacles", "obstacles[0]", "no lattice point"]),
    ("analysis_taylor_green_without_the_vortex",
     _with_analysis("taylor_green"),
     ["analysis = \"taylor_green\"", "initial.field"]),
    ("analysis_poiseuille_without_a_channel",
     _with_analysis("poiseuille"),
     ["analysis = \"poiseuille\"", "body_force"]),
    ("analysis_impact_without_sensors",
     _with_analysis("impact"),
     ["analysis = \"impact\"", "sensor_"]),
    ("analysis_cavity_lid_backwards",
     lambda s, o: ["run", str(REPO / "cases" / "cavity_2d.toml"), "--set", 'geometry.wall_velocity={"y+" = [-1.0, 0.0]}',
                   "--out", str(o)], ["analysis = \"cavity\"", "must move along +x"]),
    ("analysis_dam_break_without_gravity",
     lambda s, o: ["run", str(s), "--set", "physics.gravity=[0.0, 0.0]", "--set", 'validation.analysis="dam_break"',
                   "--out", str(o)], ["analysis = \"dam_break\"", "gravity"]),
]


@pytest.mark.parametrize("name,argv,words", CLI, ids=[c[0] for c in CLI])
def test_bad_command_line(name, argv, words, good_scene, tmp_path, rejected):
    out = tmp_path / "out"
    rejected(argv(good_scene, out), out, words, one_line=False)  # argparse's errors print the usage first


def test_unknown_option_subprocess(good_scene, tmp_path):
    """argparse's own errors exit 2 from the real command too."""
    out = tmp_path / "out"
    r = subprocess.run([sys.executable, "-m", "sph.cli", "run", str(good_scene), "--frobnicate", "--out", str(out)],
                       cwd=REPO, capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "unrecognized arguments: --frobnicate" in r.stderr
    assert not out.exists()


def test_out_is_a_file(good_scene, tmp_path, capsys):
    f = tmp_path / "out.txt"
    f.write_text("keep me")
    code, err = _run_main(["run", str(good_scene), "--out", str(f)], capsys)
    assert code == 2 and "exists and is not a folder" in err
    assert f.read_text() == "keep me"
    code, err = _run_main(["run", str(good_scene), "--out", str(f / "sub")], capsys)
    assert code == 2 and "is not a folder" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.txt", "scene.toml"]


def test_bad_scene_subprocess_exit_code(tmp_path):
    """The real `python -m sph.cli run` exits 2 with the message on stderr and nothing on stdout."""
    scene = tmp_path / "scene.toml"
    scene.write_text(_edit(GOOD, "c0 = 15.0", "c0 = -15.0"))
    out = tmp_path / "out"
    r = subprocess.run([sys.executable, "-m", "sph.cli", "run", str(scene), "--out", str(out)], cwd=REPO,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "[physics] c0: must be > 0" in r.stderr and r.stdout == ""
    assert not out.exists()


# ---- particle files for `sph surface` ------------------------------------------------------------
def _write_points(path, pts):
    import pyvista as pv

    pv.PolyData(np.asarray(pts, dtype=float)).save(str(path))


def _surface_cases(tmp):
    good = tmp / "good.vtp"
    _write_points(good, np.random.default_rng(0).random((200, 3)) * 0.1)
    text = tmp / "text.vtp"
    text.write_text("these are not particles\n")
    empty = tmp / "empty.vtp"
    import pyvista as pv

    pv.PolyData().save(str(empty))
    return [
        ("missing_file", [str(tmp / "nope.vtp")], ["not found"]),
        ("not_a_vtk_file", [str(text)], ["cannot read particle file"]),
        ("no_points", [str(empty)], ["no points"]),
        ("negative_spacing", [str(good), "--spacing", "-0.01"], ["--spacing must be a positive number"]),
        ("zero_dx", [str(good), "--dx", "0"], ["--dx must be a positive number"]),
        ("nan_iso", [str(good), "--iso", "nan"], ["--iso must be a positive number"]),
        ("zero_iso", [str(good), "--iso", "0"], ["--iso must be a positive number", "every grid node is inside"]),
        ("iso_above_the_field", [str(good), "--iso", "50"], ["no surface at --iso 50", "stays below it"]),
        ("spacing_coarser_than_the_field", [str(good), "--spacing", "10"],
         ["no surface: --spacing 10 is", "a grid too coarse for the field", "default is 0.5 dx"]),
    ]


SURFACE_IDS = ["missing_file", "not_a_vtk_file", "no_points", "negative_spacing", "zero_dx", "nan_iso", "zero_iso",
               "iso_above_the_field", "spacing_coarser_than_the_field"]


@pytest.mark.parametrize("which", SURFACE_IDS)
def test_bad_surface_input(which, tmp_path, rejected):
    cases = {c[0]: c for c in _surface_cases(tmp_path)}
    _, args, words = cases[which]
    out = tmp_path / "surface.vtp"
    rejected(["surface", *args, "--out", str(out)], out, words, prefix="sph surface: error: ", one_line=False)
    assert not list(tmp_path.glob(".surface-*"))


def test_out_cannot_be_created(good_scene, tmp_path, capsys):
    """A folder under /proc cannot be made: one line, exit 2, nothing left behind."""
    code, err = _run_main(["run", str(good_scene), "--out", "/proc/sph_no_such/sub"], capsys)
    assert code == 2 and "--out /proc/sph_no_such/sub: cannot create the folder" in err, err
    assert len(err.strip().splitlines()) == 1
    assert not Path("/proc/sph_no_such").exists()


def test_cases_resolution_too_large(tmp_path):
    """The issue's example, from the real command: the particle count and the memory, exit 2."""
    out = tmp_path / "out"
    r = subprocess.run([sys.executable, "-m", "sph.cli", "run", str(REPO / "cases" / "dam_break_2d.toml"), "--set",
                        "numerics.resolution=100000", "--out", str(out)], cwd=REPO, capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 2, r.stderr
    assert "lattice points" in r.stderr and "GiB" in r.stderr and "Traceback" not in r.stderr
    assert not out.exists()


def test_droplet_analysis_shorter_than_a_period(tmp_path, capsys):
    """The droplet analysis fits a period and a damping: over 0.04 s of droplet_2d's 0.31 s period it reported a
    period of 704 s and status ok. A run shorter than one period is refused (exit 2, nothing written)."""
    out = tmp_path / "out"
    code, err = _run_main(["run", str(REPO / "cases" / "droplet_2d.toml"), "--set", "numerics.t_end=0.04",
                           "--set", "numerics.resolution=10", "--out", str(out)], capsys)
    assert code == 2 and "shorter than one period of mode 2" in err and not out.exists()


def test_a_3d_drop_without_surface_tension_is_told_the_3d_reference():
    """The droplet analysis's refusal of a drop without surface tension quoted only the 2D column's
    omega^2 = n(n^2 - 1) sigma/(rho R^3), for a 3D drop too, whose Rayleigh frequency is l(l - 1)(l + 2)."""
    from sph.scene import load_scene
    from validation.cases import Droplet

    scene = load_scene(REPO / "cases" / "droplet_3d.toml", {"physics.surface_tension": "none"})
    with pytest.raises(ValueError, match=r"l\(l - 1\)\(l \+ 2\) sigma/\(rho R\^3\) in 3D"):
        Droplet(scene)


def test_bad_environment_exits_2(good_scene, tmp_path, monkeypatch, rejected):
    """Documented variables with values they cannot take stop the command with exit 2 naming the variable, before
    anything is written (SPH_REPORT_JOBS=abc and SPH_CACHE_DIR at a file gave tracebacks: a new user's probe)."""
    table = tmp_path / "t.parquet"
    import pandas as pd

    pd.DataFrame({"run_key": ["a"], "case": ["c"], "solver": ["sph"], "status": ["ok"]}).to_parquet(table)
    for bad in ("abc", "0", "-3"):
        monkeypatch.setenv("SPH_REPORT_JOBS", bad)
        rejected(["report", "--table", str(table), "--out", str(tmp_path / "site")], tmp_path / "site",
                 ["SPH_REPORT_JOBS", repr(bad), "positive integer"])
    monkeypatch.delenv("SPH_REPORT_JOBS")
    a_file = tmp_path / "a_file"
    a_file.write_text("")
    monkeypatch.setenv("SPH_CACHE_DIR", str(a_file))
    rejected(["run", str(good_scene), "--out", str(tmp_path / "run")], tmp_path / "run",
             ["SPH_CACHE_DIR", str(a_file), "not a folder"])


def test_validate_cases_without_names_exits_2(tmp_path, rejected):
    """`sph validate --cases` with no name ran the whole sweep; it is an error now."""
    rejected(["validate", "--quick", "--cases", "--table", str(tmp_path / "t.parquet")], tmp_path / "t.parquet",
             ["--cases names no case"])


def test_report_says_which_columns_it_filled_in(tmp_path, capsys):
    """A table without some of the sweep's columns (resolution, run_dir, ...) builds, and says which it lacks (it
    was silent while its pages lost figures)."""
    import pandas as pd

    from reports.table import load_table

    table = tmp_path / "t.parquet"
    pd.DataFrame({"run_key": ["a"], "case": ["c"], "solver": ["sph"], "status": ["ok"]}).to_parquet(table)
    df = load_table(table)
    err = capsys.readouterr().err
    assert "resolution" in df.columns and "has no column" in err and "resolution" in err and "run_dir" in err


def test_bench_json_folder_checked_before_the_benchmarks(capsys):
    """sph bench --json into a folder that does not exist failed with a traceback after all its minutes."""
    from sph.bench import main as bench_main

    with pytest.raises(SystemExit) as e:
        bench_main(["--json", "/nonexistent_folder/b.json", "--steps-only"])
    assert e.value.code == 2 and "--json /nonexistent_folder/b.json: its folder" in capsys.readouterr().err
