"""interFoam reference runs: case generation (fast, no OpenFOAM needed) and short real runs (skip loudly
when OpenFOAM is missing)."""
import json
import math
from pathlib import Path

import numpy as np
import pytest

from sph.scene import load_scene
from validation import openfoam as of
from validation import analytic, metrics
from validation.openfoam import extract
from validation.openfoam.grid import alpha_field, build_grid, fluid_volume

ROOT = Path(__file__).resolve().parents[1]
CASES = ROOT / "cases"


def scene(name, res):
    return load_scene(CASES / f"{name}.toml", {"numerics.resolution": float(res)})


@pytest.fixture(scope="module")
def openfoam():
    ok, reason = of.available()
    if not ok:
        pytest.skip(f"OpenFOAM interFoam not usable: {reason}")
    return reason


# ------------------------------------------------------------------------------------ no OpenFOAM
@pytest.mark.parametrize("res", [4, 6.5, 10])
def test_alpha_ellipse_area_2d(res):
    s = scene("droplet_2d", 15)
    b = s["geometry"]["fluid"][0]
    R = s["case"]["length_scale"]
    g = build_grid(s["geometry"]["domain_min"], s["geometry"]["domain_max"], R / res, 2)
    alpha = alpha_field(g, [b], samples=8)
    area = math.pi * b["semi_axes"][0] * b["semi_axes"][1]
    assert alpha.min() >= 0 and alpha.max() <= 1
    assert abs(fluid_volume(g, alpha) / area - 1) < 0.01


def test_alpha_ellipsoid_volume_3d_octant():
    s = scene("droplet_3d", 10)
    plan = of.plan_case(s, 5)                      # octant with symmetry planes, 5 cells per R
    a, b, c = s["geometry"]["fluid"][0]["semi_axes"]
    assert plan["symmetry_axes"] == [0, 1, 2]
    assert abs(8 * fluid_volume(plan["grid"], plan["alpha"]) / (4 / 3 * math.pi * a * b * c) - 1) < 0.01


def test_alpha_box_exact_and_edges_on_faces():
    s = scene("dam_break_2d", 20)
    a = s["case"]["length_scale"]
    for res in (10, 7.3):                          # 7.3: edges still fall on faces (section split)
        plan = of.plan_case(s, res)
        g = plan["grid"]
        assert abs(fluid_volume(g, plan["alpha"]) - 2 * a * a) < 1e-12
        for ax, edge in ((0, a), (1, 2 * a)):
            assert np.min(np.abs(g.lines[ax] - edge)) < 1e-12
        assert set(np.unique(plan["alpha"])) <= {0.0, 1.0}


def test_patch_roles():
    db = of.plan_case(scene("dam_break_2d", 10), 10)
    assert db["roles"] == {"x-": "wall", "x+": "wall", "y-": "wall", "y+": "atmosphere"}
    assert db["grid"].shape == (60, 40, 1) and not db["closed"]  # 6a x 4a at 10 cells per a
    po = of.plan_case(scene("poiseuille_2d", 10), 10)
    assert po["roles"]["x-"] == po["roles"]["x+"] == "cyclic" and po["closed"]
    assert np.all(po["alpha"] == 1.0) and po["body_force"] == [2e-4, 0.0, 0.0]
    dr = of.plan_case(scene("droplet_2d", 10), 10)
    assert dr["roles"]["x-"] == dr["roles"]["y-"] == "symmetry" and dr["grid"].shape == (25, 25, 1)


def test_cache_key():
    d = scene("dam_break_2d", 10).to_dict()
    k10 = of.cache_key(d, 10, "v1912")
    assert k10 == of.cache_key(scene("dam_break_2d", 10).to_dict(), 10, "v1912")     # stable
    assert k10 != of.cache_key(scene("dam_break_2d", 20).to_dict(), 20, "v1912")     # resolution
    assert k10 != of.cache_key(d, 20, "v1912")
    assert k10 != of.cache_key(d, 10, "v2306")                                       # OpenFOAM
    d2 = scene("dam_break_2d", 10).to_dict()
    d2["fluid"]["nu"] = 2e-6
    assert k10 != of.cache_key(d2, 10, "v1912")                                      # scene
    d3 = scene("dam_break_2d", 10).to_dict()
    d3["numerics"]["kernel"], d3["physics"]["c0"] = "cubic_spline", 20.0             # SPH-only keys
    assert k10 == of.cache_key(d3, 10, "v1912")
    d3["output"]["interval"] = 0.01
    assert k10 != of.cache_key(d3, 10, "v1912")
    assert k10 != of.cache_key(d, 10, "v1912", {"symmetric": False})


def test_extraction_helpers():
    x = np.array([0.5, 1.5, 2.5, 3.5])
    assert extract.last_crossing(x, np.array([1, 1, 0, 0.0])) == pytest.approx(2.0)
    assert extract.last_crossing(x, np.array([1, 0, 1, 0.0])) == pytest.approx(3.0)    # largest x
    assert extract.last_crossing(x, np.array([1, 1, 1, 1.0]), hi=4.0) == 4.0
    t = np.linspace(0, 1.6, 321)
    y = metrics.damped_cosine(t, 0.01, 5e-4, 0.8, 19.0, 0.1)
    fit = metrics.fit_damped_cosine(t, y, 20.5, 0.4)
    assert fit["omega"] == pytest.approx(19.0, rel=1e-6) and fit["beta"] == pytest.approx(0.8, rel=1e-5)
    yy = np.linspace(0, 1e-3, 11)
    assert np.abs(analytic.poiseuille_u(yy, 0.0, 2e-4, 1e-6, 1e-3)).max() < 1e-3 * 2.5e-5
    steady = 2e-4 / 2e-6 * yy * (1e-3 - yy)
    assert np.allclose(analytic.poiseuille_u(yy, 50.0, 2e-4, 1e-6, 1e-3), steady, atol=1e-12)


def test_failure_detection_in_logs(tmp_path):
    from validation.openfoam.runner import FoamRunError, check_log

    ok = tmp_path / "log.ok"
    ok.write_text("Time = 0.1\nCourant Number mean: 0.01 max: 0.2\nEnd\n")
    check_log(ok, solver=True)
    for name, text, what in [("log.fatal", "Time = 0.1\n--> FOAM FATAL ERROR:\nbad\n", "FOAM FATAL"),
                             ("log.nan", "Time = 0.1\nCourant Number mean: nan max: -nan\n", "NaN")]:
        (tmp_path / name).write_text(text)
        with pytest.raises(FoamRunError, match=what):
            check_log(tmp_path / name, solver=True)


def test_main_foam_bad_input(capsys):
    assert of.main_foam(["no/such/scene.toml", "--resolution", "10"]) == 2
    assert "not found" in capsys.readouterr().err
    assert of.main_foam([str(CASES / "dam_break_2d.toml"), "--resolution", "-1"]) == 2
    assert of.main_foam([str(CASES / "dam_break_2d.toml"), "--resolution", "10", "--np", "0"]) == 2
    assert of.main_foam([str(CASES / "dam_break_2d.toml")]) == 2          # --resolution missing


# ------------------------------------------------------------------------------------ with OpenFOAM
@pytest.mark.openfoam
def test_dam_break_coarse_matches_finer(openfoam, tmp_path):
    """a = 10 cells (run every time) vs a = 20 cells (cached under runs/openfoam): Z(T = 2) within 0.1."""
    path = CASES / "dam_break_2d.toml"
    coarse = of.run_interfoam(path, 10, out_root=tmp_path, force=True, progress=False)
    assert coarse["status"] == "ok", coarse["status_reason"]
    assert coarse["n"] == 2400 and coarse["steps"] > 50 and coarse["solver"] == "interfoam"
    fine = of.run_interfoam(path, 20, progress=False)
    assert fine["status"] == "ok", fine["status_reason"]
    z = {}
    for row in (coarse, fine):
        import pandas as pd

        s = pd.read_csv(Path(row["run_dir"]) / "series.csv")
        assert list(s.columns) == ["t", "T", "Z", "tau", "H"] and s["Z"].iloc[0] == pytest.approx(1.0)
        z[row["resolution"]] = float(np.interp(2.0, s["T"], s["Z"]))
    assert abs(z[10.0] - z[20.0]) < 0.1, z
    # against Martin & Moyce after one fitted time shift (the experiment's release is not instantaneous)
    assert coarse["m_front_rms_shifted"] < 0.1 and abs(coarse["m_front_shift"]) <= 0.3
    assert coarse["m_height_rms"] < 0.05
    run_dir = Path(coarse["run_dir"])
    prov = json.loads((run_dir / "provenance.json").read_text())
    assert prov["mesh_cells"] == 2400 and any("interFoam" in c for c in prov["commands"])
    assert json.loads((run_dir / "summary.json").read_text())["scene"]["case"]["name"] == "dam_break_2d"
    again = of.run_interfoam(path, 10, out_root=tmp_path, progress=False)        # cached: no rerun
    assert again["run_key"] == coarse["run_key"] and again["timestamp"] == coarse["timestamp"]


@pytest.mark.openfoam
def test_failed_tool_is_reported(openfoam, tmp_path):
    from validation.openfoam.runner import FoamRunError, run_case

    (tmp_path / "system").mkdir()                  # no blockMeshDict: blockMesh must fail loudly
    with pytest.raises(FoamRunError) as e:
        run_case(tmp_path, 0.1, progress=False)
    assert "blockMesh" in e.value.reason and e.value.tail


@pytest.mark.openfoam
def test_poiseuille_body_force_source(openfoam, tmp_path):
    """The fvOptions momentum source drives the channel: steady error ~ (dx/L)^2 = 1 % at 10 cells."""
    row = of.run_interfoam(CASES / "poiseuille_2d.toml", 10, out_root=tmp_path, progress=False)
    assert row["status"] == "ok", row["status_reason"]
    assert row["m_l2_steady"] < 0.015 and row["m_linf_t0_0225"] < 0.02


@pytest.mark.openfoam
@pytest.mark.slow
@pytest.mark.accuracy
def test_droplet_2d_period(openfoam):
    """interFoam's 2D drop oscillates about 15 % slower than Lamb (weak reference for surface tension)."""
    row = of.run_interfoam(CASES / "droplet_2d.toml", 10, progress=False)
    assert row["status"] == "ok", row["status_reason"]
    assert 0.05 < row["m_period_rel_err"] < 0.25


# ------------------------------------------------------------------------------------ pressure probes
def test_impact_case_has_probes_function_object(tmp_path):
    """The impact scene's wall sensors become a `probes` function object on p, each point moved just inside
    its wall-adjacent cell; the step is capped at output.probe_interval; a scene without probes has none."""
    from foamlib import FoamFile

    s = scene("dam_break_impact_2d", 20)
    plan = of.write_case(s, 20, tmp_path / "impact")
    cd = FoamFile(tmp_path / "impact" / "system" / "controlDict")
    fo = cd["functions"]["probes"]
    assert fo["type"] == "probes" and list(fo["fields"]) == ["p"] and fo["writeControl"] == "timeStep"
    assert "libsampling.so" in str(fo["libs"])
    assert cd["maxDeltaT"] == pytest.approx(s["output"]["probe_interval"])
    x_lines = plan["grid"].lines[0]
    sensors = [p for p in s["output"]["probes"] if p["kind"] == "pressure"]
    locs = np.asarray(fo["probeLocations"], dtype=float)
    assert locs.shape == (len(sensors), 3)
    for (x, y, z), p in zip(locs, sensors):
        assert p["point"][0] == x_lines[-1]                    # the scene's point is on the x+ wall face
        assert x_lines[-2] < x < x_lines[-1]                   # the probe: inside the last cell column
        assert x_lines[-1] - x < 0.05 * (x_lines[-1] - x_lines[-2])   # just inside
        assert y == p["point"][1] and z == 0.0
    of.write_case(scene("dam_break_2d", 10), 10, tmp_path / "plain")
    assert "functions" not in FoamFile(tmp_path / "plain" / "system" / "controlDict")


def test_probe_cache_key_only_for_scenes_with_probes():
    """Scenes without probes keep their cache keys; an impact scene's key follows its probes."""
    d = scene("dam_break_2d", 10).to_dict()
    assert "validation" not in of.foam_relevant(d) and "probes" not in of.foam_relevant(d)["output"]
    imp = scene("dam_break_impact_2d", 20).to_dict()
    k = of.cache_key(imp, 20, "v1912")
    imp["output"]["probes"][0]["point"] = [1.61, 0.004]
    assert of.cache_key(imp, 20, "v1912") != k


def test_read_probe_record(tmp_path):
    from validation.openfoam.probes import PROBES_DIR, read_probes

    d = tmp_path / PROBES_DIR
    d.mkdir(parents=True)
    (d / "p").write_text("# Probe 0 (1.6 0.003 0)\n# Probe 1 (1.6 0.03 0)\n#  Probe 0 1\n#  Time\n"
                         "0.001 10.0 5.0\n0.002 20.0 7.5\n0.002 21.0 8.0\n0.003 30.0 9.0\n")
    f = read_probes(tmp_path, ["sensor_1", "sensor_3"])
    assert list(f.columns) == ["t", "sensor_1", "sensor_3"]
    assert f["t"].tolist() == [0.001, 0.002, 0.003] and f["sensor_1"].tolist() == [10.0, 21.0, 30.0]
    with pytest.raises(RuntimeError, match="columns"):
        read_probes(tmp_path, ["sensor_1"])


@pytest.mark.openfoam
def test_probes_in_a_tank_at_rest(openfoam, tmp_path):
    """interFoam's wall probes on p read rho g depth within 1 % in a tank at rest (points at cell centres,
    which is what a probe returns): p, not p_rgh, and the wall-face inset land in the right cells."""
    from validation.openfoam.probes import read_probes
    from validation.openfoam.runner import run_case

    depth, dx = 0.2, 0.02
    (tmp_path / "dam_break_probe_tank.toml").write_text(f"""
[case]
name = "dam_break_probe_tank"
dim = 2
length_scale = 0.2
[geometry]
domain_min = [0.0, 0.0]
domain_max = [0.4, 0.3]
walls = ["x-", "x+", "y-"]
[[geometry.fluid]]
kind = "box"
min = [0.0, 0.0]
max = [0.4, {depth}]
[physics]
gravity = [0.0, -9.81]
[numerics]
t_end = 0.02
[output]
interval = 0.01
probe_interval = 0.002
[[output.probes]]
name = "right"
kind = "pressure"
point = [0.4, 0.05]
[[output.probes]]
name = "left"
kind = "pressure"
point = [0.0, 0.13]
""")
    s = load_scene(tmp_path / "dam_break_probe_tank.toml", {"numerics.resolution": 0.2 / dx})
    case = tmp_path / "case"
    plan = of.write_case(s, 0.2 / dx, case)
    run_case(case, plan["t_end"], progress=False)
    f = read_probes(case, ["right", "left"])
    assert len(f) >= 10 and f["t"].iloc[-1] == pytest.approx(plan["t_end"])
    for name, y in (("right", 0.05), ("left", 0.13)):
        p_ref = 1000.0 * 9.81 * (depth - y)
        assert np.abs(f[name].iloc[-5:] / p_ref - 1).max() <= 0.01, (name, f[name].tolist(), p_ref)


@pytest.mark.openfoam
def test_impact_scene_coarse_run(openfoam, tmp_path):
    """The Lobovsky scene at 5 cells per H (540 cells, ~12 s) through run_interfoam: probes.csv in SPH's
    format, the impact table and its metrics, a record about as dense as output.probe_interval, and the
    wall wetted from the floor up (sensor 1 before sensor 4)."""
    import pandas as pd

    path = CASES / "dam_break_impact_2d.toml"
    row = of.run_interfoam(path, 5, out_root=tmp_path, progress=False)
    assert row["status"] == "ok", row["status_reason"]
    s = scene("dam_break_impact_2d", 5)
    run_dir = Path(row["run_dir"])
    raw = pd.read_csv(run_dir / "probes.csv")
    assert list(raw.columns) == ["t"] + [p["name"] for p in s["output"]["probes"]]
    # OpenFOAM may stretch a step slightly to land on a write time (Time::adjustDeltaT): 1 % over the cap
    assert np.diff(raw["t"]).max() <= s["output"]["probe_interval"] * 1.01
    series = pd.read_csv(run_dir / "series.csv")
    assert list(series.columns) == ["t", "t_nd", "p_1", "p_3", "p_4"]
    for q in ("time", "peak", "impulse"):
        assert math.isfinite(row[f"m_impact_{q}_s1"]) and f"m_impact_{q}_rel_err_s1" in row
    # wetted from the floor up: each sensor's first p > 0.05 rho g H (at 5 cells per H with the scene's slip walls
    # sensor 4 peaks at ~0.35 rho g H, below the impact level 0.5 of m_impact_time_s4, so that may be None)
    wet = [series["t_nd"][series[f"p_{k}"] > 0.05].min() for k in (1, 4)]
    assert math.isfinite(wet[1]) and wet[0] < wet[1]


def test_solver_end_within_half_a_step():
    """OpenFOAM stops once t >= t_end - deltaT/2: a run whose adjustable step misses t_end by less than half
    its last step has reached the end; one that stopped earlier has not."""
    from validation.openfoam.runner import reached_end

    log = "deltaT = 0.0001931547829\nTime = 0.5499559513\n\nEnd\n"
    assert reached_end(log, 0.55) and reached_end("Time = 0.7\nEnd\n", 0.7)
    assert not reached_end(log, 0.5502) and not reached_end("Time = 0.69\n", 0.7)
