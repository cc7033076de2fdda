"""The report site from a synthetic results table: unstable runs, CLI errors, rebuilds, surfaces."""
from __future__ import annotations

import json
import re
import sys
from html import escape as html_escape
from pathlib import Path

import pandas as pd
import pytest

from reports import build as B
from reports import figures as F
from reports import pages
from sph.scene import load_scene
from validation.cases import ANALYSES

sys.path.insert(0, str(Path(__file__).resolve().parent))  # the shared fixture module beside this file
from test_report_data import (REPO_CASES, SENTINEL, SUPERSEDED_KEY, UNSTABLE_KEY, UNSTABLE_REASON, VARIANT_KEY,
                              VARIANT_SETTINGS, built_site, make_inputs)


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    return built_site(tmp_path_factory)


def _pages(out: Path) -> dict[str, str]:
    return {p.name: p.read_text(encoding="utf-8") for p in out.glob("*.html")}


def _rows_with_key(html: str, key: str) -> list[str]:
    return [m.group(0) for m in re.finditer(r"<tr[^>]*data-run-key=\"%s\"[^>]*>.*?</tr>" % re.escape(key), html, re.S)]


def test_site_layout(site):
    out = site["out"]
    pages = _pages(out)
    assert set(pages) == {"index.html", "dam_break_2d.html", "droplet_3d.html", "poiseuille_2d.html"}
    for name, html in pages.items():
        assert "<script" not in html.lower(), name          # no JS
        assert "http://" not in html and "https://" not in html, name  # nothing external
        assert "<style>" in html and 'rel="stylesheet"' not in html   # CSS inline
        for src in re.findall(r'<img[^>]+src="([^"]+)"', html):
            assert (out / src).is_file(), (name, src)
    # autoescape on: the scene's "<under>" is text, not a tag
    assert "&lt;under&gt;" in pages["dam_break_2d.html"]
    # the Martin & Moyce reference files were found and drawn
    manifest = json.loads((out / "figures.json").read_text())
    assert "img/dam_break_2d/front.png" in manifest and "img/dam_break_2d/height.png" in manifest
    assert "img/poiseuille_2d/profiles_sph.png" in manifest
    # observed order printed: the fixture's errors halve when the resolution doubles
    assert re.search(r'class="num order">1\.00<', pages["dam_break_2d.html"])
    # surfaces rendered for the drop, a visible note for a case without any
    assert len(re.findall(r'<figure class="surface">', pages["droplet_3d.html"])) == 3
    assert "No free-surface meshes" in pages["poiseuille_2d.html"]
    size = sum(p.stat().st_size for p in out.rglob("*") if p.is_file())
    assert size < 2_000_000, size


def test_unstable_run_listed_but_never_a_result(site):
    out, pages = site["out"], _pages(site["out"])
    index, case = pages["index.html"], pages["dam_break_2d.html"]
    # listed as unstable, with its reason, on the index and on its case page
    for html in (index, case):
        rows = _rows_with_key(html, UNSTABLE_KEY)
        assert rows, "unstable run missing"
        assert all('data-status="unstable"' in r for r in rows)
        assert any(html_escape(UNSTABLE_REASON) in r for r in rows)
    gate_rows = [r for r in _rows_with_key(index, UNSTABLE_KEY) if "gate-row" in r]
    assert gate_rows and all('data-result="unstable"' in r for r in gate_rows)
    assert all('<td class="num value">—</td>' in r for r in gate_rows)
    # its metric values appear nowhere (formatted with 4 or more significant digits, or raw)
    for name, html in pages.items():
        for text in ("987.7", "987.65", "987.654", "9.877e+02"):
            assert text not in html, (name, text)
    # not in any figure (figures.json lists the runs each figure plots), nor its surface
    manifest = json.loads((out / "figures.json").read_text())
    for fig, info in manifest.items():
        assert UNSTABLE_KEY not in info["run_keys"], fig
    assert not any("dam_break_2d/surface" in k for k in manifest)
    # the superseded row is in the runs table but not among the gates of latest runs
    assert _rows_with_key(case, SUPERSEDED_KEY) and "(superseded)" in _rows_with_key(case, SUPERSEDED_KEY)[0]
    assert not [r for r in _rows_with_key(index, SUPERSEDED_KEY) if "gate-row" in r]
    # counts: fixture gates of the latest runs
    df = site["df"]
    assert (df["run_key"] == UNSTABLE_KEY).sum() == 1 and df.loc[df.run_key == UNSTABLE_KEY, "m_front_rms_shifted"].item() == SENTINEL


def test_main_report_missing_table(tmp_path, capsys):
    out = tmp_path / "site"
    rc = B.main_report(["--table", str(tmp_path / "nope.parquet"), "--out", str(out)])
    assert rc == 2
    assert "not found" in capsys.readouterr().err
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_main_report_unreadable_table(tmp_path, capsys):
    bad = tmp_path / "bad.parquet"
    bad.write_bytes(b"not parquet")
    out = tmp_path / "site"
    assert B.main_report(["--table", str(bad), "--out", str(out)]) == 2
    assert "unreadable" in capsys.readouterr().err
    assert not out.exists()
    pd.DataFrame({"case": ["x"]}).to_parquet(bad)
    assert B.main_report(["--table", str(bad), "--out", str(out)]) == 2
    assert "lacks required columns" in capsys.readouterr().err
    assert not out.exists()


def test_rebuild_replaces_site_and_refuses_foreign_folder(tmp_path, capsys):
    inputs = make_inputs(tmp_path / "in")
    df = inputs["df"]
    small = df[df.case == "poiseuille_2d"].copy()
    table = tmp_path / "in" / "small.parquet"
    small.to_parquet(table)
    out = tmp_path / "site"
    rr = str(inputs["runs_root"])
    assert B.main_report(["--table", str(table), "--out", str(out), "--runs-root", rr,
                          "--cases", str(inputs["cases_dir"])]) == 0
    assert re.search(r"report: .*index\.html \(\d+ files, [\d.]+ kB\)", capsys.readouterr().out)
    (out / "stale.html").write_text("old")
    assert B.main_report(["--table", str(table), "--out", str(out), "--runs-root", rr]) == 0
    assert not (out / "stale.html").exists() and (out / "poiseuille_2d.html").is_file()
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    (foreign / "keep.txt").write_text("mine")
    assert B.main_report(["--table", str(table), "--out", str(foreign), "--runs-root", rr]) == 2
    assert (foreign / "keep.txt").read_text() == "mine"
    # no temporary folders left behind
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


def test_surface_render_error_is_shown(tmp_path):
    inputs = make_inputs(tmp_path / "in")
    df = inputs["df"]
    one = df[(df.case == "poiseuille_2d") & (df.resolution == 20)].copy()
    run_dir = inputs["runs_root"] / one.run_dir.item()
    (run_dir / "surface").mkdir()
    (run_dir / "surface" / "surface_0000.vtp").write_text("<VTKFile broken")
    table = tmp_path / "one.parquet"
    one.to_parquet(table)
    index = B.build_report(table, tmp_path / "site", runs_root=inputs["runs_root"])
    html = (index.parent / "poiseuille_2d.html").read_text()
    assert 'class="error surface-error"' in html and "surface_0000.vtp" in html
    errs = F.render_surfaces([run_dir / "surface" / "surface_0000.vtp"], [tmp_path / "x.png"], 2, ["t"])
    assert errs[0] and not (tmp_path / "x.png").exists()


def _scene_table(html: str) -> dict[tuple[str, str], str]:
    body = re.search(r'<table id="scene-table">.*?</table>', html, re.S).group(0)
    cells = re.findall(r"<tr><td>([^<]*)</td><td><code>([^<]*)</code></td><td class=\"mono\">([^<]*)</td></tr>", body)
    return {(sec, key): value for sec, key, value in cells}


def test_case_page_shows_case_file_scene_and_variant_overrides(site):
    """The scene is the case file's (checked by sph.scene), even where the newest ok run is a variant whose
    summary.json scene differs; the variant is listed with the key it changed."""
    html = (site["out"] / "dam_break_2d.html").read_text()
    variant_dir = site["runs_root"] / site["df"].set_index("run_key").loc[VARIANT_KEY, "run_dir"]
    (dotted, value), = VARIANT_SETTINGS.items()
    sec, key = dotted.split(".")
    assert json.loads((variant_dir / "summary.json").read_text())["scene"][sec][key] == value
    case_value = load_scene(site["cases_dir"] / "dam_break_2d.toml")[sec][key]
    assert case_value == load_scene(REPO_CASES / "dam_break_2d.toml")[sec][key] != value
    scene = _scene_table(html)
    assert scene[(sec, key)] == case_value
    assert scene[("validation", "analysis")] == "dam_break"
    assert "dam_break_2d.toml (the case file" in html
    variants = re.search(r'<table id="variants-table">.*?</table>', html, re.S).group(0)
    row = re.search(r"<tr class=\"variant-row\"[^>]*>.*?</tr>", variants, re.S).group(0)
    assert f"<code>{dotted}</code>" in row
    assert f'<td class="mono">{case_value}</td><td class="mono">{value}</td>' in row
    assert f'data-run-key="{VARIANT_KEY}"' in row
    # a case without variants says so
    assert "No run of this case changed a setting" in (site["out"] / "poiseuille_2d.html").read_text()


def test_a_page_module_per_analysis():
    """Every analysis validation.cases runs has a page module, and every page module an analysis."""
    assert set(pages.PAGES) == set(ANALYSES)
    for kind in REPO_CASES.glob("*.toml"):
        if not kind.name.endswith(".gates.toml"):
            assert load_scene(kind)["validation"]["analysis"] in set(pages.PAGES) | {"none"}, kind


def test_case_file_that_fails_the_scene_check_is_named(tmp_path):
    inputs = make_inputs(tmp_path / "in")
    (inputs["cases_dir"] / "poiseuille_2d.toml").write_text('[numerics]\nkernel = "no_such_kernel"\n')
    df = inputs["df"]
    table = tmp_path / "p.parquet"
    df[df.case == "poiseuille_2d"].to_parquet(table)
    index = B.build_report(table, tmp_path / "site", runs_root=inputs["runs_root"], cases_dir=inputs["cases_dir"])
    html = (index.parent / "poiseuille_2d.html").read_text()
    assert "does not pass the scene check" in html and "kernel" in html
    assert "No scene available" in html


def test_page_figures_follow_the_analysis_not_the_columns(tmp_path):
    """The dam-break runs' series.csv has T, Z columns; only the dam_break page module draws them."""
    from reports.scene import CaseScene
    from reports.table import load_table, rows_to_runs

    inputs = make_inputs(tmp_path / "in")
    runs = [r for r in rows_to_runs(load_table(inputs["table"]), inputs["table"], inputs["runs_root"])
            if r.case == "dam_break_2d"]
    drawn = {}
    for analysis in ("dam_break", "none", "poiseuille"):
        page = pages.case_page("dam_break_2d", runs, CaseScene({}, "test", analysis), tmp_path / analysis)
        drawn[analysis] = {f["src"].rsplit("/", 1)[1] for f in page.figures}
        if analysis == "none":
            assert any("analysis is 'none'" in n for n in page.notes)
    assert {"front.png", "height.png"} <= drawn["dam_break"]
    assert not {"front.png", "height.png"} & (drawn["none"] | drawn["poiseuille"])
    assert not any(n.startswith("profiles_") for n in drawn["poiseuille"])


def test_droplet_rest_page_draws_pressure_speed_and_shape(tmp_path):
    """The droplet_rest page draws p_inside, u_max and m4 of series.csv, each with its reference line."""
    import numpy as np

    from reports.scene import CaseScene
    from reports.table import load_table, rows_to_runs

    inputs = make_inputs(tmp_path / "in")
    runs = [r for r in rows_to_runs(load_table(inputs["table"]), inputs["table"], inputs["runs_root"])
            if r.case == "dam_break_2d" and r.run_dir]
    t = np.linspace(0.0, 0.6, 13)
    for r in runs:  # a drop at rest's columns in place of the dam break's
        pd.DataFrame({"t": t, "p_inside": 7.0 + 0.1 * np.sin(t), "u_max": 1e-3 * t, "m4": -0.6 * np.exp(-t)}).to_csv(
            r.run_dir / "series.csv", index=False)
    scene = CaseScene({"case": {"length_scale": 0.01}, "fluid": {"sigma": 0.07}}, "test", "droplet_rest")
    page = pages.case_page("dam_break_2d", runs, scene, tmp_path / "img")
    drawn = {f["src"].rsplit("/", 1)[1] for f in page.figures}
    assert {"rest_p_inside.png", "rest_u_max.png", "rest_m4.png"} <= drawn, drawn
    assert all((tmp_path / "img" / name).stat().st_size > 0 for name in ("rest_p_inside.png", "rest_m4.png"))


def test_cavity_page_draws_both_centre_lines_with_ghia(tmp_path):
    """The cavity page draws u(y) and v(x) of profiles.csv of each solver's finest run beside Ghia et al.'s
    points, and the centre-line RMS of series.csv over time."""
    import numpy as np

    from reports.scene import CaseScene
    from reports.table import load_table, rows_to_runs

    inputs = make_inputs(tmp_path / "in")
    runs = [r for r in rows_to_runs(load_table(inputs["table"]), inputs["table"], inputs["runs_root"])
            if r.case == "dam_break_2d" and r.run_dir]
    s = np.linspace(0.0, 1.0, 21)
    for r in runs:  # a cavity's columns in place of the dam break's
        pd.concat([pd.DataFrame({"line": "u_x0.5", "s": s, "value": s**2 - 0.2}),
                   pd.DataFrame({"line": "v_y0.5", "s": s, "value": np.sin(2 * np.pi * s) / 5})]).to_csv(
            r.run_dir / "profiles.csv", index=False)
        pd.DataFrame({"t": [1.0, 2.0], "centreline_rms": [0.1, 0.05]}).to_csv(r.run_dir / "series.csv", index=False)
    scene = CaseScene(load_scene(REPO_CASES / "cavity_2d.toml").to_dict(), "test", "cavity")
    page = pages.case_page("dam_break_2d", runs, scene, tmp_path / "img")
    drawn = {f["src"].rsplit("/", 1)[1] for f in page.figures}
    assert {"centreline_u.png", "centreline_v.png", "centreline_rms_t.png"} <= drawn, (drawn, page.notes)
    assert any("Re = 100" in f["title"] for f in page.figures)


def test_taylor_green_page_draws_sph_and_icofoam_with_the_exact_decay(tmp_path):
    """The Taylor-Green page puts every solver's series.csv (SPH and icoFoam write the same columns) on one
    figure per quantity, with the exact decay."""
    import numpy as np

    from reports.scene import CaseScene
    from reports.table import load_table, rows_to_runs

    inputs = make_inputs(tmp_path / "in")
    df = load_table(inputs["table"])
    df.loc[df["solver"] == "interfoam", "solver"] = "icofoam"  # the fixture's OpenFOAM run, as icoFoam's
    runs = [r for r in rows_to_runs(df, inputs["table"], inputs["runs_root"]) if r.case == "dam_break_2d" and r.run_dir]
    t = np.linspace(0.0, 2.0, 51)
    for r in runs:  # a vortex's columns in place of the dam break's
        rate = 0.79 * (1 + (0.01 if r.solver == "icofoam" else 0.03))
        pd.DataFrame({"t": t, "amplitude": np.exp(-rate * t), "amplitude_ref": np.exp(-0.79 * t),
                      "umax": np.exp(-rate * t), "umax_ref": np.exp(-0.79 * t),
                      "ekin": 250 * np.exp(-2 * rate * t), "ekin_ref": 250 * np.exp(-1.58 * t)}).to_csv(
            r.run_dir / "series.csv", index=False)
    scene = CaseScene(load_scene(REPO_CASES / "taylor_green_2d.toml").to_dict(), "test", "taylor_green")
    page = pages.case_page("taylor_green_2d", runs, scene, tmp_path / "img")
    for q in ("amplitude", "umax", "ekin"):
        src = page.src(f"decay_{q}.png")
        solvers = {r.solver for r in runs if r.run_key in page.manifest[src]["run_keys"]}
        assert solvers == {"sph", "icofoam"}, (q, solvers)
        assert (tmp_path / "img" / f"decay_{q}.png").stat().st_size > 0


def test_impact_page_draws_sensor_one_close_up_and_impulse_for_every_solver(tmp_path):
    """The impact page draws each sensor's p(t) and, for sensor 1, the first impact close up and its running
    impulse, with the SPH and the interFoam runs (same series.csv columns) beside the experiment."""
    import numpy as np

    from reports.scene import CaseScene
    from reports.table import load_table, rows_to_runs

    inputs = make_inputs(tmp_path / "in")
    runs = [r for r in rows_to_runs(load_table(inputs["table"]), inputs["table"], inputs["runs_root"])
            if r.case == "dam_break_2d" and r.run_dir]
    assert {r.solver for r in runs} == {"sph", "interfoam"}
    t = np.linspace(0.0, 4.0, 4001)
    for r in runs:  # an impact table in place of the dam break's: a ringing spike (SPH) or a smooth rise
        rise = np.clip((t - 2.45) / 0.05, 0.0, 1.0)
        p = 1.5 * rise + (np.where(t > 2.45, 15.0 * np.exp(-(t - 2.45) / 0.02) * np.cos(300 * (t - 2.45)), 0.0)
                          if r.solver == "sph" else 0.0)
        pd.DataFrame({"t": t * 0.175, "t_nd": t, "p_1": p, "p_3": 0.8 * p}).to_csv(r.run_dir / "series.csv",
                                                                                   index=False)
    page = pages.case_page("dam_break_2d", runs, CaseScene({}, "test", "impact"), tmp_path / "img")
    drawn = {f["src"].rsplit("/", 1)[1] for f in page.figures}
    assert {"pressure_s1.png", "pressure_s3.png", "impact_s1.png", "impulse_s1.png"} <= drawn, (drawn, page.notes)
    assert all((tmp_path / "img" / n).stat().st_size > 0 for n in ("impact_s1.png", "impulse_s1.png"))
    from reports.pages.common import series_runs

    plotted = set(page.manifest[page.src("impulse_s1.png")]["run_keys"])
    assert plotted == {r.run_key for r in series_runs(page)}
    assert {r.solver for r in runs if r.run_key in plotted} == {"sph", "interfoam"}


def test_case_pages_in_worker_processes_same_site(site, tmp_path, monkeypatch):
    """The case pages written by two worker processes (reports.site._case_pages) are the pages one process
    writes: the same files, the same HTML (but the generation time) and the same figure manifest."""
    from reports import site as S

    monkeypatch.setattr(S, "MIN_CASES_PER_JOB", 1)
    monkeypatch.setenv("SPH_REPORT_JOBS", "2")
    out = tmp_path / "site"
    B.build_report(site["table"], out, runs_root=site["runs_root"], cases_dir=site["cases_dir"])
    files = sorted(p.relative_to(out).as_posix() for p in out.rglob("*") if p.is_file())
    assert files == sorted(p.relative_to(site["out"]).as_posix() for p in site["out"].rglob("*") if p.is_file())
    stamp = re.compile(r"\d{4}-\d\d-\d\d \d\d:\d\d UTC")
    one, two = _pages(site["out"]), _pages(out)
    assert {k: stamp.sub("", v) for k, v in two.items()} == {k: stamp.sub("", v) for k, v in one.items()}
    assert (out / "figures.json").read_text() == (site["out"] / "figures.json").read_text()


def test_gates_at_a_resolution_the_table_has_no_run_of_are_listed_not_run(tmp_path):
    """A gate of the case's gates file whose resolution no latest run of the table has (a slow gate after a quick
    sweep, a resolution no plan runs) is a row of the gate tables, "not run", with why, and counted as not
    evaluated: `sph validate` names it NOT EVALUATED, the report left it out (probe 7)."""
    inputs = make_inputs(tmp_path / "in")
    (inputs["cases_dir"] / "poiseuille_2d.gates.toml").write_text(
        '[[gate]]\nmetric = "m_l2_steady"\nop = "<="\nthreshold = 0.01\nresolution = 20.0\nreason = "run at 20"\n\n'
        '[[gate]]\nmetric = "m_l2_steady"\nop = "<="\nthreshold = 0.001\nresolution = 40.0\nslow = true\n'
        'reason = "fine gate"\n\n'
        '[[gate]]\nmetric = "order:m_l2_steady"\nop = ">="\nthreshold = 1.8\nresolutions = [10.0, 20.0, 40.0]\n'
        'slow = true\nreason = "order gate"\n\n'
        '[[gate]]\nmetric = "m_l2_steady"\nop = "<="\nthreshold = 0.01\nresolution = 20.0\nsolver = "icofoam"\n'
        'reason = "reference gate"\n')
    index = B.build_report(inputs["table"], tmp_path / "site", runs_root=inputs["runs_root"],
                           cases_dir=inputs["cases_dir"])
    html = (index.parent / "poiseuille_2d.html").read_text()
    rows = re.findall(r'<tr class="gate-row[^"]*"[^>]*data-status="not run"[^>]*>(.*?)</tr>', html, re.S)
    assert len(rows) == 3, rows
    fine, order, ico = rows
    assert "<code>m_l2_steady</code>" in fine and ">40<" in fine and "not run" in fine and "fine gate" in fine
    assert "no sph run at resolution 40" in fine and "it has 10, 20" in fine and "slow" in fine
    assert "<code>order:m_l2_steady</code>" in order and "10, 20, 40" in order and "resolution 40" in order
    assert "no icofoam run" in ico and "it has none" in ico
    assert "run at 20" not in " ".join(rows)  # the gate at 20 has its run: not listed as not run
    counts = re.search(r'class="n-na">(\d+)<', html).group(1)
    assert int(counts) == 3
    index_html = index.read_text()
    assert len(re.findall(r'data-status="not run"', index_html)) == 3
    assert re.search(r'3 not run', index_html)


def test_a_run_whose_folder_is_missing_is_named_where_its_figures_are(tmp_path):
    """A latest ok run whose run_dir is gone is left out of the time-series figures, and the page says so beside
    them; before, its line vanished from the dam-break front (and the Poiseuille profile fell back to the next
    resolution) with only "(not found)" in the runs table's folder column (probe 4, probe 7)."""
    import shutil

    inputs = make_inputs(tmp_path / "in")
    df = inputs["df"]
    gone = df[(df.case == "dam_break_2d") & (df.solver == "sph") & (df.resolution == 40)].iloc[0]
    shutil.rmtree(inputs["runs_root"] / gone["run_dir"])
    index = B.build_report(inputs["table"], tmp_path / "site", runs_root=inputs["runs_root"],
                           cases_dir=inputs["cases_dir"])
    html = (index.parent / "dam_break_2d.html").read_text()
    manifest = json.loads((index.parent / "figures.json").read_text())
    assert gone["run_key"] not in manifest["img/dam_break_2d/front.png"]["run_keys"]
    notes = re.findall(r'<p class="note">(.*?)</p>', html, re.S)
    lost = [n for n in notes if gone["run_key"][:10] in n]
    assert len(lost) == 1 and "not found" in lost[0] and html_escape(str(gone["run_dir"])) in lost[0], notes
    poiseuille = (index.parent / "poiseuille_2d.html").read_text()
    assert "not found" not in " ".join(re.findall(r'<p class="note">(.*?)</p>', poiseuille, re.S))


@pytest.mark.parametrize("radius_column", ["r", "y"])
def test_taylor_couette_page_draws_u_theta_of_r(tmp_path, radius_column):
    """The Taylor-Couette page draws u_theta(r) from profiles.csv's `r` column, and from the `y` column of the
    runs written before it was named so (cached run folders keep their files)."""
    import numpy as np

    from reports.scene import CaseScene
    from reports.table import load_table, rows_to_runs

    inputs = make_inputs(tmp_path / "in")
    runs = [r for r in rows_to_runs(load_table(inputs["table"]), inputs["table"], inputs["runs_root"])
            if r.case == "poiseuille_2d" and r.run_dir]
    r_ = np.linspace(1.05e-3, 1.95e-3, 10)
    for r in runs:
        (r.run_dir / "profiles.csv").unlink()
        pd.DataFrame({"t": 0.1, radius_column: r_, "u": 1e-5 * (2e-3 - r_) / 1e-3,
                      "u_ref": 1e-5 * (2e-3 - r_) / 1e-3}).to_csv(r.run_dir / "profiles.csv", index=False)
    page = pages.case_page("poiseuille_2d", runs, CaseScene({}, "test", "taylor_couette"), tmp_path / "img")
    drawn = [f for f in page.figures if f["src"].endswith("profiles_sph.png")]
    assert len(drawn) == 1 and "u_theta(r)" in drawn[0]["title"], page.figures
    assert (tmp_path / "img" / "profiles_sph.png").stat().st_size > 0
