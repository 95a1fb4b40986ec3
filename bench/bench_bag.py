"""Bag-layer benchmark: prints a table of measured throughputs.

    .venv/bin/python bench/bench_bag.py [--steps N] [--paced-seconds S]

Rows:
  encode (batch path)    rclpy message -> canonical CDR (track_twin.bag.encode), suite mix
  writer                 BagWriter.write of pre-encoded suite messages (zstd chunks, indexes)
  writer, live mix X     the same with LinkLoads added (what track-record writes live at each
                         instant), for each chunk compression X: CPU per instant and file size
  reader                 BagReader.messages (raw bytes), and decode with the embedded schemas
  recorder, flood        track-record (subprocess) under a publisher flooding 4 KB messages as fast
                         as acknowledgements allow; every message must arrive
  recorder, suite 1 kHz  the suite's state topics at 1 kHz paced (6 msg per ms), recorder CPU
  replay rate 0          track-replay (subprocess) into a KEEP_ALL raw subscriber (this process)

The suite mix per step: /clock, body_states (54 bodies), contacts (~60), joint_forces (52),
joint_states (52 joints), link_stress (42 links); markers every 20th step. Uses its own
ROS_DOMAIN_ID and localhost-only discovery; as a publisher it uses the 20 ms Fast DDS writer
heartbeat of track-replay (with the 3 s default a sample dropped by the shared-memory transport
holds an acknowledgement wait for up to 3 s, which dominates the flood figure).
"""

from __future__ import annotations

import argparse
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("ROS_DOMAIN_ID", str(100 + os.getpid() % 100))
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.pop("ROS_LOCALHOST_ONLY", None)
sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "test"))  # test helpers (bag_samples)

STATE = ("/clock", "/track/body_states", "/track/contacts", "/track/joint_forces", "/joint_states",
         "/track/link_stress")
LIVE = (*STATE, "/track/link_loads")  # what the live recorder writes at each instant (loads: ~36 KB)
T0 = 1_700_000_000_000_000_000


def suite_steps(n: int, topics=STATE) -> list[list[tuple[str, bytes]]]:
    from helpers.bag_samples import sample

    from track_twin.bag import encode

    distinct = min(n, 50)  # encode 50 distinct steps, reuse them (encoding is measured separately)
    steps = []
    for s in range(distinct):
        row = [(t, encode(sample(t, s))) for t in topics]
        if s % 20 == 0:
            row.append(("/track/markers", encode(sample("/track/markers", s))))
        steps.append(row)
    return [steps[i % distinct] for i in range(n)]


def bench_encode(n: int) -> tuple[float, float]:
    from helpers.bag_samples import sample

    from track_twin.bag import encode

    msgs = [sample(t, s) for s in range(n // len(STATE) + 1) for t in STATE][:n]
    t0 = time.perf_counter()
    size = sum(len(encode(m)) for m in msgs)
    dt = time.perf_counter() - t0
    return len(msgs) / dt, size / dt / 1e6


def bench_writer(path: Path, steps, compression: str = "zstd") -> tuple[float, float, int]:
    from track_twin.bag import BagWriter
    from track_twin.topics import SUITE_TOPICS

    topics = sorted({t for row in steps for t, _ in row})
    n = size = 0
    t0 = time.perf_counter()
    with BagWriter(path, compression=compression) as w:
        for t in topics:
            w.add_topic(t, SUITE_TOPICS[t].type_name, qos_profiles=[SUITE_TOPICS[t].qos])
        for k, row in enumerate(steps):
            ts = T0 + k * 1_000_000
            for topic, raw in row:
                w.write(topic, raw, ts)
                n += 1
                size += len(raw)
    dt = time.perf_counter() - t0
    return n / dt, size / dt / 1e6, n


def bench_reader(path: Path) -> tuple[float, float, float]:
    from track_twin.bag import BagReader

    with BagReader(path, strict=True) as r:
        t0 = time.perf_counter()
        n = size = 0
        for m in r.messages():
            n += 1
            size += len(m.raw)
        dt = time.perf_counter() - t0
        t0 = time.perf_counter()
        k = 0
        for m in r.messages(["/track/body_states", "/track/link_stress"]):
            r.decode(m)
            k += 1
        ddt = time.perf_counter() - t0
    return n / dt, size / dt / 1e6, k / ddt


def cpu_seconds(pid: int) -> float:
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def start_recorder(bag: Path, topics) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "track_twin.record", "-o", str(bag), "--topics", *topics],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def stop_recorder(proc: subprocess.Popen) -> None:
    proc.send_signal(signal.SIGINT)
    proc.communicate(timeout=60)


def bench_recorder_flood(node, tmp: Path, n_per_topic: int) -> tuple[float, float, int, int]:
    """4 topics of BodyStates-sized messages pushed as fast as acknowledgements allow."""
    from helpers.bag_samples import sample
    from rclpy.duration import Duration

    from track_twin.bag import BagReader, encode
    from track_twin.bag import qos as bag_qos
    from track_twin.record import import_message
    from track_twin.topics import SUITE_TOPICS

    topics = [f"/bench/flood{i}" for i in range(4)]
    bag = tmp / "flood"
    proc = start_recorder(bag, topics)
    cls = import_message("track_msgs/msg/BodyStates")
    pubs = [node.create_publisher(cls, t, bag_qos.to_rclpy(SUITE_TOPICS["/track/body_states"].qos)) for t in topics]
    raw = encode(sample("/track/body_states", 1))
    while any(p.get_subscription_count() < 1 for p in pubs):
        time.sleep(0.01)
    for k in range(n_per_topic):
        for p in pubs:
            p.publish(raw)
        if k % 200 == 199:
            for p in pubs:
                p.wait_for_all_acked(Duration(seconds=10))
    for p in pubs:
        p.wait_for_all_acked(Duration(seconds=10))
    time.sleep(0.5)
    stop_recorder(proc)
    for p in pubs:
        node.destroy_publisher(p)
    with BagReader(bag) as r:
        times = [m.log_time for m in r.messages()]
    dt = (max(times) - min(times)) / 1e9
    return len(times) / dt, len(times) * len(raw) / dt / 1e6, len(times), n_per_topic * len(topics)


def bench_recorder_paced(node, tmp: Path, seconds: float, steps) -> tuple[float, float, int, int, float]:
    """The suite's state topics at 1 kHz (6 messages per ms), recorder CPU share."""
    from track_twin.bag import BagReader
    from track_twin.bag import qos as bag_qos
    from track_twin.record import import_message
    from track_twin.topics import SUITE_TOPICS

    bag = tmp / "paced"
    proc = start_recorder(bag, STATE)
    pubs = {t: node.create_publisher(import_message(SUITE_TOPICS[t].type_name), t,
                                     bag_qos.to_rclpy(SUITE_TOPICS[t].qos)) for t in STATE}
    while any(p.get_subscription_count() < 1 for p in pubs.values()):
        time.sleep(0.01)
    time.sleep(0.3)
    n_steps = int(seconds * 1000)
    sent = size = 0
    c0, t0 = cpu_seconds(proc.pid), time.monotonic()
    for k in range(n_steps):
        for topic, raw in steps[k % len(steps)]:
            if topic in pubs:
                pubs[topic].publish(raw)
                sent += 1
                size += len(raw)
        target = t0 + (k + 1) / 1000.0
        while time.monotonic() < target:
            pass
    wall = time.monotonic() - t0
    time.sleep(0.5)
    cpu = cpu_seconds(proc.pid) - c0
    stop_recorder(proc)
    for p in pubs.values():
        node.destroy_publisher(p)
    with BagReader(bag) as r:
        got = r.message_count
    return sent / wall, size / wall / 1e6, got, sent, 100.0 * cpu / (wall + 0.5)


def bench_replay(node, bag: Path, n_expected: int) -> tuple[float, int]:
    import rclpy
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

    from track_twin.record import import_message
    from track_twin.topics import SUITE_TOPICS

    qos = QoSProfile(history=HistoryPolicy.KEEP_ALL, depth=1, reliability=ReliabilityPolicy.RELIABLE)
    got = [0]
    times: list[float] = []

    def on(raw):
        got[0] += 1
        if not times:
            times.append(time.monotonic())

    subs = [node.create_subscription(import_message(SUITE_TOPICS[t].type_name), t, on, qos, raw=True)
            for t in (*STATE, "/track/markers") if t != "/clock"]
    proc = subprocess.Popen([sys.executable, "-m", "track_twin.replay", str(bag), "--rate", "0", "--clock", "off"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 300
    while got[0] < n_expected and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.05)
    t_end = time.monotonic()
    proc.communicate(timeout=60)
    for s in subs:
        node.destroy_subscription(s)
    return got[0] / (t_end - times[0]), got[0]


def main() -> int:
    from track_twin.bag.writer import COMPRESSIONS

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=5000, help="suite steps for writer/reader/replay (default 5000)")
    ap.add_argument("--flood", type=int, default=5000, help="messages per topic in the recorder flood (4 topics)")
    ap.add_argument("--paced-seconds", type=float, default=5.0, help="seconds of 1 kHz suite load for the recorder")
    args = ap.parse_args()

    tmp = Path(tempfile.mkdtemp(prefix="bench_bag_"))
    rows: list[tuple[str, str, str, str]] = []
    try:
        rate, mbs = bench_encode(3000)
        rows.append(("encode (batch path)", f"{rate:,.0f}", f"{mbs:.1f}", "rclpy msg -> canonical CDR"))
        steps = suite_steps(args.steps)
        rate, mbs, n = bench_writer(tmp / "w", steps)
        size = (tmp / "w" / "w_0.mcap").stat().st_size
        raw_size = sum(len(r) for row in steps for _, r in row)
        rows.append(("writer", f"{rate:,.0f}", f"{mbs:.1f}",
                     f"{n} msgs, file {size / 1e6:.1f} MB (zstd {raw_size / size:.2f}x)"))
        live = suite_steps(min(args.steps, 2000), LIVE)
        live_raw = sum(len(r) for row in live for _, r in row)
        for comp in COMPRESSIONS:  # the recorder's choice (suite.yaml recorder.compression), one run
            path = tmp / f"live_{comp}"
            t0 = time.process_time()
            rate, mbs, n = bench_writer(path, live, comp)
            cpu_ms = (time.process_time() - t0) / len(live) * 1e3
            size = (path / f"{path.name}_0.mcap").stat().st_size
            rows.append((f"writer, live mix {comp}", f"{rate:,.0f}", f"{mbs:.1f}",
                         f"{cpu_ms:.3f} ms CPU per instant, file {size / 1e6:.1f} MB ({live_raw / size:.2f}x)"))
            shutil.rmtree(path)
        rate, mbs, drate = bench_reader(tmp / "w")
        rows.append(("reader (raw)", f"{rate:,.0f}", f"{mbs:.1f}", "BagReader.messages"))
        rows.append(("reader (decode)", f"{drate:,.0f}", "", "body_states+link_stress, rosbags objects"))

        import rclpy

        from track_twin.dds import use_suite_profile

        use_suite_profile()  # 20 ms writer heartbeat, history memory given back (track_twin.dds)
        rclpy.init()
        node = rclpy.create_node("bench_bag")
        try:
            rate, mbs, got, sent = bench_recorder_flood(node, tmp, args.flood)
            rows.append(("recorder, flood", f"{rate:,.0f}", f"{mbs:.1f}", f"4 topics x 4.1 KB, {got}/{sent} recorded"))
            rate, mbs, got, sent, cpu = bench_recorder_paced(node, tmp, args.paced_seconds, steps)
            rows.append(("recorder, suite 1 kHz", f"{rate:,.0f}", f"{mbs:.1f}",
                         f"{got}/{sent} recorded, recorder CPU {cpu:.0f} % of one core"))
            n_data = sum(1 for row in steps for t, _ in row if t != "/clock")
            rate, got = bench_replay(node, tmp / "w", n_data)
            rows.append(("replay rate 0", f"{rate:,.0f}", "", f"{got}/{n_data} received (KEEP_ALL subscriber)"))
        finally:
            node.destroy_node()
            rclpy.shutdown()
    finally:
        shutil.rmtree(tmp, ignore_errors=True)

    print(f"bag benchmark on {os.cpu_count()} cores, Python {sys.version.split()[0]}")
    print(f"{'what':24s} {'msg/s':>10s} {'MB/s':>7s}  notes")
    for what, rate, mbs, note in rows:
        print(f"{what:24s} {rate:>10s} {mbs:>7s}  {note}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
