"""Probes on a tank at rest: pressure sensors read rho g depth within 1 % (on the side walls' faces, on the
floor's face and inside the fluid) and height gauges (inside, and on the walls' faces) the water depth within dx/2, at the hydrostatic start
and over the run (time mean: the weakly compressible tank rings acoustically, period ~4 depth/c0);
probes.csv holds every sample, and a resumed run keeps its samples.

The relaxed tank uses the quintic spline at h = dx, whose lattice gradient moment is 1.0008: with the
default Wendland C2 at h = 1.3 dx (moment 0.974) the solver's own tank settles 3.5 % above rho g depth,
which is the solver's discretisation (issue 14), not the probes'."""
import copy
import shutil

import numpy as np
import pandas as pd

from sph.checkpoint import load
from sph.run import run_scene
from sph.scene import scene_from_dict

DEPTH, G, RHO0 = 0.2, 9.81, 1000.0
TANK = {
    "case": {"name": "probe_tank", "dim": 2, "length_scale": 0.2},
    "geometry": {"domain_min": [0.0, 0.0], "domain_max": [0.4, 0.3], "walls": ["x-", "x+", "y-"],
                 "fluid": [{"kind": "box", "min": [0.0, 0.0], "max": [0.4, DEPTH]}]},
    "physics": {"c0": 20.0, "gravity": [0.0, -G], "density_diffusion": "fourtakas_2019"},
    "numerics": {"resolution": 20.0, "t_end": 0.08, "kernel": "quintic_spline", "h_over_dx": 1.0},
    "output": {"particles": False, "probe_interval": 0.002, "checkpoint_every": 13, "probes": [
        {"name": "wall_015", "kind": "pressure", "point": [0.0, 0.05]},    # left wall face, depth 0.15 m
        {"name": "wall_010", "kind": "pressure", "point": [0.4, 0.10]},    # right wall face, depth 0.10 m
        {"name": "floor", "kind": "pressure", "point": [0.2, 0.0]},        # floor face, depth 0.20 m
        {"name": "inside", "kind": "pressure", "point": [0.13, 0.07]},     # in the fluid, depth 0.13 m
        {"name": "gauge", "kind": "height", "point": [0.17, 0.0]},
        {"name": "gauge_wall", "kind": "height", "point": [0.0, 0.0]},     # on the left wall face (it read 0)
        {"name": "gauge_wall_r", "kind": "height", "point": [0.4, 0.05]},  # on the right one, 0.05 m up
    ]},
}
DEPTHS = {"wall_015": 0.15, "wall_010": 0.10, "floor": 0.20, "inside": 0.13}


def test_tank_at_rest_and_resume(tmp_path):
    scene = scene_from_dict(copy.deepcopy(TANK), name="probe_tank")
    summary, _ = run_scene(scene, tmp_path / "full", progress=False)
    assert summary["status"] == "ok"
    df = pd.read_csv(tmp_path / "full" / "probes.csv")
    assert list(df.columns) == ["t"] + [p["name"] for p in TANK["output"]["probes"]]
    assert len(df) == 41 and df["t"].iloc[0] == 0.0 and np.all(np.diff(df["t"]) > 0)
    for name, depth in DEPTHS.items():
        p_ref = RHO0 * G * depth
        assert abs(df[name].iloc[0] / p_ref - 1) <= 0.01, f"{name} at t = 0: {df[name].iloc[0]} vs {p_ref:.1f} Pa"
        mean = df[name].iloc[1:].mean()
        assert abs(mean / p_ref - 1) <= 0.01, f"{name}: time mean {mean:.1f} vs rho g depth = {p_ref:.1f} Pa"
    assert np.abs(df["gauge"] - DEPTH).max() <= 0.5 * scene.dx, df["gauge"].tolist()
    # on a wall face the walls' part of the support is out of the fluid fraction's normalisation
    assert np.abs(df["gauge_wall"] - DEPTH).max() <= 0.5 * scene.dx, df["gauge_wall"].tolist()
    assert np.abs(df["gauge_wall_r"] - (DEPTH - 0.05)).max() <= 0.5 * scene.dx, df["gauge_wall_r"].tolist()

    # resume from the last checkpoint (mid-run): the samples before it come back, those after are redone
    shutil.copytree(tmp_path / "full", tmp_path / "resumed")
    _, sim, outputs, last_good = load(tmp_path / "resumed")
    assert 0 < len(outputs["probes"]["rows"]) < len(df)
    run_scene(sim.scene, tmp_path / "resumed", progress=False, sim=sim, resume=(outputs, last_good))
    pd.testing.assert_frame_equal(pd.read_csv(tmp_path / "resumed" / "probes.csv"), df)


def test_the_last_sample_is_at_t_end(tmp_path):
    """t_end need not be a multiple of the probe interval: probes.csv still ends at t_end, as the
    diagnostics do (0, ~0.002, ..., ~0.010: each sample after the first step that reaches it; then 0.011)."""
    d = copy.deepcopy(TANK)
    d["numerics"]["t_end"] = 0.011
    d["output"]["checkpoint_every"] = 0
    summary, _ = run_scene(scene_from_dict(d, name="probe_tank"), tmp_path, progress=False)
    df = pd.read_csv(tmp_path / "probes.csv")
    assert summary["status"] == "ok" and len(df) == 7, df["t"].tolist()
    assert abs(df["t"].iloc[-1] - 0.011) < 1e-12 and 0.010 <= df["t"].iloc[-2] < 0.011 - 1e-6, df["t"].tolist()
    assert df.iloc[-1].notna().all()
