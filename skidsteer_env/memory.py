"""Memory of this process: its resident and peak memory (RSS, VmHWM) and giving the C heap's
free pages back to the system.

RSS is read from ``/proc/self/status`` (Linux), else from psutil when it is installed.
"""

from __future__ import annotations

import functools
from typing import Any


def _status_mb(field: str) -> float | None:
    """A memory line of /proc/self/status (``VmRSS``, ``VmHWM``) in MB, or None off Linux."""
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith(field + ":"):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        return None
    return None


def rss_mb() -> float:
    """Resident memory of this process, MB."""
    value = _status_mb("VmRSS")
    if value is not None:
        return value
    try:
        import psutil
    except ImportError:
        raise RuntimeError("measuring memory needs Linux's /proc or psutil installed") from None
    return psutil.Process().memory_info().rss / 2**20


def peak_mb() -> float | None:
    """Peak resident memory of this process (VmHWM), MB, or None where unknown."""
    return _status_mb("VmHWM")


def trim_heap() -> None:
    """Give the C heap's free memory back to the system (glibc ``malloc_trim``; elsewhere
    nothing). glibc raises its mmap threshold after large arrays are freed, so the next
    procedural course's arrays come from the heap, whose freed pages stay resident between
    PyBullet's small blocks: RSS grew ~0.4 MB a reset with no live object behind it (and not
    at all with ``MALLOC_TRIM_THRESHOLD_=0``). Costs ~1 ms."""
    libc = _libc()
    if libc is not None:
        libc.malloc_trim(0)


@functools.lru_cache(maxsize=1)
def _libc() -> Any:
    """glibc, when this process runs on it (it has ``malloc_trim``), else None."""
    import ctypes
    import ctypes.util

    name = ctypes.util.find_library("c")
    try:
        libc = ctypes.CDLL(name) if name else None
    except OSError:
        return None
    return libc if libc is not None and hasattr(libc, "malloc_trim") else None
