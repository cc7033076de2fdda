"""Adaptive time step (Morris et al. 1997; Monaghan 1992; Brackbill et al. 1992), REFERENCES.md 4.4:

dt = min(C_cfl h/(c0 + |u|max), C_visc h^2/(k nu), C_f sqrt(h/|a|max), C_st sqrt(rho0 h^3/(2 pi sigma)))

with h the smoothing length and k = 1 (k = 3 for espanol_revenga_2003: VISCOUS_RATE). Each limit enters only when its term is present; the smallest one is
returned with its name so diagnostics record what limits the run.

The limits that do not depend on the state are computed once (`dt_constants`); `adaptive_dt` is the
compiled choice, called by the compiled time loop (sph/passes/time_loop.py) and by `time_step`.
`land_on` is the one place where a step is shortened to land on an output time.
"""
import math

import numpy as np
from numba import njit

from .models import dt_limits

# Each viscous limit's fastest decay rate per nu k^2: nu lap v (1); nu (lap v + 2 grad div v) of the central
# pair viscosity (espanol_revenga_2003) on a longitudinal mode (3).
VISCOUS_RATE = {"viscous": 1.0, "viscous_central": 3.0}
# the names of the limits, by their code in adaptive_dt (ties go to the first, as min() over them did)
LIMITS = ("cfl", "viscous", "force", "surface_tension", "output")
OUTPUT = LIMITS.index("output")
# dt_constants layout
K_CFL_H, K_C0, K_VISC, K_FORCE, K_H, K_ST = range(6)


def dt_constants(scene):
    """[C_cfl h, c0, viscous limit, C_f, h, surface-tension limit] (inf for an absent limit)."""
    nu_, ph, fl = scene["numerics"], scene["physics"], scene["fluid"]
    h = scene.h
    models = dt_limits(scene)  # the limits of the scene's models (sph.models)
    rate = max((VISCOUS_RATE[m] for m in models if m in VISCOUS_RATE), default=0.0)
    visc = nu_["cfl_viscous"] * h * h / (fl["nu"] * rate) if rate > 0 and fl["nu"] > 0 else math.inf
    st = (nu_["cfl_surface_tension"] * math.sqrt(fl["rho0"] * h**3 / (2.0 * math.pi * fl["sigma"]))
          if "surface_tension" in models else math.inf)
    return np.array([nu_["cfl"] * h, ph["c0"], visc, nu_["cfl_force"], h, st])


@njit(cache=True)
def adaptive_dt(umax, amax, k):
    """(dt, code of the limiting criterion in LIMITS) for max |u|, max |a| and dt_constants k."""
    dt = k[K_CFL_H] / (k[K_C0] + umax)
    code = 0
    if k[K_VISC] < dt:
        dt = k[K_VISC]
        code = 1
    if amax > 0:
        f = k[K_FORCE] * math.sqrt(k[K_H] / amax)
        if f < dt:
            dt = f
            code = 2
    if k[K_ST] < dt:
        dt = k[K_ST]
        code = 3
    return dt, code


@njit(cache=True)
def land_on(t, dt, t_stop):
    """(dt, landed): the step shortened to end on t_stop when t + dt would pass it (the "output" limit).
    Known: the Verlet update takes dt_(n-1) = dt_n (sph.integrators), which a shortened step breaks."""
    if t + dt > t_stop:
        return max(t_stop - t, 1e-300), True
    return dt, False


def time_step(scene, umax, amax):
    """(dt, name of the limiting criterion)."""
    dt, code = adaptive_dt(umax, amax, dt_constants(scene))
    return dt, LIMITS[code]


def output_times(scene):
    """0, interval, 2 interval, ... up to t_end, and t_end; each k interval to 15 significant digits, so that 3 x 0.05
    is 0.15, not 0.15000000000000002 (what diagnostics.csv, probes.csv and the analyses' tables then said)."""
    t_end = scene["numerics"]["t_end"]
    dt = scene["output"]["interval"] or t_end / 50
    n = int(math.floor(t_end / dt + 1e-9))
    times = [float(f"{k * dt:.15g}") for k in range(n + 1)]
    return times + ([t_end] if times[-1] < t_end - 1e-12 else [])
