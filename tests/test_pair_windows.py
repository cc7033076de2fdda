"""The pair passes' x windows (sph/passes/pairs.py: _row_halfwidth, _window): between two sorts, with the
particles moved since and across periodic faces, the candidates of the half-stencil loop hold every pair
closer than H, each unordered pair once, in 2D and in 3D with y and z periodic."""
import sys
from pathlib import Path

import numpy as np
import pytest
from numba import njit
from scipy.spatial import cKDTree

sys.path.insert(0, str(Path(__file__).parent / "golden"))
from scenes import SCENES, jittered  # noqa: E402

from sph.integrate import Simulation  # noqa: E402
from sph.scene import scene_from_dict  # noqa: E402

# a 3D box periodic in y and z (walls on x), its particles fast enough to cross the periodic faces
BOX3D = {
    "case": {"name": "win_box3d", "dim": 3, "length_scale": 0.1},
    "fluid": {"nu": 1e-4},
    "geometry": {"domain_min": [0.0, 0.0, 0.0], "domain_max": [0.06, 0.06, 0.06], "periodic": [False, True, True],
                 "walls": ["x-", "x+"],
                 "fluid": [{"kind": "box", "min": [0.0, 0.0, 0.0], "max": [0.06, 0.06, 0.06]}]},
    "physics": {"eos": "tait", "c0": 15.0, "viscosity": "morris_1997", "body_force": [0.0, 2.0, -3.0]},
    "numerics": {"resolution": 20.0, "t_end": 1.0},  # 4 cells across each periodic axis
}
CASES = {"tank3d": SCENES["tank3d"], "drop": SCENES["drop"], "tank": SCENES["tank"], "box3d": BOX3D}


def _candidates(mod):
    """A function (pos, start, glo, gcell, ncell, L, H, wx) -> (i, j) of every candidate the pair passes'
    loop (sph/passes/loops.py: PAIR, CANDIDATES) evaluates, by the step module's own _pair_run."""
    pair_run, JR, NSCR, NFROW, NSX, DIM = mod._pair_run, mod.JR, mod.NSCR, mod.NFROW, mod.NSX, mod.DIM

    @njit
    def walk(pos, start, glo, gcell, ncell, L, H, wx, out):
        nx, ny = ncell[0], ncell[1]
        ws = np.zeros((1, NSCR), np.int64)
        n = 0
        px, py, pz = pos[0], pos[1], pos[DIM - 1]
        for c in range(start.shape[0] - 1):
            cx, cy, cz = c % nx, (c // nx) % ny, c // (nx * ny)
            ws[0, :] = 0
            for i in range(start[c], start[c + 1]):
                zi = pz[i] if DIM == 3 else 0.0
                for row in range(NFROW):
                    for sx in range(NSX):
                        pair_run(row, sx, i, c, cx, cy, cz, start, ncell, px[i], py[i], zi, glo, gcell, L, H, wx,
                                 px, ws, 0)
                        for j in range(ws[0, JR], ws[0, JR + 1]):
                            if out.shape[0] > 0:
                                out[n, 0] = i
                                out[n, 1] = j
                            n += 1
        return n

    def candidates(*args):
        n = walk(*args, np.zeros((0, 2), np.int64))
        out = np.zeros((n, 2), np.int64)
        walk(*args, out)
        return out

    return candidates


def _pairs_within(sim):
    """Unordered pairs (i < j) with |r_ij| < H, by a k-d tree (periodic axes wrapped into the box)."""
    G, dim = sim.cells.grid, sim.scene.dim
    p = sim.P.pos.T - G.lo[:dim]
    box = np.empty(dim)
    for k in range(dim):
        if G.periodic[k]:
            p[:, k] %= G.length[k]
            box[k] = G.length[k]
        else:
            p[:, k] -= p[:, k].min()
            box[k] = 10.0 * (p[:, k].max() + sim.cells.H)  # no wrap on this axis
    return cKDTree(p, boxsize=box).query_pairs(sim.cells.H, output_type="ndarray")


@pytest.mark.parametrize("name", list(CASES))
def test_the_windows_hold_every_pair_once(name):
    scene = scene_from_dict(CASES[name], name=name)
    P = jittered(scene)
    P.vel *= 10.0  # ~0.5 m/s: several particles cross a periodic face between two sorts
    sim = Simulation(scene, P)
    sim.initialise()
    cand = _candidates(sim.mod)
    checked = 0
    for _ in range(40):
        sim.step()
        if sim.cells.disp == 0.0:  # just sorted: the stale windows are the case to test
            continue
        G = sim.cells.grid
        c = cand(sim.P.pos, sim.cells.start, G.lo, G.cell, G.ncell, sim.prm[sim.mod.I_L:sim.mod.I_L + 3],
                 sim.cells.H, sim.cells.x_window())
        key = np.minimum(c[:, 0], c[:, 1]) * sim.P.n + np.maximum(c[:, 0], c[:, 1])
        ref = _pairs_within(sim)
        want = ref.min(axis=1) * sim.P.n + ref.max(axis=1)
        assert np.isin(want, key).all(), f"{np.count_nonzero(~np.isin(want, key))} pairs closer than H missed"
        u, counts = np.unique(key, return_counts=True)
        assert not np.isin(want, u[counts > 1]).any(), "a pair closer than H evaluated twice"
        checked += 1
    assert checked >= 10
