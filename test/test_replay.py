"""track-replay over real DDS: at rate 0 a subscriber receives every message with identical bytes
(and /clock from the header stamps, or the bag's own /clock); at rate 1.0 the timing follows the
recorded log times; --topics, --loop and the subscriber wait behave; errors are one line."""

from __future__ import annotations

import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import rclpy
from helpers.bag_samples import sample
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

from track_twin.bag import BagReader, BagWriter, encode
from track_twin.record import import_message
from track_twin.replay import clock_bytes, header_first, stamp_ns
from track_twin.topics import SUITE_TOPICS

pytestmark = [pytest.mark.dds, pytest.mark.timeout(180)]
T0 = 1_700_000_000_000_000_000
STATE = ("/track/body_states", "/track/link_stress", "/track/joint_forces", "/diagnostics")


def make_bag(path, topics, steps, period_ns, with_clock=False):
    with BagWriter(path, chunk_size=64 * 1024) as w:
        for t in (("/clock",) if with_clock else ()) + tuple(topics):
            w.add_topic(t, SUITE_TOPICS[t].type_name, qos_profiles=[SUITE_TOPICS[t].qos])
        for step in range(steps):
            t_log = T0 + step * period_ns
            if with_clock:
                w.write("/clock", encode(sample("/clock", step, dt=period_ns / 1e9)), t_log)
            for k, t in enumerate(topics):
                w.write(t, encode(sample(t, step, dt=period_ns / 1e9)), t_log + k * 1000)
    return path


class Listener:
    """Raw KEEP_ALL reliable subscriptions in the test process, with arrival times."""

    def __init__(self, node, topics):
        self.node = node
        self.got = {t: [] for t in topics}
        self.times = {t: [] for t in topics}
        qos = QoSProfile(history=HistoryPolicy.KEEP_ALL, depth=1, reliability=ReliabilityPolicy.RELIABLE)
        self.sent = {t: [] for t in topics}  # the replay's DDS source timestamps, s
        self.subs = [node.create_subscription(import_message(SUITE_TOPICS[t].type_name), t,
                                              lambda raw, info, t=t: self._on(t, raw, info), qos, raw=True)
                     for t in topics]

    def _on(self, topic, raw, info):
        self.times[topic].append(time.monotonic())
        self.sent[topic].append((info.get("source_timestamp") or 0) / 1e9)
        self.got[topic].append(raw)

    def spin_until(self, counts, proc, timeout=60.0):
        deadline = time.monotonic() + timeout
        while any(len(self.got[t]) < n for t, n in counts.items()):
            assert time.monotonic() < deadline, {t: len(v) for t, v in self.got.items()}
            rclpy.spin_once(self.node, timeout_sec=0.01)
        # let stragglers (duplicates would show up here) arrive while the replay finishes
        end = time.monotonic() + 0.2
        while time.monotonic() < end or proc.poll() is None:
            rclpy.spin_once(self.node, timeout_sec=0.01)
            assert time.monotonic() < deadline

    def close(self):
        for s in self.subs:
            self.node.destroy_subscription(s)


@pytest.fixture(scope="module")
def node():
    rclpy.init()
    n = rclpy.create_node("replay_test")
    yield n
    n.destroy_node()
    rclpy.shutdown()


def replay(bag, *args):
    return subprocess.Popen([sys.executable, "-m", "track_twin.replay", str(bag), *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def bag_messages(bag):
    with BagReader(bag, strict=True) as r:
        out = {}
        for m in r.messages():
            out.setdefault(m.topic, []).append(m)
        return out


def test_rate0_delivers_every_message_byte_identical_with_clock(node, tmp_path):
    bag = make_bag(tmp_path / "b", STATE, 400, 1_000_000)
    want = bag_messages(bag)
    lis = Listener(node, (*STATE, "/clock"))
    proc = replay(bag, "--rate", "0")
    try:
        lis.spin_until({t: len(v) for t, v in want.items()} | {"/clock": 400}, proc)
        out, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
        lis.close()
    assert proc.returncode == 0, err
    assert "published 1600 messages + 400 /clock" in out
    for t in STATE:
        assert lis.got[t] == [m.raw for m in want[t]], t
    stamps = [stamp_ns(m.raw) for m in want["/track/body_states"]]
    assert lis.got["/clock"] == [clock_bytes(s) for s in stamps]


def test_rate1_follows_the_recorded_timing(node, tmp_path):
    period = 10_000_000  # 100 Hz for 1.5 s
    bag = make_bag(tmp_path / "b", ("/track/body_states",), 150, period)
    lis = Listener(node, ("/track/body_states",))
    proc = replay(bag, "--rate", "1.0", "--wait-for-subscribers", "1")
    try:
        lis.spin_until({"/track/body_states": 150}, proc)
        proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
        lis.close()
    assert proc.returncode == 0
    # when the replay published each message (its DDS source timestamp), not when this process got
    # to it: a loaded test process lags its own queue (a CI run: 0.2 s behind from the 6th message)
    arr = np.array(lis.sent["/track/body_states"])
    rel = (arr - arr[0]) - np.arange(150) * period / 1e9
    span = arr[-1] - arr[0]
    p95, worst = np.percentile(np.abs(rel), 95) * 1e3, np.abs(rel).max() * 1e3
    print(f"rate 1.0: span {span:.4f} s (recorded 1.49 s), timing error p95 {p95:.2f} ms, max {worst:.2f} ms")
    assert abs(span - 1.49) < 0.03
    assert np.percentile(np.abs(rel), 95) < 0.010 and np.abs(rel).max() < 0.050


def test_rate0_waits_until_the_subscriptions_settle(node, tmp_path):
    """A subscriber node's subscriptions reach the replay one by one (seconds apart on a loaded
    machine): the replay plays once they stayed the same for its settle time, so a second
    subscription made 0.1 s after the first matched still gets every message (without the settle
    the replay starts on the first one and /clock's first samples are lost)."""
    bag = make_bag(tmp_path / "b", ("/track/joint_forces",), 400, 1_000_000)
    first = Listener(node, ("/track/joint_forces",))
    proc = replay(bag, "--rate", "0")
    second = None
    try:
        deadline = time.monotonic() + 60
        while first.subs[0].get_publisher_count() < 1:  # the replay's writer matched ours
            assert time.monotonic() < deadline and proc.poll() is None
            rclpy.spin_once(node, timeout_sec=0.01)
        time.sleep(0.1)
        second = Listener(node, ("/clock",))
        second.spin_until({"/clock": 400}, proc, timeout=20.0)
        first.spin_until({"/track/joint_forces": 400}, proc)
        proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
        first.close()
        if second is not None:
            second.close()
    assert len(second.got["/clock"]) == 400 and len(first.got["/track/joint_forces"]) == 400


def test_bag_clock_is_republished_and_topic_filter(node, tmp_path):
    bag = make_bag(tmp_path / "b", ("/track/body_states", "/track/contacts"), 50, 2_000_000, with_clock=True)
    want = bag_messages(bag)
    lis = Listener(node, ("/clock", "/track/body_states", "/track/contacts"))
    proc = replay(bag, "--rate", "0")  # auto: the bag's own /clock
    try:
        lis.spin_until({"/clock": 50, "/track/body_states": 50, "/track/contacts": 50}, proc)
        proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert lis.got["/clock"] == [m.raw for m in want["/clock"]]
    for v in lis.got.values():
        v.clear()
    proc = replay(bag, "--rate", "0", "--topics", "/track/contacts")
    try:
        lis.spin_until({"/track/contacts": 50, "/clock": 50}, proc)
        out, _ = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
        lis.close()
    assert lis.got["/track/body_states"] == []
    assert lis.got["/track/contacts"] == [m.raw for m in want["/track/contacts"]]
    assert "/track/body_states" not in out


def test_loop_until_sigint(node, tmp_path):
    bag = make_bag(tmp_path / "b", ("/track/joint_forces",), 20, 1_000_000)
    lis = Listener(node, ("/track/joint_forces",))
    proc = replay(bag, "--rate", "0", "--loop")
    try:
        deadline = time.monotonic() + 60
        while len(lis.got["/track/joint_forces"]) < 60:
            assert time.monotonic() < deadline and proc.poll() is None
            rclpy.spin_once(node, timeout_sec=0.01)
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
        lis.close()
    assert proc.returncode == 0 and "Traceback" not in err
    assert len(lis.got["/track/joint_forces"]) >= 60


def test_no_subscribers_is_a_one_line_error(tmp_path):
    bag = make_bag(tmp_path / "b", ("/track/joint_forces",), 3, 1_000_000)
    p = subprocess.run([sys.executable, "-m", "track_twin.replay", str(bag), "--rate", "0", "--topics",
                        "/track/joint_forces", "--wait-for-subscribers", "2", "--wait-timeout", "0.5"],
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 2 and "Traceback" not in p.stderr
    assert p.stderr.strip().splitlines() == [p.stderr.strip()] and "subscriber" in p.stderr
    p = subprocess.run([sys.executable, "-m", "track_twin.replay", str(bag), "--topics", "/nope"],
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 2 and "/nope" in p.stderr and "Traceback" not in p.stderr


def test_header_first():
    from track_twin.bag import schema

    assert header_first(schema.msgdef("track_msgs/msg/BodyStates"))
    assert header_first(schema.msgdef("sensor_msgs/msg/JointState"))
    assert not header_first(schema.msgdef("visualization_msgs/msg/MarkerArray"))
    assert not header_first(schema.msgdef("std_msgs/msg/Float64"))
    assert stamp_ns(encode(sample("/track/body_states", 1234))) == 1_234_000_000
