"""A frozen copy of the solver's right-hand side and update kernels as of commit d088f16, before the
performance work: `RefSimulation` is `sph.integrate.Simulation` with sort(), evaluate() and step()
running this copy (step_template_ref.py, neighbours_ref.py, the update kernels below), so
tests/test_performance_invariants.py can check that the optimised code computes the same numbers.

Do not edit these files to follow the solver: they are the reference. When the lead changes the
physics on purpose, refresh them from the new solver (copy sph/step_template.py and sph/neighbours.py
of that commit, keep the import line of the template pointing at perf_reference_neighbours).
"""
import hashlib
import importlib.util
import math
import sys
from pathlib import Path

import numpy as np
from numba import njit, prange

from sph import scheme
from sph.integrate import VERLET_EULER_EVERY, Simulation
from sph.timestep import time_step

HERE = Path(__file__).parent


def _load(name, path):
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod


nbr = _load("perf_reference_neighbours", HERE / "neighbours_ref.py")
_steps = {}


def build_ref_step(scene):
    """The reference step module for a scene (same CONFIG substitution as sph.scheme)."""
    cfg = scheme.config(scene)
    text = (HERE / "step_template_ref.py").read_text()
    src = scheme._source(cfg).split("# ==== END CONFIG ====")[0].split("# ==== CONFIG (generated) ====")[1]
    a = text.index("# ==== CONFIG")
    b = text.index("# ==== END CONFIG ====")
    src = text[:a] + "# ==== CONFIG (generated) ====" + src + text[b:]
    key = hashlib.sha256((src + (HERE / "neighbours_ref.py").read_text()).encode()).hexdigest()[:16]
    if key in _steps:
        return _steps[key]
    name = f"sph_refstep_{key}"
    path = scheme.cache_dir() / f"{name}.py"
    if not path.exists() or path.read_text() != src:
        path.write_text(src)
    _steps[key] = _load(name, path)
    return _steps[key]


# ---- the update kernels of sph/integrate.py at d088f16 -------------------------------------------

@njit(cache=True, parallel=True)
def kick(vel, acc, rho, drho, fl, dt, continuity):
    dim, n = vel.shape
    for i in prange(n):
        if fl[i] > 0.0:
            for k in range(dim):
                vel[k, i] += dt * acc[k, i]
            if continuity:
                rho[i] += dt * drho[i]


@njit(cache=True, parallel=True)
def verlet_update(pos, vel, vel_prev, rho, rho_prev, acc, drho, fl, dt, euler, lo, length, periodic):
    dim, n = pos.shape
    for i in prange(n):
        if fl[i] == 0.0:
            continue
        for k in range(dim):
            v = vel[k, i]
            x = pos[k, i] + dt * v + 0.5 * dt * dt * acc[k, i]
            if periodic[k]:
                if x < lo[k]:
                    x += length[k]
                elif x >= lo[k] + length[k]:
                    x -= length[k]
            pos[k, i] = x
            vel[k, i] = (v if euler else vel_prev[k, i]) + (1.0 if euler else 2.0) * dt * acc[k, i]
            vel_prev[k, i] = v
        r = rho[i]
        rho[i] = (r if euler else rho_prev[i]) + (1.0 if euler else 2.0) * dt * drho[i]
        rho_prev[i] = r


@njit(inline="always", cache=True)
def _wrap(x, lo, length, periodic):
    if periodic:
        if x < lo:
            return x + length
        if x >= lo + length:
            return x - length
    return x


@njit(cache=True, parallel=True)
def symplectic_half(pos, vel, vel_prev, rho, rho_prev, acc, drho, fl, dt, lo, length, periodic):
    dim, n = pos.shape
    for i in prange(n):
        if fl[i] == 0.0:
            continue
        for k in range(dim):
            v = vel[k, i]
            vel_prev[k, i] = v
            vel[k, i] = v + 0.5 * dt * acc[k, i]
            pos[k, i] = _wrap(pos[k, i] + 0.5 * dt * v, lo[k], length[k], periodic[k])
        rho_prev[i] = rho[i]
        rho[i] += 0.5 * dt * drho[i]


@njit(cache=True, parallel=True)
def symplectic_full(pos, vel, vel_prev, rho, rho_prev, acc, drho, fl, dt, lo, length, periodic):
    dim, n = pos.shape
    for i in prange(n):
        if fl[i] == 0.0:
            continue
        for k in range(dim):
            v0 = vel_prev[k, i]
            v1 = v0 + dt * acc[k, i]
            pos[k, i] = _wrap(pos[k, i] + 0.5 * dt * v1, lo[k], length[k], periodic[k])
            vel[k, i] = v1
        eps = -dt * drho[i] / rho[i]
        rho[i] = rho_prev[i] * (2.0 - eps) / (2.0 + eps)


@njit(cache=True, parallel=True)
def drift(pos, vel, fl, dt, lo, length, periodic):
    dim, n = pos.shape
    for i in prange(n):
        if fl[i] > 0.0:
            for k in range(dim):
                x = pos[k, i] + dt * vel[k, i]
                if periodic[k]:
                    if x < lo[k]:
                        x += length[k]
                    elif x >= lo[k] + length[k]:
                        x -= length[k]
                pos[k, i] = x


class RefSimulation(Simulation):
    """Simulation whose sort/evaluate/step are the d088f16 code (guard rails and stats inherited)."""

    def __init__(self, scene, particles=None):
        super().__init__(scene, particles)
        self.mod = build_ref_step(scene)

    def sort(self):
        P, G = self.P, self.grid
        cid = nbr.cell_ids(P.pos, G.lo, G.cell, G.ncell)
        order, self.start = nbr.counting_sort(cid, G.n_cells)
        for name in ("pos", "vel"):
            a = getattr(P, name)
            out = np.empty_like(a)
            nbr.gather_rows(a, order, out)
            setattr(P, name, out)
        for name in ("acc", "vel_prev"):
            out = np.empty_like(getattr(self, name))
            nbr.gather_rows(getattr(self, name), order, out)
            setattr(self, name, out)
        for name in ("rho", "p", "mass", "tag", "fl", "ids"):
            a = getattr(P, name)
            out = np.empty_like(a)
            nbr.gather(a, order, out)
            setattr(P, name, out)
        for name in ("drho", "rho_prev"):
            out = np.empty_like(getattr(self, name))
            nbr.gather(getattr(self, name), order, out)
            setattr(self, name, out)

    def evaluate(self):
        P, G, m, prm = self.P, self.grid, self.mod, self.prm
        self.sort()
        args = (self.start, G.lo, G.cell, G.ncell, prm)
        if not self.continuity:
            m.density_summation(P.pos, P.mass, P.fl, P.rho, *args)
        m.equation_of_state(P.rho, P.fl, P.p, prm)
        m.wall_extrapolation(P.pos, P.vel, P.rho, P.p, P.fl, *args)
        if self.has_st or self.has_shift:
            m.colour_normals(P.pos, P.mass, P.rho, P.fl, *args, self.nhat, self.nmag, self.shift)
        m.interactions(P.pos, P.vel, P.rho, P.p, P.mass, P.fl, self.nhat, self.nmag, *args,
                       self.acc, self.drho)

    def step(self, t_stop=None):
        s = self.stats
        dt, self.dt_limit = time_step(self.scene, s["umax"], s["amax"])
        if self.dt0 is None:
            self.dt0 = dt
        if t_stop is not None and self.t + dt > t_stop:
            dt = max(t_stop - self.t, 1e-300)
            self.dt_limit = "output"
        self.dt = dt
        P = self.P
        if self.has_shift:
            c = self.scene["physics"]["shifting_coefficient"] * s["umax"] * dt / self.scene.h
            drift(P.pos, self.shift, P.fl, c, self.lo, self.length, self.periodic)
        integrator = self.scene["numerics"]["integrator"]
        if integrator == "symplectic":
            args = (P.pos, P.vel, self.vel_prev, P.rho, self.rho_prev)
            symplectic_half(*args, self.acc, self.drho, P.fl, dt, self.lo, self.length, self.periodic)
            self.evaluate()
            symplectic_full(P.pos, P.vel, self.vel_prev, P.rho, self.rho_prev, self.acc, self.drho, P.fl,
                            dt, self.lo, self.length, self.periodic)
            self.evaluate()
        elif integrator == "kdk":
            kick(P.vel, self.acc, P.rho, self.drho, P.fl, 0.5 * dt, False)
            drift(P.pos, P.vel, P.fl, dt, self.lo, self.length, self.periodic)
            self.evaluate()
            kick(P.vel, self.acc, P.rho, self.drho, P.fl, 0.5 * dt, False)
        else:
            euler = self.steps % VERLET_EULER_EVERY == 0
            verlet_update(P.pos, P.vel, self.vel_prev, P.rho, self.rho_prev, self.acc, self.drho, P.fl,
                          dt, euler, self.lo, self.length, self.periodic)
            self.evaluate()
        self.t += dt
        self.steps += 1
        self.update_stats()
        if self.dt_limit != "output":
            self.check()
