"""What each case measures during an SPH run, and its metrics against the references.

A scene names its analysis (`[validation] analysis`); `analysis_for(scene)` returns an object with
`times()` (when to observe, s), `observe(sim)` (called by the run at those times) and `finish()`
-> (files, metrics): tables to write into the run folder and the `m_*` numbers of validation.metrics.

- dam_break: front Z = (x_front + dx/2)/a, x_front the largest x of fluid particles in the bottom 3 dx;
  residual height H = (y_max + dx/2)/(2a) of the particles within dx of the back wall (the dx/2 is a
  particle's half extent, so Z = H = 1 at t = 0); T = t sqrt(2g/a), tau = t sqrt(g/a).
- droplet: semi-axes a_k = sqrt(c <(x_k - x_c)^2>) from mass-weighted second moments about the centre
  of mass, c = 4 (ellipse) or 5 (ellipsoid), so a_k is the semi-axis of a uniform ellipse/ellipsoid.
  A polar-mode drop (fluid kind "polar", mode n) also gives eps, its mode amplitude from the n-th
  multipole moment: eps = <r^n cos(n theta)>/R^n in 2D, (2n + 1)/3 <r^n P_n(cos theta)>/R^n in 3D (exact to
  first order in eps for r_s = R (1 + eps cos n theta), resp. R (1 + eps P_n)); the fit then uses eps.
- droplet_rest: inside pressure (mass-weighted mean p within R/2 of the centre of mass), max and rms
  speed, and the shape moment m4 = <r^4 cos 4 theta>/<r^2>^2 at each output (DropletRest).
- poiseuille: u(y) averaged over particles of one lattice row at each probe time and at t_end, beside
  the series solution.
- couette: the same rows against the Couette start-up series (the face y+ moving at u0).
- cavity (validation/cavity.py): centre-line profiles u(y) at x = L/2 and v(x) at y = L/2 against Ghia,
  Ghia & Shin (1982).
- taylor_couette (validation/taylor_couette.py): u_theta(r) over rings of width dx between the rotating
  inner cylinder and the outer one at rest, against the start-up series and its steady A r + B/r.
- taylor_green: at every output time the vortex's amplitude (the mass-weighted projection of the velocity
  on the mode sin kx cos ky, -cos kx sin ky at the particles' positions: U e^(-2 nu k^2 t) exactly), the
  maximum speed and the kinetic energy sum m |v|^2/2; their decay rates (log-linear fits) against 2 nu k^2,
  2 nu k^2 and 4 nu k^2 (validation.analytic.taylor_green_decay). The kinetic energy also counts what
  leaves the mode for particle-scale noise, which the amplitude does not.
- impact: the wall pressure at the scene's pressure probes named sensor_<k> (sph.probes, sampled after steps
  every output.probe_interval), as p/(rho0 g H) against t sqrt(g/H), H = case.length_scale (the column
  height; Lobovsky et al. 2014's scales); metrics per sensor: the first impact's time and peak
  and the pressure impulse over the window after it (validation.metrics.impact_metrics), beside the same
  quantities of the experiment; `impact_series` also turns interFoam's probe record into this table.
"""
import math
import sys

import numpy as np
import pandas as pd

from sph.probes import Probes
from sph.run import output_times  # every output.interval and t_end: the analyses' series end at the run's end

from . import analytic, metrics
from .cavity import Cavity
from .taylor_couette import TaylorCouette


class DamBreak:
    def __init__(self, scene):
        g = scene.vector("physics", "gravity")
        if any(g[:-1]) or not g[-1] < 0:
            raise ValueError("analysis dam_break: needs physics.gravity along -y (-z in 3D): its front and height are "
                             "measured along x and up the last axis")
        self.scene = scene
        self.a = scene["case"]["length_scale"]
        self.g = float(np.linalg.norm(scene.vector("physics", "gravity")))
        self.rows = []

    def times(self):
        return output_times(self.scene)

    def observe(self, sim):
        P, dx = sim.P, self.scene.dx
        lo = sim.lo
        f = P.fl > 0
        up = self.scene.dim - 1  # gravity along the last axis
        x, z = P.pos[0, f] - lo[0], P.pos[up, f] - lo[up]
        bed = z < 3 * dx
        front = (x[bed].max() if bed.any() else x.max()) + 0.5 * dx
        wall = x < dx
        h = (z[wall].max() + 0.5 * dx) if wall.any() else 0.0
        t = sim.t
        self.rows.append({"t": t, "T": t * np.sqrt(2 * self.g / self.a), "Z": front / self.a,
                          "tau": t * np.sqrt(self.g / self.a), "H": h / (2 * self.a)})

    def finish(self):
        series = pd.DataFrame(self.rows)
        m = metrics.dam_break_metrics(series)
        self.note_short(series, m)
        return {"series.csv": series}, m

    def note_short(self, series, m):
        """Say why metrics are null: a record that stops before Martin & Moyce's last compared points, or has
        fewer than metrics.MIN_SAMPLES outputs up to them (a new user's 3D run to t_end = 0.15 s, T = 2.78, got
        four nulls and no word why), with the t_end and output.interval it needs."""
        null = [k for k, v in m.items() if math.isnan(v)]
        if not null:
            return
        T_need, tau_need = metrics.dam_break_span()
        s = math.sqrt(2 * self.g / self.a)
        t_need = max(T_need / s, tau_need * math.sqrt(2) / s)
        n = int((series["t"] <= t_need + 1e-12).sum())
        print(f"{self.scene.name}: {', '.join(null)} null: Martin & Moyce's front and height are compared up to "
              f"T = t sqrt(2g/a) = {T_need:g} (t = {t_need:.4g} s here) with at least {metrics.MIN_SAMPLES} outputs "
              f"by then; this record reaches T = {series['T'].max():.3g} (t = {series['t'].max():.4g} s) and has "
              f"{n}: numerics.t_end >= {t_need:.4g} s and output.interval <= "
              f"{t_need / (metrics.MIN_SAMPLES - 1):.3g} s", file=sys.stderr)


class Droplet:
    def __init__(self, scene):
        if scene["physics"]["surface_tension"] == "none" or not scene["fluid"]["sigma"] > 0.0:
            raise ValueError("analysis droplet: needs physics.surface_tension and fluid.sigma > 0 (its reference, "
                             "Rayleigh/Lamb's omega^2 = n(n^2 - 1) sigma/(rho R^3) in 2D, l(l - 1)(l + 2) sigma/(rho R^3) in "
                             "3D, is a drop's capillary oscillation)")
        self.scene = scene
        self.rows = []
        polar = [b for b in scene["geometry"]["fluid"] if b["kind"] == "polar"]
        self.polar = polar[0] if polar else None
        self.mode = self.polar["mode"] if self.polar else 2
        fl = scene["fluid"]
        period = 2.0 * np.pi / analytic.drop_omega(scene.dim, fl["sigma"], fl["rho0"], scene["case"]["length_scale"],
                                                   self.mode)
        if scene["numerics"]["t_end"] < period:  # a fit to less than one period: 704 s for 0.31 s at t_end 0.04
            raise ValueError(f"analysis droplet: t_end = {scene['numerics']['t_end']:g} s is shorter than one period "
                             f"of mode {self.mode} ({period:.3g} s, Rayleigh/Lamb with R = case.length_scale): the fit "
                             "of its period and damping needs at least one (validation.analysis = \"none\" runs it "
                             "without)")

    def times(self):
        return output_times(self.scene)

    def observe(self, sim):
        P = sim.P
        f, m, x, c = _fluid_about_centre(P)
        var = ((x - c) ** 2 * m).sum(axis=1) / m.sum()
        k = 4.0 if self.scene.dim == 2 else 5.0
        row = {"t": sim.t}
        row.update({"a_" + "xyz"[d]: float(np.sqrt(k * var[d])) for d in range(self.scene.dim)})
        if self.polar is not None:
            row["eps"] = mode_amplitude(x - c, m, self.mode, self.polar["radius"])
        self.rows.append(row)

    def finish(self):
        s = self.scene
        series = pd.DataFrame(self.rows)
        m, fit = metrics.droplet_metrics(series, s["fluid"]["sigma"], s["fluid"]["rho0"], s["fluid"]["nu"],
                                         s["case"]["length_scale"], s.dim, mode=self.mode)
        return {"series.csv": series, "fit.json": fit}, m


class DropletRest:
    """A drop that should stay (or become) a circle at rest: the inside pressure against Laplace's
    sigma/R (R from the fluid's mass at rest density, pi R^2 = sum m / rho0: the drop's size, which its
    curvature and so its Laplace pressure follow (a block's particles weigh rho0 times their area; rings
    packing sets them so); not sum m / rho, which a drop that starts at its Laplace pressure under a low c0
    makes smaller by its compression: 6 % in density for a 1 mm drop at c0 = 1, p_ref then 3 % high), the
    spurious speeds, and the non-circular part of the shape,
    m4 = <r^4 cos 4 theta> / <r^2>^2 about the centre of mass (0 for a disc, -0.6 for a square: a square
    relaxing to a circle takes it to 0). 2D only."""

    def __init__(self, scene):
        if scene.dim != 2:
            raise ValueError("analysis droplet_rest: needs case.dim = 2 (its shape moment m4 is a 2D one)")
        self.scene = scene
        self.rows = []
        self.R = None

    def times(self):
        return output_times(self.scene)

    def observe(self, sim):
        P = sim.P
        f, m, x, c = _fluid_about_centre(P)
        d = x - c
        r2 = (d**2).sum(axis=0)
        if self.R is None:
            self.R = float(np.sqrt(m.sum() / self.scene["fluid"]["rho0"] / np.pi))
        inner = r2 < (0.5 * self.R) ** 2
        cos4 = (d[0] ** 4 - 6 * d[0] ** 2 * d[1] ** 2 + d[1] ** 4)  # r^4 cos 4 theta
        speed = np.sqrt((P.vel[:, f] ** 2).sum(axis=0))
        self.rows.append({"t": sim.t, "p_inside": float((m[inner] * P.p[f][inner]).sum() / m[inner].sum()),
                          "u_max": float(speed.max()), "u_rms": float(np.sqrt((m * speed**2).sum() / m.sum())),
                          "m4": float((m * cos4).sum() / m.sum() / ((m * r2).sum() / m.sum()) ** 2)})

    def finish(self):
        s = self.scene
        series = pd.DataFrame(self.rows)
        return {"series.csv": series}, metrics.droplet_rest_metrics(
            series, s["fluid"]["sigma"], s["fluid"]["rho0"], self.R, s.dim)


class Poiseuille:
    def __init__(self, scene):
        if type(self) is Poiseuille:
            f = scene.vector("physics", "body_force")
            if not f[0] > 0 or not scene["geometry"]["periodic"][0] or scene["fluid"]["nu"] <= 0:
                raise ValueError("analysis poiseuille: needs a channel periodic along x, driven by physics.body_force "
                                 "along +x, with fluid.nu > 0 (its reference, Morris et al. 1997's series)")
        self.scene = scene
        self.F = float(np.linalg.norm(scene.vector("physics", "body_force")))
        self.nu = scene["fluid"]["nu"]
        self.L = scene["case"]["length_scale"]
        self.frames = []

    def times(self):
        t_end = self.scene["numerics"]["t_end"]
        return sorted({*metrics.PROBE_TIMES, t_end})

    def observe(self, sim):
        if sim.t == 0.0:
            return
        P, dx = sim.P, self.scene.dx
        f = P.fl > 0
        y = P.pos[1, f] - sim.lo[1]
        row = np.floor(y / dx).astype(int)
        n = np.bincount(row)
        ok = n > 0
        yc = (np.bincount(row, y) [ok]) / n[ok]
        u = np.bincount(row, P.vel[0, f])[ok] / n[ok]
        self.frames.append(pd.DataFrame({"t": sim.t, "y": yc, "u": u, "u_ref": self.reference(yc, sim.t)}))

    def reference(self, y, t):
        return analytic.poiseuille_u(y, t, self.F, self.nu, self.L)

    def scale(self):
        return analytic.poiseuille_umax(self.F, self.nu, self.L)

    def profile_metrics(self, prof):
        return metrics.poiseuille_metrics(prof, self.F, self.nu, self.L)

    def finish(self):
        prof = pd.concat(self.frames, ignore_index=True)
        self.note_unsteady(prof)
        return {"profiles.csv": prof}, self.profile_metrics(prof)

    def note_unsteady(self, prof):
        """Say so when the run ended before the flow was steady (its "_steady" metrics are then null,
        metrics.profile_metrics), with the time it needs: the slowest mode decays as exp(-pi^2 nu t / L^2)."""
        left = metrics.start_up_left(prof, lambda y: self.reference(y, math.inf), self.scale())
        if left > metrics.STEADY_TOL:
            t_end = float(prof["t"].max())
            t_need = t_end + self.L**2 / (math.pi**2 * self.nu) * math.log(left / metrics.STEADY_TOL)
            print(f"{self.scene.name}: not steady at t_end = {t_end:g} s: the analytic start-up is still "
                  f"{left:.2g} of the velocity scale from its steady profile (within {metrics.STEADY_TOL:g} from "
                  f"t = {t_need:.3g} s, numerics.t_end); m_l2_steady and m_linf_steady are null", file=sys.stderr)


class Couette(Poiseuille):
    """Poiseuille's row profiles against the Couette start-up series: the face y+ moving at u0 along x."""

    def __init__(self, scene):
        super().__init__(scene)
        wv = {f: v for f, v in scene["geometry"]["wall_velocity"].items() if any(v)}
        if set(wv) != {"y+"} or any(wv["y+"][1:]):
            raise ValueError("analysis couette: needs geometry.wall_velocity with only the face \"y+\" moving, "
                             f"along x; got {wv}")
        self.u0 = wv["y+"][0]

    def reference(self, y, t):
        return analytic.couette_u(y, t, self.u0, self.nu, self.L)

    def scale(self):
        return abs(self.u0)

    def profile_metrics(self, prof):
        return metrics.couette_metrics(prof, self.u0, L=self.L)


def mode_amplitude(d, m, n, R):
    """eps of mode n from the mass-weighted n-th multipole moment of positions d (dim, N) about the centre."""
    r = np.sqrt((d**2).sum(axis=0))
    if d.shape[0] == 2:
        return float((m * r**n * np.cos(n * np.arctan2(d[1], d[0]))).sum() / m.sum() / R**n)
    from scipy.special import eval_legendre

    mu = np.divide(d[2], r, out=np.ones_like(r), where=r > 0)
    return float((2 * n + 1) / 3 * (m * r**n * eval_legendre(n, mu)).sum() / m.sum() / R**n)


class Impact:
    def __init__(self, scene):
        if not any(p["kind"] == "pressure" and p["name"].startswith("sensor_") for p in scene["output"]["probes"]):
            raise ValueError("analysis impact: needs pressure probes named sensor_<k> in [[output.probes]] (the "
                             "wall sensors it compares)")
        self.scene = scene
        self.probes = Probes(scene)  # sampled and checkpointed by the run (validation.analysis.run_analysed)

    def times(self):
        return []

    def observe(self, sim):
        pass

    def finish(self):
        series = impact_series(self.scene, self.probes.frame())
        return {"series.csv": series}, metrics.impact_metrics(series)


def impact_series(scene, probes):
    """The impact table (t, t_nd = t sqrt(g/H), p_<k> = p/(rho0 g H) of each probe sensor_<k>) from a probes
    table (t in s, Pa per probe: SPH's probes.csv or interFoam's, validation/openfoam/probes.py)."""
    H = scene["case"]["length_scale"]
    g = float(np.linalg.norm(scene.vector("physics", "gravity")))
    series = pd.DataFrame({"t": probes["t"], "t_nd": probes["t"] * np.sqrt(g / H)})
    for p in scene["output"]["probes"]:
        if p["kind"] == "pressure" and p["name"].startswith("sensor_"):
            series["p_" + p["name"].removeprefix("sensor_")] = probes[p["name"]] / (scene["fluid"]["rho0"] * g * H)
    return series


class TaylorGreen:
    def __init__(self, scene):
        from sph.initial import wavenumber

        if scene["initial"]["field"] != "taylor_green":
            raise ValueError("analysis taylor_green: needs initial.field = \"taylor_green\" (its reference is that "
                             "vortex's decay)")

        self.scene = scene
        self.k = wavenumber(scene)
        self.rows = []

    def times(self):
        return output_times(self.scene)

    def observe(self, sim):
        P = sim.P
        f = P.fl > 0
        v2 = (P.vel[:, f] ** 2).sum(axis=0)
        lo = self.scene["geometry"]["domain_min"]
        m = P.mass[f]
        amp = metrics.taylor_green_amplitude(P.pos[0, f] - lo[0], P.pos[1, f] - lo[1], P.vel[0, f], P.vel[1, f], m, self.k)
        self.rows.append({"t": sim.t, "ekin": float(0.5 * (m * v2).sum()), "umax": float(np.sqrt(v2.max())),
                          "amplitude": amp})

    def finish(self):
        nu = self.scene["fluid"]["nu"]
        series = metrics.with_taylor_green_reference(pd.DataFrame(self.rows), nu, self.k)
        return {"series.csv": series}, metrics.taylor_green_metrics(series, nu, self.k)


ANALYSES = {"dam_break": DamBreak, "droplet": Droplet, "droplet_rest": DropletRest, "poiseuille": Poiseuille,
            "impact": Impact, "taylor_green": TaylorGreen, "couette": Couette, "cavity": Cavity,
            "taylor_couette": TaylorCouette}


def analysis_for(scene):
    """The scene's analysis (None for "none"), once it and the checks of FITS accept the scene; else a SceneError
    `FILE: [validation] analysis = "NAME": what does not fit` (FILE: `--set validation.analysis` when the
    analysis came from the command line, as sph.scene blames a key), which `sph run` turns into exit 2."""
    name = scene["validation"]["analysis"]
    if name == "none":
        return None
    from sph.scene import SceneError, _blame

    try:
        analysis = ANALYSES[name](scene)
        for check in FITS.get(name, ()):
            check(scene)
    except SceneError:
        raise
    except ValueError as e:
        msg = str(e).removeprefix(f"analysis {name}: ")
        raise SceneError(_blame("validation", "analysis", scene.overrides, scene.path), "validation",
                         f'analysis = "{name}"', msg) from None
    return analysis


def dam_break_column(scene):
    """Martin & Moyce's experiment, the only one their data (validation/references) cover: one column a =
    case.length_scale wide and 2a high (n^2 = 2) on a dry bed, against the wall x- and on the floor (y-, z- in 3D:
    the face below gravity), within a particle spacing dx (a box's lattice is whole particles: PySPH's 1 m x 2 m
    column is 34 x 67 particles of 0.03 m, 1.02 x 2.01 m); in 3D across the whole depth y, between walls or
    periodic (the 2D column extruded). ValueError naming what differs."""
    g, dim, a, dx = scene["geometry"], scene.dim, scene["case"]["length_scale"], scene.dx
    up, floor = dim - 1, "xyz"[dim - 1] + "-"
    missing = [f for f in ("x-", floor) if f not in g["walls"]]
    if missing:
        raise ValueError(f"needs walls x- (behind the column) and {floor} (the bed); geometry.walls = {g['walls']} "
                         f"lacks {' and '.join(missing)}")
    blocks = g["fluid"]
    if len(blocks) != 1:
        raise ValueError(f"needs one fluid block, the column on a dry bed; geometry.fluid has {len(blocks)}")
    b = blocks[0]
    if b["kind"] != "box":
        raise ValueError(f"needs geometry.fluid[0] to be a box (the column), got kind {b['kind']!r}")
    lo, hi, bmin, bmax = g["domain_min"], g["domain_max"], b["min"], b["max"]
    w, h = bmax[0] - bmin[0], bmax[up] - bmin[up]
    if abs(w - a) > dx or abs(h - 2 * a) > dx:
        raise ValueError(f"needs a column a wide and 2a high (Martin & Moyce's n^2 = 2, what their data cover; a = "
                         f"case.length_scale = {a:g} m, within dx = {dx:g} m); geometry.fluid[0] is {w:g} m wide and "
                         f"{h:g} m high")
    if abs(bmin[0] - lo[0]) > dx or abs(bmin[up] - lo[up]) > dx:
        raise ValueError(f"needs the column against the wall x- and on the floor {floor} (geometry.fluid[0].min = "
                         f"domain_min = {lo}, within dx = {dx:g} m); geometry.fluid[0].min = {bmin}")
    if dim == 3:
        if abs(bmin[1] - lo[1]) > dx or abs(bmax[1] - hi[1]) > dx:
            raise ValueError(f"needs the column across the whole depth y (the 2D column extruded: geometry.fluid[0] "
                             f"from domain_min to domain_max along y, {lo[1]:g} to {hi[1]:g} m); it spans "
                             f"{bmin[1]:g} to {bmax[1]:g} m")
        if not g["periodic"][1] and not {"y-", "y+"} <= set(g["walls"]):
            raise ValueError(f"needs the depth y closed, walls y- and y+ or periodic; geometry.walls = {g['walls']}")


def channel_width(scene):
    """Poiseuille's and Couette's series are across a channel of width L = case.length_scale between the walls
    y- and y+ (the domain's faces): ValueError when the scene is not one."""
    g, L = scene["geometry"], scene["case"]["length_scale"]
    if not {"y-", "y+"} <= set(g["walls"]):
        raise ValueError(f"needs walls y- and y+ (the channel's plates); geometry.walls = {g['walls']}")
    width = g["domain_max"][1] - g["domain_min"][1]
    if abs(L - width) > 1e-6 * width:
        raise ValueError(f"needs case.length_scale = the channel's width between the walls y- and y+, domain_max[1] "
                         f"- domain_min[1] = {width:g} m (the series' L); got {L:g} m")


def free_drop(scene):
    """A drop under surface tension alone (Rayleigh/Lamb's oscillation, Laplace's sigma/R at rest): ValueError
    without surface tension, or with gravity or a body force."""
    if scene["physics"]["surface_tension"] == "none" or not scene["fluid"]["sigma"] > 0.0:
        raise ValueError("needs physics.surface_tension and fluid.sigma > 0 (its reference is a drop under surface "
                         f"tension); got {scene['physics']['surface_tension']!r}, sigma = {scene['fluid']['sigma']:g}")
    for key in ("gravity", "body_force"):
        if any(scene.vector("physics", key)):
            raise ValueError(f"needs physics.{key} = \"none\" (its reference is a free drop); got "
                             f"{scene['physics'][key]}")


# What an analysis's reference assumes of the scene beyond what its constructor checks (run by analysis_for,
# after the constructor; the classes themselves observe any scene, as the tests use them)
FITS = {"dam_break": (dam_break_column,), "poiseuille": (channel_width,), "couette": (channel_width,),
        "droplet": (free_drop,), "droplet_rest": (free_drop,)}


def _fluid_about_centre(P):
    """(fluid mask, masses, positions, centre of mass (dim, 1)) of the fluid particles."""
    f = P.fl > 0
    m = P.mass[f]
    x = P.pos[:, f]
    return f, m, x, (x * m).sum(axis=1, keepdims=True) / m.sum()
