"""A Foxglove WebSocket server (foxglove-sdk) that forwards the suite's topics as raw CDR.

Every suite topic (``track_twin.topics.TOPICS``) is a channel with the ``ros2msg`` schema of its
type (:func:`track_twin.bag.schema.msgdef`) and ``cdr`` message encoding, so Foxglove and PlotJuggler decode the bytes
with no ROS on their side. The bridge hands over the wire bytes it received with ``raw=True``
(no deserialise/serialise round trip, no CDR padding surprises). Sim time is broadcast (the
server has the ``Time`` capability) from the header stamps of the stamped messages, throttled.

Clients must ask for the WebSocket subprotocol ``foxglove.sdk.v1`` (the only one foxglove-sdk
0.30 accepts; the protocol is the same as the older ``foxglove.websocket.v1``, which it refuses
with HTTP 400): current Foxglove does; a client that only offers the old name cannot connect.

The server uses its own ``foxglove.Context``, so two servers in one process (tests) do not share
channels. Which topics clients subscribe to is tracked (:meth:`wanted`), so the bridge can
subscribe to the Foxglove-only topics lazily, as foxglove_bridge does.
"""

from __future__ import annotations

import threading
from collections import Counter

from track_twin.bag.cdr import stamp_ns
from track_twin.bag.schema import msgdef
from track_twin.topics import TOPICS, Topic

STAMPED_TYPES = frozenset({
    "rosgraph_msgs/msg/Clock", "track_msgs/msg/BodyStates", "track_msgs/msg/ContactForces",
    "track_msgs/msg/JointForces", "track_msgs/msg/LinkStress", "sensor_msgs/msg/JointState",
})
"""Types whose CDR payload starts with a sim-time stamp (a Header or rosgraph_msgs/Clock)."""


class _Listener:
    """foxglove ServerListener: counts subscriptions per topic (called from the SDK's threads)."""

    def __init__(self):
        self._lock = threading.Lock()
        self.subs: Counter[str] = Counter()

    def on_subscribe(self, client, channel) -> None:
        with self._lock:
            self.subs[channel.topic] += 1

    def on_unsubscribe(self, client, channel) -> None:
        with self._lock:
            self.subs[channel.topic] -= 1
            if self.subs[channel.topic] <= 0:
                del self.subs[channel.topic]

    def topics(self) -> set[str]:
        with self._lock:
            return set(self.subs)


class FoxgloveForwarder:
    """Channels for ``topics`` and a WebSocket server on ``host:port`` (0: any free port)."""

    def __init__(self, host: str = "127.0.0.1", port: int = 8765, topics: tuple[Topic, ...] = TOPICS,
                 time_period: float = 0.02, name: str = "track-twin"):
        import foxglove
        from foxglove import Capability, Channel, Schema

        self.context = foxglove.Context()
        self.channels = {}
        self.stamped = {}
        for t in topics:
            schema = Schema(name=t.type_name, encoding="ros2msg",
                            data=msgdef(t.type_name).encode("utf-8"))
            self.channels[t.name] = Channel(t.name, schema=schema, message_encoding="cdr", context=self.context,
                                            metadata={"type": t.type_name})
            self.stamped[t.name] = t.type_name in STAMPED_TYPES
        self._listener = _Listener()
        self.server = foxglove.start_server(name=name, host=host, port=port, capabilities=[Capability.Time],
                                            server_listener=self._listener, context=self.context)
        self.host = host
        self.time_period_ns = int(time_period * 1e9)
        self.sim_time_ns: int | None = None
        self._last_broadcast_ns: int | None = None
        self.forwarded: Counter[str] = Counter()

    @property
    def port(self) -> int:
        return self.server.port

    def wanted(self) -> set[str]:
        """Topics at least one Foxglove client subscribes to."""
        return self._listener.topics()

    def forward(self, topic: str, data: bytes) -> None:
        """Log one raw CDR message; its stamp (if stamped) advances the broadcast sim time."""
        if self.stamped.get(topic):
            ns = stamp_ns(data)
            if ns is not None and ns > 0:
                self._advance_time(ns)
        ch = self.channels.get(topic)
        if ch is None or not ch.has_sinks():
            return
        log_time = self.sim_time_ns if self.sim_time_ns is not None else None
        ch.log(bytes(data), log_time=log_time)
        self.forwarded[topic] += 1

    def _advance_time(self, ns: int) -> None:
        """Sim time only moves forward, except a jump back of more than 1 s (a replay restarted)."""
        cur = self.sim_time_ns
        if cur is None or ns > cur or ns < cur - 1_000_000_000:
            self.sim_time_ns = ns
        last = self._last_broadcast_ns
        if last is None or abs(self.sim_time_ns - last) >= self.time_period_ns:
            self.server.broadcast_time(self.sim_time_ns)
            self._last_broadcast_ns = self.sim_time_ns

    def stop(self) -> None:
        try:
            self.server.stop()
        except Exception:  # pragma: no cover (already stopped)
            pass
