"""The suite's topic contract in one table: name, message type, QoS, publisher.

Plain data (importable without rclpy): the nodes, the recorder, the replay tool, the batch
``simulate`` path and the bag's ``offered_qos_profiles`` metadata all read this table, so a topic's
QoS is stated once. :func:`qos_profile` turns an entry into an ``rclpy.qos.QoSProfile``.

QoS choices (all reliable, volatile, keep-last; measured by the bag work, see track_twin/bag/topics.py):

* ``/clock``, the state streams (``/track/body_states``, ``/track/contacts``,
  ``/track/joint_forces``, ``/track/link_stress``) and ``/joint_states``: depth 1000 (1 s at
  1 kHz). A reliable writer can resend a sample only while it is in its history; Fast DDS's
  shared-memory transport drops samples under bursts and its default heartbeat is 3 s, so with
  depth 10 at 1 kHz /clock lost 8 of 5000 samples. Every suite process also shortens the writer
  heartbeat to 20 ms (:func:`track_twin.dds.use_short_heartbeat`). rclpy's best-effort /clock
  subscription matches a reliable publisher.
* ``/track/markers`` (throttled, large) and ``/diagnostics``: depth 100.
* ``/track/cmd_sprocket_speed`` (input): depth 10.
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


STATE_DEPTH = 1000

TOPICS: tuple[Topic, ...] = (
    Topic("/clock", "rosgraph_msgs/msg/Clock", True, STATE_DEPTH, "sim", "sim time"),
    Topic("/track/body_states", "track_msgs/msg/BodyStates", True, STATE_DEPTH, "sim",
          "planar state of all 54 bodies"),
    Topic("/track/contacts", "track_msgs/msg/ContactForces", True, STATE_DEPTH, "sim", "active contact points"),
    Topic("/track/joint_forces", "track_msgs/msg/JointForces", True, STATE_DEPTH, "sim",
          "revolute joint reactions"),
    Topic("/joint_states", "sensor_msgs/msg/JointState", True, STATE_DEPTH, "sim",
          "wheel and pin relative angles and rates"),
    Topic("/track/markers", "visualization_msgs/msg/MarkerArray", True, 100, "sim",
          "links, wheels, ground, contacts"),
    Topic("/track/link_stress", "track_msgs/msg/LinkStress", True, STATE_DEPTH, "stress",
          "stresses at monitored elements"),
    Topic("/diagnostics", "diagnostic_msgs/msg/DiagnosticArray", True, 100, "every node", "health"),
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
    """The rclpy QoSProfile of a suite topic (from the same profile the bags store)."""
    from track_twin.bag import qos as bag_qos
    from track_twin.bag.topics import qos_for

    name = name_or_topic if isinstance(name_or_topic, str) else name_or_topic.name
    return bag_qos.to_rclpy(qos_for(topic(name).name))


def message_class(type_name: str):
    """Import the message class of ``pkg/msg/Type``."""
    import importlib

    pkg, kind, cls = type_name.split("/")
    return getattr(importlib.import_module(f"{pkg}.{kind}"), cls)
