"""What a hard run is measured by: `prepare` (a stability file's [setup] applied to the particles) and
`StabilityMonitor`, an analysis (validation/analysis.py) whose metrics the criteria read:

- max_density_error  max over every step of max |rho/rho0 - 1| (fluid)
- energy_ratio       max over outputs of (E_k + E_p)/(E_k + E_p)(0), E_k and E_p those of the run's energy rail
                     (sph.guards: E_p = sum m |g| h, h above the domain's corner gravity points to): mechanical
                     energy can only be dissipated, > 1 is created energy
- ekin_ratio         max over outputs of E_k/(E_k + E_p)(0)
- ekin_growth        max E_k over the second half of the run / max E_k over the first half
- min_pair_dx        min over outputs of the smallest fluid-fluid distance / dx (tensile clumping)
- clump_fraction     max over outputs of the fraction of fluid particles whose nearest fluid neighbour is
                     closer than 0.5 dx (pairing in the bulk, not an isolated pair in a spray)
- min_wall_dx        min over outputs of the smallest fluid-wall particle distance / dx (wall penetration)
- n_nonfinite        fluid particles with a NaN/inf position, velocity or density, over outputs
- n_outside          fluid particles outside the domain on a non-periodic axis (through a wall: dx/2 past its face,
                     the first wall layer, as the guard rail), over outputs
- spurious_velocity  max |u|/sqrt(g H) over outputs after `[setup] settle` s (H: fluid depth at t = 0)
- pressure_noise     at t_end, RMS of fluid p about its linear fit in height / (rho0 g H)
- profile_l2         at t_end, RMS of the row-averaged u(y) minus the Morris et al. series / its u_max
                     (body-force channels: periodic along the force)
"""
import math

import numpy as np
import pandas as pd

from sph.guards import kinetic_energy, nearest_dx, potential_energy, wrapped_positions

from .criteria import StabilityFileError


def prepare(sim, setup):
    """Apply a stability file's [setup] to the fluid particles (before the first step)."""
    P, dx = sim.P, sim.scene.dx
    f = P.fl > 0
    if setup.get("perturbation"):
        rng = np.random.default_rng(setup.get("seed", 1))
        d = setup["perturbation"] * dx * rng.uniform(-1.0, 1.0, size=P.pos.shape)
        pos = P.pos + np.where(f, d, 0.0)
        for k in range(sim.dim):  # periodic axes wrap; others are clipped into the domain
            if sim.periodic[k]:
                pos[k] = sim.lo[k] + np.mod(pos[k] - sim.lo[k], sim.length[k])
            else:
                pos[k] = np.where(f, np.clip(pos[k], sim.lo[k], sim.hi[k]), pos[k])
        P.pos[:] = pos
    if setup.get("fluid_velocity") is not None:
        v = np.asarray(setup["fluid_velocity"], dtype=float)
        if v.shape != (sim.dim,):
            raise StabilityFileError(f"fluid_velocity needs {sim.dim} components, got {v.tolist()}")
        P.vel[:, f] = v[:, None]
        sim.vel_prev[:, f] = v[:, None]
    return sim


class StabilityMonitor:
    """An observer for run_scene: `times()`, `observe(sim)` at outputs, `on_step(sim)` after each step;
    `finish()` -> ({"stability_series.csv": the outputs' rows}, metrics), also for an unstable run."""

    measures_unstable_runs = True

    def __init__(self, scene, setup=None):
        from sph.run import output_times

        self.scene = scene
        self.setup = setup or {}
        self._times = output_times(scene)
        g = np.array(scene.vector("physics", "gravity"))
        self.gnorm = float(np.linalg.norm(g))
        self.up = -g / self.gnorm if self.gnorm > 0 else None
        self.rows = []
        self.max_derr = 0.0
        self.E0 = None
        self.H = None
        self.final = {}

    def times(self):
        return self._times

    def on_step(self, sim):
        self.max_derr = max(self.max_derr, float(sim.stats["density_error"]))

    def _height(self, sim, pos):
        return self.up @ (pos - sim.lo[: sim.dim, None])

    def observe(self, sim):
        from scipy.spatial import cKDTree

        P, dx = sim.P, self.scene.dx
        f = P.fl > 0
        self.max_derr = max(self.max_derr, float(sim.stats["density_error"]))
        ek = kinetic_energy(sim)
        ep = potential_energy(sim) if self.up is not None else 0.0
        if self.E0 is None:
            self.E0 = ek + ep
            if self.up is not None:
                hf = self._height(sim, P.pos[:, f])
                self.H = float(hf.max() - hf.min() + dx)
        finite = np.isfinite(P.pos).all(axis=0) & np.isfinite(P.vel).all(axis=0) & np.isfinite(P.rho)
        n_nonfinite = int((f & ~finite).sum())
        out = np.zeros(P.n, dtype=bool)
        for k in range(sim.dim):
            if not sim.periodic[k]:
                out |= (P.pos[k] < sim.lo_escape[k]) | (P.pos[k] > sim.hi_escape[k])  # the guard rail's limits
        n_out = int((f & out).sum())
        # nearest fluid neighbour of each fluid particle, and nearest wall particle (periodic axes wrap)
        ok = finite
        d1 = nearest_dx(sim, f & ok)
        clump = float((d1 < 0.5).mean()) if d1.size else float("nan")
        rel, boxsize = wrapped_positions(sim, ok)
        fo = f[ok]
        dmin = float(d1.min()) if d1.size else float("nan")
        if (~fo).any():
            wmin = float(cKDTree(rel[:, ~fo].T, boxsize=boxsize).query(rel[:, fo].T, k=1)[0].min()) / dx
        else:
            wmin = float("nan")
        umax = float(np.sqrt((P.vel[:, f] ** 2).sum(axis=0)).max())
        self.rows.append(dict(t=sim.t, ekin=ek, epot=ep, umax=umax, min_pair_dx=dmin, min_wall_dx=wmin, clump_fraction=clump, n_nonfinite=n_nonfinite,
                              n_outside=n_out, density_error=float(sim.stats["density_error"])))
        self.final = {"pos": P.pos[:, f].copy(), "vel": P.vel[:, f].copy(), "p": P.p[f].copy(),
                      "t": sim.t, "lo": sim.lo.copy()}

    def metrics(self):
        r = pd.DataFrame(self.rows)
        m = {"max_density_error": self.max_derr, "n_nonfinite": int(r.n_nonfinite.max()),
             "n_outside": int(r.n_outside.max()), "min_pair_dx": float(r.min_pair_dx.min()),
             "min_wall_dx": float(r.min_wall_dx.min()), "clump_fraction": float(r.clump_fraction.max())}
        E0 = self.E0 or float("nan")
        m["energy_ratio"] = float(((r.ekin + r.epot) / E0).max()) if E0 > 0 else float("nan")
        m["ekin_ratio"] = float((r.ekin / E0).max()) if E0 > 0 else float("nan")
        t_half = 0.5 * r.t.max()
        first, second = r.ekin[r.t <= t_half].max(), r.ekin[r.t > t_half].max()
        m["ekin_growth"] = float(second / first) if first > 0 else float("nan")
        sc, F = self.scene, self.final
        if self.gnorm > 0 and self.H:
            late = r[r.t >= self.setup.get("settle", 0.0) - 1e-12]
            m["spurious_velocity"] = float(late.umax.max() / math.sqrt(self.gnorm * self.H))
            z = self.up @ (F["pos"] - F["lo"][: sc.dim, None])
            res = F["p"] - np.polyval(np.polyfit(z, F["p"], 1), z)
            m["pressure_noise"] = float(np.sqrt((res**2).mean()) / (sc["fluid"]["rho0"] * self.gnorm * self.H))
        else:
            m["spurious_velocity"] = m["pressure_noise"] = float("nan")
        fvec = np.array(sc.vector("physics", "body_force"))
        if np.linalg.norm(fvec) > 0 and sc.dim == 2:
            from .. import analytic

            Fm, nu, L = float(np.linalg.norm(fvec)), sc["fluid"]["nu"], sc["case"]["length_scale"]
            y = F["pos"][1] - F["lo"][1]
            row = np.floor(y / sc.dx).astype(int)
            n = np.bincount(row)
            ok = n > 0
            yc, u = np.bincount(row, y)[ok] / n[ok], np.bincount(row, F["vel"][0])[ok] / n[ok]
            ref = analytic.poiseuille_u(yc, F["t"], Fm, nu, L)
            m["profile_l2"] = float(np.sqrt(((u - ref) ** 2).mean()) / analytic.poiseuille_umax(Fm, nu, L))
        else:
            m["profile_l2"] = float("nan")
        return m

    def series(self):
        return pd.DataFrame(self.rows)

    def finish(self):
        return {"stability_series.csv": self.series()}, (self.metrics() if self.rows else {})
