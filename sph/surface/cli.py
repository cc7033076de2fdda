"""``sph surface PARTICLES --out SURFACE.vtp``: free-surface mesh of a particle file.

Reads any VTK file pyvista can read (.vtp/.vtu/.vtk, also from other SPH codes) and uses its
points as particle positions; writes a .vtp of triangles (3D) or lines (2D, constant z) made by
marching cubes/squares over HistoPyramids (Dyken et al. 2008; Lorensen & Cline 1987), hand-written
rather than VTK because the HistoPyramid is the point of the package.  Bad input prints one
message to stderr and returns 2 without writing; the output is written to a temporary file in the
target directory and moved into place with os.replace (atomic).
"""
import argparse
import os
import sys
import tempfile

import numpy as np

from ..io import UMASK, read_vtk

EXIT_BAD_INPUT = 2


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        raise _BadInput(message)


class _BadInput(Exception):
    pass


def _parser():
    p = _Parser(prog="sph surface", description="Free-surface mesh (.vtp) from a particle VTK file.")
    p.add_argument("particles", help="particle file (.vtp, .vtu, .vtk) whose points are the positions (one file of a "
                   "run's series: particles/particles_NNNN.vtp, not particles.pvd)")
    p.add_argument("--out", required=True, help="output surface file (.vtp)")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--dx", type=float, help="particle spacing (default: the run's, for a file sph run wrote: its "
                   "field data 'dx' or its run folder's summary.json; else the median nearest-neighbour distance)")
    g.add_argument("--radius", type=float, help="particle radius (dx = 2 radius)")
    p.add_argument("--spacing", type=float, help="grid spacing (default 0.5 dx colour, 2 dx count)")
    p.add_argument("--iso", type=float, help="iso level (default 0.5)")
    p.add_argument("--method", choices=("colour", "color", "count"), default="colour")
    p.add_argument("--no-weld", action="store_true", help="write a triangle soup")
    p.add_argument("--with-walls", action="store_true",
                   help="keep the points whose point data 'tag' is not 0 (this project's wall particles); by "
                        "default a file with a 'tag' array is meshed from its fluid (tag 0) alone")
    return p


def _check(a):
    if not os.path.isfile(a.particles):
        raise _BadInput("particle file not found: %s" % a.particles)
    if a.particles.lower().endswith(".pvd"):
        raise _BadInput(_series_message(a.particles))
    for name in ("dx", "radius", "spacing"):
        v = getattr(a, name)
        if v is not None and not (np.isfinite(v) and v > 0):
            raise _BadInput("--%s must be a positive number, got %r" % (name, v))
    if a.iso is not None and not (np.isfinite(a.iso) and a.iso > 0):
        raise _BadInput("--iso must be a positive number, got %r (the field is 0 away from the particles: at an "
                        "iso <= 0 every grid node is inside and there is no surface; default 0.5)" % a.iso)
    out_dir = os.path.dirname(os.path.abspath(a.out))
    if not os.path.isdir(out_dir):
        raise _BadInput("output directory does not exist: %s" % out_dir)
    if not a.out.lower().endswith(".vtp"):
        raise _BadInput("output must be a .vtp file, got %s" % a.out)


def _series_message(path):
    """Why a .pvd is refused, naming its last file: it is a time series, whose reader gave its first frame with
    the walls in and without the volumes (`sph surface out/run/particles.pvd` meshed t = 0, 273 wall particles
    with the fluid, and said nothing of either: a new user's, session 26)."""
    import pyvista as pv

    try:
        frames = pv.get_reader(path).datasets
    except Exception:  # pyvista/VTK raise many kinds
        frames = []
    last = ("; the last is %s (t = %g s)" % (os.path.join(os.path.dirname(path), frames[-1].path), frames[-1].time)
            if frames else "")
    return ("%s is a time series (ParaView .pvd, %d files): give one of its particle files%s"
            % (path, len(frames), last))


def _read_points(path, with_walls=False):
    """The points of a VTK file, as (n, 3), how many wall points (point data tag != 0, as `sph run`'s
    particle files have) were left out (none with `with_walls`), the run's dx (_run_dx) and the particles'
    volumes mass / rho when the file has both (`sph run`'s do: its own surfaces are meshed with them), else
    None (dx^d each)."""
    import pyvista as pv

    try:
        data = read_vtk(path)
    except ValueError as exc:
        raise _BadInput("cannot read particle file %s: %s" % (path, exc)) from None
    if isinstance(data, pv.MultiBlock):
        blocks = [b for b in data.recursive_iterator() if b is not None and b.n_points] \
            if hasattr(data, "recursive_iterator") else [b for b in data if b is not None and b.n_points]
        pts = np.vstack([np.asarray(b.points) for b in blocks]) if blocks else np.zeros((0, 3))
    else:
        pts = np.asarray(getattr(data, "points", np.zeros((0, 3))))
    walls = 0
    pd_ = None if isinstance(data, pv.MultiBlock) else getattr(data, "point_data", None)
    tag = pd_["tag"] if pd_ is not None and "tag" in pd_ else None
    vol = None
    if pd_ is not None and "mass" in pd_ and "rho" in pd_ and len(pd_["mass"]) == len(pts):
        vol = np.asarray(pd_["mass"], dtype=np.float64).ravel() / np.asarray(pd_["rho"], dtype=np.float64).ravel()
        if not np.all(np.isfinite(vol) & (vol > 0)):
            vol = None
    if tag is not None and not with_walls and len(tag) == len(pts):
        fluid = np.asarray(tag).ravel() == 0
        walls = int((~fluid).sum())
        pts = pts[fluid]
        vol = None if vol is None else vol[fluid]
    if pts is None or len(pts) == 0:
        raise _BadInput("particle file has no %spoints: %s" % ("fluid (tag 0) " if walls else "", path))
    if not np.all(np.isfinite(pts)):
        raise _BadInput("particle file has NaN/infinite coordinates: %s" % path)
    return pts, walls, _run_dx(data, path), vol


def _volume_spacing(pts, vol):
    """The spacing the particles' volumes imply, median(V)^(1/d) (d = 2 for points in the plane z = 0), or None
    without volumes: `sph surface --dx` 10x the spacing of a file with mass and rho meshed 8 triangles, and a 2D
    file with masses rho dx^3 was told to check its spacing (a new user's, session 24)."""
    if vol is None or not len(vol):
        return None
    d = 2 if np.ptp(pts[:, 2]) == 0.0 else 3
    return float(np.median(vol)) ** (1.0 / d)


def _run_dx(data, path):
    """(dx, where from) of a file `sph run` wrote: its field data "dx", else the "dx" of the summary.json of
    its run folder (the file's folder or the one above: particles/particles_NNNN.vtp, last_good.vtp); else
    None. A guess from the points would be too small once a 3D flow has moved (the median nearest-neighbour
    distance of a dam break at dx = 0.01 after impact: 0.0074, which meshed 1 % of its volume)."""
    import json

    fd = getattr(data, "field_data", None)
    own = np.ravel(fd["dx"]) if fd is not None and "dx" in fd else ()
    if len(own) == 1 and own[0] > 0:
        return float(own[0]), "the run's, from the file"
    here = os.path.dirname(os.path.abspath(path))
    for folder in (here, os.path.dirname(here)):
        f = os.path.join(folder, "summary.json")
        try:
            with open(f) as fh:
                dx = float(json.load(fh)["dx"])
        except (OSError, ValueError, KeyError, TypeError):
            continue
        if dx > 0:
            return dx, "the run's, from %s" % f
    return None


def main_surface(argv=None) -> int:
    """Entry point of ``sph surface``; returns the exit code (0 ok, 2 bad input)."""
    from .api import estimate_dx, surface_from_particles
    from .grid import GridTooLargeError
    from .particles import COLOUR_SPACING, COUNT_SPACING

    try:
        a = _parser().parse_args(argv)
        _check(a)
        pts, walls, run_dx, vol = _read_points(a.particles, a.with_walls)
        if a.radius is not None:
            dx, source = 2.0 * a.radius, "--radius"
        elif a.dx is not None:
            dx, source = a.dx, "--dx"
        elif run_dx is not None:
            dx, source = run_dx
        else:
            try:
                dx = estimate_dx(pts)
            except ValueError as exc:
                raise _BadInput(str(exc)) from None
            source = "estimated: the median nearest-neighbour distance; --dx gives the spacing"
        implied = _volume_spacing(pts, vol)
        if implied is not None and not 0.5 <= implied / dx <= 2.0:  # the field scales with V / dx^d
            print("sph surface: note: the file's volumes mass / rho imply a spacing of %.4g (median V^(1/d)), not "
                  "dx = %.4g (%s); the mesh uses both (a 2D file's masses are per metre of depth, rho dx^2)"
                  % (implied, dx, source), file=sys.stderr)
        try:
            mesh = surface_from_particles(pts, dx, spacing=a.spacing, iso=a.iso,
                                          method="colour" if a.method == "color" else a.method,
                                          weld=not a.no_weld, volumes=vol)
        except GridTooLargeError as exc:
            raise _BadInput(str(exc)) from None
        if mesh.n_cells == 0 and len(pts) > 0 and a.spacing is not None and a.spacing > dx:
            # a grid coarser than the field's support samples it between particles (--spacing 10 on a 1 m tank
            # blamed --dx: a new user's, session 26)
            raise _BadInput("no surface: --spacing %g is %.3g dx, a grid too coarse for the field (the %s method's "
                            "default is %g dx); dx = %g (%s)" % (a.spacing, a.spacing / dx, a.method,
                                                                 COUNT_SPACING if a.method == "count" else COLOUR_SPACING,
                                                                 dx, source))
        if mesh.n_cells == 0 and len(pts) > 0:
            raise _BadInput("no surface at --iso %g: the field stays below it everywhere (it is ~1 inside the "
                            "fluid; default 0.5)" % a.iso if a.iso is not None else
                            "no surface found at the default iso 0.5 (--dx %g: is it the particles' spacing?%s)"
                            % (dx, "" if implied is None else " the volumes mass / rho imply %.4g" % implied))
    except _BadInput as exc:
        print("sph surface: error: %s" % exc, file=sys.stderr)
        return EXIT_BAD_INPUT
    out_dir = os.path.dirname(os.path.abspath(a.out))
    fd, tmp = tempfile.mkstemp(suffix=".vtp", prefix=".surface-", dir=out_dir)
    os.close(fd)
    try:
        mesh.save(tmp)
        os.chmod(tmp, 0o666 & ~UMASK)  # mkstemp's 0600: the mode open() would give it (sph.io.atomic_path)
        os.replace(tmp, a.out)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    kind = "lines" if mesh.n_lines else "triangles"
    left = " (%d wall particles left out: tag != 0; --with-walls keeps them)" % walls if walls else ""
    vols = ", volumes mass/rho from the file" if vol is not None else ""
    print("sph surface: %d particles%s, dx=%.4g (%s)%s -> %d %s, %d points: %s"
          % (len(pts), left, dx, source, vols, mesh.n_cells, kind, mesh.n_points, a.out))
    return 0


if __name__ == "__main__":
    sys.exit(main_surface())
