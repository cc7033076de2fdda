"""Synthetic results table + run folders for the report tests, and unit tests of the report's arithmetic.

`built_site(tmp_path_factory)` builds the fixture and the site once per session (cached under the
session's basetemp); tests/test_report_build.py and tests/test_report_browser.py use it.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from reports import build as B
from reports import figures as F
from reports.gates import cheapest_passing
from reports.pages.common import order_fit, order_note
from reports.scene import dimensionless_groups
from reports.table import load_table, rows_to_runs

UNSTABLE_KEY = "unstab1e0000dam80"
UNSTABLE_REASON = "max |rho/rho0 - 1| = 0.35 > max_density_error 0.2 at step 1234"
SENTINEL = 987.654321  # metric value of the unstable run: must never be shown
SUPERSEDED_KEY = "old0000000dam20"
VARIANT_KEY = "cubic00000dam10"  # the newest ok dam-break run, with numerics.kernel = cubic_spline
VARIANT_SETTINGS = {"numerics.kernel": "cubic_spline"}
REPO_CASES = Path(__file__).resolve().parents[1] / "cases"

SCENES = {
    "dam_break_2d": {
        "case": {"name": "dam_break_2d", "dim": 2, "citation": "Martin & Moyce 1952",
                 "description": "Column a x 2a collapsing <under> gravity.", "length_scale": 0.05715},
        "fluid": {"rho0": 1000.0, "nu": 1e-6, "sigma": 0.0},
        "physics": {"eos": "tait", "c0": 15.0, "gravity": [0.0, -9.81], "viscosity": "none",
                    "surface_tension": "none"},
        "numerics": {"kernel": "wendland_c2", "resolution": 20.0, "t_end": 0.2},
        "validation": {"reference": "Martin & Moyce 1952 Tables 2 and 6"},
    },
    "droplet_3d": {
        "case": {"name": "droplet_3d", "dim": 3, "citation": "Lamb 1932", "description": "Mode-2 drop.",
                 "length_scale": 0.01},
        "fluid": {"rho0": 1000.0, "nu": 1e-5, "sigma": 0.07},
        "physics": {"eos": "tait", "c0": 1.0, "gravity": "none", "surface_tension": "csf_morris_2000",
                    "viscosity": "morris_1997"},
        "numerics": {"resolution": 10.0, "t_end": 1.4},
        "output": {"surface": True},
    },
    "poiseuille_2d": {
        "case": {"name": "poiseuille_2d", "dim": 2, "citation": "Morris et al. 1997", "description": "Channel.",
                 "length_scale": 0.001},
        "fluid": {"rho0": 1000.0, "nu": 1e-6, "sigma": 0.0},
        "physics": {"eos": "ideal_gas", "c0": 0.01, "body_force": [2e-4, 0.0], "viscosity": "morris_1997",
                    "gravity": "none", "surface_tension": "none"},
        "numerics": {"resolution": 20.0, "t_end": 0.99},
    },
}


def _gate(metric, op, thr, value, resolution=None, reason=""):
    if value is None or not math.isfinite(value):
        passed = None
    else:
        passed = bool(value <= thr) if op == "<=" else bool(value >= thr)
    if resolution is not None and passed is not None and resolution == "skip":
        passed = None
    return {"metric": metric, "op": op, "threshold": thr, "value": value, "passed": passed,
            "resolution": None if resolution == "skip" else resolution, "reason": reason}


def _dam_series(res: float, solver: str) -> pd.DataFrame:
    t = np.linspace(0, 0.2, 41)
    g, a = 9.81, 0.05715
    T = t * np.sqrt(2 * g / a)
    tau = t * np.sqrt(g / a)
    off = 0.3 / res + (0.02 if solver == "interfoam" else 0.0)
    Z = 1 + 0.9 * T**1.4 / (1 + 0.15 * T) - off * T
    H = 1 / (1 + 0.12 * tau**2)
    return pd.DataFrame({"t": t, "T": T, "Z": Z, "tau": tau, "H": H})


def _run_scene(case: str, settings: dict | None) -> dict:
    """The scene a run ran: the fixture's scene of the case with the run's overrides applied."""
    scene = json.loads(json.dumps(SCENES[case]))
    for dotted, value in (settings or {}).items():
        sec, key = dotted.split(".", 1)
        scene.setdefault(sec, {})[key] = value
    return scene


def write_case_files(root: Path) -> Path:
    """root/<case>.toml for each fixture case: the repository's case file with the fixture's description."""
    root.mkdir(parents=True, exist_ok=True)
    for case, scene in SCENES.items():
        (root / f"{case}.toml").write_text(f"extends = {json.dumps(str(REPO_CASES / f'{case}.toml'))}\n\n"
                                           f"[case]\ndescription = {json.dumps(scene['case']['description'])}\n")
    return root


def make_inputs(root: Path) -> dict:
    """Write case files under root/cases, run folders under root/runs and the table at
    root/results/results.parquet."""
    import pyvista as pv

    cases_dir = write_case_files(root / "cases")
    runs_root = root / "runs"
    rows = []
    base_ts = pd.Timestamp("2025-01-10T12:00:00Z")

    def add(case, solver, res, metrics, gates, status="ok", reason="", key=None, ts_off=0, settings=None,
            wall=None, write=None):
        key = key or f"{case[:4]}{solver[:3]}{int(res):03d}{len(rows):02d}"
        run_dir = Path(case) / key
        d = runs_root / run_dir
        d.mkdir(parents=True, exist_ok=True)
        summary = {"case": case, "dim": SCENES[case]["case"]["dim"], "status": status, "metrics": metrics,
                   "scene": _run_scene(case, settings)}
        (d / "summary.json").write_text(json.dumps(summary))
        pd.DataFrame({"t": [0.0, 0.1], "dt": [1e-4, 1e-4], "dt_limit": [1e-4, 1e-4], "ekin": [0, 1]}).to_csv(
            d / "diagnostics.csv", index=False)
        if write:
            write(d)
        row = {"run_key": key, "case": case, "solver": solver, "settings": json.dumps(settings or {}),
               "resolution": float(res), "n": int(res * res * 2), "steps": 1000 + int(res * 10),
               "wall_time_s": float(wall if wall is not None else 0.05 * res**2 + (30 if solver == "interfoam" else 0)),
               "compile_time_s": 4.0, "status": status, "status_reason": reason,
               "gates_json": json.dumps(gates), "run_dir": str(run_dir),
               "versions": json.dumps({"python": "3.12.3", "numba": "0.61.0", "numpy": "2.2.0"}),
               "git_commit": "0f1306a1234567890", "machine": "ci-box (2 cores)",
               "timestamp": (base_ts + pd.Timedelta(minutes=len(rows) + ts_off)).isoformat()}
        for m, v in metrics.items():
            row[f"m_{m}"] = v
        rows.append(row)
        return key

    # dam break: sph at 10/20/40 (order ~1), interFoam at 20, an unstable sph run at 80, an old row at 20
    for res, err in ((10, 0.20), (20, 0.10), (40, 0.05)):
        m = {"front_rms_shifted": err, "front_rms": 1.5 * err, "height_rms": 0.6 * err, "front_shift": 0.01}
        gates = [_gate("front_rms_shifted", "<=", 0.12, err), _gate("height_rms", "<=", 0.07, m["height_rms"]),
                 _gate("front_rms", "<=", 0.2, None, "skip", "gated at resolution 40 only" if res != 40 else "")]
        add("dam_break_2d", "sph", res, m, gates, write=lambda d, r=res: _dam_series(r, "sph").to_csv(d / "series.csv", index=False))
    add("dam_break_2d", "sph", 20, {"front_rms_shifted": 0.5, "front_rms": 0.6, "height_rms": 0.4},
        [_gate("front_rms_shifted", "<=", 0.12, 0.5)], key=SUPERSEDED_KEY, ts_off=-600)
    add("dam_break_2d", "interfoam", 20, {"front_rms_shifted": 0.08, "front_rms": 0.09, "height_rms": 0.04},
        [_gate("front_rms_shifted", "<=", 0.12, 0.08), _gate("height_rms", "<=", 0.07, 0.04)],
        write=lambda d: _dam_series(20, "interfoam").to_csv(d / "series.csv", index=False))

    add("dam_break_2d", "sph", 10, {"front_rms_shifted": 0.15, "front_rms": 0.25, "height_rms": 0.1},
        [_gate("front_rms_shifted", "<=", 0.12, 0.15), _gate("height_rms", "<=", 0.07, 0.1)], key=VARIANT_KEY,
        settings=VARIANT_SETTINGS, write=lambda d: _dam_series(10, "sph").to_csv(d / "series.csv", index=False))

    def unstable_series(d):
        s = _dam_series(80, "sph")
        s["Z"] = SENTINEL
        s.to_csv(d / "series.csv", index=False)
        (d / "surface").mkdir()
        pv.Line((0, 0, 0), (1, 1, 0)).save(d / "surface" / "surface_0000.vtp")

    add("dam_break_2d", "sph", 80, {"front_rms_shifted": SENTINEL, "front_rms": float("nan"), "height_rms": SENTINEL},
        [{"metric": "front_rms_shifted", "op": "<=", "threshold": 0.12, "value": SENTINEL, "passed": False,
          "resolution": None, "reason": ""}],
        status="unstable", reason=UNSTABLE_REASON, key=UNSTABLE_KEY, write=unstable_series)

    # droplet 3d: two resolutions, semi-axes, fit.json, a tiny triangle surface at three times
    def drop_writer(res):
        def w(d):
            t = np.linspace(0, 1.4, 281)
            w0, beta = math.sqrt(8 * 0.07 / (1000 * 0.01**3)), 5e-5 / 0.01**2 * (1 + 1.0 / res)
            omega = w0 * (1 - 0.5 / res)
            ax = 0.01 * (1 + 0.05 * np.exp(-beta * t) * np.cos(omega * t))
            ay = 0.01 / np.sqrt(ax / 0.01)
            pd.DataFrame({"t": t, "a_x": ax, "a_y": ay, "a_z": ay}).to_csv(d / "series.csv", index=False)
            (d / "fit.json").write_text(json.dumps({"omega": omega, "beta": beta, "period": 2 * math.pi / omega}))
            (d / "surface").mkdir()
            items = []
            for k, tt in enumerate((0.0, 0.1, 0.2, 0.3)):
                s = pv.Sphere(radius=0.01, theta_resolution=8, phi_resolution=6).scale((1 + 0.05 * (-1) ** k, 1, 1))
                s.save(d / "surface" / f"surface_{k:04d}.vtp")
                items.append(f'<DataSet timestep="{tt}" file="surface/surface_{k:04d}.vtp"/>')
            (d / "surface.pvd").write_text('<VTKFile type="Collection"><Collection>' + "".join(items)
                                           + "</Collection></VTKFile>")
        return w

    for res, perr in ((8, 0.06), (12, 0.04)):
        add("droplet_3d", "sph", res, {"period_rel_err": perr, "damping_rel_err": 3 * perr},
            [_gate("period_rel_err", "<=", 0.05, perr), _gate("damping_rel_err", ">=", -1.0, None, "skip")],
            write=drop_writer(res), settings={"numerics.kernel": "cubic_spline"})

    # poiseuille: two resolutions with profiles
    def pois_writer(res):
        def w(d):
            y = np.linspace(0, 1e-3, int(res))
            rows_ = []
            for t in (0.0225, 0.045, 0.1125, 0.225):
                u_ref = 2e-4 / (2e-6) * y * (1e-3 - y) * (1 - math.exp(-t / 0.05))
                for yi, ui in zip(y, u_ref):
                    rows_.append((t, yi, ui * (1 + 1.0 / res**2), ui))
            pd.DataFrame(rows_, columns=["t", "y", "u", "u_ref"]).to_csv(d / "profiles.csv", index=False)
        return w

    for res, l2 in ((10, 0.02), (20, 0.005)):
        add("poiseuille_2d", "sph", res, {"l2_steady": l2, "linf_steady": 2 * l2},
            [_gate("l2_steady", "<=", 0.01, l2)], write=pois_writer(res))

    df = pd.DataFrame(rows)
    table = root / "results" / "results.parquet"
    table.parent.mkdir(parents=True, exist_ok=True)
    df.to_parquet(table, index=False)
    return {"table": table, "runs_root": runs_root, "cases_dir": cases_dir, "df": df}


def built_site(tmp_path_factory) -> dict:
    """Build the fixture and its site once per test session."""
    base = tmp_path_factory.getbasetemp() / "report_fixture"
    out = base / "site"
    if not (out / "index.html").is_file():
        inputs = make_inputs(base)
        index = B.build_report(inputs["table"], out, runs_root=inputs["runs_root"], cases_dir=inputs["cases_dir"])
        assert index == out / "index.html"
    df = pd.read_parquet(base / "results" / "results.parquet")
    return {"base": base, "out": out, "index": out / "index.html", "df": df,
            "table": base / "results" / "results.parquet", "runs_root": base / "runs", "cases_dir": base / "cases"}


# --------------------------------------------------------------------------------------------------
# unit tests of the arithmetic


def test_order_fit_recovers_slope():
    res = np.array([10.0, 20.0, 40.0, 80.0])
    err = 3.0 * res**-2.0
    order, intercept = order_fit(res, err)
    assert order == pytest.approx(2.0, abs=1e-9)
    assert intercept == pytest.approx(math.log(3.0), abs=1e-9)
    assert order_fit([10.0, 10.0], [0.1, 0.2]) is None
    assert order_fit([10.0, 20.0], [0.0, float("nan")]) is None


def test_order_note_says_when_the_error_does_not_decrease():
    """The quick sweep's orders table gave droplet_2d m_damping_rel_err -0.041 / -0.243 at R/dx 15 / 20 as
    "-6.20" and taylor_green_2d m_decay_umax_rel_err -0.0092 / -0.033 at 25 / 50 as "-1.86", beside real orders,
    without a word; a signed error that changes sign would have shown a large "order" too."""
    grows = [-0.040889, -0.243407]
    assert order_fit([15.0, 20.0], grows)[0] == pytest.approx(-6.20, abs=0.01)
    assert order_note(grows, order_fit([15.0, 20.0], grows)[0]) == "the error grows with resolution: no order of convergence"
    flips = [0.05, -0.001]
    assert order_fit([10.0, 20.0], flips)[0] > 5
    assert "changes sign" in order_note(flips, order_fit([10.0, 20.0], flips)[0])
    assert order_note([0.014685, 0.003706], 1.99) == ""


def test_pareto_front_is_non_dominated():
    pts = [(0.1, 10.0), (0.05, 20.0), (0.2, 5.0), (0.1, 30.0), (0.3, 50.0)]
    front = F.pareto_front(pts)
    assert sorted(front) == [0, 1, 2]


def test_dimensionless_groups_match_scene_comments():
    rows, scales = dimensionless_groups(SCENES["poiseuille_2d"])
    got = {r["name"]: float(r["value"]) for r in rows}
    assert got["Re"] == pytest.approx(0.025, rel=1e-2)  # u_max L / nu from the case file's comment
    assert "Poiseuille" in scales
    rows, _ = dimensionless_groups(SCENES["droplet_3d"])
    got = {r["name"]: float(r["value"]) for r in rows}
    assert got["Oh"] == pytest.approx(0.012, rel=2e-2)  # droplet_2d.toml: Oh = 0.012
    assert "Fr" not in got and "Bo" not in got  # no gravity
    rows, _ = dimensionless_groups(SCENES["dam_break_2d"])
    names = {r["name"] for r in rows}
    assert {"Re", "Fr", "Ma"} <= names and "We" not in names and "Oh" not in names


def test_wall_driven_and_vortex_cases_have_their_reynolds_number():
    """The cavity page said "No dimensionless groups apply" for the Re 100 cavity (no force, gravity or sigma: no
    velocity scale), as did Couette's, Taylor-Couette's and Taylor-Green's; their U is the wall's, resp. the
    vortex's, and Re = U L/nu what their case files say (100, 0.025, 0.025, 100)."""
    import tomllib

    for case, re_case, ma in (("cavity_2d", 100.0, 0.1), ("couette_2d", 0.025, 2.5e-3),
                              ("taylor_couette_2d", 0.025, 2.5e-3), ("taylor_green_2d", 100.0, 0.1)):
        with open(REPO_CASES / f"{case}.toml", "rb") as f:
            rows, scales = dimensionless_groups(tomllib.load(f))
        got = {r["name"]: float(r["value"]) for r in rows}
        assert got["Re"] == pytest.approx(re_case, rel=1e-2), case
        assert got["Ma"] == pytest.approx(ma, rel=1e-2), case


def test_latest_and_cheapest(tmp_path):
    inputs = make_inputs(tmp_path)
    df = load_table(inputs["table"])
    runs = rows_to_runs(df, inputs["table"], inputs["runs_root"])
    latest_keys = {r.run_key for r in runs if r.latest}
    assert SUPERSEDED_KEY not in latest_keys
    assert UNSTABLE_KEY in latest_keys
    cheap = cheapest_passing(runs, "dam_break_2d")
    # sph r=10 fails front_rms_shifted (0.2 > 0.12); sph r=20 passes both at 20 s; interFoam costs 50 s
    assert cheap["solver"] == "sph" and cheap["resolution"] == "20"
    assert cheapest_passing(runs, "poiseuille_2d")["resolution"] == "20"
    assert cheapest_passing(runs, "droplet_3d")["resolution"] == "12"
