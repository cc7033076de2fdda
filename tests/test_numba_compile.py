"""sph/numba_compile.py: the patched copy propagation gives Numba's own result on the IR of a parallel loop."""
import numpy as np
import pytest
from numba import njit, prange
from numba.core import ir_utils
from numba.parfors import parfor

import sph.scheme  # noqa: F401  (installs the patch)
from sph import numba_compile


@njit(inline="always")
def _weight(r, h):
    q = r / h
    if q < 1.0:
        return (1.0 - q) ** 4 * (1.0 + 4.0 * q)
    return 0.0


def _loop(x, out, h):
    for i in prange(x.shape[0]):
        s = 0.0
        a = x[i]
        for j in range(max(0, i - 8), min(x.shape[0], i + 9)):
            b = a  # copies for the propagation to find
            c = b
            r = abs(c - x[j])
            if r < h:
                s += _weight(r, h)
            else:
                s += 0.0
        out[i] = s


def test_installed_on_this_numba():
    """Installed where Numba's copy_propagate is the one it was written from; elsewhere said, not failed
    (Numba's own then runs: the same result, slower compiles)."""
    if not numba_compile.install():
        pytest.skip("Numba's copy_propagate is not the one sph/numba_compile.py replaces: NOT installed, "
                    "compiles are slower (the same results)")
    assert ir_utils.copy_propagate is numba_compile.copy_propagate
    assert parfor.copy_propagate is numba_compile.copy_propagate


def test_same_copies_as_numbas_on_a_parallel_loop():
    """Every call the parfor passes make while compiling a prange loop: both functions on the same blocks
    give equal (in_copies, out_copies), some of them with copies found, and the compiled loop runs."""
    calls = []

    def both(blocks, typemap):
        theirs = numba_compile._numba_copy_propagate(blocks, typemap)
        ours = numba_compile.copy_propagate(blocks, typemap)
        calls.append((theirs == ours, any(theirs[1].values())))
        return ours

    before = ir_utils.copy_propagate, parfor.copy_propagate
    ir_utils.copy_propagate = parfor.copy_propagate = both
    try:
        f = njit(parallel=True)(_loop)
        x = np.linspace(0.0, 1.0, 64)
        out = np.zeros_like(x)
        f(x, out, 0.05)
    finally:
        ir_utils.copy_propagate, parfor.copy_propagate = before
    assert calls and all(same for same, _ in calls), calls
    assert any(found for _, found in calls)  # copies were there to propagate
    assert out[10] > 1.0  # itself and its neighbours within h
