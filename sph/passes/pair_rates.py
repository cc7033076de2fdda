"""The pieces of the pair pass `pair_rates` (pressure, viscosity, artificial viscosity, continuity,
density diffusion), expanded by sph/passes/loops.py into each scene's step; the formulas are the
functions of sph/terms/, and a model the scene leaves out is a constant-false branch there.
"""

DOC = '''
Pressure, viscosity, artificial viscosity, continuity, density diffusion and the transport-velocity
terms (background pressure into accb, extra stress into acc): each pair once.

Pair-symmetric: the pair (i, j) is evaluated once, from the half stencil of i (see _frun), and its
terms are added to i and, with the mass m_i in place of m_j and the sign of r_ij reversed, to j
(the equations of sph/terms/ are symmetric or antisymmetric in i, j; the δ-SPH term takes its
hydrostatic correction for each side). Fluid particles get the sum; walls get nothing (their acc and
drho stay 0). The candidates of a run are contiguous in memory and every term carries the factor
F_ij, which is 0 beyond the support, so the inner loop has no branch and vectorises, including the
updates of j.

The cells may be a few steps old (sph.integrate.SKIN): cells of (1 + SKIN) H hold every pair
while no particle has moved SKIN H / 2, and the x windows are widened to wx = H + 2 (max
displacement since the sort), as a row's order by x may be that much out of date.

Races: pairs write to the cells of i's row (y in 2D, z in 3D) and the next one. `strips` (cell
boundaries of whole rows, sph.neighbours.strips) are processed even ones in parallel, then odd ones:
two strips of one phase never write to the same particle. The strips depend on the particles only,
so the sums are the same for any number of threads. acc, drho come in from init_rates.

Aliases: Numba marks the array arguments of a prange body `noalias` for LLVM only if the body makes
no alias of its own (numba/parfors/parfor_lowering.py: has_aliases), and without it LLVM guards the
vector loop with run-time overlap checks of every stored array against every loaded one, at each run
(measured: 10.0 ms of this pass on 1 thread with them, 6.2 ms without). So in the body: no inlined
helper returns a tuple and no view of an array is taken (either counts as an alias): _frun and _window
write into scratch[s, :], an array made outside the body and indexed with the strip, the terms are
scalar functions (sph/terms/) and the Fourtakas series comes as two of them (NUMBA_DEBUG_ARRAY_OPT=1
prints "No aliases found" for each pass).

Cost (sph.bench, 100k fluid particles in 2D, h = 1.3 dx: 10 pairs per particle, 22.3 candidates in 1.96
runs): ~50 vector instructions per 4 candidates at ~2 per cycle, 2.6 ns per candidate on one thread,
plus ~1.5 ms of window and loop set-up per 100k particles. What limits it: 45 % of the candidates are
neighbours (the x windows are 2H wide over rows of (1 + SKIN) H), and sqrt and the viscosity's
division are not (measured: removing either changes nothing). The windows of the rows beyond i's cell
row are cut to the support's chord there (sph/passes/pairs.py: _row_halfwidth): in 3D that is most
(droplet_3d at R/dx 10: 160 -> 104 candidates per particle, 21 -> 32 % of them neighbours, this pass
-16 % on one thread and -13 % on two); in 2D it saves 14 % of the candidates and as much time as it
costs (dam_break_2d at a/dx 160: the same time, -3 % at 40; both versions in one process, alternated).
LLVM vectorises the inner loop 4 wide and interleaves it 4 times, with a 4-wide epilogue that the runs of
10-30 candidates mostly take; without the interleaving (PipelineTuningOptions.loop_interleaving) the pass
is no faster (dam_break_2d at 160: +6 %).
'''

PIECES = {
    "loop": "pair",
    "args": "pos, vel, rho, prr, irho, mass, fl, start, fstart, glo, gcell, ncell, strips, prm, wx, grho, cvis, vtr, accb, acc, drho",
    "doc": DOC,
    # gxr, gyr, gzr: the renormalised density gradients (antuono_2010); cvis: viscosity_moment's c_i;
    # tx, ty, tz: the transport velocity u~ and abx, aby, abz: its background acceleration a_b (adami_2013)
    "views": (("ax_", "ay_", "az_", "acc"), ("vx", "vy", "vz", "vel"), ("gxr", "gyr", "gzr", "grho"),
              ("tx", "ty", "tz", "vtr"), ("abx", "aby", "abz", "accb")),
    "setup": '''
h = prm[I_h]
eta2 = 0.01 * h * h  # artificial viscosity (Monaghan 1992)
veta = prm[I_VETA] * h  # Morris viscosity: eta = physics.viscosity_eta h
veta2 = veta * veta
deta = prm[I_DETA] * h  # delta-SPH: eta = physics.delta_eta h
deta2 = deta * deta
c0 = prm[I_C0]
nu = prm[I_NU]
alpha = prm[I_ALPHA]
ddiff = 2.0 * prm[I_DELTA] * h * c0
cl = SL / H ** (DIM + 2)
rho0 = prm[I_RHO0]
B = rho0 * c0 * c0 / prm[I_GAMMA]
inv_B = 1.0 / B
inv_c02 = 1.0 / (c0 * c0)
a = 1.0 / prm[I_GAMMA]
bs = series_coefficients(a)
b0, b1, b2, b3, b4, b5 = bs[0], bs[1], bs[2], bs[3], bs[4], bs[5]
gx, gy, gz = prm[I_G], prm[I_G + 1], prm[I_G + 2]
pb = prm[I_PTV]
p_b = prm[I_PB]
''',
    # a cell with no fluid particle in its 3^d cells: its pairs are wall-wall, whose terms carry f_i or
    # f_j (exact zeros), so it is skipped (dam_break_3d at a/dx 12, 94 % walls: 22.0 -> 3.6 ms per call on one thread)
    "cell": '''
if _fluid_near(fstart, cx, cy, cz, ncell) == 0:
    continue
''',
    "i": '''
fi = fl[i]
ui = vx[i]
vi = vy[i]
wi = vz[i] if DIM == 3 else 0.0
uci = fi * ui  # velocity of i in the continuity equation (walls: 0)
vci = fi * vi
wci = fi * wi
rhoi = rho[i]
irhoi = irho[i]
pri = prr[i]
mi = mass[i]
if not WALL_SUCTION:  # p_i below p_b counts as p_b in i's pairs with wall particles (0 for a wall)
    dpi = wall_pair_floor(pri, p_b * irhoi * irhoi)
cvi = cvis[i] if VISC_CORR else 1.0
gix = gxr[i]
giy = gyr[i]
giz = gzr[i] if DIM == 3 else 0.0
ax = 0.0
ay = 0.0
az = 0.0
dr = 0.0
nbig = 0
if TVF:  # V_i^2 and rho_i (u~_i - u_i) for the extra stress A_i r_ij = rho_i u_i (u~_i - u_i).r_ij
    vi2 = (mi * irhoi) * (mi * irhoi)
    dui = fi * rhoi * (tx[i] - ui)
    dvi = fi * rhoi * (ty[i] - vi)
    dwi = fi * rhoi * (tz[i] - wi) if DIM == 3 else 0.0
    bx = 0.0
    by = 0.0
    bz = 0.0
''',
    "pair": '''
mj = mass[j]
fj = fl[j]
uj = vx[j]
vj = vy[j]
wj = vz[j] if DIM == 3 else 0.0
# pressure: a_i = m_j fp r_ij, a_j = -(m_i/m_j) of it
prj = prr[j]
fp = symmetric_pressure(F, pri, prj)
if not WALL_SUCTION:  # a fluid-wall pair (fi fj = 0): the fluid's pressure floored at p_b
    fp -= F * (1.0 - fi * fj) * (dpi + wall_pair_floor(prj, p_b * irho[j] * irho[j]))
gxp = fp * dx
gyp = fp * dy
gzp = fp * dz
vr = (uci - fj * uj) * dx + (vci - fj * vj) * dy + (wci - fj * wj) * dz
if TVF:  # Adami et al. 2013: background pressure (all j) and extra stress (fluid pairs), a_i = X/m_i
    vj2 = (mj * irho[j]) * (mj * irho[j])
    vv = vi2 + vj2
    fb = adami_2013_background(F, pb, vv)
    bx += fb * dx
    by += fb * dy
    bz += fb * dz
    fbj = fj * fb / mj
    abx[j] -= fbj * dx
    aby[j] -= fbj * dy
    if DIM == 3:
        abz[j] -= fbj * dz
    si = 0.5 * fj * (dui * dx + dvi * dy + dwi * dz)  # fluid pairs only (dui carries f_i)
    sj = 0.5 * fi * fj * rho[j] * ((tx[j] - uj) * dx + (ty[j] - vj) * dy)
    if DIM == 3:
        sj += 0.5 * fi * fj * rho[j] * (tz[j] - wj) * dz
    imm = 1.0 / (mi * mj)  # X/(m_i m_j): the pair's pressure slot adds m_j of it to i, m_i to j
    gxp += adami_2013_stress(F, vv, si * ui + sj * uj) * imm
    gyp += adami_2013_stress(F, vv, si * vi + sj * vj) * imm
    gzp += adami_2013_stress(F, vv, si * wi + sj * wj) * imm
if ART_VISC or VISC == ESPANOL_REVENGA_2003:
    ie = 1.0 / (r2 + eta2)
if ART_VISC:
    # v_ij.r_ij with walls at rest (vr, no slip) or at their ghost velocity, as the viscous terms see them
    # (free slip: no friction along a wall)
    vra = vr if NO_SLIP else (ui - uj) * dx + (vi - vj) * dy + (wi - wj) * dz
    fa = monaghan_1992(F, vra, ie, h, alpha, c0, rhoi, rho[j])
    gxp += fa * dx
    gyp += fa * dy
    gzp += fa * dz
# viscosity. Morris: a_i = m_j cv (v_i - v_j), a_j = -m_i cv (v_i - v_j);
# Mueller: a_i = nu lap W_ij V_j (v_j - v_i), a_j = nu lap W_ij V_i (v_i - v_j);
# Espanol & Revenga: a_i = m_j cc r_ij, a_j = -m_i cc r_ij (central)
if VISC == MUELLER_2003:
    lapn = mueller_2003(nu, cl, L_D2F(q), L_DF(q), q, DIM)
    li = lapn * mj * irho[j]
    lj = lapn * mi * irhoi
    ax += mj * gxp + li * (uj - ui)
    ay += mj * gyp + li * (vj - vi)
    az += mj * gzp + li * (wj - wi)
    gxj = mi * gxp + lj * (uj - ui)
    gyj = mi * gyp + lj * (vj - vi)
    gzj = mi * gzp + lj * (wj - wi)
else:
    cv = 0.0
    if VISC == MORRIS_1997:
        cv = morris_1997(F, nu, irhoi, irho[j], r2, veta2)
        if VISC_CORR:
            cv *= fatehi_2011_pair(cvi, cvis[j], fi, fj)
    hx = gxp + cv * (ui - uj)
    hy = gyp + cv * (vi - vj)
    hz = gzp + cv * (wi - wj)
    if VISC == ESPANOL_REVENGA_2003:
        wv = (ui - uj) * dx + (vi - vj) * dy + (wi - wj) * dz  # v_ij.r_ij (vr: the continuity one, walls at 0)
        cc = espanol_revenga_2003(F, nu, irhoi, irho[j], ie, wv, DIM)
        hx += cc * dx
        hy += cc * dy
        hz += cc * dz
    ax += mj * hx
    ay += mj * hy
    az += mj * hz
    gxj = mi * hx
    gyj = mi * hy
    gzj = mi * hz
ax_[j] -= fj * gxj
ay_[j] -= fj * gyj
if DIM == 3:
    az_[j] -= fj * gzj
if not DENSITY_SUM:
    Fv = F * vr
    dri = mj * Fv
    drj = mi * Fv
    if DIFFUSION != 0:
        d_i = molteni_2009(rhoi, rho[j])
        d_j = -d_i
        if DIFFUSION == FOURTAKAS_2019:
            dp_h = -rho0 * (gx * dx + gy * dy + gz * dz)
            if EOS == TAIT:
                x = dp_h * inv_B
                odd = binomial_odd(x, b0, b2, b4)
                even = binomial_even(x, b1, b3, b5)
                d_i += fourtakas_2019(rho0, even, odd)
                d_j += fourtakas_2019(rho0, even, -odd)
                nbig += (abs(x) >= SERIES_X) & (F != 0.0)
            else:
                d_i += dp_h * inv_c02
                d_j -= dp_h * inv_c02
        if DIFFUSION == ANTUONO_2010:
            gd = (gix + gxr[j]) * dx + (giy + gyr[j]) * dy
            if DIM == 3:
                gd += (giz + gzr[j]) * dz
            d_i -= antuono_2010(gd)
            d_j += antuono_2010(gd)
        dfi = fi * fj * ddiff * F * dualsphysics_eta(r2, deta2)  # fluid pairs only
        dri += dfi * d_i * mj * irho[j]
        drj += dfi * d_j * mi * irhoi
    dr += dri
    drho[j] += fj * drj
''',
    "i_end": '''
if DIFFUSION == FOURTAKAS_2019 and EOS == TAIT and not DENSITY_SUM and nbig > 0:
    # pairs whose hydrostatic correction is beyond the series: pow, the rare case
    # @candidates all: beyond_series
if fi > 0.0:
    ax_[i] += ax
    ay_[i] += ay
    if DIM == 3:
        az_[i] += az
    drho[i] += dr
    if TVF:
        abx[i] += bx / mi
        aby[i] += by / mi
        if DIM == 3:
            abz[i] += bz / mi
''',
    "beyond_series": '''
x = -rho0 * (gx * dx + gy * dy + gz * dz) * inv_B
if r2 < H * H and abs(x) >= SERIES_X:
    r = math.sqrt(r2)
    dfi = fi * fl[j] * ddiff * _grad(r, r * iH, cg, H) * dualsphysics_eta(r2, deta2)
    dr += dfi * rho0 * ((1.0 + x) ** a - 1.0) * mass[j] * irho[j]
    drho[j] += dfi * rho0 * ((1.0 - x) ** a - 1.0) * mi * irhoi
''',
}
