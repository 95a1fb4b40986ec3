"""The health of a node as plain data (diagnostic_updater is not available from PyPI).

:class:`HealthStatus`: named statuses with a level (OK, WARN, ERROR, STALE), a message and
key/value details, plus fault counters. :class:`FaultHold`: a fault status stays WARN/ERROR for a
hold time after the last fault of its kind, then returns to OK (its count stays). Pure Python;
:class:`track_twin.nodes.common.DiagnosticsPublisher` publishes a HealthStatus on /diagnostics.
"""

from __future__ import annotations

import threading
from collections import Counter
from dataclasses import dataclass, field

OK, WARN, ERROR, STALE = 0, 1, 2, 3
LEVEL_NAMES = {OK: "OK", WARN: "WARN", ERROR: "ERROR", STALE: "STALE"}


@dataclass
class Status:
    name: str
    level: int = OK
    message: str = "ok"
    values: dict[str, str] = field(default_factory=dict)


class HealthStatus:
    """Thread-safe collection of statuses of one node, named ``<node>: <aspect>``."""

    def __init__(self, node_name: str, hardware_id: str = "track-twin"):
        self.node_name = node_name
        self.hardware_id = hardware_id
        self._lock = threading.Lock()
        self._status: dict[str, Status] = {}
        self.faults: Counter[str] = Counter()
        self._urgent = False

    def set(self, aspect: str, level: int, message: str, **values) -> None:
        with self._lock:
            name = f"{self.node_name}: {aspect}"
            old = self._status.get(name)
            self._status[name] = Status(name, level, message, {k: str(v) for k, v in values.items()})
            if level >= ERROR and (old is None or old.level < ERROR or old.message != message):
                self._urgent = True

    def has(self, aspect: str) -> bool:
        """Whether ``aspect`` has a status yet."""
        with self._lock:
            return f"{self.node_name}: {aspect}" in self._status

    def fault(self, kind: str, aspect: str, message: str, level: int = WARN, by: int = 1, **values) -> int:
        """Count ``by`` faults of ``kind`` and set ``aspect``'s status naming it; returns the count."""
        with self._lock:
            self.faults[kind] += by
            n = self.faults[kind]
        self.set(aspect, level, f"{message} ({kind} x{n})", **{f"count_{kind}": n}, **values)
        return n

    def snapshot(self) -> list[Status]:
        with self._lock:
            self._urgent = False
            return [Status(s.name, s.level, s.message, dict(s.values)) for s in self._status.values()]

    @property
    def urgent(self) -> bool:
        return self._urgent

    def worst(self) -> int:
        with self._lock:
            return max((s.level for s in self._status.values()), default=OK)


class FaultHold:
    """When each fault kind last happened; :meth:`release` turns the ones quiet for ``hold``
    seconds back to OK (``<node>: fault <kind>``, message ``no <kind> for <hold> s (<n> in total)``).
    ``clock``: seconds, monotonic (injectable for tests)."""

    def __init__(self, health: HealthStatus, hold: float, clock=None):
        import time

        self.health, self.hold = health, float(hold)
        self.clock = clock or time.monotonic
        self.last: dict[str, float] = {}

    def fault(self, kind: str, message: str, level: int = WARN, by: int = 1, **values) -> int:
        """Count ``by`` faults of ``kind`` and show it on the status ``fault <kind>``; returns the count."""
        self.last[kind] = self.clock()
        return self.health.fault(kind, f"fault {kind}", message, level=level, by=by, **values)

    def touch(self, kind: str) -> None:
        """The fault is still going on (e.g. a burst): hold it."""
        self.last[kind] = self.clock()

    def release(self, ongoing: frozenset[str] = frozenset()) -> None:
        now = self.clock()
        for kind, t_last in self.last.items():
            if now - t_last > self.hold and kind not in ongoing:
                n = self.health.faults[kind]
                self.health.set(f"fault {kind}", OK, f"no {kind} for {self.hold:g} s ({n} in total)",
                                **{f"count_{kind}": n})
