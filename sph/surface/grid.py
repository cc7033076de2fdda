"""Grid sizing and the memory guard shared by the surface extractors.

Before anything grid-sized is allocated, ``check_grid_bytes`` estimates the bytes that the
field, the classification arrays and the two HistoPyramids need and raises
``GridTooLargeError`` (a ``ValueError``) naming the grid size and the bytes.  The limit is
``max_bytes`` if given, else the environment variable ``SPH_SURFACE_MAX_BYTES``, else 80 % of
``MemAvailable`` in /proc/meminfo (8 GiB if that cannot be read).  ``alloc`` is the
huge-page-backed ``np.empty`` used for the extractor's large write-once arrays.
Hand-written rather than VTK because the HistoPyramid pipeline (Dyken et al. 2008) is the point
of this package.
"""
import mmap
import os

import numpy as np


class GridTooLargeError(ValueError):
    """The requested grid would not fit in memory (raised before allocating it)."""


def memory_limit_bytes(max_bytes=None):
    """Byte limit used by :func:`check_grid_bytes` (see module docstring)."""
    if max_bytes is not None:
        return int(max_bytes)
    env = os.environ.get("SPH_SURFACE_MAX_BYTES")
    if env:
        return int(float(env))
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(0.8 * int(line.split()[1]) * 1024)
    except OSError:
        pass
    return 8 << 30


def pipeline_bytes(shape, field_itemsize=4, include_field=True):
    """Estimated bytes for extracting a surface from a node grid of ``shape``.

    Per node: the field (if it still has to be allocated), uint8 case and uint8 edge mask,
    and about 4/7 * 4 bytes for each of the two int32 pyramids (levels >= 1).
    """
    n = float(np.prod(np.asarray(shape, dtype=np.float64)))
    per_node = 2.0 + 2 * 4.0 / 7.0 + (field_itemsize if include_field else 0)
    return int(n * per_node)


def check_grid_bytes(shape, field_itemsize=4, include_field=True, max_bytes=None):
    """Raise :class:`GridTooLargeError` if a grid of ``shape`` nodes would not fit."""
    need = pipeline_bytes(shape, field_itemsize, include_field)
    limit = memory_limit_bytes(max_bytes)
    n = float(np.prod(np.asarray(shape, dtype=np.float64)))
    if need > limit or n * 5 >= 2**31 - 1:
        dims = " x ".join(str(int(s)) for s in shape)
        why = ("more than the limit of %d bytes (%.3g GiB)" % (limit, limit / 2**30) if need > limit
               else "more than 2**31/5 cells (int32 triangle counts)")
        raise GridTooLargeError(
            "surface grid of %s nodes (%.3g nodes) needs about %d bytes (%.3g GiB), %s; "
            "use a larger spacing" % (dims, n, need, need / 2**30, why))
    return need


HUGE_MIN_BYTES = 1 << 20
_HUGE = 1 << 21


def alloc(shape, dtype):
    """``np.empty`` backed by transparent huge pages (``MADV_HUGEPAGE``) for arrays >= 1 MiB.

    The surface kernels write their outputs and the sign words once, so first-touch page faults
    are a large part of their cost (several us per 4 KiB page on small VMs); 2 MiB pages remove
    most of them.  The mapping is padded so that the array starts on a 2 MiB boundary (THP
    needs aligned extents).  Falls back to ``np.empty`` where ``madvise`` is unavailable.
    """
    dtype = np.dtype(dtype)
    n = int(np.prod(shape)) * dtype.itemsize
    if n < HUGE_MIN_BYTES or not hasattr(mmap, "MADV_HUGEPAGE"):
        return np.empty(shape, dtype=dtype)
    try:
        m = mmap.mmap(-1, n + _HUGE, flags=mmap.MAP_PRIVATE | mmap.MAP_ANONYMOUS)
        m.madvise(mmap.MADV_HUGEPAGE)
    except (OSError, ValueError, AttributeError):
        return np.empty(shape, dtype=dtype)
    raw = np.frombuffer(m, dtype=np.uint8)
    start = (-raw.ctypes.data) % _HUGE
    return raw[start:start + n].view(dtype).reshape(shape)
