"""Impact page ([validation] analysis = "impact"): wall pressure p/(ρgH) against t√(g/H) at each sensor of
series.csv (SPH and interFoam runs alike: interFoam's probes function object, validation/openfoam/probes.py),
beside Lobovsky et al. (2014)'s record of the same sensor (validation.references); for sensor 1 also the
first impact close up and its running pressure impulse ∫p dt from each record's own first impact
(validation.metrics.impulse_curve), the measure that does not depend on c0."""
from __future__ import annotations

from validation import metrics, references

from .. import figures as F
from ..table import read_run_csv
from .common import Page, series_runs

ANALYSIS = "impact"
MAIN_METRICS = ("impact_time_rel_err_s1", "impact_peak_rel_err_s1", "impact_impulse_rel_err_s1")
CLOSE_UP = (-0.1, 0.6)     # t√(g/H) about each record's first impact in the close-up of sensor 1


def _reference(k: int) -> dict | None:
    try:
        t, p = references.lobovsky_pressure(k)
    except (OSError, KeyError, ValueError):
        return None
    return {"t_nd": t, "p": p}


def series_figures(page: Page) -> bool:
    series = [(r, s) for r in series_runs(page) if (s := read_run_csv(r.run_dir / "series.csv")) is not None]
    sensors = sorted({c[2:] for _, s in series for c in s.columns if c.startswith("p_")})
    for k in sensors:
        have = [(r, {"label": r.label, "t_nd": s["t_nd"].to_numpy(), "p": s[f"p_{k}"].to_numpy()})
                for r, s in series if {"t_nd", f"p_{k}"} <= set(s.columns)]
        ref = _reference(int(k))
        out = page.figure(f"pressure_s{k}.png", f"Wall pressure, sensor {k}",
                          f"p/(ρgH) at sensor {k} of each latest ok run (SPH, interFoam) against Lobovsky et al. "
                          "(2014)" + ("" if ref is not None else " (reference file missing)") + "; t√(g/H), H = 0.3 m.",
                          [r for r, _ in have])
        F.series_against_reference([d for _, d in have], ref, "t_nd", "p", out, title=f"Sensor {k}",
                                   xlabel="t √(g/H)", ylabel="p / (ρ g H)", ref_label="Lobovsky et al. 2014",
                                   marker="ko")
        if k == "1":
            _first_impact_figures(page, have, ref)
    return bool(sensors)


def _first_impact_figures(page: Page, have: list, ref: dict | None) -> None:
    """Sensor 1 about each record's first impact: the pressure, and the running impulse ∫p dt."""
    close = []
    records = list(have) + ([(None, dict(ref, label="Lobovsky et al. 2014"))] if ref else [])
    for r, d in records:
        t0, _ = metrics.first_impact(d["t_nd"], d["p"])
        if t0 != t0:                       # no impact in this record
            continue
        sel = (d["t_nd"] >= t0 + CLOSE_UP[0]) & (d["t_nd"] <= t0 + CLOSE_UP[1])
        s, imp = metrics.impulse_curve(d["t_nd"], d["p"], t0)
        close.append((r, d["label"], d["t_nd"][sel] - t0, d["p"][sel], s, imp))
    sims = sorted((e for e in close if e[0] is not None), key=lambda e: e[0].solver != "sph")  # SPH drawn first
    if not sims:
        return
    runs = [e[0] for e in sims]
    exp = [e for e in close if e[0] is None]
    ref_close = {"s": exp[0][2], "p": exp[0][3]} if exp else None
    ref_imp = {"s": exp[0][4], "I": exp[0][5]} if exp else None
    # the y range of the experiment's and the incompressible runs' impacts: the weakly compressible spikes
    # (their peaks are m_impact_peak_s1 in the table) run off the top
    calm = [float(max(e[3].max(), 0.0)) for e in close if e[0] is None or e[0].solver != "sph"]
    top = 2.0 * max(calm) if calm and max(calm) > 0 else None
    out = page.figure("impact_s1.png", "First impact at sensor 1, close up",
                      "p/(ρgH) at sensor 1 against t√(g/H) from each record's own first impact (the up-crossing of "
                      f"{metrics.IMPACT_LEVEL} ρgH), so arrival times do not hide the shapes: the weakly compressible "
                      "SPH spike (the tongue's tip particle compressed against the wall and read by a sensor support the fluid "
                      "barely fills, case file; it rings) against interFoam's incompressible impact and the experiment"
                      + (f"; the y axis ends at {top:.3g}, twice the largest non-SPH peak, so SPH's spikes run off it "
                         "(their peaks: m_impact_peak_s1)" if top else "") + ".", runs)
    F.series_against_reference([{"label": e[1], "s": e[2], "p": e[3]} for e in sims], ref_close, "s", "p", out,
                               title="Sensor 1, first impact", xlabel="t √(g/H) − first impact",
                               ylabel="p / (ρ g H)", ref_label="Lobovsky et al. 2014", marker="ko",
                               ylim=(-0.5 * top, top) if top else None)
    out = page.figure("impulse_s1.png", "Pressure impulse of the first impact, sensor 1",
                      "Running impulse ∫p dt/(ρgH √(H/g)) from each record's first impact over the window of "
                      f"{metrics.IMPULSE_WINDOW} in t√(g/H) (its end is m_impact_impulse_s1): the momentum the wall "
                      "takes, which pressure-impulse theory (Cooker & Peregrine 1995) makes repeatable where peaks "
                      "are not, and which a window longer than the acoustic times gives whatever c0.", runs)
    F.series_against_reference([{"label": e[1], "s": e[4], "I": e[5]} for e in sims], ref_imp, "s", "I", out,
                               title="Sensor 1, pressure impulse", xlabel="t √(g/H) − first impact",
                               ylabel="∫ p dt / (ρ g H √(H/g))", ref_label="Lobovsky et al. 2014", marker="ko")
