"""What carries a wall sensor's first-impact peak (issue 15: Lobovsky sensor 1 in dam_break_impact_2d).

    python tools/impact_peak.py cases/dam_break_impact_2d.toml --out DIR [--sensor sensor_1]
        [--from 2.3 --to 3.0] [--set numerics.resolution=40 ...]

Runs the scene to t sqrt(g/H) = FROM (H = case.length_scale) and then step by step to TO, and writes
DIR/impact_peak.csv with one row per step: tau = t sqrt(g/H), dt, and in units of rho0 g H:
- p_sensor: the sensor as sph.probes samples it (Shepard sum over the fluid in its support), at every step;
  p_in1, p_in2: the same sum one and two dx inside the fluid along the wall normal;
- p_patch: the x-force of the fluid's pressure on the wall row behind the face at 0 < y < dx (the
  symmetric pressure term, Monaghan 1992) over that row's height dx: the load on the wall beside the sensor;
- n_fluid, fraction: the fluid particles in the sensor's support and their kernel sum sum_f V_f W (1 in the
  bulk, ~1/2 on a wall face);
- of the particle with the largest Shepard weight k: share (its weight / the sum), p_k, drho_k = rho_k/rho0 - 1,
  gamma_wall, gamma_fluid (sum_j V_j W_kj over the wall / fluid particles: the kernel fractions whose
  change continuity integrates, drho/rho ~ d(sum_j V_j W_kj)), x_k, y_k, u_k, v_k.
It prints the first impact (metrics.first_impact on the per-step record), the peak's row and the spike's
full width at half maximum (ms) beside dx/U and dx/c0, and the impulse inside it.
The sensor must lie on the x+ face (a downstream wall sensor); 2D only. Exit 2 on bad input.
"""
import argparse
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from sph.integrate import Simulation, Unstable, run  # noqa: E402
from sph.kernels import KERNEL_SETS, shape_functions, sigma  # noqa: E402
from sph.probes import _sampler  # noqa: E402
from sph.scene import SceneError, load_scene  # noqa: E402
from validation.metrics import first_impact  # noqa: E402


def _kernel(scene):
    """(W(r), W'(r)/r) of the scene's interpolation kernel on arrays (0 beyond the support)."""
    from numba import njit

    name = KERNEL_SETS[scene["numerics"]["kernel"]][0]
    f, df = shape_functions(name)[:2]
    H, s = scene.H, sigma(name, scene.dim)

    @njit
    def _map(r, deriv):
        out = np.zeros(r.size)
        for i in range(r.size):
            if r.flat[i] < H:
                q = r.flat[i] / H
                out[i] = s / H**3 * df(q) / r.flat[i] if deriv else s / H**2 * f(q)
        return out

    def W(r):
        return _map(np.ascontiguousarray(r, dtype=np.float64), False).reshape(np.shape(r))

    def F(r):
        r = np.ascontiguousarray(r, dtype=np.float64)
        return _map(np.maximum(r, 1e-300), True).reshape(np.shape(r))

    return W, F


def sample(sim, scene, point, W, F, pressure, g):
    P, H, dx = sim.P, scene.H, scene.dx
    pg = scene["fluid"]["rho0"] * float(np.linalg.norm(g)) * scene["case"]["length_scale"]
    f = P.fl > 0
    V = P.mass / P.rho
    row = {"dt": sim.dt}
    for name, off in (("p_sensor", 0.0), ("p_in1", dx), ("p_in2", 2 * dx)):
        x = point - np.array([off, 0.0])
        row[name] = pressure(x, P.pos, P.p, P.rho, V, P.fl, g, H) / pg
    d = np.hypot(P.pos[0] - point[0], P.pos[1] - point[1])
    near = np.flatnonzero(f & (d < H))
    w = V[near] * W(d[near])
    row["n_fluid"], row["fraction"] = near.size, float(w.sum())
    if near.size:
        k = near[np.argmax(w)]
        rk = np.hypot(P.pos[0] - P.pos[0, k], P.pos[1] - P.pos[1, k])
        wk = V * W(rk)
        row.update(share=float(w.max() / w.sum()), p_k=P.p[k] / pg, drho_k=P.rho[k] / scene["fluid"]["rho0"] - 1,
                   gamma_wall=float(wk[~f].sum()), gamma_fluid=float(wk[f].sum()), x_k=P.pos[0, k],
                   y_k=P.pos[1, k], u_k=P.vel[0, k], v_k=P.vel[1, k])
    face = scene["geometry"]["domain_max"][0]
    wrow = np.flatnonzero(~f & (P.pos[0] > face) & (P.pos[0] < face + H) & (P.pos[1] > 0) & (P.pos[1] < dx))
    fn = np.flatnonzero(f & (P.pos[0] > face - 2 * H) & (P.pos[1] < dx + 2 * H))
    fx = 0.0
    if fn.size and wrow.size:
        rx = P.pos[0, fn][:, None] - P.pos[0, wrow][None, :]
        ry = P.pos[1, fn][:, None] - P.pos[1, wrow][None, :]
        prr = P.p / P.rho**2
        fp = -F(np.hypot(rx, ry)) * (prr[fn][:, None] + prr[wrow][None, :])
        fx = -float((P.mass[fn][:, None] * P.mass[wrow][None, :] * fp * rx).sum())  # on the wall
    row["p_patch"] = fx / dx / pg
    return row


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("scene")
    ap.add_argument("--out", required=True)
    ap.add_argument("--sensor", default="sensor_1")
    ap.add_argument("--from", dest="t0", type=float, default=2.3, help="t sqrt(g/H) where stepping starts")
    ap.add_argument("--to", dest="t1", type=float, default=3.0, help="t sqrt(g/H) where it ends")
    ap.add_argument("--set", action="append", default=[], help="section.key=value")
    a = ap.parse_args(argv)
    try:
        scene = load_scene(a.scene, a.set)
    except SceneError as e:
        print(e, file=sys.stderr)
        return 2
    spec = [p for p in scene["output"]["probes"] if p["name"] == a.sensor and p["kind"] == "pressure"]
    if scene.dim != 2 or not spec or abs(spec[0]["point"][0] - scene["geometry"]["domain_max"][0]) > 1e-12:
        print(f"{a.scene}: [output.probes] {a.sensor!r}: need a 2D pressure sensor on the x+ face", file=sys.stderr)
        return 2
    if not a.t1 > a.t0 >= 0:
        print("--from, --to: need 0 <= from < to", file=sys.stderr)
        return 2
    import pandas as pd

    point = np.array(spec[0]["point"], dtype=float)
    g = np.array(scene.vector("physics", "gravity"), dtype=float)
    Hc = scene["case"]["length_scale"]
    sc = math.sqrt(float(np.linalg.norm(g)) / Hc)
    W, F = _kernel(scene)
    pressure = _sampler(scene["numerics"]["kernel"])[0]
    sim = Simulation(scene)
    run(sim, t_end=a.t0 / sc)
    rows = []
    try:
        while sim.t < a.t1 / sc:
            sim.step()
            rows.append({"tau": sim.t * sc, **sample(sim, scene, point, W, F, pressure, g)})
    except Unstable as e:  # the record up to the guard rail is still written and read
        print(f"UNSTABLE at tau {sim.t * sc:.3f}: {e}", file=sys.stderr)
    d = pd.DataFrame(rows)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    d.to_csv(out / "impact_peak.csv", index=False)
    t_imp, peak = first_impact(d["tau"], d["p_sensor"])
    print(f"{scene.name} at H/dx {scene['numerics']['resolution']:g}: first impact tau {t_imp:.3f}, peak {peak:.2f} rho g H")
    if not math.isfinite(t_imp):
        return 0
    s = d["p_sensor"].fillna(0.0)
    i = int(s[(d["tau"] >= t_imp) & (d["tau"] <= t_imp + 0.5)].idxmax())
    a0, b0 = i, i
    while a0 > 0 and s[a0] > s[i] / 2:
        a0 -= 1
    while b0 < len(s) - 1 and s[b0] > s[i] / 2:
        b0 += 1
    fwhm = (d["tau"][b0] - d["tau"][a0]) / sc
    U = math.hypot(d["u_k"][i], d["v_k"][i]) if "u_k" in d else math.nan
    U_in = d["u_k"][max(0, a0 - 1):i + 1].max()
    print(d.loc[i].to_string())
    print(f"spike FWHM {fwhm * 1e3:.2f} ms; dx/u_in {scene.dx / U_in * 1e3:.2f} ms (u_in = {U_in:.2f} m/s, |u_k| at the peak "
          f"{U:.2f}); dx/c0 {scene.dx / scene['physics']['c0'] * 1e3:.3f} ms; impulse in it "
          f"{np.trapezoid(s[a0:b0 + 1], d['tau'][a0:b0 + 1]):.3f} rho g H sqrt(H/g)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
