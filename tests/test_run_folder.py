"""The run folder: a fresh run into the folder of an earlier one replaces that run's files (none of the old
run's particle files is left beside the new ones; other files stay), and a run stopped by Ctrl-C writes what
it has with status "interrupted" and stops its caller (`sph run`: one line, exit 130)."""
import json

import numpy as np
import pandas as pd
import pytest

from sph.run import run_scene
from sph.scene import scene_from_dict

TANK = {
    "case": {"name": "folder_tank", "dim": 2, "length_scale": 0.1},
    "geometry": {"domain_min": [0.0, 0.0], "domain_max": [0.2, 0.15], "walls": ["x-", "x+", "y-"],
                 "fluid": [{"kind": "box", "min": [0.0, 0.0], "max": [0.2, 0.1]}]},
    "physics": {"c0": 15.0, "gravity": [0.0, -9.81], "artificial_viscosity": 0.02},
    "numerics": {"resolution": 10.0, "t_end": 0.01},
    "output": {"interval": 0.001, "surface": True},
}


def _scene(**output):
    d = json.loads(json.dumps(TANK))
    d["output"].update(output)
    return scene_from_dict(d, name="folder_tank")


def test_a_new_run_replaces_the_old_runs_files(tmp_path):
    run_scene(_scene(), tmp_path, progress=False)
    assert len(list((tmp_path / "particles").glob("*.vtp"))) == 11
    (tmp_path / "notes.txt").write_text("mine")
    run_scene(_scene(interval=0.005, surface=False), tmp_path, progress=False)
    assert sorted(f.name for f in (tmp_path / "particles").glob("*.vtp")) == [
        "particles_0000.vtp", "particles_0001.vtp", "particles_0002.vtp"]
    assert not list((tmp_path / "surface").glob("*.vtp")) and not (tmp_path / "surface.pvd").exists()
    assert len(pd.read_csv(tmp_path / "diagnostics.csv")) == 3
    assert (tmp_path / "notes.txt").read_text() == "mine"


def test_files_every_writes_every_nth_output_and_the_last(tmp_path):
    """output.files_every = 4 over 11 outputs: particle and surface files at outputs 0, 4, 8 and the last (10),
    named by their output's number and listed in the .pvd at their times; diagnostics.csv keeps all 11 rows."""
    run_scene(_scene(files_every=4), tmp_path, progress=False)
    want = [f"{k:04d}" for k in (0, 4, 8, 10)]
    for series in ("particles", "surface"):
        assert sorted(f.stem[-4:] for f in (tmp_path / series).glob("*.vtp")) == want
        pvd = (tmp_path / f"{series}.pvd").read_text()
        assert [f'timestep="{t:.9g}"' in pvd for t in (0.0, 0.004, 0.008, 0.01)] == [True] * 4
    d = pd.read_csv(tmp_path / "diagnostics.csv")
    assert len(d) == 11 and np.allclose(d["t"], np.linspace(0.0, 0.01, 11))


def test_files_every_must_be_a_positive_integer():
    from sph.scene import SceneError

    for bad in (0, -2, 2.5, "3"):
        with pytest.raises(SceneError, match="files_every"):
            _scene(files_every=bad)


def test_ctrl_c_writes_what_it_has_and_stops(tmp_path):
    def interrupt(sim):
        if sim.steps == 5:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_scene(_scene(), tmp_path, progress=False, on_step=interrupt)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["status"] == "interrupted" and summary["steps"] == 5, summary["status_reason"]
    assert "interrupted at step 5" in summary["status_reason"]
    assert len(pd.read_csv(tmp_path / "diagnostics.csv")) >= 1


def test_a_run_that_must_compile_says_so_first(tmp_path, monkeypatch, capsys):
    """The first run of a configuration spends up to a minute or two compiling before its first progress
    line; it says so, and a run whose step is cached does not."""
    import sph.run

    run_scene(_scene(), tmp_path / "warm", progress=False)  # compiled here if the cache did not hold it yet
    capsys.readouterr()
    run_scene(_scene(), tmp_path / "a", progress=True)  # cached now
    assert "compiling" not in capsys.readouterr().err
    monkeypatch.setattr(sph.run, "is_compiled", lambda name: False)  # as on a machine with an empty cache
    run_scene(_scene(), tmp_path / "b", progress=True)
    assert "folder_tank: compiling the step for this scene's terms" in capsys.readouterr().err


def test_an_unstable_viscous_verlet_run_names_the_integrator():
    """The default integrator "verlet" grows its parasitic mode under strong viscosity well inside
    cfl_viscous; an unstable run with nu dt/h^2 >= 0.01 says so, and names the stable choice."""
    from types import SimpleNamespace

    from sph.run import verlet_viscous_hint

    d = json.loads(json.dumps(TANK))
    d["fluid"] = {"nu": 0.01}
    d["physics"]["viscosity"] = "morris_1997"
    scene = scene_from_dict(d, name="folder_tank")
    dt = 0.04 * scene.h ** 2 / 0.01  # nu dt/h^2 = 0.04
    assert '"symplectic"' in verlet_viscous_hint(scene, SimpleNamespace(dt=dt))
    assert verlet_viscous_hint(scene, SimpleNamespace(dt=dt / 10)) == ""  # 0.004: not this
    d["numerics"]["integrator"] = "symplectic"
    assert verlet_viscous_hint(scene_from_dict(d, name="folder_tank"), SimpleNamespace(dt=dt)) == ""


def test_a_summation_start_says_the_initial_pressure_is_not_kept():
    """Summation density takes rho from the positions: a hydrostatic start (gravity) or a block's pressure is
    lost on the lattice, and the run says so before it starts; not without gravity, or with continuity."""
    from sph.run import summation_start_note

    d = json.loads(json.dumps(TANK))
    d["physics"]["density"] = "summation"
    assert "the hydrostatic start is not kept" in summation_start_note(scene_from_dict(d, name="folder_tank"))
    d["physics"]["gravity"] = [0.0, 0.0]
    assert summation_start_note(scene_from_dict(d, name="folder_tank")) == ""
    d["geometry"]["fluid"][0]["pressure"] = 100.0
    assert "the blocks' pressure" in summation_start_note(scene_from_dict(d, name="folder_tank"))
    d["physics"]["density"] = "continuity"
    assert summation_start_note(scene_from_dict(d, name="folder_tank")) == ""


def test_a_summation_run_stopped_below_rho0_names_the_free_surface():
    """Summation density starts a free surface's particles at ~0.8 rho0 (the support cut there), and the density
    guard stops such a run at step 0: the line after it names the cause and the continuity density. Not for a
    particle above rho0, another guard, or continuity density."""
    from types import SimpleNamespace

    import numpy as np

    from sph.run import summation_surface_hint

    d = json.loads(json.dumps(TANK))
    d["physics"]["density"] = "summation"
    scene = scene_from_dict(d, name="folder_tank")
    rho0 = scene["fluid"]["rho0"]
    sim = SimpleNamespace(P=SimpleNamespace(ids=np.array([7, 3]), rho=np.array([rho0, 0.79 * rho0])))
    info = {"quantity": "density_error", "ids": [3]}
    hint = summation_surface_hint(scene, sim, info)
    assert "0.79 rho0" in hint and 'physics.density = "continuity"' in hint
    assert summation_surface_hint(scene, sim, dict(info, ids=[7])) == ""  # at rho0: not a cut support
    assert summation_surface_hint(scene, sim, dict(info, quantity="escape")) == ""
    d["physics"]["density"] = "continuity"
    assert summation_surface_hint(scene_from_dict(d, name="folder_tank"), sim, info) == ""


def test_output_files_get_the_umask_mode(tmp_path):
    """Outputs are written through a temporary file (mkstemp, mode 0600) and os.replace: the file ends with the
    mode open() would give it (0644 under umask 022), so others can read a shared runs folder."""
    import os

    from sph import io

    io.write_json(tmp_path / "a.json", {"x": 1})
    assert (tmp_path / "a.json").stat().st_mode & 0o777 == 0o666 & ~io.UMASK
    old = os.umask(0o022)
    os.umask(old)
    if old == 0o022:
        assert (tmp_path / "a.json").stat().st_mode & 0o777 == 0o644


def test_diagnostics_give_the_limit_that_governs_the_run(tmp_path):
    """At an output time the last step was shortened to land there (dt_limit "output"); dt_next and
    dt_next_limit give the step the state calls for and the limit that sets it (a new user found "output" on
    every row)."""
    from sph.timestep import LIMITS

    run_scene(_scene(), tmp_path, progress=False)
    d = pd.read_csv(tmp_path / "diagnostics.csv")
    assert (d["dt_limit"].iloc[1:] == "output").any()
    assert set(d["dt_next_limit"]) <= set(LIMITS) - {"output"}
    assert (d["dt_next"] > 0).all() and (d["dt_next"].iloc[1:] >= d["dt"].iloc[1:] * (1 - 1e-12)).any()


def test_a_paired_end_state_is_said(tmp_path, capsys):
    """The cubic spline at h = 1.5 dx pairs a tank's particles (73 % within dx/2 by t = 2 s, a new user's
    tank): summary.json gives the fraction and the run says so above 25 %. Checked cheaply: a tank at rest on
    its lattice (0), the note with the fraction stubbed at 0.5, and the fraction of a state where every fluid
    particle is put 0.1 dx from another (1)."""
    import numpy as np

    import sph.run

    summary, sim = run_scene(_scene(), tmp_path / "a", progress=False)
    assert summary["paired_fraction"] == 0.0  # a tank at rest on its lattice
    real = sph.run.paired_fraction
    try:
        sph.run.paired_fraction = lambda s: 0.5
        run_scene(_scene(), tmp_path / "b", progress=False)
    finally:
        sph.run.paired_fraction = real
    err = capsys.readouterr().err
    assert "50% of the fluid particles end with a neighbour closer than dx/2" in err
    P = sim.P
    f = np.flatnonzero(P.fl > 0)
    P.pos[:, f[1::2]] = P.pos[:, f[0::2][: f[1::2].size]] + 0.1 * sim.scene.dx
    assert abs(real(sim) - 1.0) < 1e-12


def test_a_paired_end_state_of_a_wendland_kernel_is_not_called_the_kernels_instability(tmp_path, capsys):
    """The note blamed "the kernel's pairing (tensile) instability" and added "the Wendland kernels are free of it"
    for a wendland_c2 run, which contradicts itself (a helper's probe: a dam break at h = 3 dx, 48 % paired, and an
    inviscid tank at rest gone unstable, 36 %): with a Wendland kernel the flow packed them. The B-splines keep the
    kernel's instability."""
    import sph.run

    real = sph.run.paired_fraction
    try:
        sph.run.paired_fraction = lambda s: 0.5
        run_scene(_scene(), tmp_path / "a", progress=False)
        wendland = capsys.readouterr().err
        d = json.loads(json.dumps(TANK))
        d["numerics"].update(kernel="cubic_spline", h_over_dx=1.5)
        run_scene(scene_from_dict(d, name="folder_tank"), tmp_path / "b", progress=False)
        cubic = capsys.readouterr().err
    finally:
        sph.run.paired_fraction = real
    assert "50% of the fluid particles end with a neighbour closer than dx/2" in wendland
    assert "free of it" not in wendland and "the kernel's pairing" not in wendland
    assert "wendland_c2 at h = 1.3 dx, a kernel free of the pairing instability" in wendland
    assert "the kernel's pairing (tensile) instability (cubic_spline at h = 1.5 dx)" in cubic


def test_a_start_past_the_density_rail_is_said(tmp_path, capsys):
    """A column whose hydrostatic start is already past max_density_error at this c0 stops at step 0 with no
    last_good.vtp; the run says that it is the start itself, and what sets it (a helper's probe: a 0.2 m column
    at c0 = 2, 0.234, said nothing more than the error and the particle)."""
    d = json.loads(json.dumps(TANK))
    d["physics"]["c0"] = 1.0  # |g| D / c0^2 = 0.98 for the 0.1 m column: Tait's rho/rho0 = 1.34
    summary, _ = run_scene(scene_from_dict(d, name="folder_tank"), tmp_path, progress=False)
    err = capsys.readouterr().err
    assert summary["status"] == "unstable" and summary["unstable"]["step"] == 0
    assert not (tmp_path / "last_good.vtp").exists()
    assert "the initial state itself is past numerics.max_density_error = 0.2" in err
    assert "|g| D / c0^2" in err and "raise physics.c0" in err


def test_json_outputs_are_standard_json(tmp_path):
    """A metric that could not be measured (NaN) was written as NaN, which JavaScript's JSON.parse refuses: it is
    null now (strict JSON), and read_json gives a metric's null back as NaN, as the results tables hold it."""
    import math

    from sph import io

    io.write_json(tmp_path / "s.json", {"metrics": {"m_a": float("nan"), "m_b": 1.5}, "x": [float("inf"), 2.0],
                                        "row": {"m_c": np.float64("nan")}, "name": None})
    text = (tmp_path / "s.json").read_text()
    assert "NaN" not in text and "Infinity" not in text
    json.loads(text, parse_constant=lambda c: pytest.fail(f"non-standard constant {c}"))
    d = io.read_json(tmp_path / "s.json")
    assert math.isnan(d["metrics"]["m_a"]) and d["metrics"]["m_b"] == 1.5 and math.isnan(d["row"]["m_c"])
    assert d["x"] == [None, 2.0] and d["name"] is None  # only metrics turn back into NaN


def test_output_and_analysis_times_that_differ_by_rounding_are_one_output(tmp_path):
    """poiseuille_2d's profile times (multiples of its 0.0225 s interval, as the analysis counts them) and its
    output times (k x interval) differ in the last bits at 0.1125 and 0.225 s: the run stopped at both, and wrote
    two diagnostics rows and two particle files at each (a new user's finding). One output per time now."""
    from pathlib import Path

    from sph.run import merge_times
    from sph.scene import load_scene
    from validation.analysis import run_analysed
    from validation.cases import analysis_for

    assert merge_times([0.0, 0.1125], [5 * 0.0225, 0.05], 1e-9) == [0.0, 0.05, 0.1125]
    assert 5 * 0.0225 != 0.1125
    scene = load_scene(Path(__file__).resolve().parents[1] / "cases" / "poiseuille_2d.toml",
                       {"numerics.resolution": 10.0})
    run_analysed(scene, tmp_path, analysis_for(scene), progress=False)
    t = pd.read_csv(tmp_path / "diagnostics.csv")["t"].to_numpy()
    assert len(t) == len(np.unique(np.round(t, 9))) and np.all(np.diff(t) > 1e-6)
    assert len(list((tmp_path / "particles").glob("*.vtp"))) == len(t)


def test_settings_the_models_do_not_read_are_named():
    from sph.run import unused_settings_note

    assert unused_settings_note(_scene()) == ""
    d = json.loads(json.dumps(TANK))
    d["physics"].update(viscosity="mueller_2003", viscosity_correction="second_moment", surface_offset=0.5)
    d["fluid"] = {"nu": 1e-6}
    note = unused_settings_note(scene_from_dict(d, name="folder_tank"))
    assert "physics.viscosity_correction" in note and "'mueller_2003'" in note and "physics.surface_offset" in note
    # density diffusion acts on the continuity equation only (sph.models: only_if): with summation density a
    # helper's cavity under fourtakas_2019 at delta = 0.5 was the run without it, bit for bit, and said nothing
    d = json.loads(json.dumps(TANK))
    d["physics"].update(density="summation", density_diffusion="fourtakas_2019")
    note = unused_settings_note(scene_from_dict(d, name="folder_tank"))
    assert "physics.density_diffusion (acts on density = \"continuity\" only, not 'summation')" in note


def test_a_folder_without_an_earlier_run_keeps_its_files(tmp_path):
    """Only a folder that holds an earlier run (its summary.json, diagnostics.csv, .pvd or checkpoint) has that
    run's files removed: a user's own probes.csv or particles/particles_0099.vtp in a fresh folder stays (a new
    user's probe: both were deleted)."""
    (tmp_path / "particles").mkdir()
    (tmp_path / "probes.csv").write_text("mine")
    (tmp_path / "particles" / "particles_0099.vtp").write_text("mine")
    run_scene(_scene(interval=0.005, surface=False), tmp_path, progress=False)
    assert (tmp_path / "probes.csv").read_text() == "mine"
    assert (tmp_path / "particles" / "particles_0099.vtp").read_text() == "mine"
    assert len(list((tmp_path / "particles").glob("particles_000*.vtp"))) == 3


def test_an_unstable_run_faster_than_a_tenth_of_c0_names_c0():
    """A run stopped by a guard rail whose fluid outran 0.1 c0 before it says so, with the rule c0 >= 10 |u|max
    (a new user's column at the default c0 = 10 m/s reached 3.55 m/s and stopped at 0.21 rho0 error, silent on
    c0); one that stayed below it gets no such line."""
    from sph.run import mach_hint

    s = _scene()
    assert mach_hint(s, [{"umax": 0.5}, {"umax": 1.4}]) == ""
    hint = mach_hint(s, [{"umax": 0.5}, {"umax": 3.0}, {"umax": float("nan")}])
    assert "0.20 of physics.c0 = 15 m/s" in hint and "10 times the fastest speed" in hint


def test_a_runs_own_particle_file_starts_a_run_from_its_fluid(tmp_path):
    """initial.file = a run's own particles_NNNN.vtp: its wall particles (tag 1) are left out, as the scene makes
    its own (they were read as fluid outside the domain: "258 particles outside the domain")."""
    import pyvista as pv

    from sph.initial import read_particle_file

    _, sim = run_scene(_scene(interval=0.005, surface=False), tmp_path / "a", progress=False)
    f = tmp_path / "a" / "particles" / "particles_0002.vtp"
    tag = np.asarray(pv.read(f).point_data["tag"])
    assert (tag != 0).any()
    pos, vel, rho, rows = read_particle_file(f, 2, rows=True)
    assert pos.shape[1] == sim.P.n_fluid == np.count_nonzero(tag == 0) and list(rows) == list(np.flatnonzero(tag == 0))
    d = json.loads(json.dumps(TANK))
    d["geometry"].pop("fluid")
    d["initial"] = {"file": str(f)}
    d["output"].update(interval=0.005, surface=False)
    summary, sim2 = run_scene(scene_from_dict(d, name="folder_tank"), tmp_path / "b", progress=False)
    assert summary["status"] == "ok" and sim2.P.n_fluid == sim.P.n_fluid


def test_the_analyses_series_end_at_t_end():
    """t_end between two output intervals: the analyses' times end with t_end, as the run's outputs do (series.csv
    stopped at the last multiple of the interval: a new user's t_end = 0.012 s at interval 0.005)."""
    from validation.cases import DamBreak

    d = json.loads(json.dumps(TANK))
    d["numerics"]["t_end"] = 0.012
    d["output"]["interval"] = 0.005
    assert DamBreak(scene_from_dict(d, name="folder_tank")).times() == [0.0, 0.005, 0.01, 0.012]


def test_the_progress_eta_leaves_out_the_compile():
    """The ETA is the rate since the first progress line: a first run's step 1 after a 32 s compile said
    "ETA 7333 s" for a run that ended a second later (a new user's first run)."""
    import io as _io
    from types import SimpleNamespace

    from sph.run import Progress

    out = _io.StringIO()
    p = Progress("x", stream=out)
    p.tty = True  # a line at every call
    p(SimpleNamespace(steps=1, t=0.0004, dt=4e-4, dt_limit="cfl"), 0.1, 32.0)
    p(SimpleNamespace(steps=126, t=0.0504, dt=4e-4, dt_limit="cfl"), 0.1, 33.0)
    first, second = out.getvalue().strip("\r ").split("\r")
    assert first.rstrip().endswith("ETA ...") and second.rstrip().endswith("ETA 1 s"), out.getvalue()


def test_sph_run_prints_standard_json(tmp_path, capsys):
    """The summary `sph run` prints is strict JSON, as summary.json is: a metric a short run cannot measure is
    null there (it printed NaN, which JSON.parse refuses)."""
    from pathlib import Path

    from sph.cli import main

    case = Path(__file__).resolve().parents[1] / "cases" / "dam_break_2d.toml"
    code = main(["run", str(case), "--set", "numerics.t_end=0.01", "--set", "numerics.resolution=10", "--out",
                 str(tmp_path / "r"), "--quiet"])
    text = capsys.readouterr().out
    printed = json.loads(text, parse_constant=lambda c: pytest.fail(f"non-standard constant {c}"))
    assert code == 0 and printed["status"] == "ok" and None in printed["metrics"].values(), text


def test_ctrl_c_while_an_output_is_written_gives_one_row_for_it(tmp_path, monkeypatch):
    """Ctrl-C while an output's files are written (after its diagnostics row): the interrupted state is that
    output's, and diagnostics.csv holds its row once (twice before: a new user's interrupted resume)."""
    from sph import io

    write_pvd, calls = io.write_pvd, []

    def interrupted_pvd(path, series):
        calls.append(path)
        if len(calls) == 3:
            raise KeyboardInterrupt
        write_pvd(path, series)

    monkeypatch.setattr(io, "write_pvd", interrupted_pvd)
    with pytest.raises(KeyboardInterrupt):
        run_scene(_scene(surface=False), tmp_path, progress=False)
    d = pd.read_csv(tmp_path / "diagnostics.csv")
    assert len(d) == 3 and d["step"].is_unique, d


def test_more_threads_than_the_process_has_are_said(tmp_path, capsys):
    """numerics.threads above the process's Numba threads runs on those, and says so (it was silent)."""
    import numba

    n = numba.config.NUMBA_NUM_THREADS
    d = json.loads(json.dumps(TANK))
    d["numerics"]["threads"] = n + 62
    d["output"].update(interval=0.005, surface=False)
    summary, _ = run_scene(scene_from_dict(d, name="folder_tank"), tmp_path, progress=False)
    assert summary["threads"] == n
    assert f"numerics.threads = {n + 62}, but this process has {n}" in capsys.readouterr().err


def test_artificial_viscosity_beside_a_moving_wall_is_said():
    """The artificial viscosity sees a moving wall at rest (cases/README: keep it 0 there): a scene with both
    gets a note naming the face; one at rest or with alpha = 0 none."""
    from sph.run import moving_wall_viscosity_note

    d = json.loads(json.dumps(TANK))
    assert moving_wall_viscosity_note(scene_from_dict(d, name="folder_tank")) == ""
    d["geometry"]["walls"] = ["x-", "x+", "y-", "y+"]
    d["geometry"]["wall_velocity"] = {"y+": [1.0, 0.0]}
    d["geometry"]["domain_max"] = [0.2, 0.1]
    note = moving_wall_viscosity_note(scene_from_dict(d, name="folder_tank"))
    assert "artificial_viscosity = 0.02 beside the moving wall face y+" in note
    d["physics"]["artificial_viscosity"] = 0.0
    assert moving_wall_viscosity_note(scene_from_dict(d, name="folder_tank")) == ""
    # a moving obstacle's wall too (a helper's probe: a rotating disc with alpha = 0.5, no note)
    d = json.loads(json.dumps(TANK))
    d["geometry"]["obstacles"] = [{"kind": "ellipse", "center": [0.1, 0.05], "semi_axes": [0.02, 0.02],
                                   "angular_velocity": 10.0}]
    note = moving_wall_viscosity_note(scene_from_dict(d, name="folder_tank"))
    assert "artificial_viscosity = 0.02 beside the moving wall obstacles[0]" in note


def test_still_water_around_an_obstacle_is_said():
    """Water at rest under gravity around an obstacle at h < 2 dx gets a note (the spurious circulation of
    cases/README.md's tank at rest); at h = 2 dx, without the obstacle, or with the block moving, none."""
    from sph.run import still_water_note

    d = json.loads(json.dumps(TANK))
    assert still_water_note(scene_from_dict(d, name="folder_tank")) == ""
    d["geometry"]["obstacles"] = [{"kind": "box", "min": [0.08, 0.0], "max": [0.12, 0.04]}]
    note = still_water_note(scene_from_dict(d, name="folder_tank"))
    assert "water at rest around obstacles at numerics.h_over_dx = 1.3" in note and "h_over_dx = 2.0 holds it" in note
    d["numerics"]["h_over_dx"] = 2.0
    assert still_water_note(scene_from_dict(d, name="folder_tank")) == ""
    d["numerics"]["h_over_dx"] = 1.3
    d["geometry"]["fluid"][0]["velocity"] = [0.5, 0.0]
    assert still_water_note(scene_from_dict(d, name="folder_tank")) == ""


def test_a_running_run_keeps_its_tables_up_to_date(tmp_path, monkeypatch):
    """diagnostics.csv is rewritten at an output every TABLES_EVERY_S of wall time while the run goes (0 here: at
    each one), so a long run's table can be read while it runs and one killed outright keeps it (a helper's read
    of the code: they were written at the end only); the end's table is the whole one."""
    import sph.run

    monkeypatch.setattr(sph.run, "TABLES_EVERY_S", 0.0)
    seen = []

    def look(sim):
        f = tmp_path / "diagnostics.csv"
        seen.append(len(pd.read_csv(f)) if f.exists() else 0)

    summary, _ = run_scene(_scene(interval=0.002, surface=False), tmp_path, progress=False, on_step=look)
    assert summary["status"] == "ok"
    rows = len(pd.read_csv(tmp_path / "diagnostics.csv"))
    assert rows == 6 and 0 < max(seen) < rows and seen == sorted(seen)


def test_compile_time_counts_the_time_loops_first_call(tmp_path, monkeypatch):
    """compile_time_s holds the first call of the compiled time loop (its compile or cache load) beside the first
    evaluation's: a new user's first run said 41.6 s of compile in 64.3 s where the step's compile took 6-22 s
    more, so particle_steps_per_s was 17-65x too low."""
    import time as _time

    from sph.integrate import Simulation

    sim = Simulation(_scene(interval=0.005, surface=False))
    advance = sim.stepper.advance
    calls = []

    def slow_first(*a, **k):  # stands in for a first call that compiles
        if not calls:
            _time.sleep(0.3)
        calls.append(1)
        return advance(*a, **k)

    monkeypatch.setattr(sim.stepper, "advance", slow_first)
    summary, _ = run_scene(sim.scene, tmp_path, progress=False, sim=sim)
    assert len(calls) > 1 and summary["compile_time_s"] >= 0.3
    assert summary["particle_steps_per_s"] == pytest.approx(
        summary["n_fluid"] * summary["steps"] / (summary["wall_time_s"] - summary["compile_time_s"]))
