"""The channels' metrics (validation.metrics.profile_metrics): "_steady" only where the run reached steady state."""
import math

import numpy as np
import pandas as pd
import pytest

from validation import analytic, metrics


def _profiles(t_end, F=1e-3, nu=5e-6, L=2e-3, n=20, err=0.003):
    """A body-force channel's rows at the probe times and t_end: the analytic start-up times (1 + err)."""
    y = (np.arange(n) + 0.5) * L / n
    frames = []
    for t in sorted({*metrics.PROBE_TIMES, t_end}):
        if t <= t_end:
            u_ref = analytic.poiseuille_u(y, t, F, nu, L)
            frames.append(pd.DataFrame({"t": t, "y": y, "u": u_ref * (1 + err), "u_ref": u_ref}))
    return pd.concat(frames, ignore_index=True), (F, nu, L)


def test_steady_metric_is_null_before_the_flow_is_steady():
    """A new user's 2 mm channel (nu = 5e-6, L^2/nu = 0.8 s) run to t = 0.1 s, its first mode still 0.3 of u_max:
    m_l2_steady was its start-up error (0.3 %) under the name "steady"; null now, the start-up metrics kept."""
    prof, (F, nu, L) = _profiles(0.1)
    m = metrics.poiseuille_metrics(prof, F, nu, L)
    assert math.isnan(m["m_l2_steady"]) and math.isnan(m["m_linf_steady"])
    assert m["m_l2_t0_045"] == pytest.approx(metrics.l2_linf(prof.u[prof.t == 0.045], prof.u_ref[prof.t == 0.045],
                                                             analytic.poiseuille_umax(F, nu, L))[0])
    assert math.isnan(m["m_l2_t0_1125"])  # past t_end
    left = metrics.start_up_left(prof, lambda y: analytic.poiseuille_u(y, math.inf, F, nu, L),
                                 analytic.poiseuille_umax(F, nu, L))
    assert 0.25 < left < 0.35


def test_steady_metric_where_the_flow_is_steady():
    prof, (F, nu, L) = _profiles(1.2)  # exp(-pi^2 nu t / L^2) = 4e-7
    m = metrics.poiseuille_metrics(prof, F, nu, L)
    assert 0.0 < m["m_l2_steady"] < 0.003 and np.isfinite(m["m_linf_steady"])


def test_couette_steady_check_needs_the_gap():
    y = (np.arange(10) + 0.5) * 1e-4
    prof = pd.DataFrame({"t": 0.001, "y": y, "u": analytic.couette_u(y, 0.001, 1e-2, 1e-4, 1e-3),
                         "u_ref": analytic.couette_u(y, 0.001, 1e-2, 1e-4, 1e-3)})  # L^2/nu = 0.01 s: unsteady at 1 ms
    assert math.isnan(metrics.couette_metrics(prof, 1e-2, L=1e-3)["m_l2_steady"])
    assert metrics.couette_metrics(prof, 1e-2)["m_l2_steady"] == 0.0  # no gap given: not checked (Taylor-Couette's way)


def test_poiseuille_analysis_says_when_it_is_not_steady(capsys):
    from types import SimpleNamespace

    from validation.cases import Poiseuille

    an = Poiseuille.__new__(Poiseuille)
    an.scene, an.F, an.nu, an.L = SimpleNamespace(name="pois_a"), 1e-3, 5e-6, 2e-3
    an.frames = [_profiles(0.1)[0]]
    _, m = an.finish()
    err = capsys.readouterr().err
    assert "pois_a: not steady at t_end = 0.1 s" in err and "m_l2_steady and m_linf_steady are null" in err
    assert math.isnan(m["m_l2_steady"])
