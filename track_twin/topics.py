"""The suite's topic table, in one place: name, message type, QoS, publisher.

Plain data (importable without rclpy). The nodes, the launcher, the recorder, the replay tool,
the batch ``simulate`` path and the bags' ``offered_qos_profiles`` metadata all read it, so a
topic's type and QoS are stated once. The names themselves are part of the contract
(:class:`track_core.contract.Topics`). The bag layer knows none of this: callers pass a topic's
QoS to it (:meth:`Topic.offered_qos`).

QoS choices (all reliable and keep-last; volatile unless latched):

* ``/clock``, the state streams (``/track/body_states``, ``/track/contacts``,
  ``/track/joint_forces``, ``/track/link_stress``) and ``/joint_states``: depth 1000 (1 s at
  1 kHz). A reliable writer can resend a sample only while it is in its history; Fast DDS's
  shared-memory transport drops samples under bursts and its default heartbeat is 3 s, so with
  depth 10 at 1 kHz /clock lost 8 of 5000 samples (measured). Every suite process also shortens
  the writer heartbeat to 20 ms and gives a full history's memory back once it drains
  (:func:`track_twin.dds.use_suite_profile`). rclpy's best-effort
  /clock subscription matches a reliable publisher.
* ``/track/markers`` (throttled, large) and ``/diagnostics``: depth 100.
* The inputs ``/track/cmd_sprocket_speed`` and ``/track/chassis_wrench``: depth 10 (a command
  is held until the next one, so only the latest matters).
* ``/tf``: depth 100 (throttled, ``sim_node.tf_rate_hz``). ``/tf_static`` and
  ``/robot_description``: transient_local, depth 1, published once (latched, as tf2's static
  broadcaster and robot_state_publisher do), so a viewer or recorder that joins later gets them.

Namespaces: the names of the table are those of a twin in the root namespace. A twin run in a
namespace (``track-twin up --namespace NAME``, or ``--ros-args -r __ns:=/NAME`` on each node)
has every suite topic under it, ``/clock``, ``/diagnostics``, ``/joint_states`` and ``/tf``,
``/tf_static``, ``/robot_description`` included (each twin has its own sim time, health and
frames, named alike), so two twins share one DDS domain without
cross-talk. :func:`resolve` is the one place a suite name is put under a namespace; nodes,
launcher, recorder, replay, dashboard and report all call it (the sim node's services too:
:func:`sim_service`). :func:`detect_namespace` finds the namespace of a bag from its topics.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from track_core.contract import SIM_NODE, STATE_TOPICS, Topics
from track_twin.bag import qos as bag_qos

__all__ = ["Topic", "TOPICS", "BY_NAME", "SUITE_TOPICS", "STATE_TOPICS", "topic", "qos_profile", "offered_qos_for",
           "message_class", "normalize_namespace", "resolve", "SIM_SERVICES", "sim_service", "split_namespace",
           "detect_namespace", "output_names"]


@dataclass(frozen=True)
class Topic:
    """One suite topic. ``publisher``: ``sim``, ``stress``, ``every node`` or ``external`` (an
    input of the twin)."""

    name: str
    type_name: str  # pkg/msg/Type
    depth: int = 10
    publisher: str = ""
    doc: str = ""
    reliable: bool = True
    latched: bool = False
    """transient_local durability: late subscribers get the last message."""

    @property
    def qos(self) -> dict:
        """The publisher's QoS profile (rosbag2 dict form, :mod:`track_twin.bag.qos`)."""
        return bag_qos.profile(depth=self.depth, reliability="reliable" if self.reliable else "best_effort",
                               durability="transient_local" if self.latched else "volatile")

    @property
    def offered_qos(self) -> dict:
        """The profile as a live recorder stores it (what discovery reports), so a bag written by
        the batch path carries the same ``offered_qos_profiles`` as a live one."""
        return bag_qos.as_offered(self.qos)


STATE_DEPTH = 1000

TOPICS: tuple[Topic, ...] = (
    Topic(Topics.CLOCK, "rosgraph_msgs/msg/Clock", STATE_DEPTH, "sim", "sim time"),
    Topic(Topics.BODY_STATES, "track_msgs/msg/BodyStates", STATE_DEPTH, "sim", "planar state of every body"),
    Topic(Topics.CONTACTS, "track_msgs/msg/ContactForces", STATE_DEPTH, "sim", "active contact points"),
    Topic(Topics.JOINT_FORCES, "track_msgs/msg/JointForces", STATE_DEPTH, "sim", "revolute joint reactions"),
    Topic(Topics.JOINT_STATES, "sensor_msgs/msg/JointState", STATE_DEPTH, "sim",
          "wheel and pin relative angles and rates"),
    Topic(Topics.MARKERS, "visualization_msgs/msg/MarkerArray", 100, "sim", "links, wheels, ground, contacts"),
    Topic(Topics.LINK_LOADS, "track_msgs/msg/LinkLoads", STATE_DEPTH, "sim",
          "every link's loads at each integration step since the previous sample"),
    Topic(Topics.LINK_STRESS, "track_msgs/msg/LinkStress", STATE_DEPTH, "stress", "stresses at monitored elements"),
    Topic(Topics.DIAGNOSTICS, "diagnostic_msgs/msg/DiagnosticArray", 100, "every node", "health"),
    Topic(Topics.CMD_SPROCKET_SPEED, "std_msgs/msg/Float64", 10, "external", "sprocket speed command, rad/s"),
    Topic(Topics.CHASSIS_WRENCH, "geometry_msgs/msg/WrenchStamped", 10, "external",
          "external wrench on the chassis, chassis frame, about its centre of mass (N, N m)"),
    Topic(Topics.TF, "tf2_msgs/msg/TFMessage", 100, "sim", "chassis, wheels and links in the ground frame"),
    Topic(Topics.TF_STATIC, "tf2_msgs/msg/TFMessage", 1, "sim", "pin frames fixed to their links", latched=True),
    Topic(Topics.ROBOT_DESCRIPTION, "std_msgs/msg/String", 1, "sim", "planar URDF of the vehicle", latched=True),
)

BY_NAME = {t.name: t for t in TOPICS}
SUITE_TOPICS = BY_NAME
"""Topic name -> :class:`Topic`, the topics ``track-record`` records by default."""


def topic(name: str) -> Topic:
    try:
        return BY_NAME[name]
    except KeyError:
        raise KeyError(f"'{name}' is not a suite topic (known: {', '.join(BY_NAME)})") from None


def offered_qos_for(name: str) -> dict:
    """The offered QoS profile a recording stores for a suite topic (see :attr:`Topic.offered_qos`)."""
    return topic(name).offered_qos


def qos_profile(name_or_topic: str | Topic):
    """The rclpy QoSProfile of a suite topic (imports rclpy)."""
    t = name_or_topic if isinstance(name_or_topic, Topic) else topic(name_or_topic)
    return bag_qos.to_rclpy(t.qos)


def message_class(type_name: str):
    """Import the message class of ``pkg/msg/Type``."""
    import importlib

    pkg, kind, cls = type_name.split("/")
    return getattr(importlib.import_module(f"{pkg}.{kind}"), cls)


# ---- namespaces -------------------------------------------------------------------------------------
_NS_TOKEN = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
SIM_SERVICES = ("pause", "resume", "reset")
"""The simulation node's std_srvs/Trigger services (``~/pause`` ..., private to the node)."""


def normalize_namespace(namespace: str | None) -> str:
    """``''`` (root) or ``/a`` / ``/a/b`` from what a user types (``a``, ``/a``, ``a/b/``, ``/``).
    ValueError (one line) for a name ROS would refuse: tokens of letters, digits and ``_``, not
    starting with a digit, no ``~`` or substitutions."""
    ns = (namespace or "").strip().strip("/")
    if not ns:
        return ""
    bad = [tok for tok in ns.split("/") if not _NS_TOKEN.match(tok)]
    if bad:
        raise ValueError(f"namespace '{namespace}': '{bad[0]}' is not a valid ROS name token "
                         "(letters, digits and _, not starting with a digit)")
    return "/" + ns


def resolve(name: str, namespace: str | None = "") -> str:
    """The fully qualified name of the suite topic ``name`` (an absolute name of the table, e.g.
    ``/track/body_states``) under ``namespace``: unchanged in the root namespace (``''``, ``'/'``,
    None), else ``/NAME/track/body_states`` (what a node in ``/NAME`` gets for the relative name
    ``track/body_states``). ValueError for a relative ``name`` or an invalid namespace."""
    if not name.startswith("/"):
        raise ValueError(f"'{name}' is not an absolute suite name")
    ns = normalize_namespace(namespace)
    return ns + name if ns else name


def sim_service(what: str, namespace: str | None = "") -> str:
    """The fully qualified name of the simulation node's ``~/<what>`` service under ``namespace``
    (``/track_sim_node/pause``, ``/NAME/track_sim_node/pause``)."""
    if what not in SIM_SERVICES:
        raise ValueError(f"'{what}' is not a service of the simulation node ({', '.join(SIM_SERVICES)})")
    return resolve(f"/{SIM_NODE}/{what}", namespace)


def split_namespace(name: str) -> tuple[str, str] | None:
    """``(namespace, suite name)`` of a fully qualified topic name that is a suite topic under some
    namespace (``/a/track/body_states`` -> ``('/a', '/track/body_states')``, ``/clock`` ->
    ``('', '/clock')``), None for any other topic."""
    for suite in sorted(BY_NAME, key=len, reverse=True):
        if name.endswith(suite):
            try:
                return normalize_namespace(name[: -len(suite)]), suite
            except ValueError:
                continue
    return None


def detect_namespace(names: Iterable[str], need: Iterable[str] = STATE_TOPICS) -> str:
    """The namespace under which ``names`` (the topics of a bag) hold every suite topic of
    ``need``: ``''`` for today's names, ``/NAME`` for a twin run under ``/NAME``, ``''`` too when
    no namespace holds them all (the caller then reports the missing topics). ValueError if
    several namespaces do (a bag of two twins: the caller must be told which one)."""
    names, need = set(names), tuple(need)
    spaces = {sp[0] for n in names if (sp := split_namespace(n)) is not None}
    found = sorted(ns for ns in spaces if all(resolve(t, ns) in names for t in need))
    if len(found) > 1:
        shown = ", ".join(ns or "/" for ns in found)
        raise ValueError(f"the bag holds the suite topics under several namespaces ({shown}): choose one "
                         "with --namespace")
    return found[0] if found else ""


def output_names(topics: Sequence[str], namespace: str | None = None) -> tuple[dict[str, str], str]:
    """``{topic: name it is published under}`` for the topics of a bag (replay), and the namespace
    of the twin they belong to (where a /clock made from header stamps goes). ``namespace`` None
    keeps the recorded names (the twin's namespace is the one its suite topics were recorded
    under); otherwise every suite topic goes under ``namespace``, other topics keep their names.
    ValueError if the topics hold the suite under several namespaces."""
    split = {t: sp for t in topics if (sp := split_namespace(t)) is not None}
    spaces = sorted({ns for ns, _ in split.values()})
    if len(spaces) > 1:
        raise ValueError(f"the bag holds suite topics under several namespaces ({', '.join(s or '/' for s in spaces)})"
                         ": replay one at a time with --topics")
    if namespace is None:
        return {t: t for t in topics}, spaces[0] if spaces else ""
    ns = normalize_namespace(namespace)
    return {t: resolve(split[t][1], ns) if t in split else t for t in topics}, ns
