"""Decimation for the browser without losing peaks: time-binned min/max, and peak tracking.

Pure numpy, no ROS. The input is 1 kHz (or more) of samples of ``Q`` quantities at ``N`` entries
(the dashboard uses Q = 4: von Mises, s1, s2, s3 at every monitored (link, element)); the browser
gets one point per bin of ``bin_width`` seconds of sim time. Each bin keeps the minimum and the
maximum of every quantity over the samples that fell in it, so the largest magnitude of a burst
shorter than a bin survives decimation (:func:`extreme_signed` picks it with its sign).
"""

from __future__ import annotations

import math

import numpy as np


def extreme_signed(mins: np.ndarray, maxs: np.ndarray) -> np.ndarray:
    """Per element, the one of (min, max) with the larger magnitude, sign kept (max on ties).

    Plotting this per bin keeps every peak's magnitude: a bin's largest |value| is either its
    max or its min."""
    mins, maxs = np.asarray(mins), np.asarray(maxs)
    return np.where(np.abs(maxs) >= np.abs(mins), maxs, mins)


def minmax_bins(t: np.ndarray, v: np.ndarray, bin_width: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Batch reference of :class:`BinnedHistory`: bin starts, min and max of ``v`` per bin of
    ``floor(t / bin_width)``, for the non-empty bins in order. ``v`` has shape (len(t), ...)."""
    t, v = np.asarray(t, dtype=float), np.asarray(v, dtype=float)
    keys = np.floor(t / bin_width).astype(np.int64)
    uniq = np.unique(keys)
    order = np.argsort(keys, kind="stable")
    vs, ks = v[order], keys[order]
    bounds = np.searchsorted(ks, uniq, side="left")
    mn = np.minimum.reduceat(vs, bounds, axis=0)
    mx = np.maximum.reduceat(vs, bounds, axis=0)
    return uniq * bin_width, mn, mx


class BinnedHistory:
    """A ring of closed time bins holding min and max of ``shape`` values per bin.

    ``add(t, values)`` folds one sample into the open bin ``floor(t / bin_width)``; a sample of a
    later bin closes the open one (it gets the next sequence number ``seq``). Samples must come in
    non-decreasing time; a sample earlier than the open bin's start raises ``ValueError`` (the
    caller decides: a replay restarted, so :meth:`reset`). Closed bins are kept for the last
    ``capacity`` bins; :meth:`since` returns those newer than a client's last seen ``seq``.
    """

    def __init__(self, shape: tuple[int, ...], bin_width: float, capacity: int):
        if not (bin_width > 0 and math.isfinite(bin_width)):
            raise ValueError(f"bin_width must be > 0, got {bin_width}")
        if capacity < 1:
            raise ValueError(f"capacity must be >= 1, got {capacity}")
        self.shape = tuple(shape)
        self.bin_width = float(bin_width)
        self.capacity = int(capacity)
        self._t = np.zeros(self.capacity)
        self._min = np.zeros((self.capacity, *self.shape))
        self._max = np.zeros((self.capacity, *self.shape))
        self._open_key: int | None = None
        self._open_min = np.zeros(self.shape)
        self._open_max = np.zeros(self.shape)
        self.seq = 0  # sequence number of the newest closed bin (0: none yet)
        self._first_seq = 1
        self.samples = 0

    def reset(self) -> None:
        """Forget every bin (sequence numbers keep counting, so clients notice nothing odd)."""
        self._open_key = None
        self._first_seq = self.seq + 1
        self.samples = 0

    @property
    def first_seq(self) -> int:
        """Sequence number of the oldest closed bin still held (> seq when none)."""
        return max(self._first_seq, self.seq - self.capacity + 1)

    def add(self, t: float, values: np.ndarray) -> None:
        key = math.floor(t / self.bin_width)
        if self._open_key is None:
            self._open_key = key
            self._open_min[...] = values
            self._open_max[...] = values
        elif key == self._open_key:
            np.minimum(self._open_min, values, out=self._open_min)
            np.maximum(self._open_max, values, out=self._open_max)
        elif key > self._open_key:
            self._close()
            self._open_key = key
            self._open_min[...] = values
            self._open_max[...] = values
        else:
            raise ValueError(f"sample at t={t} s is before the open bin starting at "
                             f"{self._open_key * self.bin_width} s")
        self.samples += 1

    def _close(self) -> None:
        self.seq += 1
        i = self.seq % self.capacity
        self._t[i] = self._open_key * self.bin_width
        self._min[i] = self._open_min
        self._max[i] = self._open_max

    def since(self, seq: int, index=()) -> tuple[int, np.ndarray, np.ndarray, np.ndarray]:
        """Closed bins with sequence number > ``seq`` (all held ones if older than the ring):
        (newest seq, bin start times, mins, maxs), the value arrays indexed by ``index`` after
        the bin axis (e.g. ``(slice(None), 5)`` for every quantity of entry 5)."""
        lo = max(seq + 1, self.first_seq)
        if lo > self.seq:
            empty = np.zeros((0, *np.zeros(self.shape)[index].shape))
            return self.seq, np.zeros(0), empty, empty.copy()
        idx = np.arange(lo, self.seq + 1) % self.capacity
        sel = (idx, *index) if isinstance(index, tuple) else (idx, index)
        return self.seq, self._t[idx].copy(), self._min[sel].copy(), self._max[sel].copy()


class PeakTracker:
    """Largest value so far per entry and the time it happened (NaN samples are ignored)."""

    def __init__(self, n: int):
        self.peak = np.full(n, -np.inf)
        self.t_peak = np.full(n, np.nan)

    def reset(self) -> None:
        self.peak[:] = -np.inf
        self.t_peak[:] = np.nan

    def update(self, values: np.ndarray, t: float) -> np.ndarray:
        """Fold one sample in; returns the mask of entries whose peak rose."""
        v = np.asarray(values, dtype=float)
        rose = v > self.peak  # NaN compares False
        self.peak[rose] = v[rose]
        self.t_peak[rose] = t
        return rose

    def value(self) -> np.ndarray:
        """Peaks with entries never seen as NaN (not -inf, JSON has no infinities)."""
        return np.where(np.isfinite(self.peak), self.peak, np.nan)


class RecentMax:
    """Maximum of a stream over the last ``window`` seconds (of the stream's own time), kept as
    one maximum per ``bucket`` seconds: O(window / bucket) memory whatever the input rate.
    Used for the colour scale, so one old spike does not wash out the colours for ever."""

    def __init__(self, window: float = 10.0, bucket: float = 1.0):
        self.window, self.bucket = float(window), float(bucket)
        self._b: dict[int, float] = {}

    def reset(self) -> None:
        self._b.clear()

    def update(self, value: float, t: float) -> None:
        if not math.isfinite(value):
            return
        k = math.floor(t / self.bucket)
        if value > self._b.get(k, -math.inf):
            self._b[k] = value
        if len(self._b) > self.window / self.bucket + 2:
            oldest = k - math.ceil(self.window / self.bucket)
            for key in [key for key in self._b if key < oldest]:
                del self._b[key]

    def value(self, t: float) -> float:
        """Max over the buckets within ``window`` of ``t`` (NaN if none)."""
        lo = math.floor((t - self.window) / self.bucket)
        vals = [v for k, v in self._b.items() if k >= lo]
        return max(vals) if vals else math.nan
