"""Probes: pressure sensors at points and water-height gauges on vertical lines, sampled during a run and
written to `probes.csv` (t in s, then one column per probe: Pa for a sensor, m for a gauge). They are what
DualSPHysics' gauges and SPHinXsys' observers are; their positions are in the scene (`[[output.probes]]`).

pressure  p(x) = sum_f (p_f + rho_f g.(x - x_f)) W(x - x_f) V_f / sum_f W(x - x_f) V_f over the fluid
          particles f (Shepard-normalised; the hydrostatic term is the one of Adami, Hu & Adams 2012's wall
          extrapolation, eq. 27), so a sensor on a wall face, sampled from the fluid side as experiments
          mount them, reads rho g depth in a tank at rest.
height    the highest point of the vertical line above `point` where the kernel-summed fluid fraction
          c(x) = sum_f V_f W(x - x_f) / (1 - sum_w V_w W(x - x_w)) is >= 1/2 (the edge of the particles'
          volumes), linearly interpolated between samples dx/8 apart; "vertical" is against gravity (the
          last axis without gravity). The wall particles w take their part of the support out of the
          normalisation, so a gauge on a wall face reads the depth there (without it a gauge on the face of a
          tank 1 m deep read 0: the fluid fills half its support).
A sample is taken after the first step that reaches each multiple of `output.probe_interval` (0: at every
output time), at that step's own time: sampling never shortens a step.
"""
import math

import numpy as np
from numba import njit

from .kernels import KERNEL_SETS, shape_functions, sigma

_samplers = {}


def _sampler(kernel):
    """(pressure, fraction) njit functions for the interpolation kernel of a kernel set (compiled once per
    process: closures over the kernel's shape function, which Numba cannot cache on disk)."""
    if kernel in _samplers:
        return _samplers[kernel]
    f = shape_functions(KERNEL_SETS[kernel][0])[0]

    @njit
    def pressure(x, pos, p, rho, vol, fl, g, H):
        num = den = 0.0
        for i in range(rho.size):
            if fl[i] == 0.0:
                continue
            r2 = 0.0
            gr = 0.0
            for k in range(x.size):
                d = x[k] - pos[k, i]
                r2 += d * d
                gr += g[k] * d
            if r2 < H * H:
                w = f(math.sqrt(r2) / H) * vol[i]
                num += (p[i] + rho[i] * gr) * w
                den += w
        return num / den if den > 0.0 else math.nan

    @njit
    def fraction(x, pos, vol, fl, cand, norm, H):
        cf = cw = 0.0
        for i in cand:
            r2 = 0.0
            for k in range(x.size):
                d = x[k] - pos[k, i]
                r2 += d * d
            if r2 < H * H:
                w = f(math.sqrt(r2) / H) * vol[i]
                if fl[i] > 0.0:
                    cf += w
                else:
                    cw += w
        # of the support's part outside the walls (1 away from them; ~1/2 on a face, 1/4 in a corner)
        return cf * norm / max(1.0 - cw * norm, 0.1)

    _samplers[kernel] = (pressure, fraction)
    return _samplers[kernel]


def vertical_axis(scene):
    """The axis gauges measure along: the largest component of gravity, else the last axis."""
    g = np.array(scene.vector("physics", "gravity"))
    return int(np.argmax(np.abs(g))) if np.any(g != 0.0) else scene.dim - 1


class Probes:
    """The scene's probes; `maybe_sample(sim)` after each step, `frame()` the table of samples."""

    def __init__(self, scene):
        self.scene = scene
        self.specs = scene["output"]["probes"]
        o = scene["output"]
        self.interval = o["probe_interval"] or (o["interval"] or scene["numerics"]["t_end"] / 50)
        self.H = scene.H
        self.norm = sigma(KERNEL_SETS[scene["numerics"]["kernel"]][0], scene.dim) / self.H ** scene.dim
        self.g = np.array(scene.vector("physics", "gravity"), dtype=np.float64)
        self.axis = vertical_axis(scene)
        self.top = scene["geometry"]["domain_max"][self.axis]
        self.rows = []
        self.next_t = 0.0

    def __bool__(self):
        return bool(self.specs)

    def next_due(self):
        """The time from which a step's state is sampled (the compiled loop stops after that step)."""
        return self.next_t - 1e-12 * max(1.0, self.next_t)

    def maybe_sample(self, sim):
        if not self.specs or sim.t < self.next_due():
            return
        self.rows.append(self.sample(sim))
        self.next_t = (math.floor(sim.t / self.interval + 1e-9) + 1) * self.interval

    def sample_end(self, sim):
        """A last row at the run's end (t_end is not always a multiple of the interval), unless the last
        row is at that time."""
        if self.specs and (not self.rows or self.rows[-1]["t"] < sim.t - 1e-12 * max(1.0, sim.t)):
            self.rows.append(self.sample(sim))

    def sample(self, sim):
        """{t, name: value} at sim's present state."""
        P = sim.P
        pressure, fraction = _sampler(self.scene["numerics"]["kernel"])
        vol = P.mass / P.rho
        row = {"t": sim.t}
        for pr in self.specs:
            x = np.array(pr["point"], dtype=np.float64)
            if pr["kind"] == "pressure":
                row[pr["name"]] = pressure(x, P.pos, P.p, P.rho, vol, P.fl, self.g, self.H)
            else:
                row[pr["name"]] = self._height(x, P, vol, fraction)
        return row

    def _height(self, foot, P, vol, fraction):
        """Highest point of the line where the fluid fraction is >= 1/2, searched from the top down."""
        a, H = self.axis, self.H
        others = [k for k in range(foot.size) if k != a]
        near = np.ones(P.fl.size, dtype=np.bool_)  # fluid and walls (the walls' part of the support)
        for k in others:
            near &= np.abs(P.pos[k] - foot[k]) < H
        cand = np.flatnonzero(near)
        if not (P.fl[cand] > 0).any():
            return 0.0
        step = self.scene.dx / 8
        x = foot.copy()
        y = min(self.top, float(P.pos[a, cand[P.fl[cand] > 0]].max()) + H)
        c_above = 0.0
        while y > foot[a]:
            x[a] = y
            c = fraction(x, P.pos, vol, P.fl, cand, self.norm, H)
            if c >= 0.5:
                return y - foot[a] + step * (c - 0.5) / (c - c_above) if y < self.top else y - foot[a]
            c_above, y = c, y - step
        return 0.0

    def frame(self):
        import pandas as pd

        cols = ["t"] + [p["name"] for p in self.specs]
        return pd.DataFrame(self.rows, columns=cols)

    def state_dict(self):
        return {"rows": self.rows, "next_t": self.next_t}

    def load_state_dict(self, st):
        self.rows = [dict(r) for r in st["rows"]]
        self.next_t = float(st["next_t"])
