"""What the suite publishes at each sample, as (topic, message) pairs.

The live simulation node publishes these over DDS; the batch ``track-twin simulate`` path writes
the very same messages into the bag. One builder for both is what makes the two bags have the same
topics, types, counts and stamps. The messages published at the sample rate (/clock, the state
topics, LinkLoads, /joint_states, LinkStress) are built as wire bytes by :mod:`track_twin.flat_cdr`
(``Publisher.publish`` sends ``bytes`` as they are; the bag stores them as they are): building
rclpy message objects and serialising them cost the sim node more CPU than the simulation itself
(``bench/bench_suite.py messages`` compares the two paths on the same snapshots and checks they
give the same bytes); /tf likewise (:mod:`track_twin.transforms`). The markers (10 Hz) and the
latched /robot_description stay rclpy messages.
"""

from __future__ import annotations

from collections.abc import Iterator

from track_core.config import Section
from track_core.contract import FRAME_GROUND, FRAME_LINK, BodyNumbering, Topics
from track_twin.convert import ns_of, stamp_of
from track_twin.flat_cdr import CdrWriter, encode, plan_of


class Throttle:
    """Due on the first sample at or after each mark ``t0 + k / rate_hz`` of sim time (``t0``: the
    first sample asked); never with a rate of 0."""

    def __init__(self, rate_hz: float):
        self.period = 1.0 / rate_hz if rate_hz > 0 else None
        self._next: float | None = None

    def reset(self) -> None:
        self._next = None

    def due(self, t: float) -> bool:
        if self.period is None or (self._next is not None and t < self._next - 1e-9):
            return False
        self._next = (t if self._next is None else self._next) + self.period
        return True


class StateStream:
    """Messages of the simulation at one published sample: /clock, the three state topics,
    /joint_states (optional), /track/markers and /tf (throttled to ``markers_rate_hz`` and
    ``tf_rate_hz``); :meth:`latched` gives /tf_static and /robot_description, published once.
    /tf and /tf_static come as CDR bytes (:mod:`track_twin.transforms`), /robot_description as
    an rclpy message. ``run_id`` goes into every track_msgs message (0: not set)."""

    def __init__(self, vehicle_cfg: Section, markers_rate_hz: float = 10.0, joint_states: bool = True,
                 tf_rate_hz: float = 0.0, run_id: int = 0):
        from track_msgs.msg import BodyStates, ContactForces, JointForces, LinkLoads

        from track_twin.transforms import VehicleTf

        self._plans = tuple(plan_of(c) for c in (BodyStates, ContactForces, JointForces, LinkLoads))
        self.vcfg = vehicle_cfg
        self.numbering = BodyNumbering.of_vehicle(vehicle_cfg)
        self.joint_states = joint_states
        self._markers, self._tf_throttle = Throttle(markers_rate_hz), Throttle(tf_rate_hz)
        self._tf = VehicleTf(vehicle_cfg)
        self.run_id = int(run_id)

    def reset_throttle(self) -> None:
        self._markers.reset()
        self._tf_throttle.reset()

    def latched(self, t: float) -> list[tuple[str, object]]:
        """/tf_static (bytes) and /robot_description (std_msgs/String, the URDF), stamped ``t``."""
        from std_msgs.msg import String

        from track_twin.robot_model import robot_description

        return [(Topics.TF_STATIC, self._tf.tf_static(ns_of(t))),
                (Topics.ROBOT_DESCRIPTION, String(data=robot_description(self.vcfg)))]

    def messages(self, t: float, step: int, bodies: dict, contacts: dict, joints: dict, loads: dict | None = None
                 ) -> Iterator[tuple[str, object]]:
        """The messages of one sample (wire bytes, the markers an rclpy message), each encoded as it
        is asked for, in publication order: /clock, then LinkLoads if ``loads`` (a Snapshot's
        per-step ``loads``) is given, since the stress node waits for it and nothing else, then the
        state topics and the throttled views."""
        from track_twin.robot_state import joint_state_cdr, marker_array_msg

        body_p, contact_p, joint_p, loads_p = self._plans
        ns, run = ns_of(t), self.run_id
        yield Topics.CLOCK, clock_cdr(ns)
        if loads is not None:
            yield Topics.LINK_LOADS, link_loads_cdr(loads_p, loads, step, ns, run)
        yield Topics.BODY_STATES, encode(body_p, ns, FRAME_GROUND, _with_step(bodies, step, run))
        yield Topics.CONTACTS, encode(contact_p, ns, FRAME_GROUND, _with_step(contacts, step, run))
        yield Topics.JOINT_FORCES, encode(joint_p, ns, FRAME_GROUND, _with_step(joints, step, run))
        if self.joint_states:
            yield Topics.JOINT_STATES, joint_state_cdr(bodies, ns, self.numbering)
        if self._markers.due(t):
            yield Topics.MARKERS, marker_array_msg(self.vcfg, bodies, contacts, stamp_of(t))
        if self._tf_throttle.due(t):
            yield Topics.TF, self._tf.tf(ns, bodies)


def _with_step(columns: dict, step: int, run_id: int = 0) -> dict:
    d = dict(columns)
    d["step"], d["run_id"] = step, run_id
    return d


def clock_cdr(stamp_ns: int) -> bytes:
    """A rosgraph_msgs/Clock of ``stamp_ns``."""
    w = CdrWriter()
    w.stamp(stamp_ns)
    return w.bytes()


def link_loads_cdr(plan, loads: dict, step: int, stamp_ns: int, run_id: int = 0) -> bytes:
    """A LinkLoads message from a Snapshot's per-step ``loads`` (floats to 32 bits)."""
    return encode(plan, stamp_ns, FRAME_GROUND, {**loads, "step": step, "run_id": run_id}, same_length=False)


def link_stress_cdr(cols: dict, step: int, t: float, run_id: int = 0) -> bytes:
    """A LinkStress message (wire bytes) from the estimator's columns (their ``quasi_static`` and
    ``warmup`` flags included), of run ``run_id``."""
    from track_msgs.msg import LinkStress

    return encode(plan_of(LinkStress), ns_of(t), FRAME_LINK,
                  {**cols, "step": step, "run_id": run_id, "quasi_static": bool(cols.get("quasi_static", False)),
                   "warmup": bool(cols.get("warmup", False))})
