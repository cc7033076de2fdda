"""Density diffusion (delta-SPH), added to the continuity equation for fluid pairs:

    drho_i/dt += delta h c0 sum_j 2 (rho_i - rho_j + c_ij) F_ij V_j

- Molteni & Colagrossi 2009: c_ij = 0.
- Fourtakas et al. 2019: c_ij = rho^H_ji = rho0 ((1 + rho0 g.(r_j - r_i)/B)^(1/gamma) - 1) (Tait;
  rho0 g.(r_j - r_i)/c0^2 for the ideal gas), the hydrostatic part, so a tank at rest has almost none. Not
  antisymmetric in a pair (side j takes rho0 ((1 - x)^(1/gamma) - 1)): both sides add the power's even part, a net
  density source ~ h that lifts a still tank's level (a 1 m tank: its floor +3 % over 100 s, cases/README.md).
- Antuono et al. 2010 / Marrone et al. 2011: psi_ij = 2 (rho_j - rho_i) r_ji/r^2 - (<grad rho>_i +
  <grad rho>_j), i.e. c_ij = -(g_i + g_j).r_ij / 2 with the renormalised gradients g (pass
  density_gradient): zero for a linear density field, so it also holds a tank at rest.
- With physics.delta_eta > 0 every pair term is multiplied by r^2/(r^2 + eta^2), eta = delta_eta h
  (DualSPHysics divides the pair term by r^2 + eta^2 with eta^2 = 0.01 h^2): a near-coincident pair's
  diffusion stiffness goes to 0 instead of ~4x a lattice pair's (Wendland C2 at h = 1.3 dx: F(0)/F(dx)).
"""
import numpy as np
from numba import njit

# |x| below which fourtakas_2019's power is the binomial series to x^6 (pairs beyond it: pow in a second,
# scalar pass). The series' truncation is below (1/7) x^6 relative to (1 + x)^a - 1 for 0 < a <= 1, and
# pow(1 + x, a) - 1 loses ~1.1e-16 / |x| relative to the rounding of 1 + x: below |x| = 6.6e-3 the series
# is the more accurate of the two. x = rho0 g r / B reaches gamma H / (200 depth) for c0 = 10 sqrt(2 g depth)
# (2.3e-3 in dam_break_2d at a/dx = 20, 1.1e-3 at 40): with 1e-3 most of those pairs took the pow pass,
# 3-4x the cost of the pair pass (measured: 0.45 -> 0.13 ms at a/dx = 20, 3.5 -> 1.3 ms at 80, 1 thread).
SERIES_X = 5e-3


@njit(inline="always")
def dualsphysics_eta(r2, eta2):
    """r^2/(r^2 + eta^2), eta2 = (physics.delta_eta h)^2; 1 for eta = 0 (module docstring)."""
    return r2 / (r2 + eta2) if eta2 > 0.0 else 1.0


@njit(inline="always")
def molteni_2009(rho_i, rho_j):
    """rho_i - rho_j: Molteni's density difference of side i (side j: its negative)."""
    return rho_i - rho_j


@njit(inline="always")
def fourtakas_2019(rho0, even, odd):
    """rho^H_ji = rho0 ((1 + x)^a - 1), a = 1/gamma, from the even and odd parts of the series
    (binomial_even, binomial_odd at x = -rho0 g.r_ij / B); side j: (even, -odd)."""
    return rho0 * (even + odd)


@njit(inline="always")
def antuono_2010(gd):
    """(g_i + g_j).r_ij / 2, gd = (g_i + g_j).r_ij: subtracted on side i, added on side j."""
    return 0.5 * gd


@njit(inline="always")
def binomial_odd(x, b0, b2, b4):
    """Odd part of (1 + x)^a - 1 for |x| < SERIES_X by the binomial series to x^6 (b_k: series_coefficients),
    0 beyond. With binomial_even: (1 + x)^a - 1 = even + odd and (1 - x)^a - 1 = even - odd, so both sides of
    a pair cost one evaluation (truncation < x^6 / 7 relative, < 2.3e-15 at SERIES_X; more accurate than
    pow(1 + x, a) - 1, which loses ~1.1e-16 absolute, i.e. > 2.2e-14 relative there). Pairs beyond the series get pow in a second pass of the pair loop (a pow call in the
    loop would keep it from vectorising). Hydrostatic corrections over one support have x = rho0 g r / B ~ 1e-4 to 5e-3 (SERIES_X).
    (Two scalar functions, not one returning a pair: see sph/passes/pair_rates.py on aliases.)"""
    if abs(x) < SERIES_X:
        y = x * x
        return x * (b0 + y * (b2 + y * b4))
    return 0.0


@njit(inline="always")
def binomial_even(x, b1, b3, b5):
    """Even part of (1 + x)^a - 1 for |x| < SERIES_X, 0 beyond (see binomial_odd)."""
    if abs(x) < SERIES_X:
        y = x * x
        return y * (b1 + y * (b3 + y * b5))
    return 0.0


@njit(inline="always")
def series_coefficients(a):
    """b_k of (1 + x)^a - 1 = sum_k b_k x^k, k = 1..6: b_1 = a, b_k = b_(k-1) (a - k + 1) / k."""
    b = np.empty(6)
    b[0] = a
    for k in range(1, 6):
        b[k] = b[k - 1] * (a - k) / (k + 1)
    return b


DET_MIN = 1e-3  # antuono_2010's gradient pass: det A below this (almost no neighbours) is not inverted
