#!/bin/bash
# make bench-peers: PySPH 1.0b2 in its own venv (.peers/pysph, not the project's dependencies), for the
# side-by-side of issue 16 (PySPH's own 2D dam break and the same scene here, alternated, whole processes).
# Then tools/bench_peers.py runs the side-by-side (exit 0 when it ran, 13 when a run failed; its docstring).
# Building PySPH compiles its Cython extensions: ~15 min on this 2-core host under load (built here with these
# dependencies and --no-build-isolation: pysph 1.0b2, Cython 3.0.12; seconds when pip's wheel cache has it).
# Each install step that fails stops with its own exit code
# and the package that failed: 10 the venv, 11 PySPH's build dependencies, 12 PySPH itself.
set -u
PYTHON=${PYTHON:-python3.12}
VENV=.peers/pysph
DEPS="cython<3.1 mako cyarray compyle pytools numpy setuptools wheel beaker matplotlib"  # setup.py imports; matplotlib: the example's post-processing
echo "bench-peers: PySPH 1.0b2 into $VENV from PyPI (pip's index: needs the network or a local mirror; compiles Cython extensions: several minutes)" >&2
mkdir -p .peers
if [ ! -x $VENV/bin/python ]; then
  $PYTHON -m venv $VENV || { echo "bench-peers: cannot make the venv $VENV with $PYTHON" >&2; exit 10; }
fi
for d in $DEPS; do
  $VENV/bin/pip install -q "$d" >.peers/pip-deps.log 2>&1 || {
    echo "bench-peers: the build dependency '$d' of PySPH did not install: $(grep -m1 -iE 'error' .peers/pip-deps.log) (is PyPI reachable? .peers/pip-deps.log)" >&2; exit 11; }
done
if ! $VENV/bin/python -c "import pysph" 2>/dev/null; then
  $VENV/bin/pip install --no-build-isolation "pysph==1.0b2" >.peers/pip-pysph.log 2>&1 || {
    echo "bench-peers: pysph==1.0b2 did not build: $(grep -m1 -iE 'error|No matching' .peers/pip-pysph.log) (.peers/pip-pysph.log)" >&2
    exit 12; }
fi
echo "bench-peers: PySPH $($VENV/bin/python -c 'import pysph; print(pysph.__version__)') installed in $VENV." >&2
# the side-by-side (tools/bench_peers.py): 0 it ran, 2 a bad argument, 13 a run failed
exec "${PY:-.venv/bin/python}" -m tools.bench_peers --venv $VENV "$@"
