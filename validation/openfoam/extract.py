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

from . import analytic

PROBE_TIMES = (0.0225, 0.045, 0.1125, 0.225)
FRONT_T_MAX = 3.0
SHIFT_MAX = 0.3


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


def _rms(x):
    x = np.asarray(x, float)
    return float(np.sqrt(np.mean(x ** 2))) if x.size else float("nan")


def dam_break_metrics(series):
    from scipy.optimize import minimize_scalar

    T, Z = series["T"].to_numpy(), series["Z"].to_numpy()
    Te, Ze = analytic.martin_moyce_front()
    sel = Te <= FRONT_T_MAX
    Te, Ze = Te[sel], Ze[sel]

    def err(dT):
        return _rms(np.interp(Te + dT, T, Z) - Ze)

    res = minimize_scalar(err, bounds=(-SHIFT_MAX, SHIFT_MAX), method="bounded",
                          options={"xatol": 1e-4})
    tau_e, He = analytic.martin_moyce_height()
    sel = tau_e <= FRONT_T_MAX / math.sqrt(2)
    h_err = np.interp(tau_e[sel], series["tau"].to_numpy(), series["H"].to_numpy()) - He[sel]
    return {"m_front_rms": err(0.0), "m_front_rms_shifted": float(res.fun),
            "m_front_shift": float(res.x), "m_height_rms": _rms(h_err)}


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


def damped_cosine(t, m, A, beta, omega, phi):
    return m + A * np.exp(-beta * t) * np.cos(omega * t + phi)


def fit_damped_cosine(t, y, omega_guess, beta_guess=0.0):
    """curve_fit of y = m + A exp(-beta t) cos(omega t + phi); omega started from zero crossings."""
    from scipy.optimize import curve_fit

    t, y = np.asarray(t, float), np.asarray(y, float)
    m0 = float(np.mean(y[len(y) // 2:])) if len(y) > 4 else float(np.mean(y))
    s = np.sign(y - m0)
    zc = np.nonzero(s[:-1] * s[1:] < 0)[0]
    w0 = omega_guess
    if len(zc) >= 3:
        w0 = math.pi / float(np.mean(np.diff(t[zc])))
    p0 = [m0, float(y[0] - m0), max(beta_guess, 1e-6), w0, 0.0]
    popt, _ = curve_fit(damped_cosine, t, y, p0=p0, maxfev=20000)
    m, A, beta, omega, phi = (float(v) for v in popt)
    if A < 0:
        A, phi = -A, phi + math.pi
    omega = abs(omega)
    phi = (phi + math.pi) % (2 * math.pi) - math.pi
    resid = y - damped_cosine(t, *popt)
    return {"omega": omega, "beta": beta, "period": 2 * math.pi / omega, "mean": m,
            "amplitude": A, "phase": phi, "rms_residual": float(np.sqrt(np.mean(resid ** 2)))}


def droplet_metrics(series, sigma, rho, nu, R, dim):
    w_ref = analytic.drop_omega(sigma, rho, R, dim)
    b_ref = analytic.drop_damping(nu, R, dim)
    fit = fit_damped_cosine(series["t"], series["a_x"], w_ref, b_ref)
    p_ref = 2 * math.pi / w_ref
    metrics = {"m_period": fit["period"], "m_period_rel_err": (fit["period"] - p_ref) / p_ref,
               "m_damping": fit["beta"], "m_damping_rel_err": (fit["beta"] - b_ref) / b_ref}
    fit.update({"omega_ref": w_ref, "period_ref": p_ref, "beta_ref": b_ref})
    return metrics, fit


# ----------------------------------------------------------------------------------------- Poiseuille
def probe_key(t):
    return "t" + f"{t:g}".replace(".", "_")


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
        u_ref = analytic.poiseuille_series(y - y0, t, F, nu, L)
        rows.append(pd.DataFrame({"t": t, "y": y - y0, "u": u, "u_ref": u_ref}))
    return pd.concat(rows, ignore_index=True)


def poiseuille_metrics(profiles, F, nu, L, probe_times=PROBE_TIMES):
    umax = analytic.poiseuille_umax(F, nu, L)
    times = np.unique(profiles["t"].to_numpy())

    def errs(t):
        p = profiles[profiles["t"] == t]
        d = (p["u"] - p["u_ref"]).to_numpy() / umax
        return float(np.sqrt(np.mean(d ** 2))), float(np.abs(d).max())

    out = {}
    l2, linf = errs(times[-1])
    out["m_l2_steady"], out["m_linf_steady"] = l2, linf
    for tp in probe_times:
        j = np.nonzero(np.abs(times - tp) <= 1e-9 + 1e-6 * tp)[0]
        l2, linf = errs(times[j[0]]) if len(j) else (float("nan"), float("nan"))
        out["m_l2_" + probe_key(tp)], out["m_linf_" + probe_key(tp)] = l2, linf
    return out
