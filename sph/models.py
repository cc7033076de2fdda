"""The model registry: every physics choice a scene can make, in one place.

For each choice (a `physics.*` key) the registry gives the names a scene may write, the constant each
name sets in the generated step (sph.scheme), the runtime parameters it reads, the passes of the step
it needs and its time-step limit. From it come the scene check's allowed names (sph.scene), the
generated module's constants (`config`), the parameter vector and its indices (`PARAMS`, `index`,
`params`), the passes a run evaluates (`passes`) and the active time-step limits (`dt_limits`).

Adding a model: one `Model` entry below and its function in sph/terms/ (named after the paper), then
its branch in the pass that uses it (sph/passes/); the code is the value of its constant there.
"""
from dataclasses import dataclass

from . import moving_obstacles
from .kernels import KERNEL_SETS
from .terms.walls import MAX_MOVING, MOVING_SLOT

# The passes of a step, in the order a run evaluates them (sph/passes/, sph.integrate.Simulation.evaluate).
PASSES = ("density_summation", "equation_of_state", "wall_extrapolation", "colour_pairs", "colour_finish",
          "density_gradient", "viscosity_moment", "init_rates", "pair_rates", "surface_forces", "shift")
CORE_PASSES = ("wall_extrapolation", "init_rates", "pair_rates")


@dataclass(frozen=True)
class Model:
    """One named model: `code` is the value of its choice's constant in the generated step; `params` the
    runtime parameters it reads (PARAMS), `passes` the passes it needs, `dt_limit` the name of its
    time-step limit (sph.timestep), `positive` a (section, key) that must be > 0 when it is chosen,
    `function` its function (module.name under sph/), `source` its reference."""

    name: str
    code: object
    params: tuple = ()
    passes: tuple = ()
    dt_limit: str = None
    positive: tuple = None
    function: str = None
    source: str = ""


@dataclass(frozen=True)
class Choice:
    """A scene key ((section, key)) and its models; `const` names the generated step's constant, and
    `only_if` is a (section, key, value) without which the choice is off (its first model's code)."""

    section: str
    key: str
    const: str
    models: tuple
    only_if: tuple = None

    def model(self, name):
        return next(m for m in self.models if m.name == name)


CHOICES = (
    Choice("physics", "eos", "EOS", (
        Model("tait", 0, ("rho0", "c0", "gamma", "p_b"), function="eos.tait", source="Monaghan 1994"),
        Model("ideal_gas", 1, ("rho0", "c0", "p_b"), function="eos.ideal_gas", source="Batchelor 1967"),
    )),
    Choice("physics", "density", "DENSITY_SUM", (
        Model("continuity", False, passes=("equation_of_state",), source="Monaghan 1992"),
        Model("summation", True, passes=("density_summation",)),
    )),
    Choice("physics", "density_diffusion", "DIFFUSION", (
        Model("none", 0),
        Model("molteni_2009", 1, ("delta", "delta_eta"), function="terms.density_diffusion.molteni_2009",
              source="Molteni & Colagrossi 2009"),
        Model("fourtakas_2019", 2, ("delta", "delta_eta", "g"), function="terms.density_diffusion.fourtakas_2019",
              source="Fourtakas et al. 2019"),
        Model("antuono_2010", 3, ("delta", "delta_eta"), ("density_gradient",), function="terms.density_diffusion.antuono_2010",
              source="Antuono et al. 2010, Marrone et al. 2011"),
    ), only_if=("physics", "density", "continuity")),
    Choice("physics", "viscosity", "VISC", (
        Model("none", 0),
        Model("mueller_2003", 1, ("nu",), dt_limit="viscous", positive=("fluid", "nu"),
              function="terms.viscosity.mueller_2003", source="Mueller et al. 2003"),
        Model("morris_1997", 2, ("nu", "visc_eta"), dt_limit="viscous", positive=("fluid", "nu"),
              function="terms.viscosity.morris_1997", source="Morris et al. 1997"),
        Model("espanol_revenga_2003", 3, ("nu",), dt_limit="viscous_central", positive=("fluid", "nu"),
              function="terms.viscosity.espanol_revenga_2003", source="Espanol & Revenga 2003"),
    )),
    Choice("physics", "viscosity_correction", "VISC_CORR", (
        Model("none", False),
        Model("second_moment", True, passes=("viscosity_moment",), function="terms.viscosity.fatehi_2011_trace",
              source="Fatehi & Manzari 2011 (the trace of their second-moment normalisation)"),
    ), only_if=("physics", "viscosity", "morris_1997")),
    Choice("physics", "surface_tension", "ST", (
        Model("none", 0),
        Model("csf_morris_2000", 1, ("sigma", "threshold"), ("colour_pairs", "colour_finish", "surface_forces"),
              "surface_tension", ("fluid", "sigma"), "terms.surface_tension.csf_morris_2000", "Morris 2000"),
        Model("colour_field_mueller_2003", 2, ("sigma", "threshold"),
              ("colour_pairs", "colour_finish", "surface_forces"), "surface_tension", ("fluid", "sigma"),
              "terms.surface_tension.colour_field_mueller_2003", "Mueller et al. 2003"),
        Model("csf_lsq", 3, ("sigma", "threshold", "delta_norm"), ("colour_pairs", "colour_finish", "surface_forces"),
              "surface_tension", ("fluid", "sigma"), "terms.surface_tension.csf_lsq"),
        Model("csf_lsq_balanced", 4, ("sigma", "threshold", "dx", "surface_offset"),
              ("colour_pairs", "colour_finish", "surface_forces"), "surface_tension", ("fluid", "sigma"),
              "terms.surface_tension.csf_lsq_balanced", "Francois et al. 2006 (balanced force)"),
    )),
    Choice("physics", "wall_bc", "WALL_BC", (
        Model("adami_2012", 0, ("g", "p_b"), ("wall_extrapolation",), function="terms.walls.adami_2012",
              source="Adami, Hu & Adams 2012"),
    )),
    Choice("physics", "wall_suction", "WALL_SUCTION", (
        Model("fluid_tension", True, source="Adami, Hu & Adams 2012 (the fluid's own p in its wall pairs)"),
        Model("none", False, ("p_b",), function="terms.walls.wall_pair_floor"),
    )),
    Choice("physics", "wall_slip", "NO_SLIP", (
        Model("no_slip", True, function="terms.walls.ghost_velocity_sign"),
        Model("free_slip", False),
    )),
    Choice("physics", "shifting", "SHIFT", (
        Model("none", False),
        Model("sun_2017", True, ("shift_fs",), ("colour_pairs", "colour_finish", "shift"),
              function="terms.shifting.sun_2017", source="Sun et al. 2017"),
    )),
    Choice("physics", "transport_velocity", "TVF", (
        Model("none", False),
        Model("adami_2013", True, ("p_tv",), positive=("physics", "transport_pressure"),
              function="terms.transport_velocity.adami_2013_background", source="Adami, Hu & Adams 2013"),
    )),
)
# Switches: terms that a number or a vector turns on (not a named choice).
# (constant, section, key, test, params, model name)
SWITCHES = (
    ("ART_VISC", "physics", "artificial_viscosity", lambda v: v > 0, ("alpha",), "monaghan_1992"),
    ("GRAVITY", "physics", "gravity", lambda v: v != "none", ("g",), None),
    ("BODY", "physics", "body_force", lambda v: v != "none", ("f",), None),
    ("MOVING_WALLS", "geometry", "wall_velocity", lambda v: any(any(u) for u in v.values()),
     ("domain_lo", "domain_hi", "v_wall"), None),
    ("MOVING_OBSTACLES", "geometry", "obstacles", lambda v: any(moving_obstacles.is_moving(b) for b in v),
     ("domain_lo", "domain_hi", "dx", "obstacle_motion"), None),
)
KERNEL_KEY = ("numerics", "kernel")

# The runtime parameter vector `prm` of the step: (name, size, the generated step's index constant).
# The step reads prm[I_G + 1] for g_y; Python reads it by name (`index`, `value`).
PARAMS = (("H", 1, "I_H"), ("h", 1, "I_h"), ("rho0", 1, "I_RHO0"), ("c0", 1, "I_C0"), ("gamma", 1, "I_GAMMA"),
          ("p_b", 1, "I_PB"), ("nu", 1, "I_NU"), ("alpha", 1, "I_ALPHA"), ("delta", 1, "I_DELTA"),
          ("sigma", 1, "I_SIGMA"), ("threshold", 1, "I_THR"), ("g", 3, "I_G"), ("f", 3, "I_F"), ("L", 3, "I_L"),
          ("dx", 1, "I_DX"), ("shift_fs", 1, "I_SHIFT_FS"), ("delta_norm", 1, "I_DNORM"),
          ("visc_eta", 1, "I_VETA"), ("delta_eta", 1, "I_DETA"), ("p_tv", 1, "I_PTV"),
          # moving walls: the domain box and each face's velocity (x-, x+, y-, y+, z-, z+; 3 components each)
          ("domain_lo", 3, "I_DLO"), ("domain_hi", 3, "I_DHI"), ("v_wall", 18, "I_VW"),
          ("surface_offset", 1, "I_SOFF"),
          # moving obstacles: MAX_MOVING slots of their shape and motion (sph/terms/walls.py, sph.moving_obstacles)
          ("obstacle_motion", MAX_MOVING * MOVING_SLOT, "I_OM"))
_SIZE = {name: size for name, size, _ in PARAMS}
_INDEX = {}
for _name, _size, _ in PARAMS:
    _INDEX[_name] = sum(_SIZE[n] for n in _INDEX)
N_PARAMS = sum(_SIZE.values())


def index(name):
    """Index of parameter `name` (its first component for a vector) in the parameter vector."""
    return _INDEX[name]


def value(prm, name):
    """Parameter `name` of a parameter vector (a float, or an array view for a vector)."""
    k = _INDEX[name]
    return prm[k] if _SIZE[name] == 1 else prm[k:k + _SIZE[name]]


def choice(section, key):
    return next(c for c in CHOICES if (c.section, c.key) == (section, key))


def names(section, key):
    """The model names a scene may give for (section, key)."""
    if (section, key) == KERNEL_KEY:
        return tuple(KERNEL_SETS)
    return tuple(m.name for m in choice(section, key).models)


def allowed_names():
    """{(section, key): names} of every registry choice and the kernel sets: the scene check's lists."""
    out = {(c.section, c.key): names(c.section, c.key) for c in CHOICES}
    out[KERNEL_KEY] = names(*KERNEL_KEY)
    return out


def chosen(scene):
    """The scene's models: [(choice, model)], a choice that is off (only_if) as its first model."""
    out = []
    for c in CHOICES:
        m = c.model(scene[c.section][c.key])
        if c.only_if is not None and scene[c.only_if[0]][c.only_if[1]] != c.only_if[2]:
            m = c.models[0]
        out.append((c, m))
    return out


def switches(scene):
    """{constant: on} of the SWITCHES."""
    return {const: bool(test(scene[sec][key])) for const, sec, key, test, _, _ in SWITCHES}


def config(scene):
    """The compile-time constants of a scene's step (a dict of Python literals; `_kernels`: the kernel
    of each role, sph.kernels.KERNEL_SETS)."""
    per = list(scene["geometry"]["periodic"]) + [False] * (3 - scene.dim)
    cfg = {"DIM": scene.dim, "PX": per[0], "PY": per[1], "PZ": per[2]}
    for c, m in chosen(scene):
        cfg[c.const] = m.code
    cfg.update(switches(scene))
    cfg["_kernels"] = KERNEL_SETS[scene[KERNEL_KEY[0]][KERNEL_KEY[1]]]
    return cfg


def constants():
    """{NAME: code} of every model, for the generated step (NAME = the model name in capitals)."""
    return {m.name.upper(): m.code for c in CHOICES for m in c.models
            if m.name != "none" and type(m.code) is int}


def passes(scene):
    """The passes a run of this scene evaluates, in order (PASSES)."""
    need = set(CORE_PASSES)
    for _, m in chosen(scene):
        need.update(m.passes)
    return tuple(p for p in PASSES if p in need)


def dt_limits(scene):
    """Names of the model time-step limits that apply to the scene (sph.timestep)."""
    return {m.dt_limit for _, m in chosen(scene) if m.dt_limit}


def params(scene):
    """The runtime parameter vector of a scene's step, laid out as PARAMS."""
    import numpy as np

    from .kernels import surface_kernel_integral

    ph, fl = scene["physics"], scene["fluid"]
    g = scene["geometry"]
    L = np.zeros(3)
    L[: scene.dim] = np.array(g["domain_max"]) - np.array(g["domain_min"])
    gv = np.zeros(3)
    gv[: scene.dim] = scene.vector("physics", "gravity")
    fv = np.zeros(3)
    fv[: scene.dim] = scene.vector("physics", "body_force")
    vals = dict(H=scene.H, h=scene.h, rho0=fl["rho0"], c0=ph["c0"],
                gamma=ph["gamma"] if ph["eos"] == "tait" else 1.0, p_b=ph["p_background"], nu=fl["nu"],
                alpha=ph["artificial_viscosity"], delta=ph["delta"], sigma=fl["sigma"],
                threshold=ph["surface_threshold"], g=gv, f=fv, L=L, dx=scene.dx,
                shift_fs=ph["shifting_surface_threshold"], visc_eta=ph["viscosity_eta"], delta_eta=ph["delta_eta"],
                p_tv=ph["transport_pressure"],
                surface_offset=ph["surface_offset"],
                # a quadrature (and scipy's import, ~0.35 s of a short run) only for the models that read it
                delta_norm=surface_kernel_integral(scene[KERNEL_KEY[0]][KERNEL_KEY[1]], scene.dim)
                if any("delta_norm" in m.params for _, m in chosen(scene)) else 0.0)
    dlo, dhi, vw = np.zeros(3), np.zeros(3), np.zeros(18)
    dlo[: scene.dim], dhi[: scene.dim] = g["domain_min"], g["domain_max"]
    for face, v in g["wall_velocity"].items():
        k = 3 * ("xyz".index(face[0]) * 2 + (face[1] == "+"))
        vw[k:k + scene.dim] = v
    vals.update(domain_lo=dlo, domain_hi=dhi, v_wall=vw, obstacle_motion=moving_obstacles.parameters(scene))
    prm = np.zeros(N_PARAMS)
    for name, size, _ in PARAMS:
        prm[_INDEX[name]:_INDEX[name] + size] = vals[name]
    return prm

