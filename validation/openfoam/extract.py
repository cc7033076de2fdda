"""Read interFoam results (pyvista's OpenFOAM reader) and reduce them to the SPH side's quantities.

- dam break: front x_front(t) = largest x where alpha = 0.5 is crossed along the bottom cell row (linear
  interpolation between cell centres), residual height h(t) = largest height where alpha = 0.5 is
  crossed in the first cell column; Z = x/a, T = t sqrt(2g/a), H = h/(2a), tau = t sqrt(g/a).
  Metrics against Martin & Moyce: RMS of Z over T <= 3 (unshifted, and after one fitted shift
  |dT| <= 0.3 such that Z_sim(T + dT) matches Z_exp(T)), RMS of H over tau <= 3/sqrt(2).
- droplet: semi-axes a_i = sqrt(k <(x_i - c_i)^2>) from alpha-weighted second moments (k = 4 for an
  ellipse, 5 for an ellipsoid), then a_x(t) = m + A exp(-beta t) cos(omega t + phi) fitted by
  scipy.optimize.curve_fit; period and damping against Lamb.
- Poiseuille: u_x(y) on the cell column nearest the channel's mid-length at every write time, against
  the transient series; L2 and Linf errors relative to u_max = F L^2 / (8 nu).
"""
from __future__ import annotations

import math

import numpy as np
import pandas as pd

from ..analytic import poiseuille_u
from ..metrics import dam_break_metrics, droplet_metrics, poiseuille_metrics, probe_key  # noqa: F401



def read_fields(case_dir, fields, grid=None):
    """Yield (t, {field: cell array}) for every time folder, via pyvista's OpenFOAM reader.

    When `grid` is given the reader's cell centres are checked against it (the alpha written from
    Python and every extraction rely on blockMesh's x-fastest cell order).
    """
    import pyvista as pv

    r = pv.OpenFOAMReader(str(case_dir / "case.foam"))
    r.cell_to_point_creation = False
    for n in r.patch_array_names:
        if n != "internalMesh":
            r.disable_patch_array(n)
    checked = grid is None
    for t in r.time_values:
        r.set_active_time_value(t)
        mesh = r.read()[0]
        if not checked:
            c = np.asarray(mesh.cell_centers().points, dtype=float)
            ref = grid.cell_centres()
            if c.shape != ref.shape or np.abs(c - ref).max() > 1e-3 * grid.cell_sizes().min():
                raise RuntimeError("interFoam mesh does not match the generated grid (cell order or size)")
            checked = True
        yield float(t), {f: np.asarray(mesh.cell_data[f], dtype=float) for f in fields}


def last_crossing(coord, values, level=0.5, lo=None, hi=None):
    """Largest coordinate where `values` falls through `level` (coord ascending), linear interpolation.

    Returns `lo` (default coord[0]) if no value reaches the level and `hi` (default coord[-1]) if the
    last value is still above it (the front has reached the far wall, the column the top).
    """
    above = values >= level
    if not above.any():
        return float(coord[0] if lo is None else lo)
    if above[-1]:
        return float(coord[-1] if hi is None else hi)
    i = int(np.nonzero(above[:-1] & ~above[1:])[0][-1])
    v0, v1 = values[i], values[i + 1]
    return float(coord[i] + (level - v0) / (v1 - v0) * (coord[i + 1] - coord[i]))


# ----------------------------------------------------------------------------------------- dam break
def dam_break_series(case_dir, plan, a):
    grid = plan["grid"]
    g_vec = np.array(plan["gravity"])
    g = float(np.linalg.norm(g_vec))
    vert = int(np.argmax(np.abs(g_vec)))
    x, z = grid.centres_1d(0), grid.centres_1d(vert)
    x0, z0 = grid.lines[0][0], grid.lines[vert][0]
    rows = []
    for t, f in read_fields(case_dir, ["alpha.water"], grid):
        A = np.moveaxis(f["alpha.water"].reshape(grid.shape, order="F"), vert, -1)  # (x, other, vertical)
        xf = last_crossing(x, A[:, :, 0].mean(axis=1), hi=grid.lines[0][-1])
        h = last_crossing(z, A[0, :, :].mean(axis=0), hi=grid.lines[vert][-1])
        rows.append({"t": t, "T": t * math.sqrt(2 * g / a), "Z": (xf - x0) / a,
                     "tau": t * math.sqrt(g / a), "H": (h - z0) / (2 * a)})
    return pd.DataFrame(rows)


# ----------------------------------------------------------------------------------------- droplet
def droplet_series(case_dir, plan):
    grid, dim = plan["grid"], plan["dim"]
    c = grid.cell_centres()
    w_vol = grid.cell_volumes()
    sym = set(plan["symmetry_axes"])
    k = 4.0 if dim == 2 else 5.0
    rows = []
    for t, f in read_fields(case_dir, ["alpha.water"], grid):
        w = np.clip(f["alpha.water"], 0.0, 1.0) * w_vol
        m = w.sum()
        row = {"t": t}
        for ax in range(dim):
            ctr = grid.lines[ax][0] if ax in sym else float((w * c[:, ax]).sum() / m)
            row["a_" + "xyz"[ax]] = math.sqrt(k * float((w * (c[:, ax] - ctr) ** 2).sum() / m))
        rows.append(row)
    return pd.DataFrame(rows)


# ----------------------------------------------------------------------------------------- Poiseuille
def poiseuille_profiles(case_dir, plan, L):
    grid = plan["grid"]
    F = float(np.linalg.norm(plan["body_force"]))
    nu = plan["nu_water"]
    x = grid.centres_1d(0)
    i = int(np.argmin(np.abs(x - 0.5 * (grid.lines[0][0] + grid.lines[0][-1]))))
    y = grid.centres_1d(1)
    y0 = grid.lines[1][0]
    rows = []
    for t, f in read_fields(case_dir, ["U"], grid):
        U = f["U"][:, 0].reshape(grid.shape, order="F")
        u = U[i, :, :].mean(axis=1)
        u_ref = poiseuille_u(y - y0, t, F, nu, L)
        rows.append(pd.DataFrame({"t": t, "y": y - y0, "u": u, "u_ref": u_ref}))
    return pd.concat(rows, ignore_index=True)
