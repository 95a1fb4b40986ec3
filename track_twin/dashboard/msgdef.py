"""Complete message definitions in rosbag2's ``ros2msg`` form, from the installed ``.msg`` files.

rosbag2 (docs/message_definition_encoding.md) stores a type's ``.msg`` text first, then each
dependency (recursively, each once) after a line of 80 ``=`` and a line ``MSG: pkg/msg/Type``.
Foxglove and PlotJuggler build their CDR decoders from that text, so a client needs no ROS.

The ``.msg`` files are looked up under ``<prefix>/share/<pkg>/msg/`` of the ament prefixes
(``AMENT_PREFIX_PATH``) and of this Python's ``sys.prefix`` (where the PyPI ROS wheels and the
project's track_msgs install them).
"""

from __future__ import annotations

import os
import re
import sys
from functools import cache
from pathlib import Path

SEPARATOR = "=" * 80
PRIMITIVES = frozenset({
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32", "uint32",
    "int64", "uint64", "string", "wstring",
})


class MsgDefError(LookupError):
    """A ``.msg`` file of a type (or of one of its dependencies) was not found."""


def _prefixes() -> list[Path]:
    out = [Path(p) for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    out.append(Path(sys.prefix))
    return list(dict.fromkeys(out))


def normalise(type_name: str, package: str | None = None) -> str:
    """``pkg/Type`` or ``pkg/msg/Type`` (or ``Type`` inside ``package``) -> ``pkg/msg/Type``."""
    parts = type_name.split("/")
    if len(parts) == 3:
        return type_name
    if len(parts) == 2:
        return f"{parts[0]}/msg/{parts[1]}"
    if package is None:
        raise MsgDefError(f"type '{type_name}' has no package")
    if type_name == "Header":
        return "std_msgs/msg/Header"
    return f"{package}/msg/{type_name}"


@cache
def msg_text(type_name: str) -> str:
    """The ``.msg`` file text of ``pkg/msg/Type`` (verbatim)."""
    pkg, _, name = normalise(type_name).split("/")
    for prefix in _prefixes():
        p = prefix / "share" / pkg / "msg" / f"{name}.msg"
        if p.is_file():
            return p.read_text(encoding="utf-8")
    raise MsgDefError(f"{type_name}: no {pkg}/msg/{name}.msg under {', '.join(map(str, _prefixes()))}")


_FIELD = re.compile(r"^\s*([A-Za-z][\w/]*)")


def dependencies(text: str, package: str) -> list[str]:
    """Non-primitive field types of one ``.msg`` text, in order, as ``pkg/msg/Type``."""
    out = []
    for line in text.splitlines():
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        m = _FIELD.match(line)
        if not m:
            continue
        base = re.sub(r"\[.*$", "", m.group(1))  # arrays
        base = base.split("<=", 1)[0]  # bounded strings
        if base in PRIMITIVES:
            continue
        out.append(normalise(base, package))
    return out


@cache
def ros2msg_definition(type_name: str) -> str:
    """The complete ``ros2msg`` definition of ``pkg/msg/Type`` (the type itself, then every
    dependency once, depth first)."""
    root = normalise(type_name)
    seen = [root]
    stack = [root]
    while stack:
        cur = stack.pop(0)
        deps = dependencies(msg_text(cur), cur.split("/")[0])
        new = [d for d in dict.fromkeys(deps) if d not in seen]
        seen.extend(new)
        stack = new + stack
    parts = [msg_text(root).rstrip("\n")]
    for dep in seen[1:]:
        parts.append(f"{SEPARATOR}\nMSG: {dep}\n{msg_text(dep).rstrip(chr(10))}")
    return "\n".join(parts) + "\n"
