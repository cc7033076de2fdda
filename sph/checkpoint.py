"""Checkpoints: the whole state of a run in one .npz, so `sph run --resume DIR` continues bit for bit.

`run_scene` writes `DIR/checkpoint.npz` every `output.checkpoint_every` steps and/or every
`output.checkpoint_seconds` of wall time (0 = off), atomically (a temporary file in DIR, fsync, then
os.replace: a run killed while writing leaves the previous checkpoint intact). A checkpoint that falls
on a step which lands on an output time is taken right after that output is written, so the output
is never lost or repeated on resume.

The file is a plain numpy .npz (read with allow_pickle=False): the particle arrays `P_<field>` (pos,
vel, rho, p, mass, tag, fl, ids, in the solver's current order), the integrator arrays (acc, drho,
vel_prev, rho_prev, shift, nhat, nmag, pos_ref: the positions of the last sort, from which
the neighbour cells are rebuilt, accb: the transport velocity's background acceleration), the last good state `LG_<field>` when there is one, and `meta`,
one JSON string: format, t, steps (also the Verlet Euler-step counter: steps % 40), dt, dt0,
dt_limit, stats, the checked scene (data, path, overrides) and the outputs so far (pvd entries,
diagnostics rows, observers' rows as JSON, the wall time spent). JSON keeps every float exactly
(Python writes the shortest repr that reads back to the same double).
"""
import copy
import json
import os
import re
import sys
import time
from pathlib import Path

import numpy as np

from . import io

FORMAT = 3  # 2: pos_ref, the positions the neighbour cells were built from; 3: accb (transport velocity)
NAME = "checkpoint.npz"
P_FIELDS = ("pos", "vel", "rho", "p", "mass", "tag", "fl", "ids")
SIM_ARRAYS = ("acc", "drho", "vel_prev", "rho_prev", "shift", "nhat", "nmag", "pos_ref", "accb")
SIM_SCALARS = ("t", "steps", "dt", "dt0", "dt_limit")


class CheckpointError(ValueError):
    """A checkpoint that is missing, unreadable or of another format (the CLI exits 2)."""


def _plain(o):
    """A JSON-ready copy: numpy scalars and arrays to Python numbers and lists."""
    if isinstance(o, dict):
        return {str(k): _plain(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_plain(v) for v in o]
    if isinstance(o, np.ndarray):
        return _plain(o.tolist())
    if isinstance(o, np.generic):
        return o.item()
    return o


def observer_state(obs):
    """JSON state of an observer: its own `state_dict()` if it has one, else every attribute that is a
    list of row dicts (`rows`) or of DataFrames (`frames`), the form of validation/cases.py's analyses."""
    if hasattr(obs, "state_dict"):
        return {"custom": _plain(obs.state_dict())}
    import pandas as pd

    out = {}
    for k, v in vars(obs).items():
        if not isinstance(v, list):
            continue
        if all(isinstance(r, dict) for r in v):
            out[k] = {"rows": _plain(v)}
        elif all(isinstance(r, pd.DataFrame) for r in v):
            out[k] = {"frames": [_plain(r.to_dict(orient="list")) for r in v]}
    return out


def restore_observer(obs, state):
    if "custom" in state:
        obs.load_state_dict(state["custom"])
        return
    import pandas as pd

    for k, v in state.items():
        setattr(obs, k, list(v["rows"]) if "rows" in v else [pd.DataFrame(f) for f in v["frames"]])


def save(path, sim, outputs, last_good=None):
    """Write sim's state plus `outputs` (a JSON-able dict) to `path` atomically."""
    arrays = {f"P_{k}": getattr(sim.P, k) for k in P_FIELDS}
    arrays.update({k: getattr(sim, k) for k in SIM_ARRAYS})
    if last_good is not None:
        arrays.update({f"LG_{k}": getattr(last_good, k) for k in P_FIELDS})
    sc = sim.scene
    meta = {"format": FORMAT, **{k: getattr(sim, k) for k in SIM_SCALARS},
            "verlet_counter": sim.steps, "stats": sim.stats,
            "scene": {"data": sc.to_dict(), "path": sc.path, "overrides": sc.overrides},
            "outputs": outputs, "written": time.time()}
    arrays["meta"] = np.array(json.dumps(_plain(meta)))
    with io.atomic_path(path, ".npz") as tmp:
        with open(tmp, "wb") as f:
            np.savez(f, **arrays)
            f.flush()
            os.fsync(f.fileno())


def read(path):
    """(arrays dict, meta dict) of a checkpoint file; CheckpointError when it is not one."""
    path = Path(path)
    if path.is_dir():
        path = path / NAME
    if not path.is_file():
        raise CheckpointError(f"no checkpoint: {path} not found (was output.checkpoint_every or "
                              "output.checkpoint_seconds set?)")
    try:
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
        meta = json.loads(str(arrays.pop("meta")))
    except Exception as e:  # zipfile, numpy and json raise many kinds
        why = "not a checkpoint (.npz) archive" if "pickle" in str(e) else e  # numpy's words invite unsafe loading
        raise CheckpointError(f"cannot read checkpoint {path}: {why}") from None
    if meta.get("format") != FORMAT:
        raise CheckpointError(f"checkpoint {path} has format {meta.get('format')!r}, expected {FORMAT}")
    missing = [k for k in [f"P_{f}" for f in P_FIELDS] + list(SIM_ARRAYS) if k not in arrays]
    if missing:
        raise CheckpointError(f"checkpoint {path} lacks arrays {missing}")
    return arrays, meta


# the keys `sph run --resume DIR --set` may change: how far the run goes (everything else is the stored scene's)
CONTINUE_KEYS = ("numerics.t_end", "numerics.max_steps")


def refuse_other_keys(overrides):
    """A SceneError naming the first key of `overrides` that is not one of CONTINUE_KEYS."""
    from .scene import SceneError

    for key in overrides:
        if key not in CONTINUE_KEYS:
            raise SceneError(f"--set {key}", *key.split(".", 1), "--resume continues the scene stored in the "
                             f"checkpoint: --set may change only {' and '.join(CONTINUE_KEYS)} (to run it further), "
                             "not this key")


def continued_scene(meta, overrides):
    """The checkpoint's scene with `overrides` of CONTINUE_KEYS ({"numerics.t_end": T, ...}): the run continued
    to a later end time or past its max_steps, as an uninterrupted run with those values would have gone.
    Where output.interval is 0 (t_end / 50) it keeps the first run's interval, so the outputs so far stay
    (said on stderr). A t_end at or before the checkpoint's t is a SceneError naming it."""
    from .timestep import output_times
    from .scene import SceneError, scene_from_dict

    s = meta["scene"]
    data = copy.deepcopy(s["data"])
    old_t_end = data["numerics"]["t_end"]
    notes = []
    if "numerics.t_end" in overrides and data["output"]["interval"] == 0:
        data["output"]["interval"] = old_t_end / 50
        notes.append(f"output.interval is 0 (t_end / 50): the continued run keeps the first run's "
                     f"{old_t_end / 50:g} s, its outputs so far")
    scene = scene_from_dict(data, overrides=overrides, name=s["path"])  # re-checked; a bad value names --set
    t_end, tol = scene["numerics"]["t_end"], 1e-9 * max(1.0, scene["numerics"]["t_end"])
    if t_end <= meta["t"] + tol:
        raise SceneError("--set numerics.t_end", "numerics", "t_end", f"{t_end:g} s is not after the checkpoint's t = "
                         f"{meta['t']:.6g} s (step {meta['steps']}): a continued run ends later")
    if abs(meta["t"] - old_t_end) <= tol and not any(abs(t - old_t_end) <= tol for t in output_times(scene)):
        notes.append(f"the checkpoint is at the first run's end, t = {old_t_end:g} s, whose last step landed there; "
                     f"it is not an output time of the run to {t_end:g} s (output.interval = "
                     f"{scene['output']['interval']:g} s), so the continued run keeps that row and differs from an "
                     f"uninterrupted one from there")
    for note in notes:
        print(f"{scene.name}: note: {note}", file=sys.stderr)
    return scene


def load(path, overrides=None):
    """(scene, sim, outputs, last_good) from a checkpoint: the Simulation continues bit for bit. `overrides`:
    {"numerics.t_end": T, "numerics.max_steps": N} (CONTINUE_KEYS) to run it further (continued_scene)."""
    from .device import new_simulation
    from .scene import scene_from_dict
    from .state import Particles

    if overrides:
        refuse_other_keys(overrides)
    arrays, meta = read(path)
    s = meta["scene"]
    if overrides:
        scene = continued_scene(meta, overrides)
        scene.overrides = {**s["overrides"], **scene.overrides}
    else:
        scene = scene_from_dict(s["data"], name=s["path"])  # re-checked against the current defaults
        scene.overrides = s["overrides"]
    scene.path = s["path"]
    P = Particles(**{k: np.ascontiguousarray(arrays[f"P_{k}"]) for k in P_FIELDS})
    sim = new_simulation(scene, particles=P)
    for k in SIM_ARRAYS:
        setattr(sim, k, np.ascontiguousarray(arrays[k]))
    for k in SIM_SCALARS:
        setattr(sim, k, meta[k])
    st = dict(meta["stats"])
    st["momentum"] = np.asarray(st["momentum"], dtype=np.float64)
    sim.stats = st
    lg = None
    if "LG_pos" in arrays:
        lg = Particles(**{k: arrays[f"LG_{k}"] for k in P_FIELDS})
    return scene, sim, meta["outputs"], lg


_TMP = re.compile(r"\..+\.[a-z0-9_]{8}(\.\w+)?")


def remove_stale_temporaries(out_dir):
    """Delete the temporary files of atomic writes (sph.io.atomic_path: `.<name>.<8 random chars><suffix>`)
    that a killed run left in out_dir and its subfolders; returns their names. The targets themselves
    are always whole: the previous version or the new one."""
    gone = []
    for p in Path(out_dir).rglob(".*"):
        if p.is_file() and _TMP.fullmatch(p.name):
            p.unlink(missing_ok=True)
            gone.append(p.name)
    return gone


class Writer:
    """Decides when to checkpoint (every N steps, every M s of wall time) and writes the file.

    `due(sim)` after each step; `write(sim)` writes now. `state()` returns the outputs dict to store."""

    def __init__(self, path, every=0, seconds=0.0, state=None):
        self.path, self.every, self.seconds = Path(path), int(every), float(seconds)
        self.state = state or (lambda: ({}, None))
        self.last_wall = time.perf_counter()
        self.count = 0

    @property
    def enabled(self):
        return self.every > 0 or self.seconds > 0

    def due(self, sim):
        if self.every > 0 and sim.steps % self.every == 0:
            return True
        return self.seconds > 0 and time.perf_counter() - self.last_wall >= self.seconds

    def write(self, sim):
        outputs, last_good = self.state()
        save(self.path, sim, outputs, last_good)
        self.last_wall = time.perf_counter()
        self.count += 1
