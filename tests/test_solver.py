"""SPH core: neighbour search, conservation, hydrostatics, and that a scene compiles only its terms."""
import numpy as np
import pytest
from scipy.spatial import cKDTree

from sph import neighbours as nb
from sph.integrate import Simulation, run
from sph.scene import scene_from_dict
from sph.scheme import config


def tank(dim=2, **over):
    d = {"case": {"name": "tank", "dim": dim, "length_scale": 1.0},
         "geometry": {"domain_min": [0.0] * dim, "domain_max": [1.0] * (dim - 1) + [1.2],
                      "walls": ["x-", "x+", "y-"] if dim == 2 else ["x-", "x+", "y-", "y+", "z-"],
                      "fluid": [{"kind": "box", "min": [0.0] * dim, "max": [1.0] * dim}]},
         "physics": {"eos": "tait", "c0": 40.0, "gravity": [0.0] * (dim - 1) + [-9.81],
                     "density_diffusion": "fourtakas_2019", "artificial_viscosity": 0.02},
         # h = 1.5 dx: Wendland C2's lattice moment is 0.997 there (0.974 at 1.3 dx, a 2.6 % error in
         # the discrete pressure gradient that shows up as bottom-pressure error; test_kernels measures it)
         "numerics": {"resolution": 20.0 if dim == 2 else 10.0, "t_end": 1.0, "h_over_dx": 1.5}}
    for k, v in over.items():
        sec, key = k.split("__")
        d.setdefault(sec, {})[key] = v
    return scene_from_dict(d)


@pytest.mark.parametrize("periodic", [(False, False), (True, False), (True, True)])
def test_neighbour_search_equals_brute_force(periodic):
    rng = np.random.default_rng(1)
    n, H = 3000, 0.07
    pos = rng.random((2, n))
    g = nb.make_grid([0, 0], [1, 1], H, periodic, 2)
    cid = nb.cell_ids(pos, g.lo, g.cell, g.ncell)
    order, start = nb.counting_sort(cid, g.n_cells)
    assert np.all(np.diff(cid[order]) >= 0)
    p = pos[:, order]
    i, j = nb.neighbour_pairs(p, start, g.lo, g.cell, g.ncell, g.periodic, g.length, H)
    boxsize = [1.0 if periodic[k] else 10.0 for k in range(2)]  # 10: no wrap on that axis
    ref = cKDTree(p.T, boxsize=boxsize).query_pairs(H, output_type="ndarray")
    ref = {(a, b) for a, b in ref} | {(b, a) for a, b in ref}
    assert set(zip(i.tolist(), j.tolist())) == ref


def test_neighbour_search_3d_periodic():
    rng = np.random.default_rng(2)
    n, H = 4000, 0.12
    pos = rng.random((3, n))
    g = nb.make_grid([0, 0, 0], [1, 1, 1], H, (True, False, True), 3)
    order, start = nb.counting_sort(nb.cell_ids(pos, g.lo, g.cell, g.ncell), g.n_cells)
    p = pos[:, order]
    i, j = nb.neighbour_pairs(p, start, g.lo, g.cell, g.ncell, g.periodic, g.length, H)
    ref = cKDTree(p.T, boxsize=[1.0, 10.0, 1.0]).query_pairs(H, output_type="ndarray")
    assert len(i) == 2 * len(ref)
    assert {(a, b) for a, b in ref} <= set(zip(i.tolist(), j.tolist()))


def test_periodic_box_conserves_momentum():
    """Pressure + viscosity (+ artificial viscosity, delta-SPH) in a periodic box without walls:
    total momentum stays at its initial value to 1e-12 relative (pairwise antisymmetric forces)."""
    s = scene_from_dict({
        "case": {"name": "box", "dim": 2, "length_scale": 1.0},
        "geometry": {"domain_min": [0, 0], "domain_max": [1, 1], "periodic": [True, True],
                     "fluid": [{"kind": "box", "min": [0, 0], "max": [1, 1]}]},
        "physics": {"eos": "tait", "c0": 20.0, "viscosity": "morris_1997", "artificial_viscosity": 0.05,
                    "density_diffusion": "molteni_2009"},
        "fluid": {"nu": 1e-3},
        "numerics": {"resolution": 24.0, "t_end": 0.05}})
    sim = Simulation(s)
    rng = np.random.default_rng(0)
    sim.P.vel[:] = 0.2 * rng.standard_normal(sim.P.vel.shape)
    sim.P.pos += 0.05 * s.dx * rng.standard_normal(sim.P.pos.shape)
    m0 = (sim.P.mass * sim.P.vel).sum(axis=1)
    scale = (sim.P.mass * np.abs(sim.P.vel)).sum()
    run(sim)
    m1 = (sim.P.mass * sim.P.vel).sum(axis=1)
    assert sim.steps > 50
    assert np.abs(m1 - m0).max() / scale < 1e-12


def test_hydrostatic_tank_2d():
    """A 1 m deep tank held for 1.5 s: bottom pressure (fluid p(y) fitted linearly, at y = 0) within 2 % of
    rho0 g H, max speed below 1 % of sqrt(gH) after the start-up, no particle through a wall.

    The lattice start is not the discrete equilibrium (the kernel moment is 0.997, not 1), so the column
    settles in the first ~0.25 s with a peak of 1.8 % sqrt(gH) at t = 0.15 s (measured); the criterion is
    applied from t = 0.5 s on, to the end."""
    s = tank(numerics__t_end=1.5)
    sim = Simulation(s)
    umax = []
    for T in np.arange(0.1, 1.5001, 0.1):
        run(sim, t_end=T)  # the guard rails raise on a wall crossing or a NaN
        if T >= 0.5 - 1e-9:
            umax.append(sim.stats["umax"])
    f = sim.P.fl > 0
    y, p = sim.P.pos[1, f], sim.P.p[f]
    p0 = np.polyval(np.polyfit(y, p, 1), 0.0)
    assert abs(p0 / (1000 * 9.81 * 1.0) - 1) < 0.02
    assert max(umax) < 0.01 * np.sqrt(9.81)
    assert (sim.P.pos[0, f] >= 0).all() and (sim.P.pos[0, f] <= 1).all() and (y >= 0).all()


def test_hydrostatic_tank_3d_coarse():
    s = tank(dim=3, numerics__t_end=1.0)
    sim = Simulation(s)
    run(sim)
    f = sim.P.fl > 0
    z, p = sim.P.pos[2, f], sim.P.p[f]
    p0 = np.polyval(np.polyfit(z, p, 1), 0.0)
    assert abs(p0 / 9810 - 1) < 0.03  # 10 particles deep
    assert sim.stats["umax"] < 0.01 * np.sqrt(9.81)


def test_compiled_step_has_only_the_scene_terms():
    """A Poiseuille-like scene has no surface tension, gravity or diffusion in its generated module."""
    s = scene_from_dict({
        "case": {"name": "p", "dim": 2, "length_scale": 1e-3},
        "geometry": {"domain_min": [0, 0], "domain_max": [1e-3, 1e-3], "periodic": [True, False],
                     "walls": ["y-", "y+"], "fluid": [{"kind": "box", "min": [0, 0], "max": [1e-3, 1e-3]}]},
        "physics": {"eos": "ideal_gas", "viscosity": "morris_1997", "body_force": [2e-4, 0.0],
                    "density": "summation"},
        "numerics": {"t_end": 0.01, "integrator": "kdk"}})
    c = config(s)
    assert (c["ST"], c["GRAVITY"], c["DIFFUSION"], c["ART_VISC"], c["SHIFT"]) == (0, False, 0, False, False)
    assert (c["BODY"], c["VISC"], c["DENSITY_SUM"], c["PX"]) == (True, 2, True, True)
    sim = Simulation(s)
    assert not sim.has_st and not sim.has_shift  # no colour-normal pass is run
    src = open(sim.mod.__file__).read()
    assert "ST = 0" in src and "GRAVITY = False" in src


@pytest.mark.parametrize("dim", [2, 3])
def test_antuono_diffusion_vanishes_for_a_linear_density_field(dim):
    """Antuono et al. 2010: psi_ij . r_ij = -2 (rho_j - rho_i) - (g_i + g_j).r_ij = 0 per pair when rho is
    linear and the renormalised gradients g are exact, so the δ-SPH term is zero even at a free surface,
    where Molteni's is not (it sees the truncated support). A free block at rest, rho = rho0 (1 + 1e-3 y/L)."""
    n = 14 if dim == 2 else 8
    L = 1.0
    hi = [L] * dim
    d = {"case": {"name": "linear_rho", "dim": dim, "length_scale": L},
         "geometry": {"domain_min": [-0.5] * dim, "domain_max": [1.5] * dim,
                      "fluid": [{"kind": "box", "min": [0.0] * dim, "max": hi}]},
         "physics": {"eos": "tait", "c0": 10.0, "density": "continuity", "delta": 0.1},
         "numerics": {"resolution": float(n), "t_end": 1.0}}
    out = {}
    for model in ("molteni_2009", "antuono_2010"):
        d["physics"]["density_diffusion"] = model
        sim = Simulation(scene_from_dict(d))
        P = sim.P
        P.vel[:] = 0.0
        P.rho[:] = 1000.0 * (1.0 + 1e-3 * P.pos[dim - 1] / L)
        sim.evaluate()
        f = sim.P.fl > 0
        out[model] = np.abs(sim.drho[f]).max()
    assert out["molteni_2009"] > 1e-3  # the surface layers of the block see a one-sided support
    assert out["antuono_2010"] < 1e-9 * out["molteni_2009"], out


@pytest.mark.parametrize("integrator", ["verlet", "symplectic"])
def test_free_fall_is_exact_across_output_landings(integrator):
    """A lone particle under gravity (no neighbours: a = g), dt set by cfl_force (constant; cfl = 20 keeps the sound-speed limit out of it), output times
    that are no multiple of dt: every integrator here is exact for constant acceleration, v = g t and
    y = y0 + g t^2/2 to rounding, if the step shortened to land on an output time is handled consistently.
    The Verlet update v^(n+1) = v^(n-1) + 2 dt_n a^n with dt_n the shortened step would miss by
    (dt_(n-1) - dt_n) g at each landing (0.031 m/s here); the landing step and the next are Euler steps."""
    s = scene_from_dict({
        "case": {"name": "fall", "dim": 2, "length_scale": 1.0},
        "geometry": {"domain_min": [0.0, 0.0], "domain_max": [1.0, 1.0],
                     "fluid": [{"kind": "box", "min": [0.45, 0.85], "max": [0.55, 0.95]}]},
        "physics": {"gravity": [0.0, -9.81], "c0": 100.0},
        "numerics": {"resolution": 5.0, "t_end": 0.3, "integrator": integrator, "cfl": 20.0,
                     "cfl_force": 0.05}})
    sim = Simulation(s)
    assert sim.P.n == 1
    y0 = float(sim.P.pos[1, 0])
    seen = []
    run(sim, output_times=[0.0131, 0.0797, 0.1513, 0.2271],
        on_output=lambda q: seen.append((q.t, float(q.P.vel[1, 0]), float(q.P.pos[1, 0]), q.dt_limit)))
    assert len(seen) == 6 and sim.steps > 30
    assert sum(lim == "output" for *_, lim in seen) >= 4  # the landings happened
    assert [t for t, *_ in seen] == [0.0, 0.0131, 0.0797, 0.1513, 0.2271, 0.3]  # on them to the bit (sph.integrate.run)
    for t, v, y, _ in seen:
        assert abs(v + 9.81 * t) <= 1e-12 * 9.81 * 0.3
        assert abs(y - (y0 - 0.5 * 9.81 * t * t)) <= 1e-12
