"""A run shorter than its case's analysis needs (a user's `--set numerics.t_end=...`) ends with status ok and
NaN metrics (which no gate passes), never a traceback: the fits refuse records too short for them, and the
cavity's output times end on t_end even when it is shorter than the output interval."""
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from sph.scene import load_scene
from validation import metrics
from validation.cavity import Cavity

CASES = Path(__file__).resolve().parents[1] / "cases"


def test_fits_of_too_short_records_are_nan():
    t = np.array([0.0, 0.001, 0.002])
    fit = metrics.fit_damped_cosine(t, np.array([1.0, 0.99, 0.98]), omega_guess=10.0)
    assert all(math.isnan(v) for v in fit.values())
    assert math.isnan(metrics.decay_rate([0.0], [1.0]))
    assert math.isnan(metrics.decay_rate([0.0, 0.1, 0.2], [1.0, np.nan, -1.0]))  # one usable point
    assert metrics.decay_rate(t, np.exp(-2.0 * t)) == pytest.approx(2.0)
    m, _ = metrics.droplet_metrics(pd.DataFrame({"t": t, "a_x": [1.0, 0.99, 0.98]}), sigma=1.0, rho=1000.0,
                                   nu=1e-5, R=0.1, dim=2)
    assert math.isnan(m["m_period_rel_err"])


def test_output_times_are_the_decimals_of_the_interval():
    """k x interval to 15 digits: 3 x 0.05 is 0.15, and 12 x 0.05 is t_end = 0.6 (a new user's diagnostics.csv said
    0.15000000000000002 and 0.6000000000000001, so df[df.t == 0.15] found no row)."""
    from sph.run import output_times

    scene = load_scene(CASES / "dam_break_2d.toml", {"numerics.t_end": 0.6, "output.interval": 0.05})
    assert output_times(scene) == [k / 100 for k in range(0, 65, 5)]
    scene = load_scene(CASES / "dam_break_2d.toml", {"numerics.t_end": 0.2, "output.interval": 0.03})
    assert output_times(scene) == [0.0, 0.03, 0.06, 0.09, 0.12, 0.15, 0.18, 0.2]


def test_cavity_output_times_end_on_a_short_t_end():
    scene = load_scene(CASES / "cavity_2d.toml", {"numerics.t_end": 0.01})
    assert Cavity(scene).times() == [0.0, 0.01]
    full = Cavity(load_scene(CASES / "cavity_2d.toml")).times()
    assert full[-1] == load_scene(CASES / "cavity_2d.toml")["numerics"]["t_end"] and len(full) == 41


def test_dam_break_metrics_of_a_short_or_sparse_record_are_nan():
    """A front held flat past the record's end (np.interp) is not an error measure: a dam break run to 0.1 s
    reported m_front_rms 0.585, one sampled twice 1.51 (a new user's). The experiment itself, sampled as it is,
    still measures 0."""
    from validation.references import martin_moyce_front, martin_moyce_height

    Te, Ze = martin_moyce_front()
    tau, H = martin_moyce_height()
    full = pd.DataFrame({"T": np.linspace(0, 3.7, 41), "tau": np.linspace(0, 3.7, 41) / math.sqrt(2)})
    full["Z"] = np.interp(full["T"], Te, Ze)
    full["H"] = np.interp(full["tau"], tau, H)
    m = metrics.dam_break_metrics(full)
    assert m["m_front_rms"] < 0.02 and m["m_height_rms"] < 0.02
    short = full[full["T"] <= 1.5]
    sparse = full.iloc[[0, -1]]
    for rec in (short, sparse):
        m = metrics.dam_break_metrics(rec)
        assert all(math.isnan(m[k]) for k in ("m_front_rms", "m_front_rms_shifted", "m_front_shift", "m_height_rms"))
    assert metrics.front_metrics(Te, Ze)["m_front_rms"] == 0.0


def test_dam_break_analysis_says_why_its_metrics_are_null(capsys):
    """A run that stops short of T = 2.98, or samples it fewer than 10 times, is told why its metrics are null
    and what t_end and output.interval would give them (a new user's dam_break_3d at a/dx 8 to t_end = 0.15 s,
    T = 2.78: four nulls, no word why); a record that covers it says nothing."""
    from validation.cases import DamBreak

    scene = load_scene(CASES / "dam_break_2d.toml")
    s = math.sqrt(2 * 9.81 / scene["case"]["length_scale"])
    for t_end, n, said in ((2.78 / s, 11, True), (0.3, 3, True), (0.3, 41, False)):
        an = DamBreak(scene)
        an.rows = [{"t": t, "T": t * s, "Z": 1.0, "tau": t * s / math.sqrt(2), "H": 1.0}
                   for t in np.linspace(0.0, t_end, n)]
        _, m = an.finish()
        err = capsys.readouterr().err
        assert all(math.isnan(v) for v in m.values()) == said
        if said:
            assert "m_front_rms, m_front_rms_shifted, m_front_shift, m_height_rms null" in err
            assert "sqrt(2g/a) = 2.98 (t = 0.1608 s here)" in err
            assert "numerics.t_end >= 0.1608 s and output.interval <= 0.0179 s" in err
        else:
            assert err == ""
