"""Analytic references, written once and imported by tests, the validation runner and the report.

- Poiseuille start-up between plates (Morris, Fox & Zhu 1997, J. Comput. Phys. 136:214):
  u(y,t) = F/(2 nu) y (L - y) - sum_n 4 F L^2 / (nu pi^3 (2n+1)^3) sin((2n+1) pi y/L) exp(-(2n+1)^2 pi^2 nu t/L^2)
- Couette start-up (the same paper, the plate y = L set moving at u0 at t = 0, the plate y = 0 at rest):
  u(y,t) = u0 y/L + sum_n 2 u0 (-1)^n/(n pi) sin(n pi y/L) exp(-n^2 pi^2 nu t/L^2), n >= 1
- Drop oscillation, inviscid frequency (Rayleigh 1879; Lamb 1932 sec. 275), mode n/l = 2 in vacuum:
  2D column omega^2 = n (n^2 - 1) sigma/(rho R^3); 3D drop omega^2 = l (l - 1)(l + 2) sigma/(rho R^3).
  Weak-viscosity amplitude decay exp(-beta t) (Lamb 1932 sec. 355): 2D beta = 2 n (n - 1) nu/R^2,
  3D beta = (l - 1)(2 l + 1) nu/R^2.
- Taylor-Green vortex (Taylor & Green 1937), 2D periodic: u = U sin(kx) cos(ky) e^(-2 nu k^2 t), so the
  maximum speed decays at 2 nu k^2 (8 pi^2 nu / L^2 for k = 2 pi/L) and the kinetic energy at 4 nu k^2.
- Circular Couette flow (Taylor-Couette in 2D, Landau & Lifshitz, Fluid Mechanics, sec. 18): the cylinder
  r = R1 rotating at Omega from t = 0, r = R2 at rest: steady u_theta = A r + B/r, A = -Omega R1^2/(R2^2 - R1^2),
  B = Omega R1^2 R2^2/(R2^2 - R1^2); the start-up adds sum_n c_n Phi_n(r) exp(-nu lambda_n^2 t), the
  eigenfunctions Phi_n = J1(lambda r) Y1(lambda R1) - J1(lambda R1) Y1(lambda r) of u_t = nu (u_rr + u_r/r - u/r^2)
  with Phi_n(R2) = 0, c_n the projection of -u_steady on them (weight r, by quadrature).
- Ritter (1892) dry-bed dam break front speed 2 sqrt(g h0), i.e. dZ/dT = 2 in Martin & Moyce units
  (an asymptotic upper bound for the measured front, REFERENCES.md 1.6).
"""
from functools import lru_cache

import numpy as np


def poiseuille_u(y, t, F, nu, L, n_terms=200):
    """Transient body-force Poiseuille velocity u(y, t), m/s; t = inf gives the steady parabola."""
    y = np.asarray(y, dtype=float)
    u = F / (2.0 * nu) * y * (L - y)
    if np.isinf(t):
        return u
    n = np.arange(n_terms)[:, None]
    k = 2 * n + 1
    series = 4.0 * F * L**2 / (nu * np.pi**3 * k**3) * np.sin(k * np.pi * y[None, :] / L) \
        * np.exp(-(k**2) * np.pi**2 * nu * t / L**2)
    return u - series.sum(axis=0)


def couette_u(y, t, u0, nu, L, n_terms=200):
    """Transient Couette velocity u(y, t), m/s, the wall y = L moving at u0 from t = 0 (Morris et al. 1997,
    eq. 21); t = inf gives the steady line u0 y/L."""
    y = np.asarray(y, dtype=float)
    u = u0 * y / L
    if np.isinf(t):
        return u
    n = np.arange(1, n_terms + 1)[:, None]
    series = 2.0 * u0 * (-1.0) ** n / (n * np.pi) * np.sin(n * np.pi * y[None, :] / L) \
        * np.exp(-(n**2) * np.pi**2 * nu * t / L**2)
    return u + series.sum(axis=0)


def poiseuille_umax(F, nu, L):
    """Steady centre-line velocity F L^2/(8 nu)."""
    return F * L**2 / (8.0 * nu)


def drop_omega(dim, sigma, rho, R, mode=2):
    """Inviscid angular frequency of mode `mode` of a drop in vacuum, rad/s."""
    n = mode
    c = n * (n * n - 1) if dim == 2 else n * (n - 1) * (n + 2)
    return np.sqrt(c * sigma / (rho * R**3))


def drop_damping(dim, nu, R, mode=2):
    """Lamb's weak-viscosity amplitude decay rate beta, 1/s."""
    n = mode
    c = 2 * n * (n - 1) if dim == 2 else (n - 1) * (2 * n + 1)
    return c * nu / R**2


def ritter_front_speed(g, h0):
    """Front speed of the dry-bed Ritter solution, m/s."""
    return 2.0 * np.sqrt(g * h0)


def taylor_green_decay(nu, k):
    """Decay rate 2 nu k^2 of the Taylor-Green vortex's velocity, 1/s (its kinetic energy: twice this)."""
    return 2.0 * nu * k * k


def taylor_couette_steady(r, omega, R1, R2):
    """Steady u_theta(r) = A r + B/r between the cylinder R1 rotating at omega and R2 at rest, m/s."""
    r = np.asarray(r, dtype=float)
    d = R2**2 - R1**2
    return -omega * R1**2 / d * r + omega * R1**2 * R2**2 / d / r


@lru_cache(maxsize=16)
def _taylor_couette_modes(R1, R2, n_terms):
    """(lambda_n, c_n / (omega R1)) of the start-up series: the first n_terms roots of
    J1(l R1) Y1(l R2) - J1(l R2) Y1(l R1) (bracketed on a grid of pi/(40 (R2 - R1))), c_n by 400-point
    Gauss-Legendre quadrature of -u_steady Phi_n r over [R1, R2] / that of Phi_n^2 r."""
    from scipy.optimize import brentq
    from scipy.special import j1, y1

    gap = R2 - R1

    def f(lam):
        return j1(lam * R1) * y1(lam * R2) - j1(lam * R2) * y1(lam * R1)

    grid = np.arange(1, 40 * (n_terms + 2)) * np.pi / (40 * gap)
    v = f(grid)
    k = np.nonzero(np.sign(v[:-1]) != np.sign(v[1:]))[0][:n_terms]
    lam = np.array([brentq(f, grid[i], grid[i + 1], xtol=1e-14 / gap) for i in k])
    x, w = np.polynomial.legendre.leggauss(400)
    r = R1 + 0.5 * gap * (x + 1.0)
    w = 0.5 * gap * w * r
    phi = j1(lam[:, None] * r) * y1(lam[:, None] * R1) - j1(lam[:, None] * R1) * y1(lam[:, None] * r)
    us = taylor_couette_steady(r, 1.0 / R1, R1, R2)  # omega R1 = 1
    c = -(phi * us * w).sum(axis=1) / (phi**2 * w).sum(axis=1)
    return lam, c


def taylor_couette_u(r, t, omega, R1, R2, nu, n_terms=60):
    """Transient u_theta(r, t), m/s, of the cylinder R1 set rotating at omega at t = 0 inside R2 at rest
    (the module's series); t = inf gives the steady A r + B/r."""
    r = np.asarray(r, dtype=float)
    u = taylor_couette_steady(r, omega, R1, R2)
    if np.isinf(t):
        return u
    from scipy.special import j1, y1

    lam, c = _taylor_couette_modes(float(R1), float(R2), int(n_terms))
    L, rr = lam[:, None], r[None, :]
    phi = j1(L * rr) * y1(L * R1) - j1(L * R1) * y1(L * rr)
    return u + omega * R1 * (c[:, None] * phi * np.exp(-nu * L**2 * t)).sum(axis=0)
