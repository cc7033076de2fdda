"""The results table as the report reads it: one `Run` per row, the latest run of each setting marked.

The contract is the runner's results row (validation/rows.py): only run_key, case, solver and status are
required; the other columns get neutral defaults so an older or partial table still renders. A run's
`settings` are the scene overrides it ran with ({"section.key": value}; the resolution is its own column).
"""
from __future__ import annotations

import json
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from sph.io import read_json

from .fmt import MISSING, case_href, finite, fmt, fmt_time, parse_json, text, to_float

REQUIRED_COLUMNS = ("run_key", "case", "solver", "status")
OPTIONAL_COLUMNS = {
    "settings": "{}", "resolution": float("nan"), "n": -1, "steps": -1, "wall_time_s": float("nan"),
    "compile_time_s": float("nan"), "status_reason": "", "gates_json": "[]", "run_dir": "",
    "versions": "{}", "git_commit": "", "machine": "", "timestamp": "", "h": float("nan"), "H": float("nan"),
}
NO_TIME = pd.Timestamp.min.tz_localize("UTC")


class ReportInputError(Exception):
    """The results table is missing, unreadable or lacks required columns."""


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
    h: float
    H: float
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
    def label(self) -> str:
        return f"{self.solver} {self.settings_label} r={fmt(self.resolution)}"

    @property
    def short_key(self) -> str:
        return self.run_key[:10]

    @property
    def when(self) -> tuple:
        """(timestamp, row): newest last; a run without a timestamp counts as oldest."""
        return (self.ts if not pd.isna(self.ts) else NO_TIME, self.idx)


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
    filled = [col for col in OPTIONAL_COLUMNS if col not in df.columns]
    for col in filled:
        df[col] = OPTIONAL_COLUMNS[col]
    if filled:  # a table from elsewhere, or cut down: the pages leave out what needs these (said, not silent)
        print(f"report: note: the table {p} has no column {', '.join(filled)}: the pages show it as missing "
              "(and leave out the figures that need it)", file=sys.stderr)
    return df.reset_index(drop=True)


def settings_label(d: dict) -> str:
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


def count_text(x: int) -> str:
    """A particle or step count; "—" where the table had none (-1)."""
    return fmt(x) if x >= 0 else MISSING


def _count(x) -> int:
    v = to_float(x)
    return int(v) if finite(v) else -1


def rows_to_runs(df: pd.DataFrame, table_path: Path, runs_root: Path | None) -> list[Run]:
    metric_cols = [c for c in df.columns if c.startswith("m_")]
    runs = []
    ts_all = pd.to_datetime(df["timestamp"].astype(str), utc=True, errors="coerce", format="ISO8601")
    for i, row in df.iterrows():
        settings = parse_json(row["settings"], None)
        if not isinstance(settings, dict):
            settings = {"settings": str(row["settings"])} if str(row["settings"]).strip() not in ("", "{}") else {}
        gates = parse_json(row["gates_json"], None)
        gates_error = ""
        if not isinstance(gates, list):
            gates_error = "gates_json could not be parsed"
            gates = []
        metrics = {c[2:]: to_float(row[c]) for c in metric_cols if math.isfinite(to_float(row[c]))}
        versions = parse_json(row["versions"], {})
        runs.append(Run(
            idx=int(i), run_key=str(row["run_key"]), case=str(row["case"]), solver=str(row["solver"]),
            settings=settings, settings_key=json.dumps(settings, sort_keys=True),
            settings_label=settings_label(settings), resolution=to_float(row["resolution"]),
            h=to_float(row["h"]), H=to_float(row["H"]),
            n=_count(row["n"]), steps=_count(row["steps"]),
            wall=to_float(row["wall_time_s"]), compile=to_float(row["compile_time_s"]),
            status=str(row["status"]).strip().lower(), reason=text(row["status_reason"]),
            metrics=metrics, gates=[g for g in gates if isinstance(g, dict)], gates_error=gates_error,
            run_dir_raw=text(row["run_dir"]), run_dir=_resolve_run_dir(row["run_dir"], runs_root, table_path),
            versions=versions if isinstance(versions, dict) else {"versions": str(versions)},
            git_commit=text(row["git_commit"]), machine=text(row["machine"]),
            timestamp=text(row["timestamp"]), ts=ts_all.iloc[i],
        ))
    # latest run of each (case, solver, settings, resolution): newest timestamp, then the later row
    best: dict[tuple, Run] = {}
    for r in runs:
        key = (r.case, r.solver, r.settings_key, round(r.resolution, 9) if finite(r.resolution) else None)
        if key not in best or r.when >= best[key].when:
            best[key] = r
    for r in best.values():
        r.latest = True
    return runs


def sort_key(r: Run):
    return (r.case, r.solver, r.settings_label, r.resolution if finite(r.resolution) else -1.0)


def read_run_csv(p: Path) -> pd.DataFrame | None:
    """A CSV a run wrote ('#' comments allowed); None when absent or unreadable."""
    if not p.is_file():
        return None
    try:
        return pd.read_csv(p, comment="#")
    except Exception:
        return None


def read_run_json(p: Path):
    """A JSON file a run wrote; None when absent or unreadable."""
    try:
        return read_json(p)
    except Exception:
        return None


# --------------------------------------------------------------------------------------------------
# run tables


def run_rows(case_runs: list[Run], metrics: list[str]) -> list[dict]:
    """Every row of a case, newest first; values of a run that is not ok are not shown."""
    rows = []
    for r in sorted(case_runs, key=lambda r: r.when, reverse=True):
        ok = r.ok
        rows.append(dict(
            timestamp=r.timestamp, run_key=r.run_key, short_key=r.short_key, solver=r.solver,
            settings=r.settings_label, resolution=fmt(r.resolution), h=fmt(r.h), H=fmt(r.H), n=count_text(r.n), steps=count_text(r.steps),
            wall=fmt_time(r.wall) if ok else MISSING, compile=fmt_time(r.compile) if ok else MISSING,
            status=r.status, reason=r.reason, latest=r.latest,
            metrics=[fmt(r.metrics.get(m)) if ok else MISSING for m in metrics],
            run_dir=r.run_dir_raw + ("" if r.run_dir else " (not found)") if r.run_dir_raw else MISSING,
        ))
    return rows


def not_ok_rows(runs: list[Run]) -> list[dict]:
    """The latest runs that are not ok, with their status and reason."""
    return [dict(case=r.case, case_href=case_href(r.case), solver=r.solver, settings=r.settings_label,
                 resolution=fmt(r.resolution), status=r.status, reason=r.reason or "(no reason given)",
                 run_key=r.run_key, short_key=r.short_key, steps=count_text(r.steps), timestamp=r.timestamp)
            for r in sorted((r for r in runs if r.latest and not r.ok), key=sort_key)]


def environment(runs: list[Run]) -> dict:
    """Machines and commits of the latest runs; the package versions of the newest run."""
    latest = max(runs, key=lambda r: r.when)
    machines = sorted({r.machine for r in runs if r.latest and r.machine})
    commits = sorted({r.git_commit[:12] + ("-dirty" if r.git_commit.endswith("-dirty") else "")
                      for r in runs if r.latest and r.git_commit})
    versions = [dict(name=str(k), value=str(v)) for k, v in sorted(latest.versions.items())]
    return dict(machines=machines, commits=commits, versions=versions, versions_of=latest.short_key,
                versions_ts=latest.timestamp)
