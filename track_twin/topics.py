"""The suite's topic contract in one table: name, message type, QoS, publisher.

Plain data (importable without rclpy): the nodes, the recorder, the replay tool, the batch
``simulate`` path and the bag's ``offered_qos_profiles`` metadata all read this table, so a topic's
QoS is stated once. :func:`qos_profile` turns an entry into an ``rclpy.qos.QoSProfile``.

QoS choices (all volatile durability, keep-last history):

* state streams (``/track/body_states``, ``/track/contacts``, ``/track/joint_forces``,
  ``/track/link_stress``): reliable, depth 200 — the stress node and the recorder must lose nothing;
  200 samples absorb 0.2-0.4 s of a stalled subscriber at 500-1000 Hz.
* ``/clock``: reliable, depth 10; compatible with rclpy's best-effort clock subscription.
* ``/joint_states``, ``/diagnostics``, ``/track/cmd_sprocket_speed``: reliable, depth 10 (the ROS
  defaults for these topics).
* ``/track/markers``: reliable, depth 2, throttled by the publisher (RViz-style consumers want the latest).
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Topic:
    name: str
    type_name: str  # pkg/msg/Type
    reliable: bool = True
    depth: int = 10
    publisher: str = ""
    doc: str = ""


STATE_DEPTH = 200

TOPICS: tuple[Topic, ...] = (
    Topic("/clock", "rosgraph_msgs/msg/Clock", True, 10, "sim", "sim time"),
    Topic("/track/body_states", "track_msgs/msg/BodyStates", True, STATE_DEPTH, "sim",
          "planar state of all 54 bodies"),
    Topic("/track/contacts", "track_msgs/msg/ContactForces", True, STATE_DEPTH, "sim", "active contact points"),
    Topic("/track/joint_forces", "track_msgs/msg/JointForces", True, STATE_DEPTH, "sim",
          "revolute joint reactions"),
    Topic("/joint_states", "sensor_msgs/msg/JointState", True, 10, "sim",
          "wheel and pin relative angles and rates"),
    Topic("/track/markers", "visualization_msgs/msg/MarkerArray", True, 2, "sim", "links, wheels, ground, contacts"),
    Topic("/track/link_stress", "track_msgs/msg/LinkStress", True, STATE_DEPTH, "stress",
          "stresses at monitored elements"),
    Topic("/diagnostics", "diagnostic_msgs/msg/DiagnosticArray", True, 10, "every node", "health"),
    Topic("/track/cmd_sprocket_speed", "std_msgs/msg/Float64", True, 10, "external", "sprocket speed command, rad/s"),
)

BY_NAME = {t.name: t for t in TOPICS}

STATE_TOPICS = ("/track/body_states", "/track/contacts", "/track/joint_forces")
"""The three streams the stress node pairs by ``step``."""


def topic(name: str) -> Topic:
    try:
        return BY_NAME[name]
    except KeyError:
        raise KeyError(f"'{name}' is not a suite topic (known: {', '.join(BY_NAME)})") from None


def qos_profile(name_or_topic: str | Topic):
    """The rclpy QoSProfile of a suite topic."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    t = topic(name_or_topic) if isinstance(name_or_topic, str) else name_or_topic
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=t.depth,
        reliability=ReliabilityPolicy.RELIABLE if t.reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.VOLATILE,
    )


def message_class(type_name: str):
    """Import the message class of ``pkg/msg/Type``."""
    import importlib

    pkg, kind, cls = type_name.split("/")
    return getattr(importlib.import_module(f"{pkg}.{kind}"), cls)
