"""The threads of a run follow its size (sph/threads.py): one below the threshold, all the caller allows
above it; SPH_PARALLEL_MIN_PARTICLES overrides the threshold, and a bad value stops `sph run` with exit 2
naming the variable before anything is written."""
import json
from pathlib import Path

import pytest

from sph import threads
from sph.cli import main

DAM = Path(__file__).resolve().parents[1] / "cases" / "dam_break_2d.toml"


def test_small_runs_take_one_thread(monkeypatch):
    monkeypatch.delenv("SPH_PARALLEL_MIN_PARTICLES", raising=False)
    for layer, per in threads.PARALLEL_MIN_PARTICLES.items():
        monkeypatch.setenv("NUMBA_THREADING_LAYER", layer)
        assert threads.parallel_min_particles() == per
    # "default" (and Numba's other choices that try TBB first) is TBB where it loads (a new user's probe: 20000)
    monkeypatch.setenv("NUMBA_THREADING_LAYER", "default")
    import sph

    assert threads.parallel_min_particles() == threads.PARALLEL_MIN_PARTICLES["tbb" if sph.TBB_LOADED else "omp"]
    monkeypatch.setenv("NUMBA_THREADING_LAYER", "tbb")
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


def _trial(per_chunk_ms, available=2, steps=10):
    """A ThreadTrial fed chunks of `steps` steps at the given ms per step, in order; the thread count it
    asked for before each chunk."""
    t = threads.ThreadTrial(available)
    asked = []
    for ms in per_chunk_ms:
        asked.append(t.threads)
        t.after_chunk(steps, steps * ms * 1e-3)
    return t, asked


def test_thread_trial_keeps_one_thread_for_short_steps():
    import numba

    old = numba.get_num_threads()
    try:
        t, asked = _trial([0.5] * 6)  # below TRY_MS: never tried
        assert asked == [1] * 6 and t.threads == 1 and t.state == "watch" and t.ms_per_step == {}
    finally:
        numba.set_num_threads(old)


def test_thread_trial_takes_the_faster():
    import numba
    import pytest

    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("one Numba thread on this machine: no trial to make")
    old = numba.get_num_threads()
    try:
        # long steps: 1 thread 20 ms, then 2 threads 11, 1 thread 21, 2 threads 12 -> 2 threads
        t, asked = _trial([20.0, 11.0, 21.0, 12.0, 11.5])
        assert asked[:4] == [1, 2, 1, 2] and asked[4] == 2 and t.threads == 2 and t.state == "done"
        assert t.ms_per_step == {1: 20.0, 2: 11.0}
        assert numba.get_num_threads() == 2
        # two threads slower (the other core busy): back to one, and it stays there
        t, asked = _trial([3.0, 4.0, 3.1, 5.0, 3.0, 3.0])
        assert asked == [1, 2, 1, 2, 1, 1] and t.threads == 1 and t.ms_per_step == {1: 3.0, 2: 4.0}
        # RECHECK_S (20 s) of chunks after the choice, it tries again: here two threads have become slower
        t, asked = _trial([20.0, 11.0, 21.0, 12.0, 11.0, 30.0, 15.0, 31.0, 14.0], steps=1000)  # chunks of 11-31 s
        assert asked == [1, 2, 1, 2, 2, 2, 1, 2, 1] and t.threads == 1 and t.trials == 2
        assert t.ms_per_step == {1: 14.0, 2: 30.0}
        # chunks too short to time do not count
        t = threads.ThreadTrial(2)
        t.after_chunk(1, 0.9 * threads.ThreadTrial.MIN_S)
        assert t.state == "watch" and t.threads == 1
    finally:
        numba.set_num_threads(old)


def test_only_a_run_on_one_thread_of_several_is_tried():
    import numba

    old = numba.get_num_threads()
    try:
        assert threads.thread_trial(0, 2, 4) is None  # threads_for gave it 2 of 4: it keeps them
        assert threads.thread_trial(1, 1, 2) is None  # numerics.threads = 1: the scene's own choice
        assert threads.thread_trial(0, 1, 1) is None  # nothing more to try
        t = threads.thread_trial(0, 1, 4)
        assert isinstance(t, threads.ThreadTrial) and t.available == 4 and t.threads == 1
    finally:
        numba.set_num_threads(old)


@pytest.fixture
def two_threads(monkeypatch):
    """Numba on 2 threads for a run_scene test (the caller's count restored after) and SPH_PARALLEL_MIN_PARTICLES
    unset, so that the run's threads follow the scene; skips on one Numba thread (no trial to make)."""
    import numba

    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("one Numba thread on this machine: no trial to make")
    monkeypatch.delenv("SPH_PARALLEL_MIN_PARTICLES", raising=False)
    old = numba.get_num_threads()
    numba.set_num_threads(2)
    yield
    numba.set_num_threads(old)


def test_a_run_with_a_thread_trial_gives_the_numbers_of_one_thread(monkeypatch, tmp_path, two_threads):
    """run_scene with numerics.threads = 0 below the particle threshold and 2 threads available: the trial
    (forced here: every chunk timed) runs chunks on 1 and 2 threads, says which it kept and its figures in
    summary.json, and the run's diagnostics equal a run on one thread to the bit."""
    import numba
    import pandas as pd

    from sph.run import run_scene
    from sph.scene import load_scene

    monkeypatch.setattr(threads, "TRY_MS", 0.0)
    monkeypatch.setattr(threads.ThreadTrial, "MIN_S", 0.0)
    ov = ["numerics.resolution=10", "numerics.t_end=0.1", "output.interval=0.01", "output.particles=false"]
    auto, _ = run_scene(load_scene(DAM, ov), tmp_path / "auto", progress=False)
    one, _ = run_scene(load_scene(DAM, ov + ["numerics.threads=1"]), tmp_path / "one", progress=False)
    assert numba.get_num_threads() == 2  # the caller's threads are restored
    assert auto["status"] == one["status"] == "ok"
    assert set(auto["threads_trial_ms_per_step"]) == {1, 2} and auto["threads"] in (1, 2)
    assert auto["threads_trial"] == "done" and sum(auto["threads_steps"].values()) == auto["steps"]
    assert one["threads"] == 1 and one["threads_trial_ms_per_step"] == {} and one["threads_trial"] is None
    assert one["threads_steps"] == {1: one["steps"]}
    pd.testing.assert_frame_equal(pd.read_csv(tmp_path / "auto" / "diagnostics.csv"),
                                  pd.read_csv(tmp_path / "one" / "diagnostics.csv"), check_exact=True)


def test_the_trial_says_what_happened(monkeypatch):
    """summary.json's account of a trial (ThreadTrial.record): a run that ended inside its trial said "threads": 2,
    the count of its last chunk, with {} figures, as if two threads had been chosen (dam_break_2d at resolution 20,
    t_end 0.005 s: 102 steps, the trial begun after the first chunk); now "under way", no verdict, and the steps
    each count ran."""
    monkeypatch.setattr(threads.ThreadTrial, "_use", lambda self, k: setattr(self, "threads", k))  # no Numba threads
    t = threads.ThreadTrial(2)
    t.after_chunk(100, 0.01)  # shorter than MIN_S: not timed
    assert t.record(100) == {"threads": 1, "threads_trial": "not needed", "threads_trial_ms_per_step": {},
                             "threads_steps": {1: 100}}
    for seconds in (0.1, 0.06, 0.11):  # 1 ms per step on 1 thread: the trial, then 2, 1 (next: 2)
        t.after_chunk(100, seconds)
    # the run stops here, 7 steps into its next chunk (on 2 threads: unstable, or interrupted)
    assert t.record(407) == {"threads": None, "threads_trial": "under way", "threads_trial_ms_per_step": {},
                             "threads_steps": {1: 300, 2: 107}}
    t.after_chunk(100, 0.05)
    r = t.record(500)
    assert r["threads"] == 2 and r["threads_trial"] == "done" and r["threads_steps"] == {1: 300, 2: 200}
    assert r["threads_trial_ms_per_step"] == pytest.approx({1: 1.0, 2: 0.5})


def test_a_run_that_ends_inside_its_trial_says_so(monkeypatch, tmp_path, two_threads):
    """run_scene on 2 threads whose trial cannot finish (TRIALS chunks each, more than the run has): summary.json
    says the trial was under way, no thread count kept, and the steps on 1 and 2 threads, which add up to the run's."""
    from sph.run import run_scene
    from sph.scene import load_scene

    monkeypatch.setattr(threads, "TRY_MS", 0.0)
    monkeypatch.setattr(threads.ThreadTrial, "MIN_S", 0.0)
    monkeypatch.setattr(threads.ThreadTrial, "TRIALS", 10**6)
    ov = ["numerics.resolution=10", "numerics.t_end=0.02", "output.interval=0.01", "output.particles=false"]
    s, _ = run_scene(load_scene(DAM, ov), tmp_path / "run", progress=False)
    assert s["status"] == "ok" and s["threads"] is None and s["threads_trial"] == "under way"
    assert s["threads_trial_ms_per_step"] == {} and set(s["threads_steps"]) == {1, 2}
    assert sum(s["threads_steps"].values()) == s["steps"]
    on_disk = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert on_disk["threads"] is None and on_disk["threads_trial"] == "under way"


def test_the_chunk_that_compiles_the_time_loop_is_not_timed(monkeypatch, tmp_path, two_threads):
    """The first chunk (one step and the time loop's compile, or its load from the cache: 39 ms) was timed, so every
    run with a trial began it at once, whatever its steps took (dam_break_2d at resolution 20: 39 ms per step)."""
    from sph.run import run_scene
    from sph.scene import load_scene

    chunks = []
    after_chunk = threads.ThreadTrial.after_chunk
    monkeypatch.setattr(threads.ThreadTrial, "after_chunk",
                        lambda t, n, sec: (chunks.append((n, sec)), after_chunk(t, n, sec)))
    s, _ = run_scene(load_scene(DAM, ["numerics.resolution=10", "numerics.t_end=0.005", "output.particles=false"]),
                     tmp_path / "run", progress=False)
    assert chunks[0] == (1, None) and all(sec is not None for _, sec in chunks[1:])
    assert sum(n for n, _ in chunks) == s["steps"] == sum(s["threads_steps"].values())


def test_the_small_flow_bench_runs_each_thread_count_to_the_same_state():
    """sph.bench_flow.small_flow (sph bench's issue-16 line) runs the dam break on each thread count as set, not
    as threads_for would put it: on 1 and 2 threads the same steps to the same time, and a line of rates each."""
    import numba
    import pytest

    from sph.bench_flow import small_flow

    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("one Numba thread on this machine")
    old = numba.get_num_threads()
    lines = []
    try:
        runs = small_flow(resolution=8.0, repeats=1, log=lines.append)
    finally:
        numba.set_num_threads(old)
    one, two = runs[1][0], runs[2][0]
    assert one["threads_used"] == 1 and two["threads_used"] == 2
    assert one["stopped"] is None and one["steps"] == two["steps"] > 0
    assert len(lines) == 2 and all("M particle-steps/s with walls" in s for s in lines)
