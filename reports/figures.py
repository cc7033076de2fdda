"""Static figures for the HTML report: matplotlib PNGs and off-screen pyvista screenshots.

Every function takes plain data (arrays, DataFrames, dicts) that `reports.pages` has already selected
(only runs with status "ok" reach this module) and writes one PNG of a fixed size. Nothing here reads
the results table or decides what counts as a result.
"""
from __future__ import annotations

import math
import os
import warnings
from pathlib import Path
from typing import Iterable, Sequence

import numpy as np

# off-screen pyvista without an X server (must be set before VTK creates a render window)
os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

# One size for every figure so the pages line up: 576 x 360 px.
FIGSIZE = (6.4, 4.0)
DPI = 90
PX = (int(FIGSIZE[0] * DPI), int(FIGSIZE[1] * DPI))

_STYLE = {
    "axes.grid": True,
    "grid.alpha": 0.3,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "font.size": 9,
    "axes.titlesize": 10,
    "legend.fontsize": 7.5,
    "legend.frameon": False,
    "lines.linewidth": 1.4,
}

SOLVER_MARKERS = {"sph": "o", "interfoam": "s", "icofoam": "s"}
SOLVER_COLORS = {"sph": "#1f6fb2", "interfoam": "#d2691e", "icofoam": "#d2691e"}


def _new(title: str, xlabel: str, ylabel: str):
    with plt.rc_context(_STYLE):
        fig, ax = plt.subplots(figsize=FIGSIZE, dpi=DPI)
        ax.set_title(title)
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)
    return fig, ax


def _save(fig, path: Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with plt.rc_context(_STYLE):
        # fixed canvas (no bbox_inches="tight") so every PNG has the same pixel size
        fig.tight_layout()
        # zlib level 6 (PIL's default): optimize=True made files ~3 % smaller for ~4x the encoding time
        fig.savefig(path, dpi=DPI, format="png")
    plt.close(fig)
    return path


def _legend(ax):
    handles, labels = ax.get_legend_handles_labels()
    if handles:
        ax.legend(loc="best")


# --------------------------------------------------------------------------------------------------
# time series against references


def series_against_reference(runs: Sequence[dict], ref, x: str, y: str, path: Path, *, title: str, xlabel: str,
                             ylabel: str, ref_label: str, marker: str, ylim=None) -> Path:
    """y(x) of each run (lines) and of a reference (open markers). runs: [{"label", x, y}]; ref: {x, y} or None;
    ylim: (lo, hi) of the y axis (default: matplotlib's)."""
    fig, ax = _new(title, xlabel, ylabel)
    for r in runs:
        ax.plot(r[x], r[y], label=r["label"])
    if ref is not None and len(ref[x]):
        ax.plot(ref[x], ref[y], marker, ms=5, mfc="none", label=ref_label)
    if ylim is not None:
        ax.set_ylim(*ylim)
    _legend(ax)
    return _save(fig, path)


def dam_break_front(runs: Sequence[dict], ref, path: Path) -> Path:
    """Surge front Z(T). runs: [{"label", "T", "Z"}]; ref: {"T", "Z"} (Martin & Moyce Table 2) or None."""
    return series_against_reference(runs, ref, "T", "Z", path, title="Surge front Z(T)", xlabel="T = t·√(2g/a)",
                                    ylabel="Z = x/a", ref_label="Martin & Moyce 1952, Table 2", marker="k^")


def dam_break_height(runs: Sequence[dict], ref, path: Path) -> Path:
    """Residual height H(tau). runs: [{"label", "tau", "H"}]; ref: {"tau", "H"} (Table 6) or None."""
    return series_against_reference(runs, ref, "tau", "H", path, title="Residual column height H(τ)",
                                    xlabel="τ = t·√(g/a)", ylabel="H = h/(2a)",
                                    ref_label="Martin & Moyce 1952, Table 6", marker="kv")


def droplet_axes(runs: Sequence[dict], path: Path) -> Path:
    """Semi-axes against time with the fitted damped oscillation.

    runs: [{"label", "t", "axes": {"a_x": array, ...}, "fit_t": array|None, "fit": array|None,
    "fit_label": str, "ref": array|None, "ref_label": str}]
    """
    fig, ax = _new("Drop semi-axes a(t)", "t [s]", "semi-axis [m]")
    cycle = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    styles = {0: "-", 1: "--", 2: ":"}
    ref_done = False
    for i, r in enumerate(runs):
        c = cycle[i % len(cycle)]
        for j, (name, vals) in enumerate(r["axes"].items()):
            lab = f"{r['label']}: {name}" if j == 0 else (name if i == 0 else None)
            ax.plot(r["t"], vals, styles.get(j, "-."), color=c if j == 0 else c, lw=1.2 if j == 0 else 0.8,
                    alpha=1.0 if j == 0 else 0.7, label=lab)
        if r.get("fit") is not None:
            ax.plot(r["fit_t"], r["fit"], color="k", lw=0.7, alpha=0.8, label=r["fit_label"])
        if r.get("ref") is not None and not ref_done:
            ax.plot(r["fit_t"], r["ref"], color="#c0392b", lw=0.9, ls="-.", label=r["ref_label"])
            ref_done = True
    handles, labels = ax.get_legend_handles_labels()
    if handles:
        lo, hi = ax.get_ylim()
        ax.set_ylim(lo, hi + 0.35 * (hi - lo))  # headroom for the legend
        ax.legend(loc="upper right", ncol=2, fontsize=6.5)
    return _save(fig, path)


MAX_PROFILES = 8  # profile times in one figure, the first and last among them


def poiseuille_profiles(profiles, title: str, path: Path, xlabel: str = "u [m/s]", ylabel: str = "y [m]",
                        coord: str = "y") -> Path:
    """u(y) at the probe times: SPH points against u_ref lines. profiles: DataFrame t, `coord` (y), u, u_ref (the
    labels name what u and the coordinate are: the Taylor-Couette page plots u_theta(r), coord "r")."""
    fig, ax = _new(title, xlabel, ylabel)
    cycle = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    times = np.unique(profiles["t"].to_numpy())
    if len(times) > MAX_PROFILES:  # an OpenFOAM run samples at each of its writes: a legend that fits
        times = times[np.unique(np.linspace(0, len(times) - 1, MAX_PROFILES).round().astype(int))]
    for i, (t, g) in enumerate(profiles[profiles["t"].isin(times)].groupby("t", sort=True)):
        g = g.sort_values(coord)
        c = cycle[i % len(cycle)]
        ax.plot(g["u_ref"], g[coord], "-", color=c, lw=1.0, label=f"t = {t:.4g} s")
        ax.plot(g["u"], g[coord], "o", color=c, ms=3.5, mfc="none")
    umax = float(np.nanmax(np.abs(profiles[["u", "u_ref"]].to_numpy()))) if len(profiles) else 0.0
    if np.isfinite(umax) and umax > 0:
        ax.set_xlim(right=1.45 * umax)  # room for the legend on the right
    ax.plot([], [], "k-", lw=1.0, label="lines: u_ref")
    ax.plot([], [], "ko", ms=3.5, mfc="none", label="points: run")
    ax.legend(loc="upper right")
    return _save(fig, path)


# --------------------------------------------------------------------------------------------------
# convergence and cost


def convergence(groups: Sequence[dict], metric: str, path: Path) -> Path:
    """Metric against resolution, log-log. groups: [{"label", "solver", "res", "err", "order", "intercept"}]."""
    fig, ax = _new(f"Convergence: {metric}", "resolution (per length scale)", f"|{metric}|")
    cycle = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i, g in enumerate(groups):
        c = cycle[i % len(cycle)]
        m = SOLVER_MARKERS.get(g["solver"], "D")
        res = np.asarray(g["res"], float)
        err = np.abs(np.asarray(g["err"], float))
        lab = g["label"]
        if g.get("order") is not None:
            lab += f" (order {g['order']:.2f})"
            rr = np.geomspace(res.min(), res.max(), 20)
            ax.plot(rr, np.exp(g["intercept"]) * rr ** (-g["order"]), "--", color=c, lw=0.9)
        ax.plot(res, err, m, color=c, ms=6, mfc="none" if g["solver"] != "sph" else c, label=lab)
    ax.set_xscale("log")
    ax.set_yscale("log")
    _legend(ax)
    return _save(fig, path)


def pareto_front(points: Sequence[tuple[float, float]]) -> list[int]:
    """Indices of the non-dominated points when both error (x) and wall time (y) are minimised."""
    order = sorted(range(len(points)), key=lambda i: (points[i][0], points[i][1]))
    front, best = [], math.inf
    for i in order:
        if points[i][1] < best:
            front.append(i)
            best = points[i][1]
    return front


def speed_vs_error(points: Sequence[dict], metric: str, path: Path) -> Path:
    """Wall time against |main error metric|; points: [{"solver", "err", "wall", "label"}]."""
    fig, ax = _new(f"Cost against error ({metric})", f"|{metric}|", "wall time [s]")
    xy = [(abs(p["err"]), p["wall"]) for p in points]
    for solver in sorted({p["solver"] for p in points}):
        sel = [i for i, p in enumerate(points) if p["solver"] == solver]
        ax.plot([xy[i][0] for i in sel], [xy[i][1] for i in sel], SOLVER_MARKERS.get(solver, "D"),
                color=SOLVER_COLORS.get(solver, "0.3"), ms=7, mfc="none", mew=1.5, label=solver)
    for (x, y), p in zip(xy, points):
        ax.annotate(p["label"], (x, y), textcoords="offset points", xytext=(5, 4), fontsize=6.5, color="0.35")
    front = pareto_front(xy)
    if front:
        fx = [xy[i][0] for i in front]
        fy = [xy[i][1] for i in front]
        ax.step(fx, fy, where="post", color="#2e8b57", lw=1.2, alpha=0.8, label="Pareto front")
        ax.plot(fx, fy, "o", color="#2e8b57", ms=11, mfc="none", mew=1.0)
    ax.set_xscale("log")
    ax.set_yscale("log")
    _legend(ax)
    return _save(fig, path)


# --------------------------------------------------------------------------------------------------
# free surface


def render_surfaces(vtps: Iterable[Path], out_paths: Iterable[Path], dim: int,
                    titles: Iterable[str], domain: Sequence[float] | None = None) -> list[str | None]:
    """Render each surface .vtp off-screen with pyvista to a PNG of the report's figure size.

    Returns one entry per file: None on success, else the error text (the page shows it).
    All frames share one camera (framing `domain` = (xmin, xmax, ymin, ymax, zmin, zmax) when given,
    else the union of the meshes' bounds) so they can be compared.
    """
    vtps, out_paths, titles = list(vtps), list(out_paths), list(titles)
    os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")
    try:
        import pyvista as pv
    except Exception as exc:  # pragma: no cover - pyvista is a dependency
        return [f"pyvista import failed: {type(exc).__name__}: {exc}"] * len(vtps)
    pv.OFF_SCREEN = True
    meshes, errors = [], []
    for f in vtps:
        try:
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                m = pv.read(str(f))
            if m.n_points == 0:
                detail = "; ".join(str(w.message).strip() for w in caught)
                raise ValueError("empty mesh" + (f" ({detail})" if detail else ""))
            meshes.append(m)
            errors.append(None)
        except Exception as exc:
            meshes.append(None)
            errors.append(f"could not read {Path(f).name}: {type(exc).__name__}: {exc}")
    good = [m for m in meshes if m is not None]
    if not good:
        return errors
    b = np.array([m.bounds for m in good], dtype=float)
    bounds = [b[:, 0].min(), b[:, 1].max(), b[:, 2].min(), b[:, 3].max(), b[:, 4].min(), b[:, 5].max()]
    if domain is not None and len(domain) == 6 and all(np.isfinite(domain)):
        bounds = [min(bounds[0], domain[0]), max(bounds[1], domain[1]), min(bounds[2], domain[2]),
                  max(bounds[3], domain[3]), min(bounds[4], domain[4]), max(bounds[5], domain[5])]
    for k, (m, out, title) in enumerate(zip(meshes, out_paths, titles)):
        if m is None:
            continue
        try:
            Path(out).parent.mkdir(parents=True, exist_ok=True)
            p = pv.Plotter(off_screen=True, window_size=list(PX))
            p.set_background("white")
            is_poly = hasattr(m, "GetNumberOfPolys")
            n_lines = m.GetNumberOfLines() if is_poly else 0
            n_polys = (m.GetNumberOfPolys() + m.GetNumberOfStrips()) if is_poly else m.n_cells
            if dim == 2 or (n_lines > 0 and n_polys == 0):
                p.add_mesh(m, color="#1f6fb2", line_width=3)
            else:
                p.add_mesh(m, color="#6fa8dc", smooth_shading=True, specular=0.3)
            p.add_text(title, font_size=9, color="black", position="upper_left")
            outline = pv.Box(bounds=bounds)
            p.add_mesh(outline, style="wireframe", color="#999999", line_width=1)
            if dim == 2:
                p.view_xy()
            else:
                p.view_isometric()
            p.reset_camera(bounds=bounds)
            p.screenshot(str(out))
            p.close()
        except Exception as exc:
            errors[k] = f"rendering {Path(vtps[k]).name} failed: {type(exc).__name__}: {exc}"
    return errors
