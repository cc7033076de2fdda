"""Outputs: particles as VTK PolyData (.vtp) with a ParaView .pvd series, tables as CSV, JSON.

Every file is written atomically (a temporary file in the same folder, then os.replace), so a run
that is killed never leaves a truncated file.
"""
import json
import math
import os
import tempfile
from contextlib import contextmanager
from pathlib import Path

import numpy as np


def _umask():
    m = os.umask(0)  # reading the umask sets it: once, at import (it is process-wide)
    os.umask(m)
    return m


UMASK = _umask()


@contextmanager
def atomic_path(path, suffix=""):
    """Yield a temporary path beside `path`; on success it replaces `path`."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix="." + path.name + ".", suffix=suffix or path.suffix, dir=path.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, 0o666 & ~UMASK)  # mkstemp makes it 0600: the file gets the mode open() would give it
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_text(path, text):
    with atomic_path(path) as tmp:
        tmp.write_text(text)


def write_json(path, obj):
    """JSON as the standard has it: a NaN or inf (a metric that could not be measured) is written as null, which
    every reader takes (Python's json writes NaN, which JavaScript's JSON.parse refuses); read_json reads a
    metric's null back as NaN."""
    write_text(path, json_text(obj) + "\n")


def json_text(obj, indent=2):
    """`obj` as standard JSON text (NaN and inf as null: write_json)."""
    return json.dumps(_finite(obj), indent=indent, default=_json_default, allow_nan=False)


def _finite(o):
    if isinstance(o, (float, np.floating)):
        return float(o) if np.isfinite(o) else None
    if isinstance(o, dict):
        return {k: _finite(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_finite(v) for v in o]
    if isinstance(o, np.ndarray) and o.dtype.kind == "f":
        return [_finite(v) for v in o.tolist()]
    return o


def read_json(path):
    """A JSON file written by write_json, with the null of each metric (a key `m_*`, in any nested table) back
    as NaN, as the results tables hold it."""
    return _metrics_nan(json.loads(Path(path).read_text()))


def _metrics_nan(o):
    if isinstance(o, dict):
        return {k: (math.nan if v is None and str(k).startswith("m_") else _metrics_nan(v)) for k, v in o.items()}
    if isinstance(o, list):
        return [_metrics_nan(v) for v in o]
    return o


def _json_default(o):
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def write_csv(path, frame):
    with atomic_path(path) as tmp:
        frame.to_csv(tmp, index=False)


def particles_polydata(P, dx=None):
    """pyvista.PolyData of particles: points (N, 3), point data velocity, rho, p, mass, tag, id; with `dx`, the
    scene's particle spacing as field data "dx" (what `sph surface` meshes the file with, with the volumes
    mass / rho, as the run's own surface)."""
    import pyvista as pv

    dim, n = P.pos.shape
    pts = np.zeros((n, 3))
    pts[:, :dim] = P.pos.T
    vel = np.zeros((n, 3))
    vel[:, :dim] = P.vel.T
    vel[P.tag != 0] = 0.0  # walls store ghost velocities internally; they do not move
    poly = pv.PolyData(pts)
    poly.point_data["velocity"] = vel
    poly.point_data["rho"] = P.rho
    poly.point_data["p"] = P.p
    poly.point_data["mass"] = P.mass
    poly.point_data["tag"] = P.tag.astype(np.int32)
    poly.point_data["id"] = P.ids
    if dx is not None:
        poly.field_data["dx"] = np.array([float(dx)])
    return poly


def read_vtk(path):
    """The pyvista dataset of a file VTK reads (pv.read), printing nothing; ValueError with VTK's reason where
    its reader fails. VTK reports a reader's errors three ways, each caught here: its output window (swapped for
    a vtkStringOutputWindow), its logger (writes to fd 2 itself: ~13 lines for a text file named .vtp) and,
    through pyvista, logging and warnings."""
    import logging
    import warnings

    import pyvista as pv
    from vtkmodules.vtkCommonCore import vtkLogger, vtkOutputWindow, vtkStringOutputWindow

    path = Path(path)
    sink = vtkStringOutputWindow()
    previous = vtkOutputWindow.GetInstance()
    vtkOutputWindow.SetInstance(sink)
    verbosity = vtkLogger.GetCurrentVerbosityCutoff()
    vtkLogger.SetStderrVerbosity(vtkLogger.VERBOSITY_OFF)
    logging.disable(logging.CRITICAL)
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            data = pv.read(path)
    except Exception as e:  # VTK's and pyvista's readers raise many kinds
        raise ValueError(_first_vtk_message(sink.GetOutput()) or str(e)) from None
    finally:
        logging.disable(logging.NOTSET)
        vtkLogger.SetStderrVerbosity(verbosity)
        vtkOutputWindow.SetInstance(previous)
    said = sink.GetOutput()
    if "error" in said.lower() or any("error" in str(w.message).lower() for w in caught):
        why = _first_vtk_message(said)
        raise ValueError(f"VTK's {path.suffix or 'file'} reader failed on it" + (f": {why}" if why else ""))
    return data


def _first_vtk_message(text):
    """The first message in a vtkStringOutputWindow's text ("ERROR: In file, line n" then "vtkClass (0x..): what"),
    without its object; "" when none."""
    lines = text.splitlines()
    for head, line in zip(lines, lines[1:]):
        if head.startswith(("ERROR: In ", "Warning: In ")):
            return line.split("): ", 1)[-1].strip()
    return ""


def write_vtp(path, poly):
    """VTK XML PolyData, binary, LZ4-compressed: 3.5x faster to write than VTK's default zlib (6.8 vs 24 ms
    for 4000 particles, 17 % larger); VTK >= 8 and ParaView >= 5.5 read it."""
    with atomic_path(path, ".vtp") as tmp:
        poly.save(str(tmp), binary=True, compression="lz4")


def write_pvd(path, entries):
    """ParaView collection: entries = [(time, relative file name), ...]."""
    rows = "\n".join(f'    <DataSet timestep="{t:.9g}" part="0" file="{f}"/>' for t, f in entries)
    write_text(path, '<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1">\n'
               f"  <Collection>\n{rows}\n  </Collection>\n</VTKFile>\n")
