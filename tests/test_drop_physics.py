"""Physics of the free-surface drop models: the central pair viscosity (espanol_revenga_2003)."""
import numpy as np
import pytest

from sph.integrate import Simulation
from sph.scene import scene_from_dict


def _box(viscosity, n=24, nu=1e-3):
    return scene_from_dict({
        "case": {"name": "visc_box", "dim": 2, "length_scale": 1.0},
        "geometry": {"domain_min": [0, 0], "domain_max": [1, 1], "periodic": [True, True],
                     "fluid": [{"kind": "box", "min": [0, 0], "max": [1, 1]}]},
        "physics": {"eos": "tait", "c0": 10.0, "density": "summation", "viscosity": viscosity},
        "fluid": {"nu": nu},
        "numerics": {"resolution": float(n), "t_end": 1.0, "h_over_dx": 1.5}})


def _viscous_rate(viscosity, axis_of_variation):
    """-a_x / (nu k^2 v_x) for v = (sin(k s), 0), s = x (longitudinal) or y (transverse), least squares."""
    sim = Simulation(_box(viscosity))
    P = sim.P
    k = 2.0 * np.pi
    P.vel[:] = 0.0
    P.vel[0] = np.sin(k * P.pos[axis_of_variation])
    sim.evaluate()
    v, a = P.vel[0], sim.acc[0]
    return -float(a @ v / (v @ v)) / (1e-3 * k * k)


def test_central_viscosity_is_lap_plus_two_grad_div():
    """Continuum limit nu (lap v + 2 grad div v): a transverse shear wave decays at nu k^2, a longitudinal
    one at 3 nu k^2 (Morris: nu k^2 for both). The split between the two rests on the lattice's fourth
    moments sum_j F x^4 : sum_j F x^2 y^2, 3 : 1 for an isotropic neighbourhood and 3.47 : 1 on this
    square lattice (h = 1.5 dx): measured 0.87 and 3.01. Their sum is the second moment, the same as
    Morris': (d + 2) times Morris' rate on any lattice, since x^2 (x^2 + y^2)/r^2 = x^2 pair by pair."""
    morris_t = _viscous_rate("morris_1997", 1)
    morris_l = _viscous_rate("morris_1997", 0)
    central_t = _viscous_rate("espanol_revenga_2003", 1)
    central_l = _viscous_rate("espanol_revenga_2003", 0)
    assert abs(morris_t - 1.0) < 0.05 and abs(morris_l - 1.0) < 0.05, (morris_t, morris_l)
    assert abs((central_t + central_l) / morris_t - 4.0) < 1e-9, (central_t, central_l, morris_t)
    assert 2.5 < central_l / central_t < 3.6, (central_t, central_l)


def test_central_viscosity_time_step_uses_three_nu():
    """The viscous limit is C h^2/(k nu) with k nu the fastest viscous decay rate over k^2: nu for Morris,
    3 nu for espanol_revenga_2003 (a longitudinal mode, test above), so its limit is a third of Morris'."""
    from sph.timestep import time_step

    dt_m, name_m = time_step(_box("morris_1997", nu=1.0), 0.0, 0.0)
    dt_c, name_c = time_step(_box("espanol_revenga_2003", nu=1.0), 0.0, 0.0)
    assert name_m == name_c == "viscous", (name_m, name_c)
    assert abs(dt_m / dt_c - 3.0) < 1e-12, (dt_m, dt_c)


def _free_disc(viscosity):
    return scene_from_dict({
        "case": {"name": "spin", "dim": 2, "length_scale": 0.01},
        "geometry": {"domain_min": [-0.02, -0.02], "domain_max": [0.02, 0.02],
                     "fluid": [{"kind": "ellipse", "center": [0.0, 0.0], "semi_axes": [0.01, 0.01],
                                "packing": "rings"}]},
        "physics": {"eos": "tait", "c0": 1.0, "viscosity": viscosity},
        "fluid": {"nu": 1e-5},
        "numerics": {"resolution": 15.0, "t_end": 1.0}})


@pytest.mark.parametrize("viscosity", ["morris_1997", "espanol_revenga_2003"])
def test_rigid_rotation_of_a_free_disc(viscosity):
    """A free disc in rigid rotation feels no viscous stress. The central pair force is zero for it pair by
    pair (v_ij.r_ij = 0); Morris' Laplacian form is zero only where the support is full, and spins the
    surface down (its torque on the disc is not zero)."""
    sim = Simulation(_free_disc(viscosity))
    P = sim.P
    P.rho[:] = 1000.0  # p = 0: only the viscous term acts
    omega = 10.0
    P.vel[0] = -omega * P.pos[1]
    P.vel[1] = omega * P.pos[0]
    sim.evaluate()
    f = P.fl > 0
    a = np.abs(sim.acc[:, f]).max()
    torque = float((P.mass[f] * (P.pos[0, f] * sim.acc[1, f] - P.pos[1, f] * sim.acc[0, f])).sum())
    scale = float((P.mass[f] * omega * 1e-5 * omega * 0.01).sum())  # m nu omega R omega-ish
    if viscosity == "espanol_revenga_2003":
        assert a < 1e-12 * omega * 0.01 * 1e-5 / (0.01 / 15) ** 2
    else:
        assert torque < -1e-3 * scale, (torque, scale)  # spins down


def test_fluid_block_initial_pressure():
    """[[geometry.fluid]] pressure: the block starts at that p (density from the inverse Tait EOS); a bad
    value is a SceneError naming the key."""
    from sph.scene import SceneError

    d = {"case": {"name": "p0", "dim": 2, "length_scale": 0.01},
         "geometry": {"domain_min": [-0.02, -0.02], "domain_max": [0.02, 0.02],
                      "fluid": [{"kind": "ellipse", "center": [0.0, 0.0], "semi_axes": [0.01, 0.01],
                                 "packing": "rings", "pressure": 7.0}]},
         "physics": {"eos": "tait", "c0": 1.0},
         "numerics": {"resolution": 10.0, "t_end": 1.0}}
    sim = Simulation(scene_from_dict(d))
    f = sim.P.fl > 0
    sim.evaluate()
    assert np.allclose(sim.P.p[f], 7.0, rtol=1e-12)
    d["geometry"]["fluid"][0]["pressure"] = "high"
    with pytest.raises(SceneError, match=r"fluid\[0\]\.pressure"):
        scene_from_dict(d)


def _disc_at_laplace_pressure(surface_tension, n=15.0, surface_offset=0.5):
    R, sigma = 0.01, 0.07
    return scene_from_dict({
        "case": {"name": "laplace", "dim": 2, "length_scale": R},
        "geometry": {"domain_min": [-0.02, -0.02], "domain_max": [0.02, 0.02],
                     "fluid": [{"kind": "ellipse", "center": [0.0, 0.0], "semi_axes": [R, R],
                                "packing": "rings", "pressure": sigma / R}]},
        "physics": {"eos": "tait", "c0": 1.0, "surface_tension": surface_tension, "surface_threshold": 0.2,
                    "surface_offset": surface_offset},
        "fluid": {"sigma": sigma},
        "numerics": {"resolution": n, "t_end": 1.0}})


def test_balanced_surface_tension_holds_a_disc_at_laplace_pressure():
    """csf_lsq_balanced: a disc at uniform p = sigma/R is in equilibrium, the surface force being the pressure
    gradient's operator applied to -sigma kappa (kappa = 1/R once taken half a spacing out of the surface
    row, surface_offset = 0.5, whose centres lie at R - dx/2 on the rings): the surface row's mean radial
    acceleration is ~0.
    What is left particle by particle is the curvature fit's noise where the outer rings beat (a few % of
    the surface row's acceleration). csf_lsq puts its force on the surface row only: there the pressure's
    outward push and the surface force differ by ~10 %."""
    out = {}
    for st in ("csf_lsq_balanced", "csf_lsq"):
        sim = Simulation(_disc_at_laplace_pressure(st))
        sim.evaluate()
        f = sim.P.fl > 0
        x, dx = sim.P.pos[:, f], sim.scene.dx
        r = np.sqrt((x**2).sum(axis=0))
        a_r = (sim.acc[:, f] * x).sum(axis=0) / np.maximum(r, 1e-30)
        band = r > 0.01 - 3 * dx
        out[st] = (abs(a_r[r > 0.01 - dx].mean()), np.sqrt((sim.acc[:, f][:, band] ** 2).sum(axis=0)).max())
    scale = 0.07 / 0.01 / 1000.0 / dx  # sigma kappa / (rho dx): the surface row's surface-tension acceleration
    assert out["csf_lsq_balanced"][0] < 0.005 * scale and out["csf_lsq_balanced"][1] < 0.05 * scale, (out, scale)
    assert out["csf_lsq"][0] > 0.05 * scale, (out, scale)


@pytest.mark.parametrize("model", ["csf_lsq_balanced", "csf_lsq", "csf_morris_2000", "colour_field_mueller_2003"])
def test_every_surface_tension_model_pulls_a_disc_inwards(model):
    """At rest, with no pressure and no viscosity, the first evaluation's acceleration of the outer ring of
    a ring-packed disc points to the centre under every model: surface tension rounds and compresses a
    drop. (colour_field_mueller_2003 pushed it outwards while its lap(c) left out i's own term, whose
    lap W(0) < 0 makes the sum ~0 in the bulk and negative at the surface.)"""
    sim = Simulation(scene_from_dict({
        "case": {"name": "disc", "dim": 2, "length_scale": 0.01},
        "geometry": {"domain_min": [-0.02, -0.02], "domain_max": [0.02, 0.02],
                     "fluid": [{"kind": "ellipse", "center": [0, 0], "semi_axes": [0.01, 0.01],
                                "packing": "rings"}]},
        "physics": {"eos": "tait", "c0": 1.0, "surface_tension": model, "surface_threshold": 0.2},
        "fluid": {"sigma": 0.07},
        "numerics": {"resolution": 15.0, "t_end": 1.0}}))
    P = sim.P
    P.rho[:] = 1000.0  # p = 0: only surface tension acts
    sim.evaluate()
    pos = P.pos[:, P.fl > 0]
    r = np.hypot(pos[0], pos[1])
    outer = r > r.max() - 0.5 * 0.01 / 15.0
    a = sim.acc[:, P.fl > 0][:, outer]
    radial = (a[0] * pos[0, outer] + a[1] * pos[1, outer]) / r[outer]
    assert np.all(radial < 0.0), (model, radial.min(), radial.max())


def test_droplet_rest_radius_is_the_drops_size_not_its_compressed_volume():
    """validation.cases.DropletRest takes R from the fluid's mass at rest density (sum m / rho0 = pi R^2), so a
    drop that starts at its Laplace pressure under a low c0 (a 1 mm drop at c0 = 1: 6 % denser than rho0)
    is measured against sigma / R of its own radius; R from sum m / rho made it 3 % smaller (a new user's
    1 mm drop, session 24)."""
    from validation.cases import DropletRest

    R, sigma = 1e-3, 0.072
    d = {"case": {"name": "drop_1mm", "dim": 2, "length_scale": R},
         "geometry": {"domain_min": [-2e-3, -2e-3], "domain_max": [2e-3, 2e-3],
                      "fluid": [{"kind": "ellipse", "center": [0.0, 0.0], "semi_axes": [R, R],
                                 "packing": "rings", "pressure": sigma / R}]},
         "physics": {"eos": "tait", "c0": 1.0},
         "fluid": {"sigma": sigma},
         "numerics": {"resolution": 12.0, "t_end": 1.0}}
    scene = scene_from_dict(d)
    sim = Simulation(scene)
    f = sim.P.fl > 0
    assert sim.P.rho[f].min() > 1.05 * scene["fluid"]["rho0"]  # the case: compressed by its own Laplace pressure
    an = DropletRest(scene)
    an.observe(sim)
    assert an.R == pytest.approx(R, rel=0.01)
    assert np.sqrt((sim.P.mass[f] / sim.P.rho[f]).sum() / np.pi) < 0.975 * R  # what the old rule took
