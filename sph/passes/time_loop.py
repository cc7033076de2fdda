"""The time loop, compiled: up to n steps in one call (a template pasted into each scene's step by
sph.scheme after evaluate_all, sph/passes/evaluate.py; INTEGRATOR and HAS_SHIFT are its constants).

One step: dt (sph.timestep.adaptive_dt, shortened by land_on to end on the next output time), the
shifting drift (Sun et al. 2017), the integrator's stages (sph.integrators: verlet, symplectic, kdk),
each evaluation after the cells are updated (sph.cells: the displacement, a sort when it is due), and
the guard-rail reductions and checks (sph.guards). The same kernels as the Python stage functions of
sph.integrators, in the same order, so the numbers are the same to the bit. The loop returns to
Python (sph.stepper) at the output time, at a step limit (max_steps, a checkpoint), after the step that
reaches t_sample (probes), or when the state crossed a guard rail (sph.guards.check then raises with
the particle and the reason). fv, iv hold the scalars of the run (sph.stepper.FV, IV).

Only advance_steps is compiled on its own: one_step and its helpers are inlined into it (inline="always").
Numba links each compiled callee's code into its caller and optimises and emits the whole again, so every
level between advance_steps and the passes paid for the sort, the guard rails and the passes once more
(measured on dam_break_2d's step module: one_step 6.6 s and _update_cells 3.1 s of compile, of 54.8 s, when
they were compiled on their own; the same numbers to the bit after 3,236 steps).
"""
# ==== CONFIG (replaced by sph.scheme) ====
from sph.passes._defaults import *  # noqa: F403
INTEGRATOR, HAS_SHIFT = 0, False
# ==== END CONFIG ====
from sph.cells import max_displacement, sort_in_place  # noqa: E402
from sph.guards import STATS, VERLET, _reductions, max_acceleration  # noqa: E402
from sph.integrators import VERLET_EULER_EVERY, drift, symplectic_stage, transport_velocity  # noqa: E402
from sph.stepper import (AMAX, AT_LIMIT, AT_TIME, CAP, DERR, DISP, DONE, DT, DT0, DT0_SET, GUARD,  # noqa: E402
                         I_NONFINITE, I_OUTSIDE, LIMIT, Q_COLLAPSE, Q_H, Q_MARGIN, Q_MAXDERR, Q_RHO0, Q_SHIFT,
                         RESORT, SAMPLE, SORTS, STEPS, T, UMAX, set_stats)
from sph.timestep import K_H, OUTPUT, adaptive_dt, land_on  # noqa: E402

PERIODIC_SLOW = PZ if DIM == 3 else PY  # the axis of the pair passes' strips (sph.neighbours.strips)
NO_BOX = np.zeros(3)
NO_WRAP = np.zeros(3, dtype=np.bool_)


@njit(inline="always")
def _update_cells(S, spare, C, G, Q, fv, iv, disp, known):
    """sph.cells.Cells.due and sort: the displacement since the last sort (disp when known), a sort
    when it reaches half the margin; returns the x window H + 2 disp (Cells.x_window)."""
    start, fstart, strips, pos_ref, cid, order, fill, fidx, nbs, nbl, nbf = C
    glo, gcell, gncell, glength, gperiodic = G
    pos = S[0]
    fl = S[7]
    if not known:
        disp = max_displacement(pos, pos_ref, fl, glength, gperiodic)
    fv[DISP] = disp
    if iv[RESORT] != 0 or 2.0 * disp >= Q[Q_MARGIN]:
        most, d = sort_in_place(S, spare, pos, True, glo, gcell, gncell, glength, gperiodic, cid, order, start,
                                fstart, fill, strips, pos_ref, fidx, nbf, PERIODIC_SLOW)
        fv[DISP] = d
        iv[CAP] = max(1, (27 if DIM == 3 else 9) * most)
        iv[SORTS] += 1
    return Q[Q_H] + 2.0 * fv[DISP]


@njit(inline="always")
def _crossed(fv, iv, Q):
    """Whether the state or the step crossed a guard rail (the tests of sph.guards.check)."""
    if iv[I_NONFINITE] >= 0 or not math.isfinite(fv[AMAX]) or iv[I_OUTSIDE] >= 0:
        return True  # non-finite, or outside
    if fv[DERR] > Q[Q_MAXDERR]:
        return True
    return iv[DT0_SET] != 0 and iv[LIMIT] != OUTPUT and fv[DT] < Q[Q_COLLAPSE] * fv[DT0]


@njit(inline="always")
def _end_step(S, W, box, Q, fv, iv, dt):
    """Time, step count, the reductions of the new state (mode STATS) and its check."""
    pos, vel, vel_prev, rho, rho_prev, mass, tag, fl, ids = S
    acc = W[1]
    lo, length, periodic, lo_escape, hi_escape = box
    fv[T] += dt
    iv[STEPS] += 1
    r = _reductions(pos, vel, vel, rho, rho, acc, rho, mass, fl, pos, 0.0, True, NO_BOX, NO_BOX, periodic,
                    Q[Q_RHO0], lo_escape, hi_escape, STATS)
    set_stats(fv, iv, r, False)
    return _crossed(fv, iv, Q)


@njit(inline="always")
def one_step(S, spare, W, C, G, prm, box, K, Q, fv, iv, t_stop):
    """One step (module docstring); True when the state crossed a guard rail."""
    pos, vel, vel_prev, rho, rho_prev, mass, tag, fl, ids = S
    acc, drho, shift = W[1], W[2], W[10]
    lo, length, periodic, lo_escape, hi_escape = box
    dt, code = adaptive_dt(fv[UMAX], fv[AMAX], K)
    if iv[DT0_SET] == 0:
        fv[DT0] = dt
        iv[DT0_SET] = 1
    dt, landed = land_on(fv[T], dt, t_stop)
    if landed:
        code = OUTPUT
    code_prev = iv[LIMIT]  # the last step's limit
    fv[DT] = dt
    iv[LIMIT] = code
    if HAS_SHIFT:  # Sun et al. 2017: dr = C (|u|max dt/h) shift
        drift(pos, shift, fl, Q[Q_SHIFT] * fv[UMAX] * dt / K[K_H], lo, length, periodic)
    if INTEGRATOR == 0:  # verlet: the update in the pass of the reductions, checked before the evaluation
        # Euler every VERLET_EULER_EVERY-th step, at a landing step and the step after it (sph.integrators.verlet_euler)
        euler = iv[STEPS] % VERLET_EULER_EVERY == 0 or code == OUTPUT or code_prev == OUTPUT
        r = _reductions(pos, vel, vel_prev, rho, rho_prev, acc, drho, mass, fl, C[3], dt, euler, lo, length,
                        periodic, Q[Q_RHO0], lo_escape, hi_escape, VERLET)
        fv[T] += dt
        iv[STEPS] += 1
        set_stats(fv, iv, r, True)  # amax: of the last state until the evaluation
        if _crossed(fv, iv, Q):
            return True
        wx = _update_cells(S, spare, C, G, Q, fv, iv, r[10], True)
        evaluate_all(S, W, C, G, prm, wx, iv[CAP])
        fv[AMAX] = max_acceleration(acc, fl)
        return not math.isfinite(fv[AMAX])
    if INTEGRATOR == 1:  # symplectic: half step, evaluation, full step, evaluation
        for stage in range(2):
            symplectic_stage(pos, vel, vel_prev, rho, rho_prev, acc, drho, fl, dt, lo, length, periodic,
                             stage == 1)
            wx = _update_cells(S, spare, C, G, Q, fv, iv, 0.0, False)
            evaluate_all(S, W, C, G, prm, wx, iv[CAP])
        return _end_step(S, W, box, Q, fv, iv, dt)
    # kdk: kick dt/2, drift dt (with the transport velocity u~ = u + dt/2 a_b, kept in vel_prev), evaluation,
    # kick dt/2
    drift(vel, acc, fl, 0.5 * dt, NO_BOX, NO_BOX, NO_WRAP)
    if TVF:
        transport_velocity(vel_prev, vel, W[11], fl, 0.5 * dt)
        drift(pos, vel_prev, fl, dt, lo, length, periodic)
    else:
        drift(pos, vel, fl, dt, lo, length, periodic)
    wx = _update_cells(S, spare, C, G, Q, fv, iv, 0.0, False)
    evaluate_all(S, W, C, G, prm, wx, iv[CAP])
    drift(vel, acc, fl, 0.5 * dt, NO_BOX, NO_BOX, NO_WRAP)
    return _end_step(S, W, box, Q, fv, iv, dt)


@njit(cache=True)
def advance_steps(S, spare, W, C, G, prm, box, K, Q, fv, iv, n_max, step_limit, t_out, t_tol, t_sample):
    """Up to n_max steps toward t_out (landing on it); stops before a step when t >= t_tol (AT_TIME) or
    steps >= step_limit (AT_LIMIT), after one that crossed a guard rail (GUARD) or reached t_sample
    (SAMPLE); else DONE."""
    for _ in range(n_max):
        if fv[T] >= t_tol:
            return AT_TIME
        if iv[STEPS] >= step_limit:
            return AT_LIMIT
        if one_step(S, spare, W, C, G, prm, box, K, Q, fv, iv, t_out):
            return GUARD
        if fv[T] >= t_sample:
            return SAMPLE
    return DONE
