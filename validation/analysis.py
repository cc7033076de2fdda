"""Run a scene with an analysis, then rewrite its summary.json with what the analysis measured.

An analysis is an observer of `sph.run.run_scene` (`times()`, `observe(sim)`, optionally `on_step(sim)`
and `probes`, the sph.probes.Probes that the run then samples and checkpoints for it) with `finish()` ->
(files, metrics): tables to write into the run folder and the `m_*` numbers. `finish()` is called for runs
that end "ok", and for unstable runs too when the analysis sets `measures_unstable_runs = True` (the
stability monitor: what it saw before the failure).
"""
from pathlib import Path

from sph import io
from sph.run import run_scene


def write_files(out_dir, files):
    """Write an analysis's files: {name.csv: DataFrame, name.json: dict}."""
    for name, obj in files.items():
        if name.endswith(".csv"):
            io.write_csv(Path(out_dir) / name, obj)
        else:
            io.write_json(Path(out_dir) / name, obj)


def run_analysed(scene, out_dir, analysis, annotate=None, **run_kw):
    """`run_scene` with `analysis` observing (None: no analysis); summary["metrics"] gets its metrics,
    `annotate(summary, metrics)` -> a dict of further summary entries; summary.json is rewritten.

    `run_kw`: progress, sim, resume of `run_scene`. Returns (summary, sim) as `run_scene` does."""
    observers = [analysis] if analysis is not None else []
    summary, sim = run_scene(scene, out_dir, observers=observers, on_step=getattr(analysis, "on_step", None),
                             probes=getattr(analysis, "probes", None), **run_kw)
    metrics = {}
    if analysis is not None and (summary["status"] == "ok" or getattr(analysis, "measures_unstable_runs", False)):
        files, metrics = analysis.finish()
        write_files(out_dir, files)
        summary["files"] = sorted(files)  # what a later run into this folder removes first (sph.run)
    summary["metrics"] = metrics
    if annotate is not None:
        summary.update(annotate(summary, metrics))
    io.write_json(Path(out_dir) / "summary.json", summary)
    return summary, sim

