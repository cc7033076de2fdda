"""The geometry part of the scene check (sph.scene._check): fluid blocks (box, ellipse, polar, polygon,
mesh), obstacles, the initial particle file and the probes. Each problem calls `err(section, key, message)`,
which raises sph.scene.SceneError naming file, section and key.
"""
import math
import re
from pathlib import Path

import numpy as np

from . import moving_obstacles

FLUID_KEYS = {"box": {"kind", "min", "max", "velocity", "pressure"},
              "ellipse": {"kind", "center", "semi_axes", "packing", "velocity", "pressure"},
              "polar": {"kind", "center", "radius", "mode", "amplitude", "packing", "velocity", "pressure"},
              "annulus": {"kind", "center", "radii", "packing", "velocity", "pressure"},
              "polygon": {"kind", "vertices", "velocity", "pressure"}, "mesh": {"kind", "file", "velocity", "pressure"}}
MOTION_KEYS = {"velocity", "angular_velocity", "inside"}  # optional on every obstacle (sph.moving_obstacles)
OPTIONAL_OBSTACLE_KEYS = MOTION_KEYS | {"packing"}  # "lattice" | "rings": sph.ring_packing.check, once dx is known
OBSTACLE_KEYS = {"box": {"kind", "min", "max"}, "ellipse": {"kind", "center", "semi_axes"},
                 "polygon": {"kind", "vertices"}, "mesh": {"kind", "file"}}
OBSTACLE_KEYS = {kind: keys | OPTIONAL_OBSTACLE_KEYS for kind, keys in OBSTACLE_KEYS.items()}
OPTIONAL_FLUID_KEYS = {"kind", "packing", "velocity", "pressure"}
SCALAR_FLUID_KEYS = {"radius", "mode", "amplitude", "vertices", "file", "radii"}
PACKINGS = ("lattice", "rings")
PROBE_KINDS = ("pressure", "height")
PROBE_KEYS = {"name", "kind", "point"}


def finite_numbers(v, n):
    """Whether v is a list of n finite numbers (int or float, not bool)."""
    return (isinstance(v, list) and len(v) == n
            and all(isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) for x in v))


def check_geometry(data, file, err):
    """[[geometry.fluid]] blocks (or initial.file), [[geometry.obstacles]], [[output.probes]]."""
    c, g = data["case"], data["geometry"]
    dim = c["dim"]
    blocks = g.setdefault("fluid", [])
    if data["initial"]["file"]:
        data["initial"]["file"] = _check_particle_file(data, file, err)
    if not blocks and not data["initial"]["file"]:
        err("geometry", "fluid", "at least one [[geometry.fluid]] block is required (or initial.file)")
    if blocks and not isinstance(blocks, list):
        err("geometry", "fluid", "must be an array of tables ([[geometry.fluid]])")
    lo, hi = g["domain_min"], g["domain_max"]
    for i, b in enumerate(blocks or []):
        key = f"fluid[{i}]"
        kind = b.get("kind") if isinstance(b, dict) else None
        if kind not in FLUID_KEYS:
            err("geometry", key + ".kind", f"missing: expected one of {sorted(FLUID_KEYS)}" if kind is None
                else f"expected one of {sorted(FLUID_KEYS)}, got {kind!r}")
        extra = set(b) - FLUID_KEYS[kind]
        if extra:
            err("geometry", f"{key}.{sorted(extra)[0]}", f"unknown key for kind {kind!r}; expected {sorted(FLUID_KEYS[kind])}")
        if kind in ("ellipse", "polar", "annulus"):
            b.setdefault("packing", "lattice")
            if b["packing"] not in PACKINGS:
                err("geometry", f"{key}.packing", f"expected one of {list(PACKINGS)}, got {b['packing']!r}")
            gravity = data["physics"]["gravity"]  # "none" or dim numbers (checked before the geometry)
            if b["packing"] == "rings" and gravity != "none" and any(x != 0 for x in gravity):
                err("geometry", f"{key}.packing", "\"rings\" (circular / spherical shells: drops and annuli) is for "
                    "scenes without gravity: its particles start at the block's pressure, not in the hydrostatic "
                    "state a lattice block gets; use \"lattice\" (physics.gravity is set)")
        if kind == "polar":
            _check_polar(b, key, dim, err)
        if kind == "annulus":
            _check_annulus(b, key, err)
        if "pressure" in b:  # Pa, the block's initial pressure, default 0 (sph.state.build_particles)
            if isinstance(b["pressure"], bool) or not isinstance(b["pressure"], (int, float)) \
                    or not math.isfinite(b["pressure"]):
                err("geometry", f"{key}.pressure", f"expected a finite number (Pa), got {b['pressure']!r}")
            b["pressure"] = float(b["pressure"])
        if kind in ("polygon", "mesh"):
            _check_shape(b, "geometry", key, dim, file, err)
        for k in FLUID_KEYS[kind] - OPTIONAL_FLUID_KEYS - SCALAR_FLUID_KEYS | ({"velocity"} & set(b)):
            v = b.get(k)
            if v is None:
                err("geometry", f"{key}.{k}", "missing")
            if not finite_numbers(v, dim):
                err("geometry", f"{key}.{k}", f"expected {dim} finite numbers, got {v!r}")
            b[k] = [float(x) for x in v]
        if kind == "box":
            bmin, bmax = b["min"], b["max"]
            if not all(a < c for a, c in zip(bmin, bmax)):
                err("geometry", f"{key}.max", "must exceed min on every axis")
        elif kind in ("polygon", "mesh"):
            from .shapes import bounds

            bmin, bmax = (list(x) for x in bounds(b))
        elif kind in ("polar", "annulus"):
            r = b["radius"] * (1 + abs(b["amplitude"])) if kind == "polar" else b["radii"][1]
            bmin, bmax = [c - r for c in b["center"]], [c + r for c in b["center"]]
        else:
            if not all(s > 0 for s in b["semi_axes"]):
                err("geometry", f"{key}.semi_axes", "must be > 0")
            bmin = [c - s for c, s in zip(b["center"], b["semi_axes"])]
            bmax = [c + s for c, s in zip(b["center"], b["semi_axes"])]
        eps = 1e-9 * max(abs(x) for x in hi + lo + [1.0])
        for ax in range(dim):
            if bmin[ax] < lo[ax] - eps or bmax[ax] > hi[ax] + eps:
                err("geometry", key, f"fluid outside the domain on axis {'xyz'[ax]}: "
                    f"[{bmin[ax]}, {bmax[ax]}] not within [{lo[ax]}, {hi[ax]}]")
    _check_probes(data["output"]["probes"], lo, hi, dim, err)
    _check_obstacles(g["obstacles"], dim, file, err)
    moving_obstacles.check(data, err)
    _check_wall_velocity(data, err)


def _check_probes(probes, lo, hi, dim, err):
    """[[output.probes]]: unique names, a known kind, a point inside the domain (its faces included)."""
    names = set()
    for i, pr in enumerate(probes):
        key = f"probes[{i}]"
        if not isinstance(pr, dict):
            err("output", key, "must be a table ([[output.probes]] with name, kind, point)")
        for k in sorted(PROBE_KEYS - set(pr)):
            err("output", f"{key}.{k}", "missing")
        for k in sorted(set(pr) - PROBE_KEYS):
            err("output", f"{key}.{k}", f"unknown key; expected {sorted(PROBE_KEYS)}")
        name, v = pr["name"], pr["point"]
        if not isinstance(name, str) or not re.fullmatch(r"[a-z0-9_]+", name) or name == "t":
            err("output", f"{key}.name", f"letters a-z, digits and _ only (not 't'), got {name!r}")
        if name in names:
            err("output", f"{key}.name", f"{name!r} is used by another probe")
        names.add(name)
        if pr["kind"] not in PROBE_KINDS:
            err("output", f"{key}.kind", f"expected one of {list(PROBE_KINDS)}, got {pr['kind']!r}")
        if not finite_numbers(v, dim):
            err("output", f"{key}.point", f"expected {dim} finite numbers, got {v!r}")
        pr["point"] = [float(x) for x in v]
        eps = 1e-9 * max(abs(x) for x in hi + lo + [1.0])
        for ax in range(dim):
            if not lo[ax] - eps <= v[ax] <= hi[ax] + eps:
                err("output", f"{key}.point", f"outside the domain on axis {'xyz'[ax]}: {v[ax]} not within "
                    f"[{lo[ax]}, {hi[ax]}]")


def _check_particle_file(data, file, err):
    """initial.file: resolved beside the scene file, readable, complete, finite, inside the domain.
    Returns its absolute path."""
    from .initial import read_particle_file

    raw = data["initial"]["file"]
    base = Path(file).parent if file not in ("<dict>", "--set") and Path(file).suffix == ".toml" else Path.cwd()
    path = (base / raw).resolve()
    dim, g = data["case"]["dim"], data["geometry"]
    try:
        pos, _, _, rows = read_particle_file(path, dim, rows=True)
    except ValueError as e:
        err("initial", "file", str(e))
    lo, hi = g["domain_min"], g["domain_max"]
    for ax in range(dim):
        out = (pos[ax] < lo[ax]) | (pos[ax] > hi[ax])
        if out.any():
            err("initial", "file", f"{path}: {int(out.sum())} particles outside the domain on axis {'xyz'[ax]} "
                f"(first at row {int(rows[out.argmax()])})")
    problem = _particle_spacing_problem(pos, rows, data["case"]["length_scale"] / data["numerics"]["resolution"])
    if problem:
        err("initial", "file", f"{path}: {problem}")
    return str(path)


def _particle_spacing_problem(pos, rows, dx):
    """Why a file's particles (dim, n) do not fit the volume dx^dim each is given, or "": two at one point (within
    1e-6 dx), or packed closer than dx: a median count of neighbours within 2 dx over 1.5 times the lattice's (a
    file of a finer resolution: each particle's mass too large by (dx / spacing)^dim; a file at half the spacing
    made a tank at rest go unstable at step 53 with a pairing note). A run's own file after a dam break's impact:
    0.74 dx to its nearest neighbour (median), 1.0 times the lattice's count. Sparser files pass (spray)."""
    n, dim = pos.shape[1], pos.shape[0]
    if n < 2:
        return ""
    from scipy.spatial import cKDTree

    tree = cKDTree(pos.T)
    d, j = tree.query(pos.T, k=2)
    same = np.flatnonzero(d[:, 1] <= 1e-6 * dx)
    if same.size:
        k = same[0]
        other = j[k, 0] if j[k, 1] == k else j[k, 1]  # two at one point: either may come first
        return (f"{same.size} particles lie on another one (first at rows {int(rows[k])} and {int(rows[other])}): "
                "two particles at one point")
    lattice = 13 if dim == 2 else 33  # lattice points within 2 dx of one, itself included
    dense = np.median(tree.query_ball_point(pos.T, 2.0 * dx, return_length=True)) / lattice
    spacing = np.median(d[:, 1])
    if dense > 1.5:
        return (f"its particles are {dense:.2f} times as dense as a lattice of dx = {dx:g} m (case.length_scale / "
                f"numerics.resolution), {spacing / dx:.2f} dx from their nearest neighbour (median), and each is "
                f"given the volume dx^{dim}: set numerics.resolution so that dx is the file's spacing")
    return ""


def _check_polar(b, key, dim, err):
    """A polar-mode drop: radius > 0 (m), an integer mode >= 2, |amplitude| < 1."""
    for k in ("amplitude", "mode", "radius"):
        if k not in b:
            err("geometry", f"{key}.{k}", "missing")
    num = (int, float)
    if not isinstance(b["radius"], num) or isinstance(b["radius"], bool) or not b["radius"] > 0 \
            or not math.isfinite(b["radius"]):
        err("geometry", f"{key}.radius", f"must be a number > 0 (m), got {b['radius']!r}")
    if not isinstance(b["mode"], int) or isinstance(b["mode"], bool) or b["mode"] < 2:
        err("geometry", f"{key}.mode", f"must be an integer >= 2 (1 is a translation), got {b['mode']!r}")
    a = b["amplitude"]
    if not isinstance(a, num) or isinstance(a, bool) or not math.isfinite(a) or not abs(a) < 1:
        err("geometry", f"{key}.amplitude", f"must be a number with |amplitude| < 1, got {a!r}")
    b["radius"], b["amplitude"] = float(b["radius"]), float(a)


def _check_annulus(b, key, err):
    """An annulus (a spherical shell in 3D): radii = [R_in, R_out], m, 0 <= R_in < R_out."""
    v = b.get("radii")
    if v is None:
        err("geometry", f"{key}.radii", "missing: [R_in, R_out] (m)")
    if not finite_numbers(v, 2) or not 0 <= v[0] < v[1]:
        err("geometry", f"{key}.radii", f"expected [R_in, R_out] (m) with 0 <= R_in < R_out, got {v!r}")
    b["radii"] = [float(x) for x in v]


def _check_shape(b, sec, key, dim, file, err):
    """A polygon (2D: vertices, a simple outline) or a mesh (3D: a closed surface file, resolved beside the
    scene file; stored as an absolute path)."""
    from .shapes import polygon_problem, read_mesh

    if b["kind"] == "polygon":
        if dim != 2:
            err(sec, f"{key}.kind", "\"polygon\" is for 2D scenes (3D: \"mesh\")")
        v = b.get("vertices")
        if v is None:
            err(sec, f"{key}.vertices", "missing")
        if not isinstance(v, list) or not all(finite_numbers(p, 2) for p in v):
            err(sec, f"{key}.vertices", f"expected [[x, y], ...] of finite numbers, got {v!r}")
        problem = polygon_problem(v)
        if problem:
            err(sec, f"{key}.vertices", f"the polygon {problem}")
        b["vertices"] = [[float(x) for x in p] for p in v]
        return
    if dim != 3:
        err(sec, f"{key}.kind", "\"mesh\" is for 3D scenes (2D: \"polygon\")")
    if not isinstance(b.get("file"), str) or not b["file"]:
        err(sec, f"{key}.file", "missing: a surface mesh file (STL, VTP, OBJ)")
    base = Path(file).parent if Path(str(file)).suffix == ".toml" else Path.cwd()
    path = (base / b["file"]).resolve()
    try:
        read_mesh(path)
    except ValueError as e:
        err(sec, f"{key}.file", str(e))
    b["file"] = str(path)


def _check_obstacles(obstacles, dim, file, err):
    """[[geometry.obstacles]]: wall blocks (box, ellipse, polygon, mesh) inside the domain (their motion:
    sph.moving_obstacles.check)."""
    for i, b in enumerate(obstacles):
        key = f"obstacles[{i}]"
        kind = b.get("kind") if isinstance(b, dict) else None
        if kind not in OBSTACLE_KEYS:
            err("geometry", key + ".kind", f"expected one of {sorted(OBSTACLE_KEYS)}, got {kind!r}")
        for k in sorted(set(b) - OBSTACLE_KEYS[kind]):
            err("geometry", f"{key}.{k}", f"unknown key for kind {kind!r}; expected {sorted(OBSTACLE_KEYS[kind])}")
        _check_motion(b, key, dim, err)
        if kind in ("polygon", "mesh"):
            _check_shape(b, "geometry", key, dim, file, err)
            continue
        for k in ("center", "semi_axes") if kind == "ellipse" else ("min", "max"):
            v = b.get(k)
            if not finite_numbers(v, dim):
                err("geometry", f"{key}.{k}", f"expected {dim} finite numbers, got {v!r}")
            b[k] = [float(x) for x in v]
        if kind == "ellipse":
            if not all(s > 0 for s in b["semi_axes"]):
                err("geometry", f"{key}.semi_axes", "must be > 0")
        elif not all(a < c for a, c in zip(b["min"], b["max"])):
            err("geometry", f"{key}.max", "must exceed min on every axis")


def _check_motion(b, key, dim, err):
    """An obstacle's optional `inside`, `velocity` (dim numbers, m/s), `angular_velocity` (rad/s: a number in
    2D, 3 in 3D); which obstacles may move, and how: sph.moving_obstacles.check."""
    if "inside" in b and not isinstance(b["inside"], bool):
        err("geometry", f"{key}.inside", f"expected true or false, got {b['inside']!r}")
    if "velocity" in b:
        if not finite_numbers(b["velocity"], dim):
            err("geometry", f"{key}.velocity", f"expected {dim} finite numbers (m/s), got {b['velocity']!r}")
        b["velocity"] = [float(x) for x in b["velocity"]]
    if "angular_velocity" in b:
        w = b["angular_velocity"]
        if dim == 2 and not finite_numbers([w], 1):
            err("geometry", f"{key}.angular_velocity", f"expected a finite number (rad/s, about z in 2D), got {w!r}")
        if dim == 3 and not finite_numbers(w, 3):
            err("geometry", f"{key}.angular_velocity", f"expected 3 finite numbers [wx, wy, wz] (rad/s), got {w!r}")
        b["angular_velocity"] = float(w) if dim == 2 else [float(x) for x in w]


def _check_wall_velocity(data, err):
    """geometry.wall_velocity: {face: [u, v(, w)]} m/s, each face one of geometry.walls, dim finite numbers,
    tangential (its component along the face's normal exactly 0: the wall particles do not move); two
    moving faces may not meet at an edge (their corner particles would take two velocities); a moving
    wall needs physics.wall_slip = "no_slip" (a free-slip ghost velocity does not feel it)."""
    g = data["geometry"]
    dim = data["case"]["dim"]
    wv = g["wall_velocity"]
    moving = []
    for face in sorted(wv):
        key = f"wall_velocity.{face}"
        if face not in g["walls"]:
            err("geometry", key, f"face {face!r} is not one of geometry.walls {g['walls']}")
        v = wv[face]
        if not finite_numbers(v, dim):
            err("geometry", key, f"expected {dim} finite numbers (m/s, case.dim = {dim}), got {v!r}")
        wv[face] = [float(x) for x in v]
        ax = "xyz".index(face[0])
        if wv[face][ax] != 0.0:
            err("geometry", key, f"the velocity must be tangential to the face: its normal component "
                f"({'uvw'[ax]} = {wv[face][ax]!r}) must be 0 (the wall particles do not move)")
        if any(wv[face]):
            moving.append(face)
    for i, a in enumerate(moving):
        for b in moving[i + 1:]:
            if a[0] != b[0]:
                err("geometry", f"wall_velocity.{b}", f"moving faces {a!r} and {b!r} meet at an edge; "
                    "the particles of their corner would take both velocities")
    if moving and data["physics"]["wall_slip"] != "no_slip":
        err("geometry", "wall_velocity", "a moving wall needs physics.wall_slip = \"no_slip\" (the free-slip "
            "ghost velocity does not feel the wall's)")
