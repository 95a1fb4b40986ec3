"""``track-stress-node``: link stresses from the simulation's state topics, live.

A thin shell over :class:`track_fe.StressEstimator` (the same object the offline ``track-twin
simulate`` path uses, so a replay gives the live stresses):

1. subscribes to ``/track/body_states``, ``/track/contacts``, ``/track/joint_forces`` and pairs the
   three messages of one ``step`` exactly (:class:`track_twin.sync.StepSync`);
2. checks them (:func:`track_twin.validate.check_columns`): NaN/inf, absurd magnitudes, ragged
   arrays, unknown ids are counted, reported on /diagnostics naming the fault, and the whole
   instant is dropped (its other messages too);
3. advances the modal filter bank of every monitored link and publishes ``/track/link_stress``
   with the same ``step`` and stamp (and, if ``quasi_static``, a second message with the static
   analysis, ``quasi_static: true``).

Faults on /diagnostics: each kind has its own status ``track_stress_node: fault <kind>`` (WARN, or
ERROR for an estimator failure), whose message names the fault, the topic/field or step, and the
running count (``(<kind> xN)``, also in the value ``count_<kind>``); it returns to OK after
:data:`FAULT_HOLD` s without a new one (the count stays). Kinds: the validation kinds of
:mod:`track_twin.validate`; ``duplicate``, ``late`` (out-of-order), ``incomplete``, ``overflow``,
``rewind`` of :mod:`track_twin.sync`; ``gap``, ``restart`` of the estimator; ``burst``;
``estimator`` and ``non_finite_state`` (ERROR; the filters restart, nothing is published for that
instant). ``track_stress_node: filter`` shows the filter state (``q_finite``, ``q_max_abs``,
samples since the (re)start, ``warmup_steps``), ``track_stress_node: output`` the counters,
pending steps and latency.

Lost samples: the estimator measures the step jump between two consecutive instants; a gap of k
samples is reported (count on /diagnostics) and the filters advance across it as one interval of
(k+1) sample periods with the forcing taken linear between the two known instants (exact for that
forcing, so the state stays finite and valid); a gap longer than ``estimator.max_gap`` of
link_fe.yaml restarts the filters. Late start (and restart): the filters start at rest (zero modal
velocity, at the static deflection of the first instant received); the first
``StressEstimator.warmup_steps`` samples (``estimator.warmup_*`` of link_fe.yaml: 25 samples =
0.1 s at 250 Hz with the shipped config) carry ``warmup: true``. Out-of-order and duplicate steps are
dropped and counted; a step further back than ``max_gap`` (a restarted publisher) restarts the
synchroniser and the filters. A burst (instants *sent* faster than 3x the nominal rate over
0.1 s, from the DDS source timestamps) is reported once per burst; its samples are processed.

Latency on ``output``: ``latency_p50_ms``/``latency_p99_ms`` from the callback of an instant's first
message to the publication of its LinkStress (processing); ``reception_latency_p50_ms``/``_p99_ms``
from the DDS reception of that message (its ``received_timestamp``), so time waiting in the
reader's queue counts too (a backlog shows there first).

``--wait-subscribers N``: subscribe to the state topics only once N subscriptions matched
``/track/link_stress`` (e.g. the launcher and the recorder) and so did every subscription the
ROS graph shows on it, so nothing it computes goes unrecorded, also after a restart; exit 4 if
that takes longer than ``--wait-timeout``.
"""

from __future__ import annotations

import collections
import math
import time

import numpy as np

from track_twin.diagnostics import ERROR, OK, WARN, DiagnosticsPublisher, HealthStatus
from track_twin.nodeutil import EXIT_DISCOVERY, EXIT_OK, declare_section, run_node
from track_twin.topics import STATE_TOPICS, message_class, qos_profile, topic

NAME = "track_stress_node"
FAULT_HOLD = 10.0
"""Seconds (wall) a fault status stays WARN/ERROR after the last fault of its kind."""
BURST_FACTOR, BURST_END_FACTOR, BURST_WINDOW = 3.0, 1.5, 0.1


class StressNode:
    def __init__(self, node, suite_cfg, wait_subscribers: int = 0, wait_timeout: float = 30.0):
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
        self.sync = StepSync(STATE_TOPICS, max_pending=2 * topic(STATE_TOPICS[0]).depth,
                             rewind_steps=int(math.ceil(self.est.max_gap / self.est.step_dt)))
        self.health = HealthStatus(NAME)
        self.health.set("input", OK, "waiting for state topics")
        self.health.set("filter", OK, "at rest (no input yet)", warmup_steps=self.est.warmup_steps)
        self.diag = DiagnosticsPublisher(node, self.health, suite_cfg.diagnostics.period)
        ls = topic("/track/link_stress")
        self.pub = node.create_publisher(message_class(ls.type_name), ls.name, qos_profile(ls))
        self.subs = []
        self.samples = 0
        self.latency = collections.deque(maxlen=2000)
        self.reception_latency = collections.deque(maxlen=2000)
        self.arrived = 0                                    # state messages received
        self._arrival_marks: collections.deque = collections.deque([(time.perf_counter(), 0)])
        self._sync_seen: dict[str, int] = {}
        self._fault_time: dict[str, float] = {}
        self._src = collections.deque(maxlen=max(10, int(round(BURST_WINDOW * self.nominal_rate))))
        self._burst = False
        self._burst_peak = 0.0
        self.exit_code = EXIT_OK
        self.done = False
        from rclpy.clock import Clock, ClockType

        # wall clock: under use_sim_time a ROS timer would not fire before the first /clock
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        node.create_timer(min(0.2, suite_cfg.diagnostics.period), self._report, clock=steady)
        self.wait_subscribers = int(wait_subscribers)
        if self.wait_subscribers > 0:
            self._wait_deadline = time.monotonic() + wait_timeout
            self._wait_timeout = wait_timeout
            self.health.set("input", OK, f"waiting for {self.wait_subscribers} subscriber(s) of /track/link_stress")
            self._unmatched_since: float | None = None
            self._wait_timer = node.create_timer(0.02, self._check_matched, clock=steady)
        else:
            self._subscribe()

    def _subscribe(self) -> None:
        for name in STATE_TOPICS:
            t = topic(name)
            self.subs.append((name, self.node.create_subscription(message_class(t.type_name), name,
                                                                  self._callback(name), qos_profile(t))))
        self.health.set("input", OK, "waiting for state topics")

    def _check_matched(self) -> None:
        """Go once N subscriptions matched and every subscription the graph shows on the topic did
        (another subscriber, e.g. a test's or a dashboard's, must not stand in for the recorder);
        one that stays unmatched for 3 s (incompatible QoS) is not waited for."""
        n = self.pub.get_subscription_count()
        me = (self.node.get_namespace(), self.node.get_name())
        shown = sum(1 for i in self.node.get_subscriptions_info_by_topic(self.pub.topic_name)
                    if (i.node_namespace, i.node_name) != me)
        now = time.monotonic()
        if n >= self.wait_subscribers and n < shown and self._unmatched_since is None:
            self._unmatched_since = now
        if n >= self.wait_subscribers and (n >= shown or now - self._unmatched_since > 3.0):
            self.node.destroy_timer(self._wait_timer)
            self._subscribe()
        elif now > self._wait_deadline:
            self.node.destroy_timer(self._wait_timer)
            self.health.set("input", ERROR, f"/track/link_stress matched {n}/{self.wait_subscribers} subscribers "
                            f"within {self._wait_timeout:g} s")
            self.diag.publish()
            self.exit_code = EXIT_DISCOVERY
            self.done = True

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

    # ---- faults -------------------------------------------------------------------------------
    def _fault(self, kind: str, message: str, level: int = WARN, by: int = 1, **values) -> int:
        self._fault_time[kind] = time.monotonic()
        return self.health.fault(kind, f"fault {kind}", message, level=level, by=by, **values)

    # ---- input --------------------------------------------------------------------------------
    def _callback(self, name: str):
        def cb(msg, info):
            self._take(name, msg, info)
            # the other messages of the instant are usually queued by now: take them here rather
            # than one executor wake-up each (~0.1 ms apiece at 3 x 500 messages/s)
            for other, sub in self.subs:
                if other != name:
                    while (got := sub.handle.take_message(sub.msg_type, False)) is not None:
                        self._take(other, *got)
        return cb

    def _take(self, name: str, msg, info) -> None:
        if name == STATE_TOPICS[0]:
            self._burst_check(info.get("source_timestamp", 0))
        self._on_message(name, msg, info)

    def _burst_check(self, src_ns: int) -> None:
        """Instants sent faster than BURST_FACTOR x nominal over BURST_WINDOW s: one fault per burst."""
        d = self._src
        if self.nominal_rate <= 0 or not src_ns:
            return
        d.append(src_ns)
        if len(d) < d.maxlen:
            return
        span = (d[-1] - d[0]) * 1e-9
        rate = (len(d) - 1) / span if span > 0 else math.inf
        if not self._burst:
            if rate > BURST_FACTOR * self.nominal_rate:
                self._burst, self._burst_peak = True, rate
                self._fault("burst", f"burst: instants sent at {rate:.0f}/s against nominal "
                            f"{self.nominal_rate:.0f}/s", rate_hz=f"{rate:.0f}")
        else:
            self._burst_peak = max(self._burst_peak, rate)
            if rate < BURST_END_FACTOR * self.nominal_rate:
                self._burst = False
            self._fault_time["burst"] = time.monotonic()

    def _on_message(self, name: str, msg, info) -> None:
        from track_twin.convert import time_ns, to_columns
        from track_twin.validate import check_columns

        recv = time.perf_counter()
        self.arrived += 1
        dds_recv = info.get("received_timestamp", 0) or time.time_ns()
        cols = to_columns(msg)
        bad = check_columns(name, cols)
        if bad:
            self.sync.reject(msg.step)
            self._fault(bad[0], f"{bad[1]}; instant at step {msg.step} dropped")
            return
        for step, msgs in self.sync.add(name, msg.step, (cols, time_ns(msg.header.stamp), recv, dds_recv)):
            self._process(step, msgs)

    def _process(self, step: int, msgs: dict) -> None:
        from track_twin.streams import link_stress_msg

        (bodies, t_ns, *_), (contacts, *_), (joints, *_) = (msgs[t] for t in STATE_TOPICS)
        t = t_ns * 1e-9
        est = self.est
        restarts = est.restarts
        try:
            cols = est.update(bodies, contacts, joints, step)
        except (ValueError, FloatingPointError) as e:  # validate should have caught it: say so, go on
            self._fault("estimator", f"estimator rejected step {step}: {e}", level=ERROR)
            return
        q = est.q
        if not (np.isfinite(q).all() and np.isfinite(cols["von_mises"]).all()):
            lost, n = est.lost_samples, est.restarts
            est.reset()  # the filters restart at the next instant
            est.lost_samples, est.restarts = lost, n + 1
            self._fault("non_finite_state", f"filter state not finite after step {step}: filters reset, "
                        "nothing published for it", level=ERROR)
            return
        if est.last_gap:
            self._fault("gap", f"{est.last_gap} sample(s) lost before step {step}; filters advanced across the "
                        "gap with linear forcing", lost_total=est.lost_samples)
        if est.restarts > restarts:
            self._fault("restart", f"filters restarted at step {step} (gap longer than {est.max_gap} s or step "
                        "went back); warm-up again")
        self.pub.publish(link_stress_msg(cols, step, t))
        if self.p["quasi_static"]:
            self.pub.publish(link_stress_msg(est.static(bodies, contacts, joints, step), step, t))
        self.samples += 1
        self.latency.append(time.perf_counter() - min(m[2] for m in msgs.values()))
        self.reception_latency.append((time.time_ns() - min(m[3] for m in msgs.values())) * 1e-9)

    # ---- diagnostics --------------------------------------------------------------------------
    def _report(self) -> None:
        from track_twin.sync import FAULT_KINDS

        self.health.set("publisher", OK, "/track/link_stress", matched_subscribers=self.pub.get_subscription_count())
        now = time.perf_counter()
        marks = self._arrival_marks
        marks.append((now, self.arrived))
        while len(marks) > 2 and now - marks[1][0] >= 1.0:
            marks.popleft()
        rate = (marks[-1][1] - marks[0][1]) / max(1e-9, now - marks[0][0]) / len(STATE_TOPICS)
        lat = np.array(self.latency) * 1e3 if self.latency else np.zeros(1)
        rlat = np.array(self.reception_latency) * 1e3 if self.reception_latency else np.zeros(1)
        est = self.est
        values = dict(samples=self.samples, lost_samples=est.lost_samples, pending=self.sync.pending,
                      latency_p50_ms=f"{np.percentile(lat, 50):.3f}", latency_p99_ms=f"{np.percentile(lat, 99):.3f}",
                      latency_max_ms=f"{lat.max():.3f}", reception_latency_p50_ms=f"{np.percentile(rlat, 50):.3f}",
                      reception_latency_p99_ms=f"{np.percentile(rlat, 99):.3f}", input_rate_hz=f"{rate:.1f}",
                      **{f"sync_{k}": v for k, v in self.sync.counts.items()},
                      faults=sum(self.health.faults.values()), burst_peak_rate_hz=f"{self._burst_peak:.0f}")
        what = {"duplicate": "duplicate message(s) dropped", "late": "out-of-order step(s) dropped",
                "incomplete": "step(s) with a missing topic dropped", "overflow": "pending steps overflowed",
                "rewind": "step went back (publisher restarted?): synchroniser and filters start over"}
        counts = self.sync.counts
        for kind in FAULT_KINDS:
            n = counts[kind] - (counts["joined"] if kind == "incomplete" else 0)  # joining mid-stream: no fault
            new = n - self._sync_seen.get(kind, 0)
            if new > 0:
                self._sync_seen[kind] = n
                self._fault(kind, f"{new} {what[kind]} (last released step {self.sync.last_released})", by=new)
        mono = time.monotonic()
        for kind, t_last in self._fault_time.items():
            if mono - t_last > FAULT_HOLD and not (kind == "burst" and self._burst):
                n = self.health.faults[kind]
                self.health.set(f"fault {kind}", OK, f"no {kind} for {FAULT_HOLD:g} s ({n} in total)",
                                **{f"count_{kind}": n})
        if self.samples:
            self.health.set("input", OK, "receiving", input_rate_hz=f"{rate:.1f}")
            self.health.set("output", OK, "publishing", **values)
        q = est.q
        if q is not None:
            finite = bool(np.isfinite(q).all())
            self.health.set("filter", OK if finite else ERROR, "finite" if finite else "NOT FINITE",
                            q_finite=finite, q_max_abs=f"{float(np.abs(q).max()):.6g}",
                            samples_since_start=est.samples, warmup_steps=est.warmup_steps,
                            warming_up=est.samples < est.warmup_steps, restarts=est.restarts)


def _make(ros_args, own) -> int:
    import rclpy
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor

    from track_twin.params import load_suite_params

    suite_cfg, _ = load_suite_params(own.params)
    rclpy.init(args=["track-stress-node", *ros_args])
    from rclpy.parameter import Parameter

    node = rclpy.create_node(NAME, parameter_overrides=[Parameter("use_sim_time", Parameter.Type.BOOL, True)])
    sn = StressNode(node, suite_cfg, own.wait_subscribers, own.wait_timeout)
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    try:
        while not sn.done:
            ex.spin_once(timeout_sec=0.1)
        end = time.monotonic() + 0.3  # let the last diagnostics go out
        while time.monotonic() < end:
            ex.spin_once(timeout_sec=0.05)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
    return sn.exit_code


def _add_args(p) -> None:
    p.add_argument("--wait-subscribers", type=int, default=0,
                   help="subscribe to the state topics only once this many subscriptions matched /track/link_stress")
    p.add_argument("--wait-timeout", type=float, default=30.0, help="seconds to wait for them (then exit 4)")


def main(argv=None) -> int:
    return run_node(_make, argv, __doc__.splitlines()[0], "track-stress-node", _add_args)


if __name__ == "__main__":
    import sys

    sys.exit(main())
