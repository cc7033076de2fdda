"""The state of a run and its loop: `Simulation` holds a scene's particles, cell list (sph.cells), compiled
step (sph.scheme) and integrator; `run()` advances it to t_end, landing on the output times, in chunks
of compiled steps (sph/passes/time_loop.py through sph.stepper) between which Python writes outputs,
samples probes, checkpoints and reports progress. The guard rails (sph.guards) stop a run that goes
unstable with `Unstable`. The Python stage functions of sph.integrators (`advance`) are the same steps
with a clock per stage, for sph.bench.
"""
import math
import time

import numpy as np

from . import guards
from .cells import PERMUTED, Cells
from .guards import Unstable
from .integrators import INTEGRATORS, drift, lap
from .models import passes
from .scheme import build_step, params
from .state import build_particles
from .stepper import Stepper
from .timestep import land_on, time_step

CHUNK_SECONDS = 0.1  # wall time of a chunk of compiled steps in run() (progress and checkpoints see its end)
MAX_CHUNK = 100_000

__all__ = ["Simulation", "Unstable", "run"]


def _of_cells(name):
    """An attribute of the cell list, read and written through the Simulation (sph.checkpoint, sph.bench)."""
    return property(lambda sim: getattr(sim.cells, name), lambda sim, v: setattr(sim.cells, name, v))


class Simulation:
    """One scene's particles, grid and compiled step; `run()` advances it to t_end."""

    # the cell list's attributes that sph.bench and sph.checkpoint read (and set) on the Simulation
    grid = _of_cells("grid")
    start = _of_cells("start")
    pos_ref = _of_cells("pos_ref")
    sorts = _of_cells("sorts")
    resort_always = _of_cells("resort_always")

    def __init__(self, scene, particles=None):
        self.scene = scene
        self.P = particles if particles is not None else build_particles(scene)
        self.dim = scene.dim
        g = scene["geometry"]
        self.lo = np.zeros(3)
        self.hi = np.zeros(3)
        self.lo[: self.dim], self.hi[: self.dim] = g["domain_min"], g["domain_max"]
        self.periodic = np.zeros(3, dtype=np.bool_)
        self.periodic[: self.dim] = g["periodic"]
        self.length = self.hi - self.lo
        self.lo_escape, self.hi_escape = guards.escape_limits(scene)
        self.prm = params(scene)
        self.cells = Cells(scene, H=scene.H)
        guards.check_inside(self.P, self.lo, self.hi, self.dim)
        t0 = time.perf_counter()
        self.mod = build_step(scene)
        self.build_time = time.perf_counter() - t0
        n = self.P.n
        self.acc = np.zeros((self.dim, n))
        self.drho = np.zeros(n)
        self.vel_prev = self.P.vel.copy()
        self.rho_prev = self.P.rho.copy()
        self.nhat = np.zeros((self.dim, n))
        self.nmag = np.zeros(n)
        self.shift = np.zeros((self.dim, n))
        # scratch of the passes: p / rho^2, 1 / rho, surface weight, renormalised density gradient
        self.prr, self.irho, self.wsurf = np.zeros(n), np.zeros(n), np.zeros(n)
        self.grho = np.zeros((self.dim, n))
        # the second-moment correction c_i of the Morris viscosity (pass viscosity_moment; unread without it)
        self.cvis = np.ones(n if "viscosity_moment" in passes(scene) else 0)
        # the transport velocity's background acceleration a_b (adami_2013; u~ itself lives in vel_prev,
        # which the kdk step does not otherwise use); empty without it
        self.has_tvf = scene["physics"]["transport_velocity"] != "none"
        self.accb = np.zeros((self.dim, n if self.has_tvf else 0))
        self.t = 0.0
        self.steps = 0
        self.dt = None
        self.dt0 = None
        self.dt_limit = ""
        self.dt_limit_prev = ""  # the last step's dt_limit ("output": it landed; sph.integrators.verlet_euler)
        self.passes = frozenset(passes(scene))  # what the scene's models need (sph.models.passes)
        self.has_st = "surface_forces" in self.passes
        self.has_shift = "shift" in self.passes
        self.integrator = INTEGRATORS[scene["numerics"]["integrator"]]
        self.rho0 = scene["fluid"]["rho0"]
        self.stats = None
        self.compile_time = 0.0  # the first evaluation's and the time loop's first call's (sph.integrate.run)
        self.loop_loaded = False
        self._stepper = None

    @property
    def stepper(self):
        """The compiled time loop of this run (sph.stepper.Stepper), made after the first sort."""
        if self._stepper is None:
            self._stepper = Stepper(self)
        return self._stepper

    # ---- the cell list ------------------------------------------------------------------------------
    def _state(self):
        P = self.P
        return [getattr(P, k) if hasattr(P, k) else getattr(self, k) for k in PERMUTED]

    def sort(self, keys=None):
        """Reorder the particle state by cell (sph.cells.Cells.sort; keys: a restored checkpoint's
        reference positions), in place: the arrays keep their identity (the compiled loop holds them)."""
        for k, a in zip(PERMUTED, self.cells.sort(self._state(), keys)):
            setattr(self.P if hasattr(self.P, k) else self, k, a)

    def update_cells(self, disp=None):
        """Sort when the cells are missing (a new run, or a restored checkpoint: by its reference
        positions) or too old (sph.cells.Cells.due; disp: the displacement if known)."""
        c = self.cells
        if c.due(self.P.pos, self.P.fl, disp):
            self.sort(c.pos_ref if c.start is None else None)

    def x_window(self):
        """Half-width of the pair passes' x windows (sph.cells.Cells.x_window)."""
        return self.cells.x_window()

    # ---- one evaluation of the right-hand side --------------------------------------------------------
    def evaluate(self, timings=None, disp=None):
        """Cells (update_cells), then density (summation), EOS, walls, normals, forces: fills acc, drho.

        `timings`: a dict to which the seconds of each stage are added (sph.bench's profile); disp: the
        displacement since the last sort if known (update_cells)."""
        t = time.perf_counter() if timings is not None else 0.0
        self.update_cells(disp)
        t = lap(timings, "sort", t)
        S, spare, W, C, G, box = self.stepper.arrays()
        wx = self.cells.x_window()
        if timings is None:
            self.mod.evaluate_all(S, W, C, G, self.prm, wx, self.cells.cap)
        else:
            self.mod.evaluate_timed(S, W, C, G, self.prm, wx, self.cells.cap, timings, t)
        self.cells.grow_list()

    # ---- time stepping ------------------------------------------------------------------------------
    def update_stats(self):
        P = self.P
        s = guards.fluid_stats(P.pos, P.vel, self.acc, P.rho, P.mass, P.fl, self.rho0, self.lo_escape,
                               self.hi_escape, self.periodic)
        self.stats = dict(zip(guards.STAT_NAMES, s))
        return self.stats

    def check(self):
        """Raise Unstable when the state crossed a guard rail (sph.guards.check)."""
        guards.check(self)

    def initialise(self):
        t0 = time.perf_counter()
        self.evaluate()
        self.compile_time = time.perf_counter() - t0 + self.build_time
        self.update_stats()
        self.check()

    def step(self, t_stop=None):
        """Advance one adaptive step (shortened to land on t_stop), compiled (sph/passes/time_loop.py)."""
        self.stepper.advance(1, 2**62, math.inf if t_stop is None else t_stop)

    def step_python(self, t_stop=None):
        """step() from Python: the dt, the shifting drift and the stage functions of sph.integrators."""
        s = self.stats
        self.dt_limit_prev = self.dt_limit
        dt, self.dt_limit = time_step(self.scene, s["umax"], s["amax"])
        if self.dt0 is None:
            self.dt0 = dt
        dt, landed = land_on(self.t, dt, math.inf if t_stop is None else t_stop)
        if landed:
            self.dt_limit = "output"
        self.dt = dt
        if self.has_shift:  # Sun et al. 2017: dr = C (|u|max dt/h) shift
            c = self.scene["physics"]["shifting_coefficient"] * s["umax"] * dt / self.scene.h
            drift(self.P.pos, self.shift, self.P.fl, c, self.lo, self.length, self.periodic)
        self.integrator(self, dt)

    def advance(self, dt, timings=None):
        """The integrator's stages for a step of dt (sph.integrators), without the choice of dt and the
        shifting; `timings`: as in evaluate() (sph.bench's stage profile)."""
        self.integrator(self, dt, timings)

    def diagnostics_row(self):
        return diagnostics_row(self, self.P.n, self.P.n_fluid)


def diagnostics_row(sim, n, n_fluid):
    """One row of diagnostics.csv of a Simulation or a CudaSimulation with n particles, n_fluid of them fluid:
    dt and dt_limit are the last step's (at an output time its limit is "output": it was shortened to land
    there); dt_next and dt_next_limit the step the state calls for (sph.timestep.time_step of its umax,
    amax), the limit that governs the run there."""
    s = sim.stats
    dt_next, limit_next = time_step(sim.scene, s["umax"], s["amax"])
    row = dict(t=sim.t, step=sim.steps, dt=sim.dt or 0.0, dt_limit=sim.dt_limit, dt_next=dt_next,
               dt_next_limit=limit_next, ekin=s["ekin"],
               mass=s["mass"], density_error=s["density_error"], umax=s["umax"], amax=s["amax"],
               n_fluid=n_fluid, n_wall=n - n_fluid)
    for k in range(sim.dim):
        row["momentum_" + "xyz"[k]] = s["momentum"][k]
    return row


def run(sim, t_end=None, output_times=(), on_output=None, progress=None, on_step=None, next_stop=None,
        trial=None):
    """Advance `sim` to t_end, landing exactly on each output time and calling on_output(sim) there.

    The steps run in compiled chunks of about CHUNK_SECONDS (sph.stepper). `progress(sim, t_end,
    wall_seconds)` is called about every second of wall time. `on_step(sim)`: after every step, or,
    with `next_stop`, after every chunk; `next_stop(sim)` -> (step count, time): the next chunk ends at
    that step count and after the first step that reaches that time (checkpoints, probes). `trial`: a
    sph.threads.ThreadTrial, told each chunk's steps and seconds.
    """
    t_end = sim.scene["numerics"]["t_end"] if t_end is None else t_end
    if sim.stats is None:
        sim.initialise()
    if on_output is not None and sim.t == 0.0:
        on_output(sim)
    times = [t for t in sorted(output_times) if t > sim.t + 1e-12 and t <= t_end + 1e-12]
    if not times or times[-1] < t_end - 1e-12:
        times.append(t_end)
    max_steps = sim.scene["numerics"]["max_steps"]
    per_step = on_step is not None and next_stop is None
    chunk = 1
    t_wall = time.perf_counter()
    last = t_wall
    for t_out in times:
        t_tol = t_out - 1e-12 * max(1.0, t_out)
        while sim.t < t_tol:
            if sim.steps >= max_steps:
                raise Unstable(f"max_steps = {max_steps} reached at t = {sim.t:.6g} s", quantity="max_steps",
                               step=sim.steps, t=sim.t, ids=[])
            limit, t_sample = next_stop(sim) if next_stop is not None else (max_steps, math.inf)
            s0, w0 = sim.steps, time.perf_counter()
            sim.stepper.advance(1 if per_step else chunk, min(limit, max_steps), t_out, t_tol, t_sample)
            loading = not sim.loop_loaded
            if loading:  # the first call compiles (or loads) the time loop: one step, the rest compile
                sim.compile_time += time.perf_counter() - w0
                sim.loop_loaded = True
            if trial is not None:  # not the compile's time (39 ms for its one step, from the cache, began every trial)
                trial.after_chunk(sim.steps - s0, None if loading else time.perf_counter() - w0)
            if on_step is not None:
                on_step(sim)
            now = time.perf_counter()
            if sim.steps > s0:  # the next chunk: about CHUNK_SECONDS at this chunk's rate
                chunk = max(1, min(MAX_CHUNK, 2 * chunk, int(CHUNK_SECONDS * (sim.steps - s0) / max(now - w0, 1e-9))))
            if progress is not None and now - last > 1.0:
                progress(sim, t_end, now - t_wall)
                last = now
        if on_output is not None:
            on_output(sim)
    return sim
