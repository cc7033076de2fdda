"""Circular Couette flow (2D Taylor-Couette), the analysis "taylor_couette": u_theta(r) between an inner
cylinder of radius R1 rotating at Omega from t = 0 and an outer one of radius R2 at rest, against the
start-up series and its steady A r + B/r (validation.analytic.taylor_couette_u).

The cylinders are the scene's two obstacles (sph.moving_obstacles): a disc (kind = "ellipse", equal
semi_axes R1) with angular_velocity Omega, and a circle of radius R2 with inside = false (the wall outside
it) at rest, about the same centre. At each probe time of Morris et al.'s series (validation.metrics.PROBE_TIMES)
and at t_end, the fluid's u_theta = (-(y - c_y) u + (x - c_x) v) / r is averaged over rings of width dx
from R1, beside the series averaged over the same particles; metrics relative to the wall speed Omega R1
(validation.metrics.profile_metrics: m_l2_/m_linf_ at each probe time and at t_end, "_steady"). With the case's
walls and fluid on rings (packing = "rings", sph.ring_packing: fluid rings at R1 + (k + 1/2) dx) each ring of
width dx starts with one ring of particles.
"""
import numpy as np
import pandas as pd

from . import analytic, metrics


def cylinders(scene):
    """(centre (2,), R1, R2, Omega) of a 2D Taylor-Couette scene; ValueError naming what is missing."""
    if scene.dim != 2:
        raise ValueError("analysis taylor_couette: needs case.dim = 2")
    obs = scene["geometry"]["obstacles"]
    inner = [b for b in obs if b["kind"] == "ellipse" and b.get("inside", True)]
    outer = [b for b in obs if b["kind"] == "ellipse" and not b.get("inside", True)]
    if len(obs) != 2 or len(inner) != 1 or len(outer) != 1:
        raise ValueError("analysis taylor_couette: needs two obstacles, a disc (kind = \"ellipse\") and a circle "
                         f"with inside = false; got {obs}")
    a, b = inner[0], outer[0]
    if a["center"] != b["center"] or len(set(a["semi_axes"])) > 1 or len(set(b["semi_axes"])) > 1:
        raise ValueError("analysis taylor_couette: the disc and the outer circle must be circles about one centre")
    if b.get("angular_velocity", 0.0) or any(b.get("velocity", [])) or any(a.get("velocity", [])):
        raise ValueError("analysis taylor_couette: only the inner disc moves (angular_velocity)")
    R1, R2 = a["semi_axes"][0], b["semi_axes"][0]
    if not R1 < R2:
        raise ValueError(f"analysis taylor_couette: the disc (R1 = {R1}) must lie inside the circle (R2 = {R2})")
    return np.array(a["center"]), R1, R2, float(a.get("angular_velocity", 0.0))


class TaylorCouette:
    def __init__(self, scene):
        self.scene = scene
        self.c, self.R1, self.R2, self.omega = cylinders(scene)
        self.nu = scene["fluid"]["nu"]
        self.frames = []

    def times(self):
        t_end = self.scene["numerics"]["t_end"]
        return sorted({*(t for t in metrics.PROBE_TIMES if t < t_end), t_end})

    def observe(self, sim):
        if sim.t == 0.0:
            return
        P, dx = sim.P, self.scene.dx
        f = P.fl > 0
        d = P.pos[:, f] - self.c[:, None]
        r = np.sqrt((d**2).sum(axis=0))
        ut = (-d[1] * P.vel[0, f] + d[0] * P.vel[1, f]) / r
        ring = np.floor((r - self.R1) / dx).astype(int)
        ok = (ring >= 0) & (r <= self.R2)
        ring, r, ut = ring[ok], r[ok], ut[ok]
        n = np.bincount(ring)
        has = n > 0
        ref = analytic.taylor_couette_u(r, sim.t, self.omega, self.R1, self.R2, self.nu)
        self.frames.append(pd.DataFrame({"t": sim.t, "r": np.bincount(ring, r)[has] / n[has],
                                         "u": np.bincount(ring, ut)[has] / n[has],
                                         "u_ref": np.bincount(ring, ref)[has] / n[has]}))

    def finish(self):
        prof = pd.concat(self.frames, ignore_index=True)  # r: the ring's mean radius (m), u: u_theta
        return {"profiles.csv": prof}, metrics.profile_metrics(prof, abs(self.omega) * self.R1)
