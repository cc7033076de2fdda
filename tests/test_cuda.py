"""The CUDA path (sph/cuda/, numerics.device = "cuda").

Without a GPU: the device kernels run in Numba's CUDA simulator (NUMBA_ENABLE_CUDASIM=1, set in a
subprocess: it must be set before numba imports) against the CPU path, step by step, on small scenes
(sph.cuda.selfcheck), and the scene check and `sph bench --device cuda` refuse "cuda" with the reason
(exit 2). With a GPU: the same comparison on the device itself. The simulator is slow (a Python thread
per CUDA thread): the scenes have tens of fluid particles beside their walls, and the 3D scene runs
30 steps, not 100 (100 take about 100 s more on one core).

In the simulator the CPU path runs as Python too (NUMBA_DISABLE_JIT=1): the same source that the compiled
passes are made from, without compiling a step module for each of the 7 scenes (on a 2-core host, from a
fresh cache, this file took 595 s with them compiled and ~180 s without; the device path differs from either
by ~1e-15). The compiled CPU path is checked elsewhere (test_golden.py against stored results,
test_time_loop.py its loop against the stage functions); on a GPU the comparison is against it.
"""
import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
HAVE_NUMBA_CUDA = importlib.util.find_spec("numba_cuda") is not None
needs_numba_cuda = pytest.mark.skipif(not HAVE_NUMBA_CUDA, reason="numba-cuda is not installed (it is in the dev "
                                      "extra): the CUDA path is NOT tested")
FIELDS = ("pos", "vel", "rho", "p", "acc", "drho", "dt")
TOL = 1e-10  # max_i |x_gpu - x_cpu| / max_i |x_cpu| per field (float64 round-off, grown over the steps)
# the simulator's subprocesses: one thread, the device kernels simulated, the CPU path as Python (module docstring)
SIMULATOR = {"NUMBA_NUM_THREADS": "1", "NUMBA_ENABLE_CUDASIM": "1", "NUMBA_DISABLE_JIT": "1"}


def _gpu():
    """Whether a real GPU is usable here (in a subprocess: this process may have the simulator off)."""
    if not HAVE_NUMBA_CUDA:
        return False
    code = "from sph.cuda import unavailable; import sys; sys.exit(unavailable() is not None)"
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_ENABLE_CUDASIM"}
    return subprocess.run([sys.executable, "-c", code], cwd=REPO, env=env).returncode == 0


GPU = _gpu()


def _selfcheck(*args, simulator=True):
    if simulator:
        env = {**os.environ, **SIMULATOR}
    else:
        env = {k: v for k, v in os.environ.items() if k not in ("NUMBA_ENABLE_CUDASIM", "NUMBA_DISABLE_JIT")}
        env["NUMBA_NUM_THREADS"] = "1"
    r = subprocess.run([sys.executable, "-m", "sph.cuda.selfcheck", *args], cwd=REPO, env=env,
                       capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr[-4000:]
    return json.loads(r.stdout.strip().splitlines()[-1])


def _assert_equal(res, steps):
    assert sorted(int(k) for k in res["results"]) == steps
    assert res["n"] > res["n_fluid"] > 0  # walls and fluid
    for step, row in res["results"].items():
        assert row["vel_max"] > 0.0 and row["acc_max"] > 0.0  # the state moved
        bad = {f: row[f] for f in FIELDS if not row[f] <= TOL}
        assert not bad, f"step {step}: device and CPU differ by {bad} (relative), > {TOL}"


@needs_numba_cuda
@pytest.mark.parametrize("dim,side,steps", [(2, 6, [1, 100]), (3, 3, [1, 30])], ids=["2d", "3d"])
def test_simulator_equals_cpu(dim, side, steps):
    """A block of fluid in a corner of walls with a free surface: gravity, Tait, Morris viscosity,
    fourtakas_2019, csf_lsq surface tension, Verlet; the device path equals the CPU path to 1e-10."""
    res = _selfcheck("--dim", str(dim), "--side", str(side), "--steps", ",".join(map(str, steps)))
    _assert_equal(res, steps)


@needs_numba_cuda
def test_simulator_equals_cpu_other_models():
    """The other models, two steps each in 2D (sph.cuda.selfcheck.VARIANTS): summation density with kdk,
    Mueller viscosity and the colour-field surface tension; antuono_2010 with the second-moment correction,
    shifting, CSF and the symplectic integrator; Espanol-Revenga viscosity, artificial viscosity,
    molteni_2009 with delta_eta, free slip, wall_suction "none" and the ideal-gas EOS; csf_lsq_balanced; a periodic channel with a
    body force, a moving floor and a rotating disc."""
    res = _selfcheck("--dim", "2", "--side", "4", "--steps", "1,2", "--variant", "all")
    for variant, r in res.items():
        _assert_equal(r, [1, 2])


RESUME = """
import json, sys
import numpy as np
from sph import checkpoint
from sph.cuda.selfcheck import tank
from sph.run import run_scene

def scene():
    s = tank(2, 4, "base", device="cuda")
    s.data["numerics"]["t_end"] = 24 * 1.3e-4
    s.data["output"].update(interval=8 * 1.3e-4, checkpoint_every=10, particles=True)
    return s

class Stop(Exception):
    pass

def stop(sim):
    if sim.steps == 15:
        raise Stop

out = sys.argv[1]
ref, sim_ref = run_scene(scene(), out + "/ref", progress=False)
try:
    run_scene(scene(), out + "/cut", progress=False, on_step=stop)
except Stop:
    pass
sc, sim, outputs, lg = checkpoint.load(out + "/cut")
res, sim2 = run_scene(sc, out + "/cut", progress=False, sim=sim, resume=(outputs, lg))
a, b = sim_ref.P, sim2.P
oa, ob = np.argsort(a.ids), np.argsort(b.ids)
same = {k: bool(np.array_equal(getattr(a, k)[..., oa], getattr(b, k)[..., ob])) for k in ("pos", "vel", "rho", "p")}
print(json.dumps({"status": [ref["status"], res["status"]], "steps": [ref["steps"], res["steps"]],
                  "type": type(sim2).__name__, "resumed_from": res["resumed"]["from_step"], "same": same}))
"""


@needs_numba_cuda
def test_simulator_run_scene_outputs_and_resume(tmp_path):
    """sph.run on the device path (simulator): the outputs of a CPU run, checkpoints, and a run stopped
    after its checkpoint at step 10 and resumed from it ends bit for bit where the uninterrupted one does."""
    r = subprocess.run([sys.executable, "-c", RESUME, str(tmp_path)], cwd=REPO, env={**os.environ, **SIMULATOR},
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-4000:]
    res = json.loads(r.stdout.strip().splitlines()[-1])
    assert res["type"] == "CudaSimulation" and res["status"] == ["ok", "ok"] and res["resumed_from"] == 10
    assert res["steps"][0] == res["steps"][1] and all(res["same"].values()), res
    ref = tmp_path / "ref"
    for f in ("summary.json", "diagnostics.csv", "particles.pvd", "checkpoint.npz"):
        assert (ref / f).is_file(), f
    assert len(list((ref / "particles").glob("*.vtp"))) == 4  # t = 0 and 3 intervals
    import pandas as pd

    cols = list(pd.read_csv(ref / "diagnostics.csv").columns)  # the CPU path's (dt_next were missing on the device)
    assert cols == ["t", "step", "dt", "dt_limit", "dt_next", "dt_next_limit", "ekin", "mass", "density_error", "umax",
                    "amax", "n_fluid", "n_wall", "momentum_x", "momentum_y"], cols


def _have_toolkit():
    """Whether NVVM and NVRTC load here (numba-cuda's compiler for a real GPU; no driver needed)."""
    if not HAVE_NUMBA_CUDA:
        return False
    code = ("from cuda.pathfinder import load_nvidia_dynamic_lib as f\n"
            "for lib in ('nvvm', 'nvrtc'):\n    f(lib)")
    return subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True).returncode == 0


@pytest.mark.skipif(not _have_toolkit(), reason="needs NVVM and NVRTC (pip install '.[cuda]'): the kernels are "
                    "NOT compiled for a real GPU here")
@pytest.mark.parametrize("args", [["--dim", "3"], ["--variant", "antuono_shift"], ["--variant", "periodic_channel"]],
                         ids=["3d", "antuono_shift", "periodic_channel"])  # the last: moving floor, rotating disc
def test_kernels_compile_to_ptx(args):
    """Every kernel of the scene's device step, typed and lowered for the CUDA target (the @njit model
    functions called from kernels included) and compiled by NVVM to PTX for sm_90, without a GPU."""
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_ENABLE_CUDASIM"}
    r = subprocess.run([sys.executable, "-m", "sph.cuda.ptxcheck", *args], cwd=REPO, env=env, capture_output=True,
                       text=True, timeout=900)
    assert r.returncode == 0, r.stdout[-4000:] + r.stderr[-2000:]
    assert "FAILED" not in r.stdout and " kernels compiled to PTX for sm_90" in r.stdout


def test_model_without_device_form_refused(monkeypatch):
    """A model the device step lacks (sph.cuda.DEVICE_MODELS) is refused by the scene check on "cuda",
    naming its key, before the GPU is looked for."""
    import sph.cuda
    from sph.scene import SceneError, load_scene

    monkeypatch.setitem(sph.cuda.DEVICE_MODELS, ("physics", "viscosity"), ("none",))
    with pytest.raises(SceneError, match=r"\[physics\] viscosity: 'morris_1997' has no CUDA form"):
        load_scene(REPO / "cases" / "dam_break_2d.toml", ['numerics.device="cuda"', 'physics.viscosity="morris_1997"'])


def test_device_models_are_registry_models():
    import sph.cuda
    from sph.models import names

    for (section, key), models in sph.cuda.DEVICE_MODELS.items():
        assert set(models) <= set(names(section, key)), (section, key)


def test_device_cuda_refused_without_gpu(tmp_path, capsys):
    """numerics.device = "cuda" where it cannot run: one line naming the key and why, exit 2, nothing written."""
    if GPU:
        pytest.skip("a CUDA GPU is usable here: nothing to refuse")
    from sph.cli import main

    out = tmp_path / "out"
    env_sim = os.environ.pop("NUMBA_ENABLE_CUDASIM", None)
    try:
        code = main(["run", str(REPO / "cases" / "dam_break_2d.toml"), "--set", 'numerics.device="cuda"',
                     "--out", str(out), "--quiet"])
    finally:
        if env_sim is not None:
            os.environ["NUMBA_ENABLE_CUDASIM"] = env_sim
    err = capsys.readouterr().err
    assert code == 2 and len(err.strip().splitlines()) == 1, err
    assert "[numerics] device" in err and "cannot run here" in err
    assert ("numba-cuda is not installed" in err) == (not HAVE_NUMBA_CUDA), err
    assert not out.exists()


def test_bench_cuda_refused_without_gpu():
    """`sph bench --device cuda` without a GPU says it cannot run and why, exit 2 (no traceback)."""
    if GPU:
        pytest.skip("a CUDA GPU is usable here: the bench runs (minutes), see sph/cuda/bench.py")
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_ENABLE_CUDASIM"}
    r = subprocess.run([sys.executable, "-m", "sph.cli", "bench", "--device", "cuda"], cwd=REPO, env=env,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2, r.stderr
    assert r.stderr.startswith("sph bench --device cuda: cannot run here: ") and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1, r.stderr


@pytest.mark.skipif(not GPU, reason="needs a CUDA GPU (none here): the device itself against the CPU path")
@pytest.mark.parametrize("dim,side", [(2, 20), (3, 8)], ids=["2d", "3d"])
def test_gpu_equals_cpu(dim, side):
    _assert_equal(_selfcheck("--dim", str(dim), "--side", str(side), "--steps", "1,100", simulator=False), [1, 100])
