"""Alarms shown on the page: statuses from /diagnostics at WARN, ERROR or STALE, and a link's von
Mises stress above a configured fraction of the yield strength. Pure Python + numpy, no ROS.

Stress alarms are evaluated on every input sample (not on the decimated frames), and an alarm
stays listed for ``hold`` seconds of wall time after the stress fell back, so a 1 ms spike at
1 kHz is seen on a 25 Hz page.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

OK, WARN, ERROR, STALE = 0, 1, 2, 3
LEVEL_NAMES = {OK: "OK", WARN: "WARN", ERROR: "ERROR", STALE: "STALE"}


@dataclass(frozen=True)
class Alarm:
    source: str  # "diagnostics" or "stress"
    level: int
    name: str
    message: str
    since: float  # wall time (s) the alarm was first raised
    active: bool = True  # False: condition gone, still shown during the hold time

    def as_dict(self, now: float) -> dict:
        return {"source": self.source, "level": LEVEL_NAMES.get(self.level, str(self.level)), "name": self.name,
                "message": self.message, "age": round(now - self.since, 2), "active": self.active}


def exceeding(vm_pa, threshold_pa: float) -> np.ndarray:
    """Mask of the entries whose von Mises stress is above the threshold (NaN never is)."""
    v = np.asarray(vm_pa, dtype=float)
    return v > threshold_pa


class StressAlarms:
    """Per link: raised when its von Mises stress exceeds ``fraction * yield_pa`` (WARN; ERROR at
    or above the yield strength), cleared ``hold`` seconds after it last exceeded."""

    def __init__(self, yield_pa: float, fraction: float, hold: float = 3.0):
        if not (yield_pa > 0 and 0 < fraction <= 1):
            raise ValueError(f"need yield_pa > 0 and 0 < fraction <= 1, got {yield_pa}, {fraction}")
        self.yield_pa = float(yield_pa)
        self.fraction = float(fraction)
        self.threshold = self.fraction * self.yield_pa
        self.hold = float(hold)
        self._since: dict[int, float] = {}  # link -> wall time raised
        self._last: dict[int, float] = {}  # link -> wall time last above
        self._worst: dict[int, tuple[float, float]] = {}  # link -> (vm Pa, sim time) of the episode
        self._active: set[int] = set()
        self.count = 0  # episodes raised since start

    def reset(self) -> None:
        self._since.clear()
        self._last.clear()
        self._worst.clear()
        self._active.clear()

    def update(self, link_ids, vm_pa, t_sim: float, now: float) -> None:
        """Fold one sample: ``vm_pa`` per entry, ``link_ids`` the link of each entry."""
        vm = np.asarray(vm_pa, dtype=float)
        over = exceeding(vm, self.threshold)
        active = set()
        if over.any():
            links = np.asarray(link_ids)[over]
            for link, v in zip(links.tolist(), vm[over].tolist()):
                active.add(link)
                if link not in self._since or now - self._last[link] > self.hold:
                    self._since[link] = now
                    self._worst[link] = (v, t_sim)
                    self.count += 1
                elif v > self._worst[link][0]:
                    self._worst[link] = (v, t_sim)
                self._last[link] = now
        self._active = active

    def alarms(self, now: float) -> list[Alarm]:
        out = []
        for link in sorted(self._since):
            if now - self._last[link] > self.hold:
                continue
            v, t = self._worst[link]
            level = ERROR if v >= self.yield_pa else WARN
            out.append(Alarm("stress", level, f"link {link}",
                             f"von Mises {v / 1e6:.1f} MPa at t={t:.3f} s > {self.fraction:.0%} of yield "
                             f"({self.threshold / 1e6:.0f} MPa)", self._since[link], link in self._active))
        return out


class DiagnosticAlarms:
    """The latest status per name from /diagnostics; an alarm while its level is not OK.
    Statuses whose name starts with one of ``ignore_prefixes`` (the dashboard's own) are skipped."""

    def __init__(self, ignore_prefixes: tuple[str, ...] = ()):
        self.ignore_prefixes = tuple(ignore_prefixes)
        self._status: dict[str, tuple[int, str, float]] = {}  # name -> (level, message, since)

    def reset(self) -> None:
        self._status.clear()

    def update(self, statuses, now: float) -> None:
        """``statuses``: iterable of (level, name, message)."""
        for level, name, message in statuses:
            if name.startswith(self.ignore_prefixes):
                continue
            old = self._status.get(name)
            since = old[2] if old is not None and old[0] == level and level != OK else now
            self._status[name] = (int(level), message, since)

    def alarms(self, now: float) -> list[Alarm]:
        out = [Alarm("diagnostics", lvl, name, msg, since)
               for name, (lvl, msg, since) in self._status.items() if lvl != OK]
        return sorted(out, key=lambda a: (-a.level, a.name))

    def names(self) -> list[str]:
        return sorted(self._status)
