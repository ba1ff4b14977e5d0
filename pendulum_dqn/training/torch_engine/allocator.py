"""Keep freed memory in the process instead of handing it back to the OS on every free.

glibc serves every allocation above 128 KiB with a fresh mmap and returns it with munmap
on free. An update of the torch engine allocates dozens of (R, 128, 64) float32 temporaries (1.3 MB at
R = 40), so each one costs hundreds of page faults when it is first touched. Raising the
mmap and trim thresholds lets glibc reuse the same pages from update to update (the torch
engine's cases of benchmarks/bench_trainer.py run with it). Elsewhere (not glibc) this does nothing.
"""

from __future__ import annotations

import ctypes
import ctypes.util

M_TRIM_THRESHOLD = -1
M_MMAP_THRESHOLD = -3
THRESHOLD_BYTES = 1 << 30

_done = False


def keep_freed_memory() -> bool:
    """Raise glibc's mmap and trim thresholds once per process; False where there is no glibc."""
    global _done
    if _done:
        return True
    name = ctypes.util.find_library("c")
    try:
        libc = ctypes.CDLL(name)
        mallopt = libc.mallopt
    except (OSError, AttributeError, TypeError):
        return False
    _done = bool(mallopt(M_MMAP_THRESHOLD, THRESHOLD_BYTES)) and bool(mallopt(M_TRIM_THRESHOLD, THRESHOLD_BYTES))
    return _done
