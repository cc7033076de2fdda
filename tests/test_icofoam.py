"""icoFoam references of the single-phase cases (validation/openfoam/icofoam.py: cavity, Couette, Taylor-Green):
the case generated from the scene (no OpenFOAM needed), then short real runs (skipped loudly without OpenFOAM)."""
import math
from pathlib import Path

import numpy as np
import pytest

from sph.scene import load_scene
from validation import openfoam as of
from validation.openfoam.case import CaseError
from validation.openfoam.icofoam import plan_icofoam, write_icofoam_case

CASES = Path(__file__).resolve().parents[1] / "cases"


def scene(name, res, **over):
    return load_scene(CASES / f"{name}.toml", {"numerics.resolution": float(res), **over})


@pytest.fixture(scope="module")
def openfoam():
    ok, reason = of.available()
    if not ok:
        pytest.skip(f"OpenFOAM not usable, icoFoam references not checked: {reason}")
    return reason


def test_cavity_case_from_the_scene(tmp_path):
    """Four walls, the lid fixedValue at its wall_velocity, the others noSlip; deltaT the smaller of Courant
    0.5 on the lid and the output interval / 100."""
    from foamlib import FoamFieldFile

    plan = write_icofoam_case(scene("cavity_2d", 20), 20, tmp_path)
    assert plan["grid"].shape == (20, 20, 1) and plan["faces"]["y+"][0] == "moving"
    assert abs(plan["dt"] - min(0.5 * (1.0 / 20) / 1.0, plan["interval"] / 100)) < 1e-12
    u = FoamFieldFile(tmp_path / "0" / "U").boundary_field
    assert u["yMax"]["type"] == "fixedValue" and list(u["yMax"]["value"]) == [1.0, 0.0, 0.0]
    assert u["yMin"]["type"] == u["xMin"]["type"] == u["xMax"]["type"] == "noSlip"
    assert u["frontAndBack"]["type"] == "empty"


def test_couette_case_is_periodic_and_fine_in_time(tmp_path):
    plan = plan_icofoam(scene("couette_2d", 20), 20)
    assert plan["faces"]["x-"][0] == plan["faces"]["x+"][0] == "cyclic"
    steps = plan["interval"] / plan["dt"]
    assert abs(steps - round(steps)) < 1e-9 and steps >= 100  # the Euler step resolves the early profiles


def test_open_domain_is_refused():
    with pytest.raises(CaseError, match="open"):
        plan_icofoam(scene("cavity_2d", 20, **{"geometry.walls": ["x-", "x+", "y+"]}), 20)


def test_taylor_green_case_is_doubly_periodic_and_starts_from_the_vortex(tmp_path):
    """Every face cyclic, no wall; U and p/rho0 at the cell centres are Taylor & Green's u = U sin kx cos ky,
    v = -U cos kx sin ky, p/rho0 = U^2/4 (cos 2kx + cos 2ky); deltaT from Courant 0.5 on U, a whole number of
    steps per output; the pressure level fixed at a cell (the box is closed)."""
    from foamlib import FoamFieldFile, FoamFile

    sc = scene("taylor_green_2d", 16)
    plan = write_icofoam_case(sc, 16, tmp_path)
    assert plan["kind"] == "taylor_green" and plan["grid"].shape == (16, 16, 1)
    assert {r for r, _ in plan["faces"].values()} == {"cyclic"}
    patches = dict(FoamFile(tmp_path / "system" / "blockMeshDict")["boundary"])  # [(name, dict), ...]
    assert {n: patches[n]["neighbourPatch"] for n in ("xMin", "xMax", "yMin", "yMax")} == \
        {"xMin": "xMax", "xMax": "xMin", "yMin": "yMax", "yMax": "yMin"}
    assert patches["frontAndBack"]["type"] == "empty"
    U, k = sc["initial"]["U"], 2 * math.pi / (sc["geometry"]["domain_max"][0] - sc["geometry"]["domain_min"][0])
    dx = 1.0 / 16
    steps = plan["interval"] / plan["dt"]
    assert plan["dt"] <= 0.5 * dx / U + 1e-15 and abs(steps - round(steps)) < 1e-9
    u_file, p_file = FoamFieldFile(tmp_path / "0" / "U"), FoamFieldFile(tmp_path / "0" / "p")
    assert all(u_file.boundary_field[n]["type"] == "cyclic" for n in ("xMin", "xMax", "yMin", "yMax"))
    u0, p0 = np.asarray(u_file.internal_field), np.asarray(p_file.internal_field)
    for i, j in ((0, 0), (3, 11), (15, 7)):  # blockMesh's cell order: x fastest
        x, y = (i + 0.5) * dx, (j + 0.5) * dx
        c = i + 16 * j
        assert u0[c] == pytest.approx([U * math.sin(k * x) * math.cos(k * y), -U * math.cos(k * x) * math.sin(k * y), 0.0],
                                      abs=1e-12)
        assert p0[c] == pytest.approx(0.25 * U**2 * (math.cos(2 * k * x) + math.cos(2 * k * y)), abs=1e-12)
    assert FoamFile(tmp_path / "system" / "fvSolution")["PISO"]["pRefCell"] == 0


def test_taylor_green_cache_key_has_the_initial_field():
    """The vortex's key reads [initial] (U, wavenumber); the wall-driven cases' keys do not (they stay as they were)."""
    from validation.openfoam.icofoam import key_options

    base, faster = scene("taylor_green_2d", 16), scene("taylor_green_2d", 16, **{"initial.U": 2.0})
    assert key_options(base) != key_options(faster)
    assert "initial" not in key_options(scene("cavity_2d", 20))
    sd = base.to_dict()
    assert of.cache_key(sd, 16, "v", key_options(base)) != of.cache_key(faster.to_dict(), 16, "v", key_options(faster))


@pytest.mark.parametrize("over,match", [({"geometry.periodic": [True, False], "geometry.walls": ["y-", "y+"]}, "periodic"),
                                        ({"initial.field": "uniform"}, "taylor_green"),
                                        ({"initial.wavenumber": 5.0}, "wavenumber"),
                                        ({"initial.U": 0.0}, "initial.U")])
def test_taylor_green_refuses_what_the_periodic_box_cannot_hold(over, match):
    with pytest.raises(CaseError, match=match):
        plan_icofoam(scene("taylor_green_2d", 16, **over), 16)


@pytest.mark.openfoam
def test_taylor_green_icofoam_decays_at_the_exact_rate(openfoam, tmp_path):
    """icoFoam's vortex on 16 x 16 cells (5000 steps, ~3 s): amplitude, max speed and energy decay within 3 % of
    2 nu k^2 (energy 4 nu k^2). The bound: at 16 cells the central Laplacian's truncation (k dx)^2/12 alone is
    1.3 % (measured +0.95 / +0.46 / -0.047 / -0.042 % at 16 / 25 / 50 / 100); a wrong nu, initial field or patch
    (a wall stops the vortex at the box's faces) is tens of percent. The amplitude at t = 0 is U exactly (the
    projection of the exact mode on itself)."""
    import pandas as pd

    row = of.run_icofoam(CASES / "taylor_green_2d.toml", 16, out_root=tmp_path, progress=False)
    assert row["status"] == "ok", row["status_reason"]
    assert row["solver"] == "icofoam"
    for k in ("m_decay_amplitude_rel_err", "m_decay_umax_rel_err", "m_decay_ekin_rel_err"):
        assert abs(row[k]) < 0.03, (k, row[k])
    series = pd.read_csv(Path(row["run_dir"]) / "series.csv")
    assert {"t", "amplitude", "amplitude_ref", "umax", "umax_ref", "ekin", "ekin_ref"} <= set(series.columns)
    # 1e-7: VTK's OpenFOAM reader (validation.openfoam.extract.read_fields) reads the fields as float32
    assert series["t"].iloc[0] == 0.0 and series["amplitude"].iloc[0] == pytest.approx(1.0, abs=1e-7)
    assert len(series) == 51  # every output interval of the scene, t = 0 included


@pytest.mark.openfoam
def test_couette_icofoam(openfoam, tmp_path):
    """icoFoam's Couette start-up at 20 cells: within the SPH gate's 0.5 % of the wall speed at every probe
    time (measured 0.22 % at t = 0.0225 s, the implicit Euler step's first-order error; 8e-7 steady)."""
    row = of.run_icofoam(CASES / "couette_2d.toml", 20, out_root=tmp_path, progress=False)
    assert row["status"] == "ok", row["status_reason"]
    assert row["solver"] == "icofoam"
    for k in ("m_l2_t0_0225", "m_l2_t0_045", "m_l2_t0_1125", "m_l2_t0_225", "m_l2_steady"):
        assert row[k] < 0.005, (k, row[k])


@pytest.mark.openfoam
@pytest.mark.slow
@pytest.mark.accuracy
def test_cavity_icofoam_matches_ghia(openfoam):
    """OpenFOAM's own first tutorial at Re 100 on 50 x 50 cells: the reference pipeline (case, extraction,
    Ghia's table) within 1 % of the lid speed (measured 0.33 %)."""
    row = of.run_icofoam(CASES / "cavity_2d.toml", 50, progress=False)
    assert row["status"] == "ok", row["status_reason"]
    assert row["m_centreline_rms"] < 0.01


def test_the_interfoam_recipes_refuse_a_scene_with_obstacles():
    """The interFoam recipes mesh the domain's box: an obstacle would be left out without a word (a new user's
    dam break with a box in it was meshed as one hex over the domain), so such a scene is refused."""
    from validation.openfoam.case import case_kind

    assert case_kind(scene("dam_break_2d", 10)) == "dam_break"
    s = scene("dam_break_2d", 10, **{"geometry.obstacles": [{"kind": "box", "min": [0.2, 0.0], "max": [0.22, 0.02]}]})
    with pytest.raises(CaseError, match="obstacles"):
        case_kind(s)
    with pytest.raises(CaseError, match="no interFoam recipe"):
        case_kind(scene("cavity_2d", 10))
