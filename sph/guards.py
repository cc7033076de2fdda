"""Guard rails: a run stops with `Unstable` (step, time, quantity, particle ids) on a non-finite value, a
fluid particle through a wall (its centre more than WALL_TOLERANCE dx past the wall face) or out of the
domain, dt below `dt_collapse` times the first dt, or max |rho/rho0 - 1| above `max_density_error`.

The checks read reductions over the fluid particles (`_reductions`): max |u|, max |a|, kinetic energy,
momentum, mass, the worst density error, and the first particle that is non-finite or outside. Its
VERLET mode also advances the state by the Verlet step first (sph.integrators.verlet), in the same pass.
"""
import math

import numpy as np
from numba import njit, prange

from . import neighbours as nb
from .state import FLUID, extended_box, wall_offsets

# dx: how far past a wall face a fluid particle centre may be before it "went through": the first layer of
# wall particles (dx/2 past the face). In front of it the Adami wall still holds the particle: a lone
# free-surface particle sliding down a wall (p ~ 0, its own slight tension against the wall's ~0 pressure)
# was measured to reach 0.354 dx past the face and return into the fluid (dam_break_2d, a/dx 20, cubic
# spline, delta_eta 0.1, particle 285, t = 0.175-0.24 s), where a rail at dx/4 had stopped a healthy run
# at t = 0.181 s; the same creep stopped dam_break_2d at a/dx 160 (delta_eta 0.1) at t = 0.19 s.
WALL_TOLERANCE = 0.5
NCHUNK = 64  # blocks of the parallel reductions (a fixed number: the sums do not depend on the threads)
STATS, VERLET = 0, 1  # modes of _reduce_block
# what _reductions returns, less the displacement
STAT_NAMES = ("umax", "amax", "ekin", "momentum", "mass", "density_error", "i_density", "i_nonfinite",
              "i_outside", "outside_axis")


class Unstable(RuntimeError):
    """The run went unstable; `.info` has step, t, quantity, value and particle ids."""

    def __init__(self, message, **info):
        super().__init__(message)
        self.info = info


# The energy rail (sph.run): a scene with no energy input stops as unstable at an output whose mechanical energy
# E_k + E_p exceeds (1 + ENERGY_CREATED) (E_k + E_p)(0). Mechanical energy can only be dissipated there; the hard
# cases' criteria call 1 % created an instability (measured 1.0012-1.0046 on tanks at rest over 5-20 s, the
# release of the hydrostatic compression); 5 % is past any of that. A helper's probe, session 25: the five-minute
# tank with neither artificial viscosity nor density diffusion at resolution 40 grew E_k 1e5-fold and E_k + E_p
# by 21 % by t = 4.5 s (p from -52 to +62 kPa against rho0 g H = 4.9 kPa) and ended "ok".
ENERGY_CREATED = 0.05


def energy_inputs(scene):
    """What works on a scene's fluid that E_k + E_p leaves out (a body force, a moving wall face or obstacle,
    surface energy, a fluid block's initial pressure, gravity along a periodic axis, a particle file's density
    where no gravity gives E_p), by name: the energy rail watches only a scene without any (an empty list)."""
    from .moving_obstacles import is_moving

    ph, geo = scene["physics"], scene["geometry"]
    g = scene.vector("physics", "gravity")
    return [name for name, on in (
        ("physics.body_force", ph["body_force"] != "none"),
        ("geometry.wall_velocity", bool(geo["wall_velocity"])),
        ("a moving obstacle", any(is_moving(b) for b in geo["obstacles"])),
        ("physics.surface_tension", ph["surface_tension"] != "none"),
        ("a fluid block's pressure", any(b.get("pressure", 0.0) for b in geo["fluid"])),
        ("gravity along a periodic axis", any(p and gk != 0.0 for p, gk in zip(geo["periodic"], g))),
        ("an initial.file without gravity", bool(scene["initial"]["file"]) and not any(g)),
    ) if on]


def kinetic_energy(sim):
    """E_k of the fluid (J; per metre in 2D): sum m |v|^2 / 2."""
    P = sim.P
    f = P.fl > 0
    return 0.5 * float((P.mass[f] * (P.vel[:, f] ** 2).sum(axis=0)).sum())


def potential_energy(sim):
    """E_p of the fluid (J; per metre in 2D): sum m |g| h = -sum m g . (x - x_low), h the height above the
    domain's corner x_low that gravity points to (its lowest: E_p >= 0 whichever way g points)."""
    P = sim.P
    f = P.fl > 0
    g = np.asarray(sim.scene.vector("physics", "gravity"), dtype=float)
    low = sim.lo[: sim.dim] + (g > 0) * sim.length[: sim.dim]  # the corner gravity points to
    return -float((P.mass[f] * (g @ (P.pos[:, f] - low[:, None]))).sum())


def mechanical_energy(sim):
    """E_k + E_p of the fluid (J; per metre in 2D; validation.stability.monitor's energy_ratio is of the same)."""
    return kinetic_energy(sim) + potential_energy(sim)


def check_energy(sim, e, e0):
    """Raise Unstable when sim's mechanical energy e (mechanical_energy) exceeds (1 + ENERGY_CREATED) e0, the run's
    at t = 0 (> 0; a scene at rest without gravity has none to compare with)."""
    if e0 > 0 and e > (1.0 + ENERGY_CREATED) * e0:
        raise Unstable(f"mechanical energy created at step {sim.steps}, t = {sim.t:.6g} s: E_k + E_p = {e:.6g} J, "
                       f"{e / e0:.3f} x its {e0:.6g} J at t = 0 (more than {1 + ENERGY_CREATED:g} x, in a scene with "
                       "no energy input: nothing can add energy, only dissipate it)", quantity="energy",
                       value=e / e0, ids=[], step=sim.steps, t=sim.t)


def escape_limits(scene):
    """The box (3 components) a fluid particle centre must stay in: the domain, grown on a wall face by
    WALL_TOLERANCE dx (a centre between the face and the first layer of wall particles is still held by
    the wall; one at that layer has gone through), to the first layer where it lies further out (a + face
    on an axis that is not a whole number of dx: 0.83 dx at Lobovsky H/dx 40), on an open face by nothing."""
    lo, hi = np.zeros(3), np.zeros(3)
    lo[: scene.dim], hi[: scene.dim] = extended_box(scene, WALL_TOLERANCE * scene.dx)
    for face, off in wall_offsets(scene):  # a + face whose first layer is further out (sph.state.wall_offsets)
        if off > WALL_TOLERANCE:
            hi["xyz".index(face[0])] += (off - WALL_TOLERANCE) * scene.dx
    return lo, hi


def check_inside(P, lo, hi, dim):
    """ValueError naming the axis and ids when a fluid particle starts outside [lo, hi]."""
    f = P.tag == FLUID
    for k in range(dim):
        bad = f & ((P.pos[k] < lo[k] - 1e-12) | (P.pos[k] > hi[k] + 1e-12))
        if bad.any():
            raise ValueError(f"{bad.sum()} fluid particles outside the domain on axis {'xyz'[k]} "
                             f"(ids {P.ids[bad][:5].tolist()})")


@njit(cache=True)
def _first_bad(pos, vel, rho, fl, lo, hi, periodic, i0, i1, I, t):
    """I[t, 1] = first fluid particle in [i0, i1) with a non-finite position, velocity or density;
    I[t, 2], I[t, 3] = first outside [lo, hi] on a non-periodic axis, and that axis (-1: none)."""
    for i in range(i0, i1):
        if fl[i] == 0.0:
            continue
        finite = math.isfinite(rho[i])
        for k in range(pos.shape[0]):
            finite = finite and math.isfinite(pos[k, i]) and math.isfinite(vel[k, i])
            if I[t, 2] < 0 and not periodic[k] and (pos[k, i] < lo[k] or pos[k, i] > hi[k]):
                I[t, 2] = i
                I[t, 3] = k
        if not finite and I[t, 1] < 0:
            I[t, 1] = i


@njit(cache=True)
def _reduce_block(pos, vel, vel_prev, rho, rho_prev, acc, drho, mass, fl, pos_ref, dt, euler, dlo, length,
                  periodic, rho0, lo, hi, mode, i0, i1, R, I, t):
    """The guard-rail reductions over fluid particles [i0, i1) into R[t] (umax, amax, ekin, momentum (3),
    mass, derr, max |x - x_ref|^2) and I[t] (iderr, first non-finite, first outside, its axis).

    mode STATS: of the current state (no displacement). mode VERLET: first advance each particle by the
    Verlet step (sph.integrators; wrapped into [dlo, dlo + length) on periodic axes), then reduce over its
    new state, and its displacement from pos_ref (minimum image on periodic axes) for the re-sort test;
    amax is left 0 (acc is of the old state). One pass instead of three (update, displacement,
    reductions): each of them streams the particle arrays. The loop keeps no index but the worst
    density's: a non-finite value shows as NaN in the sum of 0 x (each value), an escape in the box of
    the positions, and only then _first_bad looks for the particle."""
    dim = pos.shape[0]
    u2max = 0.0
    a2max = 0.0
    ekin = 0.0
    mx = 0.0
    my = 0.0
    mz = 0.0
    mtot = 0.0
    derr = 0.0
    d2max = 0.0
    nan = 0.0
    anan = 0.0  # NaN if some |a|^2 is (max() skips NaN)
    x0, x1, y0, y1, z0, z1 = np.inf, -np.inf, np.inf, -np.inf, np.inf, -np.inf
    iderr = -1
    for i in range(i0, i1):
        if fl[i] == 0.0:
            continue
        if mode == VERLET:
            d2 = 0.0
            for k in range(dim):
                v = vel[k, i]
                x = nb.wrap(pos[k, i] + dt * v + 0.5 * dt * dt * acc[k, i], dlo[k], length[k], periodic[k])
                pos[k, i] = x
                vel[k, i] = (v if euler else vel_prev[k, i]) + (1.0 if euler else 2.0) * dt * acc[k, i]
                vel_prev[k, i] = v
                d = nb.min_image(x - pos_ref[k, i], length[k], periodic[k])
                d2 += d * d
            r = rho[i]
            rho[i] = (r if euler else rho_prev[i]) + (1.0 if euler else 2.0) * dt * drho[i]
            rho_prev[i] = r
            d2max = max(d2max, d2)
        u = vel[0, i]
        v = vel[1, i]
        w = vel[2, i] if dim == 3 else 0.0
        u2 = u * u + v * v + w * w
        if mode == STATS:
            a2 = acc[0, i] * acc[0, i] + acc[1, i] * acc[1, i]
            if dim == 3:
                a2 += acc[2, i] * acc[2, i]
            a2max = max(a2max, a2)
            anan += 0.0 * a2
        x = pos[0, i]
        y = pos[1, i]
        z = pos[2, i] if dim == 3 else 0.0
        nan += 0.0 * (x + y + z + u + v + w + rho[i])
        x0 = min(x0, x)
        x1 = max(x1, x)
        y0 = min(y0, y)
        y1 = max(y1, y)
        z0 = min(z0, z)
        z1 = max(z1, z)
        m = mass[i]
        mx += m * u
        my += m * v
        mz += m * w
        u2max = max(u2max, u2)
        ekin += 0.5 * m * u2
        mtot += m
        e = abs(rho[i] / rho0 - 1.0)
        if e > derr:
            derr = e
            iderr = i
    R[t, 0] = math.sqrt(u2max)
    R[t, 1] = math.sqrt(a2max) + anan
    R[t, 2] = ekin
    R[t, 3] = mx
    R[t, 4] = my
    R[t, 5] = mz
    R[t, 6] = mtot
    R[t, 7] = derr
    R[t, 8] = d2max
    I[t, 0] = iderr
    out = False
    for k, (b0, b1) in enumerate(((x0, x1), (y0, y1), (z0, z1))):
        if k < dim and not periodic[k]:
            out = out or b0 < lo[k] or b1 > hi[k]
    if nan != 0.0 or out or not math.isfinite(u2max + a2max):
        _first_bad(pos, vel, rho, fl, lo, hi, periodic, i0, i1, I, t)


@njit(cache=True, parallel=True)
def _reductions(pos, vel, vel_prev, rho, rho_prev, acc, drho, mass, fl, pos_ref, dt, euler, dlo, length,
                periodic, rho0, lo, hi, mode):
    """_reduce_block over NCHUNK blocks in parallel (a separate function: see
    sph.cells.max_displacement), then over the blocks in order. Returns umax, amax (inf if some |a| is
    not finite), ekin, momentum (3), mass, max |rho/rho0 - 1|, index of the worst density, first
    non-finite index, first index outside [lo, hi], its axis, max displacement."""
    n = pos.shape[1]
    nc = max(min(NCHUNK, n), 1)
    # np.empty and loops: in a parallel function np.zeros and array expressions are parallel regions of their
    # own (NUMBA_DEBUG_ARRAY_OPT_STATS=1), each a wake-up of the threads per step; every block writes its row of R
    R = np.empty((nc, 9))
    I = np.full((nc, 4), -1)
    for t in prange(nc):
        _reduce_block(pos, vel, vel_prev, rho, rho_prev, acc, drho, mass, fl, pos_ref, dt, euler, dlo, length,
                      periodic, rho0, lo, hi, mode, t * n // nc, (t + 1) * n // nc, R, I, t)
    # combine the blocks in order
    r = np.empty(9)
    for q in range(9):
        r[q] = 0.0
    idx = np.full(4, -1)
    afinite = True
    for b in range(nc):
        r[0] = max(r[0], R[b, 0])
        r[1] = max(r[1], R[b, 1])
        afinite = afinite and math.isfinite(R[b, 1])
        r[8] = max(r[8], R[b, 8])
        for q in range(2, 7):
            r[q] += R[b, q]
        if R[b, 7] > r[7]:
            r[7] = R[b, 7]
            idx[0] = I[b, 0]
        if idx[1] < 0:
            idx[1] = I[b, 1]
        if idx[2] < 0 and I[b, 2] >= 0:
            idx[2] = I[b, 2]
            idx[3] = I[b, 3]
    if not afinite:
        r[1] = np.inf
    return (r[0], r[1], r[2], r[3:6].copy(), r[6], r[7], idx[0], idx[1], idx[2], idx[3], math.sqrt(r[8]))


def fluid_stats(pos, vel, acc, rho, mass, fl, rho0, lo, hi, periodic):
    """The guard-rail reductions of the current state (_reductions, mode STATS), without the displacement."""
    z = np.zeros(3)
    return _reductions(pos, vel, vel, rho, rho, acc, rho, mass, fl, pos, 0.0, True, z, z, periodic, rho0, lo,
                       hi, STATS)[:10]


@njit(cache=True)
def _max_accel2(acc, fl, i0, i1):
    """max |a|^2 over fluid particles [i0, i1), NaN if one is NaN (max() alone would skip it)."""
    m = 0.0
    nan = 0.0
    for i in range(i0, i1):
        if fl[i] > 0.0:
            a2 = 0.0
            for k in range(acc.shape[0]):
                a2 += acc[k, i] * acc[k, i]
            m = max(m, a2)
            nan += 0.0 * a2
    return m + nan


@njit(cache=True, parallel=True)
def max_acceleration(acc, fl):
    """max over fluid particles of |a| (the rest of the reductions came with the Verlet update); inf if
    some |a| is not finite."""
    n = acc.shape[1]
    nc = max(min(NCHUNK, n), 1)
    a2 = np.empty(nc)  # and a serial loop after: one parallel region (_reductions)
    for t in prange(nc):
        a2[t] = _max_accel2(acc, fl, t * n // nc, (t + 1) * n // nc)
    m = 0.0
    for t in range(nc):
        if not math.isfinite(a2[t]):
            return np.inf
        m = max(m, a2[t])
    return math.sqrt(m)


def check(sim):
    """Raise Unstable when sim.stats (the reductions of the current state) or the step size cross a rail."""
    s, P, nu = sim.stats, sim.P, sim.scene["numerics"]
    where = dict(step=sim.steps, t=sim.t)
    if s["i_nonfinite"] >= 0 or not math.isfinite(s["amax"]):
        i, what = s["i_nonfinite"], "position, velocity or density"
        if i < 0:
            bad = np.flatnonzero((P.fl > 0.0) & ~np.isfinite((sim.acc ** 2).sum(axis=0)))
            i, what = (int(bad[0]) if bad.size else 0), "acceleration"
        raise Unstable(f"non-finite {what} at step {sim.steps}, t = {sim.t:.6g} s "
                       f"(particle id {P.ids[i]})", quantity="nonfinite", ids=[int(P.ids[i])], **where)
    if s["i_outside"] >= 0:
        i, k = s["i_outside"], s["outside_axis"]
        walls = sim.scene["geometry"]["walls"]
        side = "-" if P.pos[k, i] < sim.lo[k] else "+"
        face = "xyz"[k] + side
        what = "went through the wall" if face in walls else "left the domain through the open face"
        raise Unstable(f"fluid particle id {P.ids[i]} {what} {face} at step {sim.steps}, "
                       f"t = {sim.t:.6g} s ({'xyz'[k]} = {P.pos[k, i]:.6g} m)",
                       quantity="escape", face=face, ids=[int(P.ids[i])], **where)
    if s["density_error"] > nu["max_density_error"]:
        i = s["i_density"]
        raise Unstable(f"density error max |rho/rho0 - 1| = {s['density_error']:.3g} exceeds "
                       f"{nu['max_density_error']:g} at step {sim.steps}, t = {sim.t:.6g} s "
                       f"(particle id {P.ids[i]})", quantity="density_error",
                       value=float(s["density_error"]), ids=[int(P.ids[i])], **where)
    # a step shortened to land on an output time is not a collapse
    if sim.dt0 is not None and sim.dt_limit != "output" and sim.dt < nu["dt_collapse"] * sim.dt0:
        raise Unstable(f"time step collapsed: dt = {sim.dt:.3g} s < {nu['dt_collapse']:g} x initial "
                       f"dt {sim.dt0:.3g} s at step {sim.steps}, t = {sim.t:.6g} s "
                       f"(limit: {sim.dt_limit})", quantity="dt_collapse", value=sim.dt, ids=[], **where)


def wrapped_positions(sim, ok):
    """(rel, boxsize) of the particles `ok` for scipy's cKDTree: positions from the domain's lower corner,
    wrapped into [0, L) on a periodic axis (boxsize L there: distances wrap), shifted to >= 0 on the others
    (boxsize large enough not to wrap)."""
    box = np.where(sim.periodic[: sim.dim], sim.length[: sim.dim], 0.0)
    rel = sim.P.pos[:, ok] - sim.lo[: sim.dim, None]
    span = np.ptp(rel, axis=1) if rel.size else np.ones(sim.dim)
    boxsize = np.where(box > 0, box, 10.0 * (span + 1.0))
    rel = np.where(box[:, None] > 0, np.mod(rel, np.where(box > 0, box, 1.0)[:, None]),
                   rel - rel.min(axis=1, keepdims=True))
    return rel, boxsize


PAIRED_NOTE = 0.25  # the hard cases' bound: a spray pairs up to 22 %, a tensile collapse of the bulk more


def nearest_dx(sim, sel):
    """The distance from each particle of the mask `sel` to its nearest other one of `sel`, in dx (periodic axes
    wrap); empty with fewer than 2."""
    from scipy.spatial import cKDTree

    if sel.sum() < 2:
        return np.zeros(0)
    rel, boxsize = wrapped_positions(sim, sel)
    return cKDTree(rel.T, boxsize=boxsize).query(rel.T, k=2)[0][:, 1] / sim.scene.dx


def paired_fraction(sim):
    """The fraction of the fluid particles whose nearest fluid neighbour is closer than dx/2 (pairing: the
    tensile instability of a kernel, e.g. the cubic spline at h = 1.5 dx), or nan with fewer than 2."""
    d1 = nearest_dx(sim, (sim.P.fl > 0) & np.isfinite(sim.P.pos).all(axis=0))
    return float((d1 < 0.5).mean()) if d1.size else float("nan")
