"""Writing the site: one page per case, the index, figures.json and the marker file, into a folder that
reports.build swaps in when complete. The Jinja2 templates (reports/templates) only lay out strings
formatted here and in the modules this one calls."""
from __future__ import annotations

import datetime as _dt
import functools
import json
import multiprocessing
import os
import shutil
import tempfile
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import pandas as pd

from . import pages
from .fmt import case_href, safe_name
from .gates import cheapest_passing, gate_counts, gate_rows, not_run_rows
from .scene import case_scene, dimensionless_groups, scene_rows, variant_rows
from .table import ReportInputError, Run, environment, not_ok_rows, run_rows

TEMPLATES = Path(__file__).resolve().parent / "templates"
MIN_CASES_PER_JOB = 3  # a worker's start (imports: ~2 s) pays off from about 3 case pages
MARKER = ".sph-report"  # marks a folder this module wrote, so a rebuild may replace it


@functools.cache
def _env():
    """One Jinja2 environment per process: it keeps the templates compiled (~15 ms each) across pages."""
    import jinja2

    return jinja2.Environment(loader=jinja2.FileSystemLoader(str(TEMPLATES)), autoescape=True,
                              undefined=jinja2.StrictUndefined, trim_blocks=True, lstrip_blocks=True)


def site_size(folder: Path) -> tuple[int, int]:
    """(files, bytes) below `folder`."""
    files = [p for p in folder.rglob("*") if p.is_file()]
    return len(files), sum(p.stat().st_size for p in files)


def check_out(out_dir: Path) -> None:
    """Raise ReportInputError when out_dir cannot take a report: a file, or a folder that holds anything but a
    report (`sph validate` asks before its runs: it found out after them, with a traceback)."""
    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise ReportInputError(f"output path exists and is not a folder: {out_dir}")
    if out_dir.is_dir() and any(out_dir.iterdir()) and not (out_dir / MARKER).exists():
        raise ReportInputError(f"refusing to replace {out_dir}: it is not empty and was not written by "
                               f"`sph report` (no {MARKER} file)")
    above = next((p for p in out_dir.parents if p.exists()), None)
    if above is not None and not above.is_dir():
        raise ReportInputError(f"cannot create {out_dir}: {above} is not a folder")


def prepare_out(out_dir: Path) -> Path:
    """A fresh temporary sibling of out_dir; refuses an out_dir that holds anything but a report."""
    check_out(out_dir)
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.tmp-", dir=out_dir.parent))
    tmp.chmod(0o755)  # mkdtemp makes it private; the site is meant to be shared
    return tmp


def _case_page(env, site: Path, case: str, runs: list[Run], grows: list[dict], common: dict,
               cases_dir: Path | None) -> tuple[dict, dict]:
    """Write one case page; returns (its summary for the index, its figures' manifest)."""
    case_runs = [r for r in runs if r.case == case]
    crow = [g for g in grows if g["case"] == case]
    scene = case_scene(case, case_runs, cases_dir)
    data = scene.data
    page = pages.case_page(case, case_runs, scene, site / "img" / safe_name(case))
    groups, scales = dimensionless_groups(data) if data else ([], "no scene")
    preference = pages.main_metrics(scene)
    metrics = pages.metric_order(case_runs, preference)
    latest = [r for r in case_runs if r.latest]
    summary = dict(
        name=case, href=case_href(case), counts=gate_counts(crow), cheapest=cheapest_passing(runs, case),
        n_latest=len(latest), n_rows=len(case_runs), n_not_ok=sum(1 for r in latest if not r.ok),
        solvers=", ".join(sorted({r.solver for r in latest})),
    )
    meta = data.get("case") if isinstance(data.get("case"), dict) else {}
    validation = data.get("validation") if isinstance(data.get("validation"), dict) else {}
    html_text = env.get_template("case.html.j2").render(
        title=f"{case} — sph-validate report", case=summary, **common,
        description=str(meta.get("description", "")), citation=str(meta.get("citation", "")),
        reference=str(validation.get("reference", "")), analysis=scene.analysis,
        scene_rows=scene_rows(data), scene_src=scene.source, variants=variant_rows(case_runs, data),
        groups=groups, scales=scales,
        figures=page.figures, notes=page.notes, orders=page.orders, surfaces=page.surfaces,
        surface_note=page.surface_note, gates=crow, gate_counts=summary["counts"],
        metrics=metrics, runs=run_rows(case_runs, metrics),
        main_metric=pages.main_metric(case_runs, preference) or "—",
        not_ok=[x for x in not_ok_rows(runs) if x["case"] == case],
    )
    (site / summary["href"]).write_text(html_text, encoding="utf-8")
    return summary, page.manifest


def _one_case_page(site, case, runs, grows, common, cases_dir):
    return _case_page(_env(), site, case, runs, grows, common, cases_dir)


def report_jobs():
    """The case pages' worker processes: $SPH_REPORT_JOBS (a positive integer; 1: in this process), else the
    cores. ReportInputError naming the variable for any other value."""
    v = os.environ.get("SPH_REPORT_JOBS", "")
    if v == "":
        return os.cpu_count() or 1
    try:
        jobs = int(v)
    except ValueError:
        jobs = 0
    if jobs < 1:
        raise ReportInputError(f"SPH_REPORT_JOBS = {v!r}: expected a positive integer of worker processes "
                               "(1: the pages in this process)")
    return jobs


def _case_pages(site, cases, runs, grows, common, cases_dir):
    """(summary, manifest) of each case page, in the order of `cases`. The pages are independent and their
    figures (matplotlib, pyvista) are most of a report's time, so with several cases they are written by
    worker processes, one per core (report_jobs)."""
    jobs = max(1, min(report_jobs(), len(cases) // MIN_CASES_PER_JOB))
    if jobs == 1:
        return [_one_case_page(site, c, runs, grows, common, cases_dir) for c in cases]
    # spawn: a fork would copy this process's threads (OpenMP, VTK) in whatever state they are
    with ProcessPoolExecutor(max_workers=jobs, mp_context=multiprocessing.get_context("spawn")) as ex:
        futs = [ex.submit(_one_case_page, site, c, runs, grows, common, cases_dir) for c in cases]
        return [f.result() for f in futs]


def write_site(site: Path, table_path: Path, runs: list[Run], cases_dir: Path | None = None):
    env = _env()
    cases = sorted({r.case for r in runs})
    common = dict(generated=_dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
                  cases=[dict(name=c, href=case_href(c)) for c in cases])
    # each case's gates: its runs' first, then those no run evaluated (stable sort: gate_rows is by case already)
    grows = sorted(gate_rows(runs) + not_run_rows(runs, cases_dir), key=lambda g: g["case"])
    manifest, case_summaries = {}, []
    for summary, figs in _case_pages(site, cases, runs, grows, common, cases_dir):
        case_summaries.append(summary)
        manifest.update(figs)
    index = env.get_template("index.html.j2").render(
        title="sph-validate report", generated=common["generated"], table=str(table_path), n_rows=len(runs),
        n_latest=sum(1 for r in runs if r.latest), counts=gate_counts(grows), gates=grows,
        cases=case_summaries, not_ok=not_ok_rows(runs), env=environment(runs),
        stability=stability_maps(table_path.parent / "stability", site / "img" / "stability"),
    )
    (site / "index.html").write_text(index, encoding="utf-8")
    (site / "figures.json").write_text(json.dumps(manifest, indent=1, sort_keys=True), encoding="utf-8")
    (site / MARKER).write_text("written by reports.build; a rebuild replaces this folder\n", encoding="utf-8")


def stability_maps(src: Path, img_dir: Path) -> list[dict]:
    """The stability maps `sph validate` wrote beside the table (validation.stability): each PNG is
    copied into the site with its cheapest stable setting (from the map's CSV)."""
    maps = []
    for png in sorted(src.glob("*.png")) if src.is_dir() else []:
        img_dir.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(png, img_dir / png.name)
        cheapest, counts = "—", ""
        csv = png.with_suffix(".csv")
        if csv.exists():
            df = pd.read_csv(csv)
            params = [c for c in df.columns if "." in c]
            st = df["status"].astype(str)
            counts = f"{int((st == 'stable').sum())} stable, {int((st != 'stable').sum())} unstable"
            if "cheapest" in df and df["cheapest"].astype(bool).any():
                row = df[df["cheapest"].astype(bool)].iloc[0]
                cheapest = ", ".join(f"{p} = {row[p]}" for p in params)
        maps.append(dict(src=f"img/stability/{png.name}", name=png.stem, cheapest=cheapest, counts=counts))
    return maps
