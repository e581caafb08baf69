"""Keep glibc's heap mapped between training steps (:func:`keep_heap`).

A forward pass of the rotated FCNs allocates and frees tens of megabytes. glibc's malloc by
default hands the freed top of its heap back to the kernel, and the next pass faults the same pages
in again, zeroed: about 80 000 page faults a second in a fast-profile training process, a third of
its CPU time spent in the kernel (``benchmarks/bench_iteration.py`` under ``perf stat -e page-faults``).
"""

from __future__ import annotations

import ctypes
import os
import platform

__all__ = ["MALLOC_ENV", "keep_heap"]

M_TRIM_THRESHOLD, M_TOP_PAD, M_MMAP_THRESHOLD = -1, -2, -3  # glibc's mallopt parameters
SETTINGS = (
    (M_TRIM_THRESHOLD, 1 << 30),  # bytes of free heap top kept before any is handed back
    (M_TOP_PAD, 256 << 20),  # bytes added to each heap extension (address space; pages fault in when used)
    (M_MMAP_THRESHOLD, 32 << 20),  # glibc's largest: smaller blocks come from the heap, not from fresh maps
)
MALLOC_ENV = ("MALLOC_TRIM_THRESHOLD_", "MALLOC_TOP_PAD_", "MALLOC_MMAP_THRESHOLD_", "MALLOC_ARENA_MAX")
_done: bool | None = None


def keep_heap() -> bool:
    """Set glibc's malloc in this process so that freed memory (up to 1 GiB) stays mapped for the
    next allocation, once per process. Changes no result, only time (and up to 1 GiB of memory held).

    :return: True where it is set; False where the C library is not glibc, or where the user set
        glibc's ``MALLOC_*`` environment variables (their choice stands), and nothing changed.
    """
    global _done
    if _done is None:
        _done = _set_mallopt()
    return _done


def _set_mallopt() -> bool:
    if platform.system() != "Linux" or platform.libc_ver()[0] != "glibc" or any(name in os.environ for name in MALLOC_ENV):
        return False
    try:
        mallopt = ctypes.CDLL(None).mallopt
    except (OSError, AttributeError):
        return False
    mallopt.argtypes, mallopt.restype = (ctypes.c_int, ctypes.c_int), ctypes.c_int
    return all(mallopt(parameter, value) == 1 for parameter, value in SETTINGS)
