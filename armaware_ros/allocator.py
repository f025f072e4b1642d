"""glibc's malloc told to keep freed tensor memory in the process instead of handing it back.

A 1000-candidate request allocates and frees tensors of megabytes at every operation (the start
noise choice's 8000 x 256 activations are 8 MB each). By default glibc serves a block that large
from a fresh mmap and unmaps it on free, or trims the top of the heap, so every new tensor touches
its pages again as page faults: about 20,000 per network call of the choice, over a third of its time
on the target CPU (docs/results.md, "Thirtieth session"). With M_MMAP_THRESHOLD at glibc's maximum
(32 MB) and M_TRIM_THRESHOLD at 256 MB the blocks stay on the heap and are reused. The cost is up
to 256 MB of freed memory the process keeps mapped.

The MALLOC_MMAP_THRESHOLD_ / MALLOC_TRIM_THRESHOLD_ environment variables set the same before the
process starts; where either is set, it is left as the user chose. Elsewhere than glibc (or where
libc cannot be loaded) nothing is changed.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os

M_TRIM_THRESHOLD = -1  # mallopt parameters, <malloc.h>
M_MMAP_THRESHOLD = -3
MMAP_THRESHOLD_BYTES = 32 << 20  # glibc's largest (HEAP_MAX_SIZE / 2 on 64-bit)
TRIM_THRESHOLD_BYTES = 256 << 20
USER_VARIABLES = ("MALLOC_MMAP_THRESHOLD_", "MALLOC_TRIM_THRESHOLD_")


def keep_freed_memory() -> bool:
    """Sets both thresholds for this process; returns whether glibc took them (False where the
    user's environment sets either, or off glibc)."""
    if any(name in os.environ for name in USER_VARIABLES):
        return False
    name = ctypes.util.find_library("c")
    try:
        libc = ctypes.CDLL(name)
        mallopt = libc.mallopt
    except (OSError, TypeError, AttributeError):
        return False
    mallopt.argtypes, mallopt.restype = [ctypes.c_int, ctypes.c_int], ctypes.c_int
    return bool(mallopt(M_MMAP_THRESHOLD, MMAP_THRESHOLD_BYTES)) and bool(mallopt(M_TRIM_THRESHOLD,
                                                                                  TRIM_THRESHOLD_BYTES))
