"""Write an interFoam case (native 0/constant/system layout, through foamlib) from a scene.

Nothing here is hand-written per case: the mesh, patches, phases, body forces, time control and the
initial alpha.water all come from the scene (`sph.scene.Scene`) and the resolution (cells per
case.length_scale). Case recipes, picked by the scene's `[validation] analysis` (`case_kind`; a scene without
one by its name's prefix):

- dam break (analyses "dam_break" and "impact"; `dam_break*`): water column(s) from the scene's boxes in the
  tank domain_min..domain_max; the scene's walls are `wall` patches, every other face is the open
  `atmosphere` (inletOutlet / totalPressure, as in the interFoam damBreak tutorial). Air above.
- droplet ("droplet"; `droplet*`): the scene's ellipse in air, no gravity. With `symmetric=True` and a single
  ellipse at the domain centre only the quarter (2D) / octant (3D) x, y[, z] >= centre is meshed, the
  cut planes being `symmetryPlane`. Outer faces are `atmosphere` (the scene has no walls).
- Poiseuille ("poiseuille"; `poiseuille*`): alpha = 1 everywhere (one phase), cyclic patches on periodic axes,
  walls as in the scene, driven by a constant explicit momentum source rho*F (fvOptions
  `vectorSemiImplicitSource`, volumeMode specific, Sp = 0). Gravity cannot drive it: with a uniform
  density interFoam absorbs rho*g into p_rgh.

Pressure probes (any recipe): the scene's [[output.probes]] of kind "pressure" become a `probes` function
object sampling p every time step (validation/openfoam/probes.py: p, not p_rgh; a point on a wall face
moved just inside its cell), and the step is capped at output.probe_interval.

Phases: water = the scene's fluid (rho0, nu); air = rho 1 kg/m^3, nu 1.48e-5 m^2/s; sigma = the scene's
fluid.sigma, or 0.07 N/m (water-air) when the scene has none.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .grid import AXES, alpha_field, box_breakpoints, build_grid
from .probes import function_object, pressure_probes, probe_locations

AIR_RHO = 1.0
AIR_NU = 1.48e-5
SIGMA_WATER_AIR = 0.07
FACE_VERTS = {"x-": [0, 4, 7, 3], "x+": [2, 6, 5, 1], "y-": [1, 5, 4, 0],
              "y+": [3, 7, 6, 2], "z-": [0, 3, 2, 1], "z+": [4, 5, 6, 7]}
PATCH_NAMES = {"x-": "xMin", "x+": "xMax", "y-": "yMin", "y+": "yMax", "z-": "zMin", "z+": "zMax"}
GENERATOR_VERSION = 2     # bump when the generated case changes, so cached results are not reused
# (2: alpha's maxIter, GAMG for the dam breaks' p_rgh)
# The alpha predictor's linear solve (MULESCorr) takes 1-3 sweeps in the two-phase cases (on average 3.2 in
# dam_break_2d, 1.0 in droplet_2d); in a channel full of water alpha is uniform, its normalised residual is
# round-off (~2e-4) that never reaches the tolerance, and OpenFOAM's default cap of 1000 sweeps was spent at
# every step: poiseuille_2d at 20 / 40 cells 12.9 -> 4.3 s / 46.8 -> 10.3 s with this cap, every metric the
# same to the last digit
ALPHA_MAX_ITER = 20
# p_rgh solved by GAMG in the dam breaks, PCG/DIC in the other recipes, as measured (same tolerances, whole runs
# one after the other): dam_break_2d at 20 / 40 cells per a 7.9 -> 6.2 s / 95 -> 51 s (its metrics move by
# 0.1-0.5 %: the correctors before the last stop at relTol 0.05, wherever each solver's iterations land; the
# impact case's at 20 by 2e-6); droplet_2d at 10 / 20 +8 / +17 % and Poiseuille the same with GAMG
GAMG_KINDS = ("dam_break",)


def p_solver(gamg):
    """The pressure solver entry of fvSolution (tolerances added by the recipe): GAMG with a Gauss-Seidel
    smoother, else PCG with the DIC preconditioner."""
    return {"solver": "GAMG", "smoother": "GaussSeidel"} if gamg else {"solver": "PCG", "preconditioner": "DIC"}


class CaseError(ValueError):
    """A scene that the interFoam recipes cannot represent."""


# The interFoam recipe of each analysis it measures (validation/cases.py); "impact" is the dam break's recipe with
# the scene's pressure probes. Another analysis has no recipe here (couette, cavity, taylor_green: icoFoam,
# validation/openfoam/icofoam.py, through `sph validate`).
RECIPES = {"dam_break": "dam_break", "impact": "dam_break", "droplet": "droplet", "poiseuille": "poiseuille"}
NAME_KINDS = ("dam_break", "droplet", "poiseuille")  # the recipes a scene without an analysis picks by its name


def case_kind(scene):
    """'dam_break' | 'droplet' | 'poiseuille': the recipe of the scene's [validation] analysis (RECIPES), once that
    analysis accepts the scene (validation.cases.analysis_for: its SceneError otherwise); for analysis "none" the
    case name's prefix (dam_break*, droplet*, poiseuille*), run without metrics. CaseError for an analysis no
    recipe measures, and for a scene with obstacles (the recipes mesh the domain's box only: an obstacle would be
    left out without a word)."""
    analysis = scene["validation"]["analysis"]
    where = f'{scene.path}: [validation] analysis = "{analysis}"'
    if analysis == "none":
        kind = next((k for k in NAME_KINDS if scene.name.startswith(k)), None)
        if kind is None:
            raise CaseError(f"{where}: no interFoam recipe for case {scene.name!r} (without an analysis the name "
                            "picks one: dam_break*, droplet* or poiseuille*)")
    elif analysis in RECIPES:
        kind = RECIPES[analysis]
    else:
        raise CaseError(f"{where}: no interFoam recipe measures it (sph foam runs the analyses "
                        f"{', '.join(RECIPES)}; couette, cavity and taylor_green run in icoFoam through sph validate)")
    if scene["geometry"]["obstacles"]:
        raise CaseError(f"case {scene.name!r} has geometry.obstacles, which the interFoam recipes do not "
                        "mesh (they mesh the domain's box)")
    if analysis != "none":
        from ..cases import analysis_for

        analysis_for(scene)  # the analysis's own refusal (an a x 2a column for dam_break, ...): its metrics follow
    return kind


def _vec3(v):
    return [float(x) for x in list(v) + [0.0] * (3 - len(v))]


def plan_case(scene, resolution, symmetric=True):
    """Everything about the case that does not touch the disk: grid, patch roles, physics, timing."""
    kind = case_kind(scene)
    dim = scene.dim
    geo, fl = scene["geometry"], scene["fluid"]
    dx = scene["case"]["length_scale"] / float(resolution)
    lo, hi = list(geo["domain_min"]), list(geo["domain_max"])
    blocks = geo["fluid"]
    roles = {}
    for ax in range(dim):
        for side in "-+":
            face = AXES[ax] + side
            if geo["periodic"][ax]:
                roles[face] = "cyclic"
            elif face in geo["walls"]:
                roles[face] = "wall"
            else:
                roles[face] = "atmosphere"
    sym_axes = []
    if kind == "droplet" and symmetric and len(blocks) == 1 and blocks[0]["kind"] == "ellipse":
        c = blocks[0]["center"]
        for ax in range(dim):
            mid = 0.5 * (lo[ax] + hi[ax])
            if abs(c[ax] - mid) <= 1e-9 * (hi[ax] - lo[ax]) and not geo["periodic"][ax]:
                lo[ax] = c[ax]
                roles[AXES[ax] + "-"] = "symmetry"
                sym_axes.append(ax)
    grid = build_grid(lo, hi, dx, dim, box_breakpoints(blocks, dim))
    alpha = np.ones(grid.n_cells) if kind == "poiseuille" else alpha_field(grid, blocks)
    gravity = _vec3(scene.vector("physics", "gravity"))
    body = _vec3(scene.vector("physics", "body_force"))
    if kind == "poiseuille" and not any(body):
        raise CaseError("poiseuille case needs physics.body_force")
    if kind != "poiseuille" and any(body):
        raise CaseError("physics.body_force is only supported for the one-phase Poiseuille recipe")
    sigma = fl["sigma"] if fl["sigma"] > 0 else SIGMA_WATER_AIR
    interval = scene["output"]["interval"] or scene["numerics"]["t_end"] / 50
    h = float(grid.cell_sizes()[:dim].min())
    max_dt = interval
    if kind == "droplet":
        # capillary time-step limit (Brackbill et al. 1992): dt < sqrt(rho_avg dx^3 / (2 pi sigma))
        rho_avg = 0.5 * (fl["rho0"] + AIR_RHO)
        max_dt = min(max_dt, 0.5 * math.sqrt(rho_avg * h ** 3 / (2 * math.pi * sigma)))
    elif kind == "poiseuille":
        max_dt = min(max_dt, interval / 20)
    probes = pressure_probes(scene)
    if probes:
        o = scene["output"]
        max_dt = min(max_dt, o["probe_interval"] or interval)
    return {
        "kind": kind, "dim": dim, "grid": grid, "roles": roles, "alpha": alpha, "dx": dx,
        "symmetry_axes": sym_axes, "gravity": gravity, "body_force": body,
        "rho_water": fl["rho0"], "nu_water": fl["nu"], "sigma": sigma,
        "t_end": scene["numerics"]["t_end"], "interval": interval, "max_dt": max_dt,
        "closed": "atmosphere" not in roles.values(),
        "wall_u": "slip" if scene["physics"]["wall_slip"] == "free_slip" else "noSlip",
        "probes": probes, "probe_locations": probe_locations(probes, grid, roles, dim),
    }


def _patches(plan):
    """{patch name: {"type", "faces", "role", "neighbour"?}} in blockMesh terms."""
    roles, dim = plan["roles"], plan["dim"]
    out = {}
    for face, role in roles.items():
        if role == "atmosphere":
            p = out.setdefault("atmosphere", {"type": "patch", "faces": [], "role": role})
            p["faces"].append(face)
            continue
        name = PATCH_NAMES[face]
        p = {"type": {"wall": "wall", "symmetry": "symmetryPlane", "cyclic": "cyclic"}[role],
             "faces": [face], "role": role}
        if role == "cyclic":
            p["neighbourPatch"] = PATCH_NAMES[face[0] + ("+" if face[1] == "-" else "-")]
        out[name] = p
    if dim == 2:
        out["frontAndBack"] = {"type": "empty", "faces": ["z-", "z+"], "role": "empty"}
    return out


def _bc(role, field, plan):
    if role == "empty":
        return {"type": "empty"}
    if role == "symmetry":
        return {"type": "symmetryPlane"}
    if role == "cyclic":
        return {"type": "cyclic"}
    if role == "wall":
        return {"U": {"type": plan["wall_u"]},
                "p_rgh": {"type": "fixedFluxPressure", "value": 0.0},
                "alpha.water": {"type": "zeroGradient"}}[field]
    return {"U": {"type": "pressureInletOutletVelocity", "value": [0.0, 0.0, 0.0]},
            "p_rgh": {"type": "totalPressure", "p0": 0.0, "value": 0.0},
            "alpha.water": {"type": "inletOutlet", "inletValue": 0.0, "value": 0.0}}[field]


def _write_dict(path, entries):
    from foamlib import FoamFile

    path.parent.mkdir(parents=True, exist_ok=True)
    f = FoamFile(path)
    with f:
        for k, v in entries.items():
            f[k] = v


def _write_field(path, dims, internal, boundary):
    from foamlib import FoamFieldFile

    path.parent.mkdir(parents=True, exist_ok=True)
    f = FoamFieldFile(path)
    with f:
        f.dimensions = dims
        f.internal_field = internal
        f.boundary_field = boundary


def _grading(sections):
    if len(sections) == 1:
        return 1
    return [[lf, cf, 1] for lf, cf, _ in sections]


def _decomposition(n, shape, dim):
    """Split n subdomains over the longest axes (n = product of the returned counts)."""
    counts = [1, 1, 1]
    rest = n
    p = 2
    factors = []
    while rest > 1:
        while rest % p == 0:
            factors.append(p)
            rest //= p
        p += 1
    for f in sorted(factors, reverse=True):
        ax = max(range(dim), key=lambda a: shape[a] / counts[a])
        counts[ax] *= f
    return counts


def write_case(scene, resolution, case_dir, np_procs=1, symmetric=True):
    """Write the whole case under `case_dir`; returns the plan (see `plan_case`) plus "patches"."""
    from foamlib import DimensionSet

    case_dir = Path(case_dir)
    plan = plan_case(scene, resolution, symmetric)
    grid, dim = plan["grid"], plan["dim"]
    patches = _patches(plan)
    plan["patches"] = patches
    lo, hi = grid.lo, grid.hi
    verts = [[lo[0], lo[1], lo[2]], [hi[0], lo[1], lo[2]], [hi[0], hi[1], lo[2]], [lo[0], hi[1], lo[2]],
             [lo[0], lo[1], hi[2]], [hi[0], lo[1], hi[2]], [hi[0], hi[1], hi[2]], [lo[0], hi[1], hi[2]]]
    boundary = []
    for name, p in patches.items():
        d = {"type": p["type"], "faces": [FACE_VERTS[f] for f in p["faces"]]}
        if "neighbourPatch" in p:
            d["neighbourPatch"] = p["neighbourPatch"]
        boundary += [name, d]
    _write_dict(case_dir / "system" / "blockMeshDict", {
        "convertToMeters": 1,
        "vertices": verts,
        "blocks": ["hex", list(range(8)), list(grid.shape), "simpleGrading",
                   [_grading(grid.sections[a]) for a in range(3)]],
        "edges": [],
        "boundary": boundary,
        "mergePatchPairs": [],
    })
    write_interval = plan["interval"]
    _write_dict(case_dir / "system" / "controlDict", {
        "application": "interFoam",
        "startFrom": "startTime", "startTime": 0, "stopAt": "endTime", "endTime": plan["t_end"],
        "deltaT": plan["max_dt"] / 10,
        "writeControl": "adjustableRunTime", "writeInterval": write_interval,
        # every write time is read back for the time series; run.py prunes them after extraction
        "purgeWrite": 0,
        "writeFormat": "binary", "writePrecision": 10, "writeCompression": False,
        "timeFormat": "general", "timePrecision": 10,
        "runTimeModifiable": False,
        "adjustTimeStep": True, "maxCo": 0.5, "maxAlphaCo": 0.5, "maxDeltaT": plan["max_dt"],
        **({"functions": function_object(plan["probe_locations"])} if plan["probes"] else {}),
    })
    div = {"div(rhoPhi,U)": ["Gauss", "linearUpwind", "grad(U)"],
           "div(phi,alpha)": ["Gauss", "vanLeer"],
           "div(phirb,alpha)": ["Gauss", "linear"],
           "div(((rho*nuEff)*dev2(T(grad(U)))))": ["Gauss", "linear"]}
    _write_dict(case_dir / "system" / "fvSchemes", {
        "ddtSchemes": {"default": "Euler"},
        "gradSchemes": {"default": ("Gauss", "linear")},
        "divSchemes": {k: tuple(v) for k, v in div.items()},
        "laplacianSchemes": {"default": ("Gauss", "linear", "corrected")},
        "interpolationSchemes": {"default": "linear"},
        "snGradSchemes": {"default": "corrected"},
    })
    tight = plan["kind"] == "poiseuille"
    p_sol = p_solver(plan["kind"] in GAMG_KINDS)
    p_tol = 1e-10 if tight else 1e-8
    pimple = {"momentumPredictor": tight, "nOuterCorrectors": 1, "nCorrectors": 3,
              "nNonOrthogonalCorrectors": 0}
    if plan["closed"]:
        pimple.update({"pRefCell": 0, "pRefValue": 0.0})
    _write_dict(case_dir / "system" / "fvSolution", {
        "solvers": {
            '"alpha.water.*"': {"nAlphaCorr": 2, "nAlphaSubCycles": 1, "cAlpha": 1, "MULESCorr": True,
                                "nLimiterIter": 3, "solver": "smoothSolver", "smoother": "symGaussSeidel",
                                "tolerance": 1e-8, "relTol": 0, "maxIter": ALPHA_MAX_ITER},
            '"pcorr.*"': {"solver": "PCG", "preconditioner": "DIC", "tolerance": 1e-5, "relTol": 0},
            "p_rgh": {**p_sol, "tolerance": p_tol, "relTol": 0.05},
            "p_rghFinal": {**p_sol, "tolerance": p_tol, "relTol": 0},
            '"U.*"': {"solver": "smoothSolver", "smoother": "symGaussSeidel",
                      "tolerance": 1e-10 if tight else 1e-6, "relTol": 0},
        },
        "PIMPLE": pimple,
        "relaxationFactors": {"equations": {'".*"': 1}},
    })
    if np_procs > 1:
        n = _decomposition(np_procs, grid.shape, dim)
        _write_dict(case_dir / "system" / "decomposeParDict", {
            "numberOfSubdomains": np_procs, "method": "simple",
            "coeffs": {"n": n, "delta": 0.001}, "simpleCoeffs": {"n": n, "delta": 0.001},
        })
        plan["decomposition"] = n
    _write_dict(case_dir / "constant" / "transportProperties", {
        "phases": ["water", "air"],
        "water": {"transportModel": "Newtonian", "nu": plan["nu_water"], "rho": plan["rho_water"]},
        "air": {"transportModel": "Newtonian", "nu": AIR_NU, "rho": AIR_RHO},
        "sigma": plan["sigma"],
    })
    _write_dict(case_dir / "constant" / "turbulenceProperties", {"simulationType": "laminar"})
    _write_dict(case_dir / "constant" / "g", {"dimensions": DimensionSet(length=1, time=-2),
                                              "value": plan["gravity"]})
    if any(plan["body_force"]):
        su = [plan["rho_water"] * f for f in plan["body_force"]]     # N/m^3 = rho F, per unit volume
        _write_dict(case_dir / "constant" / "fvOptions", {
            "bodyForce": {"type": "vectorSemiImplicitSource", "active": True, "selectionMode": "all",
                          "volumeMode": "specific", "timeStart": 0.0, "duration": 1e30,
                          "injectionRateSuSp": {"U": [su, 0.0]}},
        })
    fields = {
        "alpha.water": (DimensionSet(), plan["alpha"]),
        "U": (DimensionSet(length=1, time=-1), [0.0, 0.0, 0.0]),
        "p_rgh": (DimensionSet(mass=1, length=-1, time=-2), 0.0),
    }
    for name, (dims, internal) in fields.items():
        bcs = {pn: _bc(p["role"], name, plan) for pn, p in patches.items()}
        _write_field(case_dir / "0" / name, dims, internal, bcs)
    (case_dir / "case.foam").touch()
    return plan
