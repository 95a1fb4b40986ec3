"""The suite's topic table: the topics ``track-record`` records by default, their types and the
QoS the bag layer assumes their publishers offer (the live nodes and ``track-twin simulate`` should
use :func:`qos_for` so live and batch bags carry the same profiles).

QoS choices (documented in the report): every state topic is reliable, volatile, keep_last with a
deep history (1000: ~1 s at 1 kHz, so a subscriber that stalls briefly loses nothing); ``/clock``
is reliable keep_last 10 (rclpy's time source subscribes best effort, which matches either);
``/track/markers`` is reliable keep_last 10 (throttled, large); ``/diagnostics`` reliable
keep_last 100; the input ``/track/cmd_sprocket_speed`` reliable keep_last 10.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from track_twin.bag import qos


@dataclass(frozen=True)
class TopicSpec:
    """A suite topic: name, ``pkg/msg/Type``, publisher QoS profile dict (rosbag2 form)."""

    name: str
    type_name: str
    qos: dict = field(default_factory=qos.profile, compare=False)


def _state(name: str, type_name: str) -> TopicSpec:
    return TopicSpec(name, type_name, qos.profile(depth=1000))


SUITE_TOPICS: dict[str, TopicSpec] = {t.name: t for t in (
    TopicSpec("/clock", "rosgraph_msgs/msg/Clock", qos.profile(depth=10)),
    _state("/track/body_states", "track_msgs/msg/BodyStates"),
    _state("/track/contacts", "track_msgs/msg/ContactForces"),
    _state("/track/joint_forces", "track_msgs/msg/JointForces"),
    _state("/joint_states", "sensor_msgs/msg/JointState"),
    TopicSpec("/track/markers", "visualization_msgs/msg/MarkerArray", qos.profile(depth=10)),
    _state("/track/link_stress", "track_msgs/msg/LinkStress"),
    TopicSpec("/diagnostics", "diagnostic_msgs/msg/DiagnosticArray", qos.profile(depth=100)),
    TopicSpec("/track/cmd_sprocket_speed", "std_msgs/msg/Float64", qos.profile(depth=10)),
)}


def qos_for(topic: str) -> dict:
    """The suite's publisher QoS profile dict of a topic (a copy); KeyError for other topics."""
    return dict(SUITE_TOPICS[topic].qos)
