"""One evaluation of the right-hand side, in the order of its passes, written once (`CALLS`) and
generated into each scene's step (sph.scheme) twice: `evaluate_all`, compiled, which the compiled time
loop (sph/passes/time_loop.py) and Simulation.evaluate call, and `evaluate_timed`, the same calls from
Python with a clock after each stage (sph.bench's stage profile). Only the passes the scene needs
(sph.models.passes) are in the text.

Arguments of both: S, the particle state (sph.cells.PERMUTED order); W, the outputs and scratch of the
passes (WORK); C, the cells (sph.cells.Cells.arrays: start, fstart, strips, pos_ref, cid, order, fill, fidx,
and the gathers' neighbour list nbs, nbl, nbf);
G, the grid (lo, cell, ncell, length, periodic); prm (sph.models.params); wx, the half-width of the
pair passes' x windows (sph.cells.Cells.x_window); cap, the bound on a particle's neighbours.
"""
STATE = "pos, vel, vel_prev, rho, rho_prev, mass, tag, fl, ids"
WORK = ("p", "acc", "drho", "prr", "irho", "wsurf", "grho", "cvis", "nhat", "nmag", "shift", "accb")
CELLS = "start, fstart, strips, pos_ref, cid, order, fill, fidx, nbs, nbl, nbf"
GRID = "glo, gcell, gncell, glength, gperiodic"
_LISTS = "start, glo, gcell, gncell, pos_ref, wx, nbs, nbl, nbf"  # the cells as the gather passes take them
# (the pass that must be in the scene, "!pass" that must not, a tuple of passes of which one must, or
# None; the stage of sph.bench's profile; the statements)
_PAIR_RATES = ("pos, vel, rho, prr, irho, mass, fl, start, fstart, glo, gcell, gncell, strips, prm, wx, grho, cvis, vel_prev, "
               "accb, acc, drho")
GATHERS = ("density_summation", "density_gradient", "viscosity_moment", "surface_forces")
CALLS = (
    # the gathers' neighbour list, after a sort (sph/passes/cells.py: build_list)
    (GATHERS, "density_eos",
     ["if list_due(nbf): build_list(pos_ref, fl, start, glo, gcell, gncell, cap, prm, nbs, nbl, nbf)"]),
    ("density_summation", "density_eos",
     [f"density_summation(pos, mass, fl, rho, p, prr, irho, {_LISTS}, cap, prm)"]),
    # without summation the EOS and the initial rates share one parallel region (sph/passes/particles.py)
    ("!density_summation", "density_eos", ["eos_and_rates(rho, fl, p, prr, irho, prm, acc, drho)"]),
    (None, "walls", ["wall_extrapolation(pos, vel, rho, p, prr, irho, fl, start, fstart, glo, gcell, gncell, pos_ref, wx, "
                     "fstart, fidx, prm)"]),
    # colour_pairs' sums are found in pair_rates' loop (sph.passes.loops.fuse), into nhat, shift
    ("colour_pairs", "normals", ["nhat[:] = 0.0", "shift[:] = 0.0"]),
    ("density_gradient", "interactions",
     [f"density_gradient(pos, mass, rho, irho, fl, {_LISTS}, cap, prm, grho)"]),
    ("viscosity_moment", "interactions",
     [f"viscosity_moment(pos, mass, rho, irho, fl, {_LISTS}, cap, prm, cvis)"]),
    ("density_summation", "interactions", ["init_rates(fl, prm, acc, drho)"]),
    (None, "interactions", ["if TVF: accb[:] = 0.0"]),  # the transport velocity's background acceleration
    ("!colour_pairs", "interactions", [f"pair_rates({_PAIR_RATES})"]),
    ("colour_pairs", "interactions",
     [f"pair_rates({_PAIR_RATES}, nhat, shift)", "colour_finish(fl, prm, nhat, nmag, wsurf, shift)"]),
    ("surface_forces", "interactions",
     [f"surface_forces(pos, rho, irho, mass, fl, nhat, nmag, wsurf, {_LISTS}, cap, prm, acc)"]),
)
STAGES = ("density_eos", "walls", "normals", "interactions")


def _wanted(cond, passes):
    if isinstance(cond, tuple):
        return any(c in passes for c in cond)
    return cond is None or (cond[1:] not in passes if cond.startswith("!") else cond in passes)


def evaluate_source(passes):
    """Source of evaluate_all (compiled) and evaluate_timed (Python, `timings[stage] +=` seconds, with
    `lap` of sph.integrators) for a scene's passes."""
    head = (f"    {STATE} = S\n    {', '.join(WORK)} = W\n    {CELLS} = C\n    {GRID} = G\n")
    fast, timed = [], []
    for stage in STAGES:
        for cond, st, lines in CALLS:
            if st == stage and _wanted(cond, passes):
                fast += lines
                timed += lines
        timed.append(f"t = lap(timings, {stage!r}, t)")
    body = "".join(f"    {s}\n" for s in fast)
    tbody = "".join(f"    {s}\n" for s in timed)
    return (
        '\nfrom sph.integrators import lap  # noqa: E402\n'
        '\n\n@njit(cache=True)\ndef evaluate_all(S, W, C, G, prm, wx, cap):\n'
        '    """Density (summation) or EOS, walls, normals, forces: fills acc, drho (sph/passes/evaluate.py)."""\n'
        f"{head}{body}"
        '\n\ndef evaluate_timed(S, W, C, G, prm, wx, cap, timings, t):\n'
        '    """evaluate_all from Python, adding the seconds of each stage to timings; returns the clock."""\n'
        f"{head}{tbody}    return t\n")
