"""Single-phase flows in icoFoam (transient incompressible laminar PISO), generated from the scene: the
lid-driven cavity (OpenFOAM's first tutorial, `incompressible/icoFoam/cavity`), Couette start-up and the
decaying Taylor-Green vortex. One fluid fills the domain; a wall face is `noSlip` (`slip` for free slip), or
`fixedValue` at its `geometry.wall_velocity`; periodic axes are `cyclic`; p is kinematic (p/rho),
zeroGradient on walls, fixed at cell 0 (pRefCell) since the domain is closed. icoFoam has no adaptive time
step: deltaT = COURANT dx/v_max (v_max: the fastest wall, or the vortex's U), at most the output interval /
STEPS_PER_OUTPUT (Couette's wall is slow; its early profiles need small steps for the implicit Euler's
first-order error, which in the vortex's decay rate is nu k^2 dt, 3e-4 relative). Schemes and solvers are
the tutorial's (Gauss linear, PCG/DIC for p, GAMG in the cavity, 2 PISO correctors), with tighter tolerances.

Taylor-Green (`taylor_green*`): a doubly periodic box (every axis `cyclic`, no walls), at rest but for the
scene's `initial.field = "taylor_green"`: U and p/rho0 of sph.initial.taylor_green (the function the SPH run
starts from) at the cell centres, written as nonuniform internal fields.

Extraction (read back through validation.openfoam.extract.read_fields):
- cavity: u on the vertical centre line and v on the horizontal one, linear between the two cell columns
  (rows) either side of L/2, with the walls' values at the ends; metrics as the SPH side's
  (validation.metrics.cavity_metrics against Ghia et al. 1982) at the last time, and their RMS at each
  write time in series.csv.
- Couette: u(y) of the middle cell column at each write time against the series (validation.analytic).
- Taylor-Green: at every write time, t = 0 included, the vortex's amplitude (the projection of U on the mode,
  cell volumes the weights: validation.metrics.taylor_green_amplitude), the largest cell speed and the kinetic
  energy rho0 sum |U|^2/2 V (2D: per unit depth, J/m), each one's exact decay beside it; their log-linear decay
  rates against 2 nu k^2 (validation.metrics.taylor_green_metrics), as the SPH analysis (validation/cases.py).
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from .case import FACE_VERTS, PATCH_NAMES, CaseError, _write_dict, _write_field, p_solver
from .grid import AXES, build_grid

KINDS = ("cavity", "couette", "taylor_green")
GENERATOR_VERSION = 2  # bump when the generated icoFoam case changes (part of the cache key); 2: GAMG in the cavity
# p solved by GAMG in the cavity, PCG/DIC in the others, as measured (same tolerances, whole runs one after the other):
# cavity_2d at 50 / 100 cells 16.4 -> 11.9 s / 129 -> 58 s, its metrics the same to 1e-8 relative; Couette at 20
# +35 %, Taylor-Green at 25 +40 % (at 100 -17 %) with GAMG
GAMG_KINDS = ("cavity",)
COURANT = 0.5
STEPS_PER_OUTPUT = 100


def icofoam_kind(scene):
    """'cavity' | 'couette' | 'taylor_green' from the scene name, else None (not an icoFoam case)."""
    return next((k for k in KINDS if scene.name.startswith(k)), None)


def key_options(scene):
    """The icoFoam part of a run's cache key (validation.openfoam.api.cache_key's options): the solver, this
    generator's version and, for the vortex, the scene's [initial] (not in FOAM_SCENE_KEYS: the wall-driven
    cases do not read it, so their keys stay as they were)."""
    opts = {"solver": "icoFoam", "icofoam_generator": GENERATOR_VERSION}
    if icofoam_kind(scene) == "taylor_green":
        opts["initial"] = scene["initial"]
    return opts


def _taylor_green_speed(scene):
    """|U| of the scene's Taylor-Green field; CaseError for what the doubly periodic recipe cannot hold."""
    from sph.initial import wavenumber

    geo, ini = scene["geometry"], scene["initial"]
    if ini["field"] != "taylor_green" or ini["file"]:
        raise CaseError(f"initial.field is {ini['field']!r}: the Taylor-Green recipe starts from \"taylor_green\"")
    if not all(geo["periodic"][: scene.dim]):
        raise CaseError("geometry.periodic must be true on every axis: the Taylor-Green recipe is a periodic box")
    if any(any(b.get("velocity", [])) for b in geo["fluid"]):
        raise CaseError("geometry.fluid velocity: the Taylor-Green recipe has no block velocities")
    k = wavenumber(scene)
    for ax in range(2):
        n = k * (geo["domain_max"][ax] - geo["domain_min"][ax]) / (2 * math.pi)
        if abs(n - round(n)) > 1e-9 or round(n) < 1:
            raise CaseError(f"initial.wavenumber: k = {k:g} 1/m is not periodic over the domain along {AXES[ax]}")
    if ini["U"] == 0.0:
        raise CaseError("initial.U = 0: no vortex to decay")
    return abs(float(ini["U"]))


def plan_icofoam(scene, resolution):
    """Grid, patches (face -> role, velocity), nu, timing of the icoFoam case; nothing on the disk."""
    kind = icofoam_kind(scene)
    if kind is None:
        raise CaseError(f"no icoFoam recipe for case {scene.name!r} (expected {' or '.join(k + '*' for k in KINDS)})")
    dim, geo = scene.dim, scene["geometry"]
    if any(v != "none" for v in (scene["physics"]["gravity"], scene["physics"]["body_force"])):
        raise CaseError("the icoFoam recipes are for wall-driven flows (no gravity, no body force)")
    dx = scene["case"]["length_scale"] / float(resolution)
    grid = build_grid(geo["domain_min"], geo["domain_max"], dx, dim)
    faces = {}
    for ax in range(dim):
        for side in "-+":
            face = AXES[ax] + side
            if geo["periodic"][ax]:
                faces[face] = ("cyclic", None)
            elif face in geo["walls"]:
                v = geo["wall_velocity"].get(face)
                moving = v is not None and any(v)
                faces[face] = ("moving" if moving else "wall", v)
            else:
                raise CaseError(f"face {face!r} is open: the icoFoam recipes are for closed domains")
    if kind == "taylor_green":
        vmax = _taylor_green_speed(scene)
    else:
        vmax = max([math.sqrt(sum(x * x for x in v)) for r, v in faces.values() if r == "moving"] or [0.0])
        if vmax == 0.0:
            raise CaseError("no moving wall: nothing drives the flow")
    interval = scene["output"]["interval"] or scene["numerics"]["t_end"] / 50
    h = float(grid.cell_sizes()[:dim].min())
    dt = min(COURANT * h / vmax, interval / STEPS_PER_OUTPUT)
    dt = interval / math.ceil(interval / dt - 1e-9)  # a whole number of steps per output
    return {"kind": kind, "dim": dim, "grid": grid, "faces": faces, "nu": scene["fluid"]["nu"],
            "t_end": scene["numerics"]["t_end"], "interval": interval, "dt": dt, "v_max": vmax,
            "slip": scene["physics"]["wall_slip"] == "free_slip", "L": scene["case"]["length_scale"],
            "rho0": scene["fluid"]["rho0"]}


def _initial_fields(scene, plan):
    """(U (n, 3), p/rho0 (n,)) at the cell centres: uniform zero, or the Taylor-Green field of sph.initial."""
    if plan["kind"] != "taylor_green":
        return [0.0, 0.0, 0.0], 0.0
    from sph.initial import taylor_green

    dim, c = plan["dim"], plan["grid"].cell_centres()
    vel, p = taylor_green(scene, np.ascontiguousarray(c[:, :dim].T))
    U = np.zeros((c.shape[0], 3))
    U[:, :dim] = vel.T
    return U, p / plan["rho0"]


def _u_bc(role, v, plan):
    if role == "cyclic":
        return {"type": "cyclic"}
    if role == "moving":
        return {"type": "fixedValue", "value": [float(x) for x in list(v) + [0.0] * (3 - len(v))]}
    return {"type": "slip" if plan["slip"] else "noSlip"}


def write_icofoam_case(scene, resolution, case_dir):
    """Write the icoFoam case under `case_dir`; returns the plan (plan_icofoam)."""
    from foamlib import DimensionSet, Dimensioned

    case_dir = Path(case_dir)
    plan = plan_icofoam(scene, resolution)
    grid, dim = plan["grid"], plan["dim"]
    lo, hi = grid.lo, grid.hi
    verts = [[lo[0], lo[1], lo[2]], [hi[0], lo[1], lo[2]], [hi[0], hi[1], lo[2]], [lo[0], hi[1], lo[2]],
             [lo[0], lo[1], hi[2]], [hi[0], lo[1], hi[2]], [hi[0], hi[1], hi[2]], [lo[0], hi[1], hi[2]]]
    boundary, u_bc, p_bc = [], {}, {}
    for face, (role, v) in plan["faces"].items():
        name = PATCH_NAMES[face]
        d = {"type": "cyclic" if role == "cyclic" else "wall", "faces": [FACE_VERTS[face]]}
        if role == "cyclic":
            d["neighbourPatch"] = PATCH_NAMES[face[0] + ("+" if face[1] == "-" else "-")]
        boundary += [name, d]
        u_bc[name] = _u_bc(role, v, plan)
        p_bc[name] = {"type": "cyclic"} if role == "cyclic" else {"type": "zeroGradient"}
    if dim == 2:
        boundary += ["frontAndBack", {"type": "empty", "faces": [FACE_VERTS["z-"], FACE_VERTS["z+"]]}]
        u_bc["frontAndBack"] = p_bc["frontAndBack"] = {"type": "empty"}
    _write_dict(case_dir / "system" / "blockMeshDict", {
        "convertToMeters": 1, "vertices": verts,
        "blocks": ["hex", list(range(8)), list(grid.shape), "simpleGrading", [1, 1, 1]],
        "edges": [], "boundary": boundary, "mergePatchPairs": [],
    })
    _write_dict(case_dir / "system" / "controlDict", {
        "application": "icoFoam", "startFrom": "startTime", "startTime": 0, "stopAt": "endTime",
        "endTime": plan["t_end"], "deltaT": plan["dt"], "writeControl": "runTime",
        "writeInterval": plan["interval"], "purgeWrite": 0, "writeFormat": "binary", "writePrecision": 10,
        "writeCompression": False, "timeFormat": "general", "timePrecision": 10, "runTimeModifiable": False,
    })
    _write_dict(case_dir / "system" / "fvSchemes", {
        "ddtSchemes": {"default": "Euler"},
        "gradSchemes": {"default": ("Gauss", "linear"), "grad(p)": ("Gauss", "linear")},
        "divSchemes": {"default": "none", "div(phi,U)": ("Gauss", "linear")},
        "laplacianSchemes": {"default": ("Gauss", "linear", "orthogonal")},
        "interpolationSchemes": {"default": "linear"},
        "snGradSchemes": {"default": "orthogonal"},
    })
    p_sol = p_solver(plan["kind"] in GAMG_KINDS)
    _write_dict(case_dir / "system" / "fvSolution", {
        "solvers": {
            "p": {**p_sol, "tolerance": 1e-8, "relTol": 0.05},
            "pFinal": {**p_sol, "tolerance": 1e-8, "relTol": 0},
            "U": {"solver": "smoothSolver", "smoother": "symGaussSeidel", "tolerance": 1e-9, "relTol": 0},
        },
        "PISO": {"nCorrectors": 2, "nNonOrthogonalCorrectors": 0, "pRefCell": 0, "pRefValue": 0.0},
    })
    _write_dict(case_dir / "constant" / "transportProperties", {
        "nu": Dimensioned(plan["nu"], DimensionSet(length=2, time=-1), "nu")})
    U0, p0 = _initial_fields(scene, plan)
    _write_field(case_dir / "0" / "U", DimensionSet(length=1, time=-1), U0, u_bc)
    _write_field(case_dir / "0" / "p", DimensionSet(length=2, time=-2), p0, p_bc)
    (case_dir / "case.foam").touch()
    return plan


# ------------------------------------------------------------------------------------------ extraction
def _centre_lines(U, grid, v_lid):
    """((s, u/U) at x = mid, (s, v/U) at y = mid), s over the side, walls' values at the ends."""
    x, y = grid.centres_1d(0), grid.centres_1d(1)
    (x0, x1), (y0, y1) = (grid.lines[0][0], grid.lines[0][-1]), (grid.lines[1][0], grid.lines[1][-1])
    ux = U[:, :, 0, 0].T  # (ny, nx)
    vy = U[:, :, 0, 1]    # (nx, ny)
    mx, my = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
    u_mid = np.array([np.interp(mx, x, row) for row in ux])
    v_mid = np.array([np.interp(my, y, col) for col in vy])
    su = np.concatenate([[0.0], (y - y0) / (y1 - y0), [1.0]])
    sv = np.concatenate([[0.0], (x - x0) / (x1 - x0), [1.0]])
    return (su, np.concatenate([[0.0], u_mid / v_lid, [1.0]])), (sv, np.concatenate([[0.0], v_mid / v_lid, [0.0]]))


def cavity_results(case_dir, plan, re):
    """(profiles at the last time, series of the RMS per write time, metrics) of a cavity run."""
    from ..metrics import cavity_metrics
    from ..references import ghia_centrelines
    from .extract import read_fields

    grid, (gu, gv) = plan["grid"], ghia_centrelines(re)
    rows, lines = [], None
    for t, f in read_fields(case_dir, ["U"], grid):
        if t == 0.0:
            continue
        U = f["U"].reshape(grid.shape + (3,), order="F")
        lines = _centre_lines(U, grid, plan["v_max"])
        m = cavity_metrics(*lines, gu, gv)
        rows.append({"t": t, **{k[2:]: v for k, v in m.items()}})
    if lines is None:
        raise RuntimeError("icoFoam wrote no time after 0")
    (su, u), (sv, v) = lines
    prof = pd.concat([pd.DataFrame({"line": "u_x0.5", "s": su, "value": u}),
                      pd.DataFrame({"line": "v_y0.5", "s": sv, "value": v})], ignore_index=True)
    series = pd.DataFrame(rows)
    return prof, series, cavity_metrics(*lines, gu, gv)


def couette_results(case_dir, plan, u0):
    """(profiles (t, y, u, u_ref) of the middle cell column at each write time, metrics) of a Couette run."""
    from ..analytic import couette_u
    from ..metrics import couette_metrics
    from .extract import read_fields

    grid = plan["grid"]
    i = grid.shape[0] // 2
    y = grid.centres_1d(1) - grid.lines[1][0]
    frames = []
    for t, f in read_fields(case_dir, ["U"], grid):
        if t == 0.0:
            continue
        u = f["U"][:, 0].reshape(grid.shape, order="F")[i, :, 0]
        frames.append(pd.DataFrame({"t": t, "y": y, "u": u, "u_ref": couette_u(y, t, u0, plan["nu"], plan["L"])}))
    prof = pd.concat(frames, ignore_index=True)
    return prof, couette_metrics(prof, u0, L=plan["L"])


def taylor_green_results(case_dir, plan, k):
    """(series (t, amplitude, umax, ekin and their exact decay), metrics) of a Taylor-Green run, t = 0 included."""
    from ..metrics import taylor_green_amplitude, taylor_green_metrics, with_taylor_green_reference
    from .extract import read_fields

    grid, dim = plan["grid"], plan["dim"]
    c = grid.cell_centres() - np.array(grid.lo)
    vol = grid.cell_volumes()
    if dim == 2:
        vol = vol / (grid.lines[2][-1] - grid.lines[2][0])  # per unit depth, as the SPH side's masses
    rows = []
    for t, f in read_fields(case_dir, ["U"], grid):
        U = f["U"]
        v2 = (U[:, :dim] ** 2).sum(axis=1)
        rows.append({"t": t, "ekin": float(0.5 * plan["rho0"] * (vol * v2).sum()), "umax": float(np.sqrt(v2.max())),
                     "amplitude": taylor_green_amplitude(c[:, 0], c[:, 1], U[:, 0], U[:, 1], vol, k)})
    if len(rows) < 3:
        raise RuntimeError(f"icoFoam wrote {len(rows)} times: too few for a decay rate")
    series = with_taylor_green_reference(pd.DataFrame(rows), plan["nu"], k)
    return series, taylor_green_metrics(series, plan["nu"], k)
