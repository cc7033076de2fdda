"""Error metrics shared by every solver (SPH and interFoam): each takes a time series or profile table
and returns named numbers `m_<name>` with a stated normalisation; gates compare them with thresholds.

- Dam break (Martin & Moyce units): front RMS of Z over T <= 3, unshifted and after the one time shift
  |dT| <= 0.3 that minimises it (the experiment's gate-release delay); height RMS of H over the same
  window (tau <= 3/sqrt(2)).
- Drop: damped-cosine fit a_x(t) = m + A exp(-beta t) cos(omega t + phi) (scipy curve_fit), period and
  damping relative to Rayleigh/Lamb.
- Drop at rest (droplet_rest_metrics): inside pressure against sigma/R, spurious speeds over the mode-2
  peak speed, the shape moment m4 left at the end.
- Poiseuille, Couette: L2 = sqrt(mean((u - u_ref)^2))/u_max and Linf = max|u - u_ref|/u_max at each probe
  time and at the last time (steady state); u_max the centre-line speed, resp. the wall's.
- Cavity: RMS of (u - u_Ghia)/U over Ghia et al.'s points of each centre line (each line's two wall points,
  where the profile is the boundary condition, left out: 15 a line), and of both lines together.
- Convergence: observed order = least-squares slope of log(error) against log(resolution).
"""
import math

import numpy as np

from . import analytic
from .references import lobovsky_pressure, martin_moyce_front, martin_moyce_height

PROBE_TIMES = (0.0225, 0.045, 0.1125, 0.225)  # s, Morris et al. 1997's profile times
# the channels' "_steady" metrics need the analytic start-up at t_end within this fraction of the velocity scale
# of its steady profile (profile_metrics); cases/poiseuille_2d.toml and couette_2d.toml end at 5e-5 of it
STEADY_TOL = 1e-3
FRONT_T_MAX = 3.0
SHIFT_MAX = 0.3
# a record must reach the last reference point that a metric compares, with at least this many samples up to it:
# a dam break run to t_end = 0.1 s held its last front flat to T = 3 (np.interp) and reported m_front_rms 0.585,
# one with output.interval 0.5 s (two samples) 1.51 (a new user's, session 21); NaN now, which no gate passes
MIN_SAMPLES = 10


def _covers(x, x_ref_max):
    """Whether a record's x (time) reaches x_ref_max with MIN_SAMPLES samples up to it."""
    x = np.asarray(x, float)
    return x.size > 0 and np.nanmax(x) >= x_ref_max - 1e-12 and np.count_nonzero(x <= x_ref_max) >= MIN_SAMPLES


def rms(x):
    x = np.asarray(x, float)
    return float(np.sqrt(np.mean(x**2))) if x.size else float("nan")


def l2_linf(u, u_ref, scale):
    """(L2, Linf) of (u - u_ref)/scale."""
    e = (np.asarray(u, float) - np.asarray(u_ref, float)) / scale
    return rms(e), float(np.max(np.abs(e)))


def observed_order(resolutions, errors):
    """Least-squares slope p of log(error) = c - p log(resolution)."""
    r, e = np.asarray(resolutions, float), np.asarray(errors, float)
    ok = (e > 0) & np.isfinite(e) & (r > 0)
    if ok.sum() < 2:
        return float("nan")
    return float(-np.polyfit(np.log(r[ok]), np.log(e[ok]), 1)[0])


# ---- dam break ---------------------------------------------------------------------------------------
def front_metrics(T, Z):
    """Front errors of Z(T) (Z = x_front/a, T = t sqrt(2g/a)) against Martin & Moyce over T <= 3: the RMS
    of Z - Z_exp unshifted, and at the one shift |dT| <= 0.3 that minimises it (m_front_rms_shifted,
    m_front_shift). NaN for a record that does not cover the reference's T (_covers)."""
    from scipy.optimize import minimize_scalar

    T, Z = np.asarray(T, float), np.asarray(Z, float)
    Te, Ze = martin_moyce_front()
    sel = Te <= FRONT_T_MAX
    Te, Ze = Te[sel], Ze[sel]
    if not _covers(T, Te.max()):
        return dict.fromkeys(("m_front_rms", "m_front_rms_shifted", "m_front_shift"), math.nan)

    def err(dT):
        return rms(np.interp(Te + dT, T, Z) - Ze)

    res = minimize_scalar(err, bounds=(-SHIFT_MAX, SHIFT_MAX), method="bounded", options={"xatol": 1e-4})
    return {"m_front_rms": err(0.0), "m_front_rms_shifted": float(res.fun), "m_front_shift": float(res.x)}


def dam_break_span():
    """(T, tau) of the last Martin & Moyce points the front and height metrics compare: a record must reach
    both, with MIN_SAMPLES samples up to them (_covers)."""
    Te, tau_e = martin_moyce_front()[0], martin_moyce_height()[0]
    return float(Te[Te <= FRONT_T_MAX].max()), float(tau_e[tau_e <= FRONT_T_MAX / math.sqrt(2)].max())


def dam_break_metrics(series):
    """Front and height errors of a series with columns T, Z, tau, H against Martin & Moyce."""
    tau_e, He = martin_moyce_height()
    sel = tau_e <= FRONT_T_MAX / math.sqrt(2)
    tau = series["tau"].to_numpy(float)
    h_err = np.interp(tau_e[sel], tau, series["H"].to_numpy(float)) - He[sel]
    height = rms(h_err) if _covers(tau, tau_e[sel].max()) else math.nan
    return {**front_metrics(series["T"], series["Z"]), "m_height_rms": height}


# ---- drop ------------------------------------------------------------------------------------------
def damped_cosine(t, m, A, beta, omega, phi):
    return m + A * np.exp(-beta * t) * np.cos(omega * t + phi)


def fit_damped_cosine(t, y, omega_guess, beta_guess=0.0):
    """curve_fit of y = m + A exp(-beta t) cos(omega t + phi); omega started from zero crossings."""
    from scipy.optimize import curve_fit

    t, y = np.asarray(t, float), np.asarray(y, float)
    ok = np.isfinite(t) & np.isfinite(y)
    t, y = t[ok], y[ok]
    if len(t) < 6:  # five parameters: a run too short for them (sph run with a short t_end) has no fit, not a crash
        return dict.fromkeys(("omega", "beta", "period", "mean", "amplitude", "phase", "rms_residual"), math.nan)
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
            "amplitude": A, "phase": phi, "rms_residual": float(np.sqrt(np.mean(resid**2)))}


def droplet_metrics(series, sigma, rho, nu, R, dim, mode=2):
    """(metrics, fit) of the mode amplitude eps(t) (a polar-mode drop) or else the semi-axis a_x(t) against
    Rayleigh/Lamb's mode `mode` in vacuum."""
    w_ref = analytic.drop_omega(dim, sigma, rho, R, mode)
    b_ref = analytic.drop_damping(dim, nu, R, mode)
    fit = fit_damped_cosine(series["t"], series["eps" if "eps" in series else "a_x"], w_ref, b_ref)
    p_ref = 2 * math.pi / w_ref
    metrics = {"m_period": fit["period"], "m_period_rel_err": (fit["period"] - p_ref) / p_ref,
               "m_damping": fit["beta"], "m_damping_rel_err": (fit["beta"] - b_ref) / b_ref}
    fit.update({"omega_ref": float(w_ref), "period_ref": float(p_ref), "beta_ref": float(b_ref), "mode": mode})
    return metrics, fit


MODE2_EPS = 0.05  # the initial deformation of cases/droplet_2d.toml: its peak speed eps R omega_2 scales the
                  # spurious speeds of a drop at rest


def droplet_rest_metrics(series, sigma, rho, R, dim):
    """A drop at rest over the second half of the run: inside pressure against Laplace's sigma (d-1)/R
    (relative error of its mean), the largest speed (m/s, and over the mode-2 peak speed
    MODE2_EPS R omega_2 of the oscillating case), and |m4| at the end over |m4| at t = 0 (the
    non-circular part of the shape that is left)."""
    t = series["t"].to_numpy(float)
    late = series[t >= 0.5 * t.max()]
    p_ref = sigma * (dim - 1) / R
    u_peak = MODE2_EPS * R * analytic.drop_omega(dim, sigma, rho, R)
    m4_0 = abs(float(series["m4"].iloc[0]))
    return {"m_pressure_rel_err": float((late["p_inside"].mean() - p_ref) / p_ref),
            "m_spurious_speed": float(late["u_max"].max()),
            "m_spurious_speed_ratio": float(late["u_max"].max() / u_peak),
            "m_spurious_rms_ratio": float(late["u_rms"].max() / u_peak),
            "m_shape_m4": abs(float(series["m4"].iloc[-1])),
            "m_shape_m4_ratio": abs(float(series["m4"].iloc[-1])) / m4_0 if m4_0 > 1e-3 else float("nan")}


# ---- Taylor-Green vortex ---------------------------------------------------------------------------
def decay_rate(t, y):
    """-slope of a least-squares line through log y(t): the rate of y ~ exp(-rate t)."""
    t, y = np.asarray(t, float), np.asarray(y, float)
    ok = np.isfinite(t) & np.isfinite(y) & (y > 0)
    if np.count_nonzero(ok) < 3 or np.ptp(t[ok]) <= 0.0:  # too short a record for a rate: none, not a crash
        return math.nan
    return float(-np.polyfit(t[ok], np.log(y[ok]), 1)[0])


def taylor_green_amplitude(x, y, u, v, w, k):
    """The vortex's amplitude A = sum w (u m_u + v m_v) / sum w (m_u^2 + m_v^2), the w-weighted projection of
    the velocity on the mode m = (sin kx cos ky, -cos kx sin ky) at the points (x, y) relative to domain_min
    (w: particle masses for SPH, cell volumes for icoFoam); U e^(-2 nu k^2 t) exactly for the exact solution."""
    mode_u, mode_v = np.sin(k * x) * np.cos(k * y), -np.cos(k * x) * np.sin(k * y)
    return float((w * (u * mode_u + v * mode_v)).sum() / (w * (mode_u**2 + mode_v**2)).sum())


def with_taylor_green_reference(series, nu, k):
    """series (t, amplitude, umax, ekin) with the exact decay from each one's first value beside it: amplitude_ref,
    umax_ref at the rate 2 nu k^2, ekin_ref at twice that (Taylor & Green 1937)."""
    ref = analytic.taylor_green_decay(nu, k)
    series = series.copy()
    series["amplitude_ref"] = series["amplitude"].iloc[0] * np.exp(-ref * series["t"])
    series["umax_ref"] = series["umax"].iloc[0] * np.exp(-ref * series["t"])
    series["ekin_ref"] = series["ekin"].iloc[0] * np.exp(-2 * ref * series["t"])
    return series


def taylor_green_metrics(series, nu, k):
    """Decay rates of the vortex's amplitude, of the maximum speed (both against 2 nu k^2) and of the
    kinetic energy (against 4 nu k^2)."""
    ref = analytic.taylor_green_decay(nu, k)
    r_a = decay_rate(series["t"], series["amplitude"])
    r_u, r_e = decay_rate(series["t"], series["umax"]), decay_rate(series["t"], series["ekin"])
    return {"m_decay_amplitude": r_a, "m_decay_amplitude_rel_err": (r_a - ref) / ref,
            "m_decay_umax": r_u, "m_decay_umax_rel_err": (r_u - ref) / ref,
            "m_decay_ekin": r_e, "m_decay_ekin_rel_err": (r_e - 2 * ref) / (2 * ref)}


# ---- impact pressure ------------------------------------------------------------------------------
IMPACT_LEVEL = 0.5     # p/(rho g H) that marks the first impact: above the hydrostatic film of the front
IMPACT_WINDOW = 0.5    # t sqrt(g/H) after it in which the first impact's peak is taken
# t sqrt(g/H) over which the first impact's pressure impulse is integrated: the window of the peak, chosen
# before the impulse was; 88 ms at H = 0.3 m, 10 x H/c0 of SPH's water at c0 = 35 m/s (its acoustic
# ringing is inside it, so the impulse is the momentum the wall takes, whatever c0), and in the experiment
# the decay of the impact to the quasi-static run-up pressure (about 1 rho g H at its end). A window's end
# at the pressure's first fall below a level is ill-posed for a weakly compressible record, which rings
# through zero within a millisecond of the peak.
IMPULSE_WINDOW = IMPACT_WINDOW


def first_impact(t_nd, p_nd, level=IMPACT_LEVEL, window=IMPACT_WINDOW):
    """(time, peak) of a pressure record's first impact: the first up-crossing of `level` (linearly
    interpolated) and the largest p within `window` after it; (nan, nan) if it never gets there. A NaN
    sample (a probe with no fluid within its support) counts as p = 0."""
    t, p = np.asarray(t_nd, float), np.nan_to_num(np.asarray(p_nd, float), nan=0.0)  # NaN: no fluid there, p = 0
    up = np.nonzero((p[:-1] < level) & (p[1:] >= level))[0]
    if not len(up):
        return math.nan, math.nan
    i = up[0]
    ti = t[i] + (level - p[i]) * (t[i + 1] - t[i]) / (p[i + 1] - p[i])
    sel = (t >= t[i]) & (t <= ti + window)
    return float(ti), float(np.max(p[sel]))


def impact_impulse(t_nd, p_nd, t0, window=IMPULSE_WINDOW):
    """Pressure impulse of the first impact, I = int_t0^(t0 + window) p dt in units of rho g H sqrt(H/g)
    (p/(rho g H) integrated over t sqrt(g/H)): the trapezoidal rule over the record's samples in the window
    and its two ends interpolated; NaN samples count as p = 0, a record sorted by t first (stably: the
    digitised experiment has several points at one time on its rising edge). nan if t0 is nan.

    Why the impulse beside the peak: in pressure-impulse theory (Cooker & Peregrine 1995, J. Fluid Mech.
    290:193-229) the impulse of an impact is set by the flow's geometry and momentum, P = rho U L, while
    the peak depends on how fast that momentum is stopped (compressibility, air, the wall's stiffness), so
    impulses repeat where peaks scatter. Over a window much longer than the acoustic times it is the same
    in a weakly compressible and in an incompressible solver."""
    if not math.isfinite(t0):
        return math.nan
    return float(impulse_curve(t_nd, p_nd, t0, window)[1][-1])


def impulse_curve(t_nd, p_nd, t0, window=IMPULSE_WINDOW):
    """(s, I(s)) for 0 <= s <= window: the running impulse int_t0^(t0 + s) p dt at the record's samples in
    the window (the curve whose end is impact_impulse); NaN samples count as p = 0."""
    t, p = np.asarray(t_nd, float), np.nan_to_num(np.asarray(p_nd, float), nan=0.0)
    o = np.argsort(t, kind="stable")
    t, p = t[o], p[o]
    inside = (t > t0) & (t < t0 + window)
    tt = np.concatenate([[t0], t[inside], [t0 + window]])
    pp = np.concatenate([[np.interp(t0, t, p)], p[inside], [np.interp(t0 + window, t, p)]])
    return tt - t0, np.concatenate([[0.0], np.cumsum(0.5 * (pp[1:] + pp[:-1]) * np.diff(tt))])


def impact_metrics(series):
    """Per sensor k (columns p_<k> of a (t_nd, p_<k>) table): m_impact_time_s<k>, m_impact_peak_s<k>,
    m_impact_impulse_s<k> (impact_impulse from the first impact's time) and their relative errors against
    the same measures of Lobovsky et al. (2014)'s record of that sensor."""
    out = {}
    for col in [c for c in series.columns if c.startswith("p_")]:
        k = col[2:]
        t, p = first_impact(series["t_nd"], series[col])
        imp = impact_impulse(series["t_nd"], series[col], t)
        te_rec, pe_rec = lobovsky_pressure(int(k))
        te, pe = first_impact(te_rec, pe_rec)
        ie = impact_impulse(te_rec, pe_rec, te)
        out.update({f"m_impact_time_s{k}": t, f"m_impact_peak_s{k}": p, f"m_impact_impulse_s{k}": imp,
                    f"m_impact_time_rel_err_s{k}": (t - te) / te, f"m_impact_peak_rel_err_s{k}": (p - pe) / pe,
                    f"m_impact_impulse_rel_err_s{k}": (imp - ie) / ie})
    return out


# ---- Poiseuille ------------------------------------------------------------------------------------
def probe_key(t):
    return "t" + f"{t:g}".replace(".", "_")


def poiseuille_metrics(profiles, F, nu, L, probe_times=PROBE_TIMES):
    """L2/Linf relative to u_max at the probe times and at the last time of a (t, y, u, u_ref) table; the
    last time's only where the flow is steady by then (profile_metrics)."""
    return profile_metrics(profiles, analytic.poiseuille_umax(F, nu, L), probe_times,
                           steady_u=lambda y: analytic.poiseuille_u(y, math.inf, F, nu, L))


def couette_metrics(profiles, u0, probe_times=PROBE_TIMES, L=None):
    """L2/Linf relative to the wall speed u0 at the probe times and at the last time (steady: with the gap
    L given, only where the start-up has reached the steady line u0 y / L by then, profile_metrics)."""
    steady_u = None if L is None else (lambda y: u0 * np.asarray(y, float) / L)
    return profile_metrics(profiles, abs(u0), probe_times, steady_u=steady_u)


def start_up_left(profiles, steady_u, scale):
    """max |u_ref(y, t_end) - u_steady(y)| / scale over the last time's rows of a (t, y, u, u_ref) table: how
    far the analytic start-up still is from its steady profile when the run ends."""
    p = profiles[profiles["t"] == profiles["t"].max()]
    return float(np.max(np.abs(p["u_ref"].to_numpy(float) - steady_u(p["y"].to_numpy(float))))) / scale


def profile_metrics(profiles, umax, probe_times=PROBE_TIMES, steady_u=None):
    """m_l2_/m_linf_ at the last time (_steady) and at each probe time (_t<time>) of a (t, y, u, u_ref)
    table, relative to the velocity scale umax. With steady_u (y -> the steady profile), "_steady" is NaN
    where the start-up reference at the last time is more than STEADY_TOL umax from it (start_up_left): the
    run ended before the flow was steady, and its last profile measures the start-up, not the steady state
    (a new user's 2 mm channel run to 0.1 s, 0.3 u_max short of steady, reported 0.3 % "steady", session 24).
    The probe times are Morris et al.'s, in seconds whatever the channel: NaN past t_end."""
    times = np.unique(profiles["t"].to_numpy())

    def errs(t):
        p = profiles[profiles["t"] == t]
        return l2_linf(p["u"], p["u_ref"], umax)

    out = {}
    out["m_l2_steady"], out["m_linf_steady"] = errs(times[-1])
    if steady_u is not None and start_up_left(profiles, steady_u, umax) > STEADY_TOL:
        out["m_l2_steady"] = out["m_linf_steady"] = float("nan")
    for tp in probe_times:
        j = np.nonzero(np.abs(times - tp) <= 1e-9 + 1e-6 * tp)[0]
        l2, linf = errs(times[j[0]]) if len(j) else (float("nan"), float("nan"))
        out["m_l2_" + probe_key(tp)], out["m_linf_" + probe_key(tp)] = l2, linf
    return out


# ---- lid-driven cavity -------------------------------------------------------------------------------
def cavity_metrics(u_line, v_line, ghia_u, ghia_v):
    """Centre-line RMS errors over the lid speed: u_line (y, u) at x = L/2 and v_line (x, v) at y = L/2
    (both over L and U, sorted), interpolated linearly at Ghia et al.'s interior points ((y, u), (x, v))."""
    eu = np.interp(ghia_u[0], u_line[0], u_line[1]) - ghia_u[1]
    ev = np.interp(ghia_v[0], v_line[0], v_line[1]) - ghia_v[1]
    return {"m_centreline_rms_u": rms(eu), "m_centreline_rms_v": rms(ev),
            "m_centreline_rms": rms(np.concatenate([eu, ev])),
            "m_centreline_max": float(np.max(np.abs(np.concatenate([eu, ev]))))}
