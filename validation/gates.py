"""Accuracy gates: `cases/<case>.gates.toml` beside each scene, one [[gate]] per metric and resolution.

Each gate has `metric` (an m_* name, or "order:m_*" for the observed order over `resolutions`), `op`
("<=", ">=", or "abs<=" for a signed error), `threshold`, `resolution` (the run it applies to),
`slow` (true: run by `make validate`, not by `make test`) and `reason` (why this number). Evaluation
collects every gate first and fails once with all of them (as Nek5000's delayed assertions).

`known_failure` (optional): why the gate fails today and what it would take. The gate stays as written
and is still evaluated; its failure is listed as known (the report shows it failing, `sph validate`
prints it and does not count it in its exit code, the accuracy test is an xfail), and the day it
passes it is an error until the key is removed (a strict xfail).
"""
import difflib
import math
import tomllib
from pathlib import Path

OPS = {"<=": lambda v, t: v <= t, ">=": lambda v, t: v >= t, "abs<=": lambda v, t: abs(v) <= t}
KEYS = {"metric", "op", "threshold", "resolution", "resolutions", "slow", "reason", "solver", "known_failure"}


class GateFileError(ValueError):
    pass


def gates_path(scene):
    g = scene["validation"]["gates"]
    base = Path(scene.path).parent if scene.path != "<dict>" else Path("cases")
    return base / (g or f"{scene.name}.gates.toml")


SOLVERS = ("sph", "interfoam", "icofoam")


def _number(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def load_gates(scene):
    """The gates of a scene's case (an empty list when it has no gates file), checked: a GateFileError names
    the file, the gate and the key of the first thing wrong (a new user's gates file with threshold = "0.03"
    crashed after the runs, threshold = true passed as 1.0, and [[gates]] or solver = "interFoam" were
    ignored; session 24)."""
    path = gates_path(scene)
    if not path.exists():
        return []
    try:
        with open(path, "rb") as f:
            data = tomllib.load(f)
    except tomllib.TOMLDecodeError as e:
        raise GateFileError(f"{path}: not valid TOML: {e}") from None
    other = sorted(set(data) - {"gate"})
    if other:
        raise GateFileError(f"{path}: unknown table or key {other[0]!r} (a gates file holds [[gate]] tables only)")
    gates = data.get("gate", [])
    if not isinstance(gates, list):
        raise GateFileError(f"{path}: 'gate' must be an array of tables, [[gate]]")
    for i, g in enumerate(gates):
        where = f"{path}: gate[{i}]"
        extra = set(g) - KEYS
        if extra:
            raise GateFileError(f"{where}: unknown key {sorted(extra)[0]!r} (expected some of {sorted(KEYS)})")
        for k in ("metric", "op", "threshold", "reason"):
            if k not in g:
                raise GateFileError(f"{where}: missing {k!r}")
        m = g["metric"]
        if not isinstance(m, str) or not (m.startswith("m_") or m.startswith("order:m_")):
            raise GateFileError(f"{where}.metric: {m!r} is not a metric name (m_*, or order:m_* for an observed order)")
        if g["op"] not in OPS:
            raise GateFileError(f"{where}.op: {g['op']!r}; expected one of {list(OPS)}")
        if not _number(g["threshold"]):
            raise GateFileError(f"{where}.threshold: {g['threshold']!r} is not a number")
        if not isinstance(g["reason"], str) or not g["reason"].strip():
            raise GateFileError(f"{where}.reason: give the reason for the number, as text")
        if "resolution" in g and not (_number(g["resolution"]) and g["resolution"] > 0):
            raise GateFileError(f"{where}.resolution: {g['resolution']!r} is not a positive number")
        if m.startswith("order:"):
            rs = g.get("resolutions")
            if not (isinstance(rs, list) and len(rs) >= 2 and all(_number(r) and r > 0 for r in rs)):
                raise GateFileError(f"{where}.resolutions: an order gate needs two or more positive resolutions, "
                                    f"got {rs!r}")
        elif "resolutions" in g:
            raise GateFileError(f"{where}.resolutions: only an order gate (metric = \"order:m_...\") takes "
                                "resolutions; give this one a resolution")
        g.setdefault("slow", False)
        g.setdefault("solver", "sph")
        if not isinstance(g["slow"], bool):
            raise GateFileError(f"{where}.slow: {g['slow']!r}; expected true or false")
        if g["solver"] not in SOLVERS:
            raise GateFileError(f"{where}.solver: {g['solver']!r}; expected one of {list(SOLVERS)}")
        if "known_failure" in g and not (isinstance(g["known_failure"], str) and g["known_failure"].strip()):
            raise GateFileError(f"{where}.known_failure: say why it fails, as text")
    return gates


def resolutions(g):
    """The resolutions a gate needs runs at: an order gate's `resolutions`, another's `resolution`; [] for a gate
    without one (it applies at every resolution)."""
    return [float(r) for r in g.get("resolutions", [g["resolution"]] if "resolution" in g else [])]


def evaluate(gates, metrics, resolution, solver="sph"):
    """Gate results for one run: every gate of this solver at this resolution (order gates excluded)."""
    out = []
    for g in gates:
        if g["solver"] != solver or g["metric"].startswith("order:"):
            continue
        if "resolution" in g and not math.isclose(g["resolution"], resolution, rel_tol=1e-9):
            continue
        v = metrics.get(g["metric"])
        ok = None if v is None or not math.isfinite(v) else bool(OPS[g["op"]](v, g["threshold"]))
        r = {"metric": g["metric"], "op": g["op"], "threshold": g["threshold"],
             "value": v, "passed": ok, "resolution": resolution, "reason": g["reason"],
             "slow": g["slow"], "known_failure": g.get("known_failure")}
        if g["metric"] not in metrics:  # a typo, or a metric this case's analysis does not compute
            r["absent"] = difflib.get_close_matches(g["metric"], sorted(metrics), n=3, cutoff=0.6)
        out.append(r)
    return out


def _line(r):
    if r["passed"] is None:
        if "absent" in r:
            why = "the run has no such metric" + (f" (did you mean {', '.join(r['absent'])}?)" if r["absent"] else
                                                  " (not computed by this case's analysis)")
        else:
            why = f"its value is {r['value']!r} (a record too short for it, or a fit that failed)"
        return f"{r['metric']}: NOT EVALUATED at resolution {r['resolution']:g}: {why} ({r['reason']})"
    return (f"{r['metric']} = {r['value']!r} not {r['op']} {r['threshold']} at resolution "
            f"{r['resolution']:g} ({r['reason']})")


def failures(results):
    """Lines naming every gate that failed or could not be evaluated, but for known failures, and every
    known failure that passes now (its `known_failure` must go)."""
    out = []
    for r in results:
        if r.get("known_failure") and r["passed"] is True:
            out.append(f"{r['metric']} = {r['value']!r} passes {r['op']} {r['threshold']} at resolution "
                       f"{r['resolution']:g}: remove its known_failure ({r['known_failure']})")
        elif r["passed"] is not True and not (r.get("known_failure") and r["passed"] is False):
            out.append(_line(r))
    return out


def known(results):
    """Lines naming the known failures (module docstring) that still fail."""
    return [f"{_line(r)} [known: {r['known_failure']}]" for r in results
            if r.get("known_failure") and r["passed"] is False]
