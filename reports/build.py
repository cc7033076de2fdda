"""Build the static HTML report from the results table (project issue 6, the rendering half).

    build_report(table_path, out_dir="reports/site", runs_root=None, cases_dir=None) -> Path  # index.html
    main_report(argv) -> int                                                                # `sph report ...`

The site is rebuilt from `results/results.parquet`, the run folders it points to and the case files
(cases/<case>.toml); nothing is run. Runs whose status is not "ok" are listed with their status and
reason but never enter a plot or a table of values. The output folder is self-contained: PNG figures,
CSS inlined in every page, no scripts, no fonts, no network. It is written to a temporary sibling
folder first and swapped in when complete.

    table.py    results table -> Run (latest of each setting), run tables
    gates.py    gate table, counts, cheapest passing run
    scene.py    the case file's scene, each variant's overrides, dimensionless groups
    pages/      one module per [validation] analysis (dam_break, droplet, poiseuille) + common parts
    figures.py  matplotlib / pyvista PNGs
    site.py     templates -> pages, index, figures.json
    fmt.py      number and time formatting
"""
from __future__ import annotations

import argparse
import os
import shutil
import sys
from pathlib import Path

from .fmt import fmt_bytes
from .site import prepare_out, report_jobs, site_size, write_site
from .table import ReportInputError, load_table, rows_to_runs

__all__ = ["ReportInputError", "build_report", "main_report"]


def build_report(table_path: str | Path, out_dir: str | Path = "reports/site", runs_root=None,
                 cases_dir=None) -> Path:
    """Rebuild the whole report site from the results table; returns the path of index.html.
    cases_dir: where <case>.toml lie (default ./cases, then the repository's cases/)."""
    table_path, out_dir = Path(table_path), Path(out_dir)
    runs_root = Path(runs_root) if runs_root else None
    report_jobs()  # a bad SPH_REPORT_JOBS stops here, before anything is written
    df = load_table(table_path)
    if df.empty:
        raise ReportInputError(f"results table {table_path} has no rows")
    runs = rows_to_runs(df, table_path, runs_root)
    tmp = prepare_out(out_dir)
    try:
        write_site(tmp, table_path, runs, Path(cases_dir) if cases_dir else None)
        n_files, n_bytes = site_size(tmp)
        if out_dir.exists():
            shutil.rmtree(out_dir)
        os.replace(tmp, out_dir)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    print(f"report: {out_dir / 'index.html'} ({n_files} files, {fmt_bytes(n_bytes)})")
    return out_dir / "index.html"


def main_report(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="sph report", description="Rebuild the HTML report from the results table "
                                 "(runs nothing).")
    ap.add_argument("--table", default="results/results.parquet", help="results table (Parquet)")
    ap.add_argument("--out", default="reports/site", help="output folder (replaced as a whole)")
    ap.add_argument("--runs-root", default=None, help="folder that relative run_dir values are relative to "
                    "(default: cwd, then beside the table)")
    ap.add_argument("--cases", default=None, help="folder of the case files <case>.toml whose scenes the "
                    "pages show (default: ./cases, then the repository's cases/)")
    args = ap.parse_args(argv)
    try:
        build_report(args.table, args.out, runs_root=args.runs_root, cases_dir=args.cases)
    except ReportInputError as exc:
        print(f"sph report: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":  # python -m reports.build
    sys.exit(main_report(sys.argv[1:]))
