"""``track-replay BAG``: republish a bag (what ``ros2 bag play`` does, which is not available here).

* Messages are published as the CDR bytes stored in the bag (``Publisher.publish(bytes)``), in
  the order they were recorded, paced by their log times divided by ``--rate``.
* ``/clock``: if the bag has a ``/clock`` topic it is republished like any other topic (it is the
  sim time the simulation published); otherwise (or with ``--clock stamps``) a
  ``rosgraph_msgs/Clock`` is published before every message whose ``header.stamp`` advances the
  sim time, read straight from the CDR (types whose first field is ``std_msgs/Header``).
* QoS: the recorded offered profiles (reliable if every recorded publisher was, transient_local if
  every one was), history keep_last ``--depth`` (default 1000).
* ``--rate 0`` (as fast as subscribers allow): publishers are reliable; before the first message
  the tool waits until subscribers are matched (``--wait-for-subscribers``, default 1 at rate 0)
  and the graph's subscriptions on the replayed topics stayed the same for 0.5 s,
  and after every ``--ack-window`` messages (default depth / 2) it waits until every matched
  reliable reader has acknowledged them (``wait_for_all_acked``), so no publisher history ever
  overwrites an unacknowledged sample. rclpy's ``publish()`` never blocks, and an acknowledgement
  means the sample reached the reader's history, not that its callback ran: a subscriber loses
  nothing if it subscribes reliable with KEEP_ALL history (or a depth of at least its backlog);
  one with a small keep_last depth that falls behind loses the overflow of its own queue.
  The Fast DDS writer heartbeat is shortened to 20 ms for this process (an XML default profile,
  unless ``FASTRTPS_DEFAULT_PROFILES_FILE`` is already set): with the default 3 s, a sample
  dropped by the shared-memory transport stalls an acknowledgement wait for up to 3 s.
* Namespaces: the bag's topics are published under the names they were recorded with (a twin's
  namespace, e.g. ``/a/track/body_states`` and ``/a/clock``, is found from them); ``--namespace
  NAME`` publishes its suite topics under ``/NAME`` instead (:func:`track_twin.topics.resolve`),
  the /clock made from stamps included.
* ``--loop``: each pass starts again from the first message (sim time jumps back, as with
  ``ros2 bag play --loop``).
* Damaged bags are salvaged (what is intact is played, each problem is printed as one warning
  line); ``--strict`` refuses them. Errors are one line on stderr, exit code 2.
"""

from __future__ import annotations

import argparse
import re
import signal
import struct
import sys
import threading
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from track_core.contract import Topics
from track_twin.argtypes import OneLineParser, non_negative, positive_seconds
from track_twin.bag import qos as qos_mod
from track_twin.bag.cdr import stamp_ns
from track_twin.bag.errors import BagError
from track_twin.bag.reader import BagReader
from track_twin.dds import use_suite_profile
from track_twin.provenance import RunFilter
from track_twin.record import import_message
from track_twin.topics import normalize_namespace, output_names, resolve

CLOCK_TOPIC = Topics.CLOCK
CLOCK_TYPE = "rosgraph_msgs/msg/Clock"
_HEADER_FIRST = re.compile(r"^\s*(?:std_msgs/(?:msg/)?)?Header\s+\w+\s*$")
_STAMP = struct.Struct("<iI")


def header_first(msgdef: str) -> bool:
    """True if the first field of a ``ros2msg`` definition is a ``std_msgs/Header``."""
    for line in msgdef.splitlines():
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        if line.startswith("=" * 10):
            return False
        if "=" in line.split(None, 1)[-1]:  # a constant, not a field
            continue
        return bool(_HEADER_FIRST.match(line))
    return False


def clock_bytes(ns: int) -> bytes:
    """CDR of a ``rosgraph_msgs/Clock`` at ``ns`` (exactly what DDS would carry)."""
    return b"\x00\x01\x00\x00" + _STAMP.pack(ns // 1_000_000_000, ns % 1_000_000_000)


class Replayer:
    """Publish the messages of an open :class:`BagReader` on ``node``.

    Args:
        node: an rclpy node (publishers are created on it; no spinning is needed).
        reader: the bag.
        topics: topics to replay (None: all); MissingTopicsError for unknown names.
        rate: 1.0 real time, 2.0 twice as fast, 0 as fast as subscribers allow.
        clock: ``auto`` (the bag's /clock if it has one, else from header stamps), ``bag``,
            ``stamps`` or ``off``.
        depth: publisher history depth.
        ack_window: at rate 0, messages between acknowledgement waits (default depth // 2).
        stop: an Event that ends playback early.
        namespace: publish the suite topics under this namespace (None: the recorded names).
    """

    def __init__(self, node: Any, reader: BagReader, *, topics: Sequence[str] | None = None, rate: float = 1.0,
                 clock: str = "auto", depth: int = 1000, ack_window: int | None = None,
                 stop: threading.Event | None = None, log: Any = None, namespace: str | None = None) -> None:
        if rate < 0:
            raise ValueError(f"rate {rate} is negative")
        if clock not in ("auto", "bag", "stamps", "off"):
            raise ValueError(f"clock mode {clock!r} is not auto, bag, stamps or off")
        self.node, self.reader, self.rate = node, reader, rate
        self.stop = stop or threading.Event()
        self._log = log or (lambda line: node.get_logger().info(line))
        self.depth = max(1, int(depth))
        self.ack_window = max(1, min(self.depth, ack_window or self.depth // 2))
        self._select(topics, clock, namespace)
        self._make_publishers()
        self.clock_pub = None
        if self.clock_mode == "stamps":
            self.clock_pub = node.create_publisher(import_message(CLOCK_TYPE), self.clock_name,
                                                   self._qos([qos_mod.profile(depth=10)]))
        self.counts: dict[str, int] = dict.fromkeys(self.publishers, 0)
        self.runs = RunFilter.of_bag(reader)  # the bag's own run only (track_twin.provenance)
        self.clock_count = 0
        self._pending: set[Any] = set()
        self._since_ack = 0
        self._ack_timeouts = 0

    def _select(self, topics: Sequence[str] | None, clock: str, namespace: str | None) -> None:
        """The topics to play, the names they go out under, the clock mode and the /clock name."""
        reader = self.reader
        all_topics = reader.topics
        if topics is not None:
            reader.check_topics(topics)  # raises MissingTopicsError naming what is missing
        selected = list(topics) if topics is not None else list(all_topics)
        _, bag_ns = output_names(selected)
        self.names, twin_ns = output_names(selected, namespace)
        bag_clock = resolve(CLOCK_TOPIC, bag_ns)
        has_clock = bag_clock in selected
        if clock == "auto":
            clock = "bag" if has_clock else "stamps"
        if clock == "bag" and not has_clock:
            raise BagError(f"{reader.path}: --clock bag but the bag has no {bag_clock} (or it is filtered out)")
        if clock in ("stamps", "off") and bag_clock in selected:
            selected.remove(bag_clock)
        self.clock_mode, self.clock_name, self.selected = clock, resolve(CLOCK_TOPIC, twin_ns), selected

    def _make_publishers(self) -> None:
        """One publisher per selected topic of an installed type (under its output name)."""
        all_topics, msgdefs = self.reader.topics, self.reader.msgdefs()
        self.publishers: dict[str, Any] = {}
        self._stamped: set[str] = set()
        for name in self.selected:
            info = all_topics[name]
            try:
                msg_type = import_message(info.type_name)
            except (ImportError, AttributeError, ValueError):
                self._log(f"warning: skipping {name}: message type {info.type_name} is not installed here")
                continue
            self.publishers[name] = self.node.create_publisher(msg_type, self.names[name], self._qos(info.qos_profiles))
            if header_first(msgdefs.get(info.type_name, "")):
                self._stamped.add(name)
        if not self.publishers:
            raise BagError(f"{self.reader.path}: nothing to replay (no topic of an installed type selected)")

    def _qos(self, offered: Sequence[dict]) -> Any:
        request = qos_mod.adapt(offered, qos_mod.profile(depth=self.depth))
        if self.rate == 0:
            request["reliability"] = "reliable"
        return qos_mod.to_rclpy(request, depth=self.depth)

    # -- waiting ------------------------------------------------------------------------------
    def _all_pubs(self) -> dict[str, Any]:
        """Every publisher by the name it publishes under (the /clock made from stamps included)."""
        pubs = {self.names[t]: pub for t, pub in self.publishers.items()}
        if self.clock_pub is not None:
            pubs[self.clock_name] = self.clock_pub
        return pubs

    SETTLE = 0.5
    """Seconds the graph's subscriptions on the replayed topics must stay the same before playing."""

    def wait_for_subscribers(self, n: int, timeout: float = 30.0) -> bool:
        """Wait until ``n`` other nodes subscribe to replayed topics, every subscription the graph
        shows on them is matched by our publisher, and those subscriptions stayed the same for
        :data:`SETTLE` s: discovery brings a node's subscriptions one by one (on a loaded machine
        seconds apart), and a volatile reader that our writer had not matched yet when it published
        never gets those samples (a test subscribing to five topics lost /clock so). False on
        timeout (too few nodes)."""
        if n <= 0:
            return True
        me = (self.node.get_namespace(), self.node.get_name())
        deadline = time.monotonic() + timeout
        unmatched_since = None
        seen: set = set()
        seen_since = time.monotonic()
        while not self.stop.is_set():
            nodes: set[tuple[str, str]] = set()
            unmatched = []
            now_seen = set()
            for topic, pub in self._all_pubs().items():
                subs = [i for i in self.node.get_subscriptions_info_by_topic(topic)
                        if (i.node_namespace, i.node_name) != me]
                now_seen.update((topic, i.node_namespace, i.node_name) for i in subs)
                if pub is not self.clock_pub:  # every sim-time node subscribes to a made-up /clock
                    nodes.update((i.node_namespace, i.node_name) for i in subs)
                if pub.get_subscription_count() < len(subs):
                    unmatched.append(topic)
            if now_seen != seen:
                seen, seen_since = now_seen, time.monotonic()
            if len(nodes) >= n:
                if not unmatched:
                    if time.monotonic() - seen_since >= self.SETTLE:
                        return True
                else:
                    unmatched_since = unmatched_since or time.monotonic()
                    if time.monotonic() - unmatched_since > 3.0:  # incompatible QoS never matches
                        self._log(f"warning: subscriptions on {', '.join(unmatched)} did not match (QoS?); "
                                  "starting anyway")
                        return True
            if time.monotonic() > deadline:
                return False
            time.sleep(0.02)
        return False

    # -- playing ------------------------------------------------------------------------------
    def play(self) -> int:
        """Publish every selected message once; returns how many (clock messages not counted)."""
        published = 0
        last_clock = -1
        t0_wall = None
        t0_log = 0
        clock_pub, stamped = self.clock_pub, self._stamped
        pubs = self.publishers
        for m in self.reader.messages(list(pubs)):
            if self.stop.is_set():
                break
            pub = pubs.get(m.topic)
            if pub is None or not self.runs.keep(m.topic, m.type_name, m.raw):
                continue
            if t0_wall is None:
                t0_wall, t0_log = time.monotonic(), m.log_time
            elif self.rate > 0:
                self._pace(t0_wall + (m.log_time - t0_log) / 1e9 / self.rate)
                if self.stop.is_set():
                    break
            if clock_pub is not None and m.topic in stamped:
                ns = stamp_ns(m.raw)
                if ns is not None and ns > last_clock:
                    last_clock = ns
                    self._publish(clock_pub, clock_bytes(ns))
                    self.clock_count += 1
            self._publish(pub, m.raw)
            self.counts[m.topic] += 1
            published += 1
        return published

    def _pace(self, target: float) -> None:
        delay = target - time.monotonic()
        if delay > 0.002:
            self.stop.wait(delay - 0.001)
        while time.monotonic() < target and not self.stop.is_set():
            pass

    def _publish(self, pub: Any, raw: bytes) -> None:
        pub.publish(raw)
        if self.rate == 0:
            self._pending.add(pub)
            self._since_ack += 1
            if self._since_ack >= self.ack_window:
                self._wait_acked(10.0)

    def _wait_acked(self, timeout: float) -> None:
        from rclpy.duration import Duration

        for pub in self._pending:
            # after one timeout (a killed subscriber stays matched until its DDS lease expires)
            # wait at most 1 s per window, so playback goes on at a bounded pace
            wait = timeout if not self._ack_timeouts else min(timeout, 1.0)
            if not pub.wait_for_all_acked(Duration(nanoseconds=int(wait * 1e9))):
                self._ack_timeouts += 1
                if self._ack_timeouts == 1:
                    self._log(f"warning: a subscriber of {pub.topic_name} did not acknowledge within {wait:.0f} s "
                              "(gone or stalled?); continuing")
        self._pending.clear()
        self._since_ack = 0

    def finish(self, timeout: float = 5.0) -> None:
        """Wait until what was published is acknowledged (before destroying the publishers)."""
        self._pending.update(self._all_pubs().values())
        self._wait_acked(timeout)


def build_parser() -> argparse.ArgumentParser:
    p = OneLineParser(prog="track-replay", description="Republish a rosbag2-layout MCAP bag, with /clock.")
    p.add_argument("bag", type=Path, help="bag directory (or .mcap file)")
    p.add_argument("-r", "--rate", type=non_negative, default=1.0, help="1.0 real time, 0 as fast as subscribers allow")
    p.add_argument("--topics", nargs="+", metavar="TOPIC", help="replay only these topics")
    p.add_argument("--loop", action="store_true", help="play again and again until Ctrl-C")
    p.add_argument("--clock", choices=("auto", "bag", "stamps", "off"), default="auto",
                   help="/clock source (auto: the bag's /clock, else header stamps)")
    p.add_argument("--wait-for-subscribers", type=int, default=None, metavar="N",
                   help="wait for N subscriber nodes before playing (default 1 at rate 0, else 0)")
    p.add_argument("--wait-timeout", type=positive_seconds, default=30.0,
                   help="seconds to wait for subscribers (default 30)")
    p.add_argument("--depth", type=int, default=1000, help="publisher history depth (default 1000)")
    p.add_argument("--ack-window", type=int, default=None, help="rate 0: messages per acknowledgement wait")
    p.add_argument("--strict", action="store_true", help="refuse a damaged bag instead of salvaging it")
    p.add_argument("--namespace", default=None, help="publish the suite topics under /NAME (default: the names "
                   "in the bag; '/' = the root namespace)")
    return p


def _err(msg: str) -> None:
    print(f"track-replay: {msg}", file=sys.stderr, flush=True)


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if args.rate < 0:
        _err(f"--rate {args.rate} is negative")
        return 2
    try:
        args.namespace = None if args.namespace is None else normalize_namespace(args.namespace)
    except ValueError as e:
        _err(str(e))
        return 2
    stop = _stop_on_signals()
    try:
        reader = BagReader(args.bag, strict=args.strict)
    except BagError as e:
        _err(str(e))
        return 2
    with reader:
        show_problems = _problem_printer(reader)
        try:
            _ = reader.topics  # a bag without summary is scanned here
        except BagError as e:
            _err(str(e))
            return 2
        show_problems()
        return _run_node(args, reader, stop, show_problems)


def _stop_on_signals() -> threading.Event:
    """An Event that SIGINT and SIGTERM set (playback then ends and what was published is finished)."""
    stop = threading.Event()
    signal.signal(signal.SIGINT, lambda s, f: stop.set())
    signal.signal(signal.SIGTERM, lambda s, f: stop.set())
    return stop


def _problem_printer(reader: BagReader) -> Callable[[], None]:
    """A function printing the reader's problems not printed yet, one warning line each (reading
    finds more damage, so it is called again after every pass)."""
    shown = 0

    def show_problems() -> None:
        nonlocal shown
        for p in reader.problems[shown:]:
            _err(f"warning: {p}")
        shown = len(reader.problems)

    return show_problems


def _run_node(args: argparse.Namespace, reader: BagReader, stop: threading.Event,
              show_problems: Callable[[], None]) -> int:
    """Replay on a node of its own (rclpy started and shut down here); the exit code, every error
    printed as one line."""
    use_suite_profile()
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node("track_replay", namespace=args.namespace or None)
    try:
        return _replay(args, node, reader, stop, show_problems)
    except BagError as e:
        show_problems()
        _err(str(e))
        return 2
    except ValueError as e:
        _err(str(e))
        return 2
    except Exception as e:  # a tool prints one line, never a traceback
        _err(f"failed: {type(e).__name__}: {e}")
        return 1
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


def _replay(args: argparse.Namespace, node: Any, reader: BagReader, stop: threading.Event,
            show_problems: Callable[[], None]) -> int:
    """Wait for subscribers, play (again and again with ``--loop``), print what was published."""
    rp = Replayer(node, reader, topics=args.topics, rate=args.rate, clock=args.clock, depth=args.depth,
                  ack_window=args.ack_window, stop=stop, log=_err, namespace=args.namespace)
    n_wait = args.wait_for_subscribers
    if n_wait is None:
        n_wait = 1 if args.rate == 0 else 0
    if n_wait and not rp.wait_for_subscribers(n_wait, args.wait_timeout):
        if not stop.is_set():
            _err(f"no {n_wait} subscriber node(s) on the replayed topics within {args.wait_timeout:g} s")
            return 2
    t0 = time.monotonic()
    total = 0
    while not stop.is_set():
        total += rp.play()
        show_problems()
        if not args.loop:
            break
    rp.finish()
    dt = max(time.monotonic() - t0, 1e-9)
    clock = f" + {rp.clock_count} /clock" if rp.clock_count else ""
    print(f"track-replay: published {total} messages{clock} from {args.bag} in {dt:.2f} s "
          f"({total / dt:.0f} msg/s)", flush=True)
    for name, n in rp.counts.items():
        print(f"  {rp.names[name]:32s} {n}")
    if rp.runs.summary():
        print(f"track-replay: {rp.runs.summary()}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
