"""Entry points: `run_interfoam` (one cached interFoam run -> a results row), `run_icofoam` (the same for the
single-phase cases: cavity, Couette, Taylor-Green; validation/openfoam/icofoam.py) and `main_foam` (the CLI).

Cache: runs/openfoam/<case>/<key>/ under the repository root, or under $SPH_RUNS_DIR (then
$SPH_RUNS_DIR/openfoam/<case>/<key>/), or under `out_root` when given. The key hashes the scene dict
(`Scene.to_dict()`, reduced to the sections and keys the case generator reads: FOAM_SCENE_KEYS), the
resolution, the OpenFOAM version and the case generator's version, so an unchanged call reuses
`summary.json`; `force=True` reruns. Only "ok" results are reused. Each run folder holds the case (0/constant/system, logs, the last time written), series.csv
(or profiles.csv), probes.csv for a scene with pressure probes (SPH's format: t, Pa per probe; an "impact"
scene's series.csv is then its impact table, validation.cases.impact_series), fit.json for drops, summary.json (the row plus the scene) and provenance.json.
"""
from __future__ import annotations

import argparse
import hashlib
import json
import math
import os
import platform
import shutil
import sys
import time
from pathlib import Path

from sph.io import read_json

from .. import rows
from . import extract
from . import probes as foam_probes
from .case import GENERATOR_VERSION, CaseError, case_kind, write_case
from .env import available, openfoam_version
from .runner import FoamRunError, prune_times, run_case

REPO_ROOT = Path(__file__).resolve().parents[2]
SUMMARY = "summary.json"


def runs_root(out_root=None):
    if out_root is not None:
        return Path(out_root)
    env = os.environ.get("SPH_RUNS_DIR")
    return (Path(env) if env else REPO_ROOT / "runs") / "openfoam"


# The parts of the scene dict that the interFoam case generator reads. SPH-only numerics (kernel, c0,
# density diffusion, shifting, ...) are left out of the key so that tuning the SPH solver does not
# invalidate every interFoam reference. Add a key here whenever case.py starts reading it.
FOAM_SCENE_KEYS = {
    "case": None, "fluid": None, "geometry": None,          # None: the whole section
    "physics": ("gravity", "body_force", "wall_slip"),
    "numerics": ("t_end",),
    "output": ("interval",),
}


# Keys that enter only for a scene with probes (output.probes not empty): the probes function object, the
# step cap and what the run's record is reduced to. A scene without probes keeps the key it had before
# interFoam read probes, so its cached runs stay valid.
FOAM_PROBE_KEYS = {"output": ("probes", "probe_interval"), "validation": ("analysis",)}


def foam_relevant(scene_dict):
    """The projection of a scene dict onto FOAM_SCENE_KEYS (what the interFoam case depends on), plus
    FOAM_PROBE_KEYS when the scene has probes."""
    out = {}
    for sec, keys in FOAM_SCENE_KEYS.items():
        table = scene_dict.get(sec, {})
        out[sec] = table if keys is None else {k: table.get(k) for k in keys}
    if scene_dict.get("output", {}).get("probes"):
        for sec, keys in FOAM_PROBE_KEYS.items():
            out.setdefault(sec, {}).update({k: scene_dict.get(sec, {}).get(k) for k in keys})
    return out


def cache_key(scene_dict, resolution, version=None, options=None):
    """16 hex digits of sha256 over the scene's interFoam-relevant part (`foam_relevant`), the resolution,
    the OpenFOAM version and the case generator's version.

    `options`: non-default case options (e.g. {"symmetric": False}); None/{} leaves the key unchanged.
    """
    d = {"scene": foam_relevant(scene_dict), "resolution": float(resolution),
         "openfoam": version if version is not None else openfoam_version(), "generator": GENERATOR_VERSION}
    if options:
        d["options"] = options
    payload = json.dumps(d, sort_keys=True, default=str)
    return hashlib.sha256(payload.encode()).hexdigest()[:16]


def _versions():
    import foamlib
    import pyvista

    return {"openfoam": openfoam_version(), "foamlib": foamlib.__version__, "pyvista": pyvista.__version__,
            "python": platform.python_version()}


def _write_json(path, obj):
    from sph.io import write_json

    write_json(path, obj)


def _write_csv(path, frame):
    from sph.io import write_csv

    write_csv(path, frame)


def _clean(v):
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def load_scene_for(scene_path, resolution, overrides=None):
    from sph.scene import load_scene

    ov = {"numerics.resolution": float(resolution)}
    ov.update(overrides or {})
    return load_scene(scene_path, ov)


def run_interfoam(scene_path, resolution, out_root=None, np=1, force=False, progress=True,
                  overrides=None, symmetric=True, keep_times=False, timeout=None):
    """Run (or reuse) interFoam for one scene at `resolution` cells per case.length_scale.

    Returns the results row (see module doc of validation.openfoam); status "failed" rows carry the
    reason and the log's tail (their summary.json is written, but the next call reruns them). Raises SceneError/CaseError for bad input and
    RuntimeError when OpenFOAM is not available.
    """
    ok, why = available()
    if not ok:
        raise RuntimeError(f"OpenFOAM not available: {why}")
    resolution = float(resolution)
    if not resolution > 0:
        raise ValueError(f"resolution must be > 0, got {resolution}")
    np = int(np)
    if np < 1:
        raise ValueError(f"np must be >= 1, got {np}")
    scene = load_scene_for(scene_path, resolution, overrides)
    kind = case_kind(scene)
    sd = scene.to_dict()
    version = openfoam_version()
    key = cache_key(sd, resolution, version, None if symmetric else {"symmetric": False})
    run_dir = runs_root(out_root) / scene.name / key
    summary_path = run_dir / SUMMARY
    if summary_path.exists() and not force:
        row = read_json(summary_path)
        row.pop("scene", None)
        if row.get("status") == "ok":          # failed runs are recorded but rerun on the next call
            return row
    if run_dir.exists():
        shutil.rmtree(run_dir)
    case_dir = run_dir / "case"
    case_dir.mkdir(parents=True)
    plan = write_case(scene, resolution, case_dir, np_procs=np, symmetric=symmetric)
    label = f"{scene.name} r={resolution:g}" + (f" np={np}" if np > 1 else "")
    steps, wall, status, reason = 0, float("nan"), "ok", ""
    t0 = time.perf_counter()
    rl = None
    metrics = {}
    try:
        rl = run_case(case_dir, plan["t_end"], np_procs=np, label=label, progress=progress,
                      timeout=timeout)
        steps = rl.steps
        wall = rl.wall.get("interFoam", float("nan"))
        metrics = _extract(kind, scene, plan, case_dir, run_dir)
    except FoamRunError as e:
        status, reason = "failed", e.reason + ("\n" + e.tail if e.tail else "")
        if progress:
            print(f"[interfoam {label}] FAILED: {e.reason}", file=sys.stderr)
    except (RuntimeError, ValueError) as e:          # extraction / fit failure
        status, reason = "failed", f"extraction: {e}"
    total = time.perf_counter() - t0
    row = rows.row(run_key=key, case=scene.name, solver="interfoam", resolution=resolution,
                   n=plan["grid"].n_cells, steps=steps, wall_time_s=_clean(wall), status=status,
                   status_reason=reason, metrics={k: _clean(v) for k, v in metrics.items()},
                   run_dir=run_dir, versions=_versions())
    if row["status"] == "ok" and not keep_times:
        prune_times(case_dir)
    _write_json(run_dir / "provenance.json", {
        "openfoam": version, "solver": "interFoam", "mesh_cells": plan["grid"].n_cells,
        "mesh_shape": list(plan["grid"].shape), "cells_per_length_scale": resolution,
        "symmetry_axes": ["xyz"[a] for a in plan["symmetry_axes"]], "np": np,
        "decomposition": plan.get("decomposition"),
        "commands": rl.commands if rl else [], "tool_wall_s": rl.wall if rl else {},
        "total_wall_s": total, "steps": row["steps"], "date": row["timestamp"],
        "machine": row["machine"], "scene_path": str(scene_path), "generator_version": GENERATOR_VERSION,
        "status": row["status"],
    })
    _write_json(summary_path, {**row, "scene": sd})
    return row


def _extract(kind, scene, plan, case_dir, run_dir):
    """The run's tables and metrics: the scene's analysis' (its recipe, case_kind); none without an analysis
    (probes.csv only, for a scene with probes), as an SPH run of the scene has none."""
    L = scene["case"]["length_scale"]
    if plan["probes"]:
        raw = foam_probes.read_probes(case_dir, [p["name"] for p in plan["probes"]])
        _write_csv(run_dir / "probes.csv", raw)
    if scene["validation"]["analysis"] == "none":
        return {}
    if plan["probes"]:
        if scene["validation"]["analysis"] == "impact":
            from ..cases import impact_series
            from ..metrics import impact_metrics

            series = impact_series(scene, raw)
            _write_csv(run_dir / "series.csv", series)
            return impact_metrics(series)
    if kind == "dam_break":
        series = extract.dam_break_series(case_dir, plan, L)
        _write_csv(run_dir / "series.csv", series)
        return extract.dam_break_metrics(series)
    if kind == "droplet":
        series = extract.droplet_series(case_dir, plan)
        _write_csv(run_dir / "series.csv", series)
        metrics, fit = extract.droplet_metrics(series, plan["sigma"], plan["rho_water"], plan["nu_water"],
                                               L, plan["dim"])
        _write_json(run_dir / "fit.json", fit)
        return metrics
    prof = extract.poiseuille_profiles(case_dir, plan, L)
    _write_csv(run_dir / "profiles.csv", prof)
    F = math.sqrt(sum(f * f for f in plan["body_force"]))
    return extract.poiseuille_metrics(prof, F, plan["nu_water"], L)


def main_foam(argv=None):
    """`sph foam CASE.toml --resolution N [--np N] [--force]`: run one case, print its metrics."""
    ap = argparse.ArgumentParser(prog="sph foam", description="Run one scene with OpenFOAM interFoam "
                                 "(cached under the project's runs/openfoam/) and print its metrics. The suite's "
                                 "recipes: the scene's [validation] analysis picks one (dam_break, impact, droplet "
                                 "or poiseuille; analysis \"none\": the case name, dam_break*, droplet* or "
                                 "poiseuille*, and no metrics), which meshes the domain's box (no obstacles); the "
                                 "cavities, Couette and Taylor-Green run in icoFoam through `sph validate` only.")
    ap.add_argument("scene", help="scene file, e.g. cases/dam_break_2d.toml")
    ap.add_argument("--resolution", type=float, required=True, help="cells per case.length_scale")
    ap.add_argument("--np", type=int, default=1, help="MPI processes (default 1: serial)")
    ap.add_argument("--force", action="store_true", help="rerun even if a cached result exists")
    ap.add_argument("--out-root", default=None,
                    help="cache root (default: runs/openfoam under the project root, or $SPH_RUNS_DIR/openfoam)")
    ap.add_argument("--quiet", action="store_true", help="no progress lines")
    try:
        args = ap.parse_args(argv)
    except SystemExit as e:
        return int(e.code or 0)
    from sph.scene import SceneError

    if not Path(args.scene).is_file():
        print(f"error: scene file not found: {args.scene}", file=sys.stderr)
        return 2
    if not args.resolution > 0 or not math.isfinite(args.resolution):
        print(f"error: --resolution must be a positive number, got {args.resolution}", file=sys.stderr)
        return 2
    if args.np < 1:
        print(f"error: --np must be >= 1, got {args.np}", file=sys.stderr)
        return 2
    ok, why = available()
    if not ok:
        print(f"error: OpenFOAM not available: {why}", file=sys.stderr)
        return 2
    try:
        row = run_interfoam(args.scene, args.resolution, out_root=args.out_root, np=args.np,
                            force=args.force, progress=not args.quiet)
    except (SceneError, CaseError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(f"{row['case']}  resolution {row['resolution']:g}  cells {row['n']}  steps {row['steps']}  "
          f"wall {row['wall_time_s'] if row['wall_time_s'] is None else round(row['wall_time_s'], 2)} s  "
          f"status {row['status']}")
    for k, v in row.items():
        if k.startswith("m_"):
            print(f"  {k:24s} {v:.6g}" if isinstance(v, (int, float)) else f"  {k:24s} {v}")
    print(f"  run_dir {row['run_dir']}")
    if row["status"] != "ok":
        print(row["status_reason"], file=sys.stderr)
        return 1
    return 0


def run_icofoam(scene_path, resolution, out_root=None, force=False, progress=True, overrides=None, timeout=None):
    """Run (or reuse) icoFoam for a single-phase scene (validation.openfoam.icofoam: cavity*, couette*,
    taylor_green*) at `resolution` cells per case.length_scale; the results row has solver "icofoam". Cached
    like run_interfoam (the key adds the solver and the icoFoam generator's version)."""
    from . import icofoam

    ok, why = available()
    if not ok:
        raise RuntimeError(f"OpenFOAM not available: {why}")
    resolution = float(resolution)
    if not resolution > 0:
        raise ValueError(f"resolution must be > 0, got {resolution}")
    scene = load_scene_for(scene_path, resolution, overrides)
    kind = icofoam.icofoam_kind(scene)  # by the name, as validation.jobs.foam_solver picks icoFoam
    analysis = scene["validation"]["analysis"]
    if kind is None:
        raise CaseError(f"no icoFoam recipe for case {scene.name!r} (its name picks one: {', '.join(icofoam.KINDS)})")
    if analysis != kind:
        raise CaseError(f'{scene.path}: [validation] analysis = "{analysis}": case {scene.name!r} gets the icoFoam '
                        f'recipe "{kind}" (by its name), which measures analysis "{kind}" only')
    from ..cases import analysis_for

    analysis_for(scene)  # the analysis's own refusal (the channel's width for couette, ...)
    sd = scene.to_dict()
    version = openfoam_version()
    key = cache_key(sd, resolution, version, icofoam.key_options(scene))
    run_dir = runs_root(out_root) / scene.name / key
    summary_path = run_dir / SUMMARY
    if summary_path.exists() and not force:
        row = read_json(summary_path)
        row.pop("scene", None)
        if row.get("status") == "ok":
            return row
    if run_dir.exists():
        shutil.rmtree(run_dir)
    case_dir = run_dir / "case"
    case_dir.mkdir(parents=True)
    plan = icofoam.write_icofoam_case(scene, resolution, case_dir)
    label = f"{scene.name} r={resolution:g}"
    steps, wall, status, reason, metrics, rl = 0, float("nan"), "ok", "", {}, None
    t0 = time.perf_counter()
    try:
        rl = run_case(case_dir, plan["t_end"], label=label, progress=progress, timeout=timeout, solver="icoFoam")
        steps, wall = rl.steps, rl.wall.get("icoFoam", float("nan"))
        if plan["kind"] == "cavity":
            from ..cavity import lid

            prof, series, metrics = icofoam.cavity_results(case_dir, plan, round(lid(scene)[2]))
            _write_csv(run_dir / "profiles.csv", prof)
            _write_csv(run_dir / "series.csv", series)
        elif plan["kind"] == "couette":
            prof, metrics = icofoam.couette_results(case_dir, plan, scene["geometry"]["wall_velocity"]["y+"][0])
            _write_csv(run_dir / "profiles.csv", prof)
        else:
            from sph.initial import wavenumber

            series, metrics = icofoam.taylor_green_results(case_dir, plan, wavenumber(scene))
            _write_csv(run_dir / "series.csv", series)
    except FoamRunError as e:
        status, reason = "failed", e.reason + ("\n" + e.tail if e.tail else "")
        if progress:
            print(f"[icofoam {label}] FAILED: {e.reason}", file=sys.stderr)
    except (RuntimeError, ValueError, KeyError) as e:
        status, reason = "failed", f"extraction: {e}"
    row = rows.row(run_key=key, case=scene.name, solver="icofoam", resolution=resolution,
                   n=plan["grid"].n_cells, steps=steps, wall_time_s=_clean(wall), status=status,
                   status_reason=reason, metrics={k: _clean(v) for k, v in metrics.items()},
                   run_dir=run_dir, versions=_versions())
    if row["status"] == "ok":
        prune_times(case_dir)
    _write_json(run_dir / "provenance.json", {
        "openfoam": version, "solver": "icoFoam", "mesh_cells": plan["grid"].n_cells,
        "mesh_shape": list(plan["grid"].shape), "cells_per_length_scale": resolution, "deltaT": plan["dt"],
        "commands": rl.commands if rl else [], "tool_wall_s": rl.wall if rl else {},
        "total_wall_s": time.perf_counter() - t0, "steps": row["steps"], "date": row["timestamp"],
        "machine": row["machine"], "scene_path": str(scene_path), "generator_version": icofoam.GENERATOR_VERSION,
        "status": row["status"],
    })
    _write_json(summary_path, {**row, "scene": sd})
    return row
