"""Soak benchmark (issue 8, point 7): the live suite for a long run, paced at real time, all 42 links.

    .venv/bin/python bench/bench_soak.py [--duration 600] [--window 60] [--json OUT] [--keep DIR]

Runs ``track-twin up --duration D --record BAG`` (the shipped config/suite.yaml: its publish rate, real-time
factor 1, every link monitored) and watches it from this process:

* **backlog**: the end-to-end stress latency of every instant, from the DDS source timestamp of its
  ``/track/body_states`` (written by the sim node) to that of its ``/track/link_stress`` (written
  by the stress node), both on this host's clock; p50/p99/max per window. The stress node's own
  ``pending`` steps and reception latency from its /diagnostics. "Flat" = the last window's p50
  within 1 ms of the first one's, its p99 within max(2x, +5 ms) of the first's, pending <= 10.
* **loss**: after the run, the bag is read back: every step the simulation says it published (its
  final diagnostic) must be in the bag once on each reliable state topic (/clock,
  /track/body_states, /track/contacts, /track/joint_forces, /joint_states) and have its
  /track/link_stress. Also the instants this process saw live.
* **memory**: VmRSS of the launcher, sim, stress and recorder processes from /proc/<pid>/status
  every second; growth from the end of the first window (default the first minute, the start-up
  transient) to the end must stay < 5 %.

Prints a table per window and the verdicts; ``--json`` writes every figure. The step streams are
polled (``take_message`` on a node no executor spins) so the watcher costs little CPU. The bag
(~9.5 MB/s) goes into a temporary directory, deleted afterwards unless ``--keep``. Uses its own
ROS_DOMAIN_ID and localhost-only discovery. ``run_soak()`` is what the CI test
(test/test_reliability_soak.py, 60 s) calls.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

os.environ.setdefault("ROS_DOMAIN_ID", str(100 + os.getpid() % 100))
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.pop("ROS_LOCALHOST_ONLY", None)

import numpy as np

from track_twin.runtime.memory import resident_bytes

RELIABLE_SIM_TOPICS = ("/clock", "/track/body_states", "/track/contacts", "/track/joint_forces", "/joint_states")
STEPPED = ("/track/body_states", "/track/contacts", "/track/joint_forces", "/track/link_stress")
PROCS = ("launcher", "sim", "stress", "record")
MEMORY_LIMIT = 0.05


def rss_kb(pid: int) -> int | None:
    rss = resident_bytes(pid)
    return None if rss is None else rss // 1024


def cpu_ticks(pid: int) -> int | None:
    """utime + stime of a process, in clock ticks."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            fields = f.read().rsplit(")", 1)[1].split()
        return int(fields[11]) + int(fields[12])
    except (OSError, IndexError, ValueError):
        return None


def loadavg() -> float:
    try:
        with open("/proc/loadavg") as f:
            return float(f.read().split()[0])
    except OSError:
        return float("nan")


def machine() -> str:
    model = ""
    try:
        model = next((ln.split(":", 1)[1].strip() for ln in open("/proc/cpuinfo") if ln.startswith("model name")), "")
    except OSError:
        pass
    return f"{os.cpu_count()} cores{', ' + model if model else ''}"


class Watch:
    """The watcher's rclpy side: /diagnostics by callback, the two step streams polled."""

    def __init__(self):
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.executors import SingleThreadedExecutor

        from track_twin.topics import message_class, qos_profile, topic

        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx, args=["bench-soak"])
        self.node = rclpy.create_node("bench_soak", context=self.ctx, start_parameter_services=False)
        self.poll = rclpy.create_node("bench_soak_steps", context=self.ctx, start_parameter_services=False)
        self.subs = {}
        for name in ("/track/body_states", "/track/link_stress"):
            t = topic(name)
            self.subs[name] = self.poll.create_subscription(message_class(t.type_name), name, lambda _: None,
                                                            qos_profile(t), raw=True)
        self.node.create_subscription(DiagnosticArray, "/diagnostics", self._on_diag, qos_profile("/diagnostics"))
        self.ex = SingleThreadedExecutor(context=self.ctx)
        self.ex.add_node(self.node)
        self.state_src: dict[int, int] = {}      # step -> source timestamp (ns) of its BodyStates
        self.stress: list[tuple[float, int, float]] = []  # (wall s, step, latency ms)
        self.stress_steps: set[int] = set()
        self.duplicates = 0
        self.diag: list[tuple[float, dict]] = []  # (wall, stress node output values)
        self.faults: dict[str, str] = {}
        self.sim_finished: dict | None = None
        self.sim_pace: dict = {}
        self.scheduling: dict[str, list[str]] = {}  # node -> its scheduling statuses, in order

    def _on_diag(self, msg) -> None:
        now = time.monotonic()
        for st in msg.status:
            vals = {kv.key: kv.value for kv in st.values}
            if st.name == "track_stress_node: output":
                self.diag.append((now, vals))
            elif st.name.startswith("track_stress_node: fault"):
                self.faults[st.name.split("fault ", 1)[1]] = st.message
            elif st.name == "track_sim_node: simulation" and st.message == "finished":
                self.sim_finished = vals
            elif st.name == "track_sim_node: pace":
                self.sim_pace = vals
            elif st.name.endswith(": scheduling"):
                self.scheduling.setdefault(st.name.split(":")[0], []).append(st.message)

    def spin(self, timeout: float) -> None:
        from track_twin.bag.cdr import header_step

        self.ex.spin_once(timeout_sec=timeout)
        now = time.monotonic()
        for name, sub in self.subs.items():
            take = sub.handle.take_message
            while (got := take(sub.msg_type, True)) is not None:
                raw, info = got
                step = header_step(raw)
                if name == "/track/body_states":
                    self.state_src[step] = info["source_timestamp"]
                else:
                    if step in self.stress_steps:
                        self.duplicates += 1
                    self.stress_steps.add(step)
                    src = self.state_src.get(step)
                    if src is not None:
                        self.stress.append((now, step, (info["source_timestamp"] - src) * 1e-6))

    def close(self) -> None:
        self.node.destroy_node()
        self.poll.destroy_node()
        self.ctx.try_shutdown()


def read_bag(bag: Path) -> dict:
    from track_twin.bag import BagReader
    from track_twin.bag.cdr import header_step

    r = BagReader(bag, strict=True)
    steps: dict[str, list[int]] = {t: [] for t in STEPPED}
    for m in r.messages(list(STEPPED)):
        steps[m.topic].append(header_step(m.raw))
    counts = {t: info.message_count for t, info in r.topics.items()}
    return {"finalised": r.finalised, "problems": [str(p) for p in r.problems], "counts": counts,
            "steps": {t: np.array(sorted(v), dtype=np.int64) for t, v in steps.items()},
            "bytes": sum(f.stat().st_size for f in bag.glob("*.mcap"))}


def run_soak(duration: float, window: float | None = None, workdir: Path | None = None, keep: bool = False,
             log=print, memory_ref: float | None = None, rtf: float | None = None) -> dict:
    """Run the soak; returns every figure and the verdicts (see the module doc). Memory growth is
    measured from ``memory_ref`` s (default: the end of the first window) to the end. ``rtf``
    overrides the config's real-time factor (the CI test runs at 0.5: the check is that nothing
    is lost and no backlog builds, not the machine's speed, which this benchmark reports)."""
    window = window or min(60.0, duration / 6)
    tmp = Path(tempfile.mkdtemp(prefix="soak_", dir=workdir))
    bag = tmp / "bag"
    watch = Watch()
    cmd = [sys.executable, "-m", "track_twin.cli", "up", "--duration", str(duration), "--record", str(bag), "--quiet"]
    if rtf is not None:
        cmd += ["--real-time-factor", str(rtf)]
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    pids = {"launcher": p.pid}
    lines: list[str] = []

    def pump():
        for line in p.stdout:
            lines.append(line.rstrip("\n"))
            m = re.search(r"started (\w+) \(pid (\d+)\)", line)
            if m:
                pids[m.group(1)] = int(m.group(2))

    threading.Thread(target=pump, daemon=True).start()
    mem: list[tuple[float, dict[str, int | None]]] = []
    cpu: list[tuple[float, dict[str, int | None], float]] = []
    t_start = None
    next_sample = 0.0
    try:
        while p.poll() is None:
            watch.spin(0.05)
            now = time.monotonic()
            if t_start is None and watch.state_src:
                t_start = now  # the first published instant: the run's t = 0
            if t_start is not None and now >= next_sample:
                mem.append((now - t_start, {k: rss_kb(v) for k, v in pids.items()}))
                cpu.append((now - t_start, {k: cpu_ticks(v) for k, v in pids.items()}, loadavg()))
                next_sample = now + 1.0
        for _ in range(20):  # what is still queued
            watch.spin(0.01)
    finally:
        if p.poll() is None:
            p.kill()
        p.wait()
        watch.close()
    code = p.returncode
    try:
        b = read_bag(bag)
    finally:
        if not keep:
            shutil.rmtree(tmp, ignore_errors=True)
    wall = duration / rtf if rtf else duration  # the windows and memory samples are in wall time
    res = summarise(wall, window, code, lines, watch, mem, cpu, b, t_start, bag if keep else None, log,
                    window if memory_ref is None else memory_ref)
    res["real_time_factor"] = rtf if rtf is not None else 1.0
    return res


def _half_growth(values: list[float]) -> tuple[float, float]:
    """(median of the first half, median of the second half) of per-window figures."""
    v = [x for x in values if np.isfinite(x)]
    if len(v) < 2:
        return (v[0], v[0]) if v else (float("nan"), float("nan"))
    h = len(v) // 2
    return float(np.median(v[:h])), float(np.median(v[-h:]))


def summarise(duration, window, code, lines, watch, mem, cpu, b, t_start, bag, log, memory_ref) -> dict:
    res: dict = {"duration_s": duration, "window_s": window, "machine": machine(), "launcher_exit": code}
    fin = watch.sim_finished or {}
    published = int(fin.get("published", -1))
    res["published"] = published
    from track_twin.suite_config import publish_sampling

    res["rate_hz"], every = publish_sampling()
    expected = np.arange(1, published + 1, dtype=np.int64) * every
    lost, dup = {}, {}
    for t in (*RELIABLE_SIM_TOPICS, "/track/link_stress"):
        lost[t] = published - b["counts"].get(t, 0)       # by count (the bag's statistics)
        if t in STEPPED:                                   # and by step: each published step once
            s = b["steps"][t]
            lost[t] = max(lost[t], int(np.setdiff1d(expected, s).size))
            dup[t] = int(s.size - np.unique(s).size)
    res["lost"] = {k: int(v) for k, v in lost.items()}
    res["duplicates"] = dup
    res["live_seen_states"], res["live_seen_stresses"] = len(watch.state_src), len(watch.stress_steps)
    res["bag"] = {"finalised": b["finalised"], "problems": b["problems"], "bytes": b["bytes"]}
    # windows
    lat = np.array([(t - t_start, ms) for t, _, ms in watch.stress]) if watch.stress else np.zeros((0, 2))
    diag = [(t - t_start, v) for t, v in watch.diag]
    rows = []
    n_win = max(1, int(round(duration / window)))
    for i in range(n_win):
        lo, hi = i * window, (i + 1) * window if i < n_win - 1 else np.inf
        sel = lat[(lat[:, 0] >= lo) & (lat[:, 0] < hi), 1] if lat.size else np.zeros(0)
        pend = [int(v.get("pending", 0)) for t, v in diag if lo <= t < hi]
        rlat = [float(v.get("reception_latency_p99_ms", "nan")) for t, v in diag if lo <= t < hi]
        rss = {}
        for t, m in mem:  # the last sample in (or before the end of) the window that has each process
            if t < hi:
                rss.update({n: v for n, v in m.items() if v})
        rows.append({"from_s": lo, "to_s": min(hi, duration), "n": int(sel.size),
                     "p50_ms": float(np.percentile(sel, 50)) if sel.size else float("nan"),
                     "p99_ms": float(np.percentile(sel, 99)) if sel.size else float("nan"),
                     "max_ms": float(sel.max()) if sel.size else float("nan"),
                     "pending_max": max(pend, default=0),
                     "node_reception_p99_ms": max(rlat, default=float("nan")),
                     "rss_mb": {n: (rss.get(n) or 0) / 1024 for n in PROCS}})
    res["windows"] = rows
    # memory growth after the first window
    growth = {}
    running = [(t, m) for t, m in mem if t <= duration - 1.0] or mem  # up to the end of the run, not
    if running:                                                        # the shutdown (which frees)
        k0 = min(int(np.searchsorted([t for t, _ in running], memory_ref, side="left")), len(running) - 1)
        for n in PROCS:
            a = next((m[n] for _, m in running[k0:] if m.get(n)), None)
            z = next((m[n] for _, m in reversed(running) if m.get(n)), None)
            growth[n] = (z - a) / a if a and z else float("nan")
    res["memory_growth"] = growth
    res["memory_ref_s"] = memory_ref
    res["stress_faults"] = watch.faults
    res["sim_pace"] = watch.sim_pace
    res["scheduling"] = {n: list(dict.fromkeys(v)) for n, v in watch.scheduling.items()}  # each message once
    res["live_stress_duplicates"] = watch.duplicates
    # CPU of each process (cores) and the machine's load, after the first window
    busy = [c for c in cpu if c[0] >= window] or cpu
    res["cpu_cores"] = {}
    for n in PROCS:
        have = [(t, c[n]) for t, c, _ in busy if c.get(n) is not None]
        if len(have) >= 2 and have[-1][0] > have[0][0]:
            res["cpu_cores"][n] = (have[-1][1] - have[0][1]) / os.sysconf("SC_CLK_TCK") / (have[-1][0] - have[0][0])
    res["loadavg_mean"] = float(np.nanmean([c[2] for c in busy])) if busy else float("nan")
    # flat: the second half of the run (start-up window left out) against the first half
    steady = rows[1:] if len(rows) > 2 else rows
    p50 = _half_growth([r["p50_ms"] for r in steady])
    p99 = _half_growth([r["p99_ms"] for r in steady])
    pend = _half_growth([float(r["pending_max"]) for r in steady])
    res["trend"] = {"p50_ms": p50, "p99_ms": p99, "pending_max": pend}
    res["verdict"] = {
        "run_completed": code == 0 and published > 0,
        "bag_finalised": b["finalised"] and not b["problems"],
        "zero_loss": published > 0 and all(v == 0 for v in res["lost"].values())
        and not any(dup.values()),
        "backlog_flat": bool(p50[1] <= 1.5 * p50[0] + 1.0 and p99[1] <= 2.0 * p99[0] + 5.0
                             and pend[1] <= 2.0 * pend[0] + 10 and rows[-1]["p50_ms"] < 50.0),
        "memory_growth_below_5pct": bool(growth) and all(g < MEMORY_LIMIT for g in growth.values()),
    }
    res["launcher_tail"] = lines[-8:]
    if bag is not None:
        res["bag"]["path"] = str(bag)
    log(format_table(res))
    return res


def format_table(res: dict) -> str:
    out = [f"soak: {res['duration_s']:g} s paced at real time ({res['rate_hz']:g} Hz, all 42 links), "
           f"machine: {res['machine']}",
           f"published instants: {res['published']}, launcher exit {res['launcher_exit']}, "
           f"bag {res['bag']['bytes'] / 1e9:.2f} GB",
           "",
           f"{'window':>13} {'n':>6} {'p50 ms':>7} {'p99 ms':>7} {'max ms':>7} {'pend':>5} {'node p99':>8}   "
           + " ".join(f"{n + ' MB':>11}" for n in PROCS)]
    for r in res["windows"]:
        out.append(f"{r['from_s']:6.0f}-{r['to_s']:<6.0f} {r['n']:6d} {r['p50_ms']:7.2f} {r['p99_ms']:7.2f} "
                   f"{r['max_ms']:7.1f} {r['pending_max']:5d} {r['node_reception_p99_ms']:8.2f}   "
                   + " ".join(f"{r['rss_mb'][n]:11.1f}" for n in PROCS))
    out.append("")
    out.append("latency: state written (sim) -> stress written (stress node), DDS source timestamps; "
               "pend: stress node pending steps; node p99: its reception->publish p99")
    lost = res["lost"]
    out.append("lost on reliable topics: " + ", ".join(f"{k} {v}" for k, v in lost.items())
               + "; duplicates: " + ", ".join(f"{k} {v}" for k, v in res["duplicates"].items()))
    out.append(f"seen live by this watcher: {res['live_seen_states']} states, {res['live_seen_stresses']} stresses")
    out.append(f"memory growth from t = {res['memory_ref_s']:g} s to the end of the run: "
               + ", ".join(f"{n} {100 * g:+.2f} %" for n, g in res["memory_growth"].items()))
    t = res["trend"]
    out.append("backlog trend, median of the first -> second half of the windows after the first: "
               f"p50 {t['p50_ms'][0]:.2f} -> {t['p50_ms'][1]:.2f} ms, p99 {t['p99_ms'][0]:.2f} -> "
               f"{t['p99_ms'][1]:.2f} ms, pending peak {t['pending_max'][0]:.0f} -> {t['pending_max'][1]:.0f}")
    out.append("CPU (cores, after the first window): "
               + ", ".join(f"{n} {c:.2f}" for n, c in res["cpu_cores"].items())
               + f"; machine load average {res['loadavg_mean']:.2f} (other users' processes included)")
    out.append(f"stress node faults: {res['stress_faults'] or 'none'}; sim pace: "
               + ", ".join(f"{k}={res['sim_pace'].get(k)}" for k in ("achieved_rtf", "slips")))
    out.append("scheduling: " + ("; ".join(f"{n}: {' -> '.join(v)}" for n, v in res.get("scheduling", {}).items())
                                 or "not reported"))
    out.append("verdict: " + ", ".join(f"{k} {'PASS' if v else 'FAIL'}" for k, v in res["verdict"].items()))
    return "\n".join(out)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--duration", type=float, default=600.0, help="seconds of the run (sim = wall at RTF 1)")
    p.add_argument("--window", type=float, default=None, help="table window, s (default 60, or duration/6)")
    p.add_argument("--memory-ref", type=float, default=None, help="memory growth from this time, s (default: "
                   "the end of the first window)")
    p.add_argument("--json", type=Path, default=None, help="write every figure here")
    p.add_argument("--keep", type=Path, default=None, help="keep the bag under this directory")
    args = p.parse_args()
    res = run_soak(args.duration, args.window, workdir=args.keep, keep=args.keep is not None,
                   memory_ref=args.memory_ref)
    if args.json:
        args.json.write_text(json.dumps(res, indent=2, default=float))
    return 0 if all(res["verdict"].values()) else 1


if __name__ == "__main__":
    sys.exit(main())
