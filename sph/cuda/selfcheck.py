"""The device path against the CPU path, step by step, on small scenes (tests/test_cuda.py runs it in
Numba's CUDA simulator, with NUMBA_DISABLE_JIT=1: the CPU path as Python, nothing compiled; on a GPU machine
`python -m sph.cuda.selfcheck` runs it on the GPU against the compiled CPU path).

`compare(scene, steps)` advances a CPU Simulation and a CudaSimulation from the same particles and
returns, after each step listed, the largest difference of each field over the particles (matched by
id) relative to the field's largest magnitude: max_i |x_gpu - x_cpu| / max_i |x_cpu|.

SCENES: a 2D and a 3D block of fluid in the corner of walls x-, y- (z-) with open faces beyond, gravity, Tait, Morris viscosity,
fourtakas_2019 density diffusion and csf_lsq surface tension (the drops' model), a free surface above;
and variants for the other models (summation + kdk, antuono_2010 + the second-moment correction +
shifting + symplectic, Mueller / Espanol-Revenga viscosity, artificial viscosity, CSF, colour field,
free slip, ideal gas; the Mueller and quintic kernels; csf_lsq_balanced) and a channel periodic in x with a body
force, the cubic spline, a moving floor and a rotating disc.
"""
import argparse
import json
import sys

import numpy as np

from ..integrate import Simulation
from ..scene import scene_from_dict
from ..state import build_particles

FIELDS = ("pos", "vel", "rho", "p", "acc", "drho")
BASE = dict(eos="tait", c0=20.0, viscosity="morris_1997", density_diffusion="fourtakas_2019", delta=0.1,
            surface_tension="csf_lsq")
VARIANTS = {
    "base": {},
    "summation_kdk": dict(density="summation", density_diffusion="none", viscosity="mueller_2003",
                          surface_tension="colour_field_mueller_2003", _integrator="kdk", _kernel="mueller_2003"),
    "antuono_shift": dict(density_diffusion="antuono_2010", viscosity_correction="second_moment",
                          viscosity_eta=0.0, shifting="sun_2017", shifting_coefficient=0.5,
                          surface_tension="csf_morris_2000", _integrator="symplectic"),
    "central_artificial": dict(viscosity="espanol_revenga_2003", artificial_viscosity=0.05,
                               density_diffusion="molteni_2009", delta_eta=0.1, wall_slip="free_slip",
                               eos="ideal_gas", surface_tension="none", wall_suction="none",
                               _kernel="quintic_spline"),
    # a channel periodic in x between walls y-, y+ (Poiseuille's), driven by a body force, cubic spline; its
    # floor moving along x (a moving wall: the Adami ghost velocity 2 v_w - vtilde) and a disc in it rotating
    # about its centre (a moving obstacle: ghost velocity 2 Omega x r - vtilde). One scene for the three, as
    # each variant costs a step module's compile (~30-90 s of tests/test_cuda.py on a 2-core host)
    "periodic_channel": dict(surface_tension="none", density_diffusion="molteni_2009", gravity="none",
                             body_force=[0.5, 0.0], _periodic=True, _kernel="cubic_spline",
                             _initial={"field": "taylor_green", "U": 0.1},  # drho of a uniform channel: 0 +- round-off
                             _wall_velocity={"y-": [0.2, 0.0]}, _rotating_disc=5.0),
    # the 2D drops' surface tension (a gather pass: its device form is generated from its pieces)
    "balanced": dict(surface_tension="csf_lsq_balanced", surface_offset=0.5, _integrator="symplectic"),
}


def tank(dim, n_side=6, variant="base", device="cpu"):
    """A tank of fluid on the floor with a free surface and an empty column beside it; about n_side^dim
    fluid particles (a narrow block: few particles, every kind of neighbourhood)."""
    g = [0.0] * dim
    g[1] = -9.81
    ph = dict(BASE, gravity=g)
    v = VARIANTS[variant]
    ph.update({k: x for k, x in v.items() if not k.startswith("_")})
    integrator = v.get("_integrator", "verlet")
    dx = 1.0 / 100
    fx = n_side * dx
    box = [2.0 * fx] + [1.5 * fx] * (dim - 1)
    fluid_max = [fx] + [fx] * (dim - 1)
    walls = ["x-", "y-"] + (["z-"] if dim == 3 else [])  # open x+ (z+): fewer wall particles
    periodic = [False] * dim
    if v.get("_periodic"):  # x periodic over >= 3 cells of the support, the channel full of fluid
        box = fluid_max = [round(max(2 * n_side, 10) * dx, 12)] + [fx] * (dim - 1)
        walls, periodic[0] = ["y-", "y+"], True
    d = {
        "case": {"name": f"selfcheck_{dim}d_{variant}", "dim": dim, "length_scale": 1.0},
        "fluid": {"rho0": 1000.0, "nu": 1e-4, "sigma": 0.5},
        "geometry": {"domain_min": [0.0] * dim, "domain_max": box, "walls": walls, "periodic": periodic,
                     "fluid": [{"kind": "box", "min": [0.0] * dim, "max": fluid_max}]},
        "physics": ph,
        "numerics": {"kernel": v.get("_kernel", "wendland_c2"), "h_over_dx": 1.3, "resolution": 1.0 / dx,
                     "integrator": integrator,
                     "t_end": 1.0, "device": device,
                     "max_density_error": 0.9},  # summation density at a free corner: -40 %
        "output": {"particles": False},
    }
    if "_initial" in v:
        d["initial"] = v["_initial"]
    if "_rotating_disc" in v:  # radius fx/4 about the fluid block's centre
        d["geometry"]["obstacles"] = [{"kind": "ellipse", "center": [0.5 * fx] * dim, "semi_axes": [0.25 * fx] * dim,
                                       "angular_velocity": v["_rotating_disc"] if dim == 2 else [0.0, 0.0, v["_rotating_disc"]]}]
    if "_wall_velocity" in v:
        d["geometry"]["wall_velocity"] = {f: u + [0.0] * (dim - len(u)) for f, u in v["_wall_velocity"].items()}
    return scene_from_dict(d, name="selfcheck")


def _fields(sim):
    P = sim.P
    order = np.argsort(P.ids)
    out = {k: np.asarray(getattr(P, k))[..., order] for k in ("pos", "vel", "rho", "p")}
    out["acc"] = np.asarray(sim.acc)[..., order]
    out["drho"] = np.asarray(sim.drho)[..., order]
    return out


def compare(scene, steps):
    """{step: {field: max relative difference}} after each of `steps` (the CPU and the device paths from
    the same particles, each with its own adaptive dt; dt is compared too)."""
    from .simulation import CudaSimulation

    P = build_particles(scene)
    cpu, dev = Simulation(scene, P.copy()), CudaSimulation(scene, P.copy())
    out = {}
    for sim in (cpu, dev):
        sim.initialise()
    for k in range(1, max(steps) + 1):
        cpu.step()
        dev.step()
        if k in steps:
            a, b = _fields(cpu), _fields(dev)
            row = {f: float(np.max(np.abs(b[f] - a[f])) / max(np.max(np.abs(a[f])), 1e-300)) for f in FIELDS}
            row["dt"] = abs(dev.dt - cpu.dt) / cpu.dt
            row["t"] = cpu.t
            row["vel_max"] = float(np.max(np.abs(a["vel"])))
            row["acc_max"] = float(np.max(np.abs(a["acc"])))
            out[k] = row
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m sph.cuda.selfcheck", description=__doc__.split("\n\n")[0])
    ap.add_argument("--dim", type=int, default=2)
    ap.add_argument("--side", type=int, default=6, help="fluid particles along x of the tank's block")
    ap.add_argument("--variant", default="base", choices=[*VARIANTS, "all"],
                    help="all: every variant but base, one JSON object by variant")
    ap.add_argument("--steps", default="1,100", help="steps after which to compare, e.g. 1,100")
    a = ap.parse_args(argv)
    steps = sorted({int(s) for s in a.steps.split(",")})

    def one(variant):
        scene = tank(a.dim, a.side, variant, device="cuda")
        res = compare(scene, steps)
        P = build_particles(scene)
        return {"dim": a.dim, "variant": variant, "n": int(P.n), "n_fluid": int(P.n_fluid),
                "results": {str(k): v for k, v in res.items()}}

    if a.variant == "all":
        json.dump({v: one(v) for v in VARIANTS if v != "base"}, sys.stdout)
    else:
        json.dump(one(a.variant), sys.stdout)
    print()


if __name__ == "__main__":
    main()
