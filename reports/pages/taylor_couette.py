"""Taylor-Couette page ([validation] analysis = "taylor_couette"): u_theta(r) of profiles.csv (its r is the
ring's mean radius, its u the ring's u_theta; runs written before the column was named r call it y) at the probe
times and t_end against the start-up series the analysis wrote beside it (validation.analytic.taylor_couette_u),
drawn as the Poiseuille page draws its profiles."""
from __future__ import annotations

from .common import Page
from .poiseuille import series_figures as _profiles

ANALYSIS = "taylor_couette"
MAIN_METRICS = ("l2_steady", "linf_steady", "l2_t0_0225")


def series_figures(page: Page) -> bool:
    return _profiles(page, "u_theta(r)", ("u_theta [m/s]", "r [m]"), coord="r", older=("y",))
