"""``track-record``: record ROS 2 topics into a rosbag2-layout MCAP bag (what ``ros2 bag record``
does, which is not available from PyPI).

How it records:

* Subscriptions are created when a topic's publisher is discovered (the graph is polled every
  ``discovery_period``), with the type the graph reports (the suite table of
  :mod:`track_twin.topics` names the default topics) and a QoS adapted to the offered ones as
  rosbag2 does: reliable only if every publisher is reliable, transient_local only if every
  publisher is; keep_last with a deep history (``depth``, default 1000). The offered QoS profiles
  and the type hash from the graph go into the channel metadata. Once a subscription has matched
  every publisher the graph shows, it says so (``matched TOPIC from NODE, ...``): the launcher
  waits for that line before the simulation publishes.
* Subscriptions are ``raw=True``: the CDR bytes that arrived are stored in canonical form
  (:meth:`track_twin.bag.cdr.Codec.canonical`: the same field bytes, alignment padding zeroed,
  zero-padded to 4 bytes). Fast DDS leaves stale bytes in the padding when a publisher's buffer is
  reused for a message of another layout, and pads differently within one process; canonical
  bytes make the bag byte-identical to the batch path's ``encode`` and independent of where the
  recorder ran. Log time is the DDS reception time, publish time the source timestamp (both from
  the message info).
* Throughput: a subscription callback drains its own queue and then every other subscription's
  with ``take_message`` (one executor wake-up per step of the simulation instead of one per
  message). See bench/bench_bag.py for the measured figures.
* ``--namespace NAME``: the suite topics (and the ``--topics`` names) are recorded under ``/NAME``
  (``/NAME/track/body_states``, ...; :func:`track_twin.topics.resolve`), as a twin started with
  ``track-twin up --namespace NAME`` publishes them; the bag keeps those full names, and the
  report, replay and dashboard find the namespace from them. The recorder's node lives there too.
* Stopping: SIGINT or SIGTERM (or ``--duration``) ends the spin loop; what is still queued is
  taken, the bag is finalised (summary, indexes, ``metadata.yaml``) and where it is and the counts
  are printed. A SIGKILL leaves every chunk written so far (at most ``flush_interval`` seconds or
  one chunk is lost); ``track-twin bag repair`` finalises such a bag.

:class:`Recorder` is the importable part: ``Recorder(node, writer, topics)`` on any node, spun by
any ``SingleThreadedExecutor`` (the launcher runs it in a thread), then ``close()``.
"""

from __future__ import annotations

import argparse
import importlib
import signal
import sys
import threading
import time
from collections.abc import Mapping, Sequence
from datetime import datetime
from pathlib import Path
from typing import Any

from track_core.contract import RECORDER_NODE
from track_twin.argtypes import OneLineParser, positive_seconds
from track_twin.bag import qos as qos_mod
from track_twin.bag.cdr import installed_codec, wire_form
from track_twin.bag.errors import BagError, SchemaError
from track_twin.bag.writer import COMPRESSIONS, DEFAULT_CHUNK_SIZE, BagWriter
from track_twin.nodes.common import take_queued
from track_twin.provenance import RUN_ID_KEY
from track_twin.runtime.priority import lower_priority
from track_twin.startup import recorder_matched_line
from track_twin.topics import SUITE_TOPICS, normalize_namespace, resolve

IGNORED_TOPICS = frozenset({"/rosout", "/parameter_events"})


def import_message(type_name: str) -> Any:
    """The rclpy message class of ``pkg/msg/Type``; ImportError/AttributeError if not installed."""
    pkg, _, name = type_name.split("/")
    return getattr(importlib.import_module(f"{pkg}.msg"), name)


class Recorder:
    """Record topics of ``node``'s graph into ``writer``.

    Args:
        node: an rclpy node (the recorder creates its subscriptions and one timer on it).
        writer: an open :class:`~track_twin.bag.writer.BagWriter`.
        topics: topic names to record; None: the suite table; ``["*"]``: every topic seen. Each
            name is taken under ``namespace`` (as the suite table's names are).
        depth: history depth of the subscriptions.
        discovery_period: seconds between graph polls.
        coalesce: a callback also drains the other subscriptions (the other topics of the same
            step are usually queued by then): fewer executor wake-ups, ~20 % less CPU at 1 kHz.
        log: a callable taking one line (default: the node's logger at info level).
        namespace: the twin's namespace (``''``: the root one).
    """

    def __init__(self, node: Any, writer: BagWriter, topics: Sequence[str] | None = None, *,
                 depth: int = 1000, discovery_period: float = 0.1, coalesce: bool = True,
                 log: Any = None, namespace: str = "") -> None:
        self.node = node
        self.writer = writer
        self.all_topics = topics is not None and list(topics) == ["*"]
        names = [] if self.all_topics else list(topics if topics is not None else SUITE_TOPICS)
        self.wanted: list[str] = [resolve("/" + n.lstrip("/"), namespace) for n in names]
        self._specs = {resolve(n, namespace): t for n, t in SUITE_TOPICS.items()}
        self.depth = int(depth)
        self._log = log or (lambda line: node.get_logger().info(line))
        self._subs: dict[str, Any] = {}
        self._matched: dict[str, list[str]] = {}  # topic -> publisher nodes last said matched
        self._counts: dict[str, tuple[int, int]] = {}  # topic -> (graph, matched) publishers when all matched
        self.coalesce = coalesce
        self._types: dict[str, str] = {}
        self._codec = installed_codec()
        self._warned: set[str] = set()
        self._lock = threading.Lock()
        self._closed = False
        self.error: BaseException | None = None
        self._timer = node.create_timer(discovery_period, self._poll)
        self._poll()

    # -- discovery ----------------------------------------------------------------------------
    @property
    def subscribed(self) -> list[str]:
        """Topics with a subscription so far."""
        return list(self._subs)

    @property
    def counts(self) -> dict[str, int]:
        return self.writer.counts

    def _warn_once(self, key: str, line: str) -> None:
        if key not in self._warned:
            self._warned.add(key)
            self.node.get_logger().warning(line)

    def _poll(self) -> None:
        if self._closed:
            return
        self.writer.flush_if_due()
        if self.all_topics:
            names = [n for n, _ in self.node.get_topic_names_and_types() if n not in IGNORED_TOPICS]
        else:
            names = self.wanted
        for name in names:
            if name not in self._subs:
                self._try_subscribe(name)
        self._report_matches()

    def _report_matches(self) -> None:
        """Say (one line) when a subscription has matched every publisher the graph shows on its
        topic, naming their nodes, and again when that set changes
        (:func:`track_twin.nodes.common.matched_publishers`): ``track-twin up`` starts the
        simulation only once the recorder said it matched the stress node and the simulation."""
        from track_twin.nodes.common import matched_publishers

        for topic, sub in self._subs.items():
            # the endpoint query costs ~0.3 ms a topic; two counts ~0.02 ms: ask only on a change
            counts = (self.node.count_publishers(topic), sub.get_publisher_count())
            if counts == self._counts.get(topic):
                continue
            names = matched_publishers(self.node, sub)
            if names:  # all matched: the counts are settled (else ask again at the next poll)
                self._counts[topic] = counts
            if names and names != self._matched.get(topic):
                self._matched[topic] = names
                self._log(recorder_matched_line(topic, names))

    def _try_subscribe(self, topic: str) -> None:
        infos = [i for i in self.node.get_publishers_info_by_topic(topic) if i.node_name != self.node.get_name()
                 or i.node_namespace != self.node.get_namespace()]
        if not infos:
            return
        types = sorted({i.topic_type for i in infos})
        if len(types) > 1:
            self._warn_once(topic, f"not recording {topic}: publishers disagree on its type ({', '.join(types)})")
            return
        type_name = types[0]
        spec = self._specs.get(topic)
        if spec is not None and spec.type_name != type_name:
            self._warn_once(topic + "#type", f"{topic} is published as {type_name}, the suite table says "
                                             f"{spec.type_name}; recording {type_name}")
        try:
            msg_type = import_message(type_name)
        except (ImportError, AttributeError, ValueError):
            self._warn_once(topic, f"not recording {topic}: message type {type_name} is not installed here")
            return
        offered = [qos_mod.from_rclpy(i.qos_profile) for i in infos]
        request = qos_mod.adapt(offered, qos_mod.profile(depth=self.depth))
        hashes = {str(i.topic_type_hash) for i in infos if getattr(i, "topic_type_hash", None) is not None}
        hashes = {h for h in hashes if h.startswith("RIHS01_") and h != "RIHS01_" + "0" * 64}
        try:
            installed_codec(type_name)
        except SchemaError as e:
            self._warn_once(topic, f"not recording {topic}: {e}")
            return
        self.writer.add_topic(topic, type_name, qos_profiles=offered,
                              type_hash=hashes.pop() if len(hashes) == 1 else None)
        self._types[topic] = type_name
        holder: list[Any] = []
        sub = self.node.create_subscription(msg_type, topic, lambda data, info: self._on_message(topic, holder[0],
                                            data, info), qos_mod.to_rclpy(request), raw=True)
        holder.append(sub)
        self._subs[topic] = sub
        self._log(f"recording {topic} ({type_name}, {request['reliability']}, {request['durability']})")

    # -- messages -----------------------------------------------------------------------------
    def _store(self, topic: str, data: bytes, info: Mapping[str, int]) -> None:
        recv = int(info.get("received_timestamp") or 0) or time.time_ns()
        src = int(info.get("source_timestamp") or 0) or recv
        type_name = self._types[topic]
        try:
            data = self._codec.canonical(data, type_name)
        except SchemaError as e:  # store what came, as it came
            self._warn_once(topic + "#cdr", f"{topic}: stored a message as received: {e}")
            data = wire_form(data)
        self.writer.write(topic, data, recv, src, int(info.get("publication_sequence_number") or 0))

    def _on_message(self, topic: str, sub: Any, data: bytes, info: Mapping[str, int]) -> None:
        if self._closed:
            return
        try:
            self._store(topic, data, info)
            self.drain(sub, topic)
            if self.coalesce:  # the other topics of the same step are usually queued by now
                for t, other in self._subs.items():
                    if other is not sub:
                        self.drain(other, t)
        except BagError as e:
            self.error = e
            raise

    def drain(self, sub: Any, topic: str, limit: int = 10_000) -> int:
        """Take and store up to ``limit`` queued messages of one subscription; returns how many."""
        return take_queued(sub, lambda raw, info: self._store(topic, raw, info), limit)

    def drain_all(self) -> int:
        """Take what every subscription still has queued (called before closing)."""
        total = 0
        for topic, sub in list(self._subs.items()):
            try:
                total += self.drain(sub, topic)
            except Exception:  # context already shut down: nothing more to take
                break
        return total

    def close(self) -> dict:
        """Stop recording: take what is queued, destroy subscriptions, finalise the bag."""
        if not self._closed:
            self.drain_all()
            self._closed = True
            try:
                self.node.destroy_timer(self._timer)
                for sub in self._subs.values():
                    self.node.destroy_subscription(sub)
            except Exception:  # node or context already gone
                pass
        return self.writer.close()


def default_output() -> Path:
    return Path("runs") / datetime.now().strftime("record_%Y%m%d_%H%M%S")


def build_parser() -> argparse.ArgumentParser:
    p = OneLineParser(prog="track-record", description="Record ROS 2 topics into a rosbag2-layout "
                                "MCAP bag (BAG/BAG_0.mcap + BAG/metadata.yaml).")
    p.add_argument("-o", "--output", type=Path, default=None, help="bag directory to create "
                   "(default runs/record_<date>_<time>)")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--topics", nargs="+", metavar="TOPIC", help="topics to record (default: the suite's)")
    g.add_argument("-a", "--all", action="store_true", help="record every topic that appears")
    p.add_argument("--duration", type=positive_seconds, default=None, help="stop after this many seconds")
    p.add_argument("--run-id", type=int, default=0, help="the run's id (track-twin up hands it over): kept in the "
                   "bag's metadata (custom_data track_twin.run_id), so readers tell its messages from foreign ones")
    p.add_argument("--chunk-size", type=int, default=DEFAULT_CHUNK_SIZE, help="bytes per chunk (default 1 MiB)")
    p.add_argument("-b", "--max-bag-size", type=int, default=512 * 1024 * 1024,
                   help="split the bag into files of about this many bytes (default 512 MiB, ~1 min at the "
                   "suite's full rate; bounds the writer's memory); 0 = one file")
    p.add_argument("--flush-interval", type=positive_seconds, default=1.0,
                   help="write an open chunk after this many seconds (bounds a crash's loss; default 1)")
    p.add_argument("--depth", type=int, default=1000, help="subscription history depth (default 1000)")
    p.add_argument("--namespace", default="", help="the twin's namespace: record /NAME/track/... (default: the "
                   "root namespace)")
    p.add_argument("--nice", type=int, default=0, choices=range(20), metavar="N",
                   help="run at this niceness, every thread (0-19; track-twin up: suite.yaml recorder.nice)")
    p.add_argument("--compression", default="zstd", choices=tuple(COMPRESSIONS),
                   help="chunk compression (default zstd; lz4 costs ~1/6 of its CPU for 8 %% larger files; "
                        "track-twin up: suite.yaml recorder.compression)")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if args.nice:
        lower_priority(args.nice)
    try:
        namespace = normalize_namespace(args.namespace)
    except ValueError as e:
        print(f"track-record: {e}", file=sys.stderr)
        return 2
    out = args.output or default_output()
    stop = threading.Event()

    def on_signal(signum: int, frame: Any) -> None:
        stop.set()

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    try:
        custom = {RUN_ID_KEY: str(args.run_id)} if args.run_id else None
        writer = BagWriter(out, chunk_size=args.chunk_size, flush_interval=args.flush_interval,
                           max_file_bytes=args.max_bag_size or None, custom_data=custom,
                           compression=args.compression).open()
    except BagError as e:
        print(f"track-record: {e}", file=sys.stderr)
        return 2

    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions

    from track_twin.dds import use_suite_profile
    from track_twin.nodes.common import add_heap_trim

    use_suite_profile()  # the readers give a drained backlog's memory back (track_twin.dds)
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node(RECORDER_NODE, namespace=namespace or None)
    add_heap_trim(node)
    topics = ["*"] if args.all else args.topics
    recorder = Recorder(node, writer, topics, depth=args.depth, namespace=namespace,
                        log=lambda line: print(f"track-record: {line}", flush=True))
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    what = "every topic" if args.all else f"{len(recorder.wanted)} topics"
    print(f"track-record: recording {what} into {out} (Ctrl-C to stop)", flush=True)
    code = 0
    deadline = None if args.duration is None else time.monotonic() + args.duration
    try:
        while not stop.is_set() and (deadline is None or time.monotonic() < deadline):
            executor.spin_once(timeout_sec=0.1)
    except BagError as e:
        print(f"track-record: {e}", file=sys.stderr)
        code = 1
    except Exception as e:  # an rclpy failure must still leave a finalised bag
        print(f"track-record: stopped by {type(e).__name__}: {e}", file=sys.stderr)
        code = 1
    try:
        info = recorder.close()
    except BagError as e:
        print(f"track-record: {e}", file=sys.stderr)
        return 1
    finally:
        executor.shutdown(timeout_sec=1.0)
        node.destroy_node()
        rclpy.try_shutdown()
    counts = {t["topic_metadata"]["name"]: t["message_count"] for t in info["topics_with_message_count"]}
    print(f"track-record: bag {out}: {info['message_count']} messages", flush=True)
    for name, n in counts.items():
        print(f"  {name:32s} {n}")
    unseen = [t for t in recorder.wanted if t not in counts]
    if unseen:
        print(f"track-record: no publisher appeared on: {', '.join(unseen)}", flush=True)
    return code


if __name__ == "__main__":
    sys.exit(main())
