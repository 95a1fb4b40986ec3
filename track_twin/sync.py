"""Exact pairing of the messages of one instant by ``step`` (message_filters is not available).

The simulation publishes BodyStates, ContactForces and JointForces of one instant with the same
``step``. :class:`StepSync` collects them per step and releases a step as soon as every topic of it
has arrived, in increasing step order. It is pure Python (no rclpy) and counts every anomaly, so
the stress node can report them on /diagnostics:

* ``duplicate``: a topic delivered the same step twice (the second copy is dropped);
* ``late``: a message for a step older than the last released one (dropped: it can no longer be used
  in order);
* ``incomplete``: a step that was overtaken by a newer complete step before all its topics arrived
  (its partial set is dropped: with reliable in-order topics this means a message was lost);
* ``overflow``: more than ``max_pending`` steps waiting (the oldest is dropped).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from typing import Any


class StepSync:
    """Pair messages of ``topics`` by step. ``add`` returns the steps it completes, oldest first,
    as ``(step, {topic: message})``."""

    def __init__(self, topics: Sequence[str], max_pending: int = 1000):
        if not topics:
            raise ValueError("StepSync needs at least one topic")
        self.topics = tuple(topics)
        self.max_pending = int(max_pending)
        self._pending: dict[int, dict[str, Any]] = {}
        self.last_released: int | None = None
        self.counts: Counter[str] = Counter()

    def add(self, topic: str, step: int, msg: Any) -> list[tuple[int, dict[str, Any]]]:
        if topic not in self.topics:
            raise KeyError(f"StepSync does not pair '{topic}'")
        step = int(step)
        if self.last_released is not None and step <= self.last_released:
            self.counts["late" if step < self.last_released else "duplicate"] += 1
            return []
        entry = self._pending.setdefault(step, {})
        if topic in entry:
            self.counts["duplicate"] += 1
            return []
        entry[topic] = msg
        if len(self._pending) > self.max_pending:
            oldest = min(self._pending)
            del self._pending[oldest]
            self.counts["overflow"] += 1
        if len(entry) < len(self.topics):
            return []
        # step complete: everything older that is still pending can never be completed in order
        out = []
        for s in sorted(k for k in self._pending if k < step):
            del self._pending[s]
            self.counts["incomplete"] += 1
        out.append((step, self._pending.pop(step)))
        self.last_released = step
        self.counts["released"] += 1
        return out

    @property
    def pending(self) -> int:
        """Steps waiting for a missing topic (a backlog measure)."""
        return len(self._pending)

    def reset(self) -> None:
        self._pending.clear()
        self.last_released = None
