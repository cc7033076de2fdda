"""The Python side of the compiled time loop (sph/passes/time_loop.py): a Simulation's scalars packed
into two arrays (FV float64, IV int64), the loop called for a chunk of steps, and the scalars unpacked
back into the Simulation, which stays the one holder of the state between chunks (outputs,
checkpoints and --resume read and write it as before).

Why: a step from Python cost ~10 Numba dispatches with 10-20 arrays each, the dt choice and the guard
checks in Python, and dicts of stats; the compiled loop pays that once per chunk.
"""
import math

import numpy as np
from numba import njit

from .cells import PERMUTED
from .passes.evaluate import WORK
from .timestep import LIMITS, dt_constants

FV = ("t", "dt", "dt0", "disp", "umax", "amax", "ekin", "mx", "my", "mz", "mass", "derr")
IV = ("steps", "sorts", "cap", "limit", "i_density", "i_nonfinite", "i_outside", "outside_axis", "dt0_set",
      "resort")
T, DT, DT0, DISP, UMAX, AMAX, EKIN, MX, MY, MZ, MASS, DERR = range(len(FV))
STEPS, SORTS, CAP, LIMIT, I_DENSITY, I_NONFINITE, I_OUTSIDE, OUT_AXIS, DT0_SET, RESORT = range(len(IV))
# the run's constants for the loop (besides sph.timestep.dt_constants)
Q_RHO0, Q_MAXDERR, Q_COLLAPSE, Q_SHIFT, Q_MARGIN, Q_H = range(6)
# why advance_steps returned
DONE, AT_TIME, AT_LIMIT, SAMPLE, GUARD = range(5)
INTEGRATOR_CODES = {"verlet": 0, "symplectic": 1, "kdk": 2}


@njit(cache=True)
def set_stats(fv, iv, r, keep_amax):
    """The guard-rail reductions r (sph.guards._reductions) into fv, iv; keep_amax: leave amax."""
    fv[UMAX] = r[0]
    if not keep_amax:
        fv[AMAX] = r[1]
    fv[EKIN] = r[2]
    m = r[3]
    fv[MX] = m[0]
    fv[MY] = m[1]
    fv[MZ] = m[2]
    fv[MASS] = r[4]
    fv[DERR] = r[5]
    iv[I_DENSITY] = r[6]
    iv[I_NONFINITE] = r[7]
    iv[I_OUTSIDE] = r[8]
    iv[OUT_AXIS] = r[9]


class Stepper:
    """The compiled loop of one Simulation: `advance(n_max, step_limit, t_out, t_tol, t_sample)`."""

    def __init__(self, sim):
        self.sim = sim
        sc, nu = sim.scene, sim.scene["numerics"]
        self.K = dt_constants(sc)
        self.Q = np.array([sim.rho0, nu["max_density_error"], nu["dt_collapse"],
                           sc["physics"]["shifting_coefficient"], sim.cells.margin, sim.cells.H])

    def _pack(self):
        sim, c = self.sim, self.sim.cells
        s = sim.stats
        fv = np.array([sim.t, sim.dt or 0.0, sim.dt0 or 0.0, c.disp, s["umax"], s["amax"], s["ekin"],
                       *np.asarray(s["momentum"], dtype=np.float64), s["mass"], s["density_error"]])
        limit = LIMITS.index(sim.dt_limit) if sim.dt_limit in LIMITS else -1  # the last step's (verlet_euler)
        iv = np.array([sim.steps, c.sorts, c.cap, limit, s["i_density"], s["i_nonfinite"], s["i_outside"],
                       s["outside_axis"], sim.dt0 is not None, c.resort_always], dtype=np.int64)
        return fv, iv

    def _unpack(self, fv, iv, stepped):
        sim, c = self.sim, self.sim.cells
        sim.t, sim.steps = float(fv[T]), int(iv[STEPS])
        c.disp, c.sorts, c.cap = float(fv[DISP]), int(iv[SORTS]), int(iv[CAP])
        if stepped:
            sim.dt, sim.dt_limit = float(fv[DT]), LIMITS[iv[LIMIT]]
            sim.dt0 = float(fv[DT0])
        sim.stats = {"umax": float(fv[UMAX]), "amax": float(fv[AMAX]), "ekin": float(fv[EKIN]),
                     "momentum": fv[MX:MZ + 1].copy(), "mass": float(fv[MASS]), "density_error": float(fv[DERR]),
                     "i_density": int(iv[I_DENSITY]), "i_nonfinite": int(iv[I_NONFINITE]),
                     "i_outside": int(iv[I_OUTSIDE]), "outside_axis": int(iv[OUT_AXIS])}

    def arrays(self):
        """The tuples advance_steps takes: state, spare, work, cells, grid, box."""
        sim, c = self.sim, self.sim.cells
        P, G = sim.P, c.grid
        S = tuple(getattr(P, k) if hasattr(P, k) else getattr(sim, k) for k in PERMUTED)
        spare, cid, order, start, fstart, fill, strips, pos_ref, fidx, nbs, nbl, nbf = c.arrays(S)
        W = tuple(getattr(P, k) if k == "p" else getattr(sim, k) for k in WORK)
        C = (c.start, c.fstart, c.strips, c.pos_ref, cid, order, fill, fidx, nbs, nbl, nbf)
        Gt = (G.lo, G.cell, G.ncell, G.length, G.periodic)
        box = (sim.lo, sim.length, sim.periodic, sim.lo_escape, sim.hi_escape)
        return S, spare, W, C, Gt, box

    def advance(self, n_max, step_limit, t_out=math.inf, t_tol=math.inf, t_sample=math.inf):
        """Up to n_max compiled steps (advance_steps of the step module); the status (DONE, AT_TIME,
        AT_LIMIT, SAMPLE); raises Unstable (sph.guards.check) when a step crossed a guard rail."""
        sim = self.sim
        if sim.cells.start is None:  # a restored checkpoint: its cells, from its reference positions
            sim.update_cells()
        fv, iv = self._pack()
        steps0 = sim.steps
        S, spare, W, C, G, box = self.arrays()
        status = sim.mod.advance_steps(S, spare, W, C, G, sim.prm, box, self.K, self.Q, fv, iv, n_max,
                                       step_limit, t_out, t_tol, t_sample)
        self._unpack(fv, iv, iv[STEPS] > steps0 or status == GUARD)
        sim.cells.grow_list()
        if status == GUARD:
            sim.check()  # raises Unstable with the particle and the reason
        return status
