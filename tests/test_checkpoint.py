"""Checkpoints (sph/checkpoint.py): `sph run` killed with SIGKILL after its first checkpoint and resumed
with `--resume` ends in the same state as an uninterrupted run, bit for bit with one thread."""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from sph import checkpoint
from sph.cli import main
from sph.run import run_scene
from sph.scene import load_scene

REPO = Path(__file__).resolve().parents[1]
DAM = REPO / "cases" / "dam_break_2d.toml"
ENV = {**os.environ, "NUMBA_NUM_THREADS": "1"}
SETS = ["numerics.resolution=10", "numerics.t_end=0.3", "output.interval=0.01", "output.checkpoint_every=100"]


def _cmd(*args):
    return [sys.executable, "-m", "sph.cli", "run", *args, "--quiet"]


def _sets():
    return [a for s in SETS for a in ("--set", s)]


def _particles(path):
    import pyvista as pv

    d = pv.read(str(path))
    order = np.argsort(np.asarray(d.point_data["id"]))
    return {"points": np.asarray(d.points)[order],
            **{k: np.asarray(d.point_data[k])[order] for k in ("velocity", "rho", "p", "tag", "id")}}


def test_sigkill_then_resume_is_bitwise_identical(tmp_path):
    ref, cut = tmp_path / "ref", tmp_path / "cut"
    # the step module compiled and cached first, so that the three processes run the same machine code: one that
    # compiles it afresh and one that loads it from the cache differ in the last bits (README, session 15:
    # the pair pass; in a fresh cache the two runs below compiled it and the resume loaded it)
    warm = subprocess.run(_cmd(str(DAM), *_sets(), "--set", "numerics.t_end=0.001", "--out", str(tmp_path / "warm")),
                          cwd=REPO, env=ENV, capture_output=True, text=True, timeout=600)
    assert warm.returncode == 0, warm.stderr
    uninterrupted = subprocess.Popen(_cmd(str(DAM), *_sets(), "--out", str(ref)), cwd=REPO, env=ENV,
                                     stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    victim = subprocess.Popen(_cmd(str(DAM), *_sets(), "--out", str(cut)), cwd=REPO, env=ENV,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    ck = cut / checkpoint.NAME
    deadline = time.monotonic() + 240
    while not ck.exists() and victim.poll() is None and time.monotonic() < deadline:
        time.sleep(0.005)
    assert ck.exists(), "no checkpoint appeared"
    victim.send_signal(signal.SIGKILL)
    assert victim.wait(timeout=30) == -signal.SIGKILL
    assert not (cut / "summary.json").exists(), "the run finished before it was killed"
    _, meta = checkpoint.read(cut)
    assert 0 < meta["t"] < 0.3 and meta["steps"] % 100 == 0

    r = subprocess.run(_cmd("--resume", str(cut)), cwd=REPO, env=ENV, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert uninterrupted.wait(timeout=300) == 0, uninterrupted.stderr.read().decode()

    s_ref, s_cut = (json.loads((d / "summary.json").read_text()) for d in (ref, cut))
    assert s_cut["resumed"]["from_step"] > 0 and s_ref["resumed"] is None
    assert (s_ref["steps"], s_ref["t"], s_ref["metrics"]) == (s_cut["steps"], s_cut["t"], s_cut["metrics"])
    last = sorted((ref / "particles").glob("*.vtp"))[-1].name
    a, b = _particles(ref / "particles" / last), _particles(cut / "particles" / last)
    for k in a:
        assert np.array_equal(a[k], b[k]), k  # bitwise: equal floats, not close ones
    for name in ("diagnostics.csv", "series.csv", "particles.pvd"):  # outputs and observer rows too
        assert (ref / name).read_bytes() == (cut / name).read_bytes(), name
    # the same files; a temporary file the kill left behind (.particles_NNNN.vtp.XXXXXXXX.vtp) was removed
    assert sorted(p.name for p in (ref / "particles").iterdir()) == sorted(p.name for p in (cut / "particles").iterdir())
    assert not [p for p in cut.rglob(".*") if p.is_file()]


def test_checkpoint_file_holds_the_state_without_pickle(tmp_path):
    sc = load_scene(DAM, {"numerics.resolution": 10.0, "numerics.t_end": 0.02, "output.checkpoint_every": 50})
    summary, sim = run_scene(sc, tmp_path, progress=False)
    assert summary["checkpoints_written"] >= 3
    with np.load(tmp_path / checkpoint.NAME, allow_pickle=False) as z:
        keys = set(z.files)
        meta = json.loads(str(z["meta"]))
    for k in checkpoint.P_FIELDS:
        assert f"P_{k}" in keys and f"LG_{k}" in keys
    assert set(checkpoint.SIM_ARRAYS) <= keys
    assert {"t", "steps", "dt", "dt0", "dt_limit", "stats", "verlet_counter", "scene", "outputs"} <= set(meta)
    assert meta["scene"]["data"] == sc.to_dict()
    assert meta["outputs"]["series"]["particles"] and meta["outputs"]["diagnostics"]
    assert not list(tmp_path.glob(".checkpoint.npz.*"))  # no temporary file left behind


def test_checkpoint_on_an_output_step_waits_for_the_output(tmp_path):
    """checkpoint_every = 1: the last step lands on t_end (an output time); its checkpoint is taken after
    that output, so resuming from it has nothing left to do and repeats no output."""
    sc = load_scene(DAM, {"numerics.resolution": 10.0, "numerics.t_end": 0.01, "output.interval": 0.005,
                          "output.checkpoint_every": 1})
    summary, sim = run_scene(sc, tmp_path, progress=False)
    scene2, sim2, outputs, lg = checkpoint.load(tmp_path)
    assert sim2.t == sim.t and sim2.steps == sim.steps
    assert len(outputs["diagnostics"]) == 3 and len(outputs["series"]["particles"]) == 3
    s2, sim2 = run_scene(scene2, tmp_path, progress=False, sim=sim2, resume=(outputs, lg))
    assert s2["steps"] == summary["steps"]
    assert len(list((tmp_path / "particles").glob("*.vtp"))) == 3


def test_checkpoint_every_seconds_of_wall_time(tmp_path):
    sc = load_scene(DAM, {"numerics.resolution": 10.0, "numerics.t_end": 0.05, "output.checkpoint_seconds": 0.05})
    summary, _ = run_scene(sc, tmp_path, progress=False)
    assert summary["checkpoints_written"] >= 1 and (tmp_path / checkpoint.NAME).is_file()
    assert summary["scene"]["output"]["checkpoint_seconds"] == 0.05


def test_resume_bad_input(tmp_path, capsys):
    assert main(["run", "--resume", str(tmp_path)]) == 2
    assert "no checkpoint" in capsys.readouterr().err
    (tmp_path / checkpoint.NAME).write_bytes(b"not a zip file")
    assert main(["run", "--resume", str(tmp_path)]) == 2
    assert "cannot read checkpoint" in capsys.readouterr().err
    assert main(["run", str(DAM), "--resume", str(tmp_path)]) == 2
    assert "give no scene file" in capsys.readouterr().err
    assert not (tmp_path / "summary.json").exists()


def test_sigterm_stops_as_ctrl_c_does(tmp_path):
    """SIGTERM (timeout, scancel, docker stop): status "interrupted", summary.json and diagnostics.csv written,
    exit 143; it died with neither (a new user's, session 24)."""
    out = tmp_path / "run"
    p = subprocess.Popen(_cmd(str(DAM), *_sets(), "--set", "numerics.t_end=5.0", "--out", str(out)), cwd=REPO,
                         env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 300
    while not (out / "particles" / "particles_0002.vtp").exists() and p.poll() is None and time.monotonic() < deadline:
        time.sleep(0.01)
    p.send_signal(signal.SIGTERM)
    assert p.wait(timeout=60) == 143, p.stderr.read()[-2000:]
    assert "terminated (SIGTERM)" in p.stderr.read()
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted" and (out / "diagnostics.csv").exists()


def test_resume_refuses_a_checkpoint_beside_another_cases_run(tmp_path, capsys):
    """A checkpoint copied into the folder of another scene's run: resuming it mixed the two runs' files (a new
    user's, session 24); refused, exit 2, the folder untouched."""
    import shutil

    mine, other = tmp_path / "mine", tmp_path / "other"
    run_scene(load_scene(DAM, {"numerics.resolution": 10.0, "numerics.t_end": 0.004, "output.checkpoint_every": 2}),
              mine, progress=False)
    other.mkdir()
    (other / "summary.json").write_text(json.dumps({"case": "someone_elses", "status": "ok"}))
    shutil.copy(mine / checkpoint.NAME, other / checkpoint.NAME)
    before = sorted(p.name for p in other.iterdir())
    assert main(["run", "--resume", str(other)]) == 2
    assert "holds a run of case 'someone_elses'" in capsys.readouterr().err
    assert sorted(p.name for p in other.iterdir()) == before


def test_a_checkpoint_that_is_no_archive_says_so(tmp_path, capsys):
    """numpy's own words for it ("contains pickled (object) data ... load it unsafely") invited unpickling."""
    (tmp_path / checkpoint.NAME).write_text("hello\n")
    assert main(["run", "--resume", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "not a checkpoint (.npz) archive" in err and "pickle" not in err


def _same_run(ref, other):
    """Two run folders hold the same outputs, bit for bit: tables, .pvd, every particle file by id."""
    for name in ("diagnostics.csv", "series.csv", "particles.pvd"):
        assert (ref / name).read_bytes() == (other / name).read_bytes(), name
    names = sorted(p.name for p in (ref / "particles").iterdir())
    assert names == sorted(p.name for p in (other / "particles").iterdir())
    for n in names:
        a, b = _particles(ref / "particles" / n), _particles(other / "particles" / n)
        for k in a:
            assert np.array_equal(a[k], b[k]), (n, k)


def test_resume_to_a_later_t_end_is_the_uninterrupted_run(tmp_path, capsys):
    """`sph run --resume DIR --set numerics.t_end=T` runs a finished run on to T (OpenFOAM's raised endTime): the
    same outputs, diagnostics rows and particle files as a run to T, bit for bit; output.interval 0 keeps the first
    run's t_end / 50; the first run's last particle file, which files_every leaves out of the run to T, goes."""
    sets = ["numerics.resolution=10", "output.files_every=3", "output.checkpoint_every=40", "numerics.threads=1"]
    args = [a for s in sets for a in ("--set", s)]
    ref, cont = tmp_path / "ref", tmp_path / "cont"
    assert main(["run", str(DAM), *args, "--set", "numerics.t_end=0.04", "--set", "output.interval=0.0004",
                 "--out", str(ref), "--quiet"]) == 0
    assert main(["run", str(DAM), *args, "--set", "numerics.t_end=0.02", "--set", "output.interval=0.0", "--out",
                 str(cont), "--quiet"]) == 0
    assert (cont / "particles" / "particles_0050.vtp").exists()  # the last output, not a 3rd one
    capsys.readouterr()
    assert main(["run", "--resume", str(cont), "--set", "numerics.t_end=0.04", "--quiet"]) == 0
    assert "keeps the first run's 0.0004 s" in capsys.readouterr().err
    _same_run(ref, cont)
    s_ref, s_cont = (json.loads((d / "summary.json").read_text()) for d in (ref, cont))
    assert (s_cont["steps"], s_cont["t"], s_cont["metrics"]) == (s_ref["steps"], s_ref["t"], s_ref["metrics"])
    assert s_cont["overrides"]["numerics.t_end"] == 0.04 and s_cont["resumed"]["from_step"] > 0


def test_resume_past_max_steps(tmp_path):
    """A run stopped by numerics.max_steps goes on with --set numerics.max_steps=N: it ends as a run that had N."""
    sets = [a for s in SETS[:3] + ["output.checkpoint_every=20", "numerics.t_end=0.02", "numerics.threads=1"]
            for a in ("--set", s)]
    ref, cont = tmp_path / "ref", tmp_path / "cont"
    assert main(["run", str(DAM), *sets, "--out", str(ref), "--quiet"]) == 0
    assert main(["run", str(DAM), *sets, "--set", "numerics.max_steps=50", "--out", str(cont), "--quiet"]) == 3
    assert (cont / "last_good.vtp").exists()
    assert main(["run", "--resume", str(cont), "--set", "numerics.max_steps=10000000", "--quiet"]) == 0
    _same_run(ref, cont)
    assert not (cont / "last_good.vtp").exists()  # the stopped run's; this one ended ok


def test_resume_set_refuses_any_other_key(tmp_path, capsys):
    """--resume with --set of a key other than numerics.t_end / max_steps, or a t_end not after the checkpoint:
    exit 2 naming the key, the folder untouched."""
    run_scene(load_scene(DAM, {"numerics.resolution": 10.0, "numerics.t_end": 0.004, "output.checkpoint_every": 2}),
              tmp_path, progress=False)
    before = {p: p.stat().st_mtime_ns for p in tmp_path.rglob("*")}
    for s, words in (("physics.c0=20.0", "--set physics.c0: [physics] c0: --resume continues the scene"),
                     ("numerics.resolution=20", "may change only numerics.t_end and numerics.max_steps"),
                     ("numerics.t_end=0.001", "not after the checkpoint's t"),
                     ("numerics.t_end=-1.0", "--set numerics.t_end")):
        assert main(["run", "--resume", str(tmp_path), "--set", s]) == 2, s
        assert words in capsys.readouterr().err, s
    assert {p: p.stat().st_mtime_ns for p in tmp_path.rglob("*")} == before
