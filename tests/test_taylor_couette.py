"""Circular Couette flow (cases/taylor_couette_2d.toml; its gates run in tests/test_accuracy.py): the start-up
series (validation.analytic.taylor_couette_u) is right where it is known exactly, and the analysis reads the
two cylinders off the scene or says what is missing."""
from pathlib import Path

import numpy as np
import pytest

from sph.scene import load_scene
from validation import analytic
from validation.taylor_couette import cylinders

CASE = Path(__file__).resolve().parents[1] / "cases" / "taylor_couette_2d.toml"
R1, R2, OMEGA, NU = 1e-3, 2e-3, 0.025, 1e-6


@pytest.mark.parametrize("t", [0.0, 0.02, 0.2, np.inf])
def test_series(t):
    """u(R1) = Omega R1 and u(R2) = 0 at every t; u -> 0 inside at t = 0 as the terms grow (the series of
    -A r - B/r cancels the steady profile); A r + B/r at t = inf, which solves u_rr + u_r/r - u/r^2 = 0; in between the series
    solves u_t = nu (u_rr + u_r/r - u/r^2) (finite differences)."""
    r = np.linspace(R1, R2, 401)
    u = analytic.taylor_couette_u(r, t, OMEGA, R1, R2, NU, n_terms=200 if t == 0.0 else 60)
    u0 = OMEGA * R1
    assert abs(u[0] - u0) < 1e-12 * u0 and abs(u[-1]) < 1e-12 * u0
    if t == 0.0:  # away from r = R1, where the series converges as 1/n (the start's jump)
        coarse = analytic.taylor_couette_u(r, t, OMEGA, R1, R2, NU, n_terms=100)
        assert np.abs(u[80:-20]).max() < min(5e-3 * u0, 0.6 * np.abs(coarse[80:-20]).max())
    steady = analytic.taylor_couette_steady(r, OMEGA, R1, R2)
    d = R2**2 - R1**2
    assert np.allclose(steady, -OMEGA * R1**2 / d * r + OMEGA * R1**2 * R2**2 / d / r, rtol=1e-14)
    if t == np.inf:
        assert np.array_equal(u, steady)

    def operator(v):
        v_r = np.gradient(v, r)
        return np.gradient(v_r, r) + v_r / r - v / r**2

    if t == np.inf:
        assert np.abs(operator(u)[5:-5]).max() < 1e-4 * np.abs(u / r**2).max()
    if 0.0 < t < np.inf:
        dt = 1e-5
        ut = (analytic.taylor_couette_u(r, t + dt, OMEGA, R1, R2, NU)
              - analytic.taylor_couette_u(r, t - dt, OMEGA, R1, R2, NU)) / (2 * dt)
        assert np.abs(ut[5:-5] - NU * operator(u)[5:-5]).max() < 1e-3 * np.abs(ut).max()


def test_cylinders_of_the_case_and_what_is_missing():
    c, r1, r2, omega = cylinders(load_scene(CASE))
    assert list(c) == [0.0, 0.0] and (r1, r2, omega) == (R1, R2, OMEGA)
    one = load_scene(CASE, {"geometry.obstacles": [load_scene(CASE)["geometry"]["obstacles"][0]]})
    with pytest.raises(ValueError, match="two obstacles"):
        cylinders(one)
    obs = load_scene(CASE)["geometry"]["obstacles"]
    moved = [{**obs[0], "center": [1e-4, 0.0]}, obs[1]]
    with pytest.raises(ValueError, match="one centre"):
        cylinders(load_scene(CASE, {"geometry.obstacles": moved}))


def test_profiles_name_the_radius_r():
    """profiles.csv's radius column is `r` (it was `y`, as the channels' wall distance, a column whose name said
    the wrong thing): each ring's mean radius, with u its mean u_theta (probe 7)."""
    from types import SimpleNamespace

    from validation.taylor_couette import TaylorCouette

    scene = load_scene(CASE, {"numerics.resolution": 10.0})
    tc = TaylorCouette(scene)
    dx = scene.dx
    radii = tc.R1 + dx * np.array([0.3, 0.6, 1.5, 2.5])       # two particles in ring 0, one each in rings 1 and 2
    theta = np.array([0.0, 1.0, 2.0, 3.0])
    pos = tc.c[:, None] + radii * np.array([np.cos(theta), np.sin(theta)])
    ut = np.array([1e-5, 2e-5, 3e-5, 4e-5])
    vel = ut * np.array([-np.sin(theta), np.cos(theta)])
    tc.observe(SimpleNamespace(t=0.1, P=SimpleNamespace(pos=pos, vel=vel, fl=np.ones(4))))
    tables, _ = tc.finish()
    prof = tables["profiles.csv"]
    assert list(prof.columns) == ["t", "r", "u", "u_ref"]
    assert prof["r"].to_numpy() == pytest.approx([radii[:2].mean(), radii[2], radii[3]])
    assert prof["u"].to_numpy() == pytest.approx([1.5e-5, 3e-5, 4e-5])
