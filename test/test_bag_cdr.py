"""The batch encoding (track_twin.bag.encode) is byte-identical to what DDS carries, for every
suite message type, and both read strictly (rosbags: no trailing bytes tolerated beyond CDR's
final alignment).

Each type is published over real DDS (Fast DDS, this session's ROS_DOMAIN_ID) and received by a
raw subscription; the received bytes must equal encode() of the published message exactly,
padding included."""

from __future__ import annotations

import time

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402
from rclpy.serialization import serialize_message  # noqa: E402

from track_twin.bag import SUITE_TOPICS, Codec, SchemaError, encode, installed_codec  # noqa: E402
from track_twin.bag import schema as bag_schema  # noqa: E402
from track_twin.bag.cdr import type_name_of  # noqa: E402
from track_twin.bag.samples import sample  # noqa: E402
from track_twin.record import import_message  # noqa: E402

STEPS = (0, 1, 7, 1234567)


@pytest.fixture(scope="module")
def node():
    rclpy.init()
    n = rclpy.create_node("bag_cdr_test")
    yield n
    n.destroy_node()
    rclpy.shutdown()


@pytest.mark.dds
@pytest.mark.parametrize("topic", list(SUITE_TOPICS))
def test_encode_is_the_wire_bytes(node, topic):
    spec = SUITE_TOPICS[topic]
    msg_type = import_message(spec.type_name)
    name = "/cdr_test" + topic
    qos = QoSProfile(history=HistoryPolicy.KEEP_ALL, depth=1, reliability=ReliabilityPolicy.RELIABLE)
    got: list[bytes] = []
    pub = node.create_publisher(msg_type, name, qos)
    sub = node.create_subscription(msg_type, name, got.append, qos, raw=True)
    try:
        deadline = time.monotonic() + 30
        while pub.get_subscription_count() < 1 or sub.get_publisher_count() < 1:
            assert time.monotonic() < deadline, "DDS discovery did not match within 30 s"
            rclpy.spin_once(node, timeout_sec=0.05)
        msgs = [sample(topic, s, seed=3, special=(i == 1)) for i, s in enumerate(STEPS)]
        for m in msgs:
            pub.publish(m)
        while len(got) < len(msgs):
            assert time.monotonic() < deadline, f"received {len(got)} of {len(msgs)}"
            rclpy.spin_once(node, timeout_sec=0.05)
        codec = installed_codec(spec.type_name)
        embedded = Codec.from_msgdefs({spec.type_name: bag_schema.msgdef(spec.type_name)})
        for m, wire in zip(msgs, got):
            batch = encode(m)
            assert batch == wire, f"{topic}: batch encoding differs from the DDS wire bytes"
            for c in (codec, embedded):  # strict reads: raise on a size mismatch
                c.deserialize(wire, spec.type_name)
    finally:
        node.destroy_subscription(sub)
        node.destroy_publisher(pub)


def test_encode_fixes_what_serialize_message_leaves():
    """serialize_message's buffer has trailing bytes for some types; encode() never does."""
    m = sample("/track/link_stress", 3)
    sloppy = serialize_message(m)
    exact = encode(m)
    codec = installed_codec("track_msgs/msg/LinkStress")
    assert len(exact) <= len(sloppy)
    if len(sloppy) - len(exact) > 3:  # what strict readers reject: "CDR message size mismatch"
        with pytest.raises(SchemaError, match="size mismatch"):
            codec.deserialize(sloppy, "track_msgs/msg/LinkStress")
    # the exact bytes decode to the same values, bit for bit
    back = codec.deserialize(exact, "track_msgs/msg/LinkStress")
    assert np.array_equal(back.von_mises.view(np.uint64), np.asarray(m.von_mises).view(np.uint64))
    assert back.step == 3 and back.warmup is True


def test_special_floats_survive_bit_exact():
    m = sample("/track/body_states", 2, special=True)
    back = installed_codec("track_msgs/msg/BodyStates").deserialize(encode(m), "track_msgs/msg/BodyStates")
    assert np.array_equal(back.x.view(np.uint64), np.asarray(m.x).view(np.uint64))


def test_type_name_of():
    from track_msgs.msg import BodyStates

    assert type_name_of(BodyStates) == "track_msgs/msg/BodyStates"
    assert type_name_of(BodyStates()) == "track_msgs/msg/BodyStates"
