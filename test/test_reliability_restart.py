"""Issue 8, point 5: a stress node joining a running simulation, and ``--restart on-failure``.

1. Late joiner: the sim node runs alone for over a second of sim time; a stress node started then
   joins mid-stream. Its filters start from rest at the first complete instant it receives (every
   output equals a fresh StressEstimator's fed the same instants from there: no state from before),
   and exactly its first ``StressEstimator.warmup_steps`` outputs (50 = 0.1 s with the shipped
   link_fe.yaml) carry ``warmup: true``; joining is not reported as a fault.
2. ``track-twin up --restart on-failure --record``: the stress node is SIGKILLed while the suite
   runs; the launcher restarts it, the run goes on to its end and the launcher exits 6 (completed
   after restarting). The bag holds every published instant; the stresses run without a hole up to
   the kill and from the restart to the last instant, and each stretch starts with exactly
   ``warmup_steps`` warm-up samples (the restarted node subscribes only once the recorder matched
   its output, so none of its samples is missing from the bag).
3. The same for a SIGKILLed recorder: restarted into ``<bag>.restart1`` (it cannot reopen the
   unfinalised bag of the one that died); ``track-twin bag repair`` recovers the first bag; exit 6.
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import threading

import numpy as np
import pytest
import rclpy
from helpers.procs import Proc, reference_estimator, spin_until, values_of

from track_core.contract import Topics
from track_twin.bag import BagReader
from track_twin.bag.cdr import header_step
from track_twin.suite_config import publish_sampling
from track_twin.topics import STATE_TOPICS, message_class, qos_profile, topic

pytestmark = [pytest.mark.dds, pytest.mark.slow]

RATE, EVERY = publish_sampling()
RESTART_RTF = 0.5  # the restart tests' pace: a restart under load takes seconds of the run
STRESS_FIELDS = ("von_mises", "sxx", "syy", "sxy", "s1", "s3", "tau_max")


@pytest.fixture
def node():
    rclpy.init()
    n = rclpy.create_node("reliability_restart")
    yield n
    n.destroy_node()
    rclpy.shutdown()


def test_late_joiner_starts_from_rest_and_flags_its_warmup(node):

    ref = reference_estimator()
    warmup = ref.warmup_steps
    # documented: 0.1 s with the shipped link_fe.yaml (estimator.warmup_*), at the shipped publish rate
    assert warmup == round(0.1 * RATE)
    watched = (*STATE_TOPICS, Topics.LINK_LOADS)
    raw: dict[str, dict[int, bytes]] = {t: {} for t in watched}
    for t in watched:
        qos = qos_profile(t)
        qos.depth = 20000  # this process may lag under load: keep every sample until taken
        node.create_subscription(message_class(topic(t).type_name), t,
                                 lambda b, t=t: raw[t].__setitem__(header_step(b), b), qos, raw=True)
    out = []
    node.create_subscription(message_class("track_msgs/msg/LinkStress"), "/track/link_stress", out.append,
                             qos_profile("/track/link_stress"))
    diag = {}
    node.create_subscription(message_class("diagnostic_msgs/msg/DiagnosticArray"), "/diagnostics",
                             lambda m: diag.update({s.name: s for s in m.status}), qos_profile("/diagnostics"))
    with Proc("-m", "track_twin.nodes.sim_node", "--ros-args", "-p", "markers_rate_hz:=0.0") as sim:
        spin_until(node, lambda: raw[STATE_TOPICS[0]] and max(raw[STATE_TOPICS[0]]) > 2500, 120,
                   "1 s of simulation before the stress node starts", (sim,))
        step_at_start = max(raw[STATE_TOPICS[0]])
        # --wait-subscribers 1: it subscribes to the states only once this test receives its output,
        # so the test sees its very first sample
        with Proc("-m", "track_twin.nodes.stress_node", "--wait-subscribers", "1") as stress:
            spin_until(node, lambda: len(out) >= warmup + 150, 120, "stresses of the late joiner", (sim, stress))
            spin_until(node, lambda: "track_stress_node: filter" in diag and int(values_of(
                diag["track_stress_node: filter"]).get("samples_since_start", 0)) > warmup, 30,
                "the stress node's filter status", (sim, stress))
            # the loads of every output step (they may reach this process after the output did)
            n_out = len(out)
            spin_until(node, lambda: all(int(m.step) in raw[Topics.LINK_LOADS] for m in out[:n_out]), 30,
                       "the link loads of every output", (sim, stress))
    del out[n_out:]
    steps = [int(m.step) for m in out]
    assert steps[0] > step_at_start, "the stress node saw the stream only from when it joined"
    assert all(b - a == EVERY for a, b in zip(steps, steps[1:])), "no instant lost after joining"
    flags = [bool(m.warmup) for m in out]
    assert flags == [True] * warmup + [False] * (len(out) - warmup), flags[: warmup + 5]
    assert values_of(diag["track_stress_node: filter"])["warmup_steps"] == str(warmup)
    faults = [n for n in diag if n.startswith("track_stress_node: fault")]
    assert not faults, {n: diag[n].message for n in faults}
    # from rest at its first instant: a fresh estimator fed the same instants gives the same stresses
    from track_msgs.msg import LinkLoads

    from track_twin.flat_cdr import decode, plan_of

    worst = scale = 0.0
    for m in out:
        cols = decode(raw[Topics.LINK_LOADS][int(m.step)], plan_of(LinkLoads))[2]
        want = ref.update_block(cols, int(m.step))
        a = np.stack([want[f] for f in STRESS_FIELDS])
        b = np.stack([np.asarray(getattr(m, f)) for f in STRESS_FIELDS])
        scale, worst = max(scale, np.abs(a).max()), max(worst, np.abs(a - b).max())
    assert worst <= 1e-9 * scale, (worst, scale)


def test_restart_on_failure_restarts_a_killed_stress_node_and_says_so(node, tmp_path):
    bag = tmp_path / "bag"
    # paced at half real time: 20 s of wall for the restart to land in (a two-worker test run on a
    # cold clone took 15 s to bring the new stress node up, after the 10 s run had ended)
    p = subprocess.Popen([sys.executable, "-m", "track_twin.cli", "up", "--duration", "10", "--record", str(bag),
                          "--restart", "on-failure", "--quiet", "--real-time-factor", str(RESTART_RTF)],
                         stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    lines: list[str] = []
    started = threading.Event()

    def pump():
        for line in p.stdout:
            lines.append(line)
            if "starting the simulation" in line:
                started.set()

    threading.Thread(target=pump, daemon=True).start()
    try:
        seen = []
        sub = node.create_subscription(message_class("track_msgs/msg/LinkStress"), "/track/link_stress",
                                       seen.append, qos_profile("/track/link_stress"))
        spin_until(node, lambda: started.is_set() or p.poll() is not None, 120, "the suite to start")
        spin_until(node, lambda: len(seen) > 100 or p.poll() is not None, 120, "stresses flowing")
        assert p.poll() is None, "".join(lines)
        pid = next(int(m.group(1)) for m in (re.search(r"started stress \(pid (\d+)\)", x) for x in lines) if m)
        node.destroy_subscription(sub)  # the stresses are checked in the bag; spare the CPU
        os.kill(pid, signal.SIGKILL)
        p.wait(timeout=180)
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    out = "".join(lines)
    assert p.returncode == 6, out
    assert "stress node killed by SIGKILL" in out and "restarting stress (1/3)" in out, out
    assert len(re.findall(r"started stress \(pid \d+\)", out)) == 2, out
    assert "track-twin up:" not in out, out  # 6 is a completed run: no failure line

    ref = reference_estimator()
    r = BagReader(bag, strict=True)
    assert r.finalised and not r.problems
    body = sorted(header_step(m.raw) for m in r.messages(["/track/body_states"]))
    assert body[0] == EVERY and all(b - a == EVERY for a, b in zip(body, body[1:])), "a hole in the recorded states"
    assert body[-1] == 10.0 / 4e-4, body[-1]  # the run went on to its end
    stress = sorted((int(m.step), bool(m.warmup)) for _, _, m in r.decoded(["/track/link_stress"]))
    steps = [s for s, _ in stress]
    assert steps[-1] == body[-1], (f"the stresses end at step {steps[-1]}, the states at {body[-1]}: the restarted "
                                   f"stress node never answered (up after the run ended?)\n{out}")
    holes = [(a, b) for a, b in zip(steps, steps[1:]) if b - a != EVERY]
    assert holes, "no outage in the stresses: the kill did not happen?"
    outage = max(holes, key=lambda h: h[1] - h[0])
    assert steps[0] == body[0] and steps[-1] == body[-1], "stresses from the first to the last instant"
    # Any other hole (a CPU-starved node losing samples: the machine is shared) must have been seen
    # and reported by the stress node as lost samples; normally there is none.
    others = sum((b - a) // 5 - 1 for a, b in holes if (a, b) != outage)
    if others:
        outputs = [st for _, _, m in r.decoded(["/diagnostics"]) for st in m.status
                   if st.name == "track_stress_node: output"]
        assert others <= int(values_of(outputs[-1])["lost_samples"]), (holes[:10], values_of(outputs[-1]))
    cut = steps.index(outage[1])
    for stretch in (stress[:cut], stress[cut:]):
        flags = [w for _, w in stretch]
        assert flags[: ref.warmup_steps] == [True] * ref.warmup_steps, "warm-up at each (re)start"
        assert not any(flags[ref.warmup_steps:]), "warm-up only at the start of a stretch"


def test_restart_on_failure_restarts_a_killed_recorder_into_a_continuation_bag(node, tmp_path):
    """A restarted recorder cannot reopen the bag its predecessor left: it continues in
    ``<bag>.restart1``; the first bag is repaired by ``track-twin bag repair``; together they hold
    the run except the outage."""
    bag = tmp_path / "bag"
    p = subprocess.Popen([sys.executable, "-m", "track_twin.cli", "up", "--duration", "8", "--record", str(bag),
                          "--restart", "on-failure", "--quiet", "--real-time-factor", str(RESTART_RTF)],
                         stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    lines: list[str] = []
    threading.Thread(target=lambda: lines.extend(p.stdout), daemon=True).start()
    try:
        seen = []
        sub = node.create_subscription(message_class("track_msgs/msg/BodyStates"), "/track/body_states",
                                       seen.append, qos_profile("/track/body_states"), raw=True)
        spin_until(node, lambda: len(seen) > RATE or p.poll() is not None, 120, "the suite running for 1 s")
        node.destroy_subscription(sub)
        assert p.poll() is None, "".join(lines)
        pid = next(int(m.group(1)) for m in (re.search(r"started record \(pid (\d+)\)", x) for x in lines) if m)
        os.kill(pid, signal.SIGKILL)
        p.wait(timeout=180)
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    out = "".join(lines)
    cont = tmp_path / "bag.restart1"
    assert p.returncode == 6, out
    assert "record node killed by SIGKILL" in out and f"the recorder continues in {cont}" in out, out
    assert f"bag after recorder restart 1: {cont}" in out, out
    second = BagReader(cont, strict=True)
    assert second.finalised and not second.problems
    r = subprocess.run([sys.executable, "-m", "track_twin.cli", "bag", "repair", str(bag)], capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr
    first = BagReader(bag, strict=True)
    assert first.finalised
    a = sorted(header_step(m.raw) for m in first.messages(["/track/body_states"]))
    b = sorted(header_step(m.raw) for m in second.messages(["/track/body_states"]))
    assert a[0] == EVERY and b[-1] == 8.0 / 4e-4, (a[:1], b[-1:])   # from the first to the last instant
    assert a[-1] < b[0], "the continuation starts after the first bag ends"
    holes = [(i, x, y) for i, (x, y) in enumerate(zip(b, b[1:])) if y - x != EVERY]
    assert not holes, f"the continuation has no hole: (index, step, next step) {holes[:5]} of {len(b)} steps"
    # outage (restart + rediscovery + the lost open chunk) of a few seconds: 6 s of sim time, 12 s of wall
    assert (b[0] - a[-1]) * 4e-4 < 6.0, (b[0] - a[-1]) * 4e-4
