"""Error metrics: normalised L2/Linf, front RMS with a fitted time shift, damped-cosine fit, observed order.

Each function states its normalisation; gates (cases/*.gates.toml) compare these numbers with thresholds.
"""
import numpy as np
from scipy.optimize import curve_fit, minimize_scalar


def l2_linf(u, u_ref, scale):
    """(L2, Linf) of u - u_ref divided by `scale` (e.g. u_max): L2 = sqrt(mean((u - u_ref)^2))/scale."""
    e = (np.asarray(u) - np.asarray(u_ref)) / scale
    return float(np.sqrt(np.mean(e**2))), float(np.max(np.abs(e)))


def rms_against(t, x, t_ref, x_ref, t_max=None, shift=0.0):
    """RMS of x(t + shift) - x_ref(t_ref) over reference points with t_ref <= t_max (x linearly interpolated)."""
    t_ref, x_ref = np.asarray(t_ref), np.asarray(x_ref)
    m = np.ones_like(t_ref, dtype=bool) if t_max is None else t_ref <= t_max
    xi = np.interp(t_ref[m] - shift, t, x)
    return float(np.sqrt(np.mean((xi - x_ref[m]) ** 2)))


def rms_with_shift(t, x, t_ref, x_ref, t_max=None, max_shift=0.3):
    """(rms, shift): the time shift |shift| <= max_shift that minimises rms_against, and that rms.

    A positive shift means the simulation runs ahead: x_sim(T + shift) is compared with x_ref(T)
    ... i.e. the experiment started `shift` later (Martin & Moyce's gate-release delay)."""
    res = minimize_scalar(lambda s: rms_against(t, x, t_ref, x_ref, t_max, -s), bounds=(-max_shift, max_shift),
                          method="bounded", options={"xatol": 1e-4})
    return float(res.fun), float(-res.x)


def damped_cosine(t, mean, amplitude, beta, omega, phase):
    return mean + amplitude * np.exp(-beta * t) * np.cos(omega * t + phase)


def fit_damped_cosine(t, x, omega_guess):
    """Least-squares fit of x(t) = mean + A exp(-beta t) cos(omega t + phase) (scipy curve_fit).

    Returns dict(mean, amplitude, beta, omega, phase, period, residual_rms)."""
    t, x = np.asarray(t, float), np.asarray(x, float)
    mean0 = float(np.mean(x))
    A0 = float(x[0] - mean0)
    best = None
    for w0 in (omega_guess, 0.9 * omega_guess, 1.1 * omega_guess):
        try:
            p, _ = curve_fit(damped_cosine, t, x, p0=[mean0, A0, 0.1 * w0 / (2 * np.pi), w0, 0.0], maxfev=20000)
        except RuntimeError:
            continue
        r = float(np.sqrt(np.mean((damped_cosine(t, *p) - x) ** 2)))
        if best is None or r < best[1]:
            best = (p, r)
    if best is None:
        raise RuntimeError("damped-cosine fit did not converge")
    p, r = best
    mean, A, beta, omega, phase = (float(v) for v in p)
    if A < 0:
        A, phase = -A, phase + np.pi
    omega = abs(omega)
    return dict(mean=mean, amplitude=A, beta=beta, omega=omega, phase=float(phase),
                period=2 * np.pi / omega, residual_rms=r)


def observed_order(resolutions, errors):
    """Least-squares slope p of log(error) = c - p log(resolution): the observed convergence order."""
    r, e = np.asarray(resolutions, float), np.asarray(errors, float)
    ok = (e > 0) & np.isfinite(e)
    if ok.sum() < 2:
        return float("nan")
    p = np.polyfit(np.log(r[ok]), np.log(e[ok]), 1)
    return float(-p[0])
