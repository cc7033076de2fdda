"""An analysis refuses a scene its reference does not describe (a new user's probe: an a x a column and one against
the far wall compared with Martin & Moyce's a x 2a, a channel whose length_scale is its half-width, a drop at rest
measured on a dam break, interFoam's oscillating-drop recipe on a drop at rest: meaningless metrics, status ok).
The refusal reads like the other scene errors, `FILE: [validation] analysis = "NAME": ...`, and `sph run` /
`sph foam` exit 2 with nothing written. Scenes built here; no run goes past its first particle build."""
import copy
from pathlib import Path

import pytest

from sph.cli import main
from sph.scene import SceneError, load_scene, scene_from_dict
from validation.cases import analysis_for

REPO = Path(__file__).resolve().parents[1]
CASES = REPO / "cases"
SHIPPED = sorted([*CASES.glob("*.toml"), *(CASES / "peers").glob("*.toml")])
SHIPPED = [p for p in SHIPPED if not p.name.endswith(".gates.toml")]

A = 0.05715  # Martin & Moyce's a, m
DAM = {
    "case": {"name": "column", "dim": 2, "length_scale": A},
    "geometry": {"domain_min": [0.0, 0.0], "domain_max": [6 * A, 4 * A], "walls": ["x-", "x+", "y-"],
                 "fluid": [{"kind": "box", "min": [0.0, 0.0], "max": [A, 2 * A]}]},
    "physics": {"c0": 15.0, "artificial_viscosity": 0.02, "gravity": [0.0, -9.81]},
    "numerics": {"resolution": 10.0, "t_end": 0.05},
    "validation": {"analysis": "dam_break"},
}


def _dam(**edit):
    """DAM with `edit` {"section.key": value} applied (geometry.fluid: the list)."""
    d = copy.deepcopy(DAM)
    for k, v in edit.items():
        sec, key = k.split(".", 1)
        d[sec][key] = v
    return d


def _refused(d, name, *words, path="<dict>"):
    """analysis_for(scene_from_dict(d)) raises a SceneError starting `path: [validation] analysis = "name": `
    and naming each of `words`; returns its message."""
    with pytest.raises(SceneError) as e:
        analysis_for(scene_from_dict(d, name=path))
    msg = str(e.value)
    assert msg.startswith(f'{path}: [validation] analysis = "{name}": '), msg
    for w in words:
        assert w in msg, (w, msg)
    assert "\n" not in msg
    return msg


@pytest.mark.parametrize("path", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_every_shipped_scene_fits_its_analysis(path):
    scene = load_scene(path)
    if scene["validation"]["analysis"] != "none":
        assert analysis_for(scene) is not None


def test_dam_break_scenes_that_fit():
    assert analysis_for(scene_from_dict(DAM)) is not None
    # within a particle spacing: PySPH's 1 m x 2 m column is 34 x 67 particles of 0.03 m, 1.02 x 2.01 m
    dx = A / 10
    assert analysis_for(scene_from_dict(_dam(**{"geometry.fluid": [
        {"kind": "box", "min": [0.0, 0.0], "max": [A + 0.9 * dx, 2 * A - 0.9 * dx]}]}))) is not None
    # 3D: x along the bed, the depth y across the tank, gravity along -z (cases/dam_break_3d.toml)
    d3 = _dam(**{"case.dim": 3, "geometry.domain_min": [0.0, 0.0, 0.0], "geometry.domain_max": [6 * A, A / 2, 4 * A],
                 "geometry.walls": ["x-", "x+", "y-", "y+", "z-"], "physics.gravity": [0.0, 0.0, -9.81],
                 "geometry.fluid": [{"kind": "box", "min": [0.0, 0.0, 0.0], "max": [A, A / 2, 2 * A]}]})
    assert analysis_for(scene_from_dict(d3)) is not None


def test_dam_break_refuses_a_column_the_data_do_not_cover():
    # the probe's a x a column: its H started at 0.5 against the data's 1 (height error 0.368, status ok)
    _refused(_dam(**{"geometry.fluid": [{"kind": "box", "min": [0.0, 0.0], "max": [A, A]}]}), "dam_break",
             "a wide and 2a high", "n^2 = 2", "0.05715 m high")
    # a column against the far wall x+ (front error 2.88, its Z starting at 5)
    _refused(_dam(**{"geometry.fluid": [{"kind": "box", "min": [5 * A, 0.0], "max": [6 * A, 2 * A]}]}), "dam_break",
             "against the wall x-", "on the floor y-", "fluid[0].min")
    # a column standing in the air
    _refused(_dam(**{"geometry.fluid": [{"kind": "box", "min": [0.0, A], "max": [A, 3 * A]}]}), "dam_break",
             "on the floor y-")
    _refused(_dam(**{"geometry.walls": ["x+", "y-"]}), "dam_break", "geometry.walls", "x-")
    _refused(_dam(**{"geometry.walls": ["x-", "x+"]}), "dam_break", "geometry.walls", "y-")
    _refused(_dam(**{"geometry.fluid": [{"kind": "ellipse", "center": [A, A], "semi_axes": [0.5 * A, A]}]}),
             "dam_break", "a box", "'ellipse'")
    _refused(_dam(**{"geometry.fluid": [DAM["geometry"]["fluid"][0],
                                        {"kind": "box", "min": [2 * A, 0.0], "max": [6 * A, 0.2 * A]}]}),
             "dam_break", "one fluid block", "dry bed")
    d3 = _dam(**{"case.dim": 3, "geometry.domain_min": [0.0, 0.0, 0.0], "geometry.domain_max": [6 * A, A, 4 * A],
                 "geometry.walls": ["x-", "x+", "y-", "y+", "z-"], "physics.gravity": [0.0, 0.0, -9.81],
                 "geometry.fluid": [{"kind": "box", "min": [0.0, 0.0, 0.0], "max": [A, A / 2, 2 * A]}]})
    _refused(d3, "dam_break", "whole depth")


def test_dam_break_gravity_refusal_names_the_file_and_key():
    """The probe's drop under analysis = "dam_break": refused, now naming the file and the key."""
    msg = _refused(_dam(**{"physics.gravity": "none"}), "dam_break", "physics.gravity", path="cases/drop.toml")
    assert "analysis dam_break:" not in msg  # the key says which analysis; not twice


def test_channels_need_length_scale_the_width():
    L = 0.001
    base = {"case": {"name": "channel", "dim": 2, "length_scale": L},
            "fluid": {"nu": 1e-6},
            "geometry": {"domain_min": [0.0, 0.0], "domain_max": [L, L], "periodic": [True, False],
                         "walls": ["y-", "y+"], "fluid": [{"kind": "box", "min": [0.0, 0.0], "max": [L, L]}]},
            "physics": {"eos": "ideal_gas", "c0": 0.01, "density": "summation", "viscosity": "morris_1997",
                        "body_force": [2e-4, 0.0]},
            "numerics": {"resolution": 10.0, "t_end": 0.99, "integrator": "kdk"},
            "validation": {"analysis": "poiseuille"}}
    couette = copy.deepcopy(base)
    couette["physics"]["body_force"] = "none"
    couette["geometry"]["wall_velocity"] = {"y+": [2.5e-5, 0.0]}
    couette["validation"]["analysis"] = "couette"
    for d, name in ((base, "poiseuille"), (couette, "couette")):
        assert analysis_for(scene_from_dict(d)) is not None
        half = copy.deepcopy(d)  # the probe's length_scale = the half-width: 467 %, the reference negative
        half["case"]["length_scale"] = L / 2
        half["numerics"]["resolution"] = 5.0
        _refused(half, name, "case.length_scale", "0.001 m", "0.0005 m")
        open_top = copy.deepcopy(d)
        open_top["geometry"]["walls"] = ["y-"]
        open_top["geometry"]["wall_velocity"] = {}
        if name == "couette":
            continue  # its own check (only the face y+ moving) refuses first
        _refused(open_top, name, "walls y- and y+")


DROP = {
    "case": {"name": "drop", "dim": 2, "length_scale": 0.01},
    "fluid": {"sigma": 0.07, "nu": 3e-5},
    "geometry": {"domain_min": [-0.025, -0.025], "domain_max": [0.025, 0.025],
                 "fluid": [{"kind": "ellipse", "center": [0.0, 0.0], "semi_axes": [0.01, 0.01]}]},
    "physics": {"eos": "tait", "c0": 1.0, "surface_tension": "csf_lsq_balanced", "surface_threshold": 0.2,
                "viscosity": "morris_1997"},
    "numerics": {"resolution": 10.0, "t_end": 0.6},
    "validation": {"analysis": "droplet_rest"},
}


def test_drops_need_surface_tension_and_no_gravity():
    for name in ("droplet_rest", "droplet"):
        d = copy.deepcopy(DROP)
        d["validation"]["analysis"] = name
        assert analysis_for(scene_from_dict(d)) is not None
        no_model = copy.deepcopy(d)
        no_model["physics"]["surface_tension"] = "none"
        _refused(no_model, name, "physics.surface_tension")
        no_sigma = copy.deepcopy(d)  # (sigma = 0 with a model set: the scene itself refuses it)
        no_sigma["fluid"]["sigma"] = 0.0
        no_sigma["physics"]["surface_tension"] = "none"
        _refused(no_sigma, name, "fluid.sigma > 0")
        for key, v in (("gravity", [0.0, -9.81]), ("body_force", [1.0, 0.0])):
            pulled = copy.deepcopy(d)
            pulled["physics"][key] = v
            _refused(pulled, name, f"physics.{key}")
    # the probe: droplet_rest on a dam break (no surface tension): null metrics and rc 0
    _refused(_dam(**{"validation.analysis": "droplet_rest"}), "droplet_rest", "physics.surface_tension")


def _write(tmp_path, d, name="bad.toml"):
    """`d` as a TOML scene file (its values numbers, strings and lists of numbers; JSON writes those as TOML)."""
    import json

    lines = []
    for sec, table in d.items():
        lines.append(f"[{sec}]")
        lines += [f"{k} = {json.dumps(v)}" for k, v in table.items() if not (sec == "geometry" and k == "fluid")]
        for b in table.get("fluid", []) if sec == "geometry" else []:
            lines.append("[[geometry.fluid]]")
            lines += [f"{k} = {json.dumps(v)}" for k, v in b.items()]
    p = tmp_path / name
    p.write_text("\n".join(lines) + "\n")
    return p


def test_sph_run_refuses_exit_2_and_writes_nothing(tmp_path, capsys):
    bad = _write(tmp_path, _dam(**{"geometry.fluid": [{"kind": "box", "min": [0.0, 0.0], "max": [A, A]}]}))
    out = tmp_path / "out"
    code = main(["run", str(bad), "--out", str(out), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2, err
    assert err.startswith(f'sph run: error: {bad}: [validation] analysis = "dam_break": '), err
    assert len(err.strip().splitlines()) == 1 and "a wide and 2a high" in err
    assert not out.exists()
    # an analysis given on the command line is blamed on its --set, as the other scene errors are
    code = main(["run", str(CASES / "dam_break_2d.toml"), "--set", "numerics.resolution=10", "--set",
                 'validation.analysis="droplet_rest"', "--out", str(out), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2 and err.startswith('sph run: error: --set validation.analysis: [validation] analysis = '
                                        '"droplet_rest": needs physics.surface_tension'), err
    assert not out.exists()


# ---- sph foam: the interFoam recipe follows the analysis --------------------------------------------------
def test_interfoam_recipe_follows_the_analysis():
    from validation.openfoam.case import CaseError, case_kind

    for case, kind in (("dam_break_2d", "dam_break"), ("dam_break_impact_2d", "dam_break"),
                       ("droplet_2d", "droplet"), ("droplet_3d", "droplet"), ("poiseuille_2d", "poiseuille")):
        assert case_kind(load_scene(CASES / f"{case}.toml")) == kind
    # a name the recipes' prefixes do not know, with an analysis that has one
    assert case_kind(scene_from_dict(_dam(**{"case.name": "my_column"}))) == "dam_break"
    # the probe: a drop at rest named droplet_* got the oscillating-drop recipe (period 10508 s, status ok)
    rest = copy.deepcopy(DROP)
    rest["case"]["name"] = "droplet_rest_small_2d"
    with pytest.raises(CaseError) as e:
        case_kind(scene_from_dict(rest, name="rest.toml"))
    msg = str(e.value)
    assert msg.startswith('rest.toml: [validation] analysis = "droplet_rest": no interFoam recipe'), msg
    for name in ("couette", "cavity", "taylor_green", "taylor_couette"):  # icoFoam's, or none
        with pytest.raises(CaseError, match=f'analysis = "{name}": no interFoam recipe'):
            case_kind(load_scene(CASES / f"{name}_2d.toml"))
    # the analysis' own refusal applies to interFoam too: an a x a column named dam_break_*
    with pytest.raises(SceneError, match="a wide and 2a high"):
        case_kind(scene_from_dict(_dam(**{"case.name": "dam_break_square",
                                          "geometry.fluid": [{"kind": "box", "min": [0.0, 0.0], "max": [A, A]}]})))
    # analysis "none": the name still picks the recipe (a tank at rest for the probes), and no metrics come of it
    tank = _dam(**{"case.name": "dam_break_probe_tank", "validation.analysis": "none"})
    assert case_kind(scene_from_dict(tank)) == "dam_break"
    with pytest.raises(CaseError, match="no interFoam recipe"):
        case_kind(scene_from_dict(_dam(**{"case.name": "tank", "validation.analysis": "none"})))


def test_interfoam_extracts_no_metrics_without_an_analysis(tmp_path):
    from validation.openfoam.api import _extract

    tank = scene_from_dict(_dam(**{"case.name": "dam_break_probe_tank", "validation.analysis": "none"}))
    assert _extract("dam_break", tank, {"probes": []}, tmp_path / "case", tmp_path) == {}


def test_sph_foam_refuses_a_scene_no_recipe_measures(tmp_path, capsys, monkeypatch):
    from validation.openfoam import api

    def no_run(*a, **k):
        raise AssertionError("interFoam started")

    monkeypatch.setattr(api, "available", lambda: (True, ""))
    monkeypatch.setattr(api, "run_case", no_run)
    monkeypatch.setattr(api, "openfoam_version", lambda: "v1912")
    rest = copy.deepcopy(DROP)
    rest["case"]["name"] = "droplet_rest_small_2d"
    path = _write(tmp_path, rest, "droplet_rest_small_2d.toml")
    root = tmp_path / "foam"
    code = api.main_foam([str(path), "--resolution", "10", "--out-root", str(root), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2, err
    assert f'{path}: [validation] analysis = "droplet_rest": no interFoam recipe' in err, err
    assert not root.exists()


def test_icofoam_refuses_a_scene_whose_analysis_is_not_its_recipe(tmp_path, monkeypatch):
    """icoFoam's recipe is picked by the case name (validation.jobs.foam_solver too): a cavity named couette_*
    would have been measured as a Couette channel. The recipe must be the scene's analysis."""
    from validation.openfoam import api
    from validation.openfoam.case import CaseError

    def no_run(*a, **k):
        raise AssertionError("icoFoam started")

    monkeypatch.setattr(api, "available", lambda: (True, ""))
    monkeypatch.setattr(api, "run_case", no_run)
    monkeypatch.setattr(api, "openfoam_version", lambda: "v1912")
    with pytest.raises(CaseError, match='analysis = "cavity": .*icoFoam recipe "couette"'):
        api.run_icofoam(CASES / "cavity_2d.toml", 20, out_root=tmp_path / "foam", progress=False,
                        overrides={"case.name": "couette_lid"})
    assert not (tmp_path / "foam").exists()
