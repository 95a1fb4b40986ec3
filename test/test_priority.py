"""CPU scheduling of the suite's processes (track_twin.runtime.priority; suite.yaml
sim_node/stress_node.realtime_priority): every thread of the process gets the policy, a refusal is
one line and leaves the process as it was, the simulation leaves real time once it falls behind,
and a node started as a process runs at the priority its parameter asks for.

Every real-time setting happens in a child process: a pytest worker at SCHED_RR would outrank
everything else on the machine for the rest of the run."""

from __future__ import annotations

import functools
import os
import subprocess
import sys

import pytest
from helpers.procs import run_python_json

from track_twin.runtime.health import HealthStatus

_child = functools.partial(run_python_json, timeout=60)  # a child that prints one JSON line


POLICIES = """
import json, os, threading, time
from track_twin.runtime import priority

def policies():
    out = {}
    for tid in os.listdir("/proc/self/task"):
        f = open(f"/proc/self/task/{tid}/stat").read().rsplit(")", 1)[1].split()
        out[tid] = (int(f[38]), int(f[37]))  # (policy, rt_priority): fields 41 and 40 of stat
    return out

stop = threading.Event()
before = threading.Thread(target=stop.wait, daemon=True)  # a thread already running, as DDS's are
before.start()
"""


def test_set_realtime_sets_every_thread_or_says_why_not_in_one_line():
    r = _child(POLICIES + """
why = priority.set_realtime(7)
after = threading.Thread(target=stop.wait, daemon=True)    # a thread created afterwards inherits
after.start()
rt = policies()
name = priority.policy_name()
priority.set_normal()
print(json.dumps({"why": why, "rt": rt, "name": name, "normal": policies(), "rr": os.SCHED_RR}))
""")
    n_threads = len(r["rt"])
    assert n_threads >= 3
    assert set(map(tuple, r["normal"].values())) == {(0, 0)}          # set_normal: SCHED_OTHER everywhere
    if r["why"] is None:  # permitted here (root or ulimit -r): every thread, old and new
        assert set(map(tuple, r["rt"].values())) == {(r["rr"], 7)}, r["rt"]
        assert r["name"] == "SCHED_RR 7"
    else:                 # refused: one line that says what is missing, nothing changed
        assert "\n" not in r["why"] and "not permitted" in r["why"] and "ulimit -r" in r["why"]
        assert set(map(tuple, r["rt"].values())) == {(0, 0)}
        assert r["name"] == "SCHED_OTHER"


def test_a_refused_priority_leaves_the_process_as_it_was():
    """Forced refusal (as without CAP_SYS_NICE): the first call raises, no thread was changed."""
    r = _child(POLICIES + """
calls = []
real = os.sched_setscheduler
def refuse(pid, policy, param):
    calls.append(pid)
    raise PermissionError(1, "Operation not permitted")
os.sched_setscheduler = refuse
why = priority.set_realtime(30)
os.sched_setscheduler = real
print(json.dumps({"why": why, "calls": calls, "after": policies(), "range": priority.set_realtime(100),
                  "zero": priority.set_realtime(0)}))
""")
    assert r["why"].startswith("SCHED_RR priority 30 not permitted") and r["why"].endswith("normal scheduling")
    assert r["calls"] == [0]                                           # stopped at this thread
    assert set(map(tuple, r["after"].values())) == {(0, 0)}
    assert r["range"] == "real-time priority 100 is outside 1..99" and "outside" in r["zero"]


@pytest.mark.parametrize("cost, behind", [(2.0, True), (0.5, False)])
def test_the_simulation_runner_reports_each_second_behind_its_pace(config_dir, cost, behind):
    """SimRunner.on_behind: called from the stepping thread for a window below 95 % of the pace,
    never while it keeps pace. A fake clock: each sample costs ``cost`` x its sim time of wall."""
    from track_sim import Simulator, Vehicle
    from track_twin.runtime.sim_loop import SimRunner

    wall = [0.0]

    def sleep(s):
        wall[0] += s

    sim = Simulator(Vehicle.from_yaml(config_dir / "vehicle.yaml"))
    runner = SimRunner(sim, every=10, duration=1.5, rtf=1.0, publish=lambda *a: None,
                       health=HealthStatus("sim"), sleep=sleep, clock=lambda: wall[0])

    def publish(t, step, snap):
        wall[0] += cost * runner.period

    runner.publish = publish
    calls: list[float] = []
    runner.on_behind = calls.append
    assert runner.run() == 0
    assert bool(calls) is behind, calls
    assert all(0.45 < a < 0.55 for a in calls), calls   # achieved ~1/2 of the requested pace


def test_a_free_running_simulation_asks_for_no_real_time(config_dir):
    """The priority is a ROS parameter of each node (off in the shipped suite.yaml). A node built in
    this process (composition, as here) never changes the process itself; it only says what
    run_node should apply: the priority asked for when paced, none when free running."""
    import rclpy
    from rclpy.parameter import Parameter

    from track_twin.nodes.common import apply_realtime
    from track_twin.nodes.sim_node import SimNode
    from track_twin.nodes.stress_node import StressNode
    from track_twin.suite_config import load_suite_params

    cfg, _ = load_suite_params(config_dir / "suite.yaml")
    assert cfg.sim_node.realtime_priority == cfg.stress_node.realtime_priority == 0  # shipped: off
    before = os.sched_getscheduler(0)
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    try:
        paced = SimNode(cfg, context=ctx, parameter_overrides=[Parameter("realtime_priority", value=10)])
        free = SimNode(cfg, context=ctx, namespace="free", parameter_overrides=[
            Parameter("realtime_priority", value=10), Parameter("real_time_factor", value=0.0)])
        stress = StressNode(cfg, context=ctx, parameter_overrides=[Parameter("realtime_priority", value=20)])
        default = StressNode(cfg, context=ctx, namespace="default")
        assert (paced.realtime_priority, free.realtime_priority, stress.realtime_priority,
                default.realtime_priority) == (10, 0, 20, 0)
        assert "free running" in {s.name: s.message for s in free.health.snapshot()}["track_sim_node: scheduling"]
        for n in (free, default):  # what run_node does with them: no priority asked for, nothing set
            assert apply_realtime(n) is False
        messages = {s.name: s.message for n in (free, default) for s in n.health.snapshot()}
        assert "free running" in messages["track_sim_node: scheduling"]     # the node's own reason is kept
        assert messages["track_stress_node: scheduling"] == "SCHED_OTHER"
        assert os.sched_getscheduler(0) == before
        for n in (paced, free, stress, default):
            n.destroy_node()
    finally:
        ctx.try_shutdown()


def _wait_policy(pid: int, want: tuple[int, int], timeout: float = 60.0) -> dict:
    import time

    deadline = time.monotonic() + timeout
    got: dict = {}
    while time.monotonic() < deadline:
        got = {}
        for tid in os.listdir(f"/proc/{pid}/task"):
            try:
                f = open(f"/proc/{pid}/task/{tid}/stat").read().rsplit(")", 1)[1].split()
            except OSError:
                continue
            got[tid] = (int(f[38]), int(f[37]))
        if len(got) > 3 and set(got.values()) == {want}:
            return got
        time.sleep(0.1)
    return got


@pytest.mark.dds
def test_the_stress_node_process_runs_at_the_priority_asked_for(config_dir):
    """track-stress-node alone (it waits for loads, using no CPU), with ``-p realtime_priority:=20``:
    every thread at SCHED_RR 20 where this machine permits it; else normal scheduling, and it
    says why in one line."""
    import signal

    permitted = _child("""
import json
from track_twin.runtime.priority import set_realtime
print(json.dumps({"why": set_realtime(1)}))
""")["why"] is None
    p = subprocess.Popen([sys.executable, "-m", "track_twin.nodes.stress_node", "--ros-args", "-p",
                          "realtime_priority:=20"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        want = (os.SCHED_RR, 20) if permitted else (os.SCHED_OTHER, 0)
        got = _wait_policy(p.pid, want)
        assert set(got.values()) == {want}, got
    finally:
        p.send_signal(signal.SIGINT)
        out = p.communicate(timeout=30)[0]
    assert p.returncode == 0, out
    if not permitted:
        assert "SCHED_RR priority 20 not permitted" in out
