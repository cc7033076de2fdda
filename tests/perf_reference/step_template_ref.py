"""The SPH right-hand side, written once for every configuration and specialised by `sph.scheme`.

`sph.scheme` copies this file into a cache directory with the CONFIG block replaced by constants for
one scene (dimension, periodic axes, the terms present, the kernel). Numba treats module globals as
compile-time constants, so `if VISC == MORRIS:` and `for k in range(DIM)` are resolved when compiling:
the step contains only the scene's terms, and the generated file is a real module, so `cache=True`
keeps it compiled across processes (closures are not cacheable, numba#6264).

Equations (r_ij = r_i - r_j, grad W_ij = F_ij r_ij with F_ij = W'(r)/r, V_j = m_j/rho_j):
- continuity  drho_i/dt = sum_j m_j (v_i - v_j).grad W_ij                               (Monaghan 1992)
- delta-SPH   + delta h c0 sum_j 2 (rho_i - rho_j + rho^H_ji) F_ij V_j, fluid pairs     (Molteni & Colagrossi
  2009; rho^H_ji = rho0((1 + rho0 g.(r_j - r_i)/B)^(1/gamma) - 1) in Fourtakas et al. 2019, 0 in Molteni)
- pressure    a_i = -sum_j m_j (p_i/rho_i^2 + p_j/rho_j^2) grad W_ij
- viscosity   Mueller et al. 2003: a_i = nu sum_j V_j (v_j - v_i) lap W_ij
              Morris et al. 1997:  a_i = nu sum_j m_j (rho_i + rho_j)/(rho_i rho_j) r_ij.grad W_ij/(r^2 + 0.01 h^2) v_ij
- artificial  Monaghan 1992: Pi_ij = -alpha c0 mu_ij / rho_ij, mu_ij = h v_ij.r_ij/(r^2 + 0.01 h^2) if v_ij.r_ij < 0
- surface     n_i = sum_j V_j grad W_ij (colour gradient, c = 1 in the fluid);
  tension     CSF (Morris 2000): kappa_i = -sum_j w_j V_j (nhat_j - nhat_i).grad W_ij / sum_j w_j V_j W_ij,
              a_i = w_i sigma kappa_i n_i / rho_i, with w a ramp from 0 at |n| h = threshold to 1 at twice it
              (Morris uses a step; see _surface_weight).
              Mueller et al. 2003: a_i = -sigma lap(c)_i n_i/|n_i| / rho_i, lap(c)_i = sum_j V_j lap W_ij.
- shifting    Sun et al. 2017 (see colour_normals), applied to positions after each step.
- walls       Adami, Hu & Adams 2012: p_w = (sum_f p_f W_wf + g.sum_f rho_f r_wf W_wf)/sum_f W_wf,
              clipped below at p_b, rho_w from the inverse EOS, ghost velocity 2 v_w - vtilde (no slip) or vtilde (free slip).
"""
import math

import numpy as np
from numba import njit, prange

from perf_reference_neighbours import min_image, wrap_cell

# ==== CONFIG (replaced by sph.scheme) ====
DIM = 2
PX, PY, PZ = False, False, False
EOS = 0                   # 0 tait, 1 ideal gas
DENSITY_SUM = False
DIFFUSION = 0             # 0 none, 1 molteni_2009, 2 fourtakas_2019
VISC = 2                  # 0 none, 1 mueller_2003, 2 morris_1997
ART_VISC = False
GRAVITY = True
BODY = False
ST = 0                    # 0 none, 1 csf_morris_2000, 2 colour_field_mueller_2003
NO_SLIP = True
SHIFT = False
from sph.kernels import wendland_c2_f as W_F, wendland_c2_df as W_DF, wendland_c2_d2f as W_D2F
from sph.kernels import wendland_c2_df as G_DF
from sph.kernels import wendland_c2_df as L_DF, wendland_c2_d2f as L_D2F
SW, SG, SL = 2.228169203286535, 2.228169203286535, 2.228169203286535
# ==== END CONFIG ====

MUELLER, MORRIS = 1, 2
CSF, CMUELLER = 1, 2
NB = 27 if DIM == 3 else 9
# indices into the parameter vector `prm` (see sph.scheme.PARAMS)
I_H, I_h, I_RHO0, I_C0, I_GAMMA, I_PB, I_NU, I_ALPHA, I_DELTA, I_SIGMA, I_THR = range(11)
I_G, I_F, I_L = 11, 14, 17
I_DX, I_SHIFT, I_SHIFT_FS = 20, 21, 22


@njit(inline="always")
def _pressure(rho, prm):
    rho0, c0, gamma, pb = prm[I_RHO0], prm[I_C0], prm[I_GAMMA], prm[I_PB]
    if EOS == 0:
        B = rho0 * c0 * c0 / gamma
        return B * ((rho / rho0) ** gamma - 1.0) + pb
    return c0 * c0 * (rho - rho0) + pb


@njit(inline="always")
def _density(p, prm):
    rho0, c0, gamma, pb = prm[I_RHO0], prm[I_C0], prm[I_GAMMA], prm[I_PB]
    if EOS == 0:
        B = rho0 * c0 * c0 / gamma
        x = (p - pb) / B + 1.0
        if x < 1e-6:
            x = 1e-6
        return rho0 * x ** (1.0 / gamma)
    return rho0 + (p - pb) / (c0 * c0)


@njit(inline="always")
def _surface_weight(nmag, thr):
    """0 below |n| = thr, 1 above 2 thr, linear between: surface terms switch on smoothly, so a particle
    whose neighbourhood opens does not get a sudden force (a threshold step pumps energy into the drop)."""
    x = nmag / thr - 1.0
    return 0.0 if x <= 0.0 else (1.0 if x >= 1.0 else x)


@njit(inline="always")
def _cell_range(pos, i, c, start, lo, cell, ncell):
    """Start and end of the c-th neighbour cell (0 <= c < NB) of particle i; empty if outside."""
    ox = c % 3 - 1
    oy = (c // 3) % 3 - 1
    cx = wrap_cell(min(max(int((pos[0, i] - lo[0]) / cell[0]), 0), ncell[0] - 1) + ox, ncell[0], PX)
    cy = wrap_cell(min(max(int((pos[1, i] - lo[1]) / cell[1]), 0), ncell[1] - 1) + oy, ncell[1], PY)
    cz = 0
    if DIM == 3:
        oz = c // 9 - 1
        cz = wrap_cell(min(max(int((pos[2, i] - lo[2]) / cell[2]), 0), ncell[2] - 1) + oz, ncell[2], PZ)
    if cx < 0 or cy < 0 or cz < 0:
        return 0, 0
    k = cx + ncell[0] * (cy + ncell[1] * cz)
    return start[k], start[k + 1]


@njit(inline="always")
def _sep(pos, i, j, prm):
    """r_i - r_j by components (minimum image on periodic axes) and |r_ij|^2."""
    dx = min_image(pos[0, i] - pos[0, j], prm[I_L], PX)
    dy = min_image(pos[1, i] - pos[1, j], prm[I_L + 1], PY)
    dz = 0.0
    if DIM == 3:
        dz = min_image(pos[2, i] - pos[2, j], prm[I_L + 2], PZ)
    return dx, dy, dz, dx * dx + dy * dy + dz * dz


@njit(cache=True, parallel=True)
def equation_of_state(rho, fl, p, prm):
    for i in prange(rho.shape[0]):
        if fl[i] > 0.0:
            p[i] = _pressure(rho[i], prm)


@njit(cache=True, parallel=True)
def density_summation(pos, mass, fl, rho, start, lo, cell, ncell, prm):
    """rho_i = sum_j m_j W_ij over fluid and wall particles, for fluid i."""
    H = prm[I_H]
    cw = SW / H ** DIM
    n = rho.shape[0]
    for i in prange(n):
        if fl[i] == 0.0:
            continue
        s = 0.0
        for c in range(NB):
            a, b = _cell_range(pos, i, c, start, lo, cell, ncell)
            for j in range(a, b):
                dx, dy, dz, r2 = _sep(pos, i, j, prm)
                if r2 < H * H:
                    s += mass[j] * W_F(math.sqrt(r2) / H)
        rho[i] = cw * s


@njit(cache=True, parallel=True)
def wall_extrapolation(pos, vel, rho, p, fl, start, lo, cell, ncell, prm):
    """Adami et al. 2012 wall pressure, density and ghost velocity, for wall particles."""
    H = prm[I_H]
    gx, gy, gz = prm[I_G], prm[I_G + 1], prm[I_G + 2]
    n = rho.shape[0]
    for w in prange(n):
        if fl[w] > 0.0:
            continue
        sw = 0.0
        spw = 0.0
        srx = 0.0
        sry = 0.0
        srz = 0.0
        svx = 0.0
        svy = 0.0
        svz = 0.0
        for c in range(NB):
            a, b = _cell_range(pos, w, c, start, lo, cell, ncell)
            for j in range(a, b):
                if fl[j] == 0.0:
                    continue
                dx, dy, dz, r2 = _sep(pos, w, j, prm)
                if r2 >= H * H:
                    continue
                wq = W_F(math.sqrt(r2) / H)
                sw += wq
                spw += p[j] * wq
                rw = rho[j] * wq
                srx += rw * dx
                sry += rw * dy
                svx += vel[0, j] * wq
                svy += vel[1, j] * wq
                if DIM == 3:
                    srz += rw * dz
                    svz += vel[2, j] * wq
        if sw > 0.0:
            pw = spw
            if GRAVITY:
                pw += gx * srx + gy * sry + gz * srz
            pw /= sw
            if pw < prm[I_PB]:
                pw = prm[I_PB]  # no suction from a wall: a free surface beside it would stick and climb
            p[w] = pw
            rho[w] = _density(pw, prm)
            sgn = -1.0 if NO_SLIP else 1.0
            vel[0, w] = sgn * svx / sw
            vel[1, w] = sgn * svy / sw
            if DIM == 3:
                vel[2, w] = sgn * svz / sw
        else:
            p[w] = prm[I_PB]
            rho[w] = prm[I_RHO0]
            for k in range(DIM):
                vel[k, w] = 0.0


@njit(cache=True, parallel=True)
def colour_normals(pos, mass, rho, fl, start, lo, cell, ncell, prm, nhat, nmag, shift):
    """Colour gradient n_i = sum_j V_j grad W_ij over fluid j: unit normal nhat (into the fluid), |n|.

    With SHIFT, also the direction of the particle shift of Sun et al. 2017 (delta+-SPH), over fluid and
    wall j: shift_i = -(2h)^2 sum_j (1 + R (W_ij/W(dx))^4) V_j grad W_ij, R = 0.2, with its normal
    component removed where |n| h > the free-surface threshold (the surface may not be shifted across
    itself). The step applies dr_i = C (|u|max dt / h) shift_i, i.e. Sun's CFL Ma (2h)^2 for C = 1.
    """
    H = prm[I_H]
    h = prm[I_h]
    cg = SG / H ** (DIM + 1)
    w_dx = W_F(prm[I_DX] / H)
    n = rho.shape[0]
    for i in prange(n):
        nx = 0.0
        ny = 0.0
        nz = 0.0
        sx = 0.0
        sy = 0.0
        sz = 0.0
        if fl[i] > 0.0:
            for c in range(NB):
                a, b = _cell_range(pos, i, c, start, lo, cell, ncell)
                for j in range(a, b):
                    if j == i:
                        continue
                    dx, dy, dz, r2 = _sep(pos, i, j, prm)
                    if r2 >= H * H:
                        continue
                    r = math.sqrt(r2)
                    q = r / H
                    F = cg * G_DF(q) / r * mass[j] / rho[j]
                    if fl[j] > 0.0:
                        nx += F * dx
                        ny += F * dy
                        nz += F * dz
                    if SHIFT:
                        wr = W_F(q) / w_dx
                        wr *= wr
                        fs = F * (1.0 + 0.2 * wr * wr)
                        sx += fs * dx
                        sy += fs * dy
                        sz += fs * dz
        m = math.sqrt(nx * nx + ny * ny + nz * nz)
        nmag[i] = m
        inv = 1.0 / m if m > 0.0 else 0.0
        nhat[0, i] = nx * inv
        nhat[1, i] = ny * inv
        if DIM == 3:
            nhat[2, i] = nz * inv
        if SHIFT:
            c = -4.0 * h * h
            sx *= c
            sy *= c
            sz *= c
            if m * h > prm[I_SHIFT_FS]:
                d = sx * nhat[0, i] + sy * nhat[1, i]
                if DIM == 3:
                    d += sz * nhat[2, i]
                sx -= d * nhat[0, i]
                sy -= d * nhat[1, i]
                if DIM == 3:
                    sz -= d * nhat[2, i]
            shift[0, i] = sx
            shift[1, i] = sy
            if DIM == 3:
                shift[2, i] = sz


@njit(cache=True, parallel=True)
def interactions(pos, vel, rho, p, mass, fl, nhat, nmag, start, lo, cell, ncell, prm, acc, drho):
    """Acceleration and density rate of every fluid particle: one fused pass over its neighbours."""
    H = prm[I_H]
    h = prm[I_h]
    H2 = H * H
    eta2 = 0.01 * h * h
    c0 = prm[I_C0]
    nu = prm[I_NU]
    alpha = prm[I_ALPHA]
    ddiff = 2.0 * prm[I_DELTA] * h * c0
    sigma = prm[I_SIGMA]
    thr = prm[I_THR] / h
    cw = SW / H ** DIM
    cg = SG / H ** (DIM + 1)
    cl = SL / H ** (DIM + 2)
    clw = SW / H ** (DIM + 2)
    rho0 = prm[I_RHO0]
    B = rho0 * c0 * c0 / prm[I_GAMMA]
    inv_gamma = 1.0 / prm[I_GAMMA]
    gx, gy, gz = prm[I_G], prm[I_G + 1], prm[I_G + 2]
    n = rho.shape[0]
    for i in prange(n):
        if fl[i] == 0.0:
            continue
        ui = vel[0, i]
        vi = vel[1, i]
        wi = vel[2, i] if DIM == 3 else 0.0
        rhoi = rho[i]
        pri = p[i] / (rhoi * rhoi)
        ax = 0.0
        ay = 0.0
        az = 0.0
        dr = 0.0
        good_i = False
        nxi = 0.0
        nyi = 0.0
        nzi = 0.0
        w_i = 0.0
        if ST != 0:
            w_i = _surface_weight(nmag[i], thr)
            good_i = w_i > 0.0
            nxi = nhat[0, i]
            nyi = nhat[1, i]
            if DIM == 3:
                nzi = nhat[2, i]
        div = 0.0
        shep = 0.0
        lapc = 0.0
        for c in range(NB):
            a, b = _cell_range(pos, i, c, start, lo, cell, ncell)
            for j in range(a, b):
                if j == i:
                    continue
                dx, dy, dz, r2 = _sep(pos, i, j, prm)
                if r2 >= H2:
                    continue
                r = math.sqrt(r2)
                q = r / H
                F = cg * G_DF(q) / r
                mj = mass[j]
                rhoj = rho[j]
                fj = fl[j]
                uj = vel[0, j]
                vj = vel[1, j]
                wj = vel[2, j] if DIM == 3 else 0.0
                # pressure
                fp = -mj * (pri + p[j] / (rhoj * rhoj)) * F
                ax += fp * dx
                ay += fp * dy
                az += fp * dz
                # walls move with velocity 0; vel of a wall holds its ghost velocity for viscosity
                vr = (ui - fj * uj) * dx + (vi - fj * vj) * dy + (wi - fj * wj) * dz
                if not DENSITY_SUM:
                    dr += mj * F * vr
                    if DIFFUSION != 0:
                        d_rho = rhoi - rhoj
                        if DIFFUSION == 2:
                            dp_h = -rho0 * (gx * dx + gy * dy + gz * dz)
                            if EOS == 0:
                                d_rho += rho0 * ((1.0 + dp_h / B) ** inv_gamma - 1.0)
                            else:
                                d_rho += dp_h / (c0 * c0)
                        dr += fj * ddiff * d_rho * F * mj / rhoj
                if ART_VISC:
                    if vr < 0.0:
                        mu = h * vr / (r2 + eta2)
                        fa = mj * alpha * c0 * mu / (0.5 * (rhoi + rhoj)) * F
                        ax += fa * dx
                        ay += fa * dy
                        az += fa * dz
                if VISC == MORRIS:
                    fv = mj * nu * (rhoi + rhoj) / (rhoi * rhoj) * F * r2 / (r2 + eta2)
                    ax += fv * (ui - uj)
                    ay += fv * (vi - vj)
                    az += fv * (wi - wj)
                elif VISC == MUELLER:
                    lap = cl * (L_D2F(q) + (DIM - 1) * L_DF(q) / q)
                    fv = nu * mj / rhoj * lap
                    ax += fv * (uj - ui)
                    ay += fv * (vj - vi)
                    az += fv * (wj - wi)
                if ST == CSF:
                    w_j = _surface_weight(nmag[j], thr) * fj
                    if good_i and w_j > 0.0:
                        Vj = w_j * mj / rhoj
                        dnx = nhat[0, j] - nxi
                        dny = nhat[1, j] - nyi
                        dnz = nhat[2, j] - nzi if DIM == 3 else 0.0
                        div += Vj * F * (dnx * dx + dny * dy + dnz * dz)
                        shep += Vj * cw * W_F(q)
                elif ST == CMUELLER:
                    if fj > 0.0:
                        lapc += mj / rhoj * clw * (W_D2F(q) + (DIM - 1) * W_DF(q) / q)

        if GRAVITY:
            ax += gx
            ay += gy
            az += gz
        if BODY:
            ax += prm[I_F]
            ay += prm[I_F + 1]
            az += prm[I_F + 2]
        if ST == CSF:
            if good_i and shep > 0.0:
                kappa = -div / shep
                s = w_i * sigma * kappa * nmag[i] / rhoi
                ax += s * nxi
                ay += s * nyi
                az += s * nzi
        elif ST == CMUELLER:
            if good_i:
                s = -w_i * sigma * lapc / rhoi
                ax += s * nxi
                ay += s * nyi
                az += s * nzi
        acc[0, i] = ax
        acc[1, i] = ay
        if DIM == 3:
            acc[2, i] = az
        drho[i] = dr
