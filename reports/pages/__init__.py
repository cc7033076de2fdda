"""Case pages, one module per analysis kind, chosen by the case file's `[validation] analysis`.

    dam_break   front Z(T), height H(τ) against Martin & Moyce (1952)
    droplet     semi-axes a(t), fitted damped cosine, Lamb's ω and β
    droplet_rest  inside pressure against σ/R, spurious speeds, shape moment m4 of a drop at rest
    poiseuille  velocity profiles u(y) against the series solution
    impact      wall pressure at each sensor against Lobovsky et al. (2014)
    taylor_green  decay of the vortex's amplitude, maximum speed and energy against the exact rate (SPH and icoFoam)
    couette     velocity profiles u(y) against the start-up series (SPH and icoFoam)
    cavity      centre-line profiles of the lid-driven cavity against Ghia et al. (1982) (SPH and icoFoam)
    taylor_couette  u_theta(r) between a rotating inner cylinder and an outer one at rest against the start-up series

Each module has ANALYSIS (its key in validation.cases.ANALYSES), MAIN_METRICS (the case's main error
metric is the first of these a run has) and series_figures(page) -> bool (False: nothing to plot). Every
page then gets the convergence plots, cost against error and the free surface (pages.common,
pages.surface). A case whose analysis is "none" gets only those. Adding a page: one module, one entry.
"""
from __future__ import annotations

from pathlib import Path

from ..scene import CaseScene
from ..table import Run
from . import cavity, couette, dam_break, droplet, droplet_rest, impact, poiseuille, taylor_couette, taylor_green
from .common import Page, convergence_figures, cost_figure, main_metric, metric_order
from .surface import surface_frames

PAGES = {m.ANALYSIS: m for m in (dam_break, droplet, droplet_rest, impact, poiseuille, taylor_green, couette, cavity,
                                  taylor_couette)}
ALL_MAIN_METRICS = tuple(m for p in PAGES.values() for m in p.MAIN_METRICS)


def main_metrics(scene: CaseScene) -> tuple:
    """The metric preference of the case's analysis; every page's when it has none."""
    page = PAGES.get(scene.analysis)
    return page.MAIN_METRICS if page else ALL_MAIN_METRICS


def case_page(case: str, case_runs: list[Run], scene: CaseScene, img_dir: Path) -> Page:
    """All figures and notes of one case page (the images are written into img_dir)."""
    page = Page(case=case, case_runs=case_runs, scene=scene, img_dir=img_dir)
    kind = PAGES.get(scene.analysis)
    if kind is None:
        page.notes.append(f"No time series: the case's analysis is {scene.analysis!r}, which has no page "
                          f"module (reports/pages: {', '.join(sorted(PAGES))}).")
    elif not kind.series_figures(page):
        page.notes.append("No time series: no latest ok run of this case has a series.csv/profiles.csv "
                          "with the columns the report plots.")
    preference = main_metrics(scene)
    convergence_figures(page, preference)
    cost_figure(page, main_metric(case_runs, preference))
    surface_frames(page)
    return page


__all__ = ["PAGES", "Page", "case_page", "main_metric", "main_metrics", "metric_order"]
