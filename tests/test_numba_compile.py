"""sph/numba_compile.py: the patched copy propagation gives Numba's own result on the IR of a parallel loop."""
import re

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


@njit(inline="always")
def _pair(a, b, h):
    r = abs(a - b)
    return _weight(r, h) if r < h else 0.0  # an inlined call inside an inlined function


def _loop_nested(x, out, h):
    for i in prange(x.shape[0]):
        s = 0.0
        for j in range(max(0, i - 8), min(x.shape[0], i + 9)):
            s += _pair(x[i], x[j], h) + _weight(abs(x[i] - x[j]) + h, h)
        out[i] = s


def _llvm(pyfunc, x, out):
    """Normalised LLVM IR of a fresh parallel compile of pyfunc: the instructions, their types, flags and
    constants, without the names (symbols, values, labels) and addresses that counters and ids give."""
    f = njit(parallel=True)(pyfunc)
    f(x, out, 0.05)
    text = f.inspect_llvm(f.signatures[0])
    text = re.sub(r"_ZN[0-9A-Za-z_$.]+", "SYM", text)
    text = re.sub(r"0x[0-9a-fA-F]+", "ADDR", text)
    text = re.sub(r"\bB\d+", "B", text)  # block labels: a global counter of Numba's, so the same code's differ
    text = re.sub(r";.*", "", text)  # comments (their column follows the labels' length)
    text = re.sub(r'%"[^"]*"|%[\w.$-]+', "%v", text)  # value names: Numba's and LLVM's counters
    text = re.sub(r"[ \t]+", " ", text)
    return re.sub(r'"[^"\n]*"|\[\d+ x i8\]', "S", text)


def test_inlining_without_copies_gives_numbas_code():
    """sph/numba_compile.py's inline_function (the callee's fresh IR inlined without Numba's two copies of it)
    on prange loops that call inline="always" functions, nested: the same LLVM IR as Numba's own, and the
    same numbers."""
    from numba.core.inline_closurecall import InlineWorker

    if not numba_compile.install():
        pytest.skip("not this Numba: the patches are NOT installed (Numba's own functions run)")
    x = np.linspace(0.0, 1.0, 64)
    calls = []

    def counted(*args, **kw):
        calls.append(1)
        return numba_compile.inline_function(*args, **kw)

    for pyfunc in (_loop, _loop_nested):
        out_ours, out_theirs = np.zeros_like(x), np.zeros_like(x)
        InlineWorker.inline_function = counted
        try:
            ours = _llvm(pyfunc, x, out_ours)
        finally:
            InlineWorker.inline_function = numba_compile._numba_inline_function
        try:
            theirs = _llvm(pyfunc, x, out_theirs)
        finally:
            InlineWorker.inline_function = numba_compile.inline_function
        assert ours == theirs, pyfunc.__name__
        assert np.array_equal(out_ours, out_theirs) and out_ours[10] > 1.0
    assert len(calls) >= 4  # _weight in _loop; _pair, its _weight and _weight in _loop_nested
