"""A bag as per-sample numpy arrays: the state topics paired by ``step``, the link stresses, and
the link histories the paper's figures show.

Read through :class:`track_twin.bag.BagReader` only (schemas embedded in the bag). The state
topics (/track/body_states, /track/contacts, /track/joint_forces) of one instant carry the same
``step``; a sample is a step present on all three (a step missing on one of them, e.g. lost in a
live recording, is dropped and counted). /track/link_stress entries are matched to the samples by
step; a bag recorded with ``quasi_static: true`` holds a second LinkStress per step (flag set),
kept apart as :attr:`BagData.static_stress`. Undecodable messages (garbage bytes, ragged arrays,
ids that change on a topic: :mod:`track_twin.msg_check`) are skipped and counted
(:attr:`BagData.ignored`), so one foreign message does not make a run unreportable.

A bag of a twin run under a namespace (``track-twin up --namespace NAME``: topics
``/NAME/track/...``) is read the same way: the namespace is found from the bag's topics
(:func:`track_twin.topics.detect_namespace`) or given (``namespace``), and the messages are filed
under the suite's names.

Array layout: ``bodies[field]`` (n, n_bodies) in the bag's body order, ``joints[field]``
(n, n_joints), ``stress[field]`` (n, n_entries) with ``stress_link``/``stress_element`` naming the
entries; contacts vary in number per sample and stay a list of column dicts.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from track_core.contract import GROUND, STATE_TOPICS, Topics
from track_fe.link_loads import ground_weights
from track_twin.bag import BagReader, BagTruncatedError
from track_twin.msg_check import MessageCheck
from track_twin.provenance import RunFilter
from track_twin.report.columns import (
    ReportInputError,
    array_fields,
    dynamic_stress,
    load_blocks,
    no_stress,
    static_columns,
)
from track_twin.topics import detect_namespace, normalize_namespace, resolve

__all__ = ["BagData", "ReportInputError", "read_bag", "STATE_TOPICS", "STRESS_TOPIC", "REPORT_TOPICS"]

BODY_TOPIC, CONTACT_TOPIC, JOINT_TOPIC = Topics.BODY_STATES, Topics.CONTACTS, Topics.JOINT_FORCES
STRESS_TOPIC = Topics.LINK_STRESS
LOADS_TOPIC = Topics.LINK_LOADS
REPORT_TOPICS = (*STATE_TOPICS, STRESS_TOPIC)
OPTIONAL_TOPICS = (LOADS_TOPIC,)
"""Read when the bag has them: the per-step link loads (every integration step's loads, so the
report's stresses are the live ones; a bag without them is recomputed from the 250 Hz states)."""


def _stamp(msg) -> float:
    st = msg.header.stamp
    return st.sec + st.nanosec * 1e-9


@dataclass
class BagData:
    """Everything the report reads from one bag (see the module doc)."""

    path: Path
    t: np.ndarray                                   # (n,) s, sim time (header stamp)
    step: np.ndarray                                # (n,) integration step index
    body_ids: np.ndarray                            # (n_bodies,)
    bodies: dict[str, np.ndarray]                   # field -> (n, n_bodies)
    joint_pairs: np.ndarray                         # (n_joints, 2): body_i, body_j
    joints: dict[str, np.ndarray]                   # field -> (n, n_joints)
    contacts: list[dict[str, np.ndarray]]           # per sample: ContactForces columns
    stress_link: np.ndarray                         # (n_entries,)
    stress_element: np.ndarray                      # (n_entries,)
    stress: dict[str, np.ndarray]                   # field -> (n, n_entries), NaN where missing
    stress_present: np.ndarray                      # (n,) bool
    warmup: np.ndarray                              # (n,) bool
    static_stress: dict[str, np.ndarray] | None     # quasi-static LinkStress, if recorded
    topics: dict[str, int] = field(default_factory=dict)    # topic -> message count
    dropped: dict[str, int] = field(default_factory=dict)   # what was unpaired, per reason
    loads: list[dict] | None = None                 # per sample: its LinkLoads block (every step), if recorded
    namespace: str = ""                             # the twin's namespace in the bag ('' = the root one)
    ignored: list[str] = field(default_factory=list)  # "ignored N undecodable messages on TOPIC" lines

    # -- sizes -----------------------------------------------------------------------------------
    @property
    def n(self) -> int:
        return int(self.t.size)

    @property
    def sample_dt(self) -> float:
        """Median interval between samples, s."""
        return float(np.median(np.diff(self.t))) if self.n > 1 else float("nan")

    # -- body and joint columns ------------------------------------------------------------------
    def body_index(self, body: int) -> int:
        hit = np.flatnonzero(self.body_ids == body)
        if hit.size == 0:
            raise ReportInputError(f"{self.path}: body {body} is not in /track/body_states")
        return int(hit[0])

    def body(self, body: int) -> dict[str, np.ndarray]:
        """(n,) histories of every BodyStates field of one body."""
        i = self.body_index(body)
        return {k: v[:, i] for k, v in self.bodies.items()}

    def joint_index(self, body_i: int, body_j: int) -> tuple[int, float]:
        """Index of the joint between two bodies and the sign that makes its force the force on
        ``body_i`` (+1 if stored as (body_i, body_j), -1 if stored the other way round)."""
        for k, (a, b) in enumerate(self.joint_pairs):
            if (a, b) == (body_i, body_j):
                return k, 1.0
            if (a, b) == (body_j, body_i):
                return k, -1.0
        raise ReportInputError(f"{self.path}: no joint between bodies {body_i} and {body_j} in /track/joint_forces")

    def joint_force_on(self, body: int, other: int) -> tuple[np.ndarray, np.ndarray]:
        """(fx, fy) (n,) N of the joint force on ``body`` from ``other``, in ``body``'s frame."""
        k, sign = self.joint_index(body, other)
        fx, fy = sign * self.joints["fx"][:, k], sign * self.joints["fy"][:, k]
        th = self.bodies["theta"][:, self.body_index(body)]
        c, s = np.cos(th), np.sin(th)
        return c * fx + s * fy, -s * fx + c * fy

    # -- contacts --------------------------------------------------------------------------------
    def contact_sum(self, link: int, partners, quantity: str = "normal_force") -> np.ndarray:
        """(n,) sum of a ContactForces column over the contacts of ``link`` with ``partners``."""
        partners = np.atleast_1d(np.asarray(list(partners) if not np.isscalar(partners) else [partners]))
        out = np.zeros(self.n)
        for i, c in enumerate(self.contacts):
            sel = (c["link_id"] == link) & np.isin(c["partner_id"], partners)
            if sel.any():
                out[i] = float(np.sum(c[quantity][sel]))
        return out

    def ground_forces(self, link: int, grouser_x) -> np.ndarray:
        """(n, 3) ground normal force (N) on each grouser tip of ``link``: a contact between two
        tips (a stone) shared as the FE loads share it (:func:`track_fe.link_loads.ground_weights`)."""
        gx = np.ascontiguousarray(grouser_x, dtype=float)
        out = np.zeros((self.n, gx.size))
        for i, c in enumerate(self.contacts):
            sel = (c["link_id"] == link) & (c["partner_id"] == GROUND)
            for x, f in zip(c["px"][sel], c["normal_force"][sel], strict=True):
                k0, w0, k1, w1 = ground_weights(float(x), gx)
                out[i, k0] += w0 * f
                out[i, k1] += w1 * f
        return out

    # -- stresses --------------------------------------------------------------------------------
    def stress_index(self, link: int, element: int) -> int:
        hit = np.flatnonzero((self.stress_link == link) & (self.stress_element == element))
        if hit.size == 0:
            raise ReportInputError(f"{self.path}: /track/link_stress has no entry for link {link}, element {element}")
        return int(hit[0])

    def stress_at(self, link: int, element: int) -> dict[str, np.ndarray]:
        """(n,) histories of every LinkStress field at one (link, element)."""
        i = self.stress_index(link, element)
        return {k: v[:, i] for k, v in self.stress.items()}

    def sample(self, i: int) -> tuple[dict, dict, dict, int]:
        """The (bodies, contacts, joints, step) columns of sample i, as the estimator takes them."""
        b = {k: v[i] for k, v in self.bodies.items()}
        b["body_id"] = self.body_ids
        j = {k: v[i] for k, v in self.joints.items()}
        j["body_i"], j["body_j"] = self.joint_pairs[:, 0], self.joint_pairs[:, 1]
        return b, self.contacts[i], j, int(self.step[i])


def _stack(rows: list[dict[str, np.ndarray]], what: str, path: Path) -> dict[str, np.ndarray]:
    if not rows:
        return {}
    names = list(rows[0])
    try:
        return {k: np.stack([r[k] for r in rows]).astype(float) for k in names}
    except ValueError:
        raise ReportInputError(f"{path}: {what} changes its number of entries during the bag") from None


def _open(path: Path) -> BagReader:
    """A strict reader of the bag; a truncated bag's error points at ``track-twin bag repair``."""
    try:
        return BagReader(path, strict=True)
    except BagTruncatedError as e:
        raise BagTruncatedError(f"{e} (the report needs a complete bag; try: track-twin bag repair {path})") from None


@dataclass
class _Messages:
    """The decoded messages of a bag, by step: the state topics of each step, the dynamic and the
    quasi-static LinkStress of each step, and each topic's message count."""

    counts: dict[str, int]
    state: dict[int, dict[str, object]]
    dynamic: dict[int, object]
    static: dict[int, object]
    loads: dict[int, object] = field(default_factory=dict)
    namespace: str = ""
    check: MessageCheck | None = None  # the undecodable messages skipped
    runs: RunFilter | None = None  # the messages of other runs skipped (track_twin.provenance)


def bag_namespace(names, topics, namespace: str | None, path: Path) -> str:
    """The namespace to read ``topics`` under: ``namespace`` if given, else the one the bag's topic
    ``names`` hold them under (ReportInputError, one line, for a bad or ambiguous one)."""
    try:
        return normalize_namespace(namespace) if namespace is not None else detect_namespace(names, topics)
    except ValueError as e:
        raise ReportInputError(f"{path}: {e}") from None


def _messages_by_step(path: Path, topics, progress: Callable[[int], None] | None,
                      namespace: str | None = None) -> _Messages:
    """Decode ``topics`` of the bag (all of them must be there, under the twin's namespace) and
    file every message by its step, under the suite's topic names; undecodable ones are skipped
    (counted in ``check``)."""
    with _open(path) as r:
        ns = bag_namespace(r.topics, topics, namespace, path)
        suite = {resolve(t, ns): t for t in (*topics, *OPTIONAL_TOPICS)}
        want = [resolve(t, ns) for t in topics]
        r.check_topics(want)
        out = _Messages({k: v.message_count for k, v in r.topics.items()}, {}, {}, {}, namespace=ns,
                        check=MessageCheck(r.decode))
        extra = [n for n, t in suite.items() if t in OPTIONAL_TOPICS and n in r.topics and n not in want]
        # the bag's own run first (before the decode check, whose reference is a topic's first message)
        runs = out.runs = RunFilter.of_bag(r)
        for k, m in enumerate(r.messages([*want, *extra])):
            if progress is not None and k % 256 == 0:
                progress(k)
            if not runs.keep(m.topic, m.type_name, m.raw):
                continue
            msg, topic = out.check.decoded(m), suite[m.topic]
            if msg is None:
                continue
            if topic == STRESS_TOPIC:
                (out.static if msg.quasi_static else out.dynamic)[int(msg.step)] = msg
            elif topic == LOADS_TOPIC:
                out.loads[int(msg.step)] = msg
            else:
                out.state.setdefault(int(msg.step), {})[topic] = msg
    return out


def _complete_steps(state: dict[int, dict[str, object]], topics, path: Path, min_samples: int) -> list[int]:
    """The steps present on every state topic read, in order; ReportInputError if fewer than
    ``min_samples``."""
    need = [tp for tp in STATE_TOPICS if tp in set(topics)]
    steps = sorted(s for s, d in state.items() if all(tp in d for tp in need))
    if len(steps) < min_samples:
        raise ReportInputError(f"{path}: only {len(steps)} complete samples of {', '.join(need)} "
                               f"(need at least {min_samples})")
    return steps


def _body_ids(m) -> np.ndarray:
    """The body ids of a BodyStates message, in its order."""
    return np.asarray(m.body_id, dtype=np.int64)


def _joint_pairs(m) -> np.ndarray:
    """(n_joints, 2) body_i, body_j of a JointForces message."""
    return np.stack([np.asarray(m.body_i, np.int64), np.asarray(m.body_j, np.int64)], axis=1)


def _contact_columns(m) -> dict[str, np.ndarray]:
    """The columns of a ContactForces message, the ids as integers."""
    cols = {k: np.asarray(getattr(m, k)) for k in array_fields(m)}
    cols["link_id"] = cols["link_id"].astype(np.int64)
    cols["partner_id"] = cols["partner_id"].astype(np.int64)
    return cols


def _same_order(first: np.ndarray | None, ids: np.ndarray, what: str, path: Path, step: int) -> np.ndarray:
    """The id column of the first sample; ReportInputError if a later sample's differs."""
    if first is None:
        return ids
    if not np.array_equal(ids, first):
        raise ReportInputError(f"{path}: {what} at step {step}")
    return first


@dataclass
class _StateColumns:
    """The state topics of the complete steps: times (s), ids, and one row of columns per sample."""

    t: list[float] = field(default_factory=list)
    body_ids: np.ndarray | None = None
    body_rows: list[dict[str, np.ndarray]] = field(default_factory=list)
    joint_pairs: np.ndarray | None = None
    joint_rows: list[dict[str, np.ndarray]] = field(default_factory=list)
    contacts: list[dict[str, np.ndarray]] = field(default_factory=list)


def _state_columns(state: dict[int, dict[str, object]], steps: list[int], path: Path) -> _StateColumns:
    """Columns of the state messages of ``steps``; ReportInputError if the body or joint order
    changes during the bag."""
    out = _StateColumns()
    for s in steps:
        d = state[s]
        if BODY_TOPIC in d:
            m = d[BODY_TOPIC]
            out.body_ids = _same_order(out.body_ids, _body_ids(m), "/track/body_states changes its body order",
                                       path, s)
            out.body_rows.append({k: np.asarray(getattr(m, k)) for k in array_fields(m) if k != "body_id"})
            out.t.append(_stamp(m))
        if JOINT_TOPIC in d:
            m = d[JOINT_TOPIC]
            out.joint_pairs = _same_order(out.joint_pairs, _joint_pairs(m),
                                          "/track/joint_forces changes its joint order", path, s)
            out.joint_rows.append({k: np.asarray(getattr(m, k)) for k in array_fields(m)
                                   if k not in ("body_i", "body_j")})
        if CONTACT_TOPIC in d:
            out.contacts.append(_contact_columns(d[CONTACT_TOPIC]))
    return out



def read_bag(path: str | Path, topics=REPORT_TOPICS, progress: Callable[[int], None] | None = None,
             min_samples: int = 2, namespace: str | None = None) -> BagData:
    """Read the report's topics of a bag into :class:`BagData` (``namespace``: the twin's, if the
    bag holds the suite under several; default: found from the bag).

    Raises one-line :class:`track_twin.bag.errors.BagError` subclasses: BagNotFoundError (no such
    bag), NotAnMcapError, BagTruncatedError / BagCorruptError (damaged: the report needs the whole
    run; ``track-twin bag repair`` salvages what is intact), MissingTopicsError (names the missing
    topics), ReportInputError (too few paired samples, inconsistent columns).
    """
    path = Path(path)
    msgs = _messages_by_step(path, topics, progress, namespace)
    steps = _complete_steps(msgs.state, topics, path, min_samples)
    dropped = {"state steps missing a topic": len(msgs.state) - len(steps)}
    if msgs.check.total:
        dropped["undecodable messages"] = msgs.check.total
    if msgs.runs is not None and msgs.runs.ignored:  # a foreign publisher's, kept by the recorder
        dropped[f"messages of other runs than the bag's run {msgs.runs.run_id}"] = sum(msgs.runs.ignored.values())
    cols = _state_columns(msgs.state, steps, path)
    step_arr = np.array(steps, dtype=np.int64)
    if msgs.dynamic:
        st = dynamic_stress(msgs.dynamic, steps, path)
        dropped["link_stress steps without state"] = len(set(msgs.dynamic) - set(steps))
        dropped["samples without link_stress"] = int(len(steps) - st.present.sum())
        if msgs.static:
            st.static = static_columns(msgs.static, steps, st)
    elif STRESS_TOPIC in set(topics):
        raise ReportInputError(f"{path}: /track/link_stress holds no dynamic (quasi_static false) stresses")
    else:
        st = no_stress(len(steps))
    return BagData(
        path=path, t=np.array(cols.t) if cols.t else step_arr.astype(float), step=step_arr,
        body_ids=cols.body_ids if cols.body_ids is not None else np.zeros(0, np.int64),
        bodies=_stack(cols.body_rows, "/track/body_states", path),
        joint_pairs=cols.joint_pairs if cols.joint_pairs is not None else np.zeros((0, 2), np.int64),
        joints=_stack(cols.joint_rows, "/track/joint_forces", path), contacts=cols.contacts,
        stress_link=st.link, stress_element=st.element, stress=st.stress, stress_present=st.present,
        warmup=st.warmup, static_stress=st.static, topics=msgs.counts, dropped=dropped,
        loads=load_blocks(msgs.loads, steps), namespace=msgs.namespace, ignored=msgs.check.ignored_lines())
