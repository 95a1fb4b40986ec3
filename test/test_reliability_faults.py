"""Stress node input faults over real DDS, one test per fault.

One ``track-stress-node`` process serves the module. Each case publishes a short clean stretch of
real LinkLoads messages (from a ``track-twin simulate`` bag), renumbered to start far after the
previous case (so the node's filters restart and the case is independent of the ones before),
with one fault injected in the middle, paced at the shipped publish_rate_hz (the burst case at
10x). For each case the test checks that

* the fault is detected, counted (``count_<kind>`` of ``track_stress_node: fault <kind>`` on
  /diagnostics goes up by the expected number) and reported with level WARN and a message naming
  it (the kind and the topic/field where one applies);
* the bad message is dropped: no LinkStress for a dropped instant, exactly one for a duplicated one;
* the filter state stays finite, proved from outside: every LinkStress is finite and equals, to
  1e-9 of the largest stress, what a fresh :class:`StressEstimator` (built like the node's) gives
  for the clean stream without the dropped instants; and the node's ``filter`` status says
  ``q_finite: True``.
"""

from __future__ import annotations

import math
import subprocess
import sys
import time
from dataclasses import dataclass, field

import numpy as np
import pytest
import rclpy
from helpers.procs import Proc, instants_of, level_of, reference_estimator, spin_until, values_of
from rclpy.serialization import deserialize_message, serialize_message

from track_core.contract import Topics
from track_twin.convert import array_fields
from track_twin.flat_cdr import decode, plan_of
from track_twin.suite_config import publish_sampling
from track_twin.topics import message_class, qos_profile, topic

pytestmark = [pytest.mark.dds, pytest.mark.slow]

RATE, _ = publish_sampling()
N_INSTANTS = 24          # per case
AT = 12                  # index of the faulty instant in the case
LOADS = Topics.LINK_LOADS
NAME = "track_stress_node"
STRESS_FIELDS = ("von_mises", "sxx", "syy", "sxy", "s1", "s3", "tau_max", "von_mises_peak")
WARN = 1


@dataclass
class Case:
    id: str
    kind: str | None                   # the fault kind expected on /diagnostics (None: none)
    delta: int | tuple[int, int] = 1   # how much its count goes up (or the range it may)
    dropped: tuple[int, ...] = ()      # case-relative indices of instants with no LinkStress
    also: frozenset = frozenset()      # other kinds that may go up (see the out-of-order cases)
    names: tuple[str, ...] = ()        # what the diagnostic message must name
    mutate: object = None              # fn(msg) for the LinkLoads message of instant AT
    order: object = None               # fn(base plan) -> plan, for ordering faults
    rate_factor: float = 1.0
    n: int = N_INSTANTS
    rewind: bool = False
    extra: dict = field(default_factory=dict)


def _set(msg, name, i, value):
    a = np.array(getattr(msg, name))
    a[i % a.size] = value
    setattr(msg, name, a.astype(a.dtype))


def _float_fields():
    cls = message_class(topic(LOADS).type_name)
    return [f for f, _, dt in array_fields(cls) if dt == np.float32]


def _non_finite_cases():
    out = []
    for k, f in enumerate(_float_fields()):
        for value, tag in ((math.nan, "nan"), (math.inf if k % 2 == 0 else -math.inf, "inf")):
            out.append(Case(f"non_finite-{f}-{tag}", "non_finite", dropped=(AT,), names=(LOADS, f"{f}[", tag),
                            mutate=lambda m, f=f, v=value, i=k: _set(m, f, 3 + 7 * i, v)))
    return out


def _truncate(msg, name):
    setattr(msg, name, np.array(getattr(msg, name))[:-1])


def _drop_link(msg, link_id):
    """Link ``link_id`` out of link_id and out of every per-step column (a consistent message without it)."""
    ids = np.array(msg.link_id)
    keep = np.tile(ids != link_id, int(msg.n_steps))
    msg.link_id = ids[ids != link_id]
    for f in ("theta", "omega", "ax", "ay", "alpha", "pin_fx", "pin_fy", "pin_torque"):
        setattr(msg, f, np.array(getattr(msg, f))[keep])


def _swap(plan):      # instants AT and AT+1 swapped: AT+1 released first, AT is then out of order
    plan[AT], plan[AT + 1] = plan[AT + 1], plan[AT]
    return plan


def _dup_instant(plan):
    plan.insert(AT + 1, plan[AT])
    return plan


CASES = [
    *_non_finite_cases(),
    Case("length-omega", "length_mismatch", dropped=(AT,), names=(LOADS, "{'omega': "),
         mutate=lambda m: _truncate(m, "omega")),
    Case("length-fy", "length_mismatch", dropped=(AT,), names=(LOADS, "'fy'"), mutate=lambda m: _truncate(m, "fy")),
    Case("length-contact_end", "length_mismatch", dropped=(AT,), names=(LOADS, "n_steps"),
         mutate=lambda m: _truncate(m, "contact_end")),
    Case("unknown_id-link_id", "unknown_id", dropped=(AT,), names=(LOADS, "link_id 99"),
         mutate=lambda m: _set(m, "link_id", 20, 99)),
    Case("unknown_id-contact_link_id", "unknown_id", dropped=(AT,), names=(LOADS, "link_id 77"),
         mutate=lambda m: _set(m, "contact_link_id", 1, 77)),
    Case("unknown_id-contact_partner_id", "unknown_id", dropped=(AT,), names=(LOADS, "partner_id 2"),
         mutate=lambda m: _set(m, "contact_partner_id", 2, 2)),
    Case("duplicate_id-link_id", "duplicate_id", dropped=(AT,), names=(LOADS, "link_id 30"),
         mutate=lambda m: _set(m, "link_id", 18, 30)),
    Case("missing_body-link_30", "missing_body", dropped=(AT,), names=(LOADS, "link 30"),
         mutate=lambda m: _drop_link(m, 30)),
    Case("out_of_range-fx", "out_of_range", dropped=(AT,), names=(LOADS, "fx["),
         mutate=lambda m: _set(m, "fx", 0, 1e20)),
    Case("out_of_order-instant", "late", dropped=(AT,), names=("out-of-order",), order=_swap),
    Case("duplicate-instant", "duplicate", delta=1, names=("duplicate",), order=_dup_instant),
    Case("rewind-publisher_restarted", "rewind", names=("went back",), rewind=True),
    Case("burst-10x", "burst", names=("burst", f"nominal {RATE:.0f}"), rate_factor=10.0, n=400),
]


class Rig:
    """The test's node (the LinkLoads publisher, LinkStress and /diagnostics subscribers), the
    stress node process and the recorded instants."""

    def __init__(self, instants, params, stress: Proc):
        self.instants = instants
        self.params = params
        self.stress = stress
        self.node = rclpy.create_node("reliability_faults")
        self.pubs = {LOADS: self.node.create_publisher(message_class(topic(LOADS).type_name), LOADS,
                                                       qos_profile(LOADS))}
        self.out: dict[int, list] = {}
        self.n_out = 0
        self.last_diag = None
        ls = message_class("track_msgs/msg/LinkStress")
        self.sub = self.node.create_subscription(ls, "/track/link_stress", self._on_stress,
                                                 qos_profile("/track/link_stress"))
        self.node.create_subscription(message_class("diagnostic_msgs/msg/DiagnosticArray"), "/diagnostics",
                                      self._on_diag, qos_profile("/diagnostics"))
        self.cls = message_class(topic(LOADS).type_name)
        self.ref_template = reference_estimator(params)
        self.case_no = 0
        self.max_base = 0

    def _on_stress(self, msg):
        self.n_out += 1
        self.out.setdefault(int(msg.step), []).append(
            (np.stack([np.asarray(getattr(msg, f)) for f in STRESS_FIELDS]), bool(msg.warmup)))

    def _on_diag(self, msg):
        if any(s.name.startswith(NAME) for s in msg.status):
            self.last_diag = {s.name: s for s in msg.status if s.name.startswith(NAME)}

    def spin_until(self, pred, timeout, what):
        spin_until(self.node, pred, timeout, what, (self.stress,))

    def status(self, aspect):
        return None if self.last_diag is None else self.last_diag.get(f"{NAME}: {aspect}")

    def count(self, kind) -> int:
        st = self.status(f"fault {kind}")
        return 0 if st is None else int(values_of(st)[f"count_{kind}"])

    def counts(self) -> dict[str, int]:
        return {name.split("fault ", 1)[1]: self.count(name.split("fault ", 1)[1])
                for name in (self.last_diag or {}) if ": fault " in name}

    def samples(self) -> int:
        st = self.status("output")
        return 0 if st is None else int(values_of(st)["samples"])

    def msg(self, i: int, step: int):
        """A fresh LinkLoads message of recorded instant i, renumbered to ``step``."""
        m = deserialize_message(self.instants[i][1][LOADS], self.cls)
        m.step = step
        return m

    def run(self, case: Case) -> None:
        self.case_no += 1
        if case.rewind:  # far behind every case before: a restarted publisher
            base = 500_000
        else:
            base = self.max_base + 1_000_000
            self.max_base = base
        first = (self.case_no * 37) % (len(self.instants) - case.n)
        idx = list(range(first, first + case.n))
        step_of = {i: base + self.instants[i][0] - self.instants[first][0] for i in idx}
        plan = []
        clean = {}
        plan_cdr = plan_of(self.cls)
        for k, i in enumerate(idx):
            m = self.msg(i, step_of[i])
            clean[k] = decode(serialize_message(m), plan_cdr)[2]
            if k == AT and case.mutate is not None:
                case.mutate(m)
            plan.append((k, [(LOADS, serialize_message(m))]))
        if case.order is not None:
            plan = case.order(plan)
        expected = [k for k in range(case.n) if k not in case.dropped]
        before = self.counts()
        n_out0, samples0 = self.n_out, self.samples()
        # publish, paced: never faster than the case's rate (a late loop does not catch up in a burst)
        period = 1.0 / (RATE * case.rate_factor)
        burst = case.rate_factor > 1.0
        t_start = nxt = time.perf_counter()
        for _, msgs in plan:
            while time.perf_counter() < nxt:
                if not burst:
                    rclpy.spin_once(self.node, timeout_sec=0.0)
            for t, raw in msgs:
                self.pubs[t].publish(raw)
            # a burst keeps its schedule; a nominal stretch never catches up (that would be a burst)
            nxt = nxt + period if burst else max(nxt + period, time.perf_counter())
        sent_rate = (len(plan) - 1) / (time.perf_counter() - t_start)
        if burst:
            # scheduled at 10x; a loaded machine may not keep that up (CPU-starved it reached ~4x here),
            # so the test insists on 4x only: still above the 3x detection threshold
            assert sent_rate >= 4.0 * RATE, f"the test published at only {sent_rate:.0f}/s (10x scheduled)"
        last = step_of[idx[expected[-1]]]
        self.spin_until(lambda: last in self.out, 60, f"[{case.id}] LinkStress of the last step")
        lo, hi = case.delta if isinstance(case.delta, tuple) else (case.delta, case.delta)
        n_new = self.n_out - n_out0
        self.spin_until(lambda: self.samples() >= samples0 + n_new and (
            case.kind is None or self.count(case.kind) >= before.get(case.kind, 0) + lo), 30,
            f"[{case.id}] the {case.kind} fault on /diagnostics (have {self.counts()}, "
            f"{ {k: v.message for k, v in (self.last_diag or {}).items()} })")
        # detected, counted, reported
        after = self.counts()
        if case.kind is not None:
            st = self.status(f"fault {case.kind}")
            assert lo <= after[case.kind] - before.get(case.kind, 0) <= hi, (after, before)
            assert level_of(st) == WARN, st
            assert f"({case.kind} x{after[case.kind]})" in st.message, st.message
            for name in case.names:
                assert name in st.message, (name, st.message)
        incidental = {"gap", "restart"}  # gap: after a dropped instant; restart: at the case start
        changed = {k for k in after if after[k] != before.get(k, 0)} - incidental - {case.kind} - case.also
        assert not changed, f"unexpected faults {changed}: {after} vs {before}"
        # the bad message dropped
        got_steps = [s for s in self.out if base <= s < base + 10**5 and s in step_of.values()]
        assert sorted(got_steps) == sorted(step_of[idx[k]] for k in expected)
        for s in got_steps:
            assert len(self.out[s]) == 1, f"step {s} answered {len(self.out[s])} times"
        # finite, and equal to a clean stream without the dropped instants
        ref = reference_estimator_like(self.ref_template)
        scale = 0.0
        worst = 0.0
        for k in expected:
            cols = ref.update_block(clean[k], step_of[idx[k]])
            want = np.stack([cols[f] for f in STRESS_FIELDS])
            got, warm = self.out[step_of[idx[k]]][0]
            assert np.isfinite(got).all()
            assert warm == cols["warmup"]
            scale = max(scale, float(np.abs(want).max()))
            worst = max(worst, float(np.abs(got - want).max()))
        assert worst <= 1e-9 * scale, (worst, scale)
        flt = self.status("filter")
        assert values_of(flt)["q_finite"] == "True" and level_of(flt) == 0, flt


def reference_estimator_like(template):
    from track_fe import StressEstimator

    return StressEstimator(template.link, links=template.links, dt=template.dt, gravity=template.gravity,
                           step_dt=template.step_dt, numbering=template.numbering)


@pytest.fixture(scope="module")
def rig(tmp_path_factory, config_dir):
    tmp = tmp_path_factory.mktemp("faults")
    bag = tmp / "batch"
    r = subprocess.run([sys.executable, "-m", "track_twin.cli", "simulate", "--duration", "2.0", "--out", str(bag),
                        "--quiet"], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    instants = instants_of(bag, (LOADS,))
    assert len(instants) >= 0.9 * 2.0 * RATE and len(instants) > max(c.n for c in CASES)
    params = tmp / "suite.yaml"  # faster diagnostics, so each case is seen within a fraction of a second
    text = (config_dir / "suite.yaml").read_text()
    params.write_text(text.replace("period: {value: 1.0,", "period: {value: 0.2,"))
    assert "value: 0.2," in params.read_text()
    rclpy.init()
    try:
        with Proc("-m", "track_twin.nodes.stress_node", "--params", str(params)) as stress:
            rig = Rig(instants, params, stress)
            rig.spin_until(lambda: all(p.get_subscription_count() >= 1 for p in rig.pubs.values())
                           and rig.sub.get_publisher_count() >= 1 and rig.last_diag is not None, 60,
                           "matching with the stress node")
            yield rig
            rig.node.destroy_node()
    finally:
        rclpy.shutdown()


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_input_fault(rig, case):
    rig.run(case)
