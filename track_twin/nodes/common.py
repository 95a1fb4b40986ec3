"""What every node of the suite shares: parameters from the suite YAML (validated, then
overridable the ROS way), the /diagnostics publisher, and the ``main`` wrapper that owns
``rclpy.init`` with a clean shutdown and meaningful exit codes.

Exit codes (:mod:`track_core.contract`): 0 done (or stopped by SIGINT/SIGTERM), 1 unexpected
error, 2 configuration error (one line on stderr), 3 the simulation diverged, 4 a required peer
never matched (discovery timeout).

A node class of the suite is an ``rclpy.node.Node`` built as ``Cls(suite_cfg, ..., **node_kw)``
(``node_kw`` e.g. ``context=``), with ``start()``, ``done``, ``exit_code`` and ``stop()``; so
several can share one process and executor (composition), and :func:`run_node` runs one alone.
"""

from __future__ import annotations

import argparse
import signal
import sys
import threading
import time
from collections.abc import Callable, Sequence

from track_core.config import ConfigError, Section
from track_core.contract import EXIT_CONFIG, EXIT_OK, Topics
from track_twin.runtime.health import HealthStatus

__all__ = ["split_args", "declare_section", "declare_run_id", "run_node", "spin_node", "DiagnosticsPublisher",
           "unmatched_subscribers", "matched_publishers", "take_queued", "apply_realtime", "add_heap_trim"]


def split_args(argv: Sequence[str] | None, description: str,
               add_args: Callable[[argparse.ArgumentParser], None] | None = None
               ) -> tuple[argparse.Namespace, list[str]]:
    """Parse the suite's own options (``--params``, ...) and return the rest for rclpy
    (``--ros-args ...``)."""
    from track_core.paths import default_config

    argv = list(sys.argv[1:] if argv is None else argv)
    if "--ros-args" in argv:
        i = argv.index("--ros-args")
        own, ros = argv[:i], argv[i:]
    else:
        own, ros = argv, []
    p = argparse.ArgumentParser(description=description)
    p.add_argument("--params", default=str(default_config("suite.yaml")), help="suite parameter YAML")
    if add_args is not None:
        add_args(p)
    return p.parse_args(own), ros


def declare_section(node, cfg: Section, section: str) -> dict:
    """Declare every key of ``cfg[section]`` as a ROS parameter (default: the file's value) and
    return the effective values, each checked against the schema (ConfigError if an override is
    bad)."""
    from track_twin.suite_config import check_override

    out = {}
    sec = cfg[section]
    for key in sec:
        default = sec[key]
        if isinstance(default, tuple):
            default = list(default)
        value = node.declare_parameter(key, default).value
        out[key] = check_override(section, key, value) if value != default else sec[key]
    return out


def declare_run_id(node) -> int:
    """The ``run_id`` ROS parameter (``track-twin up`` hands its run's id to its nodes; 0: not set,
    a node started alone): the sim node stamps it on every message, the stress node takes only
    that run's loads. ConfigError if it is not an integer in [0, 2**63)."""
    from track_core.config import ConfigError

    value = node.declare_parameter("run_id", 0).value
    if not isinstance(value, int) or isinstance(value, bool) or not 0 <= value < 2**63:
        raise ConfigError("ROS parameters", "run_id", f"{value!r} is not an integer in [0, 2**63)")
    return value


def apply_realtime(node) -> bool:
    """Run the process of ``node`` (one built by :func:`run_node`, alone in its process) at the
    real-time priority it asks for in its ``realtime_priority`` attribute (``SCHED_RR``,
    :func:`track_twin.runtime.priority.set_realtime`; 0: normal scheduling) and say so on
    its ``scheduling`` status: OK with the policy, or WARN with the one-line reason it was refused
    (also logged); with no priority asked for, a status the node set itself (why it asks for
    none) is kept. Sets and returns ``node.realtime``: True if the process now runs real-time.
    Nodes composed into one process (tests, a container) are left alone: a priority is a
    process's, not a node's."""
    from track_twin.runtime.health import OK, WARN
    from track_twin.runtime.priority import policy_name, set_realtime

    priority = node.realtime_priority
    why = set_realtime(priority) if priority > 0 else None
    node.realtime = priority > 0 and why is None
    if why is None:
        if priority > 0 or not node.health.has("scheduling"):
            node.health.set("scheduling", OK, policy_name())
    else:
        node.get_logger().warning(why)
        node.health.set("scheduling", WARN, why)
    return node.realtime


def add_heap_trim(node, period: float = 1.0):
    """Give the heap a drained DDS backlog freed back to the OS every ``period`` seconds of the
    steady clock (:class:`track_twin.runtime.memory.HeapTrim`, run by the node's executor); for a
    process's own node (:func:`run_node`, the recorder, the launcher), since the heap is the
    process's. Returns the trimmer (its ``trims`` and ``released`` count what it did)."""
    from rclpy.clock import Clock, ClockType

    from track_twin.runtime.memory import HeapTrim

    trim = HeapTrim()
    if trim.available:
        node.create_timer(period, trim, clock=Clock(clock_type=ClockType.STEADY_TIME))
    return trim


def take_queued(sub, handle: Callable[[bytes, dict], None], limit: int) -> int:
    """Hand up to ``limit`` messages queued on the raw subscription ``sub`` to ``handle(raw, info)``,
    taken straight from it (``take_message``) inside one executor callback: one wake-up per burst
    instead of one per message (the executor rebuilds its wait set in Python on each). Returns
    how many were taken."""
    n = 0
    with sub.handle:
        take = sub.handle.take_message
        while n < limit:
            got = take(sub.msg_type, True)
            if got is None:
                break
            handle(got[0], got[1])
            n += 1
    return n


def unmatched_subscribers(node, publisher, names: Sequence[str] = (), count: int = 0) -> str:
    """What ``publisher`` still waits for before its first message, as one clause ('' when
    nothing): ``count`` matched subscriptions, a subscription of every node in ``names`` (nodes of
    ``node``'s namespace) in the DDS graph, and as many matched subscriptions as the graph shows
    QoS-compatible ones. A count alone is met by any subscriber (a test's, a dashboard's, a hostile
    node's); a name is not, and such a subscription raises what must match instead of standing in
    for a named one (a publisher matches a reader when it discovers it, so the graph's and the
    matched count agree once discovery settled, also for a killed process's endpoints, which both
    keep for the participant lease)."""
    from rclpy.qos import QoSCompatibility, qos_check_compatible

    ns, me = node.get_namespace(), node.get_name()
    infos = [i for i in node.get_subscriptions_info_by_topic(publisher.topic_name)
             if (i.node_namespace, i.node_name) != (ns, me)]
    missing = [n for n in names if not any((i.node_namespace, i.node_name) == (ns, n) for i in infos)]
    compatible = sum(1 for i in infos
                     if qos_check_compatible(publisher.qos_profile, i.qos_profile)[0] != QoSCompatibility.ERROR)
    need = max(count, len(names), compatible)
    matched = publisher.get_subscription_count()
    parts = ([f"no subscription of {', '.join(missing)}"] if missing else []) + \
        ([f"{matched}/{need} matched"] if matched < need else [])
    return f"{publisher.topic_name}: {'; '.join(parts)}" if parts else ""


UNKNOWN_NODE = "_NODE_NAME_UNKNOWN_"
"""The node name rmw gives an endpoint whose node is not known yet."""


def matched_publishers(node, subscription) -> list[str]:
    """The nodes of every QoS-compatible publisher the DDS graph shows on ``subscription``'s topic
    once the subscription has matched them all (sorted names), else ``[]``. The reader's own
    count, not the writers': a reader that has not matched a writer yet drops what that writer
    sends, though the writer counts it as matched (discovery runs each way on its own)."""
    from rclpy.qos import QoSCompatibility, qos_check_compatible

    me = (node.get_namespace(), node.get_name())
    infos = [i for i in node.get_publishers_info_by_topic(subscription.topic_name)
             if (i.node_namespace, i.node_name) != me
             and qos_check_compatible(i.qos_profile, subscription.qos_profile)[0] != QoSCompatibility.ERROR]
    names = {i.node_name for i in infos}
    # the graph knows an endpoint (DDS discovery) before the node it belongs to (ROS's discovery
    # info): its name reads _NODE_NAME_UNKNOWN_ for a moment, which names no one yet
    if not infos or subscription.get_publisher_count() < len(infos) or UNKNOWN_NODE in names:
        return []
    return sorted(names)


def spin_node(node, executor, stop: threading.Event, drain: float = 0.5) -> int:
    """Start ``node``, spin until it is done or ``stop`` is set, stop it, then spin ``drain``
    seconds more so its last reliable samples and diagnostics go out. Returns its exit code."""
    node.start()
    try:
        while not stop.is_set() and not node.done:
            executor.spin_once(timeout_sec=0.05)
    finally:
        node.stop()
        end = time.monotonic() + drain
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
    return node.exit_code


def run_node(factory: Callable[..., object], argv: Sequence[str] | None, description: str, name: str,
             add_args: Callable[[argparse.ArgumentParser], None] | None = None) -> int:
    """The ``main`` of a node: parse options, load the suite YAML, ``rclpy.init`` without rclpy's
    own signal handlers (SIGINT and SIGTERM set a stop flag instead, so the node stops in order:
    its threads first, then its final diagnostics, then the context), build the node with
    ``factory(suite_cfg, own_args, context=...)``, give the process the node's real-time priority
    (:func:`apply_realtime`) and a heap trim (:func:`add_heap_trim`) and spin it in a
    SingleThreadedExecutor. Fast DDS gets the suite's profile (:func:`track_twin.dds.use_suite_profile`)."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions

    from track_twin.dds import use_suite_profile
    from track_twin.suite_config import load_suite_params

    own, ros = split_args(argv, description, add_args)
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    use_suite_profile()
    ctx = rclpy.Context()
    try:
        suite_cfg, _ = load_suite_params(own.params)
        rclpy.init(args=[name, *ros], context=ctx, signal_handler_options=SignalHandlerOptions.NO)
        node = factory(suite_cfg, own, context=ctx)
        ex = SingleThreadedExecutor(context=ctx)
        ex.add_node(node)
        try:
            if hasattr(node, "realtime_priority"):
                apply_realtime(node)
            add_heap_trim(node)
            return int(spin_node(node, ex, stop) or EXIT_OK)
        finally:
            ex.remove_node(node)
            node.destroy_node()
    except ConfigError as e:
        print(f"{name}: config error: {e}", file=sys.stderr)
        return EXIT_CONFIG
    finally:
        ctx.try_shutdown()


class DiagnosticsPublisher:
    """Publishes a :class:`~track_twin.runtime.health.HealthStatus` as a
    ``diagnostic_msgs/DiagnosticArray`` on /diagnostics every ``period`` seconds and at once when a
    status turns to ERROR, so a fault is never only in a log. Its timers run on the steady wall
    clock, also in nodes with ``use_sim_time`` (a paused or stalled twin must still report). The
    topic is the node's namespaced /diagnostics (:func:`track_twin.topics.resolve`). The header
    stamp is ``sim_time()`` (s) if given (the simulation node: its published sim time), else the
    node's ROS time (sim time under ``use_sim_time``), so every suite message of a twin carries sim
    time."""

    def __init__(self, node, health: HealthStatus, period: float = 1.0,
                 sim_time: Callable[[], float] | None = None):
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.clock import Clock, ClockType

        from track_twin.topics import qos_profile, resolve

        self.node = node
        self.health = health
        self.sim_time = sim_time
        self._pub = node.create_publisher(DiagnosticArray, resolve(Topics.DIAGNOSTICS, node.get_namespace()),
                                          qos_profile(Topics.DIAGNOSTICS))
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._timer = node.create_timer(period, self.publish, clock=steady)
        self._urgent_timer = node.create_timer(0.05, self._publish_if_urgent, clock=steady)

    def _publish_if_urgent(self) -> None:
        if self.health.urgent:
            self.publish()

    def publish(self, stamp=None) -> None:
        from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

        msg = DiagnosticArray()
        if stamp is None and self.sim_time is not None:
            from track_twin.convert import stamp_of

            stamp = stamp_of(self.sim_time())
        msg.header.stamp = stamp if stamp is not None else self.node.get_clock().now().to_msg()
        for s in self.health.snapshot():
            st = DiagnosticStatus(level=bytes([s.level]), name=s.name, message=s.message,
                                  hardware_id=self.health.hardware_id)
            st.values = [KeyValue(key=k, value=v) for k, v in s.values.items()]
            msg.status.append(st)
        self._pub.publish(msg)
