"""Benchmarks of the suite (issue 5). Prints tables; run on a quiet machine.

    .venv/bin/python bench/bench_suite.py accuracy   # live-path accuracy vs publish rate (no DDS)
    .venv/bin/python bench/bench_suite.py live --duration 60   # paced suite: keeps up? latency
    .venv/bin/python bench/bench_suite.py simulate   # batch path wall time for one revolution
    .venv/bin/python bench/bench_suite.py messages   # cost of building one sample's messages, before/after

accuracy: the stress node sees only the published samples, and a live run gives the offline
result on those samples to round-off (test_suite_dds), so the live path at rate R is the
estimator fed every (1/R)/dt-th simulation step. We compare, at the monitored element of link 13
(rail top, the paper's element 361 analogue), the von Mises history against the same estimator fed
every integration step: peak and RMS difference over one track revolution.

live: ``track-twin up`` paced at real time with all 42 links monitored and the recorder on, for
``--duration`` s; from the bag: lost samples on every reliable topic, the receive-time lag from
each BodyStates to the LinkStress of the same step (both received by the recorder: state message
-> stress message latency), its p50/p99 in the first and the last 10 s (backlog growth), and the
stress node's own in-node latency from its diagnostics.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))


def cmd_accuracy(args) -> None:
    from track_fe import LinkModel, StressEstimator
    from track_sim import Simulator, Vehicle

    veh = Vehicle.from_yaml(REPO / "config" / "vehicle.yaml")
    sim = Simulator(veh)
    sim.settle()
    duration = args.duration or veh.revolution_time
    t0 = time.perf_counter()
    snaps = [(s.step, s.bodies, s.contacts, s.joints) for s in sim.run(duration=duration, every=1)]
    print(f"simulated {duration:.2f} s at dt {sim.dt:g} s ({len(snaps)} steps) in {time.perf_counter() - t0:.1f} s")
    link = LinkModel.from_yaml()
    mon = list(link.monitored_names).index("rail_top_mid")

    def history(every: int) -> tuple[np.ndarray, np.ndarray]:
        est = StressEstimator(link, links=[13], dt=every * sim.dt, gravity=9.81, step_dt=sim.dt)
        t, vm = [], []
        for step, b, c, j in snaps[every - 1::every]:
            cols = est.update(b, c, j, step)
            t.append(step * sim.dt)
            vm.append(cols["von_mises"][mon])
        return np.array(t), np.array(vm)

    t_ref, ref = history(1)
    peak_ref = ref.max()
    print(f"reference: every step ({1 / sim.dt:.0f} Hz), peak von Mises at link 13 rail_top_mid "
          f"{peak_ref / 1e6:.2f} MPa at t = {t_ref[ref.argmax()]:.3f} s")
    print(f"{'rate Hz':>8} {'every':>6} {'peak MPa':>9} {'peak diff %':>12} {'RMS diff MPa':>13} {'RMS diff %':>11}")
    for rate in args.rates:
        every = int(round(1.0 / (rate * sim.dt)))
        if abs(every * sim.dt * rate - 1) > 1e-9:
            print(f"{rate:8.0f}  (not a whole number of steps, skipped)")
            continue
        t, vm = history(every)
        r = np.interp(t, t_ref, ref)  # the reference at the same instants
        rms = np.sqrt(np.mean((vm - r) ** 2))
        print(f"{rate:8.0f} {every:6d} {vm.max() / 1e6:9.2f} {100 * (vm.max() - peak_ref) / peak_ref:12.2f} "
              f"{rms / 1e6:13.3f} {100 * rms / np.sqrt(np.mean(ref**2)):11.2f}")


def _rss_kb(pid: int) -> int:
    from track_twin.runtime.memory import resident_bytes

    return (resident_bytes(pid) or 0) // 1024


def cmd_live(args) -> None:
    from track_twin.bag import BagReader
    from track_twin.bag.cdr import header_step

    env = dict(os.environ)
    env.setdefault("ROS_DOMAIN_ID", str(150 + os.getpid() % 50))
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    with tempfile.TemporaryDirectory() as tmp:
        bag = Path(tmp) / "bag"
        t0 = time.monotonic()
        p = subprocess.run([sys.executable, "-m", "track_twin.cli", "up", "--duration", str(args.duration),
                            "--record", str(bag), "--quiet"], env=env, capture_output=True, text=True)
        wall = time.monotonic() - t0
        if p.returncode != 0:
            print(p.stdout[-3000:], p.stderr[-3000:])
            raise SystemExit(f"track-twin up failed ({p.returncode})")
        r = BagReader(bag)
        recv: dict[str, dict[int, int]] = {}
        for m in r.messages(["/track/body_states", "/track/link_stress"]):
            recv.setdefault(m.topic, {})[header_step(m.raw)] = m.log_time
        diag = []
        for _, t, msg in r.decoded(["/diagnostics"]):
            for st in msg.status:
                if st.name == "track_stress_node: output":
                    v = {kv.key: kv.value for kv in st.values}
                    diag.append((t, float(v["latency_p50_ms"]), float(v["latency_p99_ms"]), int(v["pending"])))
        counts = {k: v.message_count for k, v in r.topics.items()}
    from track_twin.suite_config import load_suite_params

    rate = float(load_suite_params()[0].sim_node.publish_rate_hz)
    expected = int(round(args.duration * rate))
    states, stress = recv["/track/body_states"], recv["/track/link_stress"]
    steps = sorted(states)
    lag = np.array([(stress[s] - states[s]) * 1e-6 for s in steps if s in stress])
    n10 = int(10 * rate)
    print(f"track-twin up --duration {args.duration:g} (real time, 42 links, recorder on): wall {wall:.1f} s")
    print(f"{'topic':28s} {'messages':>9} {'expected':>9}")
    for topic in ("/clock", "/track/body_states", "/track/contacts", "/track/joint_forces", "/joint_states",
                  "/track/link_stress"):
        print(f"{topic:28s} {counts.get(topic, 0):9d} {expected:9d}")
    print(f"state -> stress latency at the recorder, ms: p50 {np.percentile(lag, 50):.2f}  "
          f"p99 {np.percentile(lag, 99):.2f}  max {lag.max():.1f}")
    print(f"  first 10 s: p50 {np.percentile(lag[:n10], 50):.2f} p99 {np.percentile(lag[:n10], 99):.2f};  "
          f"last 10 s: p50 {np.percentile(lag[-n10:], 50):.2f} p99 {np.percentile(lag[-n10:], 99):.2f}")
    if diag:
        d = np.array(diag)
        print(f"stress node in-node latency (1 s windows), ms: p50 median {np.median(d[:, 1]):.2f}, "
              f"p99 median {np.median(d[:, 2]):.2f}, p99 worst {d[:, 2].max():.2f}; pending max {int(d[:, 3].max())}")


def cmd_simulate(args) -> None:
    from track_sim import Vehicle
    from track_twin.simulate import simulate

    rev = Vehicle.from_yaml(REPO / "config" / "vehicle.yaml").revolution_time
    with tempfile.TemporaryDirectory() as tmp:
        s = simulate(Path(tmp) / "bag", args.duration or rev, progress=False)
        size = sum(f.stat().st_size for f in (Path(tmp) / "bag").iterdir())
    print(f"track-twin simulate, one revolution ({s.sim_time:.2f} s, {s.samples} samples, 42 links): wall "
          f"{s.wall_time:.1f} s, RTF {s.sim_time / s.wall_time:.2f}, bag {size / 1e6:.1f} MB")


def cmd_messages(args) -> None:
    """Per-sample cost of building the published messages: rclpy message objects + rclpy
    serialisation (the path before flat_cdr) against the wire bytes of track_twin.streams, on the
    same snapshots; both give the same bytes (checked here too)."""
    from rclpy.serialization import serialize_message
    from track_msgs.msg import BodyStates, ContactForces, JointForces, LinkLoads, LinkStress

    from track_sim import Simulator, Vehicle
    from track_twin.bag import encode as canonical
    from track_twin.convert import stamp_of, to_msg
    from track_twin.robot_state import joint_state_msg
    from track_twin.streams import StateStream, link_stress_cdr
    from track_twin.suite_config import load_suite_params, stress_estimator

    veh = Vehicle.from_yaml(REPO / "config" / "vehicle.yaml")
    sim = Simulator(veh)
    sim.settle()
    est = stress_estimator(load_suite_params()[0])
    stream = StateStream(veh.cfg, markers_rate_hz=0.0)
    snaps = list(sim.run(duration=args.samples * 10 * sim.dt, every=10, record=True))
    stresses = [est.update_block({k: np.asarray(v, dtype=np.float32) if np.asarray(v).dtype == np.float64 else v
                                  for k, v in s.loads.items()}, s.step) for s in snaps]

    def old(s, cols):
        stamp = stamp_of(s.t)
        msgs = [to_msg(BodyStates, s.bodies, s.step, s.t), to_msg(ContactForces, s.contacts, s.step, s.t),
                to_msg(JointForces, s.joints, s.step, s.t),
                to_msg(LinkLoads, s.loads, s.step, s.t, same_length=False, n_steps=int(s.loads["n_steps"]),
                       dt=float(s.loads["dt"])),
                joint_state_msg(s.bodies, stamp, stream.numbering),
                to_msg(LinkStress, cols, s.step, s.t, frame_id="link", warmup=bool(cols.get("warmup", False)))]
        return [serialize_message(m) for m in msgs], msgs

    def new(s, cols):
        return [raw for _, raw in stream.messages(s.t, s.step, s.bodies, s.contacts, s.joints, s.loads)][1:] + \
            [link_stress_cdr(cols, s.step, s.t)]

    for s, c in zip(snaps[:5], stresses[:5]):  # same bytes (rclpy's, in the bag's canonical form)
        assert [canonical(m) for m in old(s, c)[1]] == new(s, c)
    rows = []
    for name, fn in (("rclpy messages + serialize_message", old), ("track_twin.flat_cdr wire bytes", new)):
        t0 = time.perf_counter()
        for _ in range(args.repeat):
            for s, c in zip(snaps, stresses):
                fn(s, c)
        us = (time.perf_counter() - t0) / (args.repeat * len(snaps)) * 1e6
        rows.append((name, us))
    print(f"messages of one sample (BodyStates, ContactForces, JointForces, LinkLoads of 10 steps, JointState, "
          f"LinkStress of 42 links); {len(snaps)} samples x {args.repeat}; load average {os.getloadavg()[0]:.2f}")
    print("| path | us per sample | CPU share at 250 Hz |\n|---|---|---|")
    for name, us in rows:
        print(f"| {name} | {us:.0f} | {us * 250 / 1e6:.1%} |")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="cmd", required=True)
    a = sub.add_parser("accuracy")
    a.add_argument("--duration", type=float, default=None, help="default: one revolution")
    a.add_argument("--rates", type=float, nargs="+", default=[2500, 1250, 500, 250, 125])
    a.set_defaults(func=cmd_accuracy)
    b = sub.add_parser("live")
    b.add_argument("--duration", type=float, default=60.0)
    b.set_defaults(func=cmd_live)
    c = sub.add_parser("simulate")
    c.add_argument("--duration", type=float, default=None)
    c.set_defaults(func=cmd_simulate)
    m = sub.add_parser("messages")
    m.add_argument("--samples", type=int, default=100)
    m.add_argument("--repeat", type=int, default=5)
    m.set_defaults(func=cmd_messages)
    args = p.parse_args()
    args.func(args)


if __name__ == "__main__":
    main()
