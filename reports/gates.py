"""The gate table: one row per gate of each latest run, their counts, and the cheapest passing run.

A gate is {"metric", "op", "threshold", "value", "passed", "resolution", "reason"} as validation/gates
writes it into the results row; `passed` None means not evaluated (for example gated at another
resolution) and counts neither for nor against. A run that is not ok shows its status in place of values.
A gate of the case's gates file that no latest run carries because the table has no run at its resolution is a
row too, "not run", counted as not evaluated (not_run_rows; `sph validate` names it NOT EVALUATED).
"""
from __future__ import annotations

import math
from pathlib import Path

from sph.scene import SceneError, load_scene
from validation import gates as gates_mod

from .fmt import MISSING, case_href, finite, fmt, fmt_time
from .scene import case_file
from .table import Run, sort_key


def _rule(g: dict) -> str:
    op = {"<=": "≤", ">=": "≥"}.get(str(g.get("op", "")), str(g.get("op", "")))
    return f"{op} {fmt(g.get('threshold'))}"


def _not_ok_rows(r: Run, base: dict) -> list[dict]:
    result = r.status if r.status in ("unstable", "failed") else "failed"
    return [dict(base, metric=str(g.get("metric", MISSING)), rule=_rule(g) if "op" in g else MISSING,
                 gate_resolution=fmt(g.get("resolution")), value=MISSING, result=result,
                 result_text=f"run {r.status}", reason=r.reason or "(no reason given)", counted="fail")
            for g in (r.gates or [{"metric": MISSING}])]


def _ok_rows(r: Run, base: dict) -> list[dict]:
    rows = []
    if r.gates_error:
        rows.append(dict(base, metric=MISSING, rule=MISSING, gate_resolution=MISSING, value=MISSING, result="na",
                         result_text="not evaluated", reason=r.gates_error, counted="na"))
    for g in r.gates:
        res = {True: "pass", False: "fail"}.get(g.get("passed"), "na")
        known = res == "fail" and bool(g.get("known_failure"))  # validation/gates.py: still a failure
        rows.append(dict(base, metric=str(g.get("metric", "?")), rule=_rule(g),
                         gate_resolution=fmt(g.get("resolution")), value=fmt(g.get("value")), result=res,
                         result_text="not evaluated" if res == "na" else ("fail (known)" if known else res),
                         reason=str(g.get("reason") or "") + (f" Known failure: {g['known_failure']}" if known else ""),
                         counted=res, known=known))
    return rows


def gate_rows(runs: list[Run]) -> list[dict]:
    """One row per gate of each latest run; a non-ok run's gates show its status, not a value."""
    rows = []
    for r in sorted((r for r in runs if r.latest), key=sort_key):
        base = dict(case=r.case, case_href=case_href(r.case), solver=r.solver,
                    settings=r.settings_label, resolution=fmt(r.resolution), run_key=r.run_key,
                    short_key=r.short_key, run_status=r.status)
        rows += _ok_rows(r, base) if r.ok else _not_ok_rows(r, base)
    return rows


def _not_run_reason(g: dict, missing: list[float], have: set) -> str:
    solver = g["solver"]
    at = f"at resolution {', '.join(fmt(x) for x in missing)}" if missing else "at any resolution"
    why = (f"The table has no {solver} run {at} with the case file's settings (it has "
           f"{', '.join(fmt(x) for x in sorted(have)) or 'none'}), so no run evaluated this gate")
    if g.get("slow"):
        why += "; a slow gate: the full sweep (make validate) runs it, the quick one (QUICK=1) does not"
    return f"{why}. {g['reason']}"


def not_run_rows(runs: list[Run], cases_dir: Path | None = None) -> list[dict]:
    """One row per gate of each case's gates file that no latest run evaluated because the table has no run at
    a resolution it needs (validation.gates.resolutions; any resolution for a gate without one) of its solver
    with the case file's settings: `sph validate` names these NOT EVALUATED (validation.sweep.unevaluated), the
    report left them out (a quick sweep's slow gates, a resolution no plan runs). A case file or gates file that
    does not load adds nothing here (its page says why)."""
    rows = []
    for case in sorted({r.case for r in runs}):
        f = case_file(case, cases_dir)
        if f is None:
            continue
        try:
            gl = gates_mod.load_gates(load_scene(f))
        except (SceneError, gates_mod.GateFileError):
            continue
        for g in gl:
            have = {r.resolution for r in runs if r.latest and r.case == case and r.solver == g["solver"]
                    and not r.settings and finite(r.resolution)}
            need = gates_mod.resolutions(g)
            missing = [x for x in need if not any(math.isclose(x, h, rel_tol=1e-9) for h in have)]
            if have and not missing:
                continue
            rows.append(dict(case=case, case_href=case_href(case), solver=g["solver"], settings="defaults",
                             resolution=MISSING, run_key="", short_key=MISSING, run_status="not run",
                             metric=g["metric"], rule=_rule(g),
                             gate_resolution=", ".join(fmt(x) for x in need) or "any", value=MISSING, result="na",
                             result_text="not run", reason=_not_run_reason(g, missing, have), counted="na",
                             not_run=True))
    return rows


def gate_counts(rows: list[dict]) -> dict:
    c = {"pass": 0, "fail": 0, "na": 0, "known": 0}
    for r in rows:
        c[r["counted"]] += 1
        c["known"] += bool(r.get("known"))
    c["not_run"] = sum(1 for r in rows if r.get("not_run"))
    c["from_not_ok"] = sum(1 for r in rows if r["run_status"] != "ok" and not r.get("not_run"))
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
    """The latest run of `case` that meets all its gates at the least wall time (then resolution)."""
    cands = [r for r in runs if r.latest and r.case == case and meets_all_gates(r) and finite(r.wall)]
    if not cands:
        return None
    r = min(cands, key=lambda r: (r.wall, r.resolution))
    return dict(solver=r.solver, settings=r.settings_label, resolution=fmt(r.resolution),
                wall=fmt_time(r.wall), run_key=r.run_key, short_key=r.short_key,
                n_gates=sum(1 for g in r.gates if g.get("passed") is True))
