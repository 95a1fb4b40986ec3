"""Which recorded messages of a bag are usable: they decode as their channel's schema and hold a
consistent shape. Used by ``track-twin bag info --verify`` / ``bag repair --drop-undecodable`` and
by the report's bag reader, which skip and count the others.

A message is *undecodable* (:meth:`MessageCheck.problem` gives the one-line reason) when

- its bytes do not decode as its type (the schema stored in the bag), e.g. 8 bytes of garbage;
- its arrays are ragged: the array fields of BodyStates, ContactForces, JointForces, LinkStress
  must be of one length; a LinkLoads block must hold ``n_steps x links`` entries per step column,
  ``n_steps`` contact ends and as many contacts as the last end says;
- its id columns differ from those of the topic's first decodable message (BodyStates
  ``body_id``, JointForces ``body_i``/``body_j``, LinkStress ``link_id``/``element_id`` per
  ``quasi_static`` flag, LinkLoads ``link_id``): a run's bodies, joints and monitored entries do
  not change.

Only the bag itself is the reference (no vehicle file is read), so a foreign message that comes
first on its topic makes the genuine ones look inconsistent; the counts then say so loudly.
Types other than the five above are checked for decoding only.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from track_twin.bag.errors import SchemaError

__all__ = ["MessageCheck", "Undecodable", "FIRST_TIMES"]

FIRST_TIMES = 3
"""How many log times of undecodable messages are kept per topic (to find them in the bag)."""

_SAME_LENGTH = {"BodyStates", "ContactForces", "JointForces", "LinkStress"}
_IDS = {"BodyStates": ("body_id",), "JointForces": ("body_i", "body_j"),
        "LinkStress": ("link_id", "element_id"), "LinkLoads": ("link_id",)}
_PER_STEP = ("theta", "omega", "ax", "ay", "alpha", "pin_fx", "pin_fy", "pin_torque")
_PER_CONTACT = ("contact_link_id", "contact_partner_id", "px", "py", "fx", "fy")


def _short(type_name: str) -> str:
    """``track_msgs/msg/BodyStates`` -> ``BodyStates``."""
    return type_name.rsplit("/", 1)[-1]


def _arrays(msg: Any) -> dict[str, np.ndarray]:
    """The array fields of a decoded (rosbags) message."""
    return {k: v for k, v in vars(msg).items() if isinstance(v, np.ndarray)}


def ragged(type_name: str, msg: Any) -> str | None:
    """Why the arrays of a decoded message do not fit together (one line), or None."""
    kind = _short(type_name)
    arrays = _arrays(msg)
    if kind in _SAME_LENGTH:
        n = {k: v.size for k, v in arrays.items()}
        if len(set(n.values())) > 1:
            return f"arrays of different lengths {n}"
    elif kind == "LinkLoads" and all(k in arrays for k in ("link_id", "contact_end", *_PER_STEP, *_PER_CONTACT)):
        n_steps, ends = int(msg.n_steps), arrays["contact_end"]
        want = n_steps * arrays["link_id"].size
        n_c = int(ends[-1]) if ends.size else 0
        bad = {k: arrays[k].size for k in _PER_STEP if arrays[k].size != want}
        bad.update({k: arrays[k].size for k in _PER_CONTACT if arrays[k].size != n_c})
        if "divisions" in arrays and arrays["divisions"].size not in (0, n_steps):
            bad["divisions"] = arrays["divisions"].size
        if ends.size != n_steps or bad:
            return f"arrays do not match n_steps {n_steps} x {arrays['link_id'].size} links: {bad}"
    return None


def id_key(type_name: str, msg: Any) -> tuple[Any, tuple[bytes, ...]] | None:
    """(group, id column bytes) that must stay the same on a topic, or None for other types.
    LinkStress is grouped by its ``quasi_static`` flag (the static entries may differ)."""
    names = _IDS.get(_short(type_name))
    if names is None:
        return None
    group = bool(getattr(msg, "quasi_static", False))
    return group, tuple(np.ascontiguousarray(getattr(msg, k)).tobytes() for k in names)


@dataclass
class Undecodable:
    """Undecodable messages of one topic: how many, the first few log times (ns), the first reason."""

    count: int = 0
    first_times: list[int] = field(default_factory=list)
    first_reason: str = ""

    def add(self, log_time: int, reason: str) -> None:
        if not self.count:
            self.first_reason = reason
        self.count += 1
        if len(self.first_times) < FIRST_TIMES:
            self.first_times.append(int(log_time))


class MessageCheck:
    """Checks the messages of one bag in recorded order (the first on each topic is the
    reference for its ids); keeps a per-topic tally of the undecodable ones.

    Args:
        decode: ``decode(BagMessage) -> message`` (``BagReader.decode``: the bag's own schemas).
    """

    def __init__(self, decode) -> None:
        self._decode = decode
        self._ids: dict[tuple[str, Any], tuple[bytes, ...]] = {}
        self.undecodable: dict[str, Undecodable] = {}

    def decoded(self, m) -> Any | None:
        """The decoded message of a :class:`~track_twin.bag.BagMessage`, or None (counted) if it
        is undecodable."""
        try:
            msg = self._decode(m)
        except SchemaError as e:
            return self._bad(m, str(e))
        why = ragged(m.type_name, msg)
        if why is None:
            key = id_key(m.type_name, msg)
            if key is not None:
                ref = self._ids.setdefault((m.topic, key[0]), key[1])
                if ref != key[1]:
                    name = _IDS[_short(m.type_name)][0]
                    why = (f"{name} differs from the topic's first message "
                           f"({np.asarray(getattr(msg, name)).size} entries)")
        return msg if why is None else self._bad(m, why)

    def _bad(self, m, reason: str) -> None:
        self.undecodable.setdefault(m.topic, Undecodable()).add(m.log_time, reason)
        return None

    @property
    def total(self) -> int:
        """Undecodable messages seen on every topic."""
        return sum(u.count for u in self.undecodable.values())

    def ignored_lines(self) -> list[str]:
        """One line per topic: ``ignored N undecodable messages on TOPIC``."""
        return [f"ignored {u.count} undecodable message{'s' if u.count != 1 else ''} on {t}"
                for t, u in sorted(self.undecodable.items())]
