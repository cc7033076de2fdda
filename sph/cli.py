"""The `sph` command: run, surface, bench (the solver) and foam, validate, report (the suite).

Bad input (a scene with a wrong key, an impossible value, particles outside the domain, a missing
file) prints one line naming what is wrong and exits with code 2, before anything is written.
"""
import argparse
import json
import sys
from pathlib import Path


def _run(argv):
    from .device import new_simulation
    from .scene import SceneError, load_scene, parse_override

    ap = argparse.ArgumentParser(prog="sph run", description="Run one scene file (or resume a run).")
    ap.add_argument("scene", nargs="?", help="scene file (.toml); not with --resume")
    ap.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                    help="override any scene key (checked like the file); with --resume only numerics.t_end and "
                         "numerics.max_steps")
    ap.add_argument("--out", default=None, help="output folder (default out/<case>)")
    ap.add_argument("--resume", default=None, metavar="DIR",
                    help="continue the run in DIR from DIR/checkpoint.npz, with the scene stored there; "
                         "--set numerics.t_end=T runs it on to a later end time, --set numerics.max_steps=N past "
                         "its step limit, as an uninterrupted run with them would go (no other key)")
    ap.add_argument("--quiet", action="store_true", help="no progress line")
    args = ap.parse_args(argv)

    def fail(msg):
        print(f"sph run: error: {msg}", file=sys.stderr)
        return 2

    from .scheme import cache_dir
    from .threads import parallel_min_particles

    try:  # a bad $SPH_PARALLEL_MIN_PARTICLES or $SPH_CACHE_DIR: exit 2 before anything is written
        parallel_min_particles()
        cache_dir()
    except ValueError as e:
        return fail(e)
    try:  # the case's analysis, when the suite is installed beside the solver
        from validation.analysis import run_analysed
        from validation.cases import analysis_for
    except ImportError:
        run_analysed = analysis_for = None
    resume = None
    if args.resume is not None:
        from .checkpoint import CheckpointError, load

        if args.scene is not None:
            return fail("--resume continues the scene stored in the checkpoint: give no scene file (--set only "
                        "numerics.t_end or numerics.max_steps, to run it further)")
        if args.out is not None and Path(args.out).resolve() != Path(args.resume).resolve():
            return fail("--resume writes into its own folder; --out must be omitted or the same folder")
        try:
            further = {f"{s}.{k}": v for s, k, v in (parse_override(o) for o in args.set)}  # checkpoint.CONTINUE_KEYS
            scene, sim, outputs, last_good = load(args.resume, further)
            analysis = analysis_for(scene) if analysis_for else None
        except (CheckpointError, SceneError, ValueError) as e:
            return fail(e)
        resume = (outputs, last_good)
        out = Path(args.resume)
        other = _folder_case(out)
        if other is not None and other != scene.name:  # a checkpoint copied in beside another scene's run
            return fail(f"--resume {out}: the folder holds a run of case {other!r} (its summary.json), the checkpoint "
                        f"one of {scene.name!r}: resuming would mix the two runs' files; resume in the checkpoint's "
                        "own folder")
    else:
        if args.scene is None:
            return fail("a scene file is required (sph run SCENE.toml [--set section.key=value] [--out DIR])")
        try:
            scene = load_scene(args.scene, args.set)
            sim = new_simulation(scene)
            # an analysis that does not fit the scene (validation.analysis names its needs): before the folder
            analysis = analysis_for(scene) if analysis_for else None
        except (SceneError, ValueError) as e:
            return fail(e)
        out = Path(args.out or Path("out") / scene.name)
        if out.exists() and not out.is_dir():
            return fail(f"--out {out} exists and is not a folder")
        if not out.exists() and out.parent.exists() and not out.parent.is_dir():
            return fail(f"--out {out}: {out.parent} is not a folder")
        problem = _make_folder(out)
        if problem:
            return fail(f"--out {out}: cannot create the folder ({problem})")
    kw = dict(progress=not args.quiet, sim=sim, resume=resume)
    from .run import run_scene, sigterm_as_ctrl_c

    with sigterm_as_ctrl_c() as term:  # a batch system's stop (timeout, scancel): as Ctrl-C
        try:
            if run_analysed is not None:
                summary, sim = run_analysed(scene, out, analysis, **kw)
            else:
                summary, sim = run_scene(scene, out, **kw)
        except KeyboardInterrupt as e:
            from .checkpoint import NAME

            again = f"; sph run --resume {out} continues from its last checkpoint" if (out / NAME).exists() else ""
            by = "terminated (SIGTERM): " if term else ""
            print(f"\nsph run: {by}{e or 'interrupted'}; the outputs so far are in {out}{again}", file=sys.stderr)
            return 143 if term else 130
    from .io import json_text

    print(json_text({k: summary[k] for k in ("case", "status", "steps", "wall_time_s", "metrics")}, indent=1))
    return 0 if summary["status"] == "ok" else 3


def _folder_case(out):
    """The case of the run whose summary.json is in `out`, or None (none there, or unreadable)."""
    try:
        return json.loads((Path(out) / "summary.json").read_text()).get("case")
    except (OSError, ValueError, AttributeError):
        return None


def _make_folder(out):
    """Create `out` (and missing parents) before the run; on failure remove what was made and return why."""
    made = [p for p in [out, *out.parents] if not p.exists()][::-1]
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        for p in reversed(made):
            try:
                p.rmdir()
            except OSError:
                pass
        return e.strerror or str(e)
    return ""


def _bench(argv):
    from .bench import main as bench_main

    return bench_main(argv)


def _surface(argv):
    from .surface.cli import main_surface

    return main_surface(argv)


def _foam(argv):
    from validation.openfoam import main_foam

    return main_foam(argv)


def _validate(argv):
    from validation.sweep import main_validate

    return main_validate(argv)


def _report(argv):
    from reports.build import main_report

    return main_report(argv)


COMMANDS = {"run": _run, "surface": _surface, "bench": _bench, "foam": _foam, "validate": _validate,
            "report": _report}


def main(argv=None):
    argv = sys.argv[1:] if argv is None else list(argv)
    if not argv or argv[0] in ("-h", "--help") or argv[0] not in COMMANDS:
        if argv and argv[0] not in ("-h", "--help"):
            print(f"sph: error: unknown command {argv[0]!r}", file=sys.stderr)
        print("usage: sph {" + ",".join(COMMANDS) + "} ...\n"
              "  run SCENE.toml [--set section.key=value ...] [--out DIR]   run one scene\n"
              "  run --resume DIR [--set numerics.t_end=T]                  continue a run from DIR/checkpoint.npz\n"
              "  surface PARTICLES.vtp --out SURFACE.vtp [...]             free-surface mesh (histopyramid MC)\n"
              "  bench [--json FILE] [--device cuda]                        solver benchmarks (cuda: sph/cuda/bench.py)\n"
              "  foam SCENE.toml --resolution N                             the scene in OpenFOAM interFoam\n"
              "  validate [--quick] [--cases ...] [--jobs N]                sweeps, results table, report\n"
              "  report [--table T] [--out DIR]                             rebuild the HTML report",
              file=sys.stderr if argv and argv[0] not in ("-h", "--help") else sys.stdout)
        return 0 if argv and argv[0] in ("-h", "--help") else 2
    try:
        return COMMANDS[argv[0]](argv[1:])
    except SystemExit as e:  # argparse: exit 2 on bad arguments
        return e.code if isinstance(e.code, int) else 2
    except KeyboardInterrupt:  # Ctrl-C outside a run (sph run's own says where its outputs are)
        print(f"\nsph {argv[0]}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
