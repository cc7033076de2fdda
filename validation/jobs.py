"""What the validation sweep runs: a `Job` (case, solver, resolution, settings), the plans (QUICK, FULL),
a job's key (the run's input hash, as its cache folder has it) and `execute` (one job -> its results row).

The local sweep (validation/sweep.py) and the Dask path (validation/distributed.py) both build on this
module; it imports neither.
"""
import json
import time
from dataclasses import dataclass, field
from pathlib import Path

from . import rows
from .runner import REPO, run_key, run_sph, runs_root

CASES_DIR = REPO / "cases"
#: the task-key prefix (keys read "sph-validate-<solver>-<run key>")
KEY_PREFIX = "sph-validate"


@dataclass(frozen=True)
class Job:
    case: str
    solver: str                    # "sph" | "interfoam" | "icofoam"
    resolution: float
    settings: tuple = ()           # (("section.key", value), ...)
    est_s: float = 10.0            # expected wall time on this 2-core machine, for the up-front estimate

    @property
    def label(self):
        s = ", ".join(f"{k}={v}" for k, v in self.settings)
        return f"{self.solver} {self.case} @ {self.resolution:g}" + (f" [{s}]" if s else "")

    @property
    def scene_path(self):
        return CASES_DIR / f"{self.case}.toml"

    @property
    def overrides(self):
        """The `--set` overrides of an SPH job: its resolution, then its settings."""
        return {"numerics.resolution": self.resolution, **dict(self.settings)}


@dataclass
class Plan:
    sph_res: dict = field(default_factory=dict)     # case -> resolutions
    foam_res: dict = field(default_factory=dict)    # case -> resolutions
    settings: dict = field(default_factory=dict)    # case -> [overrides at the base resolution]


# Seconds per run with its step module compiled, on one thread beside a second run (a sweep's 2 processes on
# this 2-core host): the sweep's longest-first order and its up-front estimate. Measured in session 12 (the quick
# sweep and the 34 runs of 6c37723's full plan, warm caches, /work/out-lead/s12/); the entries marked (old) were not
# re-run then and are the earlier, slower code's.
def _estimate(case, solver, res):
    base = {"dam_break_2d": (40, 6.6), "droplet_2d": (20, 10.2), "droplet_mode3_2d": (15, 2.5),
            "droplet_rest_2d": (15, 2.0), "droplet_square_2d": (15, 6.3), "dam_break_impact_2d": (20, 2.1),
            "taylor_green_2d": (50, 9.1), "droplet_3d": (15, 208), "poiseuille_2d": (40, 11.6),
            "dam_break_3d": (16, 51), "couette_2d": (20, 0.9), "cavity_2d": (25, 7.4), "taylor_couette_2d": (20, 2.8),
            # (old)
            "droplet_low_nu_2d": (15, 7), "cavity_re1000_2d": (50, 600),
            "dam_break_2d_long": (160, 3600)}  # T = 8: ~76k steps of 65,618 particles (51,200 fluid), 0.044 s/step
    # on one thread of this machine when quiet (0.095 s/step at load 12): 55 min, up to 2 h on a busy machine
    if solver == "interfoam":
        base = {"dam_break_2d": (40, 94), "droplet_2d": (20, 48), "droplet_3d": (10, 129), "poiseuille_2d": (40, 34),
                # (old)
                "dam_break_3d": (10, 200),
                "dam_break_impact_2d": (20, 100)}  # 8,560 cells, 3,507 steps (dt capped at the 0.2 ms probe interval);
        # 34,400 cells at 40: 600 s of CPU (834 s wall at load ~3)
    if solver == "icofoam":
        base = {"couette_2d": (20, 2.2), "cavity_2d": (50, 11.2),
                # (old)
                "cavity_re1000_2d": (100, 330),
                "taylor_green_2d": (100, 155)}  # 5000 steps at any resolution: 7.4 / 26 / 154 s at 25 / 50 / 100
    r0, t0 = base.get(case, (res, 30))
    dim = 3 if case.endswith("3d") else 2
    return t0 * (res / r0) ** (dim + 1)


QUICK = Plan(
    sph_res={"poiseuille_2d": [10.0, 20.0], "dam_break_2d": [20.0, 40.0], "droplet_2d": [15.0, 20.0],
             "droplet_mode3_2d": [15.0], "dam_break_impact_2d": [20.0], "taylor_green_2d": [25.0, 50.0],
             "droplet_rest_2d": [15.0], "droplet_square_2d": [15.0], "droplet_3d": [8.0, 10.0],
             "dam_break_3d": [8.0, 12.0], "couette_2d": [10.0, 20.0], "cavity_2d": [25.0],
             "taylor_couette_2d": [10.0, 20.0]},
    foam_res={"poiseuille_2d": [10.0, 20.0], "dam_break_2d": [10.0, 20.0], "droplet_2d": [10.0],
              "couette_2d": [20.0], "cavity_2d": [50.0], "taylor_green_2d": [25.0]},
    settings={"dam_break_2d": [{"physics.density_diffusion": "none"}, {"numerics.kernel": "cubic_spline"}]},
)
# cavity_re1000_2d: one SPH resolution, no gate (5.9 % off Ghia at 50 across with the transport velocity; the case file says why)
FULL = Plan(
    sph_res={"poiseuille_2d": [10.0, 20.0, 40.0], "dam_break_2d": [20.0, 40.0, 80.0],
             "droplet_2d": [15.0, 20.0, 30.0], "droplet_low_nu_2d": [30.0], "droplet_mode3_2d": [15.0, 30.0],
             "droplet_rest_2d": [15.0, 30.0], "droplet_square_2d": [15.0, 30.0],
             "dam_break_impact_2d": [20.0, 40.0, 80.0], "taylor_green_2d": [25.0, 50.0, 100.0], "droplet_3d": [10.0, 15.0, 20.0],
             "dam_break_3d": [12.0, 16.0], "couette_2d": [10.0, 20.0, 40.0], "cavity_2d": [25.0, 50.0],
             "cavity_re1000_2d": [50.0], "dam_break_2d_long": [160.0], "taylor_couette_2d": [10.0, 20.0, 40.0]},
    foam_res={"poiseuille_2d": [10.0, 20.0, 40.0], "dam_break_2d": [10.0, 20.0, 40.0],
              "droplet_2d": [10.0, 20.0], "droplet_3d": [10.0], "couette_2d": [20.0, 40.0],
              "cavity_2d": [50.0, 100.0], "cavity_re1000_2d": [50.0, 100.0], "taylor_green_2d": [50.0, 100.0],
              "dam_break_impact_2d": [20.0, 40.0]},
    settings={
        "dam_break_2d": [{"numerics.kernel": "cubic_spline"}, {"numerics.kernel": "quintic_spline"},
                         {"physics.density_diffusion": "none"}, {"physics.density_diffusion": "molteni_2009"},
                         {"numerics.cfl": 0.1}, {"numerics.h_over_dx": 1.5}],
        "droplet_2d": [{"physics.surface_tension": "csf_morris_2000", "physics.surface_threshold": 0.1},
                       {"physics.surface_tension": "colour_field_mueller_2003"},
                       {"physics.shifting_coefficient": 1.0}, {"numerics.h_over_dx": 1.5}],
        "poiseuille_2d": [{"numerics.kernel": "quintic_spline", "numerics.h_over_dx": 1.0,
                           "physics.viscosity_correction": "none"},
                          {"physics.viscosity_correction": "none"}, {"physics.viscosity_eta": 0.1},
                          {"physics.viscosity": "mueller_2003"}],
    },
)


def plan_jobs(plan, cases=None, with_foam=True):
    jobs = []
    for case, rs in plan.sph_res.items():
        if cases and case not in cases:
            continue
        for r in rs:
            jobs.append(Job(case, "sph", r, est_s=_estimate(case, "sph", r)))
        for s in plan.settings.get(case, []):
            jobs.append(Job(case, "sph", rs[0], tuple(sorted(s.items())), est_s=_estimate(case, "sph", rs[0])))
    if with_foam:
        for case, rs in plan.foam_res.items():
            if cases and case not in cases:
                continue
            solver = foam_solver(case)
            jobs.extend(Job(case, solver, r, est_s=_estimate(case, solver, r)) for r in rs)
    return jobs


def planned(case):
    """Whether a plan (QUICK or FULL) names the case."""
    return any(case in p.sph_res or case in p.foam_res for p in (QUICK, FULL))


def unplanned_jobs(case, quick):
    """The SPH runs of a case that no plan names (a user's own cases/<case>.toml): at the scene's own
    numerics.resolution and every resolution its SPH gates name (in a quick sweep those of its gates that are not
    slow), so that each gate has its run; no OpenFOAM reference (validation/openfoam's recipes are the shipped
    cases'). A new user's case was accepted by `--cases` and then run at none (session 24)."""
    from sph.scene import load_scene

    from .gates import load_gates, resolutions

    scene = load_scene(CASES_DIR / f"{case}.toml")
    rs = {float(scene["numerics"]["resolution"])}
    for g in load_gates(scene):
        if g["solver"] == "sph" and not (quick and g["slow"]):
            rs.update(resolutions(g))
    return [Job(case, "sph", r, est_s=_estimate(case, "sph", r)) for r in sorted(rs)]


def foam_solver(case):
    """The OpenFOAM solver of a case's reference runs: icoFoam for the single-phase wall-driven and periodic
    flows (validation/openfoam/icofoam.py: cavity, Couette, Taylor-Green), interFoam for the rest."""
    from .openfoam.icofoam import KINDS

    return "icofoam" if case.startswith(KINDS) else "interfoam"


def job_key(job):
    """The Dask task key of a job: the local cache's input hash (same scene, same source -> same key)."""
    if job.solver == "sph":
        from sph.scene import load_scene

        return f"{KEY_PREFIX}-sph-{run_key(load_scene(job.scene_path, job.overrides))}"
    if job.solver in ("interfoam", "icofoam"):
        from .openfoam.api import cache_key, load_scene_for
        from .openfoam.icofoam import key_options

        try:
            from .openfoam.env import openfoam_version

            version = openfoam_version()
        except Exception:  # OpenFOAM missing on the client: the key is still the inputs' hash
            version = "unknown-on-client"
        scene = load_scene_for(job.scene_path, job.resolution)
        options = key_options(scene) if job.solver == "icofoam" else None
        return f"{KEY_PREFIX}-{job.solver}-{cache_key(scene.to_dict(), job.resolution, version, options)}"
    raise ValueError(f"unknown solver {job.solver!r} in {job}")


def summary_path(job, out_root):
    """Where the cache keeps this job's summary.json (as run_sph / run_interfoam look)."""
    key = job_key(job).rsplit("-", 1)[-1]
    if job.solver == "sph":
        return Path(out_root or runs_root()) / "sph" / job.case / key / "summary.json"
    from .openfoam.api import runs_root as foam_root

    return foam_root(None if out_root is None else Path(out_root) / "openfoam") / job.case / key / "summary.json"


def was_cached(job, out_root):
    """True when `execute(job, out_root)` would read the row back instead of running."""
    try:
        p = summary_path(job, out_root)
        if not p.exists():
            return False
        d = json.loads(p.read_text())
        return "row" in d if job.solver == "sph" else d.get("status") == "ok"
    except Exception:
        return False


def execute(job, out_root=None, threads=1):
    """Run one job (in a worker process); returns its results row (status "failed" on an exception)."""
    import numba

    numba.set_num_threads(max(1, min(threads, numba.config.NUMBA_NUM_THREADS)))
    t0 = time.perf_counter()
    try:
        if job.solver == "sph":
            return run_sph(job.scene_path, job.overrides, out_root=out_root, progress=False)
        from .openfoam import run_icofoam, run_interfoam

        run = run_icofoam if job.solver == "icofoam" else run_interfoam
        return run(job.scene_path, job.resolution, out_root=None if out_root is None else Path(out_root) / "openfoam",
                   progress=False)
    except Exception as e:  # a failed run is a row that says so, never a missing row
        return rows.failed_row(job, f"{type(e).__name__}: {e}", time.perf_counter() - t0)
