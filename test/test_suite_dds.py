"""The live suite over real DDS (issue 5, tests 1-5), each on its own isolated ROS_DOMAIN_ID.

1. a short ``track-twin up`` run: every topic at its rate (within 5 %; /tf_static and
   /robot_description once), the bag holds them all and
   rosbags' AnyReader reads every message strictly with only the schemas embedded in the file;
2. the ``track-twin simulate`` bag of the same config has the same topics, types and counts
   (and the same stresses, to round-off);
3. replaying the live bag into a fresh stress node reproduces the recorded stresses (1e-9 rel.);
4. SIGINT during recording leaves a readable, indexed bag; SIGKILL of the stress node is reported
   by the launcher, which stops the rest cleanly (exit code 5);
5. a stress node fed a stream with a dropped instant reports the gap and its output continues.
"""

from __future__ import annotations

import json
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import rclpy
from helpers.procs import Proc, spin_until
from rclpy.serialization import deserialize_message

from track_core.contract import Topics
from track_twin.bag import BagReader
from track_twin.suite_config import load_suite_params, publish_sampling
from track_twin.topics import STATE_TOPICS, TOPICS, message_class, qos_profile

pytestmark = [pytest.mark.dds, pytest.mark.slow]

DURATION = 2.0
RTF = 0.5  # wall-clock pace of the live run: the rates are checked, the machine's speed is benchmarked
RATE, _ = publish_sampling()
TF_HZ = float(load_suite_params()[0].sim_node.tf_rate_hz)
CLI = [sys.executable, "-m", "track_twin.cli"]


def stress_by_step(bag: Path, quasi_static: bool = False) -> dict[int, np.ndarray]:
    r = BagReader(bag)
    out = {}
    for _, _, msg in r.decoded(["/track/link_stress"]):
        if bool(msg.quasi_static) == quasi_static:
            out[int(msg.step)] = np.stack([msg.von_mises, msg.sxx, msg.s1, msg.tau_max])
    return out


@pytest.fixture(scope="module")
def live_bag(tmp_path_factory):
    bag = tmp_path_factory.mktemp("live") / "bag"
    t0 = time.monotonic()
    r = subprocess.run([*CLI, "up", "--duration", str(DURATION), "--record", str(bag), "--quiet",
                        "--real-time-factor", str(RTF)],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    return bag, r.stdout, time.monotonic() - t0


def test_up_publishes_every_topic_at_its_rate_and_records_them(live_bag):
    from rosbags.highlevel import AnyReader

    bag, out, _ = live_bag
    assert f"bag: {bag}" in out
    expected_hz = {"/clock": RATE, "/track/body_states": RATE, "/track/contacts": RATE,
                   "/track/joint_forces": RATE, "/joint_states": RATE, "/track/link_stress": RATE,
                   "/track/markers": 10.0, "/tf": TF_HZ}
    latched = ("/tf_static", "/robot_description")  # once, at start-up
    log_times: dict[str, list[int]] = {}
    stamps: dict[str, list[int]] = {}
    with AnyReader([bag]) as reader:  # no typestore given: the schemas embedded in the bag only
        assert {c.topic for c in reader.connections} >= set(expected_hz) | {"/diagnostics", *latched}
        n = 0
        for conn, t, raw in reader.messages():
            msg = reader.deserialize(raw, conn.msgtype)  # strict CDR: raises on any size mismatch
            n += 1
            log_times.setdefault(conn.topic, []).append(t)
            if conn.topic not in ("/diagnostics", "/track/markers", *latched):
                st = (msg.clock if conn.topic == "/clock" else
                      msg.transforms[0].header.stamp if conn.topic == "/tf" else msg.header.stamp)
                stamps.setdefault(conn.topic, []).append(st.sec * 10**9 + st.nanosec)
        assert n == sum(len(v) for v in log_times.values())
    assert {t: len(log_times[t]) for t in latched} == dict.fromkeys(latched, 1)
    # diagnostics: both nodes report; a simulation that could not keep the pace says so
    names, slow = _diagnostics(bag)
    assert {"track_sim_node", "track_stress_node"} <= set(names)
    for topic, hz in expected_hz.items():
        count = len(log_times[topic])
        assert count == pytest.approx(DURATION * hz, rel=0.05), (topic, count)
        if topic != "/track/markers":  # sim-time rate from the stamps: exact
            dt = np.diff(np.array(stamps[topic])) * 1e-9
            assert np.allclose(dt, 1.0 / hz, atol=1e-9), topic
        # wall-clock rate at real-time factor RTF (receive times of the recorder): the least-squares
        # slope of arrival time against arrival index over the central 80 % of the run. Start-up and
        # drain transients are cut; a stall of a node (late messages, then a catch-up burst) is latency,
        # and a least-squares slope spreads it over the whole window instead of letting one short block
        # or the two end points decide; a node publishing at a wrong rate tilts the whole line
        lt = np.sort(np.array(log_times[topic]) * 1e-9)
        lt = lt[int(0.1 * (count - 1)):int(0.9 * (count - 1)) + 1]
        wall_hz = 1.0 / float(np.polyfit(np.arange(len(lt)), lt, 1)[0])
        residual = lt - np.polyval(np.polyfit(np.arange(len(lt)), lt, 1), np.arange(len(lt)))
        rates = (wall_hz, float(np.abs(residual).max()))  # the rate and the largest lag off the line, s
        if slow is None:
            assert wall_hz == pytest.approx(hz * RTF, rel=0.05), (topic, rates)
        else:  # the machine could not keep the pace, and the simulation said so: never faster
            assert hz * slow * 0.9 < wall_hz < hz * RTF * 1.05, (topic, rates, slow)


def _diagnostics(bag):
    """{node: [log times]} of the bag's /diagnostics, and the lowest real-time factor the
    simulation reported when it said it could not keep pace (None if it kept it)."""
    from rosbags.highlevel import AnyReader

    names, slow = {}, None
    with AnyReader([bag]) as reader:
        for conn, t, raw in reader.messages([c for c in reader.connections if c.topic == "/diagnostics"]):
            for st in reader.deserialize(raw, conn.msgtype).status:
                names.setdefault(st.name.split(":")[0], []).append(t)
                vals = {kv.key: kv.value for kv in st.values}
                if st.name == "track_sim_node: pace" and st.message.startswith("cannot keep pace"):
                    slow = min(float(vals["achieved_rtf"]), slow if slow is not None else 1e9)
    return names, slow


def _distinct(profiles):
    return {json.dumps(p, sort_keys=True) for p in profiles}


def test_simulate_bag_matches_live_bag(live_bag, batch_bag):
    live, batch = BagReader(live_bag[0]), BagReader(batch_bag)
    lt, bt = live.topics, batch.topics
    inputs = {t.name for t in TOPICS if t.publisher == "external"}
    assert set(lt) - inputs == set(bt), "same topics (the live bag may list the inputs)"
    for name, info in bt.items():
        assert lt[name].type_name == info.type_name, name
        if name != "/diagnostics":  # diagnostics follow wall time live, sim time in batch
            assert lt[name].message_count == info.message_count, name
        # one offered profile per publisher the recorder had discovered when it subscribed (as
        # rosbag2 writes it): on /diagnostics that is one to three nodes, depending on discovery
        # order; what must agree is which QoS was offered
        assert _distinct(lt[name].qos_profiles) == _distinct(info.qos_profiles), name
    a, b = stress_by_step(live_bag[0]), stress_by_step(batch_bag)
    assert sorted(a) == sorted(b)
    scale = max(np.abs(v).max() for v in a.values())
    assert max(np.abs(a[k] - b[k]).max() for k in a) <= 1e-9 * scale


def test_replay_reproduces_the_live_stresses(live_bag, tmp_path):
    bag = live_bag[0]
    recorded = stress_by_step(bag)
    rclpy.init()
    node = rclpy.create_node("replay_stress_test")
    got: dict[int, np.ndarray] = {}

    def on_stress(msg):
        got[int(msg.step)] = np.stack([msg.von_mises, msg.sxx, msg.s1, msg.tau_max])

    sub = node.create_subscription(message_class("track_msgs/msg/LinkStress"), "/track/link_stress", on_stress,
                                   qos_profile("/track/link_stress"))
    try:
        with Proc("-m", "track_twin.nodes.stress_node") as stress:
            spin_until(node, lambda: sub.get_publisher_count() >= 1, 60, "the stress node's publisher", (stress,))
            replay = Proc("-m", "track_twin.replay", str(bag), "--rate", "0", "--topics", "/clock", *STATE_TOPICS,
                          Topics.LINK_LOADS, "--wait-for-subscribers", "1")
            with replay:
                spin_until(node, lambda: len(got) >= len(recorded), 300, "all replayed stresses", (stress,))
                assert replay.wait(60) == 0, replay.output()
    finally:
        node.destroy_node()
        rclpy.shutdown()
    assert sorted(got) == sorted(recorded)
    scale = max(np.abs(v).max() for v in recorded.values())
    worst = max(np.abs(got[k] - recorded[k]).max() for k in recorded)
    assert worst <= 1e-9 * scale, worst / scale


def start_up_until_stresses_flow(bag: Path, n: int = 100) -> tuple[subprocess.Popen, list[str]]:
    """Start ``track-twin up --duration 0 --record bag``; return once ``n`` LinkStress messages were
    seen live (so the interrupt or kill hits a running suite), with the launcher's output so far."""
    p = subprocess.Popen([*CLI, "up", "--duration", "0", "--record", str(bag)], stdout=subprocess.PIPE,
                         stderr=subprocess.STDOUT, text=True)
    lines: list[str] = []
    for line in p.stdout:
        lines.append(line)
        if "starting the simulation" in line:
            break
    rclpy.init()
    node = rclpy.create_node("suite_watch")
    seen = []
    node.create_subscription(message_class("track_msgs/msg/LinkStress"), "/track/link_stress", seen.append,
                             qos_profile("/track/link_stress"))
    try:
        spin_until(node, lambda: len(seen) > n or p.poll() is not None, 180, "live stresses")
    finally:
        node.destroy_node()
        rclpy.shutdown()
    assert p.poll() is None, "".join(lines) + p.stdout.read()
    return p, lines


def test_sigint_leaves_an_indexed_bag(tmp_path):
    bag = tmp_path / "bag"
    p, lines = start_up_until_stresses_flow(bag)
    p.send_signal(signal.SIGINT)
    rest, _ = p.communicate(timeout=120)
    assert p.returncode == 0, "".join(lines) + rest
    r = BagReader(bag, strict=True)
    assert r.finalised and not r.problems
    assert r.topics["/track/body_states"].message_count > 100
    from rosbags.highlevel import AnyReader

    with AnyReader([bag]) as reader:
        assert sum(1 for _ in reader.messages()) == r.message_count


def test_sigkill_of_the_stress_node_is_reported_and_the_rest_stops_cleanly(tmp_path):
    import os

    bag = tmp_path / "bag"
    p, lines = start_up_until_stresses_flow(bag)
    pid = next(int(m.group(1)) for m in (re.search(r"started stress \(pid (\d+)\)", x) for x in lines) if m)
    os.kill(pid, signal.SIGKILL)
    rest, _ = p.communicate(timeout=120)
    out = "".join(lines) + rest
    assert p.returncode == 5, out
    assert "stress node killed by SIGKILL" in out
    assert "track-twin up: a node failed" in out
    r = BagReader(bag, strict=True)  # the recorder was stopped cleanly: finalised, indexed
    assert r.finalised and r.topics["/track/body_states"].message_count > 50


def test_stress_node_reports_a_dropped_instant_and_continues(batch_bag):
    reader = BagReader(batch_bag)
    by_step: dict[int, dict[str, bytes]] = {}
    inputs = (Topics.LINK_LOADS,)  # the stress node's one input
    for m in reader.messages(list(inputs)):
        step = int(deserialize_message(m.raw, message_class(reader.topics[m.topic].type_name)).step)
        by_step.setdefault(step, {})[m.topic] = m.raw
    steps = sorted(by_step)[:60]
    dropped = steps[30]
    rclpy.init()
    node = rclpy.create_node("gap_test")
    pubs = {t: node.create_publisher(message_class(next(x.type_name for x in TOPICS if x.name == t)), t,
                                     qos_profile(t)) for t in inputs}
    got, diags = [], []
    sub = node.create_subscription(message_class("track_msgs/msg/LinkStress"), "/track/link_stress",
                                   lambda m: got.append(int(m.step)), qos_profile("/track/link_stress"))
    node.create_subscription(message_class("diagnostic_msgs/msg/DiagnosticArray"), "/diagnostics",
                             lambda m: diags.extend(m.status), qos_profile("/diagnostics"))
    try:
        with Proc("-m", "track_twin.nodes.stress_node") as stress:
            spin_until(node, lambda: all(p.get_subscription_count() >= 1 for p in pubs.values())
                       and sub.get_publisher_count() >= 1, 60, "matching with the stress node", (stress,))
            for s in steps:
                if s == dropped:
                    continue
                for t in inputs:
                    pubs[t].publish(by_step[s][t])
                rclpy.spin_once(node, timeout_sec=0.0)
            spin_until(node, lambda: got and got[-1] == steps[-1], 60, "stresses after the gap", (stress,))
            spin_until(node, lambda: any("gap" in s.message for s in diags), 30, "the gap diagnostic", (stress,))
    finally:
        node.destroy_node()
        rclpy.shutdown()
    assert dropped not in got and got == [s for s in steps if s != dropped]
    gap = [s for s in diags if "gap" in s.message][-1]
    assert "1 sample(s) lost" in gap.message and gap.level in (b"\x01", 1)
