"""The solver's numbers do not move under restructuring or speed work: one evaluation and STEPS steps of five small
scenes (tests/golden/scenes.py) give the same acc, drho, p, rho, pos, vel (and colour normals, shift) as the
golden arrays tests/golden/*.npz, to 1e-12 of each field's magnitude, particle by particle (matched by id), and
dt to the same 1e-12 (not to the bit: dt follows max |a|, a maximum over sums that the pair loops add in a
reassociated order (PAIR_MATH), which the code Numba generates for the host's CPU may change; on session 13's
host, an AMD EPYC with AVX2 and no AVX-512, step 2's dt was 1 ulp from the golden one, 1.0074055034499133e-4
against ...131e-4, the fields within tolerance); the wall particles' p, rho and ghost velocity are checked on
their own scale, so a wall error is not hidden by the fluid's. The arrays were made from the frozen
pre-optimisation solver (tests/golden/make_golden.py says how, and when to regenerate them).
"""
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

GOLDEN = Path(__file__).parent / "golden"
sys.path.insert(0, str(GOLDEN))
from scenes import SCENES, STEPS, fields  # noqa: E402

from sph.integrate import Simulation  # noqa: E402
from sph.scene import scene_from_dict  # noqa: E402
from sph.state import Particles  # noqa: E402

RTOL = 1e-12


def _load(name):
    with np.load(GOLDEN / f"{name}.npz", allow_pickle=False) as z:
        return {k: z[k] for k in z.files}


def _close(what, new, ref, mask=None):
    if mask is not None:
        new, ref = new[..., mask], ref[..., mask]
    assert new.shape == ref.shape, f"{what}: shape {new.shape} != golden {ref.shape}"
    if ref.size == 0:
        return
    scale = max(float(np.max(np.abs(ref))), 1e-300)
    err = float(np.max(np.abs(new - ref)))
    assert err <= RTOL * scale, f"{what}: max |new - golden| = {err:.3g}, |golden| max = {scale:.3g}"


def _compare(sim, gold, stage):
    got = fields(sim)
    assert np.array_equal(np.sort(sim.P.ids), np.sort(gold["input_ids"]))
    order = np.argsort(gold["input_ids"])
    wall = gold["input_fl"][order] == 0.0
    names = [k[len(stage) + 1:] for k in gold if k.startswith(stage + "_") and not k.endswith("_dt")]
    assert set(names) == set(got), f"{stage}: fields {sorted(got)} != golden {sorted(names)}"
    for k in names:
        _close(f"{stage} {k}", got[k], gold[f"{stage}_{k}"])
    if wall.any():
        for k in ("p", "rho", "vel"):
            _close(f"{stage} wall {k}", got[k], gold[f"{stage}_{k}"], wall)


def _simulation(name, gold):
    scene = scene_from_dict(SCENES[name], name=name)
    P = Particles(**{k[len("input_"):]: v.copy() for k, v in gold.items() if k.startswith("input_")})
    return Simulation(scene, P)


@pytest.mark.parametrize("name", list(SCENES))
def test_same_numbers_as_golden(name):
    gold = _load(name)
    sim = _simulation(name, gold)
    sim.initialise()
    _compare(sim, gold, "evaluate")
    for s in range(1, STEPS + 1):
        sim.step()
        ref = float(gold[f"step{s}_dt"])
        assert abs(sim.dt - ref) <= RTOL * ref, f"step {s}: dt {sim.dt!r} != golden {ref!r}"
        _compare(sim, gold, f"step{s}")


@pytest.mark.parametrize("threads", [1, 2])
def test_threads_do_not_change_numbers(threads):
    """The pair pass works on strips that depend on the particles only, never on the thread count."""
    import numba

    gold = _load("tank_morris")
    old = numba.get_num_threads()
    numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
    try:
        sim = _simulation("tank_morris", gold)
        sim.initialise()
        sim.step()
    finally:
        numba.set_num_threads(old)
    _compare(sim, gold, "step1")


def test_python_path_gives_the_golden_numbers():
    """Run as Python (NUMBA_DISABLE_JIT=1, in a subprocess: it must be set before numba imports), the same
    passes give the golden numbers too, to the same 1e-12: tests/test_cuda.py checks the device kernels in
    the CUDA simulator against this Python path of the CPU solver. The 2D scenes only: tank3d takes ~50 s as
    Python."""
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1"}
    r = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-k", "not tank3d",
                        f"{__file__}::test_same_numbers_as_golden"], cwd=Path(__file__).parents[1], env=env,
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout[-4000:] + r.stderr[-2000:]
    assert f"{sum(name != 'tank3d' for name in SCENES)} passed" in r.stdout, r.stdout[-2000:]
