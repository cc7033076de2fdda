"""Stability of the hard cases (cases/hard/): criteria, a monitor that measures them, and stability maps.

A hard scene `cases/hard/<name>.toml` has `<name>.stability.toml` beside it (format: cases/hard/README.md):
`expect` ("stable" | "unstable"), for an expected failure `expected_quantity` (the guard rail that must
fire: nonfinite, escape, density_error, dt_collapse), `[setup]` (what `prepare` applies to the particles
before the first step: `perturbation` = random offset in units of dx, `seed`, `fluid_velocity` = a
vector), `[ci]` (the `--set` overrides of the CI-sized run) and `[[criterion]]` tables (metric, op,
threshold, reason) over the metrics of `StabilityMonitor`:

- max_density_error  max over every step of max |rho/rho0 - 1| (fluid)
- energy_ratio       max over outputs of (E_k + E_p)/(E_k + E_p)(0), E_p = sum m |g| (height above the
                     domain floor along g): mechanical energy can only be dissipated, > 1 is created energy
- ekin_ratio         max over outputs of E_k/(E_k + E_p)(0)
- ekin_growth        max E_k over the second half of the run / max E_k over the first half
- min_pair_dx        min over outputs of the smallest fluid-fluid distance / dx (tensile clumping)
- clump_fraction     max over outputs of the fraction of fluid particles whose nearest fluid neighbour is
                     closer than 0.5 dx (pairing in the bulk, not an isolated pair in a spray)
- min_wall_dx        min over outputs of the smallest fluid-wall particle distance / dx (wall penetration)
- n_nonfinite        fluid particles with a NaN/inf position, velocity or density, over outputs
- n_outside          fluid particles outside the domain on a non-periodic axis (through a wall: more than dx/4
                     past its face, as the guard rail), over outputs
- spurious_velocity  max |u|/sqrt(g H) over outputs after `[setup] settle` s (H: fluid depth at t = 0)
- pressure_noise     at t_end, RMS of fluid p about its linear fit in height / (rho0 g H)
- profile_l2         at t_end, RMS of the row-averaged u(y) minus the Morris et al. series / its u_max
                     (body-force channels: periodic along the force)

`stability_map(scene, sweeps, out_root)` runs a case over a grid of numerics.cfl, physics.c0,
numerics.kernel, numerics.h_over_dx (one or two varied at a time) and records stable/unstable, the
reason, steps, wall time and cost (particle-steps), marking the cheapest stable setting;
`plot_stability_map(df, path)` draws it. `python -m validation.stability --quick` makes both for the dam
break and the drop in ~2 minutes.
"""
from __future__ import annotations

import argparse
import itertools
import json
import math
import operator
import time
import tomllib
from pathlib import Path

import numpy as np
import pandas as pd

REPO = Path(__file__).resolve().parents[1]
HARD = REPO / "cases" / "hard"
OPS = {"<=": operator.le, ">=": operator.ge, "<": operator.lt, ">": operator.gt, "==": operator.eq}
TOP_KEYS = {"expect", "expected_quantity", "reason", "setup", "ci", "criterion"}
CRITERION_KEYS = {"metric", "op", "threshold", "reason"}
SETUP_KEYS = {"perturbation", "seed", "fluid_velocity", "settle"}
QUANTITIES = ("nonfinite", "escape", "density_error", "dt_collapse", "max_steps")


class StabilityFileError(ValueError):
    pass


def stability_path(scene_path):
    p = Path(scene_path)
    return p.with_name(p.stem + ".stability.toml")


def load_criteria(scene_path):
    """The checked contents of a scene's `<name>.stability.toml`."""
    path = stability_path(scene_path)
    with open(path, "rb") as f:
        d = tomllib.load(f)
    bad = set(d) - TOP_KEYS
    if bad:
        raise StabilityFileError(f"{path}: unknown keys {sorted(bad)}")
    d.setdefault("expect", "stable")
    if d["expect"] not in ("stable", "unstable"):
        raise StabilityFileError(f"{path}: expect must be \"stable\" or \"unstable\"")
    if d["expect"] == "unstable" and d.get("expected_quantity") not in QUANTITIES:
        raise StabilityFileError(f"{path}: an expected failure needs expected_quantity in {QUANTITIES}")
    if not d.get("reason"):
        raise StabilityFileError(f"{path}: reason is required")
    d.setdefault("setup", {})
    if set(d["setup"]) - SETUP_KEYS:
        raise StabilityFileError(f"{path}: unknown [setup] keys {sorted(set(d['setup']) - SETUP_KEYS)}")
    d.setdefault("ci", {})
    d.setdefault("criterion", [])
    for c in d["criterion"]:
        if set(c) != CRITERION_KEYS or c["op"] not in OPS:
            raise StabilityFileError(f"{path}: each [[criterion]] has exactly {sorted(CRITERION_KEYS)}, op in {list(OPS)}")
        if c["metric"] not in METRICS:
            raise StabilityFileError(f"{path}: unknown metric {c['metric']!r}; expected one of {METRICS}")
    d["path"] = str(path)
    return d


METRICS = ("max_density_error", "energy_ratio", "ekin_ratio", "ekin_growth", "min_pair_dx", "min_wall_dx", "clump_fraction",
           "n_nonfinite",
           "n_outside", "spurious_velocity", "pressure_noise", "profile_l2")


def prepare(sim, setup):
    """Apply a stability file's [setup] to the fluid particles (before the first step)."""
    P, dx = sim.P, sim.scene.dx
    f = P.fl > 0
    if setup.get("perturbation"):
        rng = np.random.default_rng(setup.get("seed", 1))
        d = setup["perturbation"] * dx * rng.uniform(-1.0, 1.0, size=P.pos.shape)
        pos = P.pos + np.where(f, d, 0.0)
        for k in range(sim.dim):  # periodic axes wrap; others are clipped into the domain
            if sim.periodic[k]:
                pos[k] = sim.lo[k] + np.mod(pos[k] - sim.lo[k], sim.length[k])
            else:
                pos[k] = np.where(f, np.clip(pos[k], sim.lo[k], sim.hi[k]), pos[k])
        P.pos[:] = pos
    if setup.get("fluid_velocity") is not None:
        v = np.asarray(setup["fluid_velocity"], dtype=float)
        if v.shape != (sim.dim,):
            raise StabilityFileError(f"fluid_velocity needs {sim.dim} components, got {v.tolist()}")
        P.vel[:, f] = v[:, None]
        sim.vel_prev[:, f] = v[:, None]
    return sim


class StabilityMonitor:
    """An observer for run_scene: `times()`, `observe(sim)` at outputs, `on_step(sim)` after each step."""

    def __init__(self, scene, setup=None):
        from sph.run import output_times

        self.scene = scene
        self.setup = setup or {}
        self._times = output_times(scene)
        g = np.array(scene.vector("physics", "gravity"))
        self.gnorm = float(np.linalg.norm(g))
        self.up = -g / self.gnorm if self.gnorm > 0 else None
        self.rows = []
        self.max_derr = 0.0
        self.E0 = None
        self.H = None
        self.final = {}

    def times(self):
        return self._times

    def on_step(self, sim):
        self.max_derr = max(self.max_derr, float(sim.stats["density_error"]))

    def _height(self, sim, pos):
        return self.up @ (pos - sim.lo[: sim.dim, None])

    def observe(self, sim):
        from scipy.spatial import cKDTree

        P, dx = sim.P, self.scene.dx
        f = P.fl > 0
        self.max_derr = max(self.max_derr, float(sim.stats["density_error"]))
        ek = float(0.5 * (P.mass[f] * (P.vel[:, f] ** 2).sum(axis=0)).sum())
        ep = float((P.mass[f] * self.gnorm * self._height(sim, P.pos[:, f])).sum()) if self.up is not None else 0.0
        if self.E0 is None:
            self.E0 = ek + ep
            if self.up is not None:
                hf = self._height(sim, P.pos[:, f])
                self.H = float(hf.max() - hf.min() + dx)
        finite = np.isfinite(P.pos).all(axis=0) & np.isfinite(P.vel).all(axis=0) & np.isfinite(P.rho)
        n_nonfinite = int((f & ~finite).sum())
        out = np.zeros(P.n, dtype=bool)
        for k in range(sim.dim):
            if not sim.periodic[k]:
                out |= (P.pos[k] < sim.lo_escape[k]) | (P.pos[k] > sim.hi_escape[k])  # the guard rail's limits
        n_out = int((f & out).sum())
        # nearest neighbour of each fluid particle among all particles (periodic axes wrap)
        ok = finite
        box = np.where(sim.periodic[: sim.dim], sim.length[: sim.dim], 0.0)
        rel = P.pos[:, ok] - sim.lo[: sim.dim, None]
        span = np.ptp(rel, axis=1) if rel.size else np.ones(sim.dim)
        boxsize = np.where(box > 0, box, 10.0 * (span + 1.0))
        rel = np.where(box[:, None] > 0, np.mod(rel, np.where(box > 0, box, 1.0)[:, None]),
                       rel - rel.min(axis=1, keepdims=True))
        fo = f[ok]
        ff = cKDTree(rel[:, fo].T, boxsize=boxsize)
        d1 = ff.query(rel[:, fo].T, k=2)[0][:, 1] / dx if fo.sum() > 1 else np.zeros(0)
        clump = float((d1 < 0.5).mean()) if d1.size else float("nan")
        dmin = float(d1.min()) if d1.size else float("nan")
        if (~fo).any():
            wmin = float(cKDTree(rel[:, ~fo].T, boxsize=boxsize).query(rel[:, fo].T, k=1)[0].min()) / dx
        else:
            wmin = float("nan")
        umax = float(np.sqrt((P.vel[:, f] ** 2).sum(axis=0)).max())
        self.rows.append(dict(t=sim.t, ekin=ek, epot=ep, umax=umax, min_pair_dx=dmin, min_wall_dx=wmin, clump_fraction=clump, n_nonfinite=n_nonfinite,
                              n_outside=n_out, density_error=float(sim.stats["density_error"])))
        self.final = {"pos": P.pos[:, f].copy(), "vel": P.vel[:, f].copy(), "p": P.p[f].copy(),
                      "t": sim.t, "lo": sim.lo.copy()}

    def metrics(self):
        r = pd.DataFrame(self.rows)
        m = {"max_density_error": self.max_derr, "n_nonfinite": int(r.n_nonfinite.max()),
             "n_outside": int(r.n_outside.max()), "min_pair_dx": float(r.min_pair_dx.min()),
             "min_wall_dx": float(r.min_wall_dx.min()), "clump_fraction": float(r.clump_fraction.max())}
        E0 = self.E0 or float("nan")
        m["energy_ratio"] = float(((r.ekin + r.epot) / E0).max()) if E0 > 0 else float("nan")
        m["ekin_ratio"] = float((r.ekin / E0).max()) if E0 > 0 else float("nan")
        t_half = 0.5 * r.t.max()
        first, second = r.ekin[r.t <= t_half].max(), r.ekin[r.t > t_half].max()
        m["ekin_growth"] = float(second / first) if first > 0 else float("nan")
        sc, F = self.scene, self.final
        if self.gnorm > 0 and self.H:
            late = r[r.t >= self.setup.get("settle", 0.0) - 1e-12]
            m["spurious_velocity"] = float(late.umax.max() / math.sqrt(self.gnorm * self.H))
            z = self.up @ (F["pos"] - F["lo"][: sc.dim, None])
            res = F["p"] - np.polyval(np.polyfit(z, F["p"], 1), z)
            m["pressure_noise"] = float(np.sqrt((res**2).mean()) / (sc["fluid"]["rho0"] * self.gnorm * self.H))
        else:
            m["spurious_velocity"] = m["pressure_noise"] = float("nan")
        fvec = np.array(sc.vector("physics", "body_force"))
        if np.linalg.norm(fvec) > 0 and sc.dim == 2:
            from . import analytic

            Fm, nu, L = float(np.linalg.norm(fvec)), sc["fluid"]["nu"], sc["case"]["length_scale"]
            y = F["pos"][1] - F["lo"][1]
            row = np.floor(y / sc.dx).astype(int)
            n = np.bincount(row)
            ok = n > 0
            yc, u = np.bincount(row, y)[ok] / n[ok], np.bincount(row, F["vel"][0])[ok] / n[ok]
            ref = analytic.poiseuille_u(yc, F["t"], Fm, nu, L)
            m["profile_l2"] = float(np.sqrt(((u - ref) ** 2).mean()) / analytic.poiseuille_umax(Fm, nu, L))
        else:
            m["profile_l2"] = float("nan")
        return m

    def series(self):
        return pd.DataFrame(self.rows)


def evaluate(criteria, metrics):
    """[{metric, op, threshold, value, ok, reason}] for each [[criterion]] (a NaN value fails)."""
    out = []
    for c in criteria["criterion"]:
        v = metrics.get(c["metric"], float("nan"))
        ok = bool(v == v and OPS[c["op"]](v, c["threshold"]))
        out.append({**c, "value": v, "ok": ok})
    return out


def run_case(scene_path, out_dir, overrides=None, ci=True, setup=None, progress=False):
    """Run a hard scene with its [setup] (and, with ci=True, its [ci] overrides before `overrides`).

    Returns (summary, metrics, criteria results, criteria); summary["status"] is "ok" or "unstable"."""
    from sph import io
    from sph.integrate import Simulation
    from sph.run import run_scene
    from sph.scene import load_scene

    crit = load_criteria(scene_path)
    ov = dict(crit["ci"]) if ci else {}
    ov.update(overrides or {})
    scene = load_scene(scene_path, ov)
    sim = prepare(Simulation(scene), crit["setup"] if setup is None else setup)
    mon = StabilityMonitor(scene, crit["setup"])
    summary, sim = run_scene(scene, out_dir, observers=[mon], progress=progress, sim=sim, on_step=mon.on_step)
    metrics = mon.metrics() if mon.rows else {}
    results = evaluate(crit, metrics) if summary["status"] == "ok" else []
    summary["metrics"] = metrics
    summary["stability"] = {"expect": crit["expect"], "criteria": results}
    io.write_json(Path(out_dir) / "summary.json", summary)
    io.write_csv(Path(out_dir) / "stability_series.csv", mon.series())
    return summary, metrics, results, crit


# ---- stability maps --------------------------------------------------------------------------------
SWEEPABLE = {"cfl": "numerics.cfl", "c0": "physics.c0", "kernel": "numerics.kernel",
             "h_over_dx": "numerics.h_over_dx"}


def _key(name):
    return SWEEPABLE.get(name, name)


def stability_map(scene_path, sweeps: dict, out_root, base=None, t_end=None, progress=False):
    """Run `scene_path` over the grid of `sweeps` ({"numerics.cfl": [...], "physics.c0": [...], ...}; the
    short names cfl, c0, kernel, h_over_dx also work; one or two keys, the rest at the scene's values)
    with `base` overrides and a short `t_end`. A "physics.c0" list may be given as ratios c0/u_max by
    the key "c0_over_umax" (u_max = sqrt(2 g H) for gravity cases, else the scene's c0/10).

    Returns a DataFrame, one row per run: the swept values, status ("stable" | "unstable"), quantity
    (which guard rail fired), reason, steps, t reached, wall_time_s, n_fluid, cost = particle-steps
    (n_fluid x steps), cost_pairs = cost x (h/dx)^dim (proportional to the pair interactions, so a larger h
    is not free), max_density_error, cheapest (True on the stable row of least cost_pairs; the same
    order as cost when h/dx is not swept)."""
    from sph.scene import load_scene

    scene_path = Path(scene_path)
    base = dict(base or {})
    if t_end is not None:
        base["numerics.t_end"] = t_end
    ref = load_scene(scene_path, base)
    sweeps = {_key(k): list(v) for k, v in sweeps.items()}
    if "c0_over_umax" in sweeps:
        g = np.linalg.norm(ref.vector("physics", "gravity"))
        blocks = ref["geometry"]["fluid"]
        if g > 0:
            top = max(b["max"][-1] if b["kind"] == "box" else b["center"][-1] + b["semi_axes"][-1] for b in blocks)
            umax = math.sqrt(2 * g * top)
        else:
            umax = ref["physics"]["c0"] / 10.0
        sweeps["physics.c0"] = [r * umax for r in sweeps.pop("c0_over_umax")]
    if not 1 <= len(sweeps) <= 2:
        raise ValueError("vary one or two parameters at a time")
    names = list(sweeps)
    rows = []
    for combo in itertools.product(*sweeps.values()):
        ov = dict(base, **dict(zip(names, combo)))
        tag = "_".join(f"{n.split('.')[-1]}-{v}" for n, v in zip(names, combo))
        out = Path(out_root) / ref.name / tag
        t0 = time.perf_counter()
        try:
            summary, metrics, _, _ = run_case(scene_path, out, overrides=ov, ci=False, setup={}, progress=progress)
        except ValueError as e:  # a setting the scene rejects (SceneError is a ValueError)
            rows.append({**dict(zip(names, combo)), "status": "invalid", "quantity": "", "reason": str(e),
                         "steps": 0, "t": 0.0, "wall_time_s": 0.0, "n_fluid": 0, "cost": 0, "cost_pairs": 0.0,
                         "max_density_error": float("nan")})
            continue
        u = summary.get("unstable") or {}
        rows.append({**dict(zip(names, combo)),
                     "status": "stable" if summary["status"] == "ok" else "unstable",
                     "quantity": u.get("quantity", ""), "reason": summary["status_reason"],
                     "steps": summary["steps"], "t": summary["t"], "wall_time_s": time.perf_counter() - t0,
                     "n_fluid": summary["n_fluid"], "cost": summary["n_fluid"] * summary["steps"],
                     "cost_pairs": summary["n_fluid"] * summary["steps"] * (summary["h"] / summary["dx"]) ** ref.dim,
                     "max_density_error": metrics.get("max_density_error", float("nan"))})
    df = pd.DataFrame(rows)
    df.attrs.update(case=ref.name, params=names, t_end=ref["numerics"]["t_end"],
                    defaults={n: _scene_value(ref, n) for n in names})
    df["cheapest"] = False
    stable = df[df.status == "stable"]
    if len(stable):
        df.loc[stable.cost_pairs.idxmin(), "cheapest"] = True
    return df


def _scene_value(scene, dotted):
    s, k = dotted.split(".", 1)
    return scene[s][k]


def plot_stability_map(df, path, title=None):
    """PNG: parameter vs parameter (or vs cost for one parameter), green stable / red unstable, the
    cheapest stable setting circled, each point labelled with its cost in particle-steps."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    params = df.attrs.get("params") or [c for c in df.columns if "." in c]
    fig, ax = plt.subplots(figsize=(6.4, 4.6))

    def axis(col):
        vals = list(dict.fromkeys(df[col]))
        if all(isinstance(v, (int, float, np.number)) for v in vals):
            return df[col].astype(float), None
        idx = {v: i for i, v in enumerate(vals)}
        return df[col].map(idx).astype(float), vals

    x, xl = axis(params[0])
    if len(params) > 1:
        y, yl = axis(params[1])
        ylabel = params[1]
    else:
        y, yl = df["cost"].astype(float), None
        ylabel = "cost (particle-steps)"
    colour = df.status.map({"stable": "tab:green", "unstable": "tab:red"}).fillna("tab:gray")
    ax.scatter(x, y, c=colour, s=90, edgecolors="k", zorder=3)
    for xi, yi, r in zip(x, y, df.itertuples()):
        ax.annotate(f"{r.cost / 1e6:.2g}M" if r.status == "stable" else (r.quantity or r.status),
                    (xi, yi), textcoords="offset points", xytext=(0, 9), ha="center", fontsize=7)
    ch = df.cheapest.to_numpy()
    if ch.any():
        ax.scatter(x[ch], y[ch], s=380, facecolors="none", edgecolors="tab:blue", linewidths=2, zorder=4,
                   label="cheapest stable")
        ax.legend(loc="best", fontsize=8)
    if xl:
        ax.set_xticks(range(len(xl)), xl)
    if yl:
        ax.set_yticks(range(len(yl)), yl)
    ax.set_xlabel(params[0])
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    ax.set_title(title or f"{df.attrs.get('case', '')}: stable (green) / unstable (red), "
                 f"t_end = {df.attrs.get('t_end', '')} s", fontsize=9)
    fig.tight_layout()
    from sph import io

    with io.atomic_path(path, ".png") as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
    return path


# the quick maps: around each scene's defaults, short runs (CI resolution)
QUICK = {
    "dam_break_violent": {
        "base": {"numerics.resolution": 10.0}, "t_end": 0.15,
        "maps": [{"numerics.cfl": [0.1, 0.2, 0.4, 0.8], "c0_over_umax": [5.0, 10.0, 20.0]},
                 {"numerics.kernel": ["wendland_c2", "cubic_spline", "quintic_spline"],
                  "numerics.h_over_dx": [1.0, 1.3, 2.0]}]},
    "droplet_high_sigma": {
        "base": {"numerics.resolution": 8.0}, "t_end": 0.05,
        "maps": [{"numerics.cfl": [0.1, 0.2, 0.4, 0.8], "c0_over_umax": [5.0, 10.0, 20.0]}]},
}
FULL = {
    "dam_break_violent": {
        "base": {"numerics.resolution": 20.0}, "t_end": 0.3,
        "maps": [{"numerics.cfl": [0.05, 0.1, 0.2, 0.3, 0.4, 0.6, 0.8], "c0_over_umax": [3.0, 5.0, 10.0, 20.0]},
                 {"numerics.kernel": ["wendland_c2", "cubic_spline", "quintic_spline"],
                  "numerics.h_over_dx": [1.0, 1.2, 1.3, 1.5, 2.0]}]},
    "droplet_high_sigma": {
        "base": {"numerics.resolution": 10.0}, "t_end": 0.1,
        "maps": [{"numerics.cfl": [0.1, 0.2, 0.3, 0.4, 0.6, 0.8], "c0_over_umax": [3.0, 5.0, 10.0, 20.0]},
                 {"numerics.kernel": ["wendland_c2", "cubic_spline", "quintic_spline"],
                  "numerics.h_over_dx": [1.0, 1.3, 1.5, 2.0]}]},
}


def make_maps(out_root, quick=True, progress=False):
    """Every map of QUICK (or FULL): `<out_root>/<case>_<i>.csv/.png`; returns {name: DataFrame}."""
    from sph import io

    plan = QUICK if quick else FULL
    out_root = Path(out_root)
    res = {}
    for case, spec in plan.items():
        for i, sweeps in enumerate(spec["maps"]):
            df = stability_map(HARD / f"{case}.toml", sweeps, out_root / "runs", base=spec["base"],
                               t_end=spec["t_end"], progress=progress)
            name = f"{case}_{i}"
            io.write_csv(out_root / f"{name}.csv", df)
            plot_stability_map(df, out_root / f"{name}.png")
            io.write_text(out_root / f"{name}.json", json.dumps(df.attrs, default=str, indent=1))
            res[name] = df
    return res


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m validation.stability",
                                 description="Stability maps of the hard dam break and drop.")
    ap.add_argument("--quick", action="store_true", help="CI size (~2 min)")
    ap.add_argument("--out", default="out/stability", help="output folder")
    a = ap.parse_args(argv)
    t0 = time.perf_counter()
    for name, df in make_maps(a.out, quick=a.quick).items():
        cols = [c for c in df.columns if "." in c] + ["status", "quantity", "steps", "cost", "cost_pairs",
                                                      "wall_time_s", "cheapest"]
        print(f"== {name}\n{df[cols].to_string(index=False)}")
    print(f"total {time.perf_counter() - t0:.0f} s; maps in {a.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
