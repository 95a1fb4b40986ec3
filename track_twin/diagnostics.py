"""A small diagnostics publisher (diagnostic_updater is not available from PyPI).

:class:`HealthStatus` is pure Python: named statuses with a level (OK, WARN, ERROR, STALE), a
message and key/value details, plus fault counters. :class:`DiagnosticsPublisher` publishes it as a
``diagnostic_msgs/DiagnosticArray`` on ``/diagnostics`` every ``period`` seconds and at once when a
status turns to ERROR, so a fault is never only in a log. Its timers run on the steady wall clock,
also in nodes with ``use_sim_time``. The header stamp is the node's ROS time (sim time there).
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


class DiagnosticsPublisher:
    """Publishes a :class:`HealthStatus` on /diagnostics from a node's timer."""

    def __init__(self, node, health: HealthStatus, period: float = 1.0):
        from diagnostic_msgs.msg import DiagnosticArray

        from track_twin.topics import qos_profile

        self.node = node
        self.health = health
        self._pub = node.create_publisher(DiagnosticArray, "/diagnostics", qos_profile("/diagnostics"))
        from rclpy.clock import Clock, ClockType

        # wall-clock (steady) timers even under use_sim_time: a paused or stalled twin must still
        # report its health
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._timer = node.create_timer(period, self.publish, clock=steady)
        self._urgent_timer = node.create_timer(0.05, self._publish_if_urgent, clock=steady)

    def _publish_if_urgent(self) -> None:
        if self.health.urgent:
            self.publish()

    def publish(self, stamp=None) -> None:
        from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

        msg = DiagnosticArray()
        msg.header.stamp = stamp if stamp is not None else self.node.get_clock().now().to_msg()
        for s in self.health.snapshot():
            st = DiagnosticStatus(level=bytes([s.level]), name=s.name, message=s.message,
                                  hardware_id=self.health.hardware_id)
            st.values = [KeyValue(key=k, value=v) for k, v in s.values.items()]
            msg.status.append(st)
        self._pub.publish(msg)
