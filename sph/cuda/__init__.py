"""The CUDA path (`numerics.device = "cuda"`): the same scenes and physics on a GPU, with Numba's CUDA
target (the numba-cuda package).

- scheme.py          the scene's device step: the CPU step's header and templates as CUDA kernels
- step_template.py   device helpers and the pair passes in gather form
- stages.py          the sort by cell, the integrators' updates, the guard-rail reductions
- simulation.py      CudaSimulation: the state on the device, the Simulation interface
- bench.py           `sph bench --device cuda`
- selfcheck.py       the device path against the CPU path, step by step (tests/test_cuda.py)

`unavailable()` says why the path cannot run here (None when it can: a GPU, or the simulator with
NUMBA_ENABLE_CUDASIM=1). Import sph.cuda.simulation only after it returned None.
"""
import importlib.util
import os
import warnings

import numpy as np

if not hasattr(np, "row_stack"):
    # numba-cuda 0.30.4 registers an overload of np.row_stack, which NumPy 2.5 no longer has (an alias
    # of np.vstack since NumPy 2.0): without it `numba.cuda` fails to import outside the simulator
    np.row_stack = np.vstack


# the models of each registry choice (sph.models.CHOICES) that the device step has (sph/cuda/scheme.py,
# step_template.py): every one today. A choice or model added to the registry later is refused on the device
# by the scene check (`unsupported`) until its device form is written and tests/test_cuda.py compares it.
DEVICE_MODELS = {
    ("physics", "eos"): ("tait", "ideal_gas"),
    ("physics", "density"): ("continuity", "summation"),
    ("physics", "density_diffusion"): ("none", "molteni_2009", "fourtakas_2019", "antuono_2010"),
    ("physics", "viscosity"): ("none", "mueller_2003", "morris_1997", "espanol_revenga_2003"),
    ("physics", "viscosity_correction"): ("none", "second_moment"),
    ("physics", "surface_tension"): ("none", "csf_morris_2000", "colour_field_mueller_2003", "csf_lsq",
                                    "csf_lsq_balanced"),
    ("physics", "wall_bc"): ("adami_2012",),
    ("physics", "wall_slip"): ("no_slip", "free_slip"),
    ("physics", "wall_suction"): ("none", "fluid_tension"),
    ("physics", "shifting"): ("none", "sun_2017"),
    ("physics", "transport_velocity"): ("none",),  # adami_2013: its drift and extra stress have no device form yet
}


def unsupported(data):
    """(section, key, name) of the first model the scene chooses that the device step lacks, or None."""
    from ..models import chosen

    for c, m in chosen(data):
        if m.name not in DEVICE_MODELS.get((c.section, c.key), ()):
            return c.section, c.key, m.name
    return None


def unavailable():
    """None when the CUDA path can run in this process, else the reason (one line)."""
    if importlib.util.find_spec("numba_cuda") is None:
        return ("numba-cuda is not installed (pip install numba-cuda; with a GPU: "
                "pip install 'sph-validate[cuda]')")
    from numba import config

    if config.ENABLE_CUDASIM:
        return None
    try:
        with warnings.catch_warnings():  # numba-cuda 0.30.4's own DeprecationWarning (np.timedelta64("nat"))
            warnings.simplefilter("ignore", DeprecationWarning)
            from numba import cuda
        if cuda.is_available():
            return None
    except Exception as e:  # a missing driver or toolkit raises many kinds
        return f"CUDA cannot start here ({type(e).__name__}: {str(e).strip().splitlines()[0]})"
    why = os.environ.get("CUDA_VISIBLE_DEVICES")
    return ("no CUDA GPU or driver here" + (f" (CUDA_VISIBLE_DEVICES={why!r})" if why is not None else "")
            + "; NUMBA_ENABLE_CUDASIM=1 runs Numba's CUDA simulator instead (slow: tests only)")
