"""The launcher's start-up (issue 17, points 3 and 9).

* A second twin on the same DDS domain and namespace is refused at start-up:
``track-twin up`` A runs and records; ``track-twin up`` B, started beside it on the same domain and
in the same (root) namespace, exits 2 with one line naming the running twin before it records or
publishes anything (no bag B), and A's bag holds each simulation step once (nothing of B mixed in).
Twins in different namespaces both run: ``test_namespaces.test_two_twins_on_one_domain_do_not_cross_talk``.
* SIGTERM while ``up`` starts (its stress node started, nothing matched yet) stops it cleanly: exit 0,
  "stop requested during start-up", no traceback, no "discovery timeout", no bag line.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest
from helpers.procs import Proc

from track_core.contract import EXIT_CONFIG, Topics
from track_twin.bag import BagReader

pytestmark = [pytest.mark.dds, pytest.mark.slow]

CLI = ["-m", "track_twin.cli"]


def wait_output(p: Proc, text: str, timeout: float) -> None:
    deadline = time.monotonic() + timeout
    while text not in p.output():
        assert p.alive(), p.output()[-3000:]
        assert time.monotonic() < deadline, f"no {text!r} in {timeout} s:\n{p.output()[-3000:]}"
        time.sleep(0.1)


def test_a_second_twin_in_the_same_namespace_is_refused_in_one_line(tmp_path):
    bag_a, bag_b = tmp_path / "a", tmp_path / "b"
    with Proc(*CLI, "up", "--duration", "0", "--record", str(bag_a), "--real-time-factor", "0.5", "--quiet") as a:
        # A past its start-up (simulating): stopped earlier, A rightly exits 5 with an empty bag (seen
        # in a fresh clone, where B was refused before A's cold-cache simulation node had resumed)
        wait_output(a, "resuming it", 300)
        b = subprocess.run([sys.executable, *CLI, "up", "--duration", "1", "--record", str(bag_b), "--quiet"],
                           capture_output=True, text=True, timeout=300, env=os.environ)
        assert b.returncode == EXIT_CONFIG, b.stdout[-2000:] + b.stderr[-2000:]
        lines = [x for x in b.stderr.splitlines() if x.strip()]
        assert len(lines) == 1 and lines[0].startswith("track-twin up: another twin is running in namespace /"), lines
        assert "track_sim_node" in lines[0] and f"ROS_DOMAIN_ID {os.environ['ROS_DOMAIN_ID']}" in lines[0]
        assert "started sim" not in b.stdout and "started record" not in b.stdout and "bag:" not in b.stdout
        assert not bag_b.exists()
        assert a.alive(), a.output()[-3000:]
        assert a.stop() == 0, a.output()[-3000:]
    steps = [int(m.step) for _, _, m in BagReader(bag_a).decoded([Topics.BODY_STATES])]
    assert len(steps) > 10 and len(set(steps)) == len(steps) and steps == sorted(steps)


def test_two_twins_started_together_in_one_namespace_one_is_refused(tmp_path):
    """Both ``up`` start within a second, so neither hears the other's simulation in its peer
    check (the simulations start later): the launchers' claims on /diagnostics decide, the later
    one is refused in one line before it records anything, the earlier one runs to its end."""
    procs = {k: Proc(*CLI, "up", "--duration", "0.4", "--record", str(tmp_path / k), "--quiet") for k in "ab"}
    try:
        codes = {k: p.wait(600) for k, p in procs.items()}
        outs = {k: p.output() for k, p in procs.items()}
    finally:
        for p in procs.values():
            p.__exit__(None, None, None)
    assert sorted(codes.values()) == [0, EXIT_CONFIG], (codes, outs)
    loser = next(k for k, c in codes.items() if c == EXIT_CONFIG)
    winner = "b" if loser == "a" else "a"
    lines = [x for x in outs[loser].splitlines() if x.startswith("track-twin up:")]
    assert len(lines) == 1 and "another twin is running in namespace /" in lines[0], outs[loser][-2000:]
    assert "its launcher, run " in lines[0] and "s before this one" in lines[0], lines
    assert "started sim" not in outs[loser] and "started record" not in outs[loser]
    assert not (tmp_path / loser).exists()
    steps = [int(m.step) for _, _, m in BagReader(tmp_path / winner).decoded([Topics.BODY_STATES])]
    assert steps and steps == sorted(set(steps)), outs[winner][-2000:]


def test_sigterm_during_up_start_up_stops_it_cleanly(tmp_path):
    bag = tmp_path / "bag"
    with Proc(*CLI, "up", "--duration", "5", "--record", str(bag)) as up:
        wait_output(up, "started stress", 300)
        assert up.stop(signal.SIGTERM, timeout=60) == 0, up.output()[-3000:]
        out = up.output()
    assert "stop requested during start-up" in out, out[-3000:]
    assert "Traceback" not in out and "discovery timeout" not in out and "started sim" not in out, out[-3000:]


def test_a_recorded_run_without_a_single_state_does_not_exit_0(tmp_path):
    """Stopped after its recorder started and before the simulation published (the launcher is
    still waiting for the nodes to match): the bag is finalised, but holds no step, so the run is
    no success (exit 5, one line saying so)."""
    from track_core.contract import EXIT_NODE_FAILED

    bag = tmp_path / "bag"
    with Proc(*CLI, "up", "--duration", "5", "--record", str(bag)) as up:
        wait_output(up, "started record", 300)
        assert up.stop(signal.SIGTERM, timeout=60) == EXIT_NODE_FAILED, up.output()[-3000:]
        out = up.output()
    assert "started sim" not in out and "Traceback" not in out, out[-3000:]
    assert f"track-twin up: no simulation state was recorded: {bag} holds none" in out, out[-3000:]
    assert not BagReader(bag).topics.get(Topics.BODY_STATES) or not list(BagReader(bag).messages([Topics.BODY_STATES]))
