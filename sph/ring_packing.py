"""Concentric rings (2D) or Fibonacci shells (3D) about a centre: the walls of a circle/sphere obstacle with
`packing = "rings"` and the fluid of an annulus (`[[geometry.fluid]] kind = "annulus"`, `packing = "rings"`).

A Cartesian lattice cut by a circle is a staircase: fluid sliding along a rotating cylinder's wall rides over
its steps (cases/taylor_couette_2d.toml measured 12 % of the wall speed radially beside the inner wall at 20
across, a steady error that grew with resolution). On rings both the wall and the fluid beside it are smooth.

- An obstacle circle/sphere of radius R (kind = "ellipse", equal semi_axes): n_layers rings at
  r_k = R -/+ (k + 1/2) dx, k = 0..n_layers-1 (inward for inside = true, outward for inside = false), n_layers
  as many as the domain's wall faces have (geometry.wall_layers, 0: enough for the kernel support,
  sph.scene.wall_layer_count); ring k owns the shell [r_k - dx/2, r_k + dx/2) (clipped at r = 0).
- An annulus R_in <= r <= R_out: M = max(round((R_out - R_in)/dx), 1) rings at r_k = R_in + (k + 1/2) dr,
  dr = (R_out - R_in)/M, ring k owning [R_in + k dr, R_in + (k + 1) dr). With R_in and R_out on ring walls' radii
  the fluid's rings continue the walls' at the same spacing (a gap of a whole number of dx: dr = dx).
Each ring carries round(2 pi r/dx) equally spaced points (every other ring turned by half a spacing; a shell
round(4 pi r^2/dx^2) points on a Fibonacci spiral, as sph.state.rings), each point the ring's (shell's)
volume / its count, so the volumes sum to the annulus' (shell's) exactly; masses follow as the fluid's,
rho0 V / s (sph.state.mass_factor).
"""
import numpy as np

from .scene_geometry import PACKINGS


def shells(center, radii, r0, r1, dx, k0=0):
    """Points (dim, n) and volumes (n,) of rings (2D) / Fibonacci shells (3D) of radii `radii` about `center`,
    ring k owning the shell r0[k] <= r < r1[k]; ring k is turned by k0 + k (odd: half a spacing in 2D)."""
    dim = len(center)
    pts, vol = [], []
    for k, (r, a, b) in enumerate(zip(radii, r0, r1), start=k0):
        if dim == 2:
            n = max(int(round(2 * np.pi * r / dx)), 1)
            th = 2 * np.pi * (np.arange(n) + 0.5 * (k % 2)) / n
            p = r * np.stack([np.cos(th), np.sin(th)])
            shell = np.pi * (b * b - a * a)
        else:
            n = max(int(round(4 * np.pi * r * r / dx**2)), 1)
            i = np.arange(n) + 0.5
            z = 1 - 2 * i / n
            phi = np.pi * (1 + 5**0.5) * i + k
            rxy = np.sqrt(1 - z * z)
            p = r * np.stack([rxy * np.cos(phi), rxy * np.sin(phi), z])
            shell = 4 / 3 * np.pi * (b**3 - a**3)
        pts.append(p)
        vol.append(np.full(n, shell / n))
    if not pts:
        return np.zeros((dim, 0)), np.zeros(0)
    return np.concatenate(pts, axis=1) + np.asarray(center, dtype=float)[:, None], np.concatenate(vol)


def annulus(center, r_in, r_out, dx):
    """The rings of the annulus (spherical shell in 3D) r_in <= r <= r_out (the module's docstring)."""
    m = max(int(round((r_out - r_in) / dx)), 1)
    edges = r_in + (r_out - r_in) * np.arange(m + 1) / m
    return shells(center, 0.5 * (edges[:-1] + edges[1:]), edges[:-1], edges[1:], dx)


def wall_rings(center, radius, inside, layers, dx):
    """The wall rings of a circle/sphere obstacle: r_k = R -/+ (k + 1/2) dx, k < layers (those with r_k > 0)."""
    k = np.arange(layers)
    r = radius - (k + 0.5) * dx if inside else radius + (k + 0.5) * dx
    keep = r > 0.0
    r = r[keep]
    return shells(center, r, np.maximum(r - 0.5 * dx, 0.0), r + 0.5 * dx, dx)


def is_rings(b):
    """Whether an obstacle (a checked table) is packed on rings."""
    return b.get("packing", "lattice") == "rings"


def obstacle_walls(obstacles, layers, dx):
    """(points (dim, n), volumes (n,)) of the ring-packed obstacles' walls, in the scene's order."""
    parts = [wall_rings(b["center"], b["semi_axes"][0], b.get("inside", True), layers, dx)
             for b in obstacles if is_rings(b)]
    return np.concatenate([p for p, _ in parts], axis=1), np.concatenate([v for _, v in parts])


def in_ring_obstacle(pts, obstacles):
    """Which points (dim, n) lie in a ring-packed obstacle's wall side (|x - c| <= R, or > R for inside =
    false): no fluid is placed there."""
    out = np.zeros(pts.shape[1], dtype=bool)
    for b in obstacles:
        if is_rings(b):
            r2 = ((pts - np.array(b["center"])[:, None]) ** 2).sum(axis=0)
            out |= (r2 <= b["semi_axes"][0] ** 2) == b.get("inside", True)
    return out


def check(data, dx, layers, err):
    """Obstacles' `packing`: "lattice" (default) or "rings", the latter on a circle/sphere (kind = "ellipse"
    with equal semi_axes) whose ring walls lie inside the domain (inside = false: R + layers dx from the centre
    on every axis). `err(section, key, message)` raises."""
    g = data["geometry"]
    lo, hi = g["domain_min"], g["domain_max"]
    eps = 1e-9 * max(abs(x) for x in hi + lo + [1.0])
    for i, b in enumerate(g["obstacles"]):
        key = f"obstacles[{i}].packing"
        packing = b.get("packing", "lattice")
        if packing not in PACKINGS:
            err("geometry", key, f"expected one of {list(PACKINGS)}, got {packing!r}")
        if packing == "lattice":
            continue
        if b["kind"] != "ellipse" or len(set(b["semi_axes"])) > 1:
            axes = f" with semi_axes {b['semi_axes']!r}" if b["kind"] == "ellipse" else ""
            err("geometry", key, f"\"rings\" is for a circle or sphere (kind = \"ellipse\", equal semi_axes), "
                f"got a {b['kind']!r}{axes}")
        reach = b["semi_axes"][0] + (0.0 if b.get("inside", True) else layers * dx)
        for ax in range(len(lo)):
            c = b["center"][ax]
            if c - reach < lo[ax] - eps or c + reach > hi[ax] + eps:
                what = "the circle" if b.get("inside", True) else f"its {layers} ring walls (dx = {dx:g} m)"
                err("geometry", key, f"{what} reach {c - reach:g} .. {c + reach:g} m on axis {'xyz'[ax]}, "
                    f"beyond the domain [{lo[ax]:g}, {hi[ax]:g}]")
