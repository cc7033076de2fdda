"""Reference values the interFoam results are compared with (same formulas as the SPH side).

- Body-force Poiseuille flow between plates y = 0 and y = L, started from rest (Morris, Fox & Zhu 1997,
  J. Comput. Phys. 136:214-226):
      u(y, t) = F/(2 nu) y (L - y)
                - sum_n 4 F L^2 / (nu pi^3 (2n+1)^3) sin((2n+1) pi y / L) exp(-(2n+1)^2 pi^2 nu t / L^2)
  with u_max = F L^2 / (8 nu) at steady state. (The lead may move it to validation/analytic.py.)
- Mode-2 drop oscillation in vacuum (Rayleigh 1879; Lamb 1932 sec. 275, 355): omega^2 = 6 sigma/(rho R^3)
  for a 2D column, 8 sigma/(rho R^3) for a 3D drop; amplitude damping exp(-beta t) with
  beta = 4 nu / R^2 (2D) or 5 nu / R^2 (3D).
- Martin & Moyce (1952) Tables 2 and 6 from validation/references/experimental/.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

REFERENCE_DIR = Path(__file__).resolve().parents[1] / "references" / "experimental"


def poiseuille_series(y, t, F, nu, L, n_terms=200):
    """Transient body-force Poiseuille velocity u(y, t), m/s (y in [0, L], m; t in s)."""
    y = np.asarray(y, dtype=float)
    u = F / (2 * nu) * y * (L - y)
    k = 2 * np.arange(n_terms) + 1
    coef = 4 * F * L ** 2 / (nu * np.pi ** 3 * k ** 3) * np.exp(-(k ** 2) * np.pi ** 2 * nu * t / L ** 2)
    return u - np.sin(np.outer(y, k) * np.pi / L) @ coef


def poiseuille_umax(F, nu, L):
    return F * L ** 2 / (8 * nu)


def drop_omega(sigma, rho, R, dim):
    """Inviscid mode-2 angular frequency in vacuum, rad/s."""
    return float(np.sqrt((6.0 if dim == 2 else 8.0) * sigma / (rho * R ** 3)))


def drop_damping(nu, R, dim):
    """Lamb's weak-viscosity amplitude damping rate of mode 2, 1/s."""
    return (4.0 if dim == 2 else 5.0) * nu / R ** 2


def _read_csv(name):
    import pandas as pd

    return pd.read_csv(REFERENCE_DIR / name, comment="#")


def martin_moyce_front():
    """(T, Z) arrays of Martin & Moyce Table 2 (with (0, 1) prepended)."""
    d = _read_csv("martin_moyce_front.csv")
    return d["T"].to_numpy(float), d["Z"].to_numpy(float)


def martin_moyce_height():
    """(tau, H) arrays of Martin & Moyce Table 6 (with (0, 1) prepended)."""
    d = _read_csv("martin_moyce_height.csv")
    return d["tau"].to_numpy(float), d["H"].to_numpy(float)
