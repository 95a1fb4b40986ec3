"""BagWriter: a rosbag2-layout MCAP bag (``BAG/BAG_0.mcap`` + ``BAG/metadata.yaml``).

What it writes (the rules of rosbag2's MCAP storage plugin, ROS 2 Jazzy):
header profile ``ros2``; one schema per type (``pkg/msg/Type``, encoding ``ros2msg``, the full text
with dependencies, see :mod:`track_twin.bag.schema`); one channel per topic (message encoding
``cdr``, metadata ``offered_qos_profiles`` (YAML list) and ``topic_type_hash`` (RIHS01)); messages
in compressed chunks (zstd unless told otherwise) with CRCs and message indexes; on close a ``rosbag2`` metadata record
(``serialized_metadata``), the summary (schemas, channels, statistics, chunk and metadata indexes,
summary offsets) and the footer; then ``metadata.yaml`` (version 9).

Splitting: with ``max_file_bytes`` the bag rolls over to ``BAG_1.mcap``, ``BAG_2.mcap`` ... when a
file passes that size (at a chunk boundary), each file complete on its own (every schema and
channel, its own summary and ``rosbag2`` record), as rosbag2's ``--max-bag-size`` does. That also
bounds the writer's memory: the mcap writer keeps an index entry per chunk until its file is
finished (~1.5 KB per chunk: +0.8 MB/min at the suite's 1 kHz load), so a long recording would
otherwise grow without limit. ``metadata.yaml`` is rewritten at every roll, listing the files so far.

Crash safety: the file is unbuffered and the mcap writer emits each chunk (and its message indexes)
with single writes, so a SIGKILL leaves every finished chunk on disk; :func:`track_twin.bag.repair`
turns such a file into a finalised one. ``flush_interval`` bounds how long a message may sit in the
open chunk (the most a crash can lose); :meth:`BagWriter.flush` ends the chunk now.
"""

from __future__ import annotations

import os
import re
import shutil
import threading
import time
from collections.abc import Mapping, Sequence
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from types import TracebackType
from typing import Any

from mcap.writer import CompressionType, IndexType, Writer

from track_twin.bag import qos as qos_mod
from track_twin.bag import schema
from track_twin.bag.errors import BagError, BagExistsError, BagWriteError
from track_twin.bag.metadata import ROS_DISTRO, TopicInfo, bag_info, dump_info, write_metadata_yaml

DEFAULT_CHUNK_SIZE = 1 << 20  # bytes of uncompressed records per chunk
COMPRESSIONS = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4, "none": CompressionType.NONE}
"""Chunk compressions a bag can be written with (the names of ``track-record --compression``)."""
_TOPIC = re.compile(r"^/[A-Za-z0-9_~{}/]*$")


def _library() -> str:
    try:
        return f"track-twin {version('track-twin')}; mcap-python {version('mcap')}"
    except PackageNotFoundError:  # pragma: no cover - not installed as a distribution
        return "track-twin; mcap-python"


class _Sink:
    """An unbuffered binary file for the mcap writer: every write reaches the OS at once."""

    def __init__(self, path: Path) -> None:
        self._fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
        self._pos = 0

    def write(self, data: bytes | bytearray | memoryview) -> int:
        view = memoryview(data)
        n = len(view)
        while view:
            k = os.write(self._fd, view)
            view = view[k:]
        self._pos += n
        return n

    def tell(self) -> int:
        return self._pos

    def flush(self) -> None:
        pass

    def close(self, sync: bool = True) -> None:
        if self._fd >= 0:
            try:
                if sync:
                    os.fsync(self._fd)
            finally:
                os.close(self._fd)
                self._fd = -1


def bag_paths(path: str | os.PathLike[str], file_name: str | None = None) -> tuple[Path, Path]:
    """(bag directory, its ``.mcap``) for a bag path (rosbag2 names it ``<dir name>_0.mcap``)."""
    d = Path(path)
    if d.suffix == ".mcap":
        raise BagWriteError(f"{d}: give the bag directory, not a .mcap name (rosbag2 layout: BAG/BAG_0.mcap)")
    return d, d / (file_name or f"{d.name}_0.mcap")


NOT_A_DIRECTORY, NOT_EMPTY = "exists and is not a directory", "exists and is not empty"


def output_problem(path: str | os.PathLike[str]) -> str | None:
    """Why a new bag cannot go to ``path`` as it is: :data:`NOT_A_DIRECTORY`, :data:`NOT_EMPTY`
    (another bag or anything else; only an overwrite may replace it), or None (absent or empty).
    The one rule of the writer (:func:`check_output`), ``simulate``'s early check and ``up --record``'s
    argument."""
    p = Path(path)
    if p.exists() and not p.is_dir():
        return NOT_A_DIRECTORY
    if p.is_dir() and any(p.iterdir()):
        return NOT_EMPTY
    return None


def check_output(path: str | os.PathLike[str], overwrite: bool = False) -> bool:
    """BagExistsError (one line) if a new bag cannot go to ``path``; True if ``path`` holds
    something that the overwrite will replace."""
    problem = output_problem(path)
    if problem == NOT_A_DIRECTORY:
        raise BagExistsError(f"{path}: {problem}")
    if problem is not None and not overwrite:
        raise BagExistsError(f"{path}: {problem} (choose another output or overwrite)")
    return problem is not None


class BagWriter:
    """Write one rosbag2-layout MCAP bag. Use as a context manager or call :meth:`close`.

    Args:
        path: bag directory to create (``BAG``; the file is ``BAG/BAG_0.mcap``).
        chunk_size: uncompressed bytes per chunk before it is compressed and written.
        flush_interval: seconds (wall clock) after which an open chunk is written even if not
            full; None: only when full (and on :meth:`flush` / close).
        overwrite: replace an existing bag directory (removed first).
        custom_data: string key/values for rosbag2's ``custom_data``.
        file_name: name of the first ``.mcap`` inside the directory (default ``<dir name>_0.mcap``;
            later files of a split bag replace a trailing ``_0`` with ``_1``, ``_2`` ...).
        max_file_bytes: start a new file once the current one is this large (None: never split).
        compression: of the chunks, one of :data:`COMPRESSIONS`: ``zstd`` (the mcap library's level 3:
            the smallest files, ~6 ms per 1 MiB chunk of suite data here), ``lz4`` (~0.9 ms, 8 % larger;
            what a live recorder on a busy machine wants) or ``none``.

    Thread safe (one lock); the recorder writes from its executor thread.
    """

    def __init__(self, path: str | os.PathLike[str], *, chunk_size: int = DEFAULT_CHUNK_SIZE,
                 flush_interval: float | None = None, overwrite: bool = False,
                 custom_data: Mapping[str, str] | None = None, file_name: str | None = None,
                 max_file_bytes: int | None = None, compression: str = "zstd") -> None:
        self.path, self.mcap_path = bag_paths(path, file_name)
        if compression not in COMPRESSIONS:
            raise BagWriteError(f"compression {compression!r} is not one of {', '.join(COMPRESSIONS)}")
        self._compression = COMPRESSIONS[compression]
        if max_file_bytes is not None and max_file_bytes < 2 * max(chunk_size, 1024):
            raise BagWriteError(f"max_file_bytes {max_file_bytes} is below two chunks ({2 * chunk_size} bytes)")
        self._max_file_bytes = max_file_bytes
        self._first_name = self.mcap_path.name
        self._done_files: list[tuple[str, int, int, int]] = []   # finished files of a split bag
        self._defs: dict[str, tuple[str, str, bytes, dict]] = {}  # topic -> what registers its channel
        if chunk_size < 1024:
            raise BagWriteError(f"chunk_size {chunk_size} is below 1024 bytes")
        self._chunk_size = int(chunk_size)
        self._flush_interval = flush_interval
        self._overwrite = overwrite
        self._custom = {str(k): str(v) for k, v in (custom_data or {}).items()}
        self._lock = threading.Lock()
        self._writer: Writer | None = None
        self._sink: _Sink | None = None
        self._closed = False
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, int] = {}
        self._topics: dict[str, TopicInfo] = {}
        self._start = 0
        self._end = 0
        self._count = 0
        self._file_start = self._file_end = self._file_count = 0
        self._chunk_opened = time.monotonic()
        self._pending = 0

    # -- life cycle ---------------------------------------------------------------------------
    def open(self) -> BagWriter:
        """Create the bag directory and start the file (called by ``__enter__``)."""
        if self._writer is not None or self._closed:
            raise BagWriteError(f"{self.path}: bag already opened")
        if check_output(self.path, self._overwrite):
            shutil.rmtree(self.path)
        try:
            self.path.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise BagWriteError(f"{self.path}: cannot create the bag ({e.strerror or e})") from None
        self._start_file()
        return self

    def _file_name(self, index: int) -> str:
        if index == 0:
            return self._first_name
        stem = self._first_name[:-len(".mcap")] if self._first_name.endswith(".mcap") else self._first_name
        stem = stem[:-2] if stem.endswith("_0") else stem
        return f"{stem}_{index}.mcap"

    def _start_file(self) -> None:
        """Open the next storage file and register every known schema and channel in it."""
        self.mcap_path = self.path / self._file_name(len(self._done_files))
        try:
            self._sink = _Sink(self.mcap_path)
        except OSError as e:
            raise BagWriteError(f"{self.path}: cannot create the bag ({e.strerror or e})") from None
        self._writer = Writer(self._sink, chunk_size=self._chunk_size, compression=self._compression,
                              index_types=IndexType.ALL, repeat_channels=True, repeat_schemas=True,
                              use_chunking=True, use_statistics=True, use_summary_offsets=True,
                              enable_crcs=True)
        self._guard(self._writer.start, "ros2", _library())
        self._schemas, self._channels = {}, {}
        for topic, (type_name, encoding, data, metadata) in self._defs.items():
            self._add_channel(topic, type_name, encoding, data, metadata)
        self._file_start = self._file_end = self._file_count = 0
        self._chunk_opened = time.monotonic()

    def _finish_file(self) -> None:
        """rosbag2 record, summary and footer of the current file; caller holds the lock."""
        w = self._require_open()
        self._guard(w.add_metadata, "rosbag2", {"serialized_metadata": dump_info(self.info()),
                                                "ROS_DISTRO": ROS_DISTRO})
        self._guard(w.finish)
        assert self._sink is not None
        try:
            self._sink.close()
        except OSError as e:
            raise BagWriteError(f"{self.mcap_path}: cannot close ({e.strerror or e})") from None

    def _roll(self) -> None:
        """Finish the current file and go on in the next one (caller holds the lock)."""
        self._finish_file()
        self._done_files.append(self._current_file())
        self._start_file()
        self._write_metadata_yaml(self.info())

    def _write_metadata_yaml(self, info: dict[str, Any]) -> None:
        try:
            write_metadata_yaml(self.path, info)
        except OSError as e:
            raise BagWriteError(f"{self.path}: cannot write metadata.yaml ({e.strerror or e})") from None

    def _current_file(self) -> tuple[str, int, int, int]:
        return (self.mcap_path.name, self._file_start, max(0, self._file_end - self._file_start), self._file_count)

    def __enter__(self) -> BagWriter:
        return self.open() if self._writer is None else self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()

    @property
    def closed(self) -> bool:
        return self._closed

    @property
    def message_count(self) -> int:
        return self._count

    @property
    def counts(self) -> dict[str, int]:
        """Messages written per topic."""
        return {name: t.message_count for name, t in self._topics.items()}

    @property
    def topics(self) -> dict[str, TopicInfo]:
        return dict(self._topics)

    # -- topics -------------------------------------------------------------------------------
    def add_topic(self, name: str, type_name: str, *, qos_profiles: Sequence[Mapping[str, Any]] | None = None,
                  msgdef: str | None = None, type_hash: str | None = None) -> None:
        """Declare a topic. Idempotent for the same type; another type for a known topic is an error.

        Args:
            name: topic name (``/track/body_states``).
            type_name: ``pkg/msg/Type`` (``pkg/Type`` accepted).
            qos_profiles: offered QoS profile dicts (:mod:`track_twin.bag.qos`) as a live recording
                stores them; None: one reliable, volatile, keep-last 10 profile.
            msgdef: ``ros2msg`` schema text; None: built from the installed definitions.
            type_hash: RIHS01 hash; None: the installed type's.
        """
        if not _TOPIC.match(name):
            raise BagWriteError(f"topic name {name!r} is not an absolute ROS topic name")
        typ = schema.normalize_type(type_name)
        if qos_profiles is None:
            qos_profiles = [qos_mod.as_offered(qos_mod.profile())]
        profiles = [dict(p) for p in qos_profiles]
        for p in profiles:
            try:
                qos_mod.validate(p)
            except ValueError as e:
                raise BagWriteError(f"{name}: {e}") from None
        text = msgdef if msgdef is not None else schema.msgdef(typ)
        digest = type_hash if type_hash is not None else schema.type_hash(typ)
        metadata = {"offered_qos_profiles": qos_mod.dump(profiles), "topic_type_hash": digest}
        with self._lock:
            known = self._topics.get(name)
            if known is not None:
                if known.type_name != typ:
                    raise BagWriteError(f"{name}: already added as {known.type_name}, not {typ}")
                return
            self._add_channel(name, typ, "ros2msg", text.encode("utf-8"), metadata)
            self._topics[name] = TopicInfo(name, typ, 0, profiles, digest)

    def _add_channel(self, topic: str, type_name: str, schema_encoding: str, schema_data: bytes,
                     metadata: Mapping[str, str]) -> None:
        """Register schema (once per type) and channel in the current file, and remember them
        for the next file of a split bag; caller holds the lock."""
        self._defs[topic] = (type_name, schema_encoding, schema_data, dict(metadata))
        w = self._require_open()
        sid = self._schemas.get(type_name)
        if sid is None:
            sid = self._guard(w.register_schema, type_name, schema_encoding, schema_data)
            self._schemas[type_name] = sid
        self._channels[topic] = self._guard(w.register_channel, topic, "cdr", sid, dict(metadata))

    def add_channel_raw(self, topic: str, type_name: str, schema_encoding: str, schema_data: bytes,
                        metadata: Mapping[str, str]) -> None:
        """Declare a topic with schema and channel metadata given verbatim (used by repair)."""
        with self._lock:
            if topic in self._topics:
                return
            self._add_channel(topic, type_name, schema_encoding, schema_data, metadata)
            self._topics[topic] = TopicInfo.from_channel(topic, type_name, metadata)

    # -- messages -----------------------------------------------------------------------------
    def write(self, topic: str, data: bytes | bytearray | memoryview, log_time_ns: int,
              publish_time_ns: int | None = None, sequence: int = 0) -> None:
        """Append one serialised (CDR) message.

        ``log_time_ns``: receive time (rosbag2's recv_timestamp; replay paces by it);
        ``publish_time_ns``: send time (None: the log time). rosbag2 players treat a publish time
        of 0 as missing, so 0 is refused: offset sim time by an epoch if you write sim time.
        """
        pub = log_time_ns if publish_time_ns is None else publish_time_ns
        if log_time_ns < 0 or pub <= 0:
            raise BagWriteError(f"{topic}: log time {log_time_ns} / publish time {pub}: times must be > 0 ns")
        with self._lock:
            w = self._require_open()
            cid = self._channels.get(topic)
            if cid is None:
                raise BagWriteError(f"{topic}: not added to the bag (call add_topic first)")
            self._guard(w.add_message, cid, int(log_time_ns), bytes(data), int(pub), int(sequence) & 0xFFFFFFFF)
            if self._count == 0 or log_time_ns < self._start:
                self._start = int(log_time_ns)
            if log_time_ns > self._end:
                self._end = int(log_time_ns)
            if self._file_count == 0 or log_time_ns < self._file_start:
                self._file_start = int(log_time_ns)
            self._file_end = max(self._file_end, int(log_time_ns))
            self._count += 1
            self._file_count += 1
            self._pending += 1
            self._topics[topic].message_count += 1
            if self._flush_interval is not None and time.monotonic() - self._chunk_opened >= self._flush_interval:
                self._flush_locked()
            if self._max_file_bytes is not None and self._sink is not None \
                    and self._sink.tell() >= self._max_file_bytes:
                self._flush_locked()
                self._roll()

    def flush(self) -> None:
        """Write the open chunk now (a crash after this loses nothing written before it)."""
        with self._lock:
            if self._writer is not None and not self._closed:
                self._flush_locked()

    def flush_if_due(self) -> None:
        """:meth:`flush` if the open chunk is older than ``flush_interval`` (for idle timers)."""
        if self._flush_interval is not None and self._pending and \
                time.monotonic() - self._chunk_opened >= self._flush_interval:
            self.flush()

    def _flush_locked(self) -> None:
        if self._pending:
            self._guard(self._require_open().flush)
        self._pending = 0
        self._chunk_opened = time.monotonic()

    # -- closing ------------------------------------------------------------------------------
    def info(self) -> dict[str, Any]:
        """The rosbag2 ``rosbag2_bagfile_information`` of what has been written so far."""
        files = [*self._done_files, self._current_file()]
        return bag_info(list(self._topics.values()), files, custom_data=self._custom)

    def close(self) -> dict[str, Any]:
        """Finalise: last chunk, rosbag2 metadata record, summary, footer, metadata.yaml.

        Returns the bag information mapping. Closing twice is harmless.
        """
        with self._lock:
            if self._closed:
                return self.info()
            if self._writer is None:
                self._closed = True
                return self.info()
            info = self.info()
            self._finish_file()
            self._closed = True
            self._write_metadata_yaml(info)
            return info

    def abandon(self) -> None:
        """Close the file without finalising it, as a crash would (for tests and benchmarks)."""
        with self._lock:
            if self._sink is not None:
                self._sink.close(sync=False)
            self._closed = True

    # -- helpers ------------------------------------------------------------------------------
    def _require_open(self) -> Writer:
        if self._closed:
            raise BagWriteError(f"{self.path}: bag is closed")
        if self._writer is None:
            raise BagWriteError(f"{self.path}: bag is not open (use it as a context manager or call open())")
        return self._writer

    def _guard(self, fn: Any, *args: Any) -> Any:
        try:
            return fn(*args)
        except BagError:
            raise
        except OSError as e:
            raise BagWriteError(f"{self.mcap_path}: write failed ({e.strerror or e})") from None
