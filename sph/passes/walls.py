"""Wall particles: the pass of Adami, Hu & Adams 2012 (sph/terms/walls.py), pasted into each scene's step
by sph.scheme.
"""
# ==== CONFIG (replaced by sph.scheme) ====
from sph.passes._defaults import *  # noqa: F403
from sph.passes.cells import NCHUNK, NROW, NSX, ALL, OTHERS, PAIR_MATH, _block, _density, _gather_cell, _grad, _hits, _home, _pressure, _run, _sep, _xwindow  # noqa: F401
# ==== END CONFIG ====


@njit(inline="always")
def wall_face(pos, w, prm):
    """The face (0..5: x-, x+, y-, y+, z-, z+) beyond which wall particle w lies and which moves, else -1 (an
    obstacle inside the domain, or a face at rest). Two moving faces never share a corner (sph.scene)."""
    f = -1
    for k in range(DIM):
        side = -1
        if pos[k, w] < prm[I_DLO + k]:
            side = 2 * k
        elif pos[k, w] > prm[I_DHI + k]:
            side = 2 * k + 1
        if side >= 0:
            b = I_VW + 3 * side
            if prm[b] != 0.0 or prm[b + 1] != 0.0 or prm[b + 2] != 0.0:
                f = side
    return f


@njit(inline="always")
def moving_obstacle(pos, w, prm):
    """The slot (0..MAX_MOVING-1, sph/terms/walls.py) of the moving obstacle that wall particle w belongs to,
    else -1: w inside the domain (its faces included) and in the slot's shape (side +1: a box lo <= x <= hi
    or a sphere |x - c| <= R, a disc in 2D) or outside it (side -1), the shape grown on the wall's side by
    1e-6 dx (the lattice's fill, sph.state, tests the same inequalities without it)."""
    for k in range(DIM):
        if pos[k, w] < prm[I_DLO + k] or pos[k, w] > prm[I_DHI + k]:
            return -1
    tol = 1e-6 * prm[I_DX]
    for s in range(MAX_MOVING):
        b = I_OM + MOVING_SLOT * s
        if prm[b] == 0.0:
            break
        side = prm[b + 1]
        grow = tol * side  # a wall inside the shape: the shape grown; outside it: shrunk
        inside = True
        if prm[b] == MOVING_BOX:
            for k in range(DIM):
                if pos[k, w] < prm[b + 2 + k] - grow or pos[k, w] > prm[b + 5 + k] + grow:
                    inside = False
        else:
            r2 = 0.0
            for k in range(DIM):
                d = pos[k, w] - prm[b + 2 + k]
                r2 += d * d
            R = prm[b + 5] + grow
            inside = r2 <= R * R
        if inside == (side > 0.0):
            return s
    return -1


@njit(cache=True, parallel=True)
def wall_extrapolation(pos, vel, rho, p, prr, irho, fl, start, fstart, lo, cell, ncell, xref, wx, lstart, lidx, prm):
    """Adami et al. 2012 wall pressure, density and ghost velocity (sph/terms/walls.py), for wall particles
    (with p / rho^2 and 1 / rho); beyond a moving face (MOVING_WALLS) the no-slip ghost velocity is
    2 v_w - vtilde with the face's v_w, in a moving obstacle (MOVING_OBSTACLES) with its V + Omega x (x_s - c),
    x_s the point of its surface nearest x_w (a sphere: c + R (x_w - c)/|x_w - c|; a box moves uniformly), the
    point about which the ghost mirrors the fluid (Omega x (x_w - c) would lag the wall by 2 Omega depth). A
    wall particle with no fluid particle in its 3^d cells (fstart: fluid prefix count per cell) takes the
    no-neighbour values directly; that count is kept for the next wall particle of the same cell (particles are
    sorted by cell: dam_break_3d at a/dx 12, 27,000 walls of which 4,400 have fluid near, 2.09 -> 1.65 ms on
    one thread, both versions in one process, alternated). The candidates of the others: the particles
    lidx[lstart[k0]:lstart[k1]] of each row [k0, k1) of their 3^d cells (the step: the fluid particles, fidx
    and fstart of the sort, which keep the cell order and the x order within a row; sph.cuda: all particles),
    cut to x windows walked along each block of particles as the gather passes do (sph/passes/cells.py: _gather_cell, _xwindow)."""
    n = rho.shape[0]
    for t in prange(min(NCHUNK, n)):
        ws = np.full(2 * NROW + 3, -1, dtype=np.int64)  # _xwindow's windows, then the fluid count's cell and count
        i0, i1 = _block(t, n)
        for w in range(i0, i1):
            if fl[w] == 0.0:
                _wall_particle(pos, vel, rho, p, prr, irho, fl, fstart, lo, cell, ncell, xref, wx, lstart, lidx,
                               prm, w, ws)


@njit(inline="always")
def _wall_particle(pos, vel, rho, p, prr, irho, fl, fstart, lo, cell, ncell, xref, wx, lstart, lidx, prm, w, ws):
    """wall_extrapolation for wall particle w."""
    H = prm[I_H]
    H2 = H * H
    L = prm[I_L:I_L + 3]
    gx, gy, gz = prm[I_G], prm[I_G + 1], prm[I_G + 2]
    cx, cy, cz, fresh = _gather_cell(xref, w, ws, lo, cell, ncell)
    c = ws[2 * NROW]
    if c == ws[2 * NROW + 1]:  # the fluid count of the previous wall particle's cell
        nfl = ws[2 * NROW + 2]
    else:
        nfl = 0
        for row in range(NROW):
            for sx in range(NSX):
                k0, k1 = _run(row, sx, cx, cy, cz, ncell)
                nfl += fstart[k1] - fstart[k0]
        ws[2 * NROW + 1] = c
        ws[2 * NROW + 2] = nfl
    sw = 0.0
    spw = 0.0
    srx = 0.0
    sry = 0.0
    srz = 0.0
    svx = 0.0
    svy = 0.0
    svz = 0.0
    if nfl == 0:
        ws[2 * NROW] = -1  # no windows walked for this cell
    else:
        for row in range(NROW):
            for sx in range(NSX):
                k0, k1 = _run(row, sx, cx, cy, cz, ncell)
                m0 = lstart[k0]
                m1 = lstart[k1]
                if not PX:
                    m0, m1 = _xwindow(row, m0, m1, xref[0, w], wx, xref, lidx, ws, fresh)
                for m in range(m0, m1):
                    j = lidx[m]
                    if fl[j] == 0.0:
                        continue
                    dx, dy, dz, r2 = _sep(pos, w, j, L)
                    if r2 >= H2:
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
        # (g - a_w) . sum rho_f r_wf W, g the fluid's whole body acceleration (a_w = 0: wall particles do not move)
        if GRAVITY or BODY:
            if BODY:
                if not GRAVITY:
                    gx, gy, gz = 0.0, 0.0, 0.0
                gx, gy, gz = gx + prm[I_F], gy + prm[I_F + 1], gz + prm[I_F + 2]
            pw += gx * srx + gy * sry + gz * srz
        pw = adami_2012(pw, sw, prm[I_PB])
        p[w] = pw
        rw = _density(pw, prm)
        rho[w] = rw
        sgn = ghost_velocity_sign(NO_SLIP)
        vel[0, w] = sgn * svx / sw
        vel[1, w] = sgn * svy / sw
        if DIM == 3:
            vel[2, w] = sgn * svz / sw
        if MOVING_WALLS:  # the velocity of the face this wall particle lies beyond (none: at rest)
            f = wall_face(pos, w, prm)
            if f >= 0:
                vel[0, w] = adami_2012_moving(svx / sw, prm[I_VW + 3 * f])
                vel[1, w] = adami_2012_moving(svy / sw, prm[I_VW + 3 * f + 1])
                if DIM == 3:
                    vel[2, w] = adami_2012_moving(svz / sw, prm[I_VW + 3 * f + 2])
        if MOVING_OBSTACLES:  # a wall particle of a moving obstacle: v_w = V + Omega x (x_w - c)
            ob = moving_obstacle(pos, w, prm)
            if ob >= 0:
                b = I_OM + MOVING_SLOT * ob
                rx, ry = pos[0, w] - prm[b + 2], pos[1, w] - prm[b + 3]
                rz = pos[2, w] - prm[b + 4] if DIM == 3 else 0.0
                if prm[b] == MOVING_SPHERE:  # v_w at the surface point c + R r/|r| the ghost mirrors about
                    r2 = rx * rx + ry * ry + rz * rz
                    q = prm[b + 5] / math.sqrt(r2) if r2 > 0.0 else 0.0
                    rx, ry, rz = q * rx, q * ry, q * rz
                ux, uy, uz = rigid_surface_velocity(rx, ry, rz, prm[b + 8], prm[b + 9], prm[b + 10],
                                                    prm[b + 11], prm[b + 12], prm[b + 13])
                vel[0, w] = adami_2012_moving(svx / sw, ux)
                vel[1, w] = adami_2012_moving(svy / sw, uy)
                if DIM == 3:
                    vel[2, w] = adami_2012_moving(svz / sw, uz)
    else:
        pw = prm[I_PB]
        rw = prm[I_RHO0]
        p[w] = pw
        rho[w] = rw
        for k in range(DIM):
            vel[k, w] = 0.0
    prr[w] = pw / (rw * rw)
    irho[w] = 1.0 / rw

