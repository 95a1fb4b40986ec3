"""``track-stress-node``: link stresses from the simulation's per-step loads, live.

A thin shell over :class:`track_twin.runtime.stress_loop.StressPipeline` (validation, order by
step, the :class:`track_fe.StressEstimator` that the offline ``track-twin simulate`` path runs
too, so a replay gives the live stresses, and every fault on /diagnostics):

1. subscribes to ``/track/link_loads`` (raw CDR, read straight into numpy by
   :mod:`track_twin.flat_cdr`): the loads of every link at each integration step since the
   previous sample;
2. hands each block to the pipeline, which drops a bad one and advances the modal filters of every
   monitored link through every integration step of it;
3. publishes ``/track/link_stress`` with the same ``step`` and stamp: the stress of the block's last
   step and ``von_mises_peak``, the largest von Mises stress over its steps (and, if
   ``quasi_static``, a second message with the static analysis, ``quasi_static: true``).

Faults on /diagnostics: each kind has its own status ``track_stress_node: fault <kind>`` (WARN,
or ERROR for an estimator failure), whose message names the fault, the topic/field or step, and
the running count (``(<kind> xN)``, also in the value ``count_<kind>``); it returns to OK after
:data:`~track_twin.runtime.stress_loop.FAULT_HOLD` s without a new one (the count stays). Kinds:
the validation kinds of :mod:`track_twin.runtime.validate`; ``duplicate``, ``late``
(out-of-order), ``overflow``, ``rewind`` of :mod:`track_twin.runtime.sync`;
``gap``, ``restart`` of the estimator; ``burst``; ``foreign`` (a message of another run than
the ``run_id`` parameter that ``track-twin up`` hands the node: dropped before it touches
anything); ``estimator`` and ``non_finite_state`` (ERROR;
the filters restart, nothing is published for that instant). ``track_stress_node: filter`` shows
the filter state, ``track_stress_node: output`` the counters, pending steps and latency.

Lost samples: a gap of k samples is reported and the filters advance across it as one interval
with the forcing taken linear between the two known instants; a gap longer than
``estimator.max_gap`` of link_fe.yaml restarts the filters. Late start (and restart): the filters
start at the static deflection of the first instant received; the first
``StressEstimator.warmup_steps`` samples carry ``warmup: true``.

Latency on ``output``: ``latency_p50_ms``/``latency_p99_ms`` from the callback of an instant's first
message to the publication of its LinkStress (processing); ``reception_latency_*`` from the DDS
reception of that message, so time waiting in the reader's queue counts too.

Namespaces: its topics are the suite table's under the node's namespace (``--ros-args -r
__ns:=/NAME``: ``/NAME/track/link_loads`` in, ``/NAME/track/link_stress`` out).

Time: every LinkStress carries its instant's sim time (the input's stamp), and /diagnostics the
sim time of the last stress published (0 before the first), as the simulation node stamps its own.
The node subscribes to no ``/clock`` (no ``use_sim_time``): rclpy's time source would wake the
executor for every instant's /clock message, ~13 % of the node's CPU (measured).

``--wait-subscribers N`` / ``--wait-node NAME`` (repeatable): subscribe to the loads only once N
subscriptions matched ``/track/link_stress``, each named node (``track-twin up``: the launcher's
``track_twin_launcher_steps`` and the recorder ``track_record``) subscribed to it, and every
subscription the ROS graph shows on it matched, so nothing it computes goes unrecorded, also after
a restart, and a stranger's early subscription cannot stand in for the recorder; exit 4 if that
takes longer than ``--wait-timeout``.
"""

from __future__ import annotations

import collections
import time
from collections.abc import Sequence

from rclpy.node import Node

from track_core.contract import EXIT_DISCOVERY, EXIT_OK, STRESS_NODE, BodyNumbering, Topics
from track_twin.flat_cdr import FlatDecodeError, decode, plan_of
from track_twin.nodes.common import (
    DiagnosticsPublisher,
    declare_run_id,
    declare_section,
    matched_publishers,
    run_node,
    take_queued,
    unmatched_subscribers,
)
from track_twin.runtime.health import ERROR, OK, HealthStatus
from track_twin.runtime.stress_loop import Arrival, StressPipeline
from track_twin.streams import link_stress_cdr
from track_twin.topics import message_class, qos_profile, resolve, topic

NAME = STRESS_NODE


class StressNode(Node):
    """The stress node (see module doc); keyword arguments go to ``rclpy.node.Node``."""

    def __init__(self, suite_cfg, wait_subscribers: int = 0, wait_timeout: float = 30.0,
                 wait_nodes: Sequence[str] = (), **node_kw):
        from rclpy.clock import Clock, ClockType

        from track_twin.suite_config import stress_estimator, vehicle_of

        super().__init__(NAME, **node_kw)
        p = declare_section(self, suite_cfg, "stress_node")
        est = stress_estimator(suite_cfg, p["link_config"], p["monitored_links"])
        _warm(est)
        self.health = HealthStatus(NAME)
        self.realtime_priority = p["realtime_priority"]  # for the process (run_node), SCHED_RR
        self.health.set("input", OK, "waiting for link loads")
        self.health.set("filter", OK, "at rest (no input yet)", warmup_steps=est.warmup_steps)
        nominal = float(suite_cfg.sim_node.publish_rate_hz) * float(suite_cfg.sim_node.real_time_factor)
        self.pipeline = StressPipeline(est, BodyNumbering.of_vehicle(vehicle_of(suite_cfg)[1]), nominal, self.health,
                                       quasi_static=p["quasi_static"], max_pending=2 * topic(Topics.LINK_LOADS).depth,
                                       run_id=declare_run_id(self))
        self._sim_time = 0.0  # s: the stamp of the last stress published (its /diagnostics' stamp)
        self.diag = DiagnosticsPublisher(self, self.health, suite_cfg.diagnostics.period,
                                         sim_time=lambda: self._sim_time)
        ls = topic(Topics.LINK_STRESS)
        self.pub = self.create_publisher(message_class(ls.type_name), resolve(ls.name, self.get_namespace()),
                                         qos_profile(ls))
        self.subs: list = []
        self._marks: collections.deque = collections.deque([(time.perf_counter(), 0)])
        self.exit_code = EXIT_OK
        self.done = False
        # wall clock: a paused or stalled twin must still report
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(min(0.2, suite_cfg.diagnostics.period), self._report, clock=self._steady)
        self._wait = (int(wait_subscribers), time.monotonic() + wait_timeout, wait_timeout)
        self._matched_from: tuple[int, list[str]] = (-1, [])  # (publisher count, their nodes) last asked
        self._wait_nodes = tuple(wait_nodes)

    # ---- life cycle -------------------------------------------------------------------------------
    def start(self) -> None:
        if self._wait[0] > 0 or self._wait_nodes:
            who = ", ".join(self._wait_nodes) or f"{self._wait[0]} subscriber(s)"
            self.health.set("input", OK, f"waiting for {who} on {Topics.LINK_STRESS}")
            self._wait_timer = self.create_timer(0.02, self._check_matched, clock=self._steady)
        else:
            self._subscribe()

    def stop(self) -> None:
        self.diag.publish()

    def _subscribe(self) -> None:
        from track_msgs.msg import LinkLoads

        self._plan = plan_of(LinkLoads)
        t = topic(Topics.LINK_LOADS)
        self.sub = self.create_subscription(LinkLoads, resolve(t.name, self.get_namespace()), self._take,
                                            qos_profile(t), raw=True)
        self.subs.append(self.sub)
        self.health.set("input", OK, "waiting for link loads")

    def _check_matched(self) -> None:
        """Go once the output has its subscribers (:func:`~track_twin.nodes.common.unmatched_subscribers`:
        the ``--wait-subscribers`` count, every ``--wait-node`` by name, and every QoS-compatible
        subscription the graph shows, so a test's or a dashboard's cannot stand in for the recorder)."""
        need, deadline, timeout = self._wait
        short = unmatched_subscribers(self, self.pub, self._wait_nodes, need)
        if not short:
            self.destroy_timer(self._wait_timer)
            self._subscribe()
        elif time.monotonic() > deadline:
            self.destroy_timer(self._wait_timer)
            self.health.set("input", ERROR, f"subscribers did not match within {timeout:g} s: {short}")
            self.exit_code = EXIT_DISCOVERY
            self.done = True

    # ---- input --------------------------------------------------------------------------------------
    def _take(self, raw: bytes, info) -> None:
        """The subscription's callback: this message, then whatever queued behind it (up to
        :data:`DRAIN_LIMIT`, :func:`~track_twin.nodes.common.take_queued`): one executor wake-up
        (its wait set rebuilt in Python, ~30 % of this node's CPU in a profile) per burst."""
        self._take_one(raw, info)
        take_queued(self.sub, self._take_one, DRAIN_LIMIT)

    def _take_one(self, raw: bytes, info) -> None:
        taken = time.perf_counter()
        try:
            stamp_ns, _, cols = decode(raw, self._plan)
        except FlatDecodeError as e:
            self.pipeline.faults.fault("length_mismatch", f"{Topics.LINK_LOADS}: {e}; message dropped")
            return
        arrival = Arrival(cols, stamp_ns, taken, info.get("received_timestamp", 0) or time.time_ns())
        run = self.pipeline.run_id or int(cols.get("run_id", 0))  # alone (0): the input's run
        for step, t, outs in self.pipeline.take(cols["step"], arrival, info.get("source_timestamp", 0)):
            for c in outs:
                self.pub.publish(link_stress_cdr(c, step, t, run))
            self._sim_time = t

    # ---- diagnostics --------------------------------------------------------------------------------
    def _report(self) -> None:
        self.health.set("publisher", OK, Topics.LINK_STRESS, matched_subscribers=self.pub.get_subscription_count())
        if self.subs:  # the launcher starts the simulation once this names the simulation node
            count = self.subs[0].get_publisher_count()
            if count != self._matched_from[0] or not self._matched_from[1]:  # the graph query only on a change
                self._matched_from = (count, matched_publishers(self, self.subs[0]))
            self.health.set("subscriber", OK, Topics.LINK_LOADS, matched_from=",".join(self._matched_from[1]))
        now = time.perf_counter()
        marks = self._marks
        marks.append((now, self.pipeline.arrived))
        while len(marks) > 2 and now - marks[1][0] >= 1.0:
            marks.popleft()
        rate = (marks[-1][1] - marks[0][1]) / max(1e-9, now - marks[0][0])
        self.pipeline.report(rate)


DRAIN_LIMIT = 50
"""Messages a callback takes behind its own before it returns to the executor (its timers: the
diagnostics and the 5 Hz report), 0.2 s of instants at 250 Hz."""


def _warm(est) -> None:
    """Run the estimator once on a synthetic block and reset it, so its compiled kernels are
    loaded before the first real message (else the first samples wait for the JIT and arrive
    late in a burst)."""
    from track_fe.synthetic import synthetic_block

    block = synthetic_block(dt=est.step_dt)
    est.update_block(block, est.stride)
    est.update_block(block, 2 * est.stride)
    est.static_block(block, 0)
    est.reset()


def _add_args(p) -> None:
    p.add_argument("--wait-subscribers", type=int, default=0,
                   help="subscribe to the state topics only once this many subscriptions matched /track/link_stress")
    p.add_argument("--wait-node", action="append", default=[], metavar="NAME",
                   help="... and once this node (in the stress node's namespace) subscribed and matched it; "
                        "repeatable (another node's subscription does not stand in for it, as one would for a count)")
    p.add_argument("--wait-timeout", type=float, default=30.0, help="seconds to wait for them (then exit 4)")


def main(argv=None) -> int:
    return run_node(lambda cfg, own, **kw: StressNode(cfg, own.wait_subscribers, own.wait_timeout, own.wait_node, **kw),
                    argv, __doc__.splitlines()[0], "track-stress-node", _add_args)


if __name__ == "__main__":
    import sys

    sys.exit(main())
