"""The lid-driven cavity analysis ([validation] analysis = "cavity"): centre-line profiles against Ghia,
Ghia & Shin (1982), J. Comput. Phys. 48:387-411, Tables I and II.

At every output time the velocity is sampled on the two centre lines, u(y) at x = L/2 and v(x) at y = L/2,
by a Shepard-normalised kernel sum over the fluid and the wall particles,

    v(x) = sum_j V_j v_j W(x - x_j) / sum_j V_j W(x - x_j),

the walls carrying their Adami et al. (2012) ghost velocities 2 v_w - vtilde (the values the viscous term
sees), so the sum is the mirror extrapolation to the wall's velocity near a wall instead of a one-sided
average of the fluid. series.csv holds the RMS against Ghia at each output time (how steady the run got).
Ghia's solution is steady, and the particles' velocity carries a noise of their disorder, so the profiles
compared are the mean of the outputs over the last AVERAGE_OVER of the run (profiles.csv: coordinate over
L, velocity over the lid speed U; also the last output's, line *_last). Metrics (validation.metrics.
cavity_metrics): m_centreline_rms* of the mean, m_centreline_rms_last of the last output, and
m_centreline_rms_drift, the spread of the per-output RMS over that window (a run that is not steady yet
shows it). The lid is the face y+ moving along x; Re = U L/nu must be one of Ghia's stored Reynolds
numbers (validation.references.GHIA_RE).
"""
import math

import numpy as np
import pandas as pd

from sph.kernels import KERNEL_SETS, shape_functions

from . import metrics
from .references import GHIA_RE, ghia_centrelines

N_LINE = 101  # samples per centre line
AVERAGE_OVER = 0.25  # the fraction of t_end at the end whose outputs are averaged


def lid(scene):
    """(U, L, Re) of a cavity scene (a Scene or its dict): the face y+ moving along x in a square 2D domain."""
    g, dim = scene["geometry"], scene["case"]["dim"]
    wv = {f: v for f, v in g["wall_velocity"].items() if any(v)}
    if dim != 2 or set(wv) != {"y+"} or wv["y+"][1] != 0.0:
        raise ValueError(f"analysis cavity: a 2D scene with only the face \"y+\" moving along x; got dim "
                         f"{dim}, wall_velocity {wv}")
    span = np.array(g["domain_max"]) - np.array(g["domain_min"])
    if not math.isclose(span[0], span[1], rel_tol=1e-9):
        raise ValueError(f"analysis cavity: the domain must be square, got {span.tolist()} m")
    U, L = float(wv["y+"][0]), float(span[0])
    if U < 0.0:
        raise ValueError(f"analysis cavity: the lid y+ must move along +x, as Ghia et al.'s (their profiles' sign); "
                         f"got u = {U:g} m/s")
    return U, L, U * L / scene["fluid"]["nu"]


def ghia_re(re):
    """Ghia's Reynolds number that `re` is (relative difference < 1e-6), else ValueError."""
    for r in GHIA_RE:
        if abs(re - r) <= 1e-6 * r:
            return r
    raise ValueError(f"analysis cavity: Re = U L/nu = {re:g}; Ghia et al.'s tables are stored for {GHIA_RE}")


def shepard_velocity(points, pos, vel, vol, H, kernel):
    """Shepard-normalised kernel sum of vel (dim, N) at points (n, dim) over all particles within H; NaN where
    there are none."""
    from scipy.spatial import cKDTree

    f = np.vectorize(shape_functions(KERNEL_SETS[kernel][0])[0], otypes=[float])
    tree = cKDTree(pos.T)
    out = np.full((points.shape[0], vel.shape[0]), np.nan)
    for i, near in enumerate(tree.query_ball_point(points, H)):
        if near:
            near = np.asarray(near)
            w = f(np.sqrt(((pos[:, near].T - points[i]) ** 2).sum(axis=1)) / H) * vol[near]
            if w.sum() > 0.0:
                out[i] = (vel[:, near] * w).sum(axis=1) / w.sum()
    return out


class Cavity:
    def __init__(self, scene):
        self.scene = scene
        self.U, self.L, re = lid(scene)
        self.re = ghia_re(re)
        self.ghia_u, self.ghia_v = ghia_centrelines(self.re)
        self.lo = np.array(scene["geometry"]["domain_min"])
        self.rows = []
        self.frames = []  # (t, lines) of every output

    def times(self):
        t_end = self.scene["numerics"]["t_end"]
        dt = self.scene["output"]["interval"] or t_end / 50
        times = list(np.arange(0.0, t_end + 0.5 * dt, dt))
        if times[-1] < t_end * (1.0 - 1e-9):  # a run shorter than the interval (or not a multiple) ends on t_end
            times.append(t_end)
        return times

    def profiles(self, sim):
        """((s, u/U) at x = L/2, (s, v/U) at y = L/2), s = coordinate over L, from 0 to 1 with the walls."""
        P = sim.P
        s = np.linspace(0.0, 1.0, N_LINE)
        mid = np.full(N_LINE, 0.5)
        vol = P.mass / P.rho
        args = (P.pos, P.vel, vol, self.scene.H, self.scene["numerics"]["kernel"])
        vu = shepard_velocity(self.lo + self.L * np.stack([mid, s], axis=1), *args)
        vv = shepard_velocity(self.lo + self.L * np.stack([s, mid], axis=1), *args)
        return (s, vu[:, 0] / self.U), (s, vv[:, 1] / self.U)

    def observe(self, sim):
        if sim.t == 0.0:
            return
        lines = self.profiles(sim)
        f = sim.P.fl > 0
        m = metrics.cavity_metrics(*lines, self.ghia_u, self.ghia_v)
        self.rows.append({"t": sim.t, "ekin": float(0.5 * (sim.P.mass[f] * (sim.P.vel[:, f] ** 2).sum(axis=0)).sum()),
                          **{k[2:]: v for k, v in m.items()}})
        self.frames.append((sim.t, lines))

    def finish(self):
        t_end = self.scene["numerics"]["t_end"]
        window = [ln for t, ln in self.frames if t >= (1.0 - AVERAGE_OVER) * t_end - 1e-9 * t_end]
        if not window:  # no output after t = 0 (times() ends on t_end, so only a run that stopped at once)
            return {}, {}
        (su, _), (sv, _) = window[0]
        u = np.mean([ln[0][1] for ln in window], axis=0)
        v = np.mean([ln[1][1] for ln in window], axis=0)
        (_, u_last), (_, v_last) = self.frames[-1][1]
        prof = pd.concat([pd.DataFrame({"line": "u_x0.5", "s": su, "value": u}),
                          pd.DataFrame({"line": "v_y0.5", "s": sv, "value": v}),
                          pd.DataFrame({"line": "u_x0.5_last", "s": su, "value": u_last}),
                          pd.DataFrame({"line": "v_y0.5_last", "s": sv, "value": v_last})], ignore_index=True)
        series = pd.DataFrame(self.rows)
        m = metrics.cavity_metrics((su, u), (sv, v), self.ghia_u, self.ghia_v)
        m["m_centreline_rms_last"] = series["centreline_rms"].iloc[-1]
        late = series[series["t"] >= (1.0 - AVERAGE_OVER) * t_end - 1e-9 * t_end]
        m["m_centreline_rms_drift"] = float(late["centreline_rms"].max() - late["centreline_rms"].min())
        return {"profiles.csv": prof, "series.csv": series}, m
