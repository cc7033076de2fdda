"""Poiseuille page ([validation] analysis = "poiseuille"): u(y) of profiles.csv at the probe times
against u_ref, the series solution the analysis wrote beside it (validation.analytic.poiseuille_u)."""
from __future__ import annotations

from .. import figures as F
from ..fmt import finite, safe_name
from ..table import read_run_csv
from .common import Page, series_runs

ANALYSIS = "poiseuille"
MAIN_METRICS = ("l2_steady", "linf_steady")


def series_figures(page: Page, quantity: str = "u(y)", axes: tuple = ("u [m/s]", "y [m]"), coord: str = "y",
                   older: tuple = ()) -> bool:
    """One profile figure per solver (its finest run); `quantity`, `axes`: what u and the profile's coordinate
    are; `coord`: the coordinate's column in profiles.csv (`older`: its names in runs written before)."""
    prof_runs = []
    for r in series_runs(page):
        p = read_run_csv(r.run_dir / "profiles.csv")
        old = [c for c in older if p is not None and coord not in p.columns and c in p.columns]
        if old:
            p = p.rename(columns={old[0]: coord})
        if p is not None and {"t", coord, "u", "u_ref"} <= set(p.columns):
            prof_runs.append((r, p))
    # one profile figure per solver: its finest run
    for solver in sorted({r.solver for r, _ in prof_runs}):
        r, p = max(((r, p) for r, p in prof_runs if r.solver == solver),
                   key=lambda rp: (rp[0].resolution if finite(rp[0].resolution) else 0, rp[0].idx))
        out = page.figure(f"profiles_{safe_name(solver)}.png", f"Velocity profiles {quantity}, {r.label}",
                          f"{quantity} of run {r.short_key} ({r.label}) at the probe times (points) against u_ref "
                          "from profiles.csv (lines).", [r])
        F.poiseuille_profiles(p, f"{quantity}: {r.label}", out, *axes, coord=coord)
    return bool(prof_runs)
