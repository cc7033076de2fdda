"""One obvious path from a scene to a result folder: `run_scene(scene, out_dir)`.

Writes into out_dir: `particles/particles_NNNN.vtp` + `particles.pvd` (every output interval),
`surface/surface_NNNN.vtp` + `surface.pvd` when `output.surface` is set, `diagnostics.csv` (t, dt and
its limit (at an output time "output": the step landed there), the step the state calls for and its limit
(dt_next, dt_next_limit), kinetic energy, momentum, mass, max |rho/rho0 - 1|, max speed, counts; rewritten at an
output every TABLES_EVERY_S while the run goes, and at its end) and `summary.json`
(case, dim, counts, steps, wall time, compile time, status "ok" | "unstable" | "interrupted", the reason, the
scene). A run stopped by Ctrl-C writes what it has, with status "interrupted", and raises KeyboardInterrupt again.
A fresh run into the folder of an earlier one first removes that run's files (`clear_previous_run`).
A run that goes unstable writes its last good state (`last_good.vtp`), says why in summary.json and
on stderr, and returns status "unstable"; it is never written out as a result.
With `[[output.probes]]` it writes `probes.csv` (sph.probes: t, then Pa per pressure sensor, m per height gauge).
With `output.checkpoint_every` / `output.checkpoint_seconds` it also keeps `checkpoint.npz` (sph.checkpoint),
from which `run_scene(..., resume=...)` (`sph run --resume DIR`) continues bit for bit.
"""
import bisect
import contextlib
import json
import math
import signal
import sys
import time
from pathlib import Path

import numba
import numpy as np
import pandas as pd

from . import checkpoint, io
from .timestep import output_times  # noqa: F401 (validation.cases and the tests import it from here)
from .probes import Probes
from .scheme import is_compiled
from .state import wall_offsets
from .device import new_simulation
from .guards import PAIRED_NOTE, check_energy, energy_inputs, mechanical_energy, paired_fraction
from .integrate import Unstable, run
from .threads import thread_trial, threads_for


class Progress:
    """Steps, simulated time and ETA on stderr, about every 2 s (a line each 10 s when not a terminal).
    The ETA is the rate since the first line's (sim.t, wall) carried to t_end: a first run's compile (in its
    first steps: up to a minute) would make it hours."""

    def __init__(self, name, stream=sys.stderr):
        self.name, self.stream = name, stream
        self.tty = stream.isatty()
        self.last = 0.0
        self.first = None  # (t, wall) at the first line

    def __call__(self, sim, t_end, wall):
        if not self.tty and wall - self.last < 10.0:
            return
        self.last = wall
        frac = sim.t / t_end if t_end > 0 else 1.0
        if self.first is None:
            self.first = (sim.t, wall)
        t1, w1 = self.first
        eta = f"{(wall - w1) * (t_end - sim.t) / (sim.t - t1):.0f} s" if sim.t > t1 and wall > w1 else "..."
        line = (f"{self.name}: step {sim.steps}  t = {sim.t:.4g}/{t_end:.4g} s ({100 * frac:.0f} %)  "
                f"dt = {sim.dt:.2e} ({sim.dt_limit})  wall {wall:.0f} s  ETA {eta}")
        self.stream.write(("\r" + line + "   ") if self.tty else line + "\n")
        self.stream.flush()

    def close(self):
        if self.tty:
            self.stream.write("\n")


MACH_HINT = 0.1  # |u|max / c0 above which the density error of weakly compressible SPH passes ~1 % (~Ma^2)


def mach_hint(scene, rows):
    """A line for an unstable run whose fluid, before it went unstable (`rows`: its diagnostics rows at the
    outputs), was faster than MACH_HINT c0: the density varies by ~(|u|/c0)^2, and physics.c0 (default 10 m/s)
    is to be >= 10 times the fastest speed expected (a new user's 0.6 m column at the defaults: 0.36 c0, stopped
    at 0.21 rho0 error). Else ""."""
    c0 = scene["physics"]["c0"]
    umax = max((r["umax"] for r in rows if math.isfinite(r["umax"])), default=0.0)
    if umax <= MACH_HINT * c0:
        return ""
    return (f"{scene.name}: note: the fluid reached |u| = {umax:.3g} m/s before it went unstable, {umax / c0:.2f} "
            f"of physics.c0 = {c0:g} m/s: weakly compressible SPH keeps the density within ~1 % for |u| <= 0.1 c0 "
            "(Monaghan 1994); set c0 to 10 times the fastest speed expected (a column of height H falling: "
            "sqrt(2 g H))")


def verlet_viscous_hint(scene, sim):
    """A line for an unstable run with the default integrator "verlet" and viscosity, when the viscous number
    nu dt/h^2 of its last step is >= 0.01: the leapfrog (Monaghan 1989) grows its parasitic mode under
    strong viscosity below the viscous limit (cfl_viscous = 0.125): a periodic Poiseuille channel went
    unstable at nu dt/h^2 = 0.08 and 0.03 and with cfl_viscous = 0.05, ran at 0.02, and ran with "symplectic"
    (a new user's scene, session 19). Else ""."""
    if scene["numerics"]["integrator"] != "verlet" or scene["physics"]["viscosity"] == "none" or not sim.dt:
        return ""
    fo = scene["fluid"]["nu"] * sim.dt / scene.h ** 2
    if fo < 0.01:
        return ""
    return (f"{scene.name}: note: the integrator is \"verlet\", whose leapfrog mode grows under strong "
            f"viscosity (nu dt/h^2 = {fo:.3g} at the last step); numerics.integrator = \"symplectic\" (or \"kdk\" "
            "with summation density) is stable there")


def _stopped_particle(sim, info):
    """The index of the particle a guard rail named (Unstable.info "ids"), or None."""
    k = np.flatnonzero(np.isin(sim.P.ids, info.get("ids", [])))
    return int(k[0]) if k.size else None


def summation_surface_hint(scene, sim, info):
    """A line for a run with summation density stopped by the density guard on a particle below rho0:
    rho = sum_j m_j W_ij misses the part of the support beyond a free surface, so a surface particle starts
    at ~0.8 rho0 (a tank at rest at 20 across: 0.79 rho0, stopped at step 0; a new user's scene, session 20).
    Else ""."""
    if scene["physics"]["density"] != "summation" or info.get("quantity") != "density_error":
        return ""
    k = _stopped_particle(sim, info)
    if k is None or sim.P.rho[k] >= scene["fluid"]["rho0"]:
        return ""
    ratio = sim.P.rho[k] / scene["fluid"]["rho0"]
    return (f"{scene.name}: note: the density is \"summation\", which is {ratio:.2f} rho0 at this particle: at a "
            "free surface the kernel support is cut and the sum misses its part beyond the surface; "
            "physics.density = \"continuity\" is the model for a free-surface flow")


def initial_state_hint(scene, info):
    """A line for a run (continuity density) stopped by the density guard at step 0: its start is past the rail
    before any step, through the EOS (a hydrostatic column of depth D at |g| D / c0^2 above rho0 with Tait; a
    block's `pressure` p at p / (rho0 c0^2)), and no state before it is kept (no last_good.vtp). A helper's probe:
    a 0.2 m column at c0 = 2, stopped at step 0 at 0.234, said only the error and the particle. Else "" (summation:
    summation_surface_hint)."""
    if info.get("quantity") != "density_error" or info.get("step") != 0 or scene["physics"]["density"] != "continuity":
        return ""
    c0 = scene["physics"]["c0"]
    g = math.hypot(*scene.vector("physics", "gravity"))
    per_m = f" (here {g / c0 ** 2:.3g} per metre of depth)" if g > 0 else ""
    return (f"{scene.name}: note: the initial state itself is past numerics.max_density_error = "
            f"{scene['numerics']['max_density_error']:g} (no step was taken, so there is no last_good.vtp): the "
            f"hydrostatic start compresses a column of depth D by about |g| D / c0^2{per_m}, a block's pressure p by "
            f"p / (rho0 c0^2), at c0 = {c0:g} m/s; raise physics.c0 (or numerics.max_density_error)")


def summation_start_note(scene):
    """A line for a summation-density scene whose start has a pressure (the hydrostatic field under gravity,
    a block's `pressure`): rho = sum_j m_j W_ij comes from the positions alone, so a lattice starts at the
    same density everywhere and the pressure is not kept (a closed tank at rest started at p = 0 and rang at
    up to 0.5 m/s; a new user's scene, session 20). Else ""."""
    if scene["physics"]["density"] != "summation":
        return ""
    g = scene.vector("physics", "gravity")
    hydro = scene["initial"]["field"] == "hydrostatic" and any(c != 0.0 for c in g)
    blocks = any(b.get("pressure", 0.0) != 0.0 for b in scene["geometry"]["fluid"])
    if not (hydro or blocks):
        return ""
    what = "the hydrostatic start" if hydro else "the blocks' pressure"
    return (f"{scene.name}: note: the density is \"summation\" (rho = sum m W, from the positions), so {what} is "
            "not kept: the particles start at the lattice's density and the flow settles from there (it rings "
            "acoustically); physics.density = \"continuity\" keeps the initial density")


def unused_settings_note(scene):
    """A line naming settings that the scene's models do not read (their value has no effect: a new user's
    `viscosity_correction` with Mueller's viscosity gave results equal to the bit; a helper's probe: a cavity's
    density_diffusion with summation density, the same), else ""."""
    ph = scene["physics"]
    unused = []
    if ph["viscosity_correction"] != "none" and ph["viscosity"] != "morris_1997":
        unused.append(f"physics.viscosity_correction (acts on viscosity = \"morris_1997\" only, not "
                      f"{ph['viscosity']!r})")
    if ph["density_diffusion"] != "none" and ph["density"] != "continuity":  # a term of d rho/dt (sph.models)
        unused.append(f"physics.density_diffusion (acts on density = \"continuity\" only, not {ph['density']!r})")
    if ph["surface_offset"] != 0.0 and ph["surface_tension"] != "csf_lsq_balanced":
        unused.append(f"physics.surface_offset (acts on surface_tension = \"csf_lsq_balanced\" only, not "
                      f"{ph['surface_tension']!r})")
    return f"{scene.name}: note: not used by this scene's models: " + "; ".join(unused) if unused else ""


def moving_wall_viscosity_note(scene):
    """A line for artificial viscosity beside a moving wall face or moving obstacle: its pairs, nonlinear in v_ij,
    see the wall's particles at rest (cases/README: wall_velocity), a drag on the fluid along the wall (a
    helper's probe: a disc rotating in a tank, its first ring of fluid at 0.88 Omega R with alpha = 0, 0.77 with
    0.5, and no note). Else ""."""
    from .moving_obstacles import is_moving

    faces = sorted(scene["geometry"]["wall_velocity"])
    faces += [f"obstacles[{i}]" for i, b in enumerate(scene["geometry"]["obstacles"]) if is_moving(b)]
    alpha = scene["physics"]["artificial_viscosity"]
    if not faces or alpha == 0:
        return ""
    return (f"{scene.name}: note: physics.artificial_viscosity = {alpha:g} beside the moving wall "
            f"{'face ' if scene['geometry']['wall_velocity'] else ''}{', '.join(faces)}: its pairs see that wall at "
            "rest, a drag on the fluid along it; keep it 0 beside a moving wall (cases/README: wall_velocity)")


def still_water_note(scene):
    """A line for water that starts at rest under gravity around obstacles at h_over_dx < 2: there the kernel
    sums' error drives a circulation (a new user's 2 m tank with a box on its floor at h = 1.3 dx: 0.15 m/s by
    t = 3 s, back within a second of 3 s of damping; 0.002 m/s at h = 2 dx; cases/README.md). Else ""."""
    g = scene.vector("physics", "gravity")
    h = scene["numerics"]["h_over_dx"]
    blocks = scene["geometry"]["fluid"]
    at_rest = blocks and all(not any(b.get("velocity", [])) for b in blocks) and scene["initial"]["field"] != "taylor_green"
    if not scene["geometry"]["obstacles"] or not any(c != 0.0 for c in g) or h >= 2.0 or not at_rest:
        return ""
    return (f"{scene.name}: note: water at rest around obstacles at numerics.h_over_dx = {h:g}: if it is to stay at rest, "
            "expect a spurious circulation (a 2 m tank with a box on its floor: 0.15 m/s at h = 1.3 dx, 0.002 m/s "
            "at 2.0); h_over_dx = 2.0 holds it (cases/README.md, the tank at rest)")


def wall_suction_hint(scene, sim, info):
    """A line for a run stopped by a fluid particle through a wall while its own pressure was below p_b: in
    tension (a thin sheet running up a wall) it is drawn into the wall's layers by its pairs with them
    (cases/dam_break_3d run on past its impact, t = 0.33 s; a new user's 3D dam break, session 19), which
    physics.wall_suction = "none" stops (sph.terms.walls.wall_pair_floor). Else ""."""
    if info.get("quantity") != "escape" or info.get("face") not in scene["geometry"]["walls"] \
            or scene["physics"]["wall_suction"] != "fluid_tension":
        return ""
    k = _stopped_particle(sim, info)
    if k is None or not sim.P.p[k] < scene["physics"]["p_background"]:
        return ""
    return (f"{scene.name}: note: the particle's pressure was {sim.P.p[k]:.4g} Pa: a particle in tension is drawn "
            "into a wall by its pairs with the wall's particles; physics.wall_suction = \"none\" counts its pressure "
            "as p_background there (cases/README: wall_suction)")


def paired_note(scene, paired):
    """The line for a run whose end state has `paired` (> PAIRED_NOTE) of its fluid particles within dx/2 of another.
    A B-spline's pairing (tensile) instability is the kernel's (the cubic spline at h = 1.5 dx: 73 % of a tank); the
    Wendland kernels are free of that (Dehnen & Aly 2012), so with one the flow itself packed them (a helper's probe:
    a 2D dam break at a/dx 10 with wendland_c2 at h = 3 dx, 48 % by t = 0.25 s, status ok; an inviscid tank at rest
    whose kinetic energy grew 1e5-fold, 36 %), and naming the kernel's instability would send the user the wrong
    way."""
    nu = scene["numerics"]
    where = f"{nu['kernel']} at h = {nu['h_over_dx']:g} dx"
    head = f"{scene.name}: note: {paired:.0%} of the fluid particles end with a neighbour closer than dx/2: "
    if nu["kernel"].startswith("wendland"):
        return (head + f"clumped by the flow ({where}, a kernel free of the pairing instability): a violent splash or "
                "impact, a large h, or a run gone unstable (see the kinetic energy in diagnostics.csv)")
    return head + f"the kernel's pairing (tensile) instability ({where}); the Wendland kernels are free of it"


@contextlib.contextmanager
def sigterm_as_ctrl_c():
    """Within the block SIGTERM (timeout, scancel, systemd, docker stop) raises KeyboardInterrupt("terminated
    (SIGTERM)"), so a command stops as Ctrl-C stops it (it died with no word: a new user's `timeout` run, session
    24; a sweep's --jobs workers left running, session 25); yields a list that holds the signal once it came (exit
    143, 128 + 15, by the shell's convention, against 130 for Ctrl-C); the previous handler is restored after."""
    term = []

    def handler(signum, frame):
        term.append(signum)
        raise KeyboardInterrupt("terminated (SIGTERM)")

    before = signal.signal(signal.SIGTERM, handler)
    try:
        yield term
    finally:
        signal.signal(signal.SIGTERM, before)


def merge_times(a, b, tol):
    """The sorted union of two lists of output times, times closer than tol counted once (a's kept): an
    analysis's 5 x 0.0225 s is not the output interval's 0.1125 s to the bit, and the run stopped at both, two
    diagnostics rows and particle files at one time (poiseuille_2d, couette_2d, taylor_couette_2d)."""
    out = sorted(a)
    for t in sorted(b):
        k = bisect.bisect_left(out, t)
        if not any(0 <= m < len(out) and abs(out[m] - t) <= tol for m in (k - 1, k)):
            out.insert(k, t)
    return out


# a run rewrites diagnostics.csv and probes.csv at an output at most this often (s of wall time), and at its end: a
# long run's tables can be read (plotted) while it runs, and one killed outright keeps them up to then
TABLES_EVERY_S = 10.0

# what a run writes into its folder (the analyses of validation/ add their tables, e.g. series.csv, fit.json)
RUN_FILES = ("particles.pvd", "surface.pvd", "diagnostics.csv", "probes.csv", "summary.json", "last_good.vtp",
             checkpoint.NAME)
RUN_SERIES = {"particles": "particles_*.vtp", "surface": "surface_*.vtp"}


# the files by which a folder is known to hold an earlier run (a finished, stopped or killed one: the series'
# .pvd is written at its first output, the checkpoint at its first checkpoint)
RUN_MARKS = ("summary.json", "diagnostics.csv", "particles.pvd", "surface.pvd", checkpoint.NAME)


def clear_previous_run(out):
    """Remove what an earlier run left in `out` (RUN_FILES, the particle and surface series, the analyses'
    tables named in its summary.json), so that a new run into the same folder is not mixed with the old one's
    files; other files are left alone. A folder with none of RUN_MARKS holds no earlier run: nothing in it is
    removed, whatever the names of its files (a user's own probes.csv stays). Returns the number removed."""
    if not any((out / m).is_file() for m in RUN_MARKS):
        return 0
    removed = 0
    names = list(RUN_FILES)
    try:
        names += list(json.loads((out / "summary.json").read_text()).get("files", []))
    except (OSError, ValueError, AttributeError):
        pass
    for name in names:
        f = out / name
        if f.is_file() and f.parent == out:
            f.unlink()
            removed += 1
    for sub, pattern in RUN_SERIES.items():
        for f in (out / sub).glob(pattern):
            f.unlink()
            removed += 1
    return removed


def remove_files_past(out, series):
    """Before a resume: remove the particle and surface files that the checkpoint's `series` ({"particles": [(t,
    name), ...], ...}) does not list, and last_good.vtp: written after the checkpoint, they are written again where
    the resumed run reaches them (a run continued to a later t_end with files_every kept its first run's last file,
    listed nowhere; one that ended unstable kept last_good.vtp after it ran on ok)."""
    for sub, pattern in RUN_SERIES.items():
        kept = {name for _, name in series.get(sub, [])}
        for f in (out / sub).glob(pattern):
            if f"{sub}/{f.name}" not in kept:
                f.unlink()
    (out / "last_good.vtp").unlink(missing_ok=True)


def run_scene(scene, out_dir, observers=(), progress=True, sim=None, on_step=None, resume=None, probes=None):
    """Run a checked scene into out_dir; observers are objects with times() and observe(sim).

    `on_step(sim)`: called after every step (before the checkpoint hook). `resume`: the (outputs,
    last_good) of `sph.checkpoint.load`, with `sim` the loaded Simulation: continue that run."""
    sim = sim or new_simulation(scene)  # numerics.device; raises before anything is written if particles are outside
    for face, off in wall_offsets(scene):  # a domain that is not a whole number of dx long (sph.state.wall_offsets)
        print(f"{scene.name}: note: the wall {face}'s first particle layer sits {off:.2f} dx behind its face, not "
              f"0.5 (the domain is not a whole number of dx = {scene.dx:.4g} m long on that axis)", file=sys.stderr)
    for note in ((summation_start_note(scene), unused_settings_note(scene), moving_wall_viscosity_note(scene),
                  still_water_note(scene)) if resume is None else ()):
        if note:
            print(note, file=sys.stderr)
    if progress and resume is None and scene["numerics"]["device"] == "cpu" and not is_compiled(sim.mod.__name__):
        print(f"{scene.name}: compiling the step for this scene's terms (its first run on this machine: up to a "
              "minute or two; the machine code is cached for the next run)", file=sys.stderr)
    threads_before = numba.get_num_threads()  # the caller's (a sweep's share of the cores); restored at the end
    threads = scene["numerics"]["threads"]
    run_threads = (min(threads, numba.config.NUMBA_NUM_THREADS) if threads > 0
                   else threads_for(sim.P.n, threads_before))
    if threads > numba.config.NUMBA_NUM_THREADS:
        print(f"{scene.name}: note: numerics.threads = {threads}, but this process has "
              f"{numba.config.NUMBA_NUM_THREADS} (the cores, or NUMBA_NUM_THREADS): the run takes "
              f"{run_threads}", file=sys.stderr)
    numba.set_num_threads(run_threads)
    # below the particle threshold, a run whose steps are long anyway tries all the caller's threads (sph.threads)
    trial = thread_trial(threads, run_threads, threads_before) if scene["numerics"]["device"] == "cpu" else None
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    if resume is None and (n := clear_previous_run(out)):
        print(f"{scene.name}: note: {out} held an earlier run: its {n} files removed (the other files stay)",
              file=sys.stderr)
    particle_times = output_times(scene)
    t_end = scene["numerics"]["t_end"]
    tol = 1e-9 * max(1.0, t_end)
    times = merge_times(particle_times, [t for o in observers for t in o.times()], tol)
    want_particles = scene["output"]["particles"]
    want_surface = scene["output"]["surface"]
    files_every = scene["output"]["files_every"]
    probes = probes if probes is not None else Probes(scene)  # an analysis may pass the one it reads
    series = {"particles": [], "surface": []}
    diag = []
    last_good = {}
    # the energy rail (sph.guards.check_energy) for a scene with no energy input: E_k + E_p at t = 0, then each output
    energy0 = {"e0": None} if not energy_inputs(scene) else None
    wall_before, resumed = 0.0, None
    if resume is not None:
        resumed = {"from_t": sim.t, "from_step": sim.steps,
                   "removed_temporaries": checkpoint.remove_stale_temporaries(out)}
        outputs, lg = resume
        series = {k: [tuple(e) for e in v] for k, v in outputs["series"].items()}
        remove_files_past(out, series)
        diag = list(outputs["diagnostics"])
        if lg is not None:
            last_good.update(P=lg, t=outputs["last_good_t"])
        if energy0 is not None:
            energy0["e0"] = outputs.get("energy0")
        for o, st in zip(observers, outputs["observers"]):
            checkpoint.restore_observer(o, st)
        wall_before = resumed["wall_time_before_s"] = outputs["wall_time_s"]
        if "probes" in outputs:
            probes.load_state_dict(outputs["probes"])
    t_start = time.perf_counter()

    def ckpt_state():
        return ({"series": series, "diagnostics": diag, "last_good_t": last_good.get("t"),
                 "energy0": energy0["e0"] if energy0 else None,
                 "observers": [checkpoint.observer_state(o) for o in observers], "probes": probes.state_dict(),
                 "wall_time_s": wall_before + time.perf_counter() - t_start}, last_good.get("P"))

    ckpt = checkpoint.Writer(out / checkpoint.NAME, scene["output"]["checkpoint_every"],
                             scene["output"]["checkpoint_seconds"], ckpt_state)
    pending = []  # a checkpoint due on a step that landed on an output time waits for that output

    def at_output_time(s):
        return any(abs(s.t - t) <= tol for t in times)

    def step_hook(s):
        probes.maybe_sample(s)
        if on_step is not None:
            on_step(s)
        if ckpt.enabled and ckpt.due(s):
            if at_output_time(s):
                pending.append(s.steps)
            else:
                ckpt.write(s)

    tables_at = [time.perf_counter()]

    def write_tables():
        io.write_csv(out / "diagnostics.csv", pd.DataFrame(diag))
        if probes:
            io.write_csv(out / "probes.csv", probes.frame())
        tables_at[0] = time.perf_counter()

    def on_output(s):
        if energy0 is not None:  # before last_good: a state that created energy is not a good one
            e = mechanical_energy(s)
            if energy0["e0"] is None:
                energy0["e0"] = e
            check_energy(s, e, energy0["e0"])
        probes.maybe_sample(s)
        last_good["P"] = s.P.copy()
        last_good["t"] = s.t
        for o in observers:
            if any(abs(s.t - t) <= tol for t in o.times()):
                o.observe(s)
        if not any(abs(s.t - t) <= tol for t in particle_times):
            return
        diag.append(s.diagnostics_row())
        if time.perf_counter() - tables_at[0] >= TABLES_EVERY_S:  # the tables so far, for a run still going
            write_tables()
        k = len(diag) - 1
        if k % files_every != 0 and abs(s.t - t_end) > tol:  # output.files_every (and the last)
            return
        if want_particles:
            name = f"particles/particles_{k:04d}.vtp"
            io.write_vtp(out / name, io.particles_polydata(s.P, scene.dx))
            series["particles"].append((s.t, name))
            io.write_pvd(out / "particles.pvd", series["particles"])
        if want_surface:
            from .surface import surface_from_particles

            f = s.P.fl > 0
            pts = s.P.pos[:, f].T
            mesh = surface_from_particles(pts, scene.dx, volumes=s.P.mass[f] / s.P.rho[f])
            name = f"surface/surface_{k:04d}.vtp"
            io.write_vtp(out / name, mesh)
            series["surface"].append((s.t, name))
            io.write_pvd(out / "surface.pvd", series["surface"])

    def next_stop(s):
        """Where the next chunk of compiled steps must end for step_hook: every step for a caller's
        on_step, the next checkpoint step, the first step that reaches the next probe sample."""
        limit = s.steps + 1 if on_step is not None else 2**62
        if ckpt.every > 0:
            limit = min(limit, (s.steps // ckpt.every + 1) * ckpt.every)
        t_sample = probes.next_due() if probes else math.inf
        return limit, t_sample

    def output_hook(s):
        on_output(s)
        if pending:
            pending.clear()
            ckpt.write(s)

    prog = Progress(scene.name) if progress else None
    status, reason, info = "ok", "", {}
    steps_before = sim.steps  # summary.json's threads_steps: this process's steps (a resumed run: since its checkpoint)
    t0 = time.perf_counter()
    try:
        if resume is None or sim.t < t_end - tol:  # a finished run has nothing to redo
            run(sim, output_times=times, on_output=output_hook, progress=prog, on_step=step_hook,
                next_stop=next_stop, trial=trial)
    except Unstable as e:
        status, reason, info = "unstable", str(e), e.info
        if "P" in last_good:
            io.write_vtp(out / "last_good.vtp", io.particles_polydata(last_good["P"], scene.dx))
        diag.append(sim.diagnostics_row())
        print(f"\n{scene.name}: UNSTABLE: {e}", file=sys.stderr)
        for hint in (verlet_viscous_hint(scene, sim), summation_surface_hint(scene, sim, e.info),
                     initial_state_hint(scene, e.info),
                     wall_suction_hint(scene, sim, e.info), mach_hint(scene, diag[:-1])):  # [-1]: the failed state
            if hint:
                print(hint, file=sys.stderr)
    except KeyboardInterrupt:  # Ctrl-C: the outputs so far, and a summary that says so; then stop the caller
        status, reason = "interrupted", f"interrupted at step {sim.steps}, t = {sim.t:.6g} s"
        # sim.stats None: stopped before the first evaluation (while compiling); a stop right after an output
        # has that output's row already (it was written twice: a new user's resumed run)
        if sim.stats is not None and not (diag and diag[-1]["step"] == sim.steps):
            diag.append(sim.diagnostics_row())
    finally:
        numba.set_num_threads(threads_before)
        if prog is not None:
            prog.close()
    wall = time.perf_counter() - t0 + wall_before
    paired = paired_fraction(sim) if sim.stats is not None else float("nan")
    if paired > PAIRED_NOTE:
        print(paired_note(scene, paired), file=sys.stderr)
    if probes and status == "ok":
        probes.sample_end(sim)
    write_tables()
    summary = {
        "case": scene.name, "dim": scene.dim, "n_fluid": sim.P.n_fluid, "n_wall": sim.P.n - sim.P.n_fluid,
        "dx": scene.dx, "h": scene.h, "resolution": scene["numerics"]["resolution"], "steps": sim.steps,
        "t": sim.t, "wall_time_s": wall, "compile_time_s": sim.compile_time, "status": status,
        "status_reason": reason, "unstable": {k: v for k, v in info.items()} if info else None,
        "last_good_t": last_good.get("t"), "metrics": {}, "overrides": scene.overrides,
        "scene": scene.to_dict(),
        "particle_steps_per_s": sim.P.n_fluid * sim.steps / max(wall - sim.compile_time, 1e-9),
        **(trial.record(sim.steps - steps_before) if trial is not None else  # sph.threads.ThreadTrial.record
           {"threads": run_threads, "threads_trial": None, "threads_trial_ms_per_step": {},
            "threads_steps": {run_threads: sim.steps - steps_before} if sim.steps > steps_before else {}}),
        "paired_fraction": None if math.isnan(paired) else paired,
        "checkpoints_written": ckpt.count,
        "resumed": resumed,
    }
    io.write_json(out / "summary.json", summary)
    if status == "interrupted":
        raise KeyboardInterrupt(reason)
    return summary, sim

