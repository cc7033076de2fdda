"""Particle state as a structure of arrays, float64, the same for 2D and 3D.

`pos` and `vel` are (dim, N) arrays (one contiguous row per component), scalars are (N,) arrays.
`tag` is FLUID or WALL; `fl` is 1.0 for fluid and 0.0 for wall, so pair loops can mask wall terms
without branching. `ids` are the particles' original indices, kept through every reordering.
"""
import os
from dataclasses import dataclass, fields

import numpy as np

from . import ring_packing
from .initial import density_from_pressure, read_particle_file, taylor_green
from .scene import wall_layer_count
from .shapes import bounds, inside_mesh, inside_polygon, read_mesh

FLUID, WALL = 0, 1


@dataclass
class Particles:
    pos: np.ndarray
    vel: np.ndarray
    rho: np.ndarray
    p: np.ndarray
    mass: np.ndarray
    tag: np.ndarray
    fl: np.ndarray
    ids: np.ndarray

    @property
    def n(self):
        return self.rho.shape[0]

    @property
    def dim(self):
        return self.pos.shape[0]

    @property
    def n_fluid(self):
        return int((self.tag == FLUID).sum())

    def arrays(self):
        return {f.name: getattr(self, f.name) for f in fields(self)}

    def copy(self):
        return Particles(**{k: v.copy() for k, v in self.arrays().items()})


def lattice(lo, hi, dx):
    """Cell-centred lattice points lo + (i + 1/2) dx inside the box [lo, hi], as a (dim, n) array."""
    axes = [lo[k] + (np.arange(int(np.floor((hi[k] - lo[k]) / dx + 1e-9))) + 0.5) * dx
            for k in range(len(lo))]
    mesh = np.meshgrid(*axes, indexing="ij")
    return np.stack([m.ravel() for m in mesh])


def wall_thickness(scene):
    """Wall layers (at least one kernel support) times dx."""
    return wall_layer_count(scene["geometry"]["wall_layers"], scene.H, scene.dx) * scene.dx


def extended_box(scene, t=None):
    """The domain grown by t (default the wall thickness) on each wall face."""
    g = scene["geometry"]
    lo, hi = np.array(g["domain_min"]), np.array(g["domain_max"])
    t = wall_thickness(scene) if t is None else t
    for face in g["walls"]:
        k = "xyz".index(face[0])
        if face[1] == "-":
            lo[k] -= t
        else:
            hi[k] += t
    return lo, hi


def _refuse_overlap(fp, block_pts, dx, path):
    """initial.file beside fluid blocks: refused where a file particle lies within dx/2 of a block's (the
    two would start on top of each other); blocks elsewhere in the domain are fine."""
    if block_pts.shape[1] == 0 or fp.shape[1] == 0:
        return
    from scipy.spatial import cKDTree

    d, _ = cKDTree(block_pts.T).query(fp.T, distance_upper_bound=0.5 * dx)
    n = int(np.isfinite(d).sum())
    if n:
        raise ValueError(f"[initial] file: {n} of the {fp.shape[1]} particles of {path} lie within dx/2 of the "
                         f"particles of the geometry.fluid blocks; give that fluid by the file or by blocks, not both")


def _refuse_in_obstacles(fp, rows, obstacles, path):
    """initial.file: refused where a file particle lies on an obstacle's wall side (inside its shape; outside it
    with inside = false), where blocks place no fluid: it would start inside the wall, on its particles."""
    for i, b in enumerate(obstacles):
        solid = (ring_packing.in_ring_obstacle(fp, [b]) if ring_packing.is_rings(b)
                 else _inside_block(fp, b) == b.get("inside", True))
        if solid.any():
            raise ValueError(f"[initial] file: {int(solid.sum())} of the {fp.shape[1]} particles of {path} lie in "
                             f"geometry.obstacles[{i}] ({b['kind']}; first at row {int(rows[solid.argmax()])}), "
                             "inside its wall: leave them out of the file")


def _inside_block(pts, block):
    if block["kind"] == "box":
        lo, hi = np.array(block["min"])[:, None], np.array(block["max"])[:, None]
        return np.all((pts >= lo) & (pts <= hi), axis=0)
    if block["kind"] == "polygon":
        return inside_polygon(pts, block["vertices"])
    if block["kind"] == "mesh":
        return inside_mesh(pts, read_mesh(block["file"]))
    if block["kind"] == "polar":
        d = pts - np.array(block["center"])[:, None]
        r = np.sqrt((d**2).sum(axis=0))
        return r <= block["radius"] * polar_stretch(block, d)
    if block["kind"] == "annulus":
        r = np.sqrt(((pts - np.array(block["center"])[:, None]) ** 2).sum(axis=0))
        return (r >= block["radii"][0]) & (r <= block["radii"][1])
    c, s = np.array(block["center"])[:, None], np.array(block["semi_axes"])[:, None]
    return (((pts - c) / s) ** 2).sum(axis=0) <= 1.0


def _corners(block):
    """Two opposite corners of a block's bounding box."""
    if block["kind"] == "box":
        return [np.array(block["min"]), np.array(block["max"])]
    if block["kind"] in ("polygon", "mesh"):
        return list(bounds(block))
    c = np.array(block["center"])
    if block["kind"] == "annulus":
        return [c - block["radii"][1], c + block["radii"][1]]
    r = np.array(block["semi_axes"]) if block["kind"] == "ellipse" else block["radius"] * (1 + abs(block["amplitude"]))
    return [c - r, c + r]


def _obstacle_error(scene, i, msg):
    """The SceneError of geometry.obstacles[i], blamed on its --set when one gave the obstacles."""
    from .scene import SceneError, _blame

    return SceneError(_blame("geometry", f"obstacles[{i}]", scene.overrides, scene.path), "geometry",
                      f"obstacles[{i}]", msg)


def _check_obstacle_extent(scene, lo, hi):
    """SceneError for an obstacle that reaches across the boundary of a periodic axis: its lattice points
    beyond the domain are not wrapped round to its other side (its image there would be fluid). A box that
    spans the whole axis (a conveyor belt, sph.moving_obstacles) is its own image and is allowed."""
    per = list(scene["geometry"]["periodic"]) + [False] * 3
    for i, b in enumerate(scene["geometry"]["obstacles"]):
        a, c = _corners(b)
        for k in range(scene.dim):
            if not per[k] or (b["kind"] == "box" and a[k] <= lo[k] and c[k] >= hi[k]):
                continue
            if a[k] < lo[k] - 1e-12 or c[k] > hi[k] + 1e-12:
                raise _obstacle_error(scene, i, f"reaches across the periodic axis {'xyz'[k]}'s boundary ({a[k]:g} "
                                      f"to {c[k]:g} m, the domain {lo[k]:g} to {hi[k]:g} m): an obstacle is not "
                                      "wrapped round a periodic axis; keep it inside the domain on that axis (or span "
                                      "it whole, a box)")


def polar_stretch(block, d):
    """f = r_s/R of a polar-mode drop in the directions d (dim, n) from its centre: 1 + eps cos(n theta) in
    2D, 1 + eps P_n(cos theta) in 3D (theta from the z axis: the axisymmetric spherical harmonic Y_n0)."""
    n, eps = block["mode"], block["amplitude"]
    if d.shape[0] == 2:
        return 1.0 + eps * np.cos(n * np.arctan2(d[1], d[0]))
    from scipy.special import eval_legendre

    r = np.sqrt((d**2).sum(axis=0))
    mu = np.divide(d[2], r, out=np.ones_like(r), where=r > 0)
    return 1.0 + eps * eval_legendre(n, mu)


def polar_rings(block, dx):
    """Rings (2D) or shells (3D) of a circle/sphere of the block's radius, stretched along each ray by
    polar_stretch; a point's volume scales with the stretch^dim (the Jacobian of r -> f r)."""
    dim = len(block["center"])
    c = np.array(block["center"], dtype=float)[:, None]
    p, v = rings([0.0] * dim, [block["radius"]] * dim, dx)
    f = polar_stretch(block, p)
    return p * f + c, v * f**dim


def rings(center, semi_axes, dx):
    """Concentric rings (2D) or Fibonacci shells (3D) of spacing dx filling an ellipse/ellipsoid.

    A circle/sphere of radius R_e = (prod semi_axes)^(1/d) is packed shell by shell (a centre point, then
    radii k dr with dr ~ dx, as many points as fit at spacing dx, each carrying its share of the shell's volume), then stretched
    to the semi-axes, which keeps the volume. The surface is smooth, unlike a Cartesian lattice cut by
    the ellipse, which matters for surface tension (curvature from a staircase is noise).
    Returns (points (dim, n), volume per point (n,)).
    """
    dim = len(semi_axes)
    s = np.asarray(semi_axes, dtype=float)
    Re = float(np.prod(s)) ** (1.0 / dim)
    K = max(int(round(Re / dx - 0.5)), 1)
    dr = Re / (K + 0.5)
    # a point at the centre owns the ball of radius dr/2; shell k (radius k dr) owns [(k - 1/2) dr, (k + 1/2) dr)
    centre = np.array([np.pi * (0.5 * dr) ** 2 if dim == 2 else 4 / 3 * np.pi * (0.5 * dr) ** 3])
    k = np.arange(1, K + 1)
    sp, sv = ring_packing.shells(np.zeros(dim), k * dr, (k - 0.5) * dr, (k + 0.5) * dr, dx, k0=1)
    pts, vol = [np.zeros((dim, 1)), sp], [centre, sv]
    p = np.concatenate(pts, axis=1) * (s / Re)[:, None] + np.asarray(center, dtype=float)[:, None]
    return p, np.concatenate(vol) * (np.prod(s) / Re**dim)


# Bytes per lattice point while a scene is built and run (the lattice and its masks at build time, then
# each particle's arrays, the sort's spare copies and the step's scratch): an upper bound, ~1.5x the peak
# RSS growth measured here, 340 bytes per particle in 2D (dam_break_2d, resolution 160 -> 320) and 330 in
# 3D (dam_break_3d, 12 -> 24).
BYTES_PER_POINT = 64 * 8


def column_depths(pts, depth_top, k, up, dx, capped=None, body=None):
    """The depth of lattice fluid particles pts (dim, n) below the top of the fluid column they stand in:
    along axis k (gravity's, `up` = +1 or -1 the sign of up), each run of particles dx apart is one column,
    whose top is the top of the block of its highest particle (depth_top: below each particle's own block's
    top), but no higher than that particle's own top, dx/2 above it: a block whose top is not level (a
    polygon's sloped surface, an ellipse) has its columns' own tops (its highest point started a sloshing tank's
    surface particles at rho0 g 0.05 m, 490 Pa, where the surface was 0.05 m lower). A block alone keeps its
    own depths; one stacked on another (a wet bed under a dam's column) gives the one below the pressure of
    both, and a gap (a drop above a pool) separates them (the drop then in free fall: free_falling).
    capped (n,): whether the lattice point above each particle is a solid (a wall's, an obstacle's). A column
    capped so (under a submerged obstacle) is not topped by the solid: at rest its fluid is at rho0 |g| (z_s - z),
    z_s the free surface of its body (fluid connected through faces, edges or corners), so its top is that of
    the body's horizontally nearest uncapped column (the highest where several share a place), or its own
    where that lies higher (fluid pressed against a lid above the body's surface: a column that is not at
    rest, kept as drawn). A body with no uncapped column (a closed box, full) takes its highest top, the lid's,
    in every column: p = rho0 |g| (z_lid - z) under an obstacle in it as beside it (it kept its own tops, the
    obstacle's underside: 1.7 kPa under a plate 0.6 m below the lid against 8.6 kPa beside it).
    body (n,): each particle's body (sph.state.bodies), where capped is given."""
    if pts.shape[1] == 0:
        return depth_top
    idx = np.rint((pts - pts.min(axis=1, keepdims=True)) / dx).astype(np.int64)  # lattice indices
    height = up * idx[k]
    others = [idx[a] for a in range(pts.shape[0]) if a != k]
    order = np.lexsort([height] + others[::-1])  # by column, then height upwards
    h, cols = height[order], [o[order] for o in others]
    new_col = np.ones(len(order), dtype=bool)
    new_col[1:] = (np.diff(h) != 1) | np.any([np.diff(c) != 0 for c in cols], axis=0)
    run = np.cumsum(new_col) - 1
    last = np.append(np.flatnonzero(new_col)[1:], len(order)) - 1  # the highest particle of each run
    z = up * pts[k, order]  # height in metres
    # the highest particle's block's top, per run; 1e-9 dx keeps a level top's own value (not its rounding)
    top = np.minimum(depth_top[order] + z, z + (0.5 + 1e-9) * dx)[last]
    if capped is not None and capped[order[last]].any():
        top = _free_surface_tops(idx[:, order[last]], body[order[last]], top, capped[order[last]], k)
    out = np.empty_like(depth_top)
    out[order] = top[run] - z
    return out


def _free_surface_tops(idx, body, top, capped, k):
    """column_depths' run tops (top, per run; idx: the lattice indices of each run's highest particle, body:
    its body, capped: whether a solid is above it), a capped run's raised to the top of its body's horizontally
    nearest uncapped run."""
    from scipy.spatial import cKDTree

    across = np.delete(idx, k, axis=0).T  # each run's place across gravity, in dx
    top = top.copy()
    for b in np.unique(body[capped]):
        free = np.flatnonzero((body == b) & ~capped)
        if free.size == 0:  # enclosed and full: no free surface, p = 0 at its highest point (the lid)
            top[body == b] = top[body == b].max()
            continue
        free = free[np.argsort(-top[free], kind="stable")]  # the highest first, so unique keeps it
        free = free[np.unique(across[free], axis=0, return_index=True)[1]]
        cap = np.flatnonzero((body == b) & capped)
        near = cKDTree(across[free]).query(across[cap])[1]
        top[cap] = np.maximum(top[cap], top[free[near]])
    return top


def solid_next(solid, k, step):
    """Whether the next lattice point along axis k (`step` = +1 or -1) of each point of solid (a boolean lattice
    array, meshgrid "ij" as lattice() makes it) is solid; False past the lattice's edge."""
    nxt = np.roll(solid, -step, axis=k)  # nxt[i] = solid[i + step] along k
    np.moveaxis(nxt, k, 0)[-1 if step > 0 else 0] = False
    return nxt


def bodies(fluid, periodic):
    """Labels (> 0; 0 where not fluid) of the bodies of fluid, a boolean lattice array: fluid points connected
    through faces, edges or corners (scipy.ndimage.label), and across the period of each axis where periodic
    (the array spanning that period: a block that rests on the floor through the wrap is one body with the
    part it leans on). The array is padded by one layer wrapped round each periodic axis, labelled, and each
    padded copy's label joined to its original's (scipy.sparse.csgraph.connected_components)."""
    from scipy import ndimage
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    pad = [(1, 1) if p else (0, 0) for p in periodic]
    label, n = ndimage.label(np.pad(fluid, pad, mode="wrap"), structure=np.ones((3,) * fluid.ndim))
    if not any(periodic):
        return label
    copy_of = np.pad(np.arange(fluid.size).reshape(fluid.shape), pad, mode="wrap")  # each cell's original
    inner = tuple(slice(1, -1) if p else slice(None) for p in periodic)
    own = label[inner].ravel()  # the label of each original cell
    a, b = label[label > 0], own[copy_of[label > 0]]
    comp = connected_components(coo_matrix((np.ones(a.size), (a, b)), shape=(n + 1, n + 1)), directed=False)[1]
    return np.where(fluid, comp[label[inner]] + 1, 0)


def free_falling(body, solid, k, up):
    """Which points of the lattice (body, solid: lattice arrays, walls and all) are fluid of a body in free fall
    under gravity along axis k (`up` = +1 or -1 the sign of up): a body (body: each point's, sph.state.bodies)
    none of whose points has a solid one (a wall's, an obstacle's) the next lattice point below it. It rests on
    nothing, so its start is p = 0 (rho0), not rho0 |g| depth: a block or a drop released above a floor or a
    pool. A body that rests anywhere (a wet bed, a block on an obstacle, a drop
    touching the pool) keeps its hydrostatic start in every column, an overhanging one too."""
    below = solid_next(solid, k, -up)
    resting = np.zeros(body.max() + 1, dtype=bool)
    resting[np.unique(body[below & (body > 0)])] = True
    return (body > 0) & ~resting[body]


def available_memory():
    """Bytes of memory available to a new allocation (MemAvailable; the physical memory elsewhere)."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")


def check_memory(scene, counts):
    """Refuse, before allocating, a scene whose lattice (counts points per axis) needs more memory than
    the machine has: SceneError on numerics.resolution, with the particle count and both sizes."""
    from .scene import SceneError

    n = float(np.prod(counts))
    need, have = n * BYTES_PER_POINT, available_memory()
    if need > have:
        raise SceneError(scene.path, "numerics", "resolution",
                         f"{scene['numerics']['resolution']:g} gives dx = {scene.dx:.3g} m and {n:.3g} lattice "
                         f"points (fluid + walls), which need about {need / 2**30:,.1f} GiB of memory; this "
                         f"machine has {have / 2**30:,.1f} GiB available")


def mass_factor(scene):
    """s in m = rho0 V / s: 1 for physics.particle_mass = "dx", the kernel's lattice sum dx^d sum_k W(|k| dx)
    for "lattice" (sph.kernels.lattice_sum: summation density is then rho0 on the initial lattice)."""
    if scene["physics"]["particle_mass"] == "dx":
        return 1.0
    from .kernels import lattice_sum

    return lattice_sum(scene["numerics"]["kernel"], scene.dim, scene["numerics"]["h_over_dx"])


def wall_offsets(scene):
    """[(face, offset)]: the wall faces "x+", "y+", "z+" whose first wall layer is not half a spacing behind the
    face, and its distance from the face in dx. The lattice runs from domain_min, so on an axis whose length is
    not a whole number of dx the + face's wall sits (1/2 - frac) dx (or (3/2 - frac) dx) out: 0.17 dx for the
    Lobovsky tank at H/dx 20. Laying the layers from each face instead was tried and measured to make
    dam_break_impact_2d at H/dx 40 stop at t = 0.57 s (a particle squeezed into the far wall's corner passes
    the floor's first layer), so the offset is said (sph run prints it), not moved, until the wall holds that."""
    g = scene["geometry"]
    out = []
    for face in g["walls"]:
        k = "xyz".index(face[0])
        if face[1] != "+":
            continue
        lo, hi, dx = g["domain_min"][k], g["domain_max"][k], scene.dx
        n = np.floor((hi - lo) / dx + 1e-9)
        first = lo + (n + 0.5) * dx
        first = first if first > hi + 1e-12 else first + dx
        off = (first - hi) / dx
        if abs(off - 0.5) > 1e-6:
            out.append((face, float(off)))
    return out


def build_particles(scene):
    """Fluid and wall particles of a scene on one lattice of spacing dx, walls outside the domain; the walls
    of `packing = "rings"` obstacles and the fluid of `packing = "rings"` blocks on rings (sph.ring_packing,
    sph.state.rings), no fluid in a ring obstacle.

    Velocities and densities follow `[initial]` (sph.initial: hydrostatic, uniform, taylor_green; each
    block's own velocity; fluid particles from a file, with their own rho where the file gives it). A block's
    `pressure` (Pa, default 0) is added to the field's p before the inverse EOS (a drop at rest starts at its
    Laplace pressure sigma/R).
    """
    dim, dx = scene.dim, scene.dx
    g = scene["geometry"]
    lo, hi = np.array(g["domain_min"]), np.array(g["domain_max"])
    elo, ehi = extended_box(scene)
    # the lattice of the extended box, aligned with the domain's lattice
    shift_lo = np.round((lo - elo) / dx)
    shift_hi = np.round((ehi - hi) / dx)
    check_memory(scene, np.floor((hi - lo) / dx + shift_lo + shift_hi + 1e-9))
    pts = lattice(lo - shift_lo * dx, hi + shift_hi * dx, dx)
    inner = np.all((pts >= lo[:, None]) & (pts <= hi[:, None]), axis=0)
    _check_obstacle_extent(scene, lo, hi)
    for i, b in enumerate(g["obstacles"]):  # wall blocks inside the domain: their lattice points (outside the
        if not ring_packing.is_rings(b):  # shape when inside = false) are wall particles
            walls = _inside_block(pts, b) == b.get("inside", True)
            if not (walls & inner).any():
                raise _obstacle_error(scene, i, f"no lattice point of the domain lies in it at dx = {dx:g} m, so it "
                                      "would make no wall particle (it is outside the domain, or thinner than dx)")
            inner &= ~walls
    ring_obstacles = any(ring_packing.is_rings(b) for b in g["obstacles"])
    # a ring obstacle's lattice points inside the domain are neither wall nor fluid (dropped)
    no_fluid = ring_packing.in_ring_obstacle(pts, g["obstacles"])
    is_fluid = np.zeros(pts.shape[1], dtype=bool)
    depth_top = np.full(pts.shape[1], np.nan)
    gvec = np.array(scene.vector("physics", "gravity"))
    gnorm = np.linalg.norm(gvec)
    vel = np.zeros_like(pts)  # each block's own velocity (m/s), 0 unless the block sets it
    p_block = np.zeros(pts.shape[1])  # each block's own initial pressure (Pa), 0 unless the block sets it
    ring_pts, ring_vol, ring_vel, ring_rho, ring_p = [], [], [], [], []
    for b in g["fluid"]:
        bvel = np.array(b.get("velocity", [0.0] * dim), dtype=np.float64)[:, None]
        if b.get("packing") == "rings":
            if b["kind"] == "annulus":
                p, v = ring_packing.annulus(b["center"], *b["radii"], dx)
            else:
                p, v = polar_rings(b, dx) if b["kind"] == "polar" else rings(b["center"], b["semi_axes"], dx)
            free = ~ring_packing.in_ring_obstacle(p, g["obstacles"])
            p, v = p[:, free], v[free]
            ring_pts.append(p)
            ring_vol.append(v)
            ring_vel.append(np.repeat(bvel, p.shape[1], axis=1))
            ring_rho.append(np.full(p.shape[1], np.nan))
            ring_p.append(np.full(p.shape[1], b.get("pressure", 0.0)))
            continue
        inside = _inside_block(pts, b) & inner & ~is_fluid & ~no_fluid
        is_fluid |= inside
        vel[:, inside] = bvel
        p_block[inside] = b.get("pressure", 0.0)
        if gnorm > 0:
            corners = _corners(b)
            up = -gvec / gnorm
            top = max(float(up @ corners[0]), float(up @ corners[1]))
            depth_top[inside] = top - up @ pts[:, inside]
    if gnorm > 0 and np.count_nonzero(gvec) == 1:  # a block under another: the depth below the column's top
        k, up = int(np.flatnonzero(gvec)[0]), int(-np.sign(gvec[gvec != 0][0]))
        shape = tuple(np.rint((pts[:, -1] - pts[:, 0]) / dx).astype(np.int64) + 1)  # lattice(): meshgrid "ij"
        solid = (~inner | no_fluid).reshape(shape)
        capped = solid_next(solid, k, up).ravel()[is_fluid]  # under a submerged obstacle, a lid
        body = bodies(is_fluid.reshape(shape), g["periodic"])
        depth_top[is_fluid] = column_depths(pts[:, is_fluid], depth_top[is_fluid], k, up, dx, capped,
                                            body.ravel()[is_fluid])
        # a body resting on nothing falls freely: no depth (p = 0). Not along a periodic axis (no floor), nor
        # beside a file's fluid (off the lattice: a block may rest on it)
        if not g["periodic"][k] and not scene["initial"]["file"]:
            depth_top[free_falling(body, solid, k, up).ravel()] = np.nan
    vol = np.full(pts.shape[1], dx**dim)
    if scene["initial"]["file"]:  # fluid particles from a file (checked by the scene), volume dx^dim each
        fp, fv, frho, rows = read_particle_file(scene["initial"]["file"], dim, rows=True)
        _refuse_overlap(fp, np.concatenate([pts[:, is_fluid]] + ring_pts, axis=1), dx, scene["initial"]["file"])
        _refuse_in_obstacles(fp, rows, g["obstacles"], scene["initial"]["file"])
        ring_pts.append(fp)
        ring_vol.append(np.full(fp.shape[1], dx**dim))
        ring_vel.append(fv)
        ring_rho.append(frho if frho is not None else np.full(fp.shape[1], np.nan))
        ring_p.append(np.zeros(fp.shape[1]))
    given_rho = np.full(pts.shape[1], np.nan)
    if ring_pts:
        rp = np.concatenate(ring_pts, axis=1)
        pts = np.concatenate([pts, rp], axis=1)
        vol = np.concatenate([vol, np.concatenate(ring_vol)])
        vel = np.concatenate([vel, np.concatenate(ring_vel, axis=1)], axis=1)
        given_rho = np.concatenate([given_rho, np.concatenate(ring_rho)])
        p_block = np.concatenate([p_block, np.concatenate(ring_p)])
        is_fluid = np.concatenate([is_fluid, np.ones(rp.shape[1], dtype=bool)])
        depth_top = np.concatenate([depth_top, np.full(rp.shape[1], np.nan)])
        inner = np.concatenate([inner, np.ones(rp.shape[1], dtype=bool)])
    if ring_obstacles:  # the ring-packed obstacles' walls (sph.ring_packing), after the fluid
        wp, wv = ring_packing.obstacle_walls(g["obstacles"], wall_layer_count(g["wall_layers"], scene.H, dx), dx)
        nw = wp.shape[1]
        pts, vol = np.concatenate([pts, wp], axis=1), np.concatenate([vol, wv])
        vel = np.concatenate([vel, np.zeros((dim, nw))], axis=1)
        given_rho = np.concatenate([given_rho, np.full(nw, np.nan)])
        p_block = np.concatenate([p_block, np.zeros(nw)])
        is_fluid = np.concatenate([is_fluid, np.zeros(nw, dtype=bool)])
        depth_top = np.concatenate([depth_top, np.full(nw, np.nan)])
        inner = np.concatenate([inner, np.zeros(nw, dtype=bool)])
    if not is_fluid.any():
        raise ValueError(f"{scene.path}: [geometry] fluid: the blocks hold no particle at dx = {dx:g} m "
                         f"(case.length_scale / numerics.resolution = {scene['numerics']['resolution']:g}): make "
                         "them larger than dx, or the resolution higher")
    is_wall = ~inner
    keep = is_fluid | is_wall
    pts, is_fluid, depth_top, vol = pts[:, keep], is_fluid[keep], depth_top[keep], vol[keep]
    vel, given_rho, p_block = vel[:, keep] * is_fluid, given_rho[keep], p_block[keep] * is_fluid
    n = pts.shape[1]
    rho0 = scene["fluid"]["rho0"]
    rho = np.full(n, rho0)
    field = scene["initial"]["field"]
    if field == "hydrostatic" and gnorm > 0:  # p = rho0 |g| depth, rho from the inverse EOS
        rho = density_from_pressure(
            scene, p_block + rho0 * gnorm * np.where(is_fluid & ~np.isnan(depth_top), depth_top, 0.0))
    elif field == "taylor_green":
        tg_vel, tg_p = taylor_green(scene, pts[:, is_fluid])
        vel[:, is_fluid] += tg_vel
        rho[is_fluid] = density_from_pressure(scene, p_block[is_fluid] + tg_p)
    elif np.any(p_block != 0.0):  # the blocks' own pressure only
        rho = density_from_pressure(scene, p_block)
    rho = np.where(np.isnan(given_rho), rho, given_rho)
    tag = np.where(is_fluid, FLUID, WALL).astype(np.int8)
    return Particles(
        pos=np.ascontiguousarray(pts, dtype=np.float64),
        vel=np.ascontiguousarray(vel),
        rho=rho,
        p=np.zeros(n),
        mass=rho0 * vol / mass_factor(scene),
        tag=tag,
        fl=(tag == FLUID).astype(np.float64),
        ids=np.arange(n, dtype=np.int64),
    )
