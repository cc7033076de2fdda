"""Faster compiles of the step modules, with the same machine code: a patch of one Numba function.

`numba.core.ir_utils.copy_propagate` (Numba 0.68) finds the copies that reach each block by a fixed-point
iteration over the blocks, and deep-copies its {label: set of (name, name)} map at every round to test
convergence. Its sets hold tuples of strings, which are immutable, so a copy of each set is the same map;
the deep copy, though, walks every tuple of every set, at every round. On the step modules' pair and wall
passes (large prange bodies once their helpers are inlined) that is slow: measured on
dam_break_2d's step module (one process each, fresh cache), 39.5 s of CPU to compile, 6.22 s of it in
copy_propagate's 60 calls; with the copy below 31.8 s, 0.73 s in copy_propagate. `copy_propagate` below is
Numba's with `copy.deepcopy(out_copies)` replaced by a copy of each set; the analysis, and so the IR and the
machine code, are unchanged: tests/test_numba_compile.py runs both on every call of a prange loop's compile,
and both ran side by side on all 199 calls of dam_break_2d's and droplet_2d's step modules: all equal.

`install()` patches only the Numba source it was written against (its SHA-256 below); any other Numba keeps
its own copy_propagate, which gives the same result more slowly.
"""
import hashlib
import inspect

from numba.core import config, ir_utils
from numba.core.ir_utils import compute_cfg_from_blocks, init_copy_propagate_data

_numba_copy_propagate = ir_utils.copy_propagate
# sha256 (16 hex digits) of inspect.getsource(numba.core.ir_utils.copy_propagate) in Numba 0.68.1
NUMBA_SOURCE = "b607f90ff29db1ce"


def _snapshot(copies):
    return {label: set(s) for label, s in copies.items()}


def copy_propagate(blocks, typemap):
    """numba.core.ir_utils.copy_propagate: in_b = intersect(out of predec(B)), out_b = gen_b | (in_b - kill_b)
    to a fixed point; returns (in_copies, out_copies)."""
    cfg = compute_cfg_from_blocks(blocks)
    entry = cfg.entry_point()
    gen_copies, all_copies, kill_copies, in_copies, out_copies = init_copy_propagate_data(blocks, entry, typemap)
    old_point = None
    new_point = _snapshot(out_copies)
    while old_point != new_point:
        for label in blocks.keys():
            if label == entry:
                continue
            predecs = [i for i, _d in cfg.predecessors(label)]
            in_copies[label] = out_copies[predecs[0]].copy()
            for p in predecs:
                in_copies[label] &= out_copies[p]
            out_copies[label] = gen_copies[label] | (in_copies[label] - kill_copies[label])
        old_point = new_point
        new_point = _snapshot(out_copies)
    if config.DEBUG_ARRAY_OPT >= 1:
        print("copy propagate out_copies:", out_copies)
    return in_copies, out_copies


def install():
    """Put copy_propagate in place of Numba's where Numba looks it up (ir_utils and the parfor passes), if
    Numba's is the one it was written from; True when installed."""
    from numba.parfors import parfor

    if ir_utils.copy_propagate is copy_propagate:
        return True
    src = inspect.getsource(_numba_copy_propagate)
    if hashlib.sha256(src.encode()).hexdigest()[:16] != NUMBA_SOURCE:
        return False
    ir_utils.copy_propagate = copy_propagate
    parfor.copy_propagate = copy_propagate
    return True
