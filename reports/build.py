"""Build the static HTML report from the results table (project issue 6, the rendering half).

    build_report(table_path, out_dir="reports/site", runs_root=None) -> Path   # index.html
    main_report(argv) -> int                                                 # `sph report ...`

The site is rebuilt from `results/results.parquet` and the run folders it points to; nothing is run.
All selection and arithmetic happens here (and in `reports.figures`); the Jinja2 templates only lay out
strings this module has already formatted. Runs whose status is not "ok" are listed with their status and
reason but never enter a plot or a table of values.

The output folder is self-contained: PNG figures, CSS inlined in every page, no scripts, no fonts, no
network. It is written to a temporary sibling folder first and swapped in when complete.
"""
from __future__ import annotations

import argparse
import datetime as _dt
import json
import math
import os
import re
import shutil
import sys
import tempfile
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

REPO_ROOT = Path(__file__).resolve().parents[1]
TEMPLATES = Path(__file__).resolve().parent / "templates"
EXPERIMENTAL = REPO_ROOT / "validation" / "references" / "experimental"
MARKER = ".sph-report"  # marks a folder this module wrote, so a rebuild may replace it

# The contract the runner writes (validation/runner). Only the first four are required; the rest get
# neutral defaults so an older or partial table still renders.
REQUIRED_COLUMNS = ("run_key", "case", "solver", "status")
OPTIONAL_COLUMNS = {
    "settings": "{}", "resolution": float("nan"), "n": -1, "steps": -1, "wall_time_s": float("nan"),
    "compile_time_s": float("nan"), "status_reason": "", "gates_json": "[]", "run_dir": "",
    "versions": "{}", "git_commit": "", "machine": "", "timestamp": "",
}

# Main error metric of a case: the first of these that any ok run of the case has.
MAIN_METRIC_PREFERENCE = (
    "front_rms_shifted", "front_rms", "period_rel_err", "l2_steady",
    "height_rms", "damping_rel_err", "linf_steady",
)
# A metric is an error (and so gets a convergence plot) when its name contains one of these.
ERROR_HINTS = ("rms", "err", "l2", "linf")
MAX_SERIES_RUNS = 6  # lines per time-series figure
MAX_SURFACE_FRAMES = 3


class ReportInputError(Exception):
    """The results table is missing, unreadable or lacks required columns."""


# --------------------------------------------------------------------------------------------------
# formatting helpers (pure; templates never format numbers)


def fmt(x: Any, digits: int = 4) -> str:
    if x is None:
        return "—"
    if isinstance(x, (bool, np.bool_)):
        return "true" if x else "false"
    if isinstance(x, (int, np.integer)):
        return str(int(x))
    try:
        xf = float(x)
    except (TypeError, ValueError):
        return str(x)
    if not math.isfinite(xf):
        return "—"
    return f"{xf:.{digits}g}"


def fmt_time(seconds: Any) -> str:
    try:
        s = float(seconds)
    except (TypeError, ValueError):
        return "—"
    if not math.isfinite(s):
        return "—"
    if s < 120:
        return f"{s:.3g} s"
    if s < 7200:
        return f"{s / 60:.3g} min"
    return f"{s / 3600:.3g} h"


def fmt_bytes(n: int) -> str:
    for unit in ("B", "kB", "MB", "GB"):
        if n < 1000 or unit == "GB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.2f} {unit}"
        n /= 1000.0
    return f"{n} B"  # pragma: no cover


def _safe_name(s: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", str(s)) or "_"


def _json(s: Any, default):
    if isinstance(s, (dict, list)):
        return s
    if s is None or (isinstance(s, float) and math.isnan(s)) or str(s).strip() == "":
        return default
    try:
        return json.loads(s)
    except (TypeError, ValueError):
        return default


def _text(x) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return ""
    return str(x)


def _float(x) -> float:
    try:
        v = float(x)
    except (TypeError, ValueError):
        return float("nan")
    return v


def _finite(x) -> bool:
    return isinstance(x, (int, float, np.floating, np.integer)) and math.isfinite(float(x))


# --------------------------------------------------------------------------------------------------
# the table


@dataclass
class Run:
    idx: int
    run_key: str
    case: str
    solver: str
    settings: dict
    settings_key: str
    settings_label: str
    resolution: float
    n: int
    steps: int
    wall: float
    compile: float
    status: str
    reason: str
    metrics: dict
    gates: list
    gates_error: str
    run_dir_raw: str
    run_dir: Path | None
    versions: dict
    git_commit: str
    machine: str
    timestamp: str
    ts: pd.Timestamp
    latest: bool = False

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    @property
    def group(self) -> tuple:
        return (self.case, self.solver, self.settings_key, self.resolution)

    @property
    def label(self) -> str:
        return f"{self.solver} {self.settings_label} r={fmt(self.resolution)}"

    @property
    def short_key(self) -> str:
        return self.run_key[:10]


def load_table(table_path: str | Path) -> pd.DataFrame:
    p = Path(table_path)
    if not p.is_file():
        raise ReportInputError(f"results table not found: {p}")
    try:
        df = pd.read_parquet(p)
    except Exception as exc:
        raise ReportInputError(f"results table unreadable: {p}: {type(exc).__name__}: {exc}") from exc
    missing = [c for c in REQUIRED_COLUMNS if c not in df.columns]
    if missing:
        raise ReportInputError(f"results table {p} lacks required columns: {', '.join(missing)}")
    for col, default in OPTIONAL_COLUMNS.items():
        if col not in df.columns:
            df[col] = default
    return df.reset_index(drop=True)


def _settings_label(d: dict) -> str:
    if not d:
        return "defaults"
    return ", ".join(f"{k.split('.')[-1]}={v}" for k, v in sorted(d.items()))


def _resolve_run_dir(raw: str, runs_root: Path | None, table_path: Path) -> Path | None:
    if not raw or str(raw).strip() in ("", "nan", "None"):
        return None
    p = Path(str(raw))
    if p.is_absolute():
        return p if p.is_dir() else None
    bases = ([runs_root] if runs_root else []) + [Path.cwd(), table_path.parent, table_path.parent.parent]
    for b in bases:
        q = b / p
        if q.is_dir():
            return q
    return None


def rows_to_runs(df: pd.DataFrame, table_path: Path, runs_root: Path | None) -> list[Run]:
    metric_cols = [c for c in df.columns if c.startswith("m_")]
    runs = []
    ts_all = pd.to_datetime(df["timestamp"].astype(str), utc=True, errors="coerce", format="ISO8601")
    for i, row in df.iterrows():
        settings = _json(row["settings"], None)
        if not isinstance(settings, dict):
            settings = {"settings": str(row["settings"])} if str(row["settings"]).strip() not in ("", "{}") else {}
        gates = _json(row["gates_json"], None)
        gates_error = ""
        if not isinstance(gates, list):
            gates_error = "gates_json could not be parsed"
            gates = []
        gates = [g for g in gates if isinstance(g, dict)]
        metrics = {}
        for c in metric_cols:
            v = _float(row[c])
            if math.isfinite(v):
                metrics[c[2:]] = v
        versions = _json(row["versions"], {})
        runs.append(Run(
            idx=int(i), run_key=str(row["run_key"]), case=str(row["case"]), solver=str(row["solver"]),
            settings=settings, settings_key=json.dumps(settings, sort_keys=True),
            settings_label=_settings_label(settings), resolution=_float(row["resolution"]),
            n=int(_float(row["n"])) if _finite(_float(row["n"])) else -1,
            steps=int(_float(row["steps"])) if _finite(_float(row["steps"])) else -1,
            wall=_float(row["wall_time_s"]), compile=_float(row["compile_time_s"]),
            status=str(row["status"]).strip().lower(), reason=_text(row["status_reason"]),
            metrics=metrics, gates=gates, gates_error=gates_error,
            run_dir_raw=_text(row["run_dir"]), run_dir=_resolve_run_dir(row["run_dir"], runs_root, table_path),
            versions=versions if isinstance(versions, dict) else {"versions": str(versions)},
            git_commit=_text(row["git_commit"]), machine=_text(row["machine"]),
            timestamp=_text(row["timestamp"]), ts=ts_all.iloc[i],
        ))
    # latest run of each (case, solver, settings, resolution): newest timestamp, then the later row
    best: dict[tuple, Run] = {}
    for r in runs:
        key = (r.case, r.solver, r.settings_key, round(r.resolution, 9) if _finite(r.resolution) else None)
        cur = best.get(key)
        rt = r.ts if not pd.isna(r.ts) else pd.Timestamp.min.tz_localize("UTC")
        if cur is None:
            best[key] = r
            continue
        ct = cur.ts if not pd.isna(cur.ts) else pd.Timestamp.min.tz_localize("UTC")
        if (rt, r.idx) >= (ct, cur.idx):
            best[key] = r
    for r in best.values():
        r.latest = True
    return runs


def _sort_key(r: Run):
    return (r.case, r.solver, r.settings_label, r.resolution if _finite(r.resolution) else -1.0)


# --------------------------------------------------------------------------------------------------
# gates


def gate_rows(runs: list[Run]) -> list[dict]:
    """One row per gate of each latest run; a non-ok run's gates show its status, not a value."""
    rows = []
    for r in sorted((r for r in runs if r.latest), key=_sort_key):
        base = dict(case=r.case, case_href=f"{_safe_name(r.case)}.html", solver=r.solver,
                    settings=r.settings_label, resolution=fmt(r.resolution), run_key=r.run_key,
                    short_key=r.short_key, run_status=r.status)
        if not r.ok:
            gates = r.gates or [{"metric": "—"}]
            for g in gates:
                rows.append(dict(base, metric=str(g.get("metric", "—")),
                                 rule=_rule(g) if "op" in g else "—",
                                 gate_resolution=fmt(g.get("resolution")), value="—",
                                 result=r.status if r.status in ("unstable", "failed") else "failed",
                                 result_text=f"run {r.status}", reason=r.reason or "(no reason given)",
                                 counted="fail"))
            continue
        if r.gates_error:
            rows.append(dict(base, metric="—", rule="—", gate_resolution="—", value="—", result="na",
                             result_text="not evaluated", reason=r.gates_error, counted="na"))
        for g in r.gates:
            passed = g.get("passed")
            if passed is True:
                res, text = "pass", "pass"
            elif passed is False:
                res, text = "fail", "fail"
            else:
                res, text = "na", "not evaluated"
            rows.append(dict(base, metric=str(g.get("metric", "?")), rule=_rule(g),
                             gate_resolution=fmt(g.get("resolution")),
                             value=fmt(g.get("value")), result=res, result_text=text,
                             reason=str(g.get("reason") or ""), counted=res))
    return rows


def _rule(g: dict) -> str:
    op = {"<=": "≤", ">=": "≥"}.get(str(g.get("op", "")), str(g.get("op", "")))
    return f"{op} {fmt(g.get('threshold'))}"


def gate_counts(rows: list[dict]) -> dict:
    c = {"pass": 0, "fail": 0, "na": 0}
    for r in rows:
        c[r["counted"]] += 1
    c["from_not_ok"] = sum(1 for r in rows if r["run_status"] != "ok")
    c["total"] = len(rows)
    return c


def meets_all_gates(r: Run) -> bool:
    """ok, gates parsed, no gate failed and at least one passed (gates not evaluated at this resolution
    neither count for nor against)."""
    if not r.ok or r.gates_error or not r.gates:
        return False
    passed = [g.get("passed") for g in r.gates]
    return not any(p is False for p in passed) and any(p is True for p in passed)


def cheapest_passing(runs: list[Run], case: str) -> dict | None:
    cands = [r for r in runs if r.latest and r.case == case and meets_all_gates(r) and _finite(r.wall)]
    if not cands:
        return None
    r = min(cands, key=lambda r: (r.wall, r.resolution))
    return dict(solver=r.solver, settings=r.settings_label, resolution=fmt(r.resolution),
                wall=fmt_time(r.wall), run_key=r.run_key, short_key=r.short_key,
                n_gates=sum(1 for g in r.gates if g.get("passed") is True))


# --------------------------------------------------------------------------------------------------
# scene and dimensionless groups


def _read_json(p: Path):
    try:
        return json.loads(p.read_text())
    except Exception:
        return None


def load_scene(case: str, runs: list[Run]) -> tuple[dict, str]:
    """The scene of a case: summary.json["scene"] of its newest ok SPH run, else cases/<case>.toml."""
    for r in sorted((r for r in runs if r.case == case and r.run_dir), key=lambda r: (not r.ok, r.solver != "sph", -r.idx)):
        s = _read_json(r.run_dir / "summary.json")
        if isinstance(s, dict) and isinstance(s.get("scene"), dict):
            return s["scene"], f"summary.json of run {r.short_key}"
    for base in (Path.cwd() / "cases", REPO_ROOT / "cases"):
        f = base / f"{case}.toml"
        if f.is_file():
            try:
                with open(f, "rb") as fh:
                    return tomllib.load(fh), f"cases/{case}.toml (no run folder carried a scene)"
            except Exception as exc:
                return {}, f"cases/{case}.toml unreadable: {exc}"
    return {}, "no scene found (no summary.json scene, no cases/<case>.toml)"


def scene_rows(scene: dict) -> list[dict]:
    rows = []
    for section, body in scene.items():
        if isinstance(body, dict):
            for k, v in body.items():
                rows.append(dict(section=str(section), key=str(k), value=_scene_value(v)))
        else:
            rows.append(dict(section="", key=str(section), value=_scene_value(body)))
    return rows


def _scene_value(v) -> str:
    if isinstance(v, float):
        return fmt(v, 6)
    if isinstance(v, (list, dict)):
        return json.dumps(v, separators=(", ", ": "))
    return str(v)


def _vec_norm(v) -> float:
    if isinstance(v, (list, tuple)):
        try:
            return float(np.linalg.norm(np.asarray(v, dtype=float)))
        except (TypeError, ValueError):
            return 0.0
    return 0.0


def dimensionless_groups(scene: dict) -> tuple[list[dict], str]:
    """Re, We, Bo, Fr, Oh (and the Mach number of the artificial sound speed) from scene values.

    Length L = case.length_scale. Velocity U, first that applies:
      body force F: U = |F| L²/(8ν), the plane-Poiseuille centre-line speed;
      gravity g:    U = √(2 g L), the speed in T = t √(2g/L) (dam break, L = a);
      σ > 0:        U = √(σ/(ρ L)), the capillary speed.
    Returns (rows, description of the scales used).
    """
    import fluids.constants
    import fluids.core as fc

    case, fluid, phys = scene.get("case", {}), scene.get("fluid", {}), scene.get("physics", {})
    L = _float(case.get("length_scale", float("nan")))
    rho = _float(fluid.get("rho0", float("nan")))
    nu = _float(fluid.get("nu", float("nan")))
    sigma = _float(fluid.get("sigma", 0.0))
    g = _vec_norm(phys.get("gravity"))
    F = _vec_norm(phys.get("body_force"))
    c0 = _float(phys.get("c0", float("nan")))
    if not (_finite(L) and L > 0 and _finite(rho) and rho > 0):
        return [], "case.length_scale or fluid.rho0 missing: no groups"
    st = str(phys.get("surface_tension", "none")) != "none" or not phys
    sigma = sigma if (_finite(sigma) and sigma > 0 and st) else 0.0
    U, how = None, ""
    if F > 0 and _finite(nu) and nu > 0:
        U, how = F * L * L / (8 * nu), "U = |F| L²/(8ν) (plane-Poiseuille centre-line speed)"
    elif g > 0:
        U, how = math.sqrt(2 * g * L), "U = √(2gL) (the speed of T = t√(2g/L))"
    elif sigma > 0:
        U, how = math.sqrt(sigma / (rho * L)), "U = √(σ/(ρL)) (capillary speed)"
    rows = []

    def add(name, value, formula):
        if value is not None and _finite(value):
            rows.append(dict(name=name, value=fmt(value, 3), formula=formula))

    if U is not None and _finite(nu) and nu > 0:
        add("Re", fc.Reynolds(V=U, D=L, nu=nu), "U L/ν (fluids.core.Reynolds)")
    if U is not None and sigma > 0:
        add("We", fc.Weber(V=U, L=L, rho=rho, sigma=sigma), "ρ U² L/σ (fluids.core.Weber)")
    if g > 0 and sigma > 0:
        # fluids.core.Bond uses standard gravity; rescale to the scene's |g|
        add("Bo", fc.Bond(rhol=rho, rhog=0.0, sigma=sigma, L=L) * g / fluids.constants.g,
            "ρ g L²/σ (fluids.core.Bond, rescaled to the scene's g)")
    if U is not None and g > 0:
        add("Fr", fc.Froude(V=U, L=L, g=g), "U/√(gL) (fluids.core.Froude)")
    if sigma > 0 and _finite(nu) and nu > 0:
        add("Oh", fc.Ohnesorge(L=L, rho=rho, mu=rho * nu, sigma=sigma), "μ/√(ρσL) (fluids.core.Ohnesorge)")
    if U is not None and _finite(c0) and c0 > 0:
        add("Ma", U / c0, "U/c0 (artificial sound speed of the EOS)")
    scales = f"L = case.length_scale = {fmt(L)} m; " + (f"{how} = {fmt(U, 3)} m/s" if U is not None
                                                      else "no velocity scale (no force, gravity or σ)")
    return rows, scales


# --------------------------------------------------------------------------------------------------
# reference data


def read_reference_csv(name: str) -> pd.DataFrame | None:
    f = EXPERIMENTAL / name
    if not f.is_file():
        return None
    try:
        return pd.read_csv(f, comment="#")
    except Exception:
        return None


def _read_csv(p: Path) -> pd.DataFrame | None:
    if not p.is_file():
        return None
    try:
        return pd.read_csv(p, comment="#")
    except Exception:
        return None


# --------------------------------------------------------------------------------------------------
# per-case figures


@dataclass
class Page:
    figures: list = field(default_factory=list)        # {"src", "title", "caption", "alt"}
    notes: list = field(default_factory=list)          # strings shown under "figures"
    orders: list = field(default_factory=list)         # observed orders, printed
    surfaces: list = field(default_factory=list)       # {"src", "title"} | {"error"}
    surface_note: str = ""
    manifest: dict = field(default_factory=dict)       # figure -> run keys plotted


def _series_runs(ok_latest: list[Run]) -> list[Run]:
    rs = [r for r in ok_latest if r.run_dir]
    if len(rs) > MAX_SERIES_RUNS:
        rs = sorted(rs, key=lambda r: (-(r.resolution if _finite(r.resolution) else 0), r.solver))[:MAX_SERIES_RUNS]
    return sorted(rs, key=_sort_key)


def main_metric(case_runs: list[Run]) -> str | None:
    have = {m for r in case_runs if r.ok for m in r.metrics}
    for m in MAIN_METRIC_PREFERENCE:
        if m in have:
            return m
    errs = sorted(m for m in have if any(h in m for h in ERROR_HINTS))
    return errs[0] if errs else None


def error_metrics(case_runs: list[Run]) -> list[str]:
    have = {m for r in case_runs if r.ok for m in r.metrics if any(h in m for h in ERROR_HINTS)}
    pref = [m for m in MAIN_METRIC_PREFERENCE if m in have]
    return pref + sorted(have - set(pref))


def _fig(page: Page, img_dir: Path, case: str, name: str, title: str, caption: str, runs: list[Run]):
    src = f"img/{_safe_name(case)}/{name}"
    page.figures.append(dict(src=src, title=title, caption=caption, alt=title))
    page.manifest[src] = dict(title=title, run_keys=[r.run_key for r in runs])
    return img_dir / name


def case_figures(case: str, case_runs: list[Run], scene: dict, img_dir: Path) -> Page:
    from . import figures as F

    page = Page()
    ok_latest = sorted((r for r in case_runs if r.latest and r.ok), key=_sort_key)
    series_runs = _series_runs(ok_latest)

    # ---- time series against references
    front, height, drops = [], [], []
    for r in series_runs:
        s = _read_csv(r.run_dir / "series.csv")
        if s is None:
            continue
        if {"T", "Z"} <= set(s.columns):
            front.append((r, dict(label=r.label, T=s["T"].to_numpy(), Z=s["Z"].to_numpy())))
        if {"tau", "H"} <= set(s.columns):
            height.append((r, dict(label=r.label, tau=s["tau"].to_numpy(), H=s["H"].to_numpy())))
        axes = [c for c in ("a_x", "a_y", "a_z") if c in s.columns]
        if axes and "t" in s.columns:
            drops.append((r, s, axes))
    if front:
        ref = read_reference_csv("martin_moyce_front.csv")
        out = _fig(page, img_dir, case, "front.png", "Surge front Z(T)",
                   "Front position of each latest ok run against Martin & Moyce (1952) Table 2"
                   + ("" if ref is not None else " (reference file missing)") + ".", [r for r, _ in front])
        F.dam_break_front([d for _, d in front], ref, out)
    if height:
        ref = read_reference_csv("martin_moyce_height.csv")
        out = _fig(page, img_dir, case, "height.png", "Residual height H(τ)",
                   "Column height at the back wall against Martin & Moyce (1952) Table 6 (τ = t√(g/a))"
                   + ("" if ref is not None else " (reference file missing)") + ".", [r for r, _ in height])
        F.dam_break_height([d for _, d in height], ref, out)
    if drops:
        data, captions = [], []
        for r, s, axes in drops[:3]:
            t = s["t"].to_numpy(dtype=float)
            d = dict(label=r.label, t=t, axes={a: s[a].to_numpy(dtype=float) for a in axes},
                     fit=None, fit_t=None, ref=None, fit_label="", ref_label="")
            fit = _read_json(r.run_dir / "fit.json") or {}
            curve = _drop_curves(t, s["a_x"].to_numpy(dtype=float), fit, scene)
            if curve:
                d.update(curve)
                captions.append(curve["caption"])
            data.append(d)
        cap = ("Semi-axes of the latest ok runs; black: the damped cosine fitted to a_x "
               "(fit.json ω, β); red dash-dot: the Lamb reference. " + " ".join(dict.fromkeys(captions)))
        out = _fig(page, img_dir, case, "semi_axes.png", "Drop semi-axes a(t)", cap, [r for r, _, _ in drops[:3]])
        F.droplet_axes(data, out)
    prof_runs = []
    for r in series_runs:
        p = _read_csv(r.run_dir / "profiles.csv")
        if p is not None and {"t", "y", "u", "u_ref"} <= set(p.columns):
            prof_runs.append((r, p))
    # one profile figure per solver: its finest run
    for solver in sorted({r.solver for r, _ in prof_runs}):
        r, p = max(((r, p) for r, p in prof_runs if r.solver == solver),
                   key=lambda rp: (rp[0].resolution if _finite(rp[0].resolution) else 0, rp[0].idx))
        out = _fig(page, img_dir, case, f"profiles_{_safe_name(solver)}.png", f"Velocity profiles u(y), {r.label}",
                   f"u(y) of run {r.short_key} ({r.label}) at the probe times (points) against u_ref from "
                   "profiles.csv (lines).", [r])
        F.poiseuille_profiles(p, f"u(y): {r.label}", out)
    if not (front or height or drops or prof_runs):
        page.notes.append("No time series: no latest ok run of this case has a series.csv/profiles.csv "
                          "with the columns the report plots.")

    # ---- convergence, one figure per error metric
    for m in error_metrics(case_runs):
        groups, used = [], []
        for key in sorted({(r.solver, r.settings_label) for r in ok_latest}):
            rs = [r for r in ok_latest if (r.solver, r.settings_label) == key and m in r.metrics
                  and _finite(r.resolution) and r.resolution > 0 and r.metrics[m] != 0]
            if not rs:
                continue
            rs.sort(key=lambda r: r.resolution)
            res = [r.resolution for r in rs]
            err = [r.metrics[m] for r in rs]
            fitted = F.fit_order(res, err)
            g = dict(label=f"{key[0]} {key[1]}", solver=key[0], res=res, err=err, order=None, intercept=None)
            if fitted:
                g["order"], g["intercept"] = fitted
                page.orders.append(dict(metric=m, group=g["label"], order=f"{fitted[0]:.2f}",
                                        resolutions=", ".join(fmt(x) for x in res)))
            groups.append(g)
            used += rs
        if any(g["order"] is not None for g in groups):
            out = _fig(page, img_dir, case, f"convergence_{_safe_name(m)}.png", f"Convergence of {m}",
                       f"|{m}| against resolution (log-log) for the latest ok runs; dashed: least-squares "
                       "fit of log|e| = c − p·log(resolution), p the observed order.", used)
            F.convergence(groups, m, out)
        elif groups:
            page.notes.append(f"No convergence plot for {m}: fewer than two resolutions with ok runs.")

    # ---- cost against error
    mm = main_metric(case_runs)
    pts = [r for r in ok_latest if mm and mm in r.metrics and _finite(r.wall) and r.wall > 0 and r.metrics[mm] != 0]
    if pts:
        out = _fig(page, img_dir, case, "speed_vs_error.png", f"Wall time against {mm}",
                   f"Wall time against |{mm}| (the case's main error metric) for every latest ok run; "
                   "circles SPH, squares interFoam; green: the Pareto front (no other run is both faster "
                   "and more accurate).", pts)
        F.speed_vs_error([dict(solver=r.solver, err=r.metrics[mm], wall=r.wall,
                               label=f"r={fmt(r.resolution, 3)}") for r in pts], mm, out)
    else:
        page.notes.append("No cost/error plot: no latest ok run has a wall time and a main error metric.")

    # ---- free surface
    _surfaces(page, case, ok_latest, scene, img_dir)
    return page


def _drop_curves(t, ax_series, fit: dict, scene: dict) -> dict | None:
    """Fitted and reference damped cosines a(t) = m + A e^{-βt} cos(ωt + φ) for the a_x semi-axis."""
    omega, beta = _float(fit.get("omega")), _float(fit.get("beta"))
    if not len(t) or not _finite(omega):
        return None
    beta = beta if _finite(beta) else 0.0
    mean = _float(fit.get("mean", float("nan")))
    src = "fit.json mean"
    if not _finite(mean):
        mean, src = float(np.mean(ax_series)), "series mean"
    amp = _float(fit.get("amplitude", float("nan")))
    if not _finite(amp):
        amp = float(ax_series[0] - mean)
    phase = _float(fit.get("phase", 0.0))
    phase = phase if _finite(phase) else 0.0
    tt = np.linspace(float(t.min()), float(t.max()), 400)
    out = dict(fit_t=tt, fit=mean + amp * np.exp(-beta * tt) * np.cos(omega * tt + phase),
               fit_label=f"fit: ω={fmt(omega, 4)} 1/s, β={fmt(beta, 3)} 1/s")
    w_ref, b_ref = _float(fit.get("omega_ref")), _float(fit.get("beta_ref"))
    ref_src = "fit.json omega_ref/beta_ref"
    if not _finite(w_ref):
        w_ref, b_ref, ref_src = _lamb(scene, int(_float(fit.get("mode", 2)) if _finite(_float(fit.get("mode", 2))) else 2))
    if w_ref is not None and _finite(w_ref):
        b_ref = b_ref if _finite(b_ref) else 0.0
        out.update(ref=mean + amp * np.exp(-b_ref * tt) * np.cos(w_ref * tt + phase),
                   ref_label=f"Lamb: ω={fmt(w_ref, 4)} 1/s, β={fmt(b_ref, 3)} 1/s")
    out["caption"] = (f"Curves use the {src} and a_x(0) as the amplitude unless fit.json gives mean/amplitude/"
                      f"phase; reference ω, β from {ref_src}.")
    return out


def _lamb(scene: dict, mode: int):
    """Lamb (1932) inviscid frequency and weak-viscosity damping of mode `mode`, used only when fit.json
    carries no omega_ref/beta_ref. R = case.length_scale."""
    try:
        dim = int(scene["case"]["dim"])
        R = float(scene["case"]["length_scale"])
        rho, nu = float(scene["fluid"]["rho0"]), float(scene["fluid"]["nu"])
        sigma = float(scene["fluid"]["sigma"])
    except (KeyError, TypeError, ValueError):
        return None, None, "none (scene incomplete)"
    n = mode
    if dim == 2:
        w2, beta = n * (n * n - 1) * sigma / (rho * R**3), 2 * n * (n - 1) * nu / R**2
    else:
        w2, beta = n * (n - 1) * (n + 2) * sigma / (rho * R**3), (n - 1) * (2 * n + 1) * nu / R**2
    if w2 <= 0:
        return None, None, "none (σ = 0)"
    return math.sqrt(w2), beta, f"Lamb (1932) for mode {n} with the scene's R, ρ, σ, ν"


def _frame_times(run_dir: Path) -> dict[str, float]:
    """surface file name -> time, from a .pvd collection if the run wrote one."""
    times = {}
    for pvd in list(run_dir.glob("surface*.pvd")) + list((run_dir / "surface").glob("*.pvd")):
        try:
            txt = pvd.read_text()
        except OSError:
            continue
        for m in re.finditer(r"<DataSet\b[^>]*>", txt):
            tag = m.group(0)
            ts = re.search(r'timestep="([^"]+)"', tag)
            fl = re.search(r'file="([^"]+)"', tag)
            if ts and fl:
                times[Path(fl.group(1)).name] = _float(ts.group(1))
    return times


def _domain_bounds(scene: dict):
    """(xmin, xmax, ymin, ymax, zmin, zmax) of geometry.domain_min/max, z = 0 in 2D; None if absent."""
    geo = scene.get("geometry") if isinstance(scene.get("geometry"), dict) else {}
    lo, hi = geo.get("domain_min"), geo.get("domain_max")
    try:
        lo, hi = [float(v) for v in lo], [float(v) for v in hi]
    except (TypeError, ValueError):
        return None
    if len(lo) != len(hi) or len(lo) not in (2, 3):
        return None
    lo, hi = lo + [0.0] * (3 - len(lo)), hi + [0.0] * (3 - len(hi))
    return (lo[0], hi[0], lo[1], hi[1], lo[2], hi[2])


def _natural(p: Path):
    return [int(t) if t.isdigit() else t for t in re.split(r"(\d+)", p.name)]


def _surfaces(page: Page, case: str, ok_latest: list[Run], scene: dict, img_dir: Path):
    from . import figures as F

    cands = [r for r in ok_latest if r.run_dir and any((r.run_dir / "surface").glob("*.vtp"))]
    if not cands:
        page.surface_note = ("No free-surface meshes: no latest ok run of this case has surface/*.vtp "
                             "(set output.surface = true in the scene to write them).")
        return
    r = max(cands, key=lambda r: (r.solver == "sph", r.resolution if _finite(r.resolution) else 0, r.idx))
    files = sorted((r.run_dir / "surface").glob("*.vtp"), key=_natural)
    if len(files) > MAX_SURFACE_FRAMES:
        pick = np.unique(np.linspace(0, len(files) - 1, MAX_SURFACE_FRAMES).round().astype(int))
        files = [files[i] for i in pick]
    times = _frame_times(r.run_dir)
    titles = [f"t = {fmt(times[f.name], 3)} s" if f.name in times else f.stem for f in files]
    dim = int(_float((scene.get("case") or {}).get("dim", 3)) or 3)
    outs = [img_dir / f"surface_{i}.png" for i in range(len(files))]
    try:
        errors = F.render_surfaces(files, outs, dim, titles, domain=_domain_bounds(scene))
    except Exception as exc:  # a crash in VTK must not take the report down
        errors = [f"rendering failed: {type(exc).__name__}: {exc}"] * len(files)
    page.surface_note = f"Free surface of run {r.short_key} ({r.label}), {len(files)} of its frames."
    for f, out, title, err in zip(files, outs, titles, errors):
        if err is None and out.is_file():
            src = f"img/{_safe_name(case)}/{out.name}"
            page.surfaces.append(dict(src=src, title=f"{title} ({f.name})", error=""))
            page.manifest[src] = dict(title=f"surface {f.name}", run_keys=[r.run_key])
        else:
            page.surfaces.append(dict(src="", title=f.name, error=err or f"rendering {f.name} produced no image"))


# --------------------------------------------------------------------------------------------------
# run tables


def run_rows(case_runs: list[Run], metrics: list[str]) -> list[dict]:
    rows = []
    for r in sorted(case_runs, key=lambda r: (r.ts if not pd.isna(r.ts) else pd.Timestamp.min.tz_localize("UTC"),
                                              r.idx), reverse=True):
        ok = r.ok
        rows.append(dict(
            timestamp=r.timestamp, run_key=r.run_key, short_key=r.short_key, solver=r.solver,
            settings=r.settings_label, resolution=fmt(r.resolution), n=fmt(r.n) if r.n >= 0 else "—",
            steps=fmt(r.steps) if r.steps >= 0 else "—",
            wall=fmt_time(r.wall) if ok else "—", compile=fmt_time(r.compile) if ok else "—",
            status=r.status, reason=r.reason, latest=r.latest,
            metrics=[fmt(r.metrics.get(m)) if ok else "—" for m in metrics],
            run_dir=r.run_dir_raw + ("" if r.run_dir else " (not found)") if r.run_dir_raw else "—",
        ))
    return rows


def not_ok_rows(runs: list[Run]) -> list[dict]:
    return [dict(case=r.case, case_href=f"{_safe_name(r.case)}.html", solver=r.solver, settings=r.settings_label,
                 resolution=fmt(r.resolution), status=r.status, reason=r.reason or "(no reason given)",
                 run_key=r.run_key, short_key=r.short_key, steps=fmt(r.steps) if r.steps >= 0 else "—",
                 timestamp=r.timestamp)
            for r in sorted((r for r in runs if r.latest and not r.ok), key=_sort_key)]


def environment(runs: list[Run]) -> dict:
    latest = max(runs, key=lambda r: (r.ts if not pd.isna(r.ts) else pd.Timestamp.min.tz_localize("UTC"), r.idx))
    machines = sorted({r.machine for r in runs if r.latest and r.machine})
    commits = sorted({r.git_commit[:12] for r in runs if r.latest and r.git_commit})
    versions = [dict(name=str(k), value=str(v)) for k, v in sorted(latest.versions.items())]
    return dict(machines=machines, commits=commits, versions=versions, versions_of=latest.short_key,
                versions_ts=latest.timestamp)


# --------------------------------------------------------------------------------------------------
# the site


def _env():
    import jinja2

    return jinja2.Environment(loader=jinja2.FileSystemLoader(str(TEMPLATES)), autoescape=True,
                              undefined=jinja2.StrictUndefined, trim_blocks=True, lstrip_blocks=True)


def _site_size(folder: Path) -> tuple[int, int]:
    files = [p for p in folder.rglob("*") if p.is_file()]
    return len(files), sum(p.stat().st_size for p in files)


def _prepare_out(out_dir: Path) -> Path:
    if out_dir.exists() and not out_dir.is_dir():
        raise ReportInputError(f"output path exists and is not a folder: {out_dir}")
    if out_dir.is_dir() and any(out_dir.iterdir()) and not (out_dir / MARKER).exists():
        raise ReportInputError(f"refusing to replace {out_dir}: it is not empty and was not written by "
                               f"`sph report` (no {MARKER} file)")
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.tmp-", dir=out_dir.parent))
    tmp.chmod(0o755)  # mkdtemp makes it private; the site is meant to be shared
    return tmp


def build_report(table_path: str | Path, out_dir: str | Path = "reports/site", runs_root=None) -> Path:
    """Rebuild the whole report site from the results table; returns the path of index.html."""
    table_path = Path(table_path)
    out_dir = Path(out_dir)
    runs_root = Path(runs_root) if runs_root else None
    df = load_table(table_path)
    if df.empty:
        raise ReportInputError(f"results table {table_path} has no rows")
    runs = rows_to_runs(df, table_path, runs_root)
    tmp = _prepare_out(out_dir)
    try:
        _write_site(tmp, table_path, runs)
        n_files, n_bytes = _site_size(tmp)
        if out_dir.exists():
            shutil.rmtree(out_dir)
        os.replace(tmp, out_dir)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    print(f"report: {out_dir / 'index.html'} ({n_files} files, {fmt_bytes(n_bytes)})")
    return out_dir / "index.html"


def _write_site(site: Path, table_path: Path, runs: list[Run]):
    env = _env()
    generated = _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    cases = sorted({r.case for r in runs})
    grows = gate_rows(runs)
    counts = gate_counts(grows)
    manifest = {}
    case_summaries = []
    for case in cases:
        case_runs = [r for r in runs if r.case == case]
        crow = [g for g in grows if g["case"] == case]
        scene, scene_src = load_scene(case, case_runs)
        img_dir = site / "img" / _safe_name(case)
        page = case_figures(case, case_runs, scene, img_dir)
        groups, scales = dimensionless_groups(scene) if scene else ([], "no scene")
        metrics = sorted({m for r in case_runs if r.ok for m in r.metrics},
                         key=lambda m: (m not in MAIN_METRIC_PREFERENCE,
                                        MAIN_METRIC_PREFERENCE.index(m) if m in MAIN_METRIC_PREFERENCE else 0, m))
        cheapest = cheapest_passing(runs, case)
        latest = [r for r in case_runs if r.latest]
        summary = dict(
            name=case, href=f"{_safe_name(case)}.html", counts=gate_counts(crow), cheapest=cheapest,
            n_latest=len(latest), n_rows=len(case_runs), n_not_ok=sum(1 for r in latest if not r.ok),
            solvers=", ".join(sorted({r.solver for r in latest})),
        )
        case_summaries.append(summary)
        meta = scene.get("case", {}) if isinstance(scene.get("case"), dict) else {}
        html_text = env.get_template("case.html.j2").render(
            title=f"{case} — sph-validate report", case=summary, generated=generated,
            description=str(meta.get("description", "")), citation=str(meta.get("citation", "")),
            reference=str((scene.get("validation") or {}).get("reference", "")) if isinstance(scene.get("validation"), dict) else "",
            scene_rows=scene_rows(scene), scene_src=scene_src, groups=groups, scales=scales,
            figures=page.figures, notes=page.notes, orders=page.orders, surfaces=page.surfaces,
            surface_note=page.surface_note, gates=crow, gate_counts=summary["counts"],
            metrics=metrics, runs=run_rows(case_runs, metrics), main_metric=main_metric(case_runs) or "—",
            not_ok=[x for x in not_ok_rows(runs) if x["case"] == case], cases=_nav(cases),
        )
        (site / summary["href"]).write_text(html_text, encoding="utf-8")
        manifest.update(page.manifest)
    index = env.get_template("index.html.j2").render(
        title="sph-validate report", generated=generated, table=str(table_path), n_rows=len(runs),
        n_latest=sum(1 for r in runs if r.latest), counts=counts, gates=grows, cases=case_summaries,
        not_ok=not_ok_rows(runs), env=environment(runs),
        stability=stability_maps(table_path.parent / "stability", site / "img" / "stability"),
    )
    (site / "index.html").write_text(index, encoding="utf-8")
    (site / "figures.json").write_text(json.dumps(manifest, indent=1, sort_keys=True), encoding="utf-8")
    (site / MARKER).write_text("written by reports.build; a rebuild replaces this folder\n", encoding="utf-8")


def stability_maps(src: Path, img_dir: Path) -> list[dict]:
    """The stability maps `sph validate` wrote beside the table (validation.stability): each PNG is
    copied into the site with its cheapest stable setting (from the map's CSV)."""
    maps = []
    for png in sorted(src.glob("*.png")) if src.is_dir() else []:
        img_dir.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(png, img_dir / png.name)
        cheapest, counts = "—", ""
        csv = png.with_suffix(".csv")
        if csv.exists():
            df = pd.read_csv(csv)
            params = [c for c in df.columns if "." in c]
            st = df["status"].astype(str)
            counts = f"{int((st == 'stable').sum())} stable, {int((st != 'stable').sum())} unstable"
            if "cheapest" in df and df["cheapest"].astype(bool).any():
                row = df[df["cheapest"].astype(bool)].iloc[0]
                cheapest = ", ".join(f"{p} = {row[p]}" for p in params)
        maps.append(dict(src=f"img/stability/{png.name}", name=png.stem, cheapest=cheapest, counts=counts))
    return maps


def _nav(cases: list[str]) -> list[dict]:
    """Navigation entries (name, href) for the header of every page."""
    return [dict(name=c, href=f"{_safe_name(c)}.html") for c in cases]


# --------------------------------------------------------------------------------------------------
# CLI


def main_report(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="sph report", description="Rebuild the HTML report from the results table "
                                 "(runs nothing).")
    ap.add_argument("--table", default="results/results.parquet", help="results table (Parquet)")
    ap.add_argument("--out", default="reports/site", help="output folder (replaced as a whole)")
    ap.add_argument("--runs-root", default=None, help="folder that relative run_dir values are relative to "
                    "(default: cwd, then beside the table)")
    args = ap.parse_args(argv)
    try:
        build_report(args.table, args.out, runs_root=args.runs_root)
    except ReportInputError as exc:
        print(f"sph report: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":  # python -m reports.build
    sys.exit(main_report(sys.argv[1:]))
