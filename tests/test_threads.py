"""The threads of a run follow its size (sph/threads.py): one below the threshold, all the caller allows
above it; SPH_PARALLEL_MIN_PARTICLES overrides the threshold, and a bad value stops `sph run` with exit 2
naming the variable before anything is written."""
from pathlib import Path

from sph import threads
from sph.cli import main

DAM = Path(__file__).resolve().parents[1] / "cases" / "dam_break_2d.toml"


def test_small_runs_take_one_thread(monkeypatch):
    monkeypatch.delenv("SPH_PARALLEL_MIN_PARTICLES", raising=False)
    for layer, per in threads.PARALLEL_MIN_PARTICLES.items():
        monkeypatch.setenv("NUMBA_THREADING_LAYER", layer)
        assert threads.parallel_min_particles() == per
    per = threads.parallel_min_particles()
    assert threads.threads_for(per - 1, 2) == 1
    assert threads.threads_for(per, 2) == 2
    assert threads.threads_for(100 * per, 2) == 2  # never more than the caller allows
    assert threads.threads_for(100 * per, 1) == 1
    monkeypatch.setenv("SPH_PARALLEL_MIN_PARTICLES", "0")  # always all
    assert threads.threads_for(10, 2) == 2
    monkeypatch.setenv("SPH_PARALLEL_MIN_PARTICLES", "100")
    assert threads.threads_for(99, 2) == 1 and threads.threads_for(100, 2) == 2


def test_bad_threshold_exits_2(monkeypatch, tmp_path, capsys):
    monkeypatch.setenv("SPH_PARALLEL_MIN_PARTICLES", "many")
    out = tmp_path / "run"
    assert main(["run", str(DAM), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "SPH_PARALLEL_MIN_PARTICLES" in err and len(err.strip().splitlines()) == 1
    assert not out.exists()


def test_default_threading_layer_is_tbb_where_it_loads():
    """With NUMBA_THREADING_LAYER unset, `import sph` picks oneTBB when the `tbb` dependency is installed
    (sph/__init__.py loads pip's libtbb) and GNU OpenMP otherwise; a parallel loop then runs on that layer."""
    import importlib.metadata
    import os
    import subprocess
    import sys

    try:
        importlib.metadata.version("tbb")
        expected = "tbb"
    except importlib.metadata.PackageNotFoundError:
        expected = "omp"
    code = ("import sph, numba, numpy as np\n"
            "@numba.njit(parallel=True)\n"
            "def f(a):\n"
            "    s = 0.0\n"
            "    for i in numba.prange(a.size):\n"
            "        s += a[i]\n"
            "    return s\n"
            "assert f(np.ones(1000)) == 1000.0\n"
            "print(numba.threading_layer())\n")
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_THREADING_LAYER"}
    r = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip().splitlines()[-1] == expected


def test_chunksize_sets_and_restores_from_compiled_code_and_caches(tmp_path):
    """sph.neighbours.chunksize, which the pair passes call around their loop over strips (sph/passes/loops.py:
    one strip at a time to whichever thread is free, then Numba's default again), sets the chunk size from
    compiled code and returns the previous one, and a function calling it goes into Numba's cache (Numba's own
    set_parallel_chunksize, a ctypes pointer, would keep every step module out of it)."""
    import subprocess
    import sys
    import textwrap

    (tmp_path / "m.py").write_text(textwrap.dedent("""
        import numba
        from numba import njit
        from sph.neighbours import chunksize

        @njit(cache=True)
        def f(n):
            old = chunksize(n)
            mid = chunksize(old)
            return old, mid

        print(f(3), numba.get_parallel_chunksize())
    """))
    for _ in range(2):  # compiled, then loaded from the cache
        r = subprocess.run([sys.executable, "m.py"], cwd=tmp_path, capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, r.stderr[-2000:]
        assert r.stdout.split() == ["(0,", "3)", "0"]
        assert "Cannot cache" not in r.stderr
    assert list((tmp_path / "__pycache__").glob("m.f-*.nbi"))
