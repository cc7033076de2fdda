"""The sweep's run order (validation.sweep.CompileOrder): a step module that is not compiled yet is compiled
by one run while the others of that module wait; compiled modules and OpenFOAM runs never wait; the run
with the most work behind it starts first; and the plans' runs share modules (sph.scheme.step_key)."""
import os
from types import SimpleNamespace

from validation.jobs import QUICK, plan_jobs
from validation.sweep import CompileOrder, compile_groups


def simulate(est, keys, compiled=(), workers=2):
    """Run the order on `workers` workers with run times est; returns [(start, end, index)]."""
    jobs = [SimpleNamespace(est_s=e) for e in est]
    order = CompileOrder(jobs, dict(enumerate(keys)), lambda k: k in compiled)
    t, running, log = 0.0, [], []
    while True:
        while len(running) < workers:
            i = order.next()
            if i is None:
                break
            running.append((t + est[i], i, t))
        if not running:
            break
        running.sort()
        end, i, start = running.pop(0)
        t = end
        log.append((start, end, i))
        order.done(i)
    return log


def test_one_compile_per_module_and_everything_runs():
    est = [5.0, 20.0, 3.0, 8.0, 1.0, 30.0]
    keys = ["a", "a", "b", "b", None, "a"]
    log = simulate(est, keys)
    assert sorted(i for _, _, i in log) == list(range(len(est)))
    for k in ("a", "b"):
        idx = [i for i, kk in enumerate(keys) if kk == k]
        lead = min(idx, key=lambda i: est[i])  # the cheapest run compiles
        lead_end = next(e for s, e, i in log if i == lead)
        for s, e, i in log:
            if i in idx and i != lead:
                assert s >= lead_end, (k, i)


def test_compiled_modules_do_not_wait_and_longest_work_first():
    est = [5.0, 20.0, 3.0]
    log = simulate(est, ["a", "a", "a"], compiled={"a"}, workers=3)
    assert all(s == 0.0 for s, _, _ in log)  # all start at once: nothing to compile
    log = simulate([1.0, 50.0, 10.0], [None, None, None], workers=1)
    assert [i for _, _, i in log] == [1, 2, 0]
    # a lead carries its module's work: module "m" (2 + 40) goes before a lone run of 30
    log = simulate([30.0, 2.0, 40.0], [None, "m", "m"], workers=1)
    assert [i for _, _, i in log] == [1, 2, 0]


def test_quick_plan_shares_compiles():
    jobs = plan_jobs(QUICK, with_foam=False)
    keys = compile_groups(jobs)
    assert all(k is not None and k.startswith("sph_step_") for k in keys.values())
    assert len(set(keys.values())) < len(jobs)  # e.g. a case's resolutions share one module
    by_case = {}
    for i, j in enumerate(jobs):
        if not j.settings:
            by_case.setdefault(j.case, set()).add(keys[i])
    assert by_case["poiseuille_2d"] and len(by_case["poiseuille_2d"]) == 1


def write_marker(path, threads=None):
    """A sweep's tail job for the test below: appends the threads it was given."""
    with open(path, "a") as f:
        f.write(f"{threads}\n")


def test_tail_job_runs_once_on_a_free_worker(tmp_path):
    """run_local's tail (the stability maps of `sph validate`) runs exactly once, with the runs' threads,
    on a pool of workers and in the one-process loop; an exception it raises is kept in tail.error, not
    raised over the runs' rows."""
    from validation.sweep import Tail, run_local

    for n_jobs in (1, 2):
        marker = tmp_path / f"tail_{n_jobs}.txt"
        tail = Tail(write_marker, (str(marker),), 1.0)
        assert run_local([], n_jobs, tail) == []
        assert marker.read_text().split() == [str(max(1, (os.cpu_count() or 1) // n_jobs))]
        assert tail.error is None
        bad = Tail(write_marker, (str(tmp_path / "no" / "such" / "dir.txt"),), 1.0)
        assert run_local([], n_jobs, bad) == []
        assert isinstance(bad.error, FileNotFoundError)


IS_COMPILED = """
import sys
from sph import scheme
src = "from numba import njit\\n\\n@njit(cache=True)\\ndef advance_steps(x):\\n    return x + 1\\n"
before = scheme.is_compiled("sph_step_probe")
scheme.load_source(src, "probe", "sph_step").advance_steps(1)
print(before, scheme.is_compiled("sph_step_probe"))
"""


def test_is_compiled_finds_numba_cache_dir(tmp_path):
    """sph.scheme.is_compiled finds a module's machine code beside its source and under NUMBA_CACHE_DIR (where
    Numba puts it when that is set: the sweep's order must not take every module for uncompiled there)."""
    import subprocess
    import sys

    for numba_dir in (None, tmp_path / "numba"):
        env = dict(os.environ, SPH_CACHE_DIR=str(tmp_path / f"sph_{numba_dir is None}"))
        env.pop("NUMBA_CACHE_DIR", None)
        if numba_dir is not None:
            env["NUMBA_CACHE_DIR"] = str(numba_dir)
        out = subprocess.run([sys.executable, "-c", IS_COMPILED], env=env, capture_output=True, text=True,
                             check=True).stdout.split()
        assert out == ["False", "True"], (numba_dir, out)
        if numba_dir is not None:
            assert not (tmp_path / "sph_False" / "__pycache__").exists()  # it was not beside the source


def test_progress_eta_follows_the_estimated_work(capsys):
    """The ETA is the estimated work left at the pace of the work done (not the count of runs left): a run of
    30 of 40 estimated seconds done in 60 s leaves 10 s of work, 20 s at that pace."""
    import re
    import time

    from validation.sweep import _progress

    work = [0.0, 40.0]
    job = SimpleNamespace(label="sph case @ 10")
    _progress(1, 5, job, {"status": "ok", "wall_time_s": 60.0}, time.perf_counter() - 60.0, work, 30.0)
    assert work == [30.0, 10.0]
    eta = float(re.search(r"ETA (\d+) s", capsys.readouterr().err).group(1))
    assert 19 <= eta <= 21, eta
