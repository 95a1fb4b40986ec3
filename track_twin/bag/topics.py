"""The suite's topic table: the topics ``track-record`` records by default, their types and the
QoS the bag layer assumes their publishers offer (the live nodes and ``track-twin simulate`` should
use :func:`qos_for` so live and batch bags carry the same profiles).

QoS choices: every topic is reliable and volatile. The state topics and ``/clock`` keep_last 1000
(1 s at 1 kHz); ``/track/markers`` and ``/diagnostics`` keep_last 100; the input
``/track/cmd_sprocket_speed`` keep_last 10. rclpy's time source subscribes to /clock best effort,
which a reliable publisher matches.

Why so deep: a reliable writer can only resend a sample while it is still in its history. Fast DDS
(default profile) announces what it has with a heartbeat every 3 s, and its shared-memory
transport drops samples under bursts; with keep_last 10 at 1 kHz a dropped /clock sample was
overwritten before it could be resent (measured: 8 of 5000 lost). Depth 1000 covers 1 s; for
lossless recording at 1 kHz also shorten the writer heartbeat
(:func:`track_twin.dds.use_short_heartbeat`, 20 ms), as every suite process does.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from track_twin.bag import qos
from track_twin.topics import TOPICS


@dataclass(frozen=True)
class TopicSpec:
    """A suite topic: name, ``pkg/msg/Type``, publisher QoS profile dict (rosbag2 form)."""

    name: str
    type_name: str
    qos: dict = field(default_factory=qos.profile, compare=False)


SUITE_TOPICS: dict[str, TopicSpec] = {
    t.name: TopicSpec(t.name, t.type_name, qos.profile(depth=t.depth,
                                                       reliability="reliable" if t.reliable else "best_effort"))
    for t in TOPICS
}
"""Built from the one topic table, :data:`track_twin.topics.TOPICS` (names, types, depths)."""


def qos_for(topic: str) -> dict:
    """The suite's publisher QoS profile dict of a topic (a copy); KeyError for other topics."""
    return dict(SUITE_TOPICS[topic].qos)


def offered_qos_for(topic: str) -> dict:
    """The suite publisher's profile as a live recorder stores it (what discovery reports), so a
    bag written by the batch path carries the same ``offered_qos_profiles`` as a live one."""
    return qos.as_offered(SUITE_TOPICS[topic].qos)
