"""The gathers' neighbour list (sph/passes/cells.py: build_list, _near): built at each sort, it holds every
neighbour until the next one, and the steps it gives are those of the cell search to the bit; a list too
short for its entries falls back to the cells and is lengthened (sph.cells.Cells.grow_list); where the
particles re-sort at every step the list is not built."""
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent / "golden"))
from scenes import SCENES, jittered  # noqa: E402

from sph.cells import LIST_IDLE, LIST_OFF, LIST_OK, LIST_STALE, PERMUTED  # noqa: E402
from sph.integrate import Simulation  # noqa: E402
from sph.scene import load_scene, scene_from_dict  # noqa: E402

STEPS = 150  # several sorts (checked below)
CASES = Path(__file__).parents[1] / "cases"
# a 2D drop (surface_forces, the golden scene: jittered particles), a 3D one (droplet_3d, coarse), and the
# Taylor-Green vortex (periodic in x and y: density_summation and viscosity_moment), at these resolutions
RESOLUTION = {"droplet_3d": 5.0, "taylor_green_2d": 15.0}
NAMES = ["drop", "droplet_3d", "taylor_green_2d"]


def _sims(name, k):
    if name in SCENES:
        scene = scene_from_dict(SCENES[name], name=name)
        P = jittered(scene)
    else:
        scene = load_scene(CASES / f"{name}.toml", {"numerics.resolution": RESOLUTION[name]})
        P = Simulation(scene).P
    sims = [Simulation(scene, P.copy()) for _ in range(k)]
    for s in sims:
        s.initialise()
    return sims


def _neighbours(sim, i):
    """The j != i with |r_ij| < H, by brute force (the minimum image on periodic axes)."""
    P, H = sim.P, sim.cells.H
    d = P.pos[:, i:i + 1] - P.pos
    G = sim.cells.grid
    for k in range(sim.scene.dim):
        if G.periodic[k]:
            d[k] -= G.length[k] * np.round(d[k] / G.length[k])
    r2 = (d * d).sum(axis=0)
    return set(np.flatnonzero(r2 < H * H)) - {i}


def _assert_same_state(a, b):
    """The particles' arrays, p, acc and drho of two runs are equal to the bit."""
    for k in PERMUTED + ("p", "acc", "drho"):
        x, y = (getattr(s.P, k) if hasattr(s.P, k) else getattr(s, k) for s in (a, b))
        assert np.array_equal(x, y), k


@pytest.mark.parametrize("name", NAMES)
def test_the_list_holds_every_neighbour_between_sorts(name):
    (sim,) = _sims(name, 1)
    b = sim.cells._buf
    seen = 0
    for _ in range(STEPS):
        sim.step()
        if b["nbf"][0] != LIST_OK:
            continue
        seen += 1
        for i in np.flatnonzero(sim.P.fl > 0.0)[::7]:
            listed = set(b["nbl"][b["nbs"][i]:b["nbs"][i + 1]].tolist())
            assert _neighbours(sim, i) <= listed, i
    assert seen > STEPS // 2


@pytest.mark.parametrize("name", NAMES)
def test_list_and_cells_take_the_same_steps(name):
    """One run with the list, one searching the cells (LIST_OFF), one whose list starts too short (one entry)."""
    listed, cells, short = _sims(name, 3)
    cells.cells._buf["nbf"][0] = LIST_OFF
    short.cells._buf["nbl"] = np.empty(1, dtype=np.int32)
    short.cells._buf["nbf"][0] = LIST_STALE
    for s in (listed, cells, short):  # two calls: `short` searches the cells in the first, grows after it
        s.stepper.advance(STEPS // 2, 2**62)
        s.stepper.advance(STEPS - STEPS // 2, 2**62)
    assert listed.sorts >= 3
    assert listed.cells._buf["nbf"][0] == LIST_OK and short.cells._buf["nbf"][0] == LIST_OK
    assert short.cells._buf["nbl"].shape[0] > 1
    for other in (cells, short):
        _assert_same_state(listed, other)
        assert (listed.t, listed.steps, listed.sorts) == (other.t, other.steps, other.sorts)


def test_a_sort_at_every_step_leaves_the_list_idle():
    """Where the particles re-sort at every step a build would cost more than it saves: the gathers search
    the cells (LIST_IDLE), with the same result as a run without the list."""
    listed, cells = _sims("drop", 2)
    cells.cells._buf["nbf"][0] = LIST_OFF
    for s in (listed, cells):
        s.cells.resort_always = True
        s.stepper.advance(20, 2**62)
    assert listed.cells._buf["nbf"][0] == LIST_IDLE
    _assert_same_state(listed, cells)
