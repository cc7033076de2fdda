"""Build the compiled step for exactly the terms a scene names.

`build_step(scene)` fills the CONFIG block of `sph/step_template.py` with the scene's constants
(dimension, periodic axes, EOS, density model, diffusion, viscosity, artificial viscosity, gravity,
body force, surface tension, kernel), writes it as `<cache>/sph_step_<hash>.py` and imports it. A term
the scene leaves out is a constant False in that module, so Numba compiles it away; the module is a
file, so `@njit(cache=True)` keeps the machine code across processes (a warm start only loads it).
The hash covers the configuration and the source of the solver, so an edit recompiles.
"""
import hashlib
import importlib.util
import os
import sys
from pathlib import Path

import numpy as np

from . import kernels

TEMPLATE = Path(__file__).with_name("step_template.py")
PARAMS = ["H", "h", "rho0", "c0", "gamma", "p_b", "nu", "alpha", "delta", "sigma", "threshold",
          "gx", "gy", "gz", "fx", "fy", "fz", "Lx", "Ly", "Lz", "dx", "shift", "shift_fs", "delta_norm"]
_loaded = {}


def cache_dir():
    d = Path(os.environ.get("SPH_CACHE_DIR", Path.home() / ".cache" / "sph-validate"))
    d.mkdir(parents=True, exist_ok=True)
    return d


def config(scene):
    """The compile-time constants of a scene's step (a dict of Python literals)."""
    ph, nu = scene["physics"], scene["numerics"]
    per = list(scene["geometry"]["periodic"]) + [False] * (3 - scene.dim)
    kw, kg, kl = kernels.KERNEL_SETS[nu["kernel"]]
    return {
        "DIM": scene.dim,
        "PX": per[0], "PY": per[1], "PZ": per[2],
        "EOS": {"tait": 0, "ideal_gas": 1}[ph["eos"]],
        "DENSITY_SUM": ph["density"] == "summation",
        "DIFFUSION": {"none": 0, "molteni_2009": 1, "fourtakas_2019": 2, "antuono_2010": 3}[ph["density_diffusion"]]
        if ph["density"] == "continuity" else 0,
        "VISC": {"none": 0, "mueller_2003": 1, "morris_1997": 2}[ph["viscosity"]],
        "ART_VISC": ph["artificial_viscosity"] > 0,
        "GRAVITY": ph["gravity"] != "none",
        "BODY": ph["body_force"] != "none",
        "ST": {"none": 0, "csf_morris_2000": 1, "colour_field_mueller_2003": 2, "csf_lsq": 3}[ph["surface_tension"]],
        "NO_SLIP": ph["wall_slip"] == "no_slip",
        "SHIFT": ph["shifting"] != "none",
        "_kernels": (kw, kg, kl),
    }


def _source(cfg):
    kw, kg, kl = cfg["_kernels"]
    d = cfg["DIM"]
    lines = [f"{k} = {v!r}" for k, v in cfg.items() if not k.startswith("_")]
    lines += [
        f"from sph.kernels import {kw}_f as W_F, {kw}_df as W_DF, {kw}_d2f as W_D2F",
        f"from sph.kernels import {kg}_df as G_DF",
        f"from sph.kernels import {kl}_df as L_DF, {kl}_d2f as L_D2F",
        f"SW, SG, SL = {kernels.sigma(kw, d)!r}, {kernels.sigma(kg, d)!r}, {kernels.sigma(kl, d)!r}",
    ]
    text = TEMPLATE.read_text()
    a = text.index("# ==== CONFIG")
    b = text.index("# ==== END CONFIG ====")
    return text[:a] + "# ==== CONFIG (generated) ====\n" + "\n".join(lines) + "\n" + text[b:]


def _solver_hash():
    h = hashlib.sha256()
    for f in ("step_template.py", "kernels.py", "eos.py", "neighbours.py", "scheme.py"):
        h.update((Path(__file__).parent / f).read_bytes())
    return h.hexdigest()[:12]


def build_step(scene_or_cfg):
    """The step module for a scene (or a `config` dict): functions equation_of_state, density_summation,
    wall_extrapolation, colour_pairs, colour_finish, density_gradient, init_rates, pair_rates,
    surface_forces (sph/step_template.py)."""
    cfg = scene_or_cfg if isinstance(scene_or_cfg, dict) else config(scene_or_cfg)
    src = _source(cfg)
    key = hashlib.sha256((src + _solver_hash()).encode()).hexdigest()[:16]
    if key in _loaded:
        return _loaded[key]
    name = f"sph_step_{key}"
    path = cache_dir() / f"{name}.py"
    if not path.exists() or path.read_text() != src:
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(src)
        os.replace(tmp, path)
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    _loaded[key] = mod
    return mod


def params(scene):
    """The runtime parameter vector of a scene's step, in the order of PARAMS."""
    from .kernels import support_radius

    ph, fl, nu = scene["physics"], scene["fluid"], scene["numerics"]
    g = scene["geometry"]
    L = np.zeros(3)
    L[: scene.dim] = np.array(g["domain_max"]) - np.array(g["domain_min"])
    gv = np.zeros(3)
    gv[: scene.dim] = scene.vector("physics", "gravity")
    fv = np.zeros(3)
    fv[: scene.dim] = scene.vector("physics", "body_force")
    vals = dict(H=support_radius(nu["kernel"], scene.h), h=scene.h, rho0=fl["rho0"], c0=ph["c0"],
                gamma=ph["gamma"] if ph["eos"] == "tait" else 1.0, p_b=ph["p_background"], nu=fl["nu"],
                alpha=ph["artificial_viscosity"], delta=ph["delta"], sigma=fl["sigma"],
                threshold=ph["surface_threshold"], gx=gv[0], gy=gv[1], gz=gv[2], fx=fv[0], fy=fv[1],
                fz=fv[2], Lx=L[0], Ly=L[1], Lz=L[2], dx=scene.dx, shift=ph["shifting_coefficient"],
                shift_fs=ph["shifting_surface_threshold"],
                delta_norm=surface_kernel_integral(nu["kernel"], scene.dim))
    return np.array([vals[k] for k in PARAMS], dtype=np.float64)



def surface_kernel_integral(kernel_set, dim):
    """I = integral of the interpolation kernel's shape f(|x|/H) over a (dim-1)-plane, in units of H^(dim-1):
    2D: int_-1^1 f(|s|) ds; 3D: 2 pi int_0^1 f(q) q dq. With it, n_s = sum_j f(q_ij) / (I H^(dim-1)) is the
    number of surface particles per unit length (area) of a surface layer (csf_lsq's surface measure)."""
    from scipy.integrate import quad

    from . import kernels as K

    f, _, _ = K.shape_functions(K.KERNEL_SETS[kernel_set][0])
    if dim == 2:
        return 2.0 * quad(f, 0.0, 1.0)[0]
    return 2.0 * np.pi * quad(lambda q: f(q) * q, 0.0, 1.0)[0]
