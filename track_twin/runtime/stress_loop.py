"""The stress node's processing, without ROS: LinkLoads blocks in (as columns), LinkStress
columns out, every fault counted and shown on a :class:`~track_twin.runtime.health.HealthStatus`.

Per incoming LinkLoads message (the loads of every link at each integration step since the
previous sample):

0. provenance: with a ``run_id`` (``track-twin up`` hands its run's id to the node), a message of
   another run (another twin or a foreign publisher on the topic) is a ``foreign`` fault (the
   running count and the foreign run id named on /diagnostics) and is dropped before anything
   else sees it: no burst, sync, gap or filter state changes, no output;
1. burst check: instants *sent* faster than :data:`BURST_FACTOR` x the nominal rate over
   :data:`BURST_WINDOW` s, from the DDS source timestamps, are one ``burst`` fault per burst (its
   samples are processed); a burst ends once the rate stayed under :data:`BURST_END_FACTOR` x
   nominal for :data:`BURST_QUIET` s, so a publisher that stalls inside a burst is one burst;
2. validation (:func:`track_twin.runtime.validate.check_loads`): NaN/inf, absurd magnitudes,
   ragged arrays, unknown ids are a fault of their kind, and the message is dropped;
3. order by ``step`` (:class:`track_twin.runtime.sync.StepSync` of the one stream): duplicates,
   late (out-of-order) messages and a publisher that went back (rewind) are faults;
4. the estimator (:class:`track_fe.StressEstimator`) advances the modal filters of every monitored
   link through every integration step of the block: a gap is bridged (``gap`` fault), a long gap
   or a step that goes back restarts the filters (``restart``), a non-finite state resets them
   (``non_finite_state``, ERROR, nothing output for that instant); the static analysis of the
   last step is added when ``quasi_static``.

Fault statuses ``<node>: fault <kind>`` return to OK after :data:`FAULT_HOLD` s without a new one
(:class:`~track_twin.runtime.health.FaultHold`).
"""

from __future__ import annotations

import collections
import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from track_core.contract import Topics
from track_twin.runtime.health import ERROR, OK, FaultHold, HealthStatus
from track_twin.runtime.sync import FAULT_KINDS, StepSync
from track_twin.runtime.validate import check_loads

FAULT_HOLD = 10.0
"""Seconds (wall) a fault status stays WARN/ERROR after the last fault of its kind."""
BURST_FACTOR, BURST_END_FACTOR, BURST_WINDOW, BURST_QUIET = 3.0, 1.5, 0.1, 0.5
SYNC_FAULTS = {"duplicate": "duplicate message(s) dropped", "late": "out-of-order step(s) dropped",
               "incomplete": "step(s) with a missing topic dropped", "overflow": "pending steps overflowed",
               "rewind": "step went back (publisher restarted?): synchroniser and filters start over"}


class BurstDetector:
    """Instants sent faster than ``factor`` x ``nominal_rate`` over ``window`` s (source
    timestamps, ns). :meth:`add` returns the rate when a burst starts, else None; ``active`` while
    it lasts (until the rate has stayed under ``end_factor`` x nominal for ``quiet`` s)."""

    def __init__(self, nominal_rate: float, factor: float = BURST_FACTOR, end_factor: float = BURST_END_FACTOR,
                 window: float = BURST_WINDOW, quiet: float = BURST_QUIET):
        self.nominal, self.factor, self.end_factor = float(nominal_rate), factor, end_factor
        self._src: collections.deque = collections.deque(maxlen=max(10, int(round(window * self.nominal))))
        self._quiet_ns = int(quiet * 1e9)
        self._slow_since: int | None = None   # source ns the rate fell under end_factor in a burst
        self.active = False
        self.peak = 0.0

    def add(self, src_ns: int) -> float | None:
        d = self._src
        if self.nominal <= 0 or not src_ns:
            return None
        d.append(src_ns)
        if len(d) < d.maxlen:
            return None
        span = (d[-1] - d[0]) * 1e-9
        rate = (len(d) - 1) / span if span > 0 else math.inf
        if not self.active:
            if rate > self.factor * self.nominal:
                self.active, self.peak, self._slow_since = True, rate, None
                return rate
            return None
        self.peak = max(self.peak, rate)
        if rate >= self.end_factor * self.nominal:
            self._slow_since = None
        elif self._slow_since is None:
            self._slow_since = src_ns
        elif src_ns - self._slow_since >= self._quiet_ns:
            self.active = False
        return None


@dataclass
class Arrival:
    """One LinkLoads message: its columns (and scalars), header stamp (ns), when the callback got
    it (``perf_counter`` s) and when DDS received it (wall ns)."""

    cols: dict
    stamp_ns: int
    taken: float
    received_ns: int


class StressPipeline:
    """LinkLoads columns in, LinkStress column sets out (see module doc).

    estimator: a :class:`track_fe.StressEstimator`; bodies: the vehicle's
    :class:`track_core.contract.BodyNumbering`; nominal_rate: instants per wall second expected
    (publish rate x real-time factor; 0 disables the burst check); quasi_static: also output the
    static analysis; run_id: the run whose loads are taken (0: every message, as a node started alone).
    """

    def __init__(self, estimator, bodies, nominal_rate: float, health: HealthStatus, quasi_static: bool = False,
                 max_pending: int = 2000, clock: Callable[[], float] = time.monotonic, run_id: int = 0):
        self.est, self.bodies, self.health, self.quasi_static = estimator, bodies, health, bool(quasi_static)
        self.run_id = int(run_id)
        self.sync = StepSync((Topics.LINK_LOADS,), max_pending=max_pending,
                             rewind_steps=int(math.ceil(estimator.max_gap / estimator.step_dt)))
        self.faults = FaultHold(health, FAULT_HOLD, clock=clock)
        self.bursts = BurstDetector(nominal_rate)
        self.samples = 0
        self.arrived = 0
        self.latency: collections.deque = collections.deque(maxlen=2000)
        self.reception_latency: collections.deque = collections.deque(maxlen=2000)
        self._sync_seen: dict[str, int] = {}

    @property
    def foreign(self) -> int:
        """Messages of another run dropped so far (the ``foreign`` fault count)."""
        return self.health.faults["foreign"]

    # ---- input --------------------------------------------------------------------------------
    def take(self, step: int, arrival: Arrival, src_ns: int = 0) -> list[tuple[int, float, list[dict]]]:
        """One LinkLoads message; returns the outputs it completes: (step, sim time s, [columns])."""
        topic = Topics.LINK_LOADS
        run = int(arrival.cols.get("run_id", 0))
        if self.run_id and run != self.run_id:
            self.faults.fault("foreign", f"{topic}: a message of run {run} (this run is {self.run_id}) at step "
                              f"{step} dropped (another twin or a foreign publisher on the topic)", foreign_run_id=run)
            return []
        self._burst_check(src_ns)
        self.arrived += 1
        bad = check_loads(topic, arrival.cols, self.bodies)
        if bad:  # dropped alone: one stream, so a good message of the same step (the genuine one) is still taken
            self.faults.fault(bad[0], f"{bad[1]}; message at step {step} dropped")
            return []
        out = []
        for s, msgs in self.sync.add(topic, step, arrival):
            got = self._process(s, msgs[topic])
            if got is not None:
                out.append(got)
        return out

    def _burst_check(self, src_ns: int) -> None:
        rate = self.bursts.add(src_ns)
        if rate is not None:
            self.faults.fault("burst", f"burst: instants sent at {rate:.0f}/s against nominal "
                              f"{self.bursts.nominal:.0f}/s", rate_hz=f"{rate:.0f}")
        elif self.bursts.active:
            self.faults.touch("burst")

    def _process(self, step: int, msg: Arrival) -> tuple[int, float, list[dict]] | None:
        est = self.est
        restarts = est.restarts
        try:
            cols = est.update_block(msg.cols, step)
        except (ValueError, FloatingPointError) as e:  # validation should have caught it: say so, go on
            self.faults.fault("estimator", f"estimator rejected step {step}: {e}", level=ERROR)
            return None
        q = est.q
        if not (np.isfinite(q).all() and np.isfinite(cols["von_mises_peak"]).all()):
            lost, n = est.lost_samples, est.restarts
            est.reset()  # the filters restart at the next instant
            est.lost_samples, est.restarts = lost, n + 1
            self.faults.fault("non_finite_state", f"filter state not finite after step {step}: filters reset, "
                              "nothing published for it", level=ERROR)
            return None
        if est.last_gap:
            self.faults.fault("gap", f"{est.last_gap} sample(s) lost before step {step}; filters advanced across "
                              "the gap with linear forcing", lost_total=est.lost_samples)
        if est.restarts > restarts:
            self.faults.fault("restart", f"filters restarted at step {step} (gap longer than {est.max_gap} s or "
                              "step went back); warm-up again")
        out = [cols]
        if self.quasi_static:
            out.append(est.static_block(msg.cols, step))
        self.samples += 1
        self.latency.append(time.perf_counter() - msg.taken)
        self.reception_latency.append((time.time_ns() - msg.received_ns) * 1e-9)
        return step, msg.stamp_ns * 1e-9, out

    # ---- health ---------------------------------------------------------------------------------
    def report(self, input_rate: float) -> None:
        """Update the statuses: sync faults since the last report, faults to release, output
        counters and latencies, the filter state. Call periodically (the node: 5 Hz)."""
        counts = self.sync.counts
        for kind in FAULT_KINDS:
            n = counts[kind] - (counts["joined"] if kind == "incomplete" else 0)  # joining mid-stream: no fault
            new = n - self._sync_seen.get(kind, 0)
            if new > 0:
                self._sync_seen[kind] = n
                self.faults.fault(kind, f"{new} {SYNC_FAULTS[kind]} (last released step {self.sync.last_released})",
                                  by=new)
        self.faults.release(frozenset({"burst"}) if self.bursts.active else frozenset())
        if self.samples:
            self.health.set("input", OK, "receiving", input_rate_hz=f"{input_rate:.1f}")
            self.health.set("output", OK, "publishing", **self._output_values(input_rate))
        self._report_filter()

    def _output_values(self, input_rate: float) -> dict:
        lat = np.array(self.latency) * 1e3 if self.latency else np.zeros(1)
        rlat = np.array(self.reception_latency) * 1e3 if self.reception_latency else np.zeros(1)
        return dict(samples=self.samples, lost_samples=self.est.lost_samples, pending=self.sync.pending,
                    latency_p50_ms=f"{np.percentile(lat, 50):.3f}", latency_p99_ms=f"{np.percentile(lat, 99):.3f}",
                    latency_max_ms=f"{lat.max():.3f}", reception_latency_p50_ms=f"{np.percentile(rlat, 50):.3f}",
                    reception_latency_p99_ms=f"{np.percentile(rlat, 99):.3f}", input_rate_hz=f"{input_rate:.1f}",
                    **{f"sync_{k}": v for k, v in self.sync.counts.items()},
                    faults=sum(self.health.faults.values()), foreign=self.foreign,
                    burst_peak_rate_hz=f"{self.bursts.peak:.0f}")

    def _report_filter(self) -> None:
        est = self.est
        q = est.q
        if q is None:
            return
        finite = bool(np.isfinite(q).all())
        self.health.set("filter", OK if finite else ERROR, "finite" if finite else "NOT FINITE",
                        q_finite=finite, q_max_abs=f"{float(np.abs(q).max()):.6g}",
                        samples_since_start=est.samples, warmup_steps=est.warmup_steps,
                        warming_up=est.samples < est.warmup_steps, restarts=est.restarts)


__all__ = ["StressPipeline", "BurstDetector", "Arrival", "FAULT_HOLD"]
