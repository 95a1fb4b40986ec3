"""Each track_msgs message round-trips between two processes over real DDS with exact values.

The test process publishes on /rt_in/<Type>; a separate echo process (test/helpers/dds_echo.py)
republishes on /rt_out/<Type>. We wait for both matches (no fixed sleeps), then compare every
field bit for bit (NaN, inf, -0.0 and the integer extremes included)."""

from __future__ import annotations

import struct
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

pytestmark = pytest.mark.dds

import rclpy  # noqa: E402
from rclpy.qos import QoSProfile, ReliabilityPolicy  # noqa: E402
from track_msgs.msg import BodyStates, ContactForces, JointForces, LinkStress  # noqa: E402

ECHO = Path(__file__).parent / "helpers" / "dds_echo.py"
SPECIAL = [0.0, -0.0, 1.0, -1.5e-300, 5e-324, 1.7976931348623157e308, float("inf"), float("-inf"), float("nan")]


def float_values(n: int, seed: int) -> list[float]:
    rng = np.random.default_rng(seed)
    vals = list(rng.normal(scale=1e4, size=n - len(SPECIAL))) + SPECIAL
    return [float(v) for v in vals]


def fill(msg, n: int, seed: int):
    """Fill every array field of msg with n exact values; return {field: sent values}."""
    sent = {}
    types = msg.get_fields_and_field_types()
    for i, (name, typ) in enumerate(types.items()):
        if name == "header":
            msg.header.stamp.sec, msg.header.stamp.nanosec = 1_700_000_123, 999_999_999
            msg.header.frame_id = "ground"
        elif typ == "uint64":
            setattr(msg, name, 2**64 - 7)
        elif typ == "boolean":
            setattr(msg, name, True)
        elif typ.startswith("sequence<double"):
            sent[name] = float_values(n, seed + i)
            setattr(msg, name, np.array(sent[name]))
        elif typ.startswith("sequence<uint16"):
            sent[name] = [0, 1, 13, 54, 65535] + list(range(100, 100 + n - 5))
            setattr(msg, name, np.array(sent[name], dtype=np.uint16))
        elif typ.startswith("sequence<uint32"):
            sent[name] = [0, 361, 2**32 - 1] + list(range(7, 7 + n - 3))
            setattr(msg, name, np.array(sent[name], dtype=np.uint32))
        else:
            raise AssertionError(f"test does not know field type {typ} of {name}")
    return sent


def bits(values) -> list[bytes]:
    return [struct.pack("<d", float(v)) for v in values]


@pytest.fixture(scope="module")
def ros_node():
    rclpy.init()
    node = rclpy.create_node("roundtrip_test")
    yield node
    node.destroy_node()
    rclpy.shutdown()


@pytest.mark.parametrize("msg_type", [BodyStates, ContactForces, JointForces, LinkStress],
                         ids=lambda t: t.__name__)
def test_roundtrip_between_processes(ros_node, msg_type):
    name = msg_type.__name__
    in_topic, out_topic = f"/rt_in/{name}", f"/rt_out/{name}"
    echo = subprocess.Popen([sys.executable, str(ECHO), f"track_msgs/msg/{name}", in_topic, out_topic],
                            stdout=subprocess.DEVNULL)
    try:
        qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        pub = ros_node.create_publisher(msg_type, in_topic, qos)
        got = []
        sub = ros_node.create_subscription(msg_type, out_topic, got.append, qos)
        deadline = time.monotonic() + 30.0
        while pub.get_subscription_count() < 1 or sub.get_publisher_count() < 1:
            assert echo.poll() is None, "echo process died"
            assert time.monotonic() < deadline, "DDS discovery did not match within 30 s"
            rclpy.spin_once(ros_node, timeout_sec=0.05)

        msg = msg_type()
        sent = fill(msg, n=54, seed=len(name))
        # Our reader has matched the echo's writer, but the echo's writer may not have matched our
        # reader yet (discovery is not symmetric): publish again each second until the echo arrives.
        next_send = 0.0
        while not got:
            assert time.monotonic() < deadline, "echoed message not received"
            if time.monotonic() >= next_send:
                pub.publish(msg)
                next_send = time.monotonic() + 1.0
            rclpy.spin_once(ros_node, timeout_sec=0.05)

        back = got[0]
        assert back.header.stamp.sec == 1_700_000_123 and back.header.stamp.nanosec == 999_999_999
        assert back.header.frame_id == "ground"
        assert back.step == 2**64 - 7
        for field, values in sent.items():
            received = list(getattr(back, field))
            assert len(received) == len(values), field
            if isinstance(values[0], float):
                assert bits(received) == bits(values), field
            else:
                assert received == values, field
        if msg_type is LinkStress:
            assert back.quasi_static is True and back.warmup is True
        ros_node.destroy_publisher(pub)
        ros_node.destroy_subscription(sub)
    finally:
        echo.terminate()
        try:
            echo.wait(timeout=10)
        except subprocess.TimeoutExpired:
            echo.kill()
            echo.wait()
