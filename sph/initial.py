"""Initial fields of a scene (`[initial]`), by name, never by code:

hydrostatic   at rest (the default): p = rho0 |g| depth below the top of the fluid column above each particle
              when the scene has gravity (its block's top, or that of a block stacked on it, but at most dx/2 above
              the column's highest particle: sph.state.column_depths); a column capped by a solid (under a
              submerged obstacle) takes its top from its body's free surface, that of the horizontally nearest
              column of the same body that is not capped (where that lies above its own: fluid pressed against a
              lid above its body's surface keeps its own top), so p = rho0 |g| (z_s - z) under the obstacle as
              beside it; a body with no free column (a closed box, full) takes its highest top (the lid) in
              every column; rho through the inverse EOS; rho0 without gravity. A body of fluid (connected,
              across periodic axes too) that rests on nothing (no wall or obstacle the next lattice point below
              any of its particles: a block or a drop released above a floor or a pool) is in free fall,
              p = 0: rho0 (sph.state.free_falling; gravity along a non-periodic axis, blocks without
              `initial.file`). A body resting anywhere keeps rho0 |g| depth.
uniform       rho = rho0 everywhere, even with gravity (a column that starts uncompressed and rings).
taylor_green  u = U sin(k x) cos(k y), v = -U cos(k x) sin(k y) (w = 0 in 3D: the 2D vortex, extruded),
              p = rho0 U^2/4 (cos 2kx + cos 2ky), rho through the inverse EOS; k = 2 pi / (domain length in x)
              unless set. It decays as u ~ exp(-2 nu k^2 t) (Taylor & Green 1937).
Any field adds each fluid block's own `velocity`. A particle file (`initial.file`, VTP or CSV) gives
fluid particles for anything else: positions x, y(, z), velocities u, v(, w), and optionally rho.
"""
from pathlib import Path

import numpy as np

from .io import read_vtk

FIELDS = ("hydrostatic", "uniform", "taylor_green")
AXES = "xyz"
VELOCITY = "uvw"


def wavenumber(scene):
    """k of the taylor_green field, 1/m: initial.wavenumber, or 2 pi over the domain's length in x."""
    k = scene["initial"]["wavenumber"]
    g = scene["geometry"]
    return k if k > 0 else 2 * np.pi / (g["domain_max"][0] - g["domain_min"][0])


def density_from_pressure(scene, p):
    """rho from p (an array, without the background pressure) through the scene's inverse EOS (sph.eos,
    on arrays: Tait rho = rho0 (p/B + 1)^(1/gamma), B = rho0 c0^2/gamma; ideal gas rho = rho0 + p/c0^2)."""
    ph, rho0 = scene["physics"], scene["fluid"]["rho0"]
    p = np.asarray(p, dtype=np.float64)
    if ph["eos"] == "tait":
        B = rho0 * ph["c0"] ** 2 / ph["gamma"]
        return rho0 * np.maximum(p / B + 1.0, 1e-6) ** (1.0 / ph["gamma"])
    return rho0 + p / ph["c0"] ** 2


def taylor_green(scene, pos):
    """(vel (dim, n), p (n,)) of the Taylor-Green vortex at positions pos (dim, n), relative to domain_min."""
    U, k, rho0 = scene["initial"]["U"], wavenumber(scene), scene["fluid"]["rho0"]
    x = pos[0] - scene["geometry"]["domain_min"][0]
    y = pos[1] - scene["geometry"]["domain_min"][1]
    vel = np.zeros_like(pos)
    vel[0] = U * np.sin(k * x) * np.cos(k * y)
    vel[1] = -U * np.cos(k * x) * np.sin(k * y)
    p = 0.25 * rho0 * U**2 * (np.cos(2 * k * x) + np.cos(2 * k * y))
    return vel, p


def _read_vtp(path):
    """The PolyData of a .vtp file; ValueError, in one line, where VTK's reader fails on it (sph.io.read_vtk)."""
    try:
        return read_vtk(path)
    except ValueError as e:
        raise ValueError(f"{path}: not a readable VTP file ({e})") from None


def _point_array(mesh, name, path):
    """Point data `name` of a VTP as float64; ValueError naming the file and the array where it is not numbers."""
    a = np.asarray(mesh.point_data[name])
    if not (np.issubdtype(a.dtype, np.number) or a.dtype == bool):
        raise ValueError(f"{path}: point data {name!r} is not numbers ({a.dtype})")
    return a.astype(np.float64)


def read_particle_file(path, dim, rows=False):
    """(pos (dim, n), vel (dim, n), rho (n,) or None) from a CSV (columns x, y(, z), u, v(, w)[, rho]) or a
    VTP (points; point data "velocity" or "vel" with dim or 3 components; optional "rho"), of its fluid
    particles: where the file has a `tag` (a run's own particle files), those with tag 0, the walls (tag != 0)
    left out, as the scene makes its own. rows: also the file's row of each particle returned. ValueError
    names what is missing or wrong."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"{path}: file not found")
    suffix = path.suffix.lower()
    if suffix == ".csv":
        import pandas as pd

        try:  # "x, y, u, v" (a space after each comma, as cases/README writes the columns) reads as x, y, u, v
            df = pd.read_csv(path, skipinitialspace=True)
        except Exception as e:  # pandas raises several kinds for a malformed file
            raise ValueError(f"{path}: not a readable CSV ({e})") from None
        df.columns = [str(c).strip() for c in df.columns]
        need = list(AXES[:dim]) + list(VELOCITY[:dim])
        missing = [c for c in need if c not in df.columns]
        if missing:
            raise ValueError(f"{path}: missing columns {missing}; expected {need} and optionally rho, separated by "
                             f"commas (its header reads {list(df.columns)})")
        for c in need + [c for c in ("rho", "tag") if c in df.columns]:
            if not pd.api.types.is_numeric_dtype(df[c]):
                bad = int(np.flatnonzero(pd.to_numeric(df[c], errors="coerce").isna())[0])
                raise ValueError(f"{path}: column {c!r} is not a number at row {bad} ({df[c].iloc[bad]!r})")
        pos = df[list(AXES[:dim])].to_numpy(np.float64).T
        vel = df[list(VELOCITY[:dim])].to_numpy(np.float64).T
        rho = df["rho"].to_numpy(np.float64) if "rho" in df.columns else None
        tag = df["tag"].to_numpy() if "tag" in df.columns else None
    elif suffix == ".vtp":
        mesh = _read_vtp(path)
        name = next((n for n in ("velocity", "vel") if n in mesh.point_data), None)
        if name is None:
            raise ValueError(f"{path}: no point data 'velocity' (or 'vel'); has {list(mesh.point_data)}")
        pos = np.asarray(mesh.points, dtype=np.float64).T
        if dim == 2 and np.ptp(pos[2]) > 0:  # a 3D file flattened onto z = 0 would pile its columns up
            raise ValueError(f"{path}: its points' z spans [{pos[2].min():g}, {pos[2].max():g}]: a 2D scene takes "
                             "points on one plane z = const (a 2D run's own files lie on z = 0)")
        pos = pos[:dim]
        vel = _point_array(mesh, name, path).reshape(mesh.n_points, -1).T[:dim]
        if vel.shape[0] < dim:
            raise ValueError(f"{path}: point data {name!r} has {vel.shape[0]} components, need {dim}")
        rho = _point_array(mesh, "rho", path) if "rho" in mesh.point_data else None
        if rho is not None and rho.ndim > 1 and rho.shape[1] != 1:
            raise ValueError(f"{path}: point data 'rho' has {rho.shape[1]} components, need 1")
        rho = rho.ravel() if rho is not None else None
        tag = _point_array(mesh, "tag", path).ravel() if "tag" in mesh.point_data else None
    else:
        raise ValueError(f"{path}: expected a .csv or .vtp file")
    if pos.shape[1] == 0:
        raise ValueError(f"{path}: holds no particle")
    index = np.arange(pos.shape[1])
    if tag is not None:
        index = np.flatnonzero(tag == 0)
        if index.size == 0:
            raise ValueError(f"{path}: holds no fluid particle (every point's tag is not 0: walls)")
        pos, vel = pos[:, index], vel[:, index]
        rho = rho[index] if rho is not None else None
    for what, a in (("positions", pos), ("velocities", vel), ("rho", rho)):
        if a is not None and not np.all(np.isfinite(a)):
            bad = int(index[np.flatnonzero(~np.all(np.isfinite(np.atleast_2d(a)), axis=0))[0]])
            raise ValueError(f"{path}: {what} not finite (NaN or inf), first at row {bad}")
    if rho is not None and np.any(rho <= 0):
        raise ValueError(f"{path}: rho must be > 0")
    out = np.ascontiguousarray(pos), np.ascontiguousarray(vel), rho
    return out + (index,) if rows else out
