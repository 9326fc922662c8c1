"""Process-level settings for speed, applied by entry points (the CLI, recipes, benchmarks), never on import.

:func:`tune_allocator` raises glibc's mmap and trim thresholds, so the multi-megabyte temporaries of the
spectrogram and the FFT convolution are reused from the heap instead of being mapped, page-faulted and
returned to the system on every call: measured here, 20% more env steps/s with audio and spectrogram
(the same as running with ``MALLOC_MMAP_THRESHOLD_`` and ``MALLOC_TRIM_THRESHOLD_`` set). It does nothing
where glibc is not the allocator. :data:`WORKERS` is the default count of processes run side by side.
"""

from __future__ import annotations

import ctypes
import ctypes.util

#: Processes the user-facing commands run side by side by default (``ksaven quickstart``'s training and
#: evaluation, ``ksaven evaluate``'s runs; :mod:`ksaven.workers`): a laptop's two cores, one torch thread each.
WORKERS = 2

_M_TRIM_THRESHOLD, _M_MMAP_THRESHOLD = -1, -3
_THRESHOLD = 1 << 30  # bytes


def tune_allocator() -> bool:
    """Raise glibc's malloc thresholds for this process; True if it was applied."""
    name = ctypes.util.find_library("c")
    try:
        libc = ctypes.CDLL(name) if name else None
        mallopt = getattr(libc, "mallopt", None)
    except OSError:
        return False
    if mallopt is None:
        return False
    return bool(mallopt(_M_MMAP_THRESHOLD, _THRESHOLD)) and bool(mallopt(_M_TRIM_THRESHOLD, _THRESHOLD))
