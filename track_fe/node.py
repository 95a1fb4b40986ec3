"""``track-stress-node``: link stresses from the simulation's state topics, live.

A thin shell over :class:`track_fe.StressEstimator` (the same object the offline ``track-twin
simulate`` path uses, so a replay gives the live stresses):

1. subscribes to ``/track/body_states``, ``/track/contacts``, ``/track/joint_forces`` and pairs the
   three messages of one ``step`` exactly (:class:`track_twin.sync.StepSync`);
2. checks them (:func:`track_twin.validate.check_columns`): NaN/inf, ragged arrays, unknown ids
   are counted, reported on /diagnostics naming the fault, and the message is dropped;
3. advances the modal filter bank of every monitored link and publishes ``/track/link_stress``
   with the same ``step`` and stamp (and, if ``quasi_static``, a second message with the static
   analysis, ``quasi_static: true``).

Lost samples: the estimator measures the step jump between two consecutive instants; a gap of k
samples is reported (count on /diagnostics) and the filters advance across it as one interval of
(k+1) sample periods with the forcing taken linear between the two known instants (exact for that
forcing, so the state stays finite and valid); a gap longer than ``estimator.max_gap`` of
link_fe.yaml restarts the filters. Late start: the filters start at rest (zero modal velocity, at
the static deflection of the first instant received); the first ``estimator.warmup_steps``
samples carry ``warmup: true``. Out-of-order and duplicate steps are dropped and counted; a burst
(arrival rate above 3x the nominal rate) is reported.
"""

from __future__ import annotations

import collections
import time

import numpy as np

from track_twin.diagnostics import OK, WARN, DiagnosticsPublisher, HealthStatus
from track_twin.nodeutil import declare_section, run_node
from track_twin.topics import STATE_TOPICS, message_class, qos_profile, topic

NAME = "track_stress_node"


class StressNode:
    def __init__(self, node, suite_cfg):
        from track_fe import LinkModel, StressEstimator
        from track_sim.config import load_vehicle_config
        from track_twin.params import parse_link_list, resolve_config_path
        from track_twin.sync import StepSync

        self.node = node
        p = declare_section(node, suite_cfg, "stress_node")
        self.p = p
        self.rate = float(suite_cfg.sim_node.publish_rate_hz)
        self.nominal_rate = self.rate * float(suite_cfg.sim_node.real_time_factor)
        vcfg, _ = load_vehicle_config(resolve_config_path(suite_cfg.sim_node.vehicle_config))
        self.links = parse_link_list(p["monitored_links"])
        link = LinkModel.from_yaml(resolve_config_path(p["link_config"]))
        self.est = StressEstimator(link, links=self.links, dt=1.0 / self.rate, gravity=vcfg.simulation.gravity,
                                   step_dt=vcfg.simulation.dt)
        self._warm_estimator()
        self.sync = StepSync(STATE_TOPICS, max_pending=2 * topic(STATE_TOPICS[0]).depth)
        self.health = HealthStatus(NAME)
        self.health.set("input", OK, "waiting for state topics")
        self.diag = DiagnosticsPublisher(node, self.health, suite_cfg.diagnostics.period)
        ls = topic("/track/link_stress")
        self.pub = node.create_publisher(message_class(ls.type_name), ls.name, qos_profile(ls))
        self.subs = []
        for name in STATE_TOPICS:
            t = topic(name)
            self.subs.append(node.create_subscription(message_class(t.type_name), name,
                                                      self._callback(name), qos_profile(t)))
        self.samples = 0
        self.last_step = -1
        self.latency = collections.deque(maxlen=2000)
        self.arrivals = collections.deque(maxlen=10000)
        self._sync_seen: dict[str, int] = {}
        from rclpy.clock import Clock, ClockType

        # wall clock: under use_sim_time a ROS timer would not fire before the first /clock
        node.create_timer(min(0.2, suite_cfg.diagnostics.period), self._report,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))

    def _warm_estimator(self) -> None:
        """Run the estimator once on a synthetic instant and reset it, so its compiled kernels are
        loaded before the first real message (else the first samples wait for the JIT and arrive
        late in a burst)."""
        from track_fe.synthetic import synthetic_instant

        b, c, j = synthetic_instant()
        self.est.update(b, c, j, 0)
        self.est.update(b, c, j, self.est.stride)
        self.est.static(b, c, j, 0)
        self.est.reset()

    def _callback(self, name: str):
        def cb(msg):
            self._on_message(name, msg)
            self._drain()
        return cb

    def _drain(self, limit: int = 60) -> None:
        """Take the messages already waiting on the state subscriptions right here, instead of one
        executor dispatch each (rclpy spends ~0.1-0.2 ms per dispatch: at 3 x 500 Hz that is most of
        the latency budget). Bounded, so timers and services still get their turn."""
        for _ in range(limit):
            took = False
            for name, sub in zip(STATE_TOPICS, self.subs):
                with sub.handle:
                    got = sub.handle.take_message(sub.msg_type, False)
                if got is not None:
                    took = True
                    self._on_message(name, got[0])
            if not took:
                return

    def _on_message(self, name: str, msg) -> None:
        from track_twin.convert import time_ns, to_columns
        from track_twin.validate import check_columns

        recv = time.perf_counter()
        self.arrivals.append(recv)
        cols = to_columns(msg)
        bad = check_columns(name, cols)
        if bad:
            self.health.fault(bad[0], "input", f"dropped: {bad[1]}")
            return
        for step, msgs in self.sync.add(name, msg.step, (cols, time_ns(msg.header.stamp), recv)):
            self._process(step, msgs)

    def _process(self, step: int, msgs: dict) -> None:
        from track_twin.streams import link_stress_msg

        (bodies, t_ns, _), (contacts, _, _), (joints, _, _) = (msgs[t] for t in STATE_TOPICS)
        t = t_ns * 1e-9
        restarts = self.est.restarts
        cols = self.est.update(bodies, contacts, joints, step)
        if self.est.last_gap:
            self.health.fault("gap", "input", f"{self.est.last_gap} sample(s) lost before step {step}; filters "
                              "advanced across the gap with linear forcing", lost_total=self.est.lost_samples)
        if self.est.restarts > restarts:
            self.health.fault("restart", "input", f"filters restarted at step {step} (gap longer than "
                              f"{self.est.max_gap} s or step went back)")
        self.pub.publish(link_stress_msg(cols, step, t))
        if self.p["quasi_static"]:
            self.pub.publish(link_stress_msg(self.est.static(bodies, contacts, joints, step), step, t))
        self.samples += 1
        self.last_step = step
        first_recv = min(m[2] for m in msgs.values())
        self.latency.append(time.perf_counter() - first_recv)

    def _report(self) -> None:
        self.health.set("publisher", OK, "/track/link_stress", matched_subscribers=self.pub.get_subscription_count())
        now = time.perf_counter()
        rate = sum(1 for a in self.arrivals if a > now - 1.0) / len(STATE_TOPICS)
        lat = np.array(self.latency) * 1e3 if self.latency else np.zeros(1)
        values = dict(samples=self.samples, last_step=self.last_step, lost_samples=self.est.lost_samples,
                      pending=self.sync.pending,
                      latency_p50_ms=f"{np.percentile(lat, 50):.3f}", latency_p99_ms=f"{np.percentile(lat, 99):.3f}",
                      input_rate_hz=f"{rate:.1f}", **{f"sync_{k}": v for k, v in self.sync.counts.items()})
        for kind in ("duplicate", "late", "incomplete", "overflow"):
            new = self.sync.counts[kind] - self._sync_seen.get(kind, 0)
            if new > 0:
                self._sync_seen[kind] = self.sync.counts[kind]
                what = {"duplicate": "duplicate step(s) dropped", "late": "out-of-order step(s) dropped",
                        "incomplete": "step(s) with a missing topic dropped",
                        "overflow": "pending steps overflowed"}[kind]
                self.health.fault(kind, "sync", f"{new} {what}", level=WARN, count=self.sync.counts[kind])
        if self.nominal_rate > 0 and rate > 3.0 * self.nominal_rate:
            self.health.fault("burst", "rate", f"burst: {rate:.0f} instants/s against nominal "
                              f"{self.nominal_rate:.0f}/s", level=WARN)
        elif self.samples:
            self.health.set("rate", OK, "nominal", input_rate_hz=f"{rate:.1f}")
        if self.samples:
            self.health.set("output", OK, "publishing", **values)


def _make(ros_args, own) -> int:
    import rclpy
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor

    from track_twin.params import load_suite_params

    suite_cfg, _ = load_suite_params(own.params)
    rclpy.init(args=["track-stress-node", *ros_args])
    from rclpy.parameter import Parameter

    node = rclpy.create_node(NAME, parameter_overrides=[Parameter("use_sim_time", Parameter.Type.BOOL, True)])
    StressNode(node, suite_cfg)
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    try:
        ex.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
    return 0


def main(argv=None) -> int:
    return run_node(_make, argv, __doc__.splitlines()[0], "track-stress-node")


if __name__ == "__main__":
    import sys

    sys.exit(main())
