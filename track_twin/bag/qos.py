"""QoS profiles as rosbag2 stores them (metadata version 9), without importing rclpy.

A profile is a plain dict::

    {history: keep_last, depth: 10, reliability: reliable, durability: volatile,
     deadline: {sec, nsec}, lifespan: {sec, nsec}, liveliness: automatic,
     liveliness_lease_duration: {sec, nsec}, avoid_ros_namespace_conventions: false}

Channel metadata ``offered_qos_profiles`` is the YAML text of a list of them; ``metadata.yaml``
holds the list itself. :func:`from_rclpy` converts an ``rclpy.qos.QoSProfile`` (duck typed) and
:func:`to_rclpy` goes back (imports rclpy).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import yaml

INFINITE_NS = 2**63 - 1
_ENUMS = {
    "history": ("system_default", "keep_last", "keep_all", "unknown"),
    "reliability": ("system_default", "reliable", "best_effort", "unknown", "best_available"),
    "durability": ("system_default", "transient_local", "volatile", "unknown", "best_available"),
    "liveliness": ("system_default", "automatic", "", "manual_by_topic", "unknown", "best_available"),
}
_DURATIONS = ("deadline", "lifespan", "liveliness_lease_duration")

QosDict = dict[str, Any]


def duration_dict(ns: int) -> dict[str, int]:
    """``{sec, nsec}`` of a duration in ns (rosbag2 writes infinity as 9223372036 s 854775807 ns)."""
    ns = max(0, min(int(ns), INFINITE_NS))
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def profile(history: str = "keep_last", depth: int = 10, reliability: str = "reliable",
            durability: str = "volatile", *, deadline_ns: int = 0, lifespan_ns: int = 0,
            liveliness: str = "system_default", liveliness_lease_ns: int = 0,
            avoid_ros_namespace_conventions: bool = False) -> QosDict:
    """A profile dict with rclpy's defaults for what is not given (0 ns = the rmw default)."""
    out = {"history": history, "depth": int(depth), "reliability": reliability, "durability": durability,
           "deadline": duration_dict(deadline_ns), "lifespan": duration_dict(lifespan_ns),
           "liveliness": liveliness, "liveliness_lease_duration": duration_dict(liveliness_lease_ns),
           "avoid_ros_namespace_conventions": bool(avoid_ros_namespace_conventions)}
    validate(out)
    return out


def validate(p: Mapping[str, Any]) -> None:
    """Raise ValueError unless ``p`` is a well-formed profile dict."""
    for key, names in _ENUMS.items():
        if p.get(key) not in names or p.get(key) == "":
            raise ValueError(f"QoS {key} {p.get(key)!r} is not one of {', '.join(n for n in names if n)}")
    if not isinstance(p.get("depth"), int) or p["depth"] < 0:
        raise ValueError(f"QoS depth {p.get('depth')!r} is not a non-negative integer")
    for key in _DURATIONS:
        d = p.get(key)
        if not (isinstance(d, Mapping) and isinstance(d.get("sec"), int) and isinstance(d.get("nsec"), int)):
            raise ValueError(f"QoS {key} {d!r} is not {{sec, nsec}}")


def _enum_name(value: Any, key: str) -> str:
    name = getattr(value, "name", None)
    if isinstance(name, str):
        return name.lower()
    names = _ENUMS[key]
    i = int(value)
    return names[i] if 0 <= i < len(names) and names[i] else "unknown"


def _ns(value: Any) -> int:
    ns = getattr(value, "nanoseconds", value)
    return int(ns)


def from_rclpy(q: Any) -> QosDict:
    """Profile dict of an ``rclpy.qos.QoSProfile`` (e.g. ``TopicEndpointInfo.qos_profile``)."""
    return {
        "history": _enum_name(q.history, "history"),
        "depth": int(q.depth),
        "reliability": _enum_name(q.reliability, "reliability"),
        "durability": _enum_name(q.durability, "durability"),
        "deadline": duration_dict(_ns(q.deadline)),
        "lifespan": duration_dict(_ns(q.lifespan)),
        "liveliness": _enum_name(q.liveliness, "liveliness"),
        "liveliness_lease_duration": duration_dict(_ns(q.liveliness_lease_duration)),
        "avoid_ros_namespace_conventions": bool(q.avoid_ros_namespace_conventions),
    }


def _dur_ns(d: Mapping[str, int]) -> int:
    return int(d["sec"]) * 1_000_000_000 + int(d["nsec"])


def to_rclpy(p: Mapping[str, Any], *, depth: int | None = None) -> Any:
    """An ``rclpy.qos.QoSProfile`` from a profile dict; unknown/0-depth history becomes keep_last."""
    from rclpy.duration import Duration
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile, ReliabilityPolicy

    def dur(key: str) -> Duration:
        ns = _dur_ns(p[key])
        return Duration(nanoseconds=0 if ns >= INFINITE_NS else ns)

    history = p["history"] if p["history"] in ("keep_last", "keep_all") else "keep_last"
    d = depth if depth is not None else (p["depth"] or 10)
    rel = p["reliability"] if p["reliability"] in ("reliable", "best_effort") else "reliable"
    dura = p["durability"] if p["durability"] in ("volatile", "transient_local") else "volatile"
    live = p["liveliness"] if p["liveliness"] in ("automatic", "manual_by_topic") else "system_default"
    return QoSProfile(history=HistoryPolicy[history.upper()], depth=d,
                      reliability=ReliabilityPolicy[rel.upper()], durability=DurabilityPolicy[dura.upper()],
                      deadline=dur("deadline"), lifespan=dur("lifespan"),
                      liveliness=LivelinessPolicy[live.upper()],
                      liveliness_lease_duration=dur("liveliness_lease_duration"),
                      avoid_ros_namespace_conventions=bool(p["avoid_ros_namespace_conventions"]))


def as_offered(p: Mapping[str, Any]) -> QosDict:
    """The profile as DDS discovery reports a publisher's offer (what a recorder stores): history
    unknown with depth 0 (not announced), unset (0) durations infinite, liveliness automatic."""
    out = dict(p)
    out["history"], out["depth"] = "unknown", 0
    for key in _DURATIONS:
        if _dur_ns(out[key]) == 0:
            out[key] = duration_dict(INFINITE_NS)
    if out["liveliness"] == "system_default":
        out["liveliness"] = "automatic"
    return out


def adapt(offered: Sequence[Mapping[str, Any]], default: Mapping[str, Any]) -> QosDict:
    """The profile a subscriber (recorder) should request to match every offered profile.

    rosbag2's rule: reliable only if every publisher offers reliable, transient_local only if every
    publisher offers it; the rest (history, depth) from ``default``. No offers: ``default``.
    """
    out = dict(default)
    if offered:
        out["reliability"] = ("reliable" if all(o.get("reliability") == "reliable" for o in offered)
                              else "best_effort")
        out["durability"] = ("transient_local" if all(o.get("durability") == "transient_local" for o in offered)
                             else "volatile")
    return out


def dump(profiles: Sequence[Mapping[str, Any]]) -> str:
    """YAML text of a profile list, as rosbag2 puts it in the channel metadata."""
    if not profiles:
        return ""
    return yaml.safe_dump([dict(p) for p in profiles], sort_keys=False, default_flow_style=False).strip()


def load(text: str | Sequence[Mapping[str, Any]] | None) -> list[QosDict]:
    """Profile list from channel metadata YAML (or a list already); ValueError if malformed."""
    if not text:
        return []
    items = yaml.safe_load(text) if isinstance(text, str) else text
    if not isinstance(items, list):
        raise ValueError("offered_qos_profiles is not a list")
    out = []
    for item in items:
        if not isinstance(item, Mapping):
            raise ValueError("an offered QoS profile is not a mapping")
        item = dict(item)
        for key, names in _ENUMS.items():  # metadata version 8 wrote the enums as integers
            if isinstance(item.get(key), int):
                i = item[key]
                item[key] = names[i] if 0 <= i < len(names) and names[i] else "unknown"
        validate(item)
        out.append(item)
    return out
