"""The device step of a scene: the CPU step's source (sph.scheme), turned into CUDA kernels.

`build_device_step(scene, cap)` writes `<cache>/sph_cuda_step_<hash>.py` and imports it. It is made of
- the header of the CPU step (sph.scheme.header: the scene's constants, the model functions of
  sph/terms/, the kernels), so a model the scene leaves out is a constant-false branch here too;
- the per-particle templates of sph/passes/ (particles.py: eos_and_rates, init_rates; walls.py:
  wall_extrapolation; colour_finish.py), their `@njit(parallel=True)` / `prange` loops rewritten as
  `@cuda.jit` kernels with grid-stride loops (`as_kernel`): the same source, one thread per particle;
- the gather passes of sph/passes/ (density_summation, density_gradient, viscosity_moment,
  surface_forces) expanded from their own pieces in a CUDA gather loop (GATHER);
- sph/cuda/step_template.py: the device versions of the array helpers and the two pair passes in
  gather form (pair_rates, colour_pairs), which on the CPU are pair-symmetric (they write to j).
"""
import hashlib
import importlib
import re
from pathlib import Path

from .. import models
from ..passes.loops import _indent, expand
from ..scheme import _solver_hash, _template, config, header, load_source

HERE = Path(__file__).parent
CPU_TEMPLATES = ("cells", "particles", "walls", "colour_finish")
GATHER_PASSES = ("density_summation", "density_gradient", "viscosity_moment", "surface_forces")
GATHER = '''
@cuda.jit(cache=CACHE)
def NAME(ARGS):
    DOC
    H = prm[I_H]
    H2 = H * H
    L = prm[I_L:I_L + 3]
    # @setup
    buf = cuda.local.array(CAP, np.int64)
    ws = 0  # _hits' x windows: CPU only
    n = rho.shape[0]
    for i in range(cuda.grid(1), n, cuda.gridsize(1)):
        # @i
'''


def as_kernel(src):
    """A template's `@njit(cache=True, parallel=True)` functions as `@cuda.jit` kernels: each
    `for i in prange(n):` becomes the grid-stride loop `for i in range(cuda.grid(1), n, cuda.gridsize(1)):`;
    the template's own `@njit(inline="always")` helpers (wall_face: arrays in, which the simulator cannot pass
    to an njit function) become device functions."""
    src = src.replace("@njit(cache=True, parallel=True)", "@cuda.jit(cache=CACHE)")
    src = src.replace('@njit(inline="always")', "@cuda.jit(device=True)")
    return re.sub(r"for (\w+) in prange\((.+)\):", r"for \1 in range(cuda.grid(1), \2, cuda.gridsize(1)):", src)


def gather_pass(name):
    """A gather pass of sph/passes/ (its PIECES) in the CUDA gather loop; its `cap` argument is unused
    (the neighbour buffer is a local array of CAP)."""
    pieces = importlib.import_module(f"sph.passes.{name}").PIECES
    doc = _indent('"""' + pieces["doc"].strip("\n") + '"""', "    ").lstrip()
    head = GATHER.replace("NAME", name).replace("ARGS", pieces["args"]).replace("DOC", doc)
    return expand(head, dict(pieces))


def source(scene, cap, cache=True):
    cfg = config(scene)
    need = models.passes(scene)
    parts = [header(cfg), "from numba import cuda", f"CAP, CACHE = {int(cap)}, {bool(cache)}"]
    parts += [f"\n# ---- sph/passes/{t}.py{as_kernel(_template(t))}" for t in CPU_TEMPLATES]
    text = (HERE / "step_template.py").read_text()
    parts.append("\n# ---- sph/cuda/step_template.py" + text[text.index("# ==== END CONFIG ====") + 22:])
    parts += [f"\n# ---- {p} (sph/cuda/scheme.py GATHER + sph/passes/{p}.py)\n{gather_pass(p)}\n"
              for p in GATHER_PASSES if p in need]
    return "\n".join(parts)


def build_device_step(scene, cap, cache=True):
    """The device step module of a scene (neighbour buffers of `cap`; `cache`: cuda.jit(cache=...))."""
    src = source(scene, cap, cache)
    h = hashlib.sha256((src + _solver_hash()).encode())
    h.update((HERE / "step_template.py").read_bytes())
    return load_source(src, h.hexdigest()[:16], "sph_cuda_step")
