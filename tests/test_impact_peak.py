"""tools/impact_peak.py without a run: its kernel on arrays is the scene's kernel (W sums to 1 over a lattice
of the scene's dx; W'(r)/r is W's derivative over r), and bad input exits 2 with the key named."""
import numpy as np

from sph.kernels import KERNEL_SETS, shape_functions, sigma
from sph.scene import load_scene
from tools import impact_peak

CASE = "cases/dam_break_impact_2d.toml"


def test_kernel_is_the_scenes_and_its_gradient_is_dw_dr_over_r():
    scene = load_scene(CASE)
    W, F = impact_peak._kernel(scene)
    dx, H = scene.dx, scene.H
    k = np.arange(-4, 5) * dx
    X, Y = np.meshgrid(k, k)
    r = np.hypot(X, Y)
    name = KERNEL_SETS[scene["numerics"]["kernel"]][0]
    f = shape_functions(name)[0]
    w = W(r)
    assert w.shape == r.shape and np.all(w[r >= H] == 0.0)
    i = np.flatnonzero((r < H).ravel())[3]
    assert w.ravel()[i] == sigma(name, 2) / H**2 * f(r.ravel()[i] / H)
    assert abs((w * dx * dx).sum() - 1.0) < 0.02  # a lattice sum of a normalised kernel at h = 1.3 dx
    rr = np.linspace(0.1, 0.9, 9) * H
    e = 1e-7 * H
    fd = (W(rr + e) - W(rr - e)) / (2 * e) / rr
    assert np.allclose(F(rr), fd, rtol=1e-6)


def test_bad_input_exits_2(tmp_path, capsys):
    assert impact_peak.main([CASE, "--out", str(tmp_path / "a"), "--sensor", "sensor_9"]) == 2
    assert "sensor_9" in capsys.readouterr().err
    assert impact_peak.main([CASE, "--out", str(tmp_path / "b"), "--from", "3", "--to", "2"]) == 2
    assert impact_peak.main([CASE, "--out", str(tmp_path / "c"), "--set", "numerics.resolution=-1"]) == 2
    assert not any(tmp_path.iterdir())
