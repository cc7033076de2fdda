"""What every case page has, whatever its analysis: the page being built, its figures' bookkeeping,
the main error metric, convergence plots with the observed order, and cost against error.

Only the latest ok runs reach a figure; `Page.figure` records which runs each PNG plots (figures.json).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from validation.metrics import observed_order

from .. import figures as F
from ..fmt import finite, fmt, safe_name
from ..scene import CaseScene
from ..table import Run, read_run_json, sort_key

# A metric is an error (and so gets a convergence plot) when its name contains one of these.
ERROR_HINTS = ("rms", "err", "l2", "linf")
MAX_SERIES_RUNS = 6  # lines per time-series figure


@dataclass
class Page:
    case: str
    case_runs: list[Run]
    scene: CaseScene
    img_dir: Path
    figures: list = field(default_factory=list)        # {"src", "title", "caption", "alt"}
    notes: list = field(default_factory=list)          # strings shown under "figures"
    orders: list = field(default_factory=list)         # observed orders, printed
    surfaces: list = field(default_factory=list)       # {"src", "title"} | {"error"}
    surface_note: str = ""
    manifest: dict = field(default_factory=dict)       # figure -> run keys plotted

    @property
    def ok_latest(self) -> list[Run]:
        return sorted((r for r in self.case_runs if r.latest and r.ok), key=sort_key)

    def src(self, name: str) -> str:
        """Where an image of this page lies, relative to the site root."""
        return f"img/{safe_name(self.case)}/{name}"

    def figure(self, name: str, title: str, caption: str, runs: list[Run]) -> Path:
        """Enter a figure on the page; returns the PNG path to draw it into."""
        src = self.src(name)
        self.figures.append(dict(src=src, title=title, caption=caption, alt=title))
        self.manifest[src] = dict(title=title, run_keys=[r.run_key for r in runs])
        return self.img_dir / name


def run_scene(page: Page, r: Run) -> dict:
    """The scene run `r` ran (summary.json), else the case file's."""
    s = read_run_json(r.run_dir / "summary.json") if r.run_dir else None
    return s["scene"] if isinstance(s, dict) and isinstance(s.get("scene"), dict) else page.scene.data


def series_runs(page: Page) -> list[Run]:
    """The latest ok runs with a folder, at most MAX_SERIES_RUNS (the finest first). The latest ok runs whose
    folder is not found are named in a note beside the figures they are left out of (a run's line vanished from
    the dam-break front without a word, the runs table's "(not found)" the only trace)."""
    lost = [r for r in page.ok_latest if not r.run_dir]
    note = ("Left out of the figures below (they are drawn from each run's folder): "
            + "; ".join(f"run {r.short_key} ({r.label}): its folder {r.run_dir_raw or '(none in the table)'} was "
                        "not found" for r in lost) + " (sph report --runs-root says where relative folders lie).")
    if lost and note not in page.notes:
        page.notes.append(note)
    rs = [r for r in page.ok_latest if r.run_dir]
    if len(rs) > MAX_SERIES_RUNS:
        rs = sorted(rs, key=lambda r: (-(r.resolution if finite(r.resolution) else 0), r.solver))[:MAX_SERIES_RUNS]
    return sorted(rs, key=sort_key)


def main_metric(case_runs: list[Run], preference: tuple) -> str | None:
    """The first of `preference` that an ok run has, else the first error metric by name."""
    have = {m for r in case_runs if r.ok for m in r.metrics}
    for m in preference:
        if m in have:
            return m
    errs = sorted(m for m in have if any(h in m for h in ERROR_HINTS))
    return errs[0] if errs else None


def metric_order(case_runs: list[Run], preference: tuple) -> list[str]:
    """Every metric of the ok runs: `preference` first, in its order, then by name."""
    have = {m for r in case_runs if r.ok for m in r.metrics}
    return [m for m in preference if m in have] + sorted(have - set(preference))


def error_metrics(case_runs: list[Run], preference: tuple) -> list[str]:
    return [m for m in metric_order(case_runs, preference) if any(h in m for h in ERROR_HINTS)]


def order_fit(resolutions, errors):
    """(p, c) of log|e| = c − p·log(resolution), p from validation.metrics.observed_order and c the
    least-squares intercept for that slope; None with fewer than two distinct resolutions."""
    r = np.asarray(resolutions, dtype=float)
    e = np.abs(np.asarray(errors, dtype=float))
    keep = np.isfinite(r) & np.isfinite(e) & (r > 0) & (e > 0)
    r, e = r[keep], e[keep]
    if len(np.unique(r)) < 2:
        return None
    p = observed_order(r, e)
    return p, float(np.mean(np.log(e)) + p * np.mean(np.log(r)))


def order_note(errors, order):
    """What an observed order does not say by itself: that the error grows with resolution (p < 0), or that
    a signed error changes sign between resolutions (its |e| passes through zero: the slope of log|e| is no
    order); "" otherwise."""
    e = np.asarray(errors, dtype=float)
    e = e[np.isfinite(e) & (e != 0)]
    if np.any(e > 0) and np.any(e < 0):
        return "the signed error changes sign between resolutions: |e| passes through zero, no order"
    if order < 0:
        return "the error grows with resolution: no order of convergence"
    return ""


def convergence_figures(page: Page, preference: tuple):
    """One log-log figure per error metric: each (solver, settings) over its resolutions, with its order."""
    ok_latest = page.ok_latest
    for m in error_metrics(page.case_runs, preference):
        groups, used = [], []
        for key in sorted({(r.solver, r.settings_label) for r in ok_latest}):
            rs = sorted((r for r in ok_latest if (r.solver, r.settings_label) == key and m in r.metrics
                         and finite(r.resolution) and r.resolution > 0 and r.metrics[m] != 0),
                        key=lambda r: r.resolution)
            if not rs:
                continue
            res, err = [r.resolution for r in rs], [r.metrics[m] for r in rs]
            g = dict(label=f"{key[0]} {key[1]}", solver=key[0], res=res, err=err, order=None, intercept=None)
            fitted = order_fit(res, err)
            if fitted:
                g["order"], g["intercept"] = fitted
                page.orders.append(dict(metric=m, group=g["label"], order=f"{fitted[0]:.2f}",
                                        resolutions=", ".join(fmt(x) for x in res),
                                        note=order_note(err, fitted[0])))
            groups.append(g)
            used += rs
        if any(g["order"] is not None for g in groups):
            out = page.figure(f"convergence_{safe_name(m)}.png", f"Convergence of {m}",
                              f"|{m}| against resolution (log-log) for the latest ok runs; dashed: least-squares "
                              "fit of log|e| = c − p·log(resolution), p the observed order.", used)
            F.convergence(groups, m, out)
        elif groups:
            page.notes.append(f"No convergence plot for {m}: fewer than two resolutions with ok runs.")


def cost_figure(page: Page, mm: str | None):
    """Wall time against the main error metric `mm`, with the Pareto front."""
    pts = [r for r in page.ok_latest
           if mm and mm in r.metrics and finite(r.wall) and r.wall > 0 and r.metrics[mm] != 0]
    if not pts:
        page.notes.append("No cost/error plot: no latest ok run has a wall time and a main error metric.")
        return
    out = page.figure("speed_vs_error.png", f"Wall time against {mm}",
                      f"Wall time against |{mm}| (the case's main error metric) for every latest ok run; "
                      "circles SPH, squares interFoam; green: the Pareto front (no other run is both faster "
                      "and more accurate).", pts)
    F.speed_vs_error([dict(solver=r.solver, err=r.metrics[mm], wall=r.wall,
                           label=f"r={fmt(r.resolution, 3)}") for r in pts], mm, out)
