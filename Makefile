# sph-validate: every target depends on `setup`, which is idempotent (stamp files).
SHELL := /bin/bash
# Python 3.12: foamlib >= 1.8 needs it (pip picks 1.7.x on 3.11); numba 0.6x supports it. Each candidate
# is run, not just found: a pyenv shim on PATH exists but fails when that version is not selected.
PYTHON ?= $(shell for p in $(HOME)/.pyenv/versions/3.12*/bin/python3.12 python3.12 /usr/bin/python3.12 $(HOME)/.pyenv/versions/3.13*/bin/python3.13 python3.13; do $$p -c 'import sys; assert sys.version_info >= (3, 12)' >/dev/null 2>&1 && { echo $$p; break; }; done)
VENV := .venv
PY := $(VENV)/bin/python
# threads: oneTBB (the `tbb` dependency; NUMBA_THREADING_LAYER=omp for GNU OpenMP, whose waiting thread then
# spins 1000 times and sleeps; why: sph/__init__.py)
export GOMP_SPINCOUNT ?= 1000
export WM_PROJECT_DIR ?= /usr/share/openfoam
export VTK_DEFAULT_OPENGL_WINDOW ?= vtkEGLRenderWindow
export OMPI_ALLOW_RUN_AS_ROOT := 1
export OMPI_ALLOW_RUN_AS_ROOT_CONFIRM := 1
export SPH_CACHE_DIR ?= $(CURDIR)/.sph_cache
# make test runs its files on this many pytest-xdist workers (each test file on one worker; 0 = in one process)
TEST_WORKERS ?= 2
APT_PKGS := openfoam chromium libegl1 libegl-mesa0 libgl1-mesa-dri libosmesa6

.PHONY: setup test bench bench-peers validate report clean
setup: $(VENV)/.stamp-py .stamp-apt

$(VENV)/.stamp-py: pyproject.toml
	@test -n "$(PYTHON)" || { echo "error: Python >= 3.12 not found (install python3.12 or set PYTHON=...)" >&2; exit 2; }
	@echo "setup: venv with $(PYTHON)"
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[dev]'
	touch $@

# Debian packages: OpenFOAM v1912 (interFoam reference), chromium (report browser test), EGL/OSMesa (off-screen pyvista).
.stamp-apt:
	@missing=""; for p in $(APT_PKGS); do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
	  if command -v apt-get >/dev/null 2>&1 && [ "$$(id -u)" = 0 ]; then \
	    echo "setup: apt-get install$$missing"; \
	    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $$missing >/dev/null \
	      || echo "warning: apt-get could not install$$missing; OpenFOAM/browser tests will skip" >&2; \
	  else echo "warning: missing Debian packages$$missing; install them with apt-get as root (OpenFOAM/browser tests will skip)" >&2; fi; \
	fi
	touch $@

test: setup
	$(PY) -m pytest -q -p no:cacheprovider --durations=20 -n $(TEST_WORKERS) --dist loadfile $(PYTEST_ARGS)

bench: setup
	$(PY) -m sph.cli bench --json out/bench.json

# PySPH in its own venv under .peers/ (tools/bench_peers.sh says which step failed, by exit code)
bench-peers: setup
	PYTHON=$(PYTHON) PY=$(PY) bash tools/bench_peers.sh $(BENCH_PEERS_ARGS)

# The sweep (runs cached by input hash), the results table and reports/site; then the slow gates,
# which read the runs the sweep just made.
validate: setup
	$(PY) -m sph.cli validate $(if $(QUICK),--quick,) $(if $(SCHEDULER),--scheduler $(SCHEDULER),) $(VALIDATE_ARGS); \
	  rc=$$?; $(if $(QUICK),exit $$rc,$(PY) -m pytest -q -p no:cacheprovider -m slow tests/test_accuracy.py || exit 1; exit $$rc)

report: setup
	$(PY) -m sph.cli report

clean:
	rm -rf out runs results reports/site .sph_cache
