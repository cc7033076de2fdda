"""The loops of the passes, each written once: `loop_pass` expands one with a pass's pieces into source
text for the scene's step (sph.scheme).

PAIR, the pair-symmetric passes (pair_rates.py, colour_pairs.py): strips of whole cell rows (sph.neighbours.strips), even ones in parallel, then odd ones, so two
strips of one phase never write to the same particle (a pair writes to i's row and the next); each cell
of a strip, each particle i of the cell, the half stencil of i in contiguous runs (sph/passes/pairs.py:
_frun, _window) and the candidates j of each run, with r_ij, |r_ij|, q = |r_ij|/H and F_ij = W'/r
(0 beyond the support, so the inner loop has no branch and vectorises).

GATHER, the per-particle passes (density_summation.py, surface_forces.py, density_gradient.py,
viscosity_moment.py): NCHUNK
blocks of particles in parallel, each with its own neighbour buffer and x windows; the neighbours come from
the list built after the last sort, or from the cells while it is not built (sph/passes/cells.py: _near,
build_list, _hits).

Markers in the text: a line `# @name` takes the piece `name` of the pass; `# @candidates RUN: piece` takes
the candidate loop over the runs RUN (RUNS: "window", the x windows of the pair passes, with r, q and
F_ij; "all", the whole runs, r_ij only) with `piece` as its body.
"""
import re

PAIR = '''
@njit(cache=True, parallel=True, fastmath=PAIR_MATH)
def NAME(ARGS):
    DOC
    H = prm[I_H]
    iH = 1.0 / H
    L = prm[I_L:I_L + 3]
    cg = SG / H ** (DIM + 1)
    nx = ncell[0]
    ny = ncell[1]
    ns = strips.shape[0] - 1
    # @views
    # @setup
    # per strip: x windows and the current run (_frun, _window); zeroed in a serial loop, as np.zeros here
    # would be a parallel region of its own at each call (Numba makes it a parfor; NUMBA_DEBUG_ARRAY_OPT_STATS=1)
    scratch = np.empty((ns, NSCR), dtype=np.int64)
    for s_ in range(ns):
        for k_ in range(NSCR):
            scratch[s_, k_] = 0
    # strips handed out one at a time on several threads (Numba's default gives each thread an equal share of
    # them, in order: with the fluid in the bottom rows the first thread had every fluid strip), the default on
    # one (a call of the loop's body per strip costs: dam_break_2d at a/dx 20, 148 -> 140 us); the sums do not
    # change, as a phase's strips write to disjoint particles
    chunk = chunksize(1 if threads() > 1 else 0)
    for phase in range(2):
        for s2 in prange((ns - phase + 1) // 2):
            s = 2 * s2 + phase
            for c in range(strips[s], strips[s + 1]):
                if start[c + 1] == start[c]:
                    continue
                cx = c % nx
                cy = (c // nx) % ny
                cz = c // (nx * ny) if DIM == 3 else 0
                # @cell
                for k in range(2 * NFROW):
                    scratch[s, k] = 0
                for i in range(start[c], start[c + 1]):
                    xi = px[i]
                    yi = py[i]
                    zi = pz[i] if DIM == 3 else 0.0
                    # @i
                    # @candidates window: pair
                    # @i_end
    chunksize(chunk)
'''

GATHER = '''
@njit(cache=True, parallel=True, fastmath=PAIR_MATH)
def NAME(ARGS):
    DOC
    H = prm[I_H]
    H2 = H * H
    L = prm[I_L:I_L + 3]
    # @setup
    n = rho.shape[0]
    for t in prange(min(NCHUNK, n)):
        buf = np.empty(cap, dtype=np.int64)
        ws = np.full(2 * NROW + 1, -1, dtype=np.int64)  # _hits' x windows
        i0, i1 = _block(t, n)
        for i in range(i0, i1):
            # @i
'''
LOOPS = {"pair": PAIR, "gather": GATHER}

CANDIDATES = '''
for row in range(NFROW):
    for sx in range(NSX):
        RUN
        j0 = scratch[s, JR]
        j1 = scratch[s, JR + 1]
        LOOP
'''
SEPARATION = '''
dx = min_image(xi - px[j], L[0], PX)
dy = min_image(yi - py[j], L[1], PY)
dz = 0.0
if DIM == 3:
    dz = min_image(zi - pz[j], L[2], PZ)
r2 = dx * dx + dy * dy + dz * dz
'''
# run kinds: (the run, the candidate loop with its body). "window": the x windows of the pair passes,
# every candidate with F_ij (0 beyond the support); "all": the whole runs, the body tests |r_ij| < H itself.
RUNS = {
    "window": ("_pair_run(row, sx, i, c, cx, cy, cz, start, ncell, xi, yi, zi, glo, gcell, L, H, wx, px, scratch, s)", '''
for jj in range(j1 - j0):
    # an unsigned index: no negative-index wrap, so the loads and the updates
    # of j are contiguous and the loop vectorises
    j = np.uint64(j0) + np.uint64(jj)
    # @separation
    r = math.sqrt(r2)
    q = r * iH
    F = _grad_masked(r, q, cg, H)
    # @pair
'''),
    "all": ("_frun(row, sx, i, c, cx, cy, cz, start, ncell, scratch, s)", '''
for j in range(j0, j1):
    # @separation
    # @pair
'''),
}
_MARKER = re.compile(r"^(\s*)# @(\w+)(?: (\w+): (\w+))?$")


def _indent(text, pad):
    return "\n".join(pad + line if line.strip() else "" for line in text.strip("\n").split("\n"))


def expand(text, pieces):
    """`text` with every marker line replaced by its piece (indented to the marker), recursively."""
    out = []
    for line in text.split("\n"):
        m = _MARKER.match(line)
        if m is None:
            out.append(line)
            continue
        pad, name, run, body = m.groups()
        if name == "candidates":
            call, loop = RUNS[run]
            text = CANDIDATES.replace("RUN", call).replace("LOOP", "# @loop")
            sub = expand(text, dict(pieces, loop=loop, separation=SEPARATION, pair=pieces[body]))
        else:
            sub = expand(pieces.get(name, ""), pieces)
        if sub.strip():
            out.append(_indent(sub, pad))
    return "\n".join(out)


def _views(views):
    """`x = a[0]`, `y = a[1]`, `z = a[DIM - 1]` for each (x, y, z, a): the components of (dim, n) arrays."""
    rows = [("px", "py", "pz", "pos")] + list(views)
    return "\n".join(f"{x} = {a}[0]\n{y} = {a}[1]\n{z} = {a}[DIM - 1]" for x, y, z, a in rows)


def loop_pass(name, pieces):
    """Source of the pass `name` from its pieces: loop ("pair" or "gather"), args, doc (a docstring),
    views (pair: component names of (dim, n) arrays, besides px, py, pz of pos), setup, i, and for a pair
    pass pair and i_end."""
    doc = _indent('"""' + pieces["doc"].strip("\n") + '"""', "    ").lstrip()
    head = LOOPS[pieces["loop"]].replace("NAME", name).replace("ARGS", pieces["args"]).replace("DOC", doc)
    views = _views(pieces.get("views", ())) if pieces["loop"] == "pair" else ""
    return expand(head, dict(pieces, views=views))


def fuse(first, second, rename):
    """The pieces of one pair pass that evaluates two passes' pairs in one loop: `first`'s, then `second`'s
    with the variables `rename` renamed (c_ prefixed) where the two would clash, and second's outputs as
    arguments after first's. The candidates, r_ij, q and F_ij are found once for both."""
    pat = re.compile(r"\b(" + "|".join(rename) + r")\b")
    own = [a.strip() for a in first["args"].split(",")]
    extra = [a.strip() for a in second["args"].split(",") if a.strip() not in own]
    out = dict(first, args=", ".join(own + extra), views=tuple(first.get("views", ())) + tuple(second.get("views", ())),
               doc=first["doc"] + "\nWith, in the same loop (sph.passes.loops.fuse):\n" + second["doc"])
    for k in ("setup", "i", "pair", "i_end"):
        out[k] = first.get(k, "") + "\n" + pat.sub(r"c_\1", second.get(k, ""))
    return out
