"""The cell list of a run: the grid, the sort of the particles by cell, and when to sort again.

Cells are (1 + SKIN) H wide (H: the kernel's support radius), so the cells built at one sort stay valid
until some particle has moved SKIN H / 2: a pair closer than H now was closer than (1 + SKIN) H then
(Verlet's skin, as in a Verlet neighbour list). Until then the pair passes widen their x windows by twice
the largest displacement since the sort (`x_window`), and the particles are re-sorted only when it
reaches half the margin, typically every few steps (the count is `sorts`).

A sort is a stable counting sort by cell, then by x within each cell (sph.neighbours), into a spare set
of the state arrays, copied back (the arrays keep their identity: the compiled time loop of
sph/passes/time_loop.py holds them and sorts with the same `sort_in_place`; no allocation per sort).
The gather passes take their neighbours from a list built after each sort within the same skin (nbs, nbl,
nbf: sph/passes/cells.py, build_list), lengthened here when it was short (`grow_list`).
"""
import math

import numpy as np
from numba import njit, prange

from . import neighbours as nb
from .neighbours import SKIN
from .state import extended_box

NCHUNK = 64  # blocks of the displacement reduction (a fixed number, whatever the threads)
# the particle state a sort permutes, in the order of sph.neighbours.permute_state; p, acc, drho, nhat,
# nmag, shift are outputs that an evaluation rewrites for every particle
PERMUTED = ("pos", "vel", "vel_prev", "rho", "rho_prev", "mass", "tag", "fl", "ids")
POS, FL = PERMUTED.index("pos"), PERMUTED.index("fl")
# states of the gathers' neighbour list, nbf[0] (sph/passes/cells.py: build_list)
LIST_STALE, LIST_OK, LIST_SHORT, LIST_OFF, LIST_IDLE = 0.0, 1.0, 2.0, 3.0, 4.0
# the list is built after a sort only when the cells of the last sort served this many evaluations: a build
# costs two searches, so where the particles re-sort at (nearly) every step the cells serve the gathers
# (measured, a sort at every step, one thread: droplet_3d at R/dx 10 9.4-9.9 ms per step with the cells,
# 16.0-16.5 with a list built each time; cavity_2d at 50 1.56-1.59 against 2.00-2.12 ms)
LIST_MIN_EVALS = 4
LIST_GUESS = {2: 32, 3: 112}  # entries per particle it starts with: ~1.25 x the neighbours within 1.1 H at h/dx 1.3


@njit(cache=True)
def _max_disp2(pos, pos_ref, fl, length, periodic, i0, i1):
    m = 0.0
    for i in range(i0, i1):
        if fl[i] > 0.0:
            s = 0.0
            for k in range(pos.shape[0]):
                d = nb.min_image(pos[k, i] - pos_ref[k, i], length[k], periodic[k])
                s += d * d
            m = max(m, s)
    return m


@njit(cache=True, parallel=True)
def max_displacement(pos, pos_ref, fl, length, periodic):
    """max over fluid particles of |x - x_ref| (minimum image on periodic axes): how far any particle
    moved since the cells were built. (The block loop is a separate function: the same loops inside
    the prange body hit Numba's "unexpected cycle in lookup()" for some argument layouts, numba#10132.)"""
    n = pos.shape[1]
    nc = max(min(NCHUNK, n), 1)
    d2 = np.empty(nc)  # and a serial loop after: one parallel region (sph.guards._reductions)
    for t in prange(nc):
        d2[t] = _max_disp2(pos, pos_ref, fl, length, periodic, t * n // nc, (t + 1) * n // nc)
    m = d2[0]
    for t in range(1, nc):  # NaN kept, as np.max keeps it
        if d2[t] > m or math.isnan(d2[t]):
            m = d2[t]
    return math.sqrt(m)


@njit(cache=True)
def sort_in_place(state, spare, keys, fresh, glo, gcell, gncell, glength, gperiodic, cid, order, start, fstart,
                  fill, strips_out, pos_ref, fidx, nbf, periodic_slow):
    """Reorder the state (a tuple of the arrays named in PERMUTED) by cell, in place: stable counting sort,
    then by x within each cell, of `keys` (the positions, or with fresh False a restored checkpoint's
    reference positions); permuted into `spare` and copied back, so the arrays keep their identity (the
    compiled time loop holds them). Fills start, fstart, strips_out, pos_ref (the sorted keys), fidx (the
    fluid particles in order: those of cells [k0, k1) are fidx[fstart[k0]:fstart[k1]]), marks the gathers'
    neighbour list stale, or idle when the last cells served fewer than LIST_MIN_EVALS evaluations (nbf,
    sph/passes/cells.py: build_list); returns
    (the largest number of particles in a cell, the displacement since pos_ref: 0 when fresh)."""
    pos, fl = state[POS], state[FL]
    nb.cell_ids_into(keys, glo, gcell, gncell, cid)
    most = nb.counting_sort_into(cid, fl, start, fstart, fill, order)
    nb.sort_cells_by_x(order, start, keys)
    ref = keys[:, order]  # a copy (keys may be pos_ref itself)
    nb.permute_state(order, *state, *spare)
    _copy_back(*state, *spare)
    strips_out[:] = nb.strips(start, gncell, pos.shape[0], periodic_slow, nb.N_STRIPS)
    pos_ref[:] = ref
    m = 0
    for i in range(fl.shape[0]):
        if fl[i] > 0.0:
            fidx[m] = i
            m += 1
    if nbf[0] != LIST_OFF:
        nbf[0] = LIST_STALE if nbf[3] >= LIST_MIN_EVALS else LIST_IDLE
        nbf[3] = 0.0
    disp = 0.0 if fresh else max_displacement(pos, pos_ref, fl, glength, gperiodic)
    return most, disp


@njit(cache=True, parallel=True)
def _copy_back(pos, vel, vel_prev, rho, rho_prev, mass, tag, fl, ids,
               pos2, vel2, vel_prev2, rho2, rho_prev2, mass2, tag2, fl2, ids2):
    """x[..., i] = x2[..., i] for every array of the state. (The arrays as arguments: unpacked from
    tuples inside this function, the parallel loop left the 1D arrays unwritten: Numba 0.68.1.)"""
    dim, n = pos.shape
    for i in prange(n):
        for k in range(dim):
            pos[k, i] = pos2[k, i]
            vel[k, i] = vel2[k, i]
            vel_prev[k, i] = vel_prev2[k, i]
        rho[i] = rho2[i]
        rho_prev[i] = rho_prev2[i]
        mass[i] = mass2[i]
        tag[i] = tag2[i]
        fl[i] = fl2[i]
        ids[i] = ids2[i]


class Cells:
    """The grid over the scene's extended box (walls included) with cells of (1 + SKIN) H, and the
    particles' cell order: `start` (cell starts, None before the first sort), `fstart` (prefix count
    of fluid particles per cell), `strips` (of the pair-symmetric passes), `cap` (a bound on the
    neighbours of a particle), `pos_ref` (positions at the last sort), `disp` (max displacement since)."""

    def __init__(self, scene, H):
        self.dim = scene.dim
        self.H = H
        elo, ehi = extended_box(scene)
        self.grid = G = nb.make_grid(elo, ehi, H * (1.0 + SKIN), scene["geometry"]["periodic"], self.dim)
        # how far the cells let a particle move before a re-sort: an axis of one cell (no periodic
        # neighbour) holds every pair whatever the motion
        spans = [G.cell[k] for k in range(self.dim) if G.ncell[k] > 1]
        self.margin = min(spans) - H if spans else math.inf
        self.pos_ref = None  # positions at the last sort
        self.disp = 0.0      # max displacement since then
        self.sorts = 0
        self.resort_always = False  # sort every step anyway (sph.bench: the cost of sorting)
        self.start = None
        self._buf = None

    def _buffers(self, state):
        """Work arrays of sort(), allocated once (again if the state arrays change shape): the spare copy
        of the state, the arrays of the counting sort, the cells and the reference positions."""
        b = self._buf
        if b is not None and all(s.shape == t.shape and s.dtype == t.dtype for s, t in zip(state, b["spare"])):
            return b
        n, nc = state[POS].shape[1], self.grid.n_cells
        G = self.grid
        ns = nb.strips(np.zeros(nc + 1, dtype=np.int64), G.ncell, self.dim, bool(G.periodic[self.dim - 1]),
                       nb.N_STRIPS).shape[0]
        b = {"spare": tuple(np.empty_like(a) for a in state), "cid": np.empty(n, dtype=np.int64),
             "order": np.empty(n, dtype=np.int64), "start": np.zeros(nc + 1, dtype=np.int64),
             "fstart": np.zeros(nc + 1, dtype=np.int64), "fill": np.zeros(nc + 1, dtype=np.int64),
             "strips": np.zeros(ns, dtype=np.int64), "pos_ref": np.empty_like(state[POS]),
             "fidx": np.zeros(n, dtype=np.int64), "nbs": np.zeros(n + 1, dtype=np.int64),
             "nbl": np.empty(n * LIST_GUESS[self.dim], dtype=np.int32),
             "nbf": np.array([LIST_STALE, self.H + self.margin, 0.0, LIST_MIN_EVALS])}
        if not math.isfinite(self.margin):  # every axis one cell: the cells hold every pair, no list
            b["nbf"][0] = LIST_OFF
        self._buf = b
        return b

    def grow_list(self):
        """Lengthen the gathers' neighbour list when its last build found it too short (it is then built
        again at the next evaluation; until then the gathers search the cells, with the same result)."""
        b = self._buf
        if b is not None and b["nbf"][2] > b["nbl"].shape[0]:
            b["nbl"] = np.empty(int(1.25 * b["nbf"][2]) + 1024, dtype=np.int32)
            if b["nbf"][0] == LIST_SHORT:
                b["nbf"][0] = LIST_STALE

    def arrays(self, state):
        """(spare, cid, order, start, fstart, fill, strips, pos_ref, fidx, nbs, nbl, nbf): what sort_in_place
        fills, and the gathers' neighbour list, for the compiled time loop."""
        b = self._buffers(state)
        return tuple(b[k] for k in ("spare", "cid", "order", "start", "fstart", "fill", "strips", "pos_ref", "fidx",
                                    "nbs", "nbl", "nbf"))

    def sort(self, state, keys=None):
        """Reorder the state (the arrays named in PERMUTED) by cell, in place (sort_in_place), and return
        it. The sorted positions become the reference of the displacement.

        keys: positions to sort by (default the state's); a restored checkpoint passes its reference
        positions, which rebuilds the cells of the interrupted run without reordering."""
        G = self.grid
        state = tuple(state)
        spare, cid, order, start, fstart, fill, strips, pos_ref, fidx, nbs, nbl, nbf = self.arrays(state)
        fresh = keys is None
        keys = state[POS] if fresh else np.ascontiguousarray(keys)
        most, self.disp = sort_in_place(state, spare, keys, fresh, G.lo, G.cell, G.ncell, G.length, G.periodic,
                                        cid, order, start, fstart, fill, strips, pos_ref, fidx, nbf,
                                        bool(G.periodic[self.dim - 1]))
        self.cap = max(1, (27 if self.dim == 3 else 9) * most)
        self.start, self.fstart, self.strips, self.pos_ref = start, fstart, strips, pos_ref
        self.sorts += 1
        return state

    def due(self, pos, fl, disp=None):
        """Whether to sort now: when there are no cells yet, or some particle moved (1 + SKIN) H - H over 2
        since the last sort; otherwise the cells stay and the displacement is recorded (the pair passes
        widen their x windows by twice it). disp: that displacement if known (the Verlet step measures it)."""
        if self.start is None:
            return True
        G = self.grid
        self.disp = max_displacement(pos, self.pos_ref, fl, G.length, G.periodic) if disp is None else disp
        return self.resort_always or 2.0 * self.disp >= self.margin

    def x_window(self):
        """Half-width of the pair passes' x windows (sph.step_template._window): H + 2 (max displacement
        since the last sort)."""
        return self.H + 2.0 * self.disp
