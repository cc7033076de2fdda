"""Scene files: strict, declarative TOML in SI units (format: cases/README.md).

A scene is data: `load_scene(path, overrides)` merges it over `sph/defaults.toml` (optionally through an
`extends = "base.toml"` chain), checks every key against the defaults' types and the allowed values, and
returns a `Scene`. Any problem raises `SceneError` naming file, section, key and what was expected; the
command line turns that into exit code 2 before anything is written.
"""
from __future__ import annotations

import copy
import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from .models import allowed_names, chosen
from .scene_geometry import check_geometry

DEFAULTS_PATH = Path(__file__).with_name("defaults.toml")

# allowed names: the model registry's choices and kernel sets, and these
CHOICES = {
    **allowed_names(),
    ("numerics", "integrator"): ("verlet", "symplectic", "kdk"),
    ("physics", "particle_mass"): ("dx", "lattice"),
    ("numerics", "device"): ("cpu", "cuda"),
    ("initial", "field"): ("hydrostatic", "uniform", "taylor_green"),
    ("validation", "analysis"): ("none", "dam_break", "droplet", "droplet_rest", "poiseuille", "impact",
                                 "taylor_green", "couette", "cavity", "taylor_couette"),
}
POSITIVE = {
    ("case", "length_scale"), ("fluid", "rho0"), ("physics", "c0"), ("physics", "gamma"),
    ("numerics", "h_over_dx"), ("numerics", "resolution"), ("numerics", "cfl"),
    ("numerics", "cfl_viscous"), ("numerics", "cfl_force"), ("numerics", "cfl_surface_tension"),
    ("numerics", "max_steps"), ("numerics", "dt_collapse"),  # t_end: its own "required" check in _check
    ("numerics", "max_density_error"), ("output", "files_every"),
}
NON_NEGATIVE = {
    ("fluid", "nu"), ("fluid", "sigma"), ("physics", "delta"), ("physics", "artificial_viscosity"),
    ("physics", "viscosity_eta"), ("physics", "delta_eta"), ("physics", "transport_pressure"),
    ("physics", "surface_threshold"), ("physics", "surface_offset"), ("physics", "shifting_coefficient"),
    ("physics", "shifting_surface_threshold"), ("geometry", "wall_layers"), ("output", "interval"),
    ("output", "checkpoint_every"), ("output", "checkpoint_seconds"), ("output", "probe_interval"),
    ("numerics", "threads"), ("initial", "wavenumber"),
}
VECTOR_OR_NONE = {("physics", "gravity"), ("physics", "body_force")}
FACES = ("x-", "x+", "y-", "y+", "z-", "z+")


class SceneError(ValueError):
    """A scene file or override that is wrong; the message names file, section and key."""

    def __init__(self, file, section, key, message):
        self.file, self.section, self.key = file, section, key
        where = f"{file}: [{section}]" + (f" {key}" if key else "")
        super().__init__(f"{where}: {message}")


@dataclass
class Scene:
    """A checked scene: `data[section][key]`, plus derived quantities."""

    data: dict
    path: str = "<dict>"
    overrides: dict = field(default_factory=dict)

    def __getitem__(self, section):
        return self.data[section]

    @property
    def name(self):
        return self.data["case"]["name"]

    @property
    def dim(self):
        return self.data["case"]["dim"]

    @property
    def dx(self):
        """Particle spacing, m: case.length_scale / numerics.resolution."""
        return self.data["case"]["length_scale"] / self.data["numerics"]["resolution"]

    @property
    def h(self):
        """Smoothing length, m: numerics.h_over_dx dx."""
        return self.data["numerics"]["h_over_dx"] * self.dx

    @property
    def H(self):
        """Support radius, m: kappa h of the kernel set (sph.kernels.support_radius)."""
        from .kernels import support_radius

        return support_radius(self.data["numerics"]["kernel"], self.h)

    def vector(self, section, key):
        """A 'none'-or-vector key as a tuple of dim floats (zeros when 'none')."""
        v = self.data[section][key]
        return (0.0,) * self.dim if v == "none" else tuple(float(x) for x in v)

    def to_dict(self):
        return copy.deepcopy(self.data)


def wall_layer_count(wall_layers, H, dx):
    """Wall particle layers (faces and ring obstacles): geometry.wall_layers, or (0) enough to cover the kernel
    support H."""
    return wall_layers if wall_layers else int(math.ceil(H / dx - 1e-9))


def _type_name(v):
    return {bool: "a boolean", int: "an integer", float: "a number", str: "a string",
            list: "an array", dict: "a table"}.get(type(v), type(v).__name__)


def _read_toml(path):
    try:
        with open(path, "rb") as f:
            return tomllib.load(f)
    except FileNotFoundError:
        raise SceneError(path, "-", None, "file not found") from None
    except IsADirectoryError:
        raise SceneError(path, "-", None, "is a folder, not a scene file (.toml)") from None
    except PermissionError:
        raise SceneError(path, "-", None, "not readable (permission denied)") from None
    except tomllib.TOMLDecodeError as e:
        raise SceneError(path, "-", None, f"not valid TOML: {e}") from None


def _merge(base, over, file):
    out = copy.deepcopy(base)
    for sec, table in over.items():
        if sec == "extends":
            continue
        if sec not in base:
            raise SceneError(file, sec, None, f"unknown section; expected one of {sorted(base)}")
        if not isinstance(table, dict):
            raise SceneError(file, sec, None, "must be a table")
        for key, val in table.items():
            if sec == "geometry" and key == "fluid":
                out[sec][key] = copy.deepcopy(val)
                continue
            if key not in base[sec]:
                raise SceneError(file, sec, key, f"unknown key; expected one of {sorted(base[sec])}")
            out[sec][key] = copy.deepcopy(val)
    return out


def parse_override(text):
    """'section.key=value' -> (section, key, value); value parsed as a TOML value, else a string."""
    if "=" not in text or "." not in text.split("=", 1)[0]:
        raise SceneError("--set", "-", text, "expected section.key=value")
    lhs, rhs = text.split("=", 1)
    sec, key = lhs.strip().split(".", 1)
    try:
        val = tomllib.loads(f"v = {rhs.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        val = rhs.strip()
    return sec, key, val


def load_scene(path, overrides=None):
    """Load, merge and check a scene file. `overrides`: {"section.key": value} or ["section.key=value"]."""
    path = str(path)
    chain = []
    p = Path(path)
    seen = set()
    while True:
        raw = _read_toml(p)
        chain.append((str(p), raw))
        ext = raw.get("extends")
        if ext is None:
            break
        if not isinstance(ext, str):
            raise SceneError(str(p), "-", "extends", "must be a path string")
        p = (p.parent / ext).resolve()
        if p in seen:
            raise SceneError(path, "-", "extends", f"cycle through {p}")
        seen.add(p)
    data = _read_toml(DEFAULTS_PATH)
    defaults = copy.deepcopy(data)
    for file, raw in reversed(chain):
        data = _merge(data, raw, file)
    return _finish(data, defaults, path, overrides)


def scene_from_dict(d, overrides=None, name="<dict>"):
    """A scene built in code: `d` has the same sections as a file."""
    defaults = _read_toml(DEFAULTS_PATH)
    return _finish(_merge(defaults, d, name), defaults, name, overrides)


def _finish(data, defaults, path, overrides):
    if isinstance(overrides, dict):
        ov = dict(overrides)
    else:
        ov = {f"{s}.{k}": v for s, k, v in (parse_override(o) for o in (overrides or []))}
    for dotted, val in ov.items():
        sec, key = dotted.split(".", 1)
        data = _merge(data, {sec: {key: val}}, "--set")
    _check(data, defaults, path, set(ov))
    return Scene(data=data, path=path, overrides=ov)


def _blame(sec, key, overridden, file):
    """Where a bad value came from: `--set S.K` when that key, or a table or list above it (`--set
    geometry.fluid=[...]` for geometry.fluid[0].max), was given on the command line, else the scene file."""
    name = f"{sec}.{key}"
    for o in overridden:
        if name == o or name.startswith((o + ".", o + "[")):
            return f"--set {o}"
    return file


def _check_block_pressure(data, err):
    """A block's `pressure` must have a density in the EOS (sph.eos): p - p_b > -B for Tait (rho -> 0 there),
    > -rho0 c0^2 for the ideal gas."""
    ph, rho0 = data["physics"], data["fluid"]["rho0"]
    floor = ph["p_background"] - rho0 * ph["c0"] ** 2 / (ph["gamma"] if ph["eos"] == "tait" else 1.0)
    for i, b in enumerate(data["geometry"]["fluid"]):
        p = b.get("pressure", 0.0)  # a finite number (check_geometry, before this)
        if p <= floor:
            err("geometry", f"fluid[{i}].pressure", f"{p:g} Pa is at or below {floor:g} Pa, where the {ph['eos']} "
                f"equation of state's density reaches 0 (rho0 = {rho0:g}, c0 = {ph['c0']:g}, "
                f"p_background = {ph['p_background']:g})")


def _check(data, defaults, file, overridden=()):
    def err(sec, key, msg):  # a value given by --set is blamed on --set, not on the file
        raise SceneError(_blame(sec, key, overridden, file), sec, key, msg)

    for sec, table in defaults.items():
        for key, dval in table.items():
            val = data[sec][key]
            if (sec, key) in VECTOR_OR_NONE:
                if val != "none" and not (isinstance(val, list) and all(
                        isinstance(x, (int, float)) and not isinstance(x, bool) for x in val)):
                    err(sec, key, f"expected \"none\" or an array of numbers, got {val!r}")
                if val != "none" and not all(math.isfinite(x) for x in val):
                    err(sec, key, f"must be finite, got {val!r}")
                continue
            if isinstance(dval, float) and isinstance(val, int) and not isinstance(val, bool):
                val = data[sec][key] = float(val)
            if type(val) is not type(dval):
                err(sec, key, f"expected {_type_name(dval)}, got {_type_name(val)} ({val!r})")
            if isinstance(val, float) and not math.isfinite(val):
                err(sec, key, f"must be finite, got {val!r}")
            if isinstance(val, list):
                for x in val:
                    if isinstance(x, float) and not math.isfinite(x):
                        err(sec, key, f"must be finite, got {val!r}")
            if (sec, key) in CHOICES and val not in CHOICES[(sec, key)]:
                err(sec, key, f"expected one of {list(CHOICES[(sec, key)])}, got {val!r}")
            if (sec, key) in POSITIVE and not val > 0:
                err(sec, key, f"must be > 0, got {val!r}")
            if (sec, key) in NON_NEGATIVE and val < 0:
                err(sec, key, f"must be >= 0, got {val!r}")

    c, g, ph, nu = data["case"], data["geometry"], data["physics"], data["numerics"]
    if not re.fullmatch(r"[a-z0-9_]+", c["name"]):
        err("case", "name", f"required, letters a-z, digits and _ only, got {c['name']!r}")
    dim = c["dim"]
    if dim not in (2, 3):
        err("case", "dim", f"expected 2 or 3, got {dim}")
    for key in ("domain_min", "domain_max"):
        v = g[key]
        if len(v) != dim or not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v):
            err("geometry", key, f"expected {dim} numbers (case.dim = {dim}), got {v!r}")
        g[key] = [float(x) for x in v]
    if not all(a < b for a, b in zip(g["domain_min"], g["domain_max"])):
        err("geometry", "domain_max", "must exceed domain_min on every axis")
    if g["periodic"] == []:
        g["periodic"] = [False] * dim
    if len(g["periodic"]) != dim or not all(isinstance(x, bool) for x in g["periodic"]):
        err("geometry", "periodic", f"expected {dim} booleans, got {g['periodic']!r}")
    for f in g["walls"]:
        if f not in FACES[: 2 * dim]:
            err("geometry", "walls", f"unknown face {f!r}; expected some of {list(FACES[:2 * dim])}")
        if g["periodic"]["xyz".index(f[0])]:
            err("geometry", "walls", f"face {f!r} is on a periodic axis")
    for key in VECTOR_OR_NONE:
        v = data[key[0]][key[1]]
        if v != "none":
            if len(v) != dim:
                err(key[0], key[1], f"expected {dim} components, got {v!r}")
            data[key[0]][key[1]] = [float(x) for x in v]
    if nu["h_over_dx"] < 1.0:
        err("numerics", "h_over_dx", f"h must be >= dx (h_over_dx >= 1), got {nu['h_over_dx']}")
    if nu["t_end"] <= 0:
        err("numerics", "t_end", "required: the simulated time to reach, s (> 0)")
    if nu["integrator"] == "kdk" and ph["density"] != "summation":
        err("numerics", "integrator", "kdk needs physics.density = \"summation\" (with the continuity "
            "equation it is unstable; use \"verlet\")")
    if ph["transport_velocity"] != "none" and (ph["density"] != "summation" or nu["integrator"] != "kdk"):
        err("physics", "transport_velocity", f"{ph['transport_velocity']} needs physics.density = \"summation\" "
            "and numerics.integrator = \"kdk\" (u~ != u leaves the continuity equation inconsistent)")
    for ch, m in chosen(data):
        if m.positive is not None and not data[m.positive[0]][m.positive[1]] > 0:
            err(*m.positive, f"must be > 0 when {ch.section}.{ch.key} is set")
    if nu["device"] == "cuda":
        from .cuda import unavailable, unsupported

        missing = unsupported(data)
        if missing is not None:
            err(missing[0], missing[1], f"{missing[2]!r} has no CUDA form (numerics.device = \"cuda\"): use "
                "numerics.device = \"cpu\"")
        why = unavailable()
        if why is not None:
            err("numerics", "device", f"\"cuda\" cannot run here: {why}")
    check_geometry(data, file, err)
    lo, hi = g["domain_min"], g["domain_max"]
    dx = c["length_scale"] / nu["resolution"]
    for ax in range(dim):
        n = (hi[ax] - lo[ax]) / dx
        if g["periodic"][ax] and abs(n - round(n)) > 1e-6:
            err("numerics", "resolution", f"periodic axis {'xyz'[ax]}: its length must be a whole number "
                f"of dx = {dx:g} m, got {n:g}")
        if n < 2:
            err("numerics", "resolution", f"dx = {dx:g} m leaves fewer than 2 particles across axis {'xyz'[ax]}")
    from .kernels import support_radius

    H = support_radius(nu["kernel"], nu["h_over_dx"] * dx)
    need = wall_layer_count(0, H, dx)
    if 0 < g["wall_layers"] < need:
        err("geometry", "wall_layers", f"{g['wall_layers']} (layers of dx) covers {g['wall_layers']} dx of the kernel "
            f"support's {H / dx:.3g} dx: a fluid particle at a wall would see past it (and be drawn through); at "
            f"least {need} (0 gives that many)")
    from .neighbours import PERIODIC_MIN_CELLS as NMIN, SKIN

    cell = (1.0 + SKIN) * H  # the neighbour grid's cells (sph.cells)
    for ax in range(dim):
        length = hi[ax] - lo[ax]
        if g["periodic"][ax] and math.floor(length / cell) < NMIN:  # as sph.neighbours.make_grid counts them
            err("geometry", "periodic", f"axis {'xyz'[ax]}: its length {length:g} m holds fewer than {NMIN} cells of "
                f"the neighbour grid ({cell:g} m: {1.0 + SKIN:g}x the kernel's support at h = {nu['h_over_dx']:g} dx, "
                f"dx = {dx:g} m); make the domain at least {NMIN * cell:g} m long along it, or numerics.resolution "
                f"at least {nu['resolution'] * NMIN * cell / length:.4g}, or numerics.h_over_dx smaller")
    if nu["dt_collapse"] >= 1.0:
        err("numerics", "dt_collapse", f"must be < 1 (the run stops when dt falls below this fraction of its first "
            f"dt), got {nu['dt_collapse']:g}")
    _check_block_pressure(data, err)
    if any(isinstance(b, dict) and "packing" in b for b in g["obstacles"]):
        from . import ring_packing

        ring_packing.check(data, dx, wall_layer_count(g["wall_layers"], H, dx), err)
