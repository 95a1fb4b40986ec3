"""Give the heap that a drained backlog freed back to the operating system.

A suite process's native heap grows while a DDS history fills (a lagging peer: the recorder on a
loaded host, a stalled subscriber) and the payloads are freed when it drains
(:mod:`track_twin.dds`). glibc keeps freed memory in the process (``malloc_trim`` happens by
itself only at the top of the heap), so the process's resident size would stay at its largest
backlog for the rest of the run: measured, a recorder stalled 2 s then 3 s held 24 MB of free heap
(+27 % RSS) to the end. :class:`HeapTrim`, called once a second, calls ``malloc_trim(0)`` (which
returns every free page, not only the top) when a backlog's worth of heap (``min_growth``) was
freed since its last trim, or the resident size grew by that much and that much is free:
~0.5-2 ms of one thread, only after a backlog, not in steady state. Without glibc (musl, another OS) it does nothing.
"""

from __future__ import annotations

import ctypes
import ctypes.util

MIN_GROWTH = 4 << 20  # bytes


class _MallInfo2(ctypes.Structure):
    _fields_ = [(n, ctypes.c_size_t) for n in ("arena", "ordblks", "smblks", "hblks", "hblkhd", "usmblks",
                                               "fsmblks", "uordblks", "fordblks", "keepcost")]


def _glibc():
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        libc.mallinfo2.restype = _MallInfo2
        libc.malloc_trim.argtypes = [ctypes.c_size_t]
        return libc
    except (OSError, AttributeError):  # not glibc >= 2.33
        return None


def resident_bytes(pid: int | str = "self") -> int | None:
    """The resident set size (VmRSS) of process ``pid`` (default this one), or None where /proc or
    the process is not there."""
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return None


class HeapTrim:
    """Call once in a while (a 1 s timer). Trims when at least ``min_growth`` bytes of heap were
    freed since the least free heap seen after the last trim (a backlog drained; before the first
    trim: when that much is free at all), or when the
    resident size grew ``min_growth`` since the last trim and at least that much of the heap is
    free. ``trims`` counts the trims, ``released`` the resident bytes they gave back."""

    def __init__(self, min_growth: int = MIN_GROWTH) -> None:
        self.min_growth = int(min_growth)
        self._libc = _glibc()
        self.trims = 0
        self.released = 0
        self._base = resident_bytes()
        self._low = 0  # the least free heap seen since the last trim; 0 before the first, so free heap
        # left by the start-up (imports, a first burst) is given back at the first call too

    @property
    def available(self) -> bool:
        return self._libc is not None and self._base is not None

    def free_heap(self) -> int:
        """Bytes of free memory the heap holds (glibc's ``mallinfo2().fordblks``), 0 without glibc."""
        return int(self._libc.mallinfo2().fordblks) if self._libc is not None else 0

    def due(self, rss: int, free: int) -> bool:
        """Whether a trim is due at resident size ``rss`` and free heap ``free`` (bytes)."""
        self._low = min(self._low, free)
        return free - self._low >= self.min_growth or (rss - self._base >= self.min_growth
                                                       and free >= self.min_growth)

    def __call__(self) -> int:
        """Trim if due; the resident bytes given back (0 if not due or not available)."""
        if not self.available:
            return 0
        rss = resident_bytes()
        if rss is None or not self.due(rss, self.free_heap()):
            return 0
        self._libc.malloc_trim(0)
        after = resident_bytes() or rss
        self.trims += 1
        self.released += max(0, rss - after)
        self._base, self._low = after, self.free_heap()
        return max(0, rss - after)
