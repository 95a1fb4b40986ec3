"""track-record over real DDS: every suite message type recorded byte for byte; SIGINT and SIGTERM
leave a finalised, indexed bag; SIGKILL leaves complete chunks that repair recovers (loss at most
the open chunk); the Recorder class runs in a launcher-style executor thread."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
import rclpy
from helpers.bag_samples import sample
from mcap.reader import make_reader
from rclpy.duration import Duration
from rclpy.executors import SingleThreadedExecutor
from rosbags.highlevel import AnyReader

from track_core.contract import Topics
from track_twin.bag import BagReader, BagWriter, encode, repair
from track_twin.bag import qos as bag_qos
from track_twin.bag import schema as bag_schema
from track_twin.record import Recorder, import_message
from track_twin.startup import recorder_matched
from track_twin.topics import SUITE_TOPICS, offered_qos_for

pytestmark = [pytest.mark.dds, pytest.mark.timeout(180)]


@pytest.fixture(scope="module")
def node():
    rclpy.init()
    n = rclpy.create_node("record_test")
    yield n
    n.destroy_node()
    rclpy.shutdown()


def start_recorder(bag, *extra):
    """The recorder as a process; its output lines collect in ``proc.lines`` as they come."""
    proc = subprocess.Popen([sys.executable, "-m", "track_twin.record", "-o", str(bag), *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    proc.lines = []
    proc.pump = threading.Thread(target=lambda: proc.lines.extend(iter(proc.stdout.readline, "")), daemon=True)
    proc.pump.start()
    return proc


def said_matched(lines, topic: str, publisher_node: str) -> bool:
    """The recorder said its subscription to ``topic`` matched ``publisher_node`` (from its side: a
    reader drops what a writer sends before it matched it, though the writer counts it already)."""
    return publisher_node in recorder_matched(list(lines)).get(topic, ())


def make_publishers(node, topics):
    return {t: node.create_publisher(import_message(SUITE_TOPICS[t].type_name), t,
                                     bag_qos.to_rclpy(SUITE_TOPICS[t].qos)) for t in topics}


def wait_matched(pubs, proc, timeout=30.0):
    """Until every publisher matched the recorder, seen from both sides."""
    deadline = time.monotonic() + timeout
    while any(p.get_subscription_count() < 1 or not said_matched(proc.lines, t, "record_test")
              for t, p in pubs.items()):
        assert proc.poll() is None, f"recorder died: {proc.stderr.read()}"
        assert time.monotonic() < deadline, f"recorder did not match within {timeout} s: {proc.lines}"
        time.sleep(0.02)


def stop(proc, sig, timeout=30.0):
    proc.send_signal(sig)
    try:
        proc.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()
        raise AssertionError(f"recorder did not stop on {sig!r}: {proc.stderr.read()}") from None
    proc.pump.join(timeout=10)
    return proc.returncode, "".join(proc.lines), proc.stderr.read()


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_records_every_suite_type_and_finalises_on_signal(node, tmp_path, sig):
    bag = tmp_path / "rec"
    proc = start_recorder(bag, "--flush-interval", "60")
    pubs = {}
    try:
        pubs = make_publishers(node, SUITE_TOPICS)
        wait_matched(pubs, proc)
        sent = {t: [] for t in pubs}
        for step in range(30):
            for t, p in pubs.items():
                m = sample(t, step, seed=11)
                p.publish(m)
                sent[t].append(encode(m))
        for p in pubs.values():
            assert p.wait_for_all_acked(Duration(seconds=10))
        rc, out, err = stop(proc, sig)
    finally:
        if proc.poll() is None:
            proc.kill()
        for p in pubs.values():
            node.destroy_publisher(p)
    assert rc == 0, err
    assert "Traceback" not in err
    assert f"bag {bag}: {30 * len(SUITE_TOPICS)} messages" in out
    with BagReader(bag, strict=True) as r:
        assert r.finalised
        got = {t: [] for t in SUITE_TOPICS}
        for m in r.messages():
            got[m.topic].append(m.raw)
            assert 0 < m.publish_time <= m.log_time + 10**9
        assert got == sent  # every message, in order, byte for byte
        for t, info in r.topics.items():
            assert info.type_hash == bag_schema.type_hash(SUITE_TOPICS[t].type_name)
            assert info.qos_profiles == [offered_qos_for(t)]  # what the batch path writes too
    with open(bag / "rec_0.mcap", "rb") as f:
        summary = make_reader(f).get_summary()
        assert summary.chunk_indexes and all(ci.message_index_offsets for ci in summary.chunk_indexes)
    with AnyReader([bag]) as r:  # strict, embedded schemas only
        for conn, _, raw in r.messages():
            r.deserialize(raw, conn.msgtype)


def test_sigkill_loses_at_most_the_open_chunk(node, tmp_path):
    bag = tmp_path / "killed"
    chunk = 64 * 1024
    # own topic names: a killed reader stays matched for its DDS lease (20 s) and would slow
    # later tests' acknowledgement waits on the suite topics
    names = {"/killtest/body_states": "/track/body_states", "/killtest/link_stress": "/track/link_stress"}
    proc = start_recorder(bag, "--topics", *names, "--chunk-size", str(chunk), "--flush-interval", "1000")
    pubs = {}
    try:
        pubs = {t: node.create_publisher(import_message(SUITE_TOPICS[s].type_name), t,
                                         bag_qos.to_rclpy(SUITE_TOPICS[s].qos)) for t, s in names.items()}
        wait_matched(pubs, proc)
        sent = []
        for step in range(150):
            for t, p in pubs.items():
                m = sample(names[t], step)
                p.publish(m)
                sent.append((t, encode(m)))
            time.sleep(0.002)
        for p in pubs.values():
            assert p.wait_for_all_acked(Duration(seconds=10))
        time.sleep(1.0)  # let the recorder take everything (it would be in its open chunk)
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
        for p in pubs.values():
            node.destroy_publisher(p)
    with BagReader(bag) as r:
        assert not r.finalised
        salvaged = [(m.topic, m.raw) for m in r.messages()]
    report = repair(bag)
    assert report.unfinished and report.lost_is_lower_bound
    recovered = report.messages_recovered
    assert recovered == len(salvaged) > 0
    for topic in pubs:  # complete chunks hold a prefix of each topic's stream
        mine = [raw for t, raw in salvaged if t == topic]
        assert mine == [raw for t, raw in sent if t == topic][: len(mine)]
    per_chunk = chunk // min(len(raw) for _, raw in sent) + 2
    lost = len(sent) - recovered
    assert lost <= per_chunk, f"lost {lost} messages, more than one chunk ({per_chunk})"
    print(f"SIGKILL: published {len(sent)}, recovered {recovered}, lost {lost} (one chunk holds <= {per_chunk})")
    with AnyReader([bag]) as r:
        assert sum(1 for _ in r.messages()) == recovered


def test_recorder_class_in_an_executor_thread(node, tmp_path):
    """The launcher's way: Recorder on its own node, spun by its own SingleThreadedExecutor."""
    rec_node = rclpy.create_node("in_process_recorder")
    writer = BagWriter(tmp_path / "inproc").open()
    lines: list[str] = []
    recorder = Recorder(rec_node, writer, ["/track/joint_forces"], log=lines.append)
    ex = SingleThreadedExecutor()
    ex.add_node(rec_node)
    stop_flag = threading.Event()

    def spin():
        while not stop_flag.is_set():
            ex.spin_once(timeout_sec=0.05)

    th = threading.Thread(target=spin, daemon=True)
    th.start()
    pub = node.create_publisher(import_message("track_msgs/msg/JointForces"), "/track/joint_forces",
                                bag_qos.to_rclpy(SUITE_TOPICS["/track/joint_forces"].qos))
    try:
        deadline = time.monotonic() + 30
        while pub.get_subscription_count() < 1 or not said_matched(lines, "/track/joint_forces", "record_test"):
            assert time.monotonic() < deadline, lines
            time.sleep(0.02)
        assert recorder.subscribed == ["/track/joint_forces"]
        for step in range(200):
            pub.publish(sample("/track/joint_forces", step))
        assert pub.wait_for_all_acked(Duration(seconds=10))
        deadline = time.monotonic() + 10
        while recorder.counts["/track/joint_forces"] < 200 and time.monotonic() < deadline:
            time.sleep(0.02)
    finally:
        stop_flag.set()
        th.join(timeout=5)
        info = recorder.close()
        ex.shutdown()
        rec_node.destroy_node()
        node.destroy_publisher(pub)
    assert info["message_count"] == 200
    with BagReader(tmp_path / "inproc", strict=True) as r:
        assert [r.decode(m).step for m in r.messages()] == list(range(200))


def test_record_cli_errors_are_one_line(tmp_path):
    bag = tmp_path / "exists"
    bag.mkdir()
    (bag / "x").write_text("x")
    p = subprocess.run([sys.executable, "-m", "track_twin.record", "-o", str(bag), "--duration", "0.1"],
                       capture_output=True, text=True, timeout=60, env=dict(os.environ))
    assert p.returncode == 2 and "Traceback" not in p.stderr
    assert p.stderr.strip().count("\n") == 0 and "not empty" in p.stderr


def _thread_nice(pid: int) -> dict[int, int]:
    """Thread id -> niceness of every thread of a process (/proc/PID/task/TID/stat, field 19)."""
    out = {}
    for task in Path(f"/proc/{pid}/task").iterdir():
        try:
            stat = (task / "stat").read_text()
        except FileNotFoundError:   # the thread ended
            continue
        out[int(task.name)] = int(stat[stat.rindex(")") + 2:].split()[16])
    return out


def test_nice_applies_to_every_thread_of_the_recorder(node, tmp_path):
    """``--nice N`` (track-twin up: suite.yaml recorder.nice) lowers the priority of the whole
    recorder, its DDS and bag-writer threads too, not only of its main thread (setpriority on a pid
    changes one thread on Linux)."""
    base = os.nice(0)
    pubs = make_publishers(node, [Topics.CLOCK])
    proc = start_recorder(tmp_path / "bag", "--topics", Topics.CLOCK, "--nice", "7")
    try:
        wait_matched(pubs, proc)
        nice = _thread_nice(proc.pid)
        assert len(nice) > 3, nice                      # DDS runs its own threads
        assert set(nice.values()) == {min(19, base + 7)}, nice
    finally:
        code, _, err = stop(proc, signal.SIGINT)
    assert code == 0, err
    p = subprocess.run([sys.executable, "-m", "track_twin.record", "-o", str(tmp_path / "b2"), "--nice", "20"],
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 2 and p.stderr.strip().count("\n") == 0 and "--nice" in p.stderr, p.stderr


def test_publishers_vanishing_mid_run_still_gives_a_finalised_bag(node, tmp_path):
    """The divergence case: the sim publishes an ERROR diagnostic and stops (its publishers go
    away); the recorder keeps what it got and finalises on SIGINT from the launcher."""
    from diagnostic_msgs.msg import DiagnosticStatus

    bag = tmp_path / "diverged"
    proc = start_recorder(bag, "--topics", "/diagnostics", "/track/contacts")
    pubs = {}
    try:
        pubs = make_publishers(node, ["/diagnostics", "/track/contacts"])
        wait_matched(pubs, proc)
        for step in range(20):
            pubs["/track/contacts"].publish(sample("/track/contacts", step))
        err = sample("/diagnostics", 20)
        err.status[0].level, err.status[0].message = DiagnosticStatus.ERROR, "SimulationDiverged: step 20"
        pubs["/diagnostics"].publish(err)
        for p in pubs.values():
            assert p.wait_for_all_acked(Duration(seconds=10))
            node.destroy_publisher(p)
        pubs = {}
        time.sleep(0.5)  # the recorder outlives its publishers
        assert proc.poll() is None
        rc, out, errout = stop(proc, signal.SIGINT)
    finally:
        if proc.poll() is None:
            proc.kill()
        for p in pubs.values():
            node.destroy_publisher(p)
    assert rc == 0, errout
    with BagReader(bag, strict=True) as r:
        assert r.finalised and r.topics["/track/contacts"].message_count == 20
        (diag,) = [r.decode(m) for m in r.messages(["/diagnostics"])]
        assert diag.status[0].level == 2 and "Diverged" in diag.status[0].message  # ERROR (a byte in rclpy)
