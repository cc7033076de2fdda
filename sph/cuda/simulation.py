"""`CudaSimulation`: one scene's state on a CUDA device, with the interface of sph.integrate.Simulation
that sph.integrate.run, sph.run, sph.guards and sph.checkpoint use (initialise, step, stats, check,
diagnostics_row, P, the integrator arrays).

The particle state lives on the device as structure-of-arrays, sorted by cell at every evaluation
(sph.cuda.stages); the passes are the scene's device step (sph.cuda.scheme). Per step only the
guard-rail reductions come back (a few numbers: dt and the checks need them); the particles are copied
to the host when something reads `P` (outputs, probes, checkpoints, a guard rail's message) and the
integrator arrays when something reads them (checkpoints). Setting those arrays uploads them
(sph.checkpoint.load).
"""
import math
import time

import numpy as np
from numba import config, cuda

from .. import guards
from ..cells import LIST_OFF
from ..guards import Unstable
from ..integrators import verlet_euler
from ..models import index, params, passes
from ..neighbours import make_grid
from ..state import build_particles, extended_box
from ..stepper import AT_LIMIT, AT_TIME, DONE, SAMPLE
from ..terms.density_diffusion import series_coefficients
from ..timestep import time_step
from . import stages as st
from .scheme import build_device_step

TPB = 128  # threads per block
# the particle state the sort permutes (sph.cells.PERMUTED), and the host mirror's fields
PERMUTED = ("pos", "vel", "vel_prev", "rho", "rho_prev", "mass", "tag", "fl", "ids")
P_FIELDS = ("pos", "vel", "rho", "p", "mass", "tag", "fl", "ids")


def neighbour_cap(scene):
    """The gathers' neighbour buffer: twice the neighbours of a particle on the lattice (the support's
    volume over dx^d), plus 32; a step stops if a particle has more (sph.cuda.step_template._hits)."""
    r = scene.H / scene.dx
    lattice = math.pi * r * r if scene.dim == 2 else 4.0 / 3.0 * math.pi * r ** 3
    return int(2 * lattice) + 32


class StepLoop:
    """sph.stepper.Stepper's `advance` for sph.integrate.run, one device step at a time from Python: the
    device step is its kernel launches, and only the guard-rail numbers come back per step."""

    def __init__(self, sim):
        self.sim = sim

    def advance(self, n_max, step_limit, t_out=math.inf, t_tol=math.inf, t_sample=math.inf):
        """Up to n_max steps toward t_out, as sph.stepper.Stepper.advance (a crossed guard rail raises in
        CudaSimulation.check)."""
        sim = self.sim
        for _ in range(n_max):
            if sim.t >= t_tol:
                return AT_TIME
            if sim.steps >= step_limit:
                return AT_LIMIT
            sim.step(t_out)
            if sim.t >= t_sample:
                return SAMPLE
        return DONE


def _mirrored(name):
    """A device array read as a host copy, set from a host array (sph.checkpoint)."""
    def get(sim):
        return sim.dev[name].copy_to_host()

    def put(sim, value):
        sim.dev[name] = cuda.to_device(np.ascontiguousarray(value, dtype=sim.dev[name].dtype))
    return property(get, put)


class CudaSimulation:
    """One scene's particles and compiled device step; `sph.integrate.run(sim)` advances it to t_end."""

    acc = _mirrored("acc")
    drho = _mirrored("drho")
    vel_prev = _mirrored("vel_prev")
    rho_prev = _mirrored("rho_prev")
    shift = _mirrored("shift")
    nhat = _mirrored("nhat")
    nmag = _mirrored("nmag")

    def __init__(self, scene, particles=None):
        self.scene = scene
        P = particles if particles is not None else build_particles(scene)
        self.dim = d = scene.dim
        g = scene["geometry"]
        self.lo, self.hi = np.zeros(3), np.zeros(3)
        self.lo[:d], self.hi[:d] = g["domain_min"], g["domain_max"]
        self.periodic = np.zeros(3, dtype=np.bool_)
        self.periodic[:d] = g["periodic"]
        self.length = self.hi - self.lo
        self.lo_escape, self.hi_escape = guards.escape_limits(scene)
        guards.check_inside(P, self.lo, self.hi, d)
        self.prm = params(scene)
        self.passes = frozenset(passes(scene))
        self.simulator = bool(config.ENABLE_CUDASIM)
        self.cap = neighbour_cap(scene)
        t0 = time.perf_counter()
        self.mod = build_device_step(scene, self.cap, cache=not self.simulator)
        self.build_time = time.perf_counter() - t0
        elo, ehi = extended_box(scene)
        G = self.grid = make_grid(elo, ehi, scene.H, g["periodic"], d)  # cells of H: sorted every evaluation
        # grid and box as tuples (kernel arguments by value)
        self._cells = (tuple(float(x) for x in G.lo), tuple(float(x) for x in G.cell),
                       tuple(int(x) for x in G.ncell))
        self._box = (tuple(float(x) for x in self.lo), tuple(float(x) for x in self.length),
                     tuple(bool(x) for x in self.periodic))
        self._escape = (tuple(float(x) for x in self.lo_escape), tuple(float(x) for x in self.hi_escape))
        n = P.n
        # launches: a grid-stride loop in every kernel; the simulator runs a Python thread per CUDA thread
        self._launch = (1, 32) if self.simulator else (max(1, min(-(-n // TPB), 65535)), TPB)
        self._nred = 32 if self.simulator else st.NRED
        self._P = P.copy()
        self._n_fluid = P.n_fluid
        self.accb = np.zeros((d, 0))  # the transport velocity's background acceleration: not on the device
        up = cuda.to_device
        D = self.dev = {k: up(np.ascontiguousarray(getattr(P, k))) for k in P_FIELDS}
        D["vel_prev"], D["rho_prev"] = up(P.vel.copy()), up(P.rho.copy())
        for k, shape in (("acc", (d, n)), ("drho", n), ("nhat", (d, n)), ("nmag", n), ("shift", (d, n)),
                         ("prr", n), ("irho", n), ("wsurf", n), ("grho", (d, n))):
            D[k] = up(np.zeros(shape))
        D["cvis"] = up(np.ones(n if "viscosity_moment" in self.passes else 1))
        D["nnb"] = up(np.zeros(n, dtype=np.int64))
        D["prm"] = up(self.prm)
        D["bs"] = up(series_coefficients(1.0 / self.prm[index("gamma")]))
        self._spare = {k: cuda.device_array_like(D[k]) for k in PERMUTED}
        nc = G.n_cells
        self._sortbuf = {"cid": cuda.device_array(n, np.int64), "order": cuda.device_array(n, np.int64),
                         "count": cuda.device_array(nc, np.int64), "scan": cuda.device_array(nc, np.int64),
                         "fcount": cuda.device_array(nc, np.int64), "fstart": cuda.device_array(nc + 1, np.int64),
                         "nofill": cuda.device_array(0, np.int64),
                         "start": cuda.device_array(nc + 1, np.int64), "fill": cuda.device_array(nc, np.int64),
                         "all": up(np.arange(n, dtype=np.int64)),  # the wall pass's list: every particle
                         # the CPU gathers' neighbour list, off (sph.cuda.step_template._near)
                         "nbs": up(np.zeros(1, np.int64)), "nbl": up(np.zeros(1, np.int32)),
                         "nbf": up(np.array([LIST_OFF, 0.0, 0.0, 0.0]))}
        self._red = (cuda.device_array((self._nred, st.NR)), cuda.device_array((self._nred, st.NI), np.int64),
                     cuda.device_array(st.NR), cuda.device_array(st.NI, np.int64))
        self._stale = False
        self.t, self.steps = 0.0, 0
        self.dt = self.dt0 = None
        self.dt_limit = ""
        self.dt_limit_prev = ""
        self.has_shift = "shift" in self.passes
        self.integrator = {"verlet": self._verlet, "symplectic": self._symplectic,
                           "kdk": self._kdk}[scene["numerics"]["integrator"]]
        self.rho0 = scene["fluid"]["rho0"]
        self.stats = None
        self.compile_time = 0.0
        self.loop_loaded = False  # sph.integrate.run: the first call of the step loop counts as compile time
        self.sorts = 0
        self.stepper = StepLoop(self)

    # ---- host views ---------------------------------------------------------------------------------
    @property
    def P(self):
        """The particles on the host (copied from the device when they changed since the last read)."""
        if self._stale:
            for k in P_FIELDS:
                self.dev[k].copy_to_host(getattr(self._P, k))
            self._stale = False
        return self._P

    @property
    def pos_ref(self):
        """Positions of the last sort: the current ones (the device sorts at every evaluation)."""
        return self.P.pos.copy()

    @pos_ref.setter
    def pos_ref(self, value):
        pass  # the next evaluation sorts anyway

    # ---- the sort and one evaluation ------------------------------------------------------------------
    def _k(self, kernel):
        return kernel[self._launch]

    def _scan(self, a):
        """The inclusive scan of a (overwritten), in a or in the scan buffer: which it returns."""
        b, off = self._sortbuf["scan"], 1
        while off < a.shape[0]:
            self._k(st.scan_step)(a, b, off)
            a, b, off = b, a, 2 * off
        return a

    def sort(self):
        """Stable counting sort by cell on the device (sph.cuda.stages); permutes the particle state."""
        D, S, k = self.dev, self._sortbuf, self._k
        lo, cell, ncell = self._cells
        k(st.fill_int)(S["count"], 0)
        k(st.fill_int)(S["fcount"], 0)
        k(st.cell_ids)(D["pos"], D["fl"], lo, cell, ncell, S["cid"], S["count"], S["fcount"])
        k(st.starts)(self._scan(S["count"]), S["start"], S["fill"])
        k(st.starts)(self._scan(S["fcount"]), S["fstart"], S["nofill"])
        k(st.scatter)(S["cid"], S["fill"], S["order"])
        k(st.sort_cells)(S["order"], S["start"])
        k(st.permute)(S["order"], *[D[n] for n in PERMUTED], *[self._spare[n] for n in PERMUTED])
        for n in PERMUTED:
            D[n], self._spare[n] = self._spare[n], D[n]
        self.sorts += 1

    def evaluate(self):
        """Sort, then density (summation) or EOS, walls, normals, forces: fills acc, drho (on the device)."""
        self.sort()
        m, D, k, run = self.mod, self.dev, self._k, self.passes
        # the gather passes take xref, wx and the neighbour list after the cells: unused here
        # (sph.cuda.step_template._near, _hits)
        cells = (self._sortbuf["start"], *self._cells)
        prm = D["prm"]
        pos, vel, rho, p, prr, irho, mass, fl = (D[n] for n in ("pos", "vel", "rho", "p", "prr", "irho", "mass",
                                                                  "fl"))
        nolist = (pos, 0.0, self._sortbuf["nbs"], self._sortbuf["nbl"], self._sortbuf["nbf"])
        if "density_summation" in run:
            k(m.density_summation)(pos, mass, fl, rho, p, prr, irho, *cells, *nolist, self.cap, prm)
        else:  # the EOS and the initial rates in one kernel, as the CPU step (sph/passes/evaluate.py)
            k(m.eos_and_rates)(rho, fl, p, prr, irho, prm, D["acc"], D["drho"])
        k(m.wall_extrapolation)(pos, vel, rho, p, prr, irho, fl, cells[0], self._sortbuf["fstart"], *self._cells,
                                pos, math.inf, cells[0], self._sortbuf["all"], prm)
        if "colour_pairs" in run:
            k(m.colour_pairs)(pos, mass, irho, fl, *cells, prm, D["nhat"], D["shift"])
            k(m.colour_finish)(fl, prm, D["nhat"], D["nmag"], D["wsurf"], D["shift"])
        if "density_gradient" in run:
            k(m.density_gradient)(pos, mass, rho, irho, fl, *cells, *nolist, self.cap, prm, D["grho"])
        if "viscosity_moment" in run:
            k(m.viscosity_moment)(pos, mass, rho, irho, fl, *cells, *nolist, self.cap, prm, D["cvis"])
        if "density_summation" in run:
            k(m.init_rates)(fl, prm, D["acc"], D["drho"])
        k(m.pair_rates)(pos, vel, rho, prr, irho, mass, fl, *cells, prm, D["bs"], D["grho"], D["cvis"], D["acc"],
                        D["drho"], D["nnb"])
        if "surface_forces" in run:
            k(m.surface_forces)(pos, rho, irho, mass, fl, D["nhat"], D["nmag"], D["wsurf"], *cells, *nolist, self.cap,
                                prm, D["acc"])
        self._stale = True

    # ---- reductions and guard rails -------------------------------------------------------------------
    def _reduce(self):
        """The guard-rail reductions on the device (sph.cuda.stages), as sph.guards.STAT_NAMES."""
        D = self.dev
        R, I, r, idx = self._red
        st.reduce_partial[-(-self._nred // TPB), min(TPB, self._nred)](
            D["pos"], D["vel"], D["acc"], D["rho"], D["mass"], D["fl"], D["nnb"], self.rho0, *self._escape,
            self._box[2], R, I)
        st.reduce_final[1, 1](R, I, r, idx)
        r, idx = r.copy_to_host(), idx.copy_to_host()
        nonfinite = idx[st.I_NONFINITE] if r[st.R_NAN] != 0.0 or not math.isfinite(r[st.R_NAN]) else -1
        amax = r[st.R_AMAX] if math.isfinite(r[st.R_ANAN] + r[st.R_AMAX]) else np.inf
        self.nnb_max = int(idx[st.I_NNB])
        return {"umax": float(r[st.R_UMAX]), "amax": float(amax), "ekin": float(r[st.R_EKIN]),
                "momentum": r[st.R_MX:st.R_MZ + 1].copy(), "mass": float(r[st.R_MASS]),
                "density_error": float(r[st.R_DERR]), "i_density": int(idx[st.I_DERR]),
                "i_nonfinite": int(nonfinite), "i_outside": int(idx[st.I_OUTSIDE]),
                "outside_axis": int(idx[st.I_AXIS])}

    def update_stats(self):
        self.stats = self._reduce()
        return self.stats

    def check(self):
        """Raise Unstable when the state crossed a guard rail (sph.guards.check), or when a particle had
        more neighbours than the gathers' buffer (CAP)."""
        guards.check(self)
        if self.nnb_max + 1 >= self.cap:
            raise Unstable(f"a particle has {self.nnb_max} neighbours at step {self.steps}, t = {self.t:.6g} s: "
                           f"more than the device passes' buffer of {self.cap} holds (sph.cuda.simulation."
                           "neighbour_cap)", quantity="neighbours", step=self.steps, t=self.t, ids=[])

    def initialise(self):
        t0 = time.perf_counter()
        self.evaluate()
        cuda.synchronize()
        self.compile_time = time.perf_counter() - t0 + self.build_time
        self.update_stats()
        self.check()

    # ---- time stepping (sph.integrate.Simulation.step, sph.integrators) ------------------------------
    def step(self, t_stop=None):
        """Advance one adaptive step (shortened to land on t_stop)."""
        s = self.stats
        self.dt_limit_prev = self.dt_limit
        dt, self.dt_limit = time_step(self.scene, s["umax"], s["amax"])
        if self.dt0 is None:
            self.dt0 = dt
        if t_stop is not None and self.t + dt > t_stop:
            dt = max(t_stop - self.t, 1e-300)
            self.dt_limit = "output"
        self.dt = dt
        if self.has_shift:  # Sun et al. 2017: dr = C (|u|max dt/h) shift
            c = self.scene["physics"]["shifting_coefficient"] * s["umax"] * dt / self.scene.h
            self._k(st.drift)(self.dev["pos"], self.dev["shift"], self.dev["fl"], c, *self._box)
        self.integrator(dt)

    def advance(self, dt, timings=None):
        """The integrator's stages for a step of dt (sph.bench)."""
        self.integrator(dt)

    def _end_step(self, dt):
        self.t += dt
        self.steps += 1
        self.update_stats()
        self.check()

    def _verlet(self, dt):
        D = self.dev
        euler = verlet_euler(self)
        self._k(st.verlet_update)(D["pos"], D["vel"], D["vel_prev"], D["rho"], D["rho_prev"], D["acc"], D["drho"],
                                  D["fl"], dt, euler, *self._box)
        self._stale = True
        self.t += dt
        self.steps += 1
        amax = self.stats["amax"]  # of the last state, as in sph.integrators.verlet
        self.stats = self._reduce()
        self.stats["amax"] = amax
        self.check()
        self.evaluate()
        self.stats["amax"] = self._reduce()["amax"]
        self.check()

    def _symplectic(self, dt):
        D = self.dev
        for full in (False, True):
            self._k(st.symplectic_stage)(D["pos"], D["vel"], D["vel_prev"], D["rho"], D["rho_prev"], D["acc"],
                                         D["drho"], D["fl"], dt, *self._box, full)
            self.evaluate()
        self._end_step(dt)

    def _kdk(self, dt):
        D = self.dev
        still = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (False, False, False))
        self._k(st.drift)(D["vel"], D["acc"], D["fl"], 0.5 * dt, *still)
        self._k(st.drift)(D["pos"], D["vel"], D["fl"], dt, *self._box)
        self.evaluate()
        self._k(st.drift)(D["vel"], D["acc"], D["fl"], 0.5 * dt, *still)
        self._end_step(dt)

    def diagnostics_row(self):
        """The CPU path's row (sph.integrate.diagnostics_row: its dt_next and dt_next_limit too)."""
        from ..integrate import diagnostics_row

        return diagnostics_row(self, self._P.n, self._n_fluid)
