"""Detect OpenFOAM (Debian's `openfoam` package, v1912) and build the environment its tools need.

The Debian binaries live in /usr/bin; their only required setting is WM_PROJECT_DIR (without it every
tool stops with "Could not find mandatory etc entry 'controlDict'"). The Makefile installs the package;
this module only detects it.
"""
from __future__ import annotations

import functools
import os
import shutil
import subprocess
from pathlib import Path

DEFAULT_PROJECT_DIR = "/usr/share/openfoam"


def foam_env():
    """os.environ plus WM_PROJECT_DIR (set in os.environ too when missing) and Open MPI's root flags."""
    if not os.environ.get("WM_PROJECT_DIR") and Path(DEFAULT_PROJECT_DIR).is_dir():
        os.environ["WM_PROJECT_DIR"] = DEFAULT_PROJECT_DIR
    env = dict(os.environ)
    env.setdefault("OMPI_ALLOW_RUN_AS_ROOT", "1")
    env.setdefault("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
    env.setdefault("OMPI_MCA_btl_vader_single_copy_mechanism", "none")
    return env


@functools.lru_cache(maxsize=1)
def _probe():
    exe = shutil.which("interFoam")
    if exe is None:
        return False, "interFoam not on PATH (install Debian's openfoam package: `make setup` as root)"
    env = foam_env()
    if not env.get("WM_PROJECT_DIR"):
        return False, f"WM_PROJECT_DIR is not set and {DEFAULT_PROJECT_DIR} does not exist"
    try:
        p = subprocess.run([exe, "-help"], env=env, capture_output=True, text=True, timeout=60)
    except (OSError, subprocess.TimeoutExpired) as e:
        return False, f"interFoam -help could not run: {e}"
    out = p.stdout + p.stderr
    if p.returncode != 0 or "FOAM FATAL" in out:
        tail = " | ".join(out.strip().splitlines()[-3:])
        return False, f"interFoam -help failed (exit {p.returncode}): {tail}"
    return True, f"interFoam at {exe}, WM_PROJECT_DIR={env['WM_PROJECT_DIR']}, OpenFOAM {openfoam_version()}"


def available():
    """(True, description) when interFoam runs here; (False, reason) otherwise."""
    return _probe()


@functools.lru_cache(maxsize=1)
def openfoam_version():
    """OpenFOAM version string: `foamVersion` if present, else the Debian package version, else 'unknown'."""
    env = foam_env()
    if shutil.which("foamVersion"):
        try:
            p = subprocess.run(["foamVersion"], env=env, capture_output=True, text=True, timeout=30)
            if p.returncode == 0 and p.stdout.strip():
                return p.stdout.strip()
        except (OSError, subprocess.TimeoutExpired):
            pass
    try:
        p = subprocess.run(["dpkg-query", "-W", "-f=${Version}", "openfoam"], capture_output=True,
                           text=True, timeout=30)
        if p.returncode == 0 and p.stdout.strip():
            return "openfoam " + p.stdout.strip()
    except (OSError, subprocess.TimeoutExpired):
        pass
    return "unknown"


def mpirun_available():
    return shutil.which("mpirun") is not None
