"""Moving obstacles: wall blocks whose surface moves along itself, the particles staying put (a conveyor
belt, the surface of a rotating cylinder; not a moving body).

An obstacle ([[geometry.obstacles]]) may set `velocity` V (m/s) and/or `angular_velocity` Omega (rad/s; a
number in 2D, about z; [wx, wy, wz] in 3D) about its centre c; its wall particles then take the Adami, Hu &
Adams (2012) no-slip ghost velocity 2 v_w - vtilde with v_w = V + Omega x (x_s - c) (sph/terms/walls.py), x_s
the surface point nearest the wall particle x (for a sphere c + R (x - c)/|x - c|: the ghost mirrors the fluid
about the surface, and Omega x (x - c) would lag by 2 Omega times the particle's depth; measured on
cases/taylor_couette_2d.toml at 20 across with particle_mass = "dx" and lattice walls: steady m_l2 3.46 % instead of
2.63 %), as a moving face does
(geometry.wall_velocity). No per-particle array: the wall pass finds a wall particle's
obstacle by an exact membership test on the obstacle's parameters in prm (`parameters`; ring walls,
packing = "rings", lie (k + 1/2) dx from the surface, well clear of its tolerance), so only shapes
with such a test may move, and only along their own surface where fluid can touch it:
- a box translates (velocity) along the axes it spans: its faces across the motion lie on the domain's
  boundary (periodic or walled), so no fluid meets a surface moving along its normal;
- a circle (2D) or sphere (3D), kind = "ellipse" with equal semi_axes, rotates about its centre
  (angular_velocity); with inside = false the wall fills the domain outside it (an outer cylinder).
The rest (a rotating box, a translating disc, a moving polygon or mesh) is refused by the scene check.
"""
import numpy as np

from .terms.walls import MAX_MOVING, MOVING_BOX, MOVING_SLOT, MOVING_SPHERE


def _angular(b, dim):
    """Omega of an obstacle as 3 components (2D: (0, 0, omega))."""
    w = b.get("angular_velocity", 0.0)
    if dim == 2:
        return [0.0, 0.0, float(w)]
    return [float(x) for x in w] if isinstance(w, list) else [0.0, 0.0, 0.0]


def is_moving(b):
    """Whether an obstacle (a checked table) sets a non-zero velocity or angular velocity."""
    w = b.get("angular_velocity", 0.0)
    return any(b.get("velocity", ())) or (any(w) if isinstance(w, list) else bool(w))


def check(data, err):
    """A moving obstacle must be a shape that moves along itself where fluid can touch it (the module's
    docstring); the keys' types are checked before (sph.scene_geometry). `err(section, key, message)` raises."""
    g, dim = data["geometry"], data["case"]["dim"]
    lo, hi = g["domain_min"], g["domain_max"]
    eps = 1e-9 * max(abs(x) for x in hi + lo + [1.0])
    moving = []
    for i, b in enumerate(g["obstacles"]):
        key = f"obstacles[{i}]"
        if not is_moving(b):
            continue
        moving.append(i)
        v, w, kind = b.get("velocity", [0.0] * dim), _angular(b, dim), b["kind"]
        if kind == "box":
            if any(w):
                err("geometry", f"{key}.angular_velocity", "a box cannot rotate along itself (its faces would move "
                    "along their normals, the particles staying put); a rotating wall is a circle or sphere: "
                    "kind = \"ellipse\" with equal semi_axes")
            for ax in range(dim):
                if v[ax] != 0.0 and (b["min"][ax] > lo[ax] + eps or b["max"][ax] < hi[ax] - eps):
                    err("geometry", f"{key}.velocity", f"its component {'uvw'[ax]} = {v[ax]!r} is normal to the box's "
                        f"faces {'xyz'[ax]} = {b['min'][ax]!r}, {b['max'][ax]!r}, which fluid can touch: a box "
                        f"translates only along an axis it spans (min <= domain_min, max >= domain_max on "
                        f"{'xyz'[ax]}: those faces on the domain's boundary)")
        elif kind == "ellipse":
            if any(v):
                err("geometry", f"{key}.velocity", "a circle or sphere cannot translate along itself (its outline "
                    "would move along its normal, the particles staying put); it may rotate about its centre "
                    "(angular_velocity)")
            if len(set(b["semi_axes"])) > 1:
                err("geometry", f"{key}.angular_velocity", f"only a circle or sphere (equal semi_axes) rotates "
                    f"along itself; got semi_axes {b['semi_axes']!r}")
        else:
            err("geometry", f"{key}.velocity" if any(v) else f"{key}.angular_velocity",
                f"a {kind!r} obstacle cannot move: only a box (velocity, along the axes it spans) or a circle or "
                "sphere (kind = \"ellipse\", equal semi_axes, angular_velocity) has the exact membership test "
                "the wall pass needs")
    if len(moving) > MAX_MOVING:
        err("geometry", f"obstacles[{moving[MAX_MOVING]}]", f"at most {MAX_MOVING} obstacles may move "
            f"(sph/terms/walls.py MAX_MOVING), got {len(moving)}")
    if moving and data["physics"]["wall_slip"] != "no_slip":
        err("geometry", f"obstacles[{moving[0]}]", "a moving wall needs physics.wall_slip = \"no_slip\" (the "
            "free-slip ghost velocity does not feel the wall's)")


def parameters(scene):
    """The moving obstacles' slots of the step's parameter vector (prm[I_OM:], the layout in
    sph/terms/walls.py): shape, side, a, b, V, Omega of each, in the scene's order; zeros after."""
    out = np.zeros((MAX_MOVING, MOVING_SLOT))
    dim = scene.dim
    moving = [b for b in scene["geometry"]["obstacles"] if is_moving(b)]
    for s, b in enumerate(moving):
        row = out[s]
        row[1] = 1.0 if b.get("inside", True) else -1.0
        if b["kind"] == "box":
            row[0] = MOVING_BOX
            row[2:2 + dim], row[5:5 + dim] = b["min"], b["max"]
        else:
            row[0] = MOVING_SPHERE
            row[2:2 + dim], row[5] = b["center"], b["semi_axes"][0]
        row[8:8 + dim] = b.get("velocity", [0.0] * dim)
        row[11:14] = _angular(b, dim)
    return out.ravel()
