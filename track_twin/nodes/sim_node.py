"""``track-sim-node``: runs :class:`track_sim.Simulator` and publishes its state at a fixed rate.

A thin shell over :class:`track_twin.runtime.sim_loop.SimRunner` (stepping, pacing, commands,
reset): parameters in (the suite YAML's ``sim_node`` section, overridable as ROS parameters),
the simulator's snapshot columns copied into messages out.

* Publishes every ``1 / publish_rate_hz`` of sim time (a whole number of integration steps) the
  topics of :class:`track_twin.streams.StateStream`, all stamped with the sim time and the step.
* ``real_time_factor`` 1.0 paces sim time to the wall clock, 0 runs as fast as possible; a node
  that cannot keep pace says so on /diagnostics (WARN, achieved factor, count of slips).
* Input ``/track/cmd_sprocket_speed`` (std_msgs/Float64, rad/s): the sprocket follows the command
  with the configured bounded acceleration; with no command, the configured drive profile.
* Input ``/track/chassis_wrench`` (geometry_msgs/WrenchStamped, frame ``chassis``): a live external
  load on the chassis, added to the scenario's chassis-load profile and held until the next message;
  a bad one (wrong frame, NaN/inf, beyond ``max_chassis_force`` / ``max_chassis_torque``) is a
  counted fault on /diagnostics and ignored (:mod:`track_twin.runtime.wrench`).
* Services (std_srvs/Trigger) ``~/pause``, ``~/resume``, ``~/reset`` (back to the settled initial
  state; published time and step keep increasing).
* Topic names are the suite table's under the node's namespace (``--ros-args -r __ns:=/NAME``:
  ``/NAME/track/body_states``, ``/NAME/clock``, ...; :func:`track_twin.topics.resolve`).
* ROS parameter ``run_id`` (``track-twin up`` hands over one per run; 0 when started alone): in
  every track_msgs message, so the run's subscribers tell its messages from a foreign publisher's.
* /diagnostics carries the sim time of the last published sample (0 before the first), like the
  rest of its output.
* ``SimulationDiverged``: an ERROR diagnostic with the message, then a clean stop, exit code 3.
* Before the first sample it waits (up to ``--wait-timeout``) until ``--wait-subscribers`` N
  subscriptions have matched ``/track/link_loads`` (the stress node's input), ``--wait-state`` S
  each state topic (body_states, contacts, joint_forces) and ``--wait-others`` M each of its
  other topics (/clock, /joint_states, /track/markers, /tf), and until each ``--wait-node NAME``
  (``NAME:TOPIC,...`` for some topics) subscribed and every QoS-compatible subscription the graph
  shows matched (:func:`track_twin.nodes.common.unmatched_subscribers`): so a recorder and a stress
  node miss nothing, and a stranger's early subscription cannot stand in for them.
* ``/tf_static`` and ``/robot_description`` (the planar URDF) are published once, at start-up,
  transient_local (:meth:`track_twin.streams.StateStream.latched`).

:class:`SimNode` is an ``rclpy`` node that can share a process and an executor with others
(composition): ``SimNode(suite_cfg, context=ctx)``, add it to an executor, :meth:`SimNode.start`.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Sequence

from rclpy.node import Node

from track_core.contract import SIM_NODE, STATE_TOPICS, Topics
from track_twin.nodes.common import (
    DiagnosticsPublisher,
    declare_run_id,
    declare_section,
    run_node,
    unmatched_subscribers,
)
from track_twin.runtime.health import ERROR, OK, WARN, HealthStatus
from track_twin.runtime.priority import set_normal
from track_twin.runtime.sim_loop import SimRunner
from track_twin.runtime.wrench import WrenchLimits
from track_twin.topics import SIM_SERVICES, TOPICS, message_class, qos_profile, resolve

NAME = SIM_NODE


class SimNode(Node):
    """The simulation node (see module doc). ``wait_subscribers``/``wait_state``/``wait_others``/
    ``wait_timeout`` as the command-line options; other keyword arguments go to ``rclpy.node.Node``."""

    def __init__(self, suite_cfg, wait_subscribers: int = 0, wait_timeout: float = 30.0, wait_others: int = 0,
                 wait_state: int = 0, wait_nodes: Sequence[str] = (), start_paused: bool = False, **node_kw):
        from geometry_msgs.msg import WrenchStamped
        from std_msgs.msg import Float64
        from std_srvs.srv import Trigger

        from track_sim import Simulator, Vehicle
        from track_twin.streams import StateStream
        from track_twin.suite_config import resolve_config_path, steps_per_sample

        super().__init__(NAME, **node_kw)
        self.p = p = declare_section(self, suite_cfg, "sim_node")
        vehicle = Vehicle.from_yaml(resolve_config_path(p["vehicle_config"]))
        sim = Simulator(vehicle)
        every = steps_per_sample(p["publish_rate_hz"], sim.dt, "ROS parameters")
        self.run_id = declare_run_id(self)
        self.stream = StateStream(vehicle.cfg, p["markers_rate_hz"], p["joint_states"], p["tf_rate_hz"], self.run_id)
        self.wait = (int(wait_subscribers), int(wait_state), int(wait_others), float(wait_timeout))
        self.wait_nodes = parse_wait_nodes(wait_nodes, self._gated_topics(p))
        self.health = HealthStatus(NAME)
        self.runner = SimRunner(sim, every, p["duration"], p["real_time_factor"], self._publish, self.health,
                                wait_ready=self._wait_for_subscribers, on_reset=self.stream.reset_throttle,
                                wrench_limits=WrenchLimits(p["max_chassis_force"], p["max_chassis_torque"]))
        if start_paused:
            self.runner.pause()
        self._realtime(p["realtime_priority"], p["real_time_factor"])
        self.diag = DiagnosticsPublisher(self, self.health, suite_cfg.diagnostics.period,
                                         sim_time=lambda: self.runner.sim_time)
        ns = self.get_namespace()
        self.pubs = {t.name: self.create_publisher(message_class(t.type_name), resolve(t.name, ns), qos_profile(t))
                     for t in TOPICS if t.publisher == "sim"}
        self.create_subscription(Float64, resolve(Topics.CMD_SPROCKET_SPEED, ns), self._on_cmd,
                                 qos_profile(Topics.CMD_SPROCKET_SPEED))
        self.create_subscription(WrenchStamped, resolve(Topics.CHASSIS_WRENCH, ns), self._on_wrench,
                                 qos_profile(Topics.CHASSIS_WRENCH))
        for topic, msg in self.stream.latched(sim.t):  # transient_local: late subscribers get them
            self.pubs[topic].publish(msg)
        for name in SIM_SERVICES:
            self.create_service(Trigger, f"~/{name}", self._service(getattr(self.runner, name), name))
        self.thread = threading.Thread(target=self.runner.run, name="sim-stepper", daemon=True)

    def _realtime(self, priority: int, rtf: float) -> None:
        """The process's real-time priority (run_node applies it), only while paced: a free-running
        simulation, or one that falls behind its pace, would take a whole core from every normal
        process, so it is dropped for good at the first second behind."""
        self.realtime_priority = priority if rtf > 0 else 0
        self.realtime = False
        if priority > 0 and rtf <= 0:
            self.health.set("scheduling", OK, "SCHED_OTHER (free running: real-time priority only when paced)")

        def behind(achieved: float) -> None:
            if self.realtime:
                set_normal()
                self.realtime = False
                self.health.set("scheduling", WARN, f"SCHED_OTHER: real-time priority {priority} dropped, the "
                                f"simulation fell behind its pace (real-time factor {achieved:.2f})")

        self.runner.on_behind = behind

    # ---- life cycle -------------------------------------------------------------------------------
    def start(self) -> None:
        """Start the stepping thread (settle, wait for subscribers, simulate)."""
        self.thread.start()

    @property
    def done(self) -> bool:
        return self.runner.stopped

    @property
    def exit_code(self) -> int:
        return self.runner.exit_code

    def stop(self) -> None:
        """Stop the stepping thread and publish the final health (call before destroying)."""
        self.runner.stop()
        if self.thread.is_alive():
            self.thread.join(timeout=10.0)
        if self.runner.error:
            self.get_logger().error(self.runner.error)
        self.diag.publish()

    # ---- inputs -----------------------------------------------------------------------------------
    def _on_cmd(self, msg) -> None:
        bad = self.runner.command(msg.data)
        if bad:
            self.health.fault("bad_command", "command", bad)

    def _on_wrench(self, msg) -> None:
        f, m = msg.wrench.force, msg.wrench.torque
        self.runner.chassis_wrench(msg.header.frame_id, (f.x, f.y, f.z), (m.x, m.y, m.z))  # a fault is counted

    def _service(self, fn, what: str):
        def handler(request, response):
            fn()
            response.success = True
            response.message = "reset to the settled initial state" if what == "reset" else \
                ("paused" if what == "pause" else "resumed")
            return response
        return handler

    # ---- output (stepping thread) -------------------------------------------------------------------
    def _publish(self, t: float, step: int, snap) -> None:
        for topic, msg in self.stream.messages(t, step, snap.bodies, snap.contacts, snap.joints, snap.loads):
            self.pubs[topic].publish(msg)

    @staticmethod
    def _gated_topics(p) -> dict[str, int]:
        """The topics the start gate covers, each with its count option's index in ``self.wait``
        (0 link loads, 1 state, 2 others)."""
        others = [Topics.CLOCK] + ([Topics.JOINT_STATES] if p["joint_states"] else []) + \
                 ([Topics.MARKERS] if p["markers_rate_hz"] > 0 else []) + \
                 ([Topics.TF] if p["tf_rate_hz"] > 0 else [])
        return {Topics.LINK_LOADS: 0, **{t: 1 for t in STATE_TOPICS}, **{t: 2 for t in others}}

    def _wait_for_subscribers(self, stop: threading.Event) -> bool:
        """Hold the first sample until every gated topic has its count (``--wait-subscribers`` and
        the like) and its named subscribers (``--wait-node``) matched; ERROR status and False after
        the timeout."""
        timeout = self.wait[3]
        gated = self._gated_topics(self.p)
        deadline = time.monotonic() + timeout
        while not stop.is_set():
            short = [why for t, k in gated.items()
                     if (why := unmatched_subscribers(self, self.pubs[t], self.wait_nodes.get(t, ()), self.wait[k]))]
            if not short:
                return True
            if time.monotonic() > deadline:
                self.health.set("simulation", ERROR,
                                f"subscribers did not match within {timeout} s: " + ", ".join(short))
                return False
            time.sleep(0.01)
        return False


def parse_wait_nodes(specs: Sequence[str], topics) -> dict[str, list[str]]:
    """``--wait-node`` values (``NAME`` for every gated topic, ``NAME:TOPIC[,TOPIC]`` for some, with
    suite topic names such as /track/link_loads) as {topic: [node names]}; ConfigError (one line)
    for a topic the gate does not cover."""
    from track_core.config import ConfigError

    out: dict[str, list[str]] = {}
    for spec in specs:
        name, _, listed = spec.partition(":")
        chosen = [t.strip() for t in listed.split(",")] if listed else list(topics)
        bad = [t for t in chosen if t not in topics]
        if not name or bad:
            raise ConfigError("command line", "--wait-node", f"{spec!r}: expected NAME or NAME:TOPIC[,TOPIC] "
                              "with topics among " + ", ".join(topics))
        for t in chosen:
            out.setdefault(t, []).append(name)
    return out


def _add_args(p) -> None:
    p.add_argument("--wait-subscribers", type=int, default=0,
                   help="wait until this many subscriptions matched /track/link_loads before the first sample")
    p.add_argument("--wait-state", type=int, default=0,
                   help="wait until this many subscriptions matched each state topic (body_states, contacts, ...)")
    p.add_argument("--wait-others", type=int, default=0,
                   help="wait until this many subscriptions matched each other topic (/clock, /joint_states, ...)")
    p.add_argument("--wait-node", action="append", default=[], metavar="NAME[:TOPIC,...]",
                   help="wait until this node (in the sim node's namespace) subscribed and matched these topics "
                        "(default: every topic the gate covers); repeatable. Another node's subscription does not "
                        "stand in for it, as one would for a count")
    p.add_argument("--wait-timeout", type=float, default=30.0, help="seconds to wait for them (then exit 4)")
    p.add_argument("--start-paused", action="store_true",
                   help="settle, wait for the subscribers, then stay paused until ~/resume is called "
                        "(track-twin up resumes it once its recorder and stress node matched it from their side)")


def main(argv=None) -> int:
    return run_node(lambda cfg, own, **kw: SimNode(cfg, own.wait_subscribers, own.wait_timeout, own.wait_others,
                                                   own.wait_state, own.wait_node, own.start_paused, **kw),
                    argv, __doc__.splitlines()[0], "track-sim-node", _add_args)


if __name__ == "__main__":
    import sys

    sys.exit(main())
