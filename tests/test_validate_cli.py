"""`sph validate`'s options as its --help and the README give them (a helper's probe of every option): what a
wrong one does before any run (exit 2, nothing run or written) and what a stop does to a sweep."""
from pathlib import Path

import pandas as pd
import pytest

from validation import jobs, sweep

POIS = Path(__file__).parents[1] / "cases" / "poiseuille_2d.toml"
GATE = '[[gate]]\nmetric = "m_l2_steady"\nop = "<="\nthreshold = 0.03\nresolution = 10.0\nreason = "r"\n'


class Ran(Exception):
    pass


def _mine(tmp_path, monkeypatch, run=False):
    """A case of the user's own (in no plan) in a cases folder of its own; unless run, run_local raises Ran(jobs)."""
    (tmp_path / "mine_2d.toml").write_text(POIS.read_text().replace('name = "poiseuille_2d"', 'name = "mine_2d"'))
    (tmp_path / "mine_2d.gates.toml").write_text(GATE)
    monkeypatch.setattr(sweep, "CASES_DIR", tmp_path)
    monkeypatch.setattr(jobs, "CASES_DIR", tmp_path)
    if run:
        return

    def run_local(js, *a, **k):
        raise Ran(js)

    monkeypatch.setattr(sweep, "run_local", run_local)


def test_a_case_named_twice_runs_once(tmp_path, monkeypatch):
    """`--cases mine_2d mine_2d` ran the unplanned case's runs twice (its gates counted twice, its order fitted
    over two rows at one resolution: numpy's RankWarning)."""
    _mine(tmp_path, monkeypatch)
    with pytest.raises(Ran) as ran:
        sweep.main_validate(["--quick", "--cases", "mine_2d", "mine_2d", "--no-foam", "--jobs", "1",
                             "--table", str(tmp_path / "t" / "r.parquet"), "--report", str(tmp_path / "site")])
    (js,) = ran.value.args
    assert [j.resolution for j in js] == [10.0, 20.0]


@pytest.mark.parametrize("args, message", [
    (["--out-root", "elsewhere"], "--out-root is the workers' runs folder of a --scheduler sweep"),
    (["--table", "{tmp}"], "is a folder; give the table's file"),
    (["--table", "{tmp}/mine_2d.toml/r.parquet"], "cannot create it"),
    (["--table", "{tmp}/mine_2d.toml"], "is not a results table"),
    (["--table", "{tmp}/cols.parquet"], "is not a results table (no column run_key, timestamp)"),
    (["--report", "{tmp}/mine_2d.toml"], "--report: output path exists and is not a folder"),
    (["--report", "{tmp}"], "--report: refusing to replace"),
    (["--report", "{tmp}/mine_2d.toml/site"], "--report: cannot create"),
])
def test_bad_output_paths_are_refused_before_any_run(tmp_path, monkeypatch, capsys, args, message):
    """A folder as --table, a file as --report (or a folder of other files) was a traceback after every run
    (the table appended, no report); --out-root without --scheduler was ignored (the runs went to runs/)."""
    _mine(tmp_path, monkeypatch)
    pd.DataFrame({"a": [1]}).to_parquet(tmp_path / "cols.parquet")
    args = [a.replace("{tmp}", str(tmp_path)) for a in args]
    base = {"--table": str(tmp_path / "t" / "r.parquet"), "--report": str(tmp_path / "site")}
    for k in args[::2]:
        base.pop(k, None)
    argv = ["--quick", "--cases", "mine_2d", "--no-foam", "--jobs", "1", *args,
            *[x for kv in base.items() for x in kv]]
    before = sorted(p.name for p in tmp_path.iterdir())
    assert sweep.main_validate(argv) == 2
    assert message in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == before


def test_a_scene_path_given_to_cases_is_answered_with_its_name(tmp_path, monkeypatch, capsys):
    _mine(tmp_path, monkeypatch)
    assert sweep.main_validate(["--cases", str(tmp_path / "mine_2d.toml"), "--no-foam"]) == 2
    assert "(--cases takes case names: mine_2d)" in capsys.readouterr().err
    assert sweep.main_validate(["--cases", "p9/tank.toml", "--no-foam"]) == 2
    assert "put the scene and its gates file in cases/" in capsys.readouterr().err


def _sleepy(job, out_root=None, threads=1):
    """A worker's run that only waits (spawned workers import it from this module): its pid into PIDS_DIR."""
    import os
    import time

    Path(os.environ["P9_PIDS_DIR"], f"{os.getpid()}").write_text("")
    time.sleep(20)
    raise AssertionError("not stopped")


@pytest.mark.parametrize("compiled, running", [(True, 2), (False, 1)])
def test_sigterm_stops_the_sweep_and_its_worker_processes(tmp_path, monkeypatch, capsys, compiled, running):
    """SIGTERM (timeout, scancel, systemd: to the sweep's process alone) killed `sph validate` without a word, and
    its --jobs worker processes, orphaned, kept running (then waited forever); now it stops as Ctrl-C does: the
    workers terminated, exit 143, the table and report not written. Both runs at once where their step module is
    compiled; where it is not, the one that compiles it runs and the other waits for it (sweep.CompileOrder): the
    test took that from $SPH_CACHE_DIR and failed where the cache did not hold mine_2d's module (one worker ran,
    the test waited for two, and the worker's 20 s ran out: "not stopped")."""
    import os
    import signal
    import threading
    import time

    from sph import scheme

    _mine(tmp_path, monkeypatch, run=True)
    monkeypatch.setattr(sweep, "execute", _sleepy)
    monkeypatch.setattr(scheme, "is_compiled", lambda name: compiled)
    pids = tmp_path / "pids"
    pids.mkdir()
    monkeypatch.setenv("P9_PIDS_DIR", str(pids))

    def term_when_running():
        t = time.monotonic()
        while len(list(pids.iterdir())) < running and time.monotonic() - t < 60:
            time.sleep(0.1)
        os.kill(os.getpid(), signal.SIGTERM)

    def unhandled(*_):  # what the default action would do to pytest: die
        raise KeyboardInterrupt("SIGTERM not handled")

    before = signal.signal(signal.SIGTERM, unhandled)
    threading.Thread(target=term_when_running, daemon=True).start()
    table = tmp_path / "t" / "r.parquet"
    try:
        rc = sweep.main_validate(["--quick", "--cases", "mine_2d", "--no-foam", "--jobs", "2", "--table", str(table),
                                  "--report", str(tmp_path / "site")])
    except KeyboardInterrupt as e:
        rc = repr(e)
    finally:
        signal.signal(signal.SIGTERM, before)
    assert rc == 143
    assert "terminated (SIGTERM)" in capsys.readouterr().err
    time.sleep(1.0)
    alive = [p.name for p in pids.iterdir() if os.path.exists(f"/proc/{p.name}")]
    assert alive == [] and not table.exists()


def test_an_unreachable_scheduler_is_one_line_and_exit_2(tmp_path, monkeypatch, capsys):
    """`--scheduler` at an address where no scheduler listens (or a malformed one) was a traceback after 60 s."""
    pytest.importorskip("distributed")
    from validation import distributed

    _mine(tmp_path, monkeypatch)
    monkeypatch.setattr(distributed, "CONNECT_S", 1, raising=False)  # before: 60 s, then a traceback
    table = tmp_path / "t" / "r.parquet"
    for address, why in [("tcp://127.0.0.1:1", "cannot reach the Dask scheduler at 'tcp://127.0.0.1:1'"),
                         ("foo://bar", "unknown address scheme 'foo'")]:
        rc = sweep.main_validate(["--quick", "--cases", "mine_2d", "--no-foam", "--scheduler", address,
                                  "--table", str(table), "--report", str(tmp_path / "site")])
        err = capsys.readouterr().err
        assert rc == 2 and why in err and "Traceback" not in err and not table.exists()
