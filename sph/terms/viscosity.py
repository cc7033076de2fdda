"""Laminar viscosity.

- Morris, Fox & Zhu 1997: a_i = nu sum_j m_j (rho_i + rho_j)/(rho_i rho_j) r_ij.grad W_ij/(r^2 + eta^2) v_ij
  (= sum_j m_j cv v_ij; the pair adds m_j cv v_ij to i and -m_i cv v_ij to j), eta = physics.viscosity_eta h
  (Morris: 0.1 h). r_ij.grad W_ij = F_ij r^2, so eta = 0 leaves F_ij exactly (finite at r -> 0 wherever F
  is); eta > 0 is a viscosity too weak by a fixed fraction at every dx (an error floor).
- Second-moment correction (physics.viscosity_correction = "second_moment"): the Morris pair term times
  c_ij = (c_i + c_j)/2 (c_i alone against a wall particle), c_i = dim / M_i, M_i = -sum_j V_j F_ij r_ij^2
  over fluid and wall j (pass viscosity_moment): the discrete second moment of the kernel gradient, whose
  continuum value is dim, so the Laplacian of a quadratic field is exact on a uniform arrangement (the
  trace of the second-moment normalisation whose full tensor form is Fatehi & Manzari 2011's corrected
  Laplacian; here scalar, so pair-symmetric).
- Mueller, Charypar & Gross 2003: a_i = nu sum_j V_j (v_j - v_i) lap W_ij, with the Laplacian of the
  viscosity kernel (kernel set "mueller_2003"; any set's Laplacian in the others).
- Espanol & Revenga 2003 (SDPD, with the bulk viscosity zeta = (d + 2) eta/d that cancels their Morris-type
  term): the central pair force a_i = (d + 2) nu sum_j m_j (1/rho_i + 1/rho_j) F_ij (v_ij.r_ij) r_ij/(r^2 + 0.01 h^2),
  continuum limit nu (lap v + 2 grad div v) (isotropic fourth moment of the kernel). Its pair dissipation is
  2 mu e:e + mu (div v)^2, the Navier-Stokes shear dissipation, so a free drop damps at Lamb's rate; Morris'
  is mu |grad v|^2, half of 2 mu e:e for a potential flow (and with the missing neighbours at a free surface
  its Laplacian form is du/dn = 0 there instead of traction-free). No force on a rigid rotation, pair by pair.
  On a lattice the kernel's discrete fourth moment is not the continuum's, and no correction is applied: the
  shear viscosity is 0.80 / 0.90 / 0.95 nu at h = 1.3 / 1.6 / 2.0 dx (Wendland C2; a lattice sum of the term,
  and poiseuille_2d's steady profile 1.25x the analytic one at 10 and 20 across: a new user's, session 21).
  The second-moment correction acts on the Morris term only.
"""
from numba import njit


@njit(inline="always")
def morris_1997(F, nu, irho_i, irho_j, r2, eta2):
    """cv = F nu (1/rho_i + 1/rho_j) r^2 / (r^2 + eta^2) (eta2 = eta^2; 0: the factor is 1): a_i = m_j cv v_ij."""
    cv = F * nu * (irho_i + irho_j)
    return cv * (r2 / (r2 + eta2)) if eta2 > 0.0 else cv


@njit(inline="always")
def fatehi_2011_trace(m2, dim):
    """c_i = dim / M_i, M_i = -sum_j V_j F_ij r_ij^2 (module docstring); 1 where M_i <= 0 (no neighbour)."""
    return dim / m2 if m2 > 0.0 else 1.0


@njit(inline="always")
def fatehi_2011_pair(c_i, c_j, f_i, f_j):
    """c_ij = (c_i + c_j)/2 for a fluid pair, c_i against a wall j (f_j = 0), c_j against a wall i."""
    return 0.5 * (c_i + c_j) + 0.5 * (f_i - f_j) * (c_i - c_j)


@njit(inline="always")
def mueller_2003(nu, cl, d2f, df, q, dim):
    """nu lap W_ij = nu cl (f''(q) + (d - 1) f'(q)/q), cl = sigma_d / H^(d+2): a_i = V_j nu lap W_ij (v_j - v_i)."""
    return nu * cl * (d2f + (dim - 1) * df / q)


@njit(inline="always")
def espanol_revenga_2003(F, nu, irho_i, irho_j, ie, vr, dim):
    """cc = (d + 2) F nu (1/rho_i + 1/rho_j) (v_ij.r_ij)/(r^2 + 0.01 h^2) (ie = 1/(r^2 + 0.01 h^2), vr = v_ij.r_ij):
    a_i = m_j cc r_ij, a_j = -m_i cc r_ij."""
    return (dim + 2.0) * F * nu * (irho_i + irho_j) * ie * vr
