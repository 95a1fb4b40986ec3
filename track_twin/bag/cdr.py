"""Exact CDR bytes without DDS, and decoding from the schemas a bag carries.

DDS (Fast DDS here) puts on the wire: the 4-byte encapsulation header ``00 01 00 00`` (CDR, little
endian), the message in XCDR1 layout with *zeroed* alignment padding, and nothing after the last
field. ``rclpy.serialization.serialize_message`` gives the same layout but with uninitialised
padding and a few trailing bytes, which strict readers reject (rosbags: "CDR message size
mismatch") and which are not byte-identical with what a recorder stores. :func:`encode` therefore
re-serialises through rosbags' CDR serializer (generated from the installed ``.msg`` definitions),
which writes the canonical form: same field bytes (NaN payloads and -0.0 included), zero padding,
exact length. ``test/test_bag_cdr.py`` checks that this equals what a raw subscription receives.

:class:`Codec` holds a rosbags typestore per set of definitions; :func:`installed_codec` is the one
built from the installed message packages (used by :func:`encode`), :meth:`Codec.from_msgdefs`
builds one from the schema texts embedded in a bag (used by the reader, so a bag decodes without
the message packages being installed).
"""

from __future__ import annotations

import threading
from collections.abc import Mapping
from typing import Any

from track_twin.bag import schema
from track_twin.bag.errors import SchemaError

CDR_LE_HEADER = b"\x00\x01\x00\x00"


class Codec:
    """CDR serialisation and deserialisation for a set of message types (a rosbags typestore)."""

    def __init__(self) -> None:
        from rosbags.typesys import Stores, get_typestore

        self._store = get_typestore(Stores.EMPTY)
        self._lock = threading.Lock()
        self._known: set[str] = set()

    @classmethod
    def from_msgdefs(cls, msgdefs: Mapping[str, str]) -> Codec:
        """A codec for the types given as ``{pkg/msg/Type: ros2msg schema text}``."""
        codec = cls()
        for name, text in msgdefs.items():
            codec.add_msgdef(name, text)
        return codec

    def add_msgdef(self, type_name: str, text: str) -> None:
        """Register a type (and its dependencies) from its ``ros2msg`` schema text."""
        name = schema.normalize_type(type_name)
        with self._lock:
            if name in self._known:
                return
            types = schema.parse_msgdef(name, text)
            new = {k: v for k, v in types.items() if k not in self._store.fielddefs}
            try:
                if new:
                    self._store.register(new)
            except Exception as e:  # rosbags TypesysError and friends
                raise SchemaError(f"cannot register {name}: {e}") from None
            self._known.add(name)

    def knows(self, type_name: str) -> bool:
        return schema.normalize_type(type_name) in self._known

    def _require(self, type_name: str) -> str:
        name = schema.normalize_type(type_name)
        if name not in self._known:
            raise SchemaError(f"no definition registered for {name}")
        return name

    def deserialize(self, raw: bytes | memoryview, type_name: str) -> Any:
        """Decode CDR bytes into a rosbags message object; strict: trailing garbage is an error."""
        name = self._require(type_name)
        try:
            return self._store.deserialize_cdr(raw, name)
        except Exception as e:  # SerdeError, struct.error, ...
            raise SchemaError(f"cannot decode a {name} message ({len(raw)} bytes): {e}") from None

    def serialize(self, obj: Any, type_name: str) -> bytes:
        """Canonical CDR (little endian, zero padding, exact length) of a rosbags message object."""
        name = self._require(type_name)
        return bytes(self._store.serialize_cdr(obj, name, little_endian=True))

    def canonical(self, raw: bytes | memoryview, type_name: str) -> bytes:
        """The canonical CDR of possibly sloppy CDR bytes (garbage padding, trailing bytes)."""
        name = self._require(type_name)
        view = memoryview(raw)
        if len(view) < 4 or bytes(view[:2]) not in (b"\x00\x00", b"\x00\x01"):
            raise SchemaError(f"{name}: not CDR (encapsulation header {bytes(view[:4]).hex()})")
        msgdef = self._store.get_msgdef(name)
        func = msgdef.deserialize_cdr_le if view[1] else msgdef.deserialize_cdr_be
        try:
            obj, _ = func(view[4:], 0, msgdef.cls, self._store)
        except Exception as e:
            raise SchemaError(f"cannot decode a {name} message ({len(view)} bytes): {e}") from None
        return bytes(self._store.serialize_cdr(obj, name, little_endian=True))

    def message_class(self, type_name: str) -> Any:
        """rosbags dataclass of a type (to build messages for :meth:`serialize`)."""
        return self._store.types[self._require(type_name)]


_installed: Codec | None = None
_installed_lock = threading.Lock()


def installed_codec(*type_names: str) -> Codec:
    """The process-wide codec of installed types; registers the named types on first use."""
    global _installed
    with _installed_lock:
        if _installed is None:
            _installed = Codec()
    for t in type_names:
        if not _installed.knows(t):
            _installed.add_msgdef(t, schema.msgdef(t))
    return _installed


def type_name_of(msg_or_class: Any) -> str:
    """``pkg/msg/Type`` of an rclpy message object or class."""
    cls = msg_or_class if isinstance(msg_or_class, type) else type(msg_or_class)
    module = cls.__module__.split(".")
    if len(module) < 2 or module[1] != "msg":
        raise SchemaError(f"{cls.__qualname__} is not an rclpy message class (module {cls.__module__})")
    return f"{module[0]}/msg/{cls.__name__}"


def encode(msg: Any) -> bytes:
    """The exact bytes DDS would carry for an rclpy message object (see the module docstring)."""
    from rclpy.serialization import serialize_message

    name = type_name_of(msg)
    return installed_codec(name).canonical(serialize_message(msg), name)
