"""What a case page says about the scene: the case file's settings, each variant's overrides, and the
dimensionless groups.

The scene shown is always the case file cases/<case>.toml, merged over the defaults and checked by
`sph.scene.load_scene` (never a run's scene: a variant run changed some of it). Each variant (a distinct
set of overrides in the table's `settings` column) is listed with the keys it changed, beside the case
file's value. The scene's `[validation] analysis` names the case's page module (reports/pages/).
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sph.scene import SceneError, load_scene
from validation import analytic

from .fmt import MISSING, finite, fmt, to_float
from .table import Run, read_run_json

REPO_ROOT = Path(__file__).resolve().parents[1]


@dataclass
class CaseScene:
    data: dict        # the scene as sections of keys ({} when there is none)
    source: str       # where it came from, shown on the page
    analysis: str     # [validation] analysis: "none", "dam_break", "droplet", "poiseuille"


def case_file(case: str, cases_dir: Path | None = None) -> Path | None:
    """cases_dir/<case>.toml; by default ./cases, then the repository's cases/."""
    bases = [Path(cases_dir)] if cases_dir else [Path.cwd() / "cases", REPO_ROOT / "cases"]
    return next((b / f"{case}.toml" for b in bases if (b / f"{case}.toml").is_file()), None)


def case_scene(case: str, case_runs: list[Run], cases_dir: Path | None = None) -> CaseScene:
    """The checked scene of cases/<case>.toml. Without a case file, the scene in summary.json of the
    newest ok run that changed nothing (a variant's scene is never shown as the case's)."""
    f = case_file(case, cases_dir)
    if f is not None:
        shown = f.relative_to(Path.cwd()) if f.is_relative_to(Path.cwd()) else f
        try:
            data = load_scene(f).to_dict()
        except SceneError as exc:
            return CaseScene({}, f"{shown}, which does not pass the scene check: {exc}", "none")
        return CaseScene(data, f"{shown} (the case file, checked by sph.scene.load_scene)", _analysis(data))
    plain = sorted((r for r in case_runs if r.ok and r.run_dir and not r.settings), key=lambda r: r.when)
    for r in reversed(plain):
        s = read_run_json(r.run_dir / "summary.json")
        if isinstance(s, dict) and isinstance(s.get("scene"), dict):
            return CaseScene(s["scene"], f"summary.json of run {r.short_key} (no case file {case}.toml "
                             "found; that run changed no setting)", _analysis(s["scene"]))
    return CaseScene({}, f"no scene found (no case file {case}.toml, no run without overrides)", "none")


def _analysis(data: dict) -> str:
    v = data.get("validation")
    return str(v.get("analysis", "none")) if isinstance(v, dict) else "none"


def scene_rows(scene: dict) -> list[dict]:
    rows = []
    for section, body in scene.items():
        if isinstance(body, dict):
            for k, v in body.items():
                rows.append(dict(section=str(section), key=str(k), value=scene_value(v)))
        else:
            rows.append(dict(section="", key=str(section), value=scene_value(body)))
    return rows


def scene_value(v) -> str:
    if isinstance(v, float):
        return fmt(v, 6)
    if isinstance(v, (list, dict)):
        return json.dumps(v, separators=(", ", ": "))
    return str(v)


def variant_rows(case_runs: list[Run], scene: dict) -> list[dict]:
    """One row per variant of the case: the overrides it ran with ("section.key" -> value) beside the
    case file's value, and its runs."""
    rows = []
    for key in sorted({r.settings_key for r in case_runs if r.settings}):
        rs = sorted((r for r in case_runs if r.settings_key == key), key=lambda r: r.when)
        overrides = []
        for dotted, value in sorted(rs[0].settings.items()):
            sec, _, k = dotted.partition(".")
            body = scene.get(sec)
            was = scene_value(body[k]) if isinstance(body, dict) and k in body else MISSING
            overrides.append(dict(key=dotted, case_value=was, value=scene_value(value)))
        rows.append(dict(label=rs[0].settings_label, overrides=overrides,
                         solvers=", ".join(sorted({r.solver for r in rs})),
                         resolutions=", ".join(fmt(x) for x in sorted({r.resolution for r in rs if finite(r.resolution)})),
                         runs=[dict(run_key=r.run_key, short_key=r.short_key, status=r.status) for r in rs]))
    return rows


def _vec_norm(v) -> float:
    if isinstance(v, (list, tuple)):
        try:
            return float(np.linalg.norm(np.asarray(v, dtype=float)))
        except (TypeError, ValueError):
            return 0.0
    return 0.0


def _wall_speed(scene: dict) -> float:
    """The fastest boundary of a scene: |geometry.wall_velocity| of a face, |velocity| or |angular_velocity| times
    the largest semi-axis of an obstacle; 0 when nothing moves."""
    geo = scene.get("geometry", {})
    wv = geo.get("wall_velocity", {})
    speeds = [_vec_norm(v) for v in (wv.values() if isinstance(wv, dict) else ())]
    for o in geo.get("obstacles", []) if isinstance(geo.get("obstacles"), list) else ():
        if isinstance(o, dict):
            speeds.append(_vec_norm(o.get("velocity")))
            axes = o.get("semi_axes")
            if isinstance(axes, (list, tuple)) and axes:
                speeds.append(abs(to_float(o.get("angular_velocity", 0.0))) * max(to_float(a) for a in axes))
    return max((v for v in speeds if finite(v)), default=0.0)


def _velocity_scale(L, nu, g, F, sigma, rho, wall=0.0, tg=0.0):
    """(U, how) or (None, ""): the first of the body-force, gravity, capillary, wall and initial-vortex speeds that
    applies."""
    if F > 0 and finite(nu) and nu > 0:
        return analytic.poiseuille_umax(F, nu, L), "U = |F| L²/(8ν) (plane-Poiseuille centre-line speed)"
    if g > 0:
        return math.sqrt(2 * g * L), "U = √(2gL) (the speed of T = t√(2g/L))"
    if sigma > 0:
        return math.sqrt(sigma / (rho * L)), "U = √(σ/(ρL)) (capillary speed)"
    if wall > 0:
        return wall, "U = the fastest wall's speed (a lid, a plate, a rotating cylinder's Ω R)"
    if tg > 0:
        return tg, "U = initial.U (the Taylor-Green vortex's initial amplitude)"
    return None, ""


def dimensionless_groups(scene: dict) -> tuple[list[dict], str]:
    """Re, We, Bo, Fr, Oh (and the Mach number of the artificial sound speed) from scene values.

    Length L = case.length_scale. Velocity U, first that applies:
      body force F: U = |F| L²/(8ν), the plane-Poiseuille centre-line speed (validation.analytic);
      gravity g:    U = √(2 g L), the speed in T = t √(2g/L) (dam break, L = a);
      σ > 0:        U = √(σ/(ρ L)), the capillary speed;
      moving walls: U = the fastest wall's speed (the cavity's lid: Re = U L/ν = 100, Couette's plate);
      Taylor-Green: U = initial.U.
    Returns (rows, description of the scales used).
    """
    import fluids.constants
    import fluids.core as fc

    case, fluid, phys = scene.get("case", {}), scene.get("fluid", {}), scene.get("physics", {})
    L = to_float(case.get("length_scale", float("nan")))
    rho = to_float(fluid.get("rho0", float("nan")))
    nu = to_float(fluid.get("nu", float("nan")))
    sigma = to_float(fluid.get("sigma", 0.0))
    g = _vec_norm(phys.get("gravity"))
    F = _vec_norm(phys.get("body_force"))
    c0 = to_float(phys.get("c0", float("nan")))
    if not (finite(L) and L > 0 and finite(rho) and rho > 0):
        return [], "case.length_scale or fluid.rho0 missing: no groups"
    st = str(phys.get("surface_tension", "none")) != "none" or not phys
    sigma = sigma if (finite(sigma) and sigma > 0 and st) else 0.0
    init = scene.get("initial", {})
    tg = to_float(init.get("U", 0.0)) if init.get("field") == "taylor_green" else 0.0
    U, how = _velocity_scale(L, nu, g, F, sigma, rho, _wall_speed(scene), abs(tg) if finite(tg) else 0.0)
    rows = []

    def add(name, value, formula):
        if value is not None and finite(value):
            rows.append(dict(name=name, value=fmt(value, 3), formula=formula))

    if U is not None and finite(nu) and nu > 0:
        add("Re", fc.Reynolds(V=U, D=L, nu=nu), "U L/ν (fluids.core.Reynolds)")
    if U is not None and sigma > 0:
        add("We", fc.Weber(V=U, L=L, rho=rho, sigma=sigma), "ρ U² L/σ (fluids.core.Weber)")
    if g > 0 and sigma > 0:
        # fluids.core.Bond uses standard gravity; rescale to the scene's |g|
        add("Bo", fc.Bond(rhol=rho, rhog=0.0, sigma=sigma, L=L) * g / fluids.constants.g,
            "ρ g L²/σ (fluids.core.Bond, rescaled to the scene's g)")
    if U is not None and g > 0:
        add("Fr", fc.Froude(V=U, L=L, g=g), "U/√(gL) (fluids.core.Froude)")
    if sigma > 0 and finite(nu) and nu > 0:
        add("Oh", fc.Ohnesorge(L=L, rho=rho, mu=rho * nu, sigma=sigma), "μ/√(ρσL) (fluids.core.Ohnesorge)")
    if U is not None and finite(c0) and c0 > 0:
        add("Ma", U / c0, "U/c0 (artificial sound speed of the EOS)")
    scales = f"L = case.length_scale = {fmt(L)} m; " + (f"{how} = {fmt(U, 3)} m/s" if U is not None
                                                      else "no velocity scale (no force, gravity, σ, moving wall or vortex)")
    return rows, scales
