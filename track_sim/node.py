"""``track-sim-node``: runs :class:`track_sim.Simulator` and publishes its state at a fixed rate.

A thin shell: parameters in (the suite YAML's ``sim_node`` section, overridable as ROS
parameters), the simulator's snapshot columns copied into messages out; no physics here.

* Publishes every ``1 / publish_rate_hz`` of sim time (a whole number of integration steps) the
  topics of :class:`track_twin.streams.StateStream`, all stamped with the sim time and the step.
* ``real_time_factor`` 1.0 paces sim time to the wall clock, 0 runs as fast as possible. When it
  cannot keep pace it says so on /diagnostics (WARN, with the achieved factor and the count of
  slips) instead of slipping silently. After a short stall (< :data:`MAX_LAG`) it catches up at
  most :data:`CATCH_UP` (2.5) times the requested pace, not in a burst; behind by more, it
  re-anchors (a slip).
* Co-simulation input ``/track/cmd_sprocket_speed`` (std_msgs/Float64, rad/s): the sprocket
  follows the command with the configured bounded acceleration; with no command it follows the
  configured drive profile.
* Services (std_srvs/Trigger) ``~/pause``, ``~/resume``, ``~/reset`` (back to the settled initial
  state; published time and step keep increasing, so consumers and bags see one monotonic stream).
* ``SimulationDiverged``: an ERROR diagnostic with the message, then a clean stop, exit code 3.
* Before the first sample it waits (up to ``--wait-timeout``) until ``--wait-subscribers`` N
  subscriptions have matched each state topic and ``--wait-others`` M each of its other topics
  (/clock, /joint_states, /track/markers), so a recorder and a stress node miss nothing.
"""

from __future__ import annotations

import math
import threading
import time

from track_twin.diagnostics import ERROR, OK, WARN, DiagnosticsPublisher, HealthStatus
from track_twin.nodeutil import EXIT_DISCOVERY, EXIT_DIVERGED, EXIT_OK, declare_section, run_node
from track_twin.topics import STATE_TOPICS, TOPICS, message_class, qos_profile

NAME = "track_sim_node"
MAX_LAG = 0.25
"""s: behind the wall clock by more than this, the node re-anchors its pace (a slip, counted)."""
CATCH_UP = 2.5
"""Behind by less, it catches up at most this many times the requested pace, so a stall of the
process (a GC pause, a loaded machine) never turns into a burst at full simulation speed (3-5x
here) for the subscribers (the stress node reports bursts above 3x): a stall of S is made up
within S / 1.5."""


class SimNode:
    """Owns the rclpy node, the simulator and the stepping thread."""

    def __init__(self, node, suite_cfg, wait_subscribers: int = 0, wait_timeout: float = 30.0, wait_others: int = 0):
        from std_msgs.msg import Float64
        from std_srvs.srv import Trigger

        from track_sim import Simulator, Vehicle
        from track_sim.config import load_vehicle_config
        from track_twin.params import resolve_config_path, steps_per_sample
        from track_twin.streams import StateStream

        self.node = node
        p = declare_section(node, suite_cfg, "sim_node")
        self.p = p
        vpath = resolve_config_path(p["vehicle_config"])
        self.vcfg, _ = load_vehicle_config(vpath)
        self.vehicle = Vehicle.from_yaml(vpath)
        self.sim = Simulator(self.vehicle)
        dt = self.sim.dt
        self.every = steps_per_sample(p["publish_rate_hz"], dt, "ROS parameters")
        self.stream = StateStream(self.vcfg, p["markers_rate_hz"], p["joint_states"])
        self.wait_subscribers = wait_subscribers
        self.wait_others = wait_others
        self.wait_timeout = wait_timeout

        self.health = HealthStatus(NAME)
        self.health.set("simulation", OK, "starting")
        self.diag = DiagnosticsPublisher(node, self.health, suite_cfg.diagnostics.period)
        names = {t.name for t in TOPICS if t.publisher == "sim"}
        self.pubs = {t.name: node.create_publisher(message_class(t.type_name), t.name, qos_profile(t))
                     for t in TOPICS if t.name in names}
        node.create_subscription(Float64, "/track/cmd_sprocket_speed", self._on_cmd,
                                 qos_profile("/track/cmd_sprocket_speed"))
        node.create_service(Trigger, "~/pause", self._srv(self._pause))
        node.create_service(Trigger, "~/resume", self._srv(self._resume))
        node.create_service(Trigger, "~/reset", self._srv(self._reset))

        self._lock = threading.Lock()
        self._running = threading.Event()
        self._running.set()
        self._stop = threading.Event()
        self._reset_requested = False
        self._cmd: float | None = None
        self.exit_code = EXIT_OK
        self.step_offset = 0
        self.t_offset = 0.0
        self.published = 0
        self.slips = 0
        self.thread = threading.Thread(target=self._loop, name="sim-stepper", daemon=True)

    # ---- inputs -------------------------------------------------------------------------------
    def _on_cmd(self, msg) -> None:
        v = float(msg.data)
        if not math.isfinite(v) or abs(v) > 50.0:
            self.health.fault("bad_command", "command", f"sprocket speed command {v} rad/s rejected "
                              "(must be finite, |v| <= 50 rad/s)")
            return
        with self._lock:
            self._cmd = v

    def _srv(self, fn):
        def handler(request, response):
            response.success, response.message = fn()
            return response
        return handler

    def _pause(self):
        self._running.clear()
        self.health.set("simulation", OK, "paused")
        return True, "paused"

    def _resume(self):
        self._running.set()
        return True, "resumed"

    def _reset(self):
        with self._lock:
            self._reset_requested = True
        self._running.set()
        return True, "reset to the settled initial state"

    # ---- the stepping thread -------------------------------------------------------------------
    def _wait_for_subscribers(self) -> bool:
        need = {t: self.wait_subscribers for t in STATE_TOPICS}
        others = ["/clock"] + (["/joint_states"] if self.p["joint_states"] else []) + \
                 (["/track/markers"] if self.p["markers_rate_hz"] > 0 else [])
        need.update({t: self.wait_others for t in others})
        need = {t: n for t, n in need.items() if n > 0}
        deadline = time.monotonic() + self.wait_timeout
        while not self._stop.is_set():
            short = {t: self.pubs[t].get_subscription_count() for t, n in need.items()
                     if self.pubs[t].get_subscription_count() < n}
            if not short:
                return True
            if time.monotonic() > deadline:
                self.health.set("simulation", ERROR, f"subscribers did not match within {self.wait_timeout} s: "
                                + ", ".join(f"{t} {c}/{need[t]}" for t, c in short.items()))
                return False
            time.sleep(0.01)
        return False

    def _publish(self, snap) -> None:
        t, step = snap.t + self.t_offset, snap.step + self.step_offset
        for topic, msg in self.stream.messages(t, step, snap.bodies, snap.contacts, snap.joints):
            self.pubs[topic].publish(msg)
        self.published += 1
        self.last_t, self.last_step = t, step

    def _loop(self) -> None:
        from track_sim import SimulationDiverged

        sim = self.sim
        try:
            self.health.set("simulation", OK, "settling")
            sim.settle()
            if not self._wait_for_subscribers():
                self.exit_code = EXIT_DISCOVERY
                return
            t_end = sim.t + self.p["duration"] if self.p["duration"] > 0 else math.inf
            rtf = self.p["real_time_factor"]
            h = self.every * sim.dt
            wall0, sim0 = time.monotonic(), sim.t
            released = wall0
            win_wall, win_sim = wall0, sim.t
            self.health.set("simulation", OK, "running")
            while not self._stop.is_set() and sim.t < t_end - 1e-9:
                if not self._running.is_set():
                    self._running.wait(0.1)
                    wall0, sim0 = time.monotonic(), sim.t
                    continue
                with self._lock:
                    cmd, self._cmd = self._cmd, None
                    reset, self._reset_requested = self._reset_requested, False
                if reset:
                    next_step, next_t = self.last_step + self.every, self.last_t + h
                    sim.reset()
                    self.step_offset, self.t_offset = next_step - sim.step, next_t - sim.t
                    self.stream.reset_throttle()
                    t_end = sim.t + self.p["duration"] if self.p["duration"] > 0 else math.inf
                    wall0, sim0 = time.monotonic(), sim.t
                if cmd is not None:
                    sim.set_sprocket_speed(cmd)
                for snap in sim.run(duration=h, every=self.every):
                    self._publish(snap)
                if rtf > 0:
                    now = time.monotonic()
                    target = wall0 + (sim.t - sim0) / rtf
                    if now - target > MAX_LAG:  # cannot keep pace: say so, re-anchor instead of bursting
                        self.slips += 1
                        wall0, sim0 = now, sim.t
                    else:  # behind by less: catch up, but never faster than CATCH_UP x the pace
                        wake = max(target, released + h / (rtf * CATCH_UP))
                        if wake > now:
                            time.sleep(wake - now)
                    released = time.monotonic()
                now = time.monotonic()
                if now - win_wall >= 1.0:
                    achieved = (sim.t - win_sim) / (now - win_wall)
                    values = dict(sim_time=f"{sim.t + self.t_offset:.3f}", last_step=self.last_step,
                                  achieved_rtf=f"{achieved:.3f}", requested_rtf=rtf, slips=self.slips,
                                  published=self.published,
                                  sprocket_speed=f"{getattr(sim, 'sprocket_speed', float('nan')):.4f}")
                    if rtf > 0 and achieved < 0.95 * rtf:
                        self.health.set("pace", WARN, f"cannot keep pace: achieved real-time factor "
                                        f"{achieved:.2f} < requested {rtf:g}", **values)
                    else:
                        self.health.set("pace", OK, "keeping pace" if rtf > 0 else "free running", **values)
                    win_wall, win_sim = now, sim.t
            self.health.set("simulation", OK, "finished", sim_time=f"{sim.t + self.t_offset:.3f}",
                            last_step=getattr(self, "last_step", -1), published=self.published)
        except SimulationDiverged as e:
            self.health.set("simulation", ERROR, f"diverged: {e}")
            self.node.get_logger().error(f"simulation diverged: {e}")
            self.exit_code = EXIT_DIVERGED
        finally:
            self.diag.publish()
            self._stop.set()

    def stop(self) -> None:
        self._stop.set()
        self._running.set()


def _make(ros_args, own) -> int:
    import rclpy
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor

    from track_twin.params import load_suite_params

    suite_cfg, _ = load_suite_params(own.params)
    rclpy.init(args=["track-sim-node", *ros_args])
    node = rclpy.create_node(NAME)
    sn = SimNode(node, suite_cfg, own.wait_subscribers, own.wait_timeout, own.wait_others)
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    sn.thread.start()
    try:
        while not sn._stop.is_set():
            ex.spin_once(timeout_sec=0.05)
        # let the last diagnostics and reliable samples go out before leaving
        end = time.monotonic() + 0.5
        while time.monotonic() < end:
            ex.spin_once(timeout_sec=0.05)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        sn.stop()
        sn.thread.join(timeout=5.0)
        node.destroy_node()
    return sn.exit_code


def _add_args(p) -> None:
    p.add_argument("--wait-subscribers", type=int, default=0,
                   help="wait until this many subscriptions matched each state topic before the first sample")
    p.add_argument("--wait-others", type=int, default=0,
                   help="wait until this many subscriptions matched each other topic (/clock, /joint_states, ...)")
    p.add_argument("--wait-timeout", type=float, default=30.0, help="seconds to wait for them (then exit 4)")


def main(argv=None) -> int:
    return run_node(_make, argv, __doc__.splitlines()[0], "track-sim-node", _add_args)


if __name__ == "__main__":
    import sys

    sys.exit(main())
