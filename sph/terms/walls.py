"""Solid walls of particles (Adami, Hu & Adams 2012):

    p_w = (sum_f p_f W_wf + g.sum_f rho_f r_wf W_wf) / sum_f W_wf,  rho_w = EOS^-1(p_w),
    ghost velocity 2 v_w - vtilde_w (no slip) or vtilde_w (free slip), vtilde_w = sum_f v_f W_wf / sum_f W_wf,

over the fluid particles f around the wall particle w. A wall at rest has v_w = 0; a moving face
(geometry.wall_velocity) has its tangential v_w, its particles staying put (a lid, a Couette plate); so has a
moving obstacle (geometry.obstacles velocity / angular_velocity: a conveyor belt, a rotating cylinder),
v_w = V + Omega x (x_s - c) at the surface point x_s nearest its wall particle x_w (the mirror's).
"""
from numba import njit

# The moving obstacles in the step's parameter vector (prm[I_OM:], sph.moving_obstacles.parameters): up to
# MAX_MOVING slots of MOVING_SLOT numbers each: shape (0: empty, MOVING_BOX, MOVING_SPHERE), side (+1: the wall
# fills the shape, -1: it fills the domain outside it), a[3] (box min; sphere centre), b[3] (box max; sphere
# radius, 0, 0), V[3], Omega[3] (2D: Omega = (0, 0, omega)).
MAX_MOVING = 4
MOVING_SLOT = 14
MOVING_BOX = 1
MOVING_SPHERE = 2


@njit(inline="always")
def adami_2012(spw_g, sw, p_b):
    """p_w = (sum_f p_f W_wf + g.sum_f rho_f r_wf W_wf) / sum_f W_wf (spw_g: the numerator), clipped below
    at p_b: no suction from a wall (a free surface beside it would stick and climb)."""
    pw = spw_g / sw
    if pw < p_b:
        pw = p_b
    return pw


@njit(inline="always")
def wall_pair_floor(prr, prr_b):
    """max(p/rho^2, p_b/rho^2) - p/rho^2 >= 0: what a fluid particle's pressure below p_b adds to its pairs
    with wall particles, where it counts as p_b (physics.wall_suction = "none"). The symmetric pressure
    force of such a pair, -m (p_i/rho_i^2 + p_w/rho_w^2) grad W, then never pulls the fluid into the wall:
    p_w >= p_b already (adami_2012), and a particle in tension (a thin sheet running up a wall) is no longer
    drawn through the wall's layers by its own negative pressure. Measured (session 20): cases/dam_break_3d
    run on to t = 0.6 s goes through the far wall at t = 0.33 s with "fluid_tension" and past the impact
    with "none" (until its run-up leaves the 4a tank's open top at t = 0.40 s); but "none" turned
    cases/hard/dam_break_3d_coarse at a/dx 12 unstable (a splash particle by a wall reached 0.8 rho0: no
    longer held by the wall, its continuity density falls as it leaves), and it costs 11-14 % of the pair
    pass, so it is not the default. 0 for a wall particle."""
    d = prr_b - prr
    return d if d > 0.0 else 0.0


@njit(inline="always")
def ghost_velocity_sign(no_slip):
    """v_ghost = sign vtilde: -1 for no slip (2 v_w - vtilde, v_w = 0), +1 for free slip."""
    return -1.0 if no_slip else 1.0


@njit(inline="always")
def adami_2012_moving(vtilde, v_wall):
    """No-slip ghost velocity of a moving wall, one component: 2 v_w - vtilde (Adami, Hu & Adams 2012)."""
    return 2.0 * v_wall - vtilde


@njit(inline="always")
def rigid_surface_velocity(rx, ry, rz, vx, vy, vz, ox, oy, oz):
    """v_w = V + Omega x r of a moving obstacle's surface at r = x_s - c from its centre (a rigid motion
    of the surface along itself: the particles stay put, Adami et al. 2012 ghost velocity 2 v_w - vtilde)."""
    return vx + (oy * rz - oz * ry), vy + (oz * rx - ox * rz), vz + (ox * ry - oy * rx)
