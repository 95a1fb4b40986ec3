"""The nodes as thin shells over rclpy-free logic.

Without DDS: the pacer (pace, bounded catch-up, slips), the simulation loop (a reset before the
first sample, commands, monotonic stream across a reset), burst detection and the fault hold of
the stress pipeline. With DDS: the simulation and stress nodes composed in one process on one
executor, and a clean SIGTERM of each node run alone (exit 0, no traceback).
"""

from __future__ import annotations

import signal

import pytest
from helpers.procs import Proc, spin_until

from track_twin.runtime.health import OK, WARN, FaultHold, HealthStatus
from track_twin.runtime.pacing import CATCH_UP, MAX_LAG, Pacer, RateMeter
from track_twin.runtime.stress_loop import BurstDetector


class FakeClock:
    def __init__(self, t: float = 100.0):
        self.t = t

    def __call__(self) -> float:
        return self.t

    def sleep(self, s: float) -> None:
        self.t += s


# ---- pacing --------------------------------------------------------------------------------------
def test_pacer_follows_the_wall_clock_at_the_requested_factor():
    clock = FakeClock()
    p = Pacer(rtf=2.0, period=0.04, clock=clock)
    p.anchor(0.0)
    for k in range(1, 51):
        clock.sleep(0.001)                       # computing an interval takes 1 ms
        clock.sleep(p.delay(0.04 * k))
        p.released()
    assert clock.t - 100.0 == pytest.approx(50 * 0.04 / 2.0, abs=1e-9)
    assert p.slips == 0


def test_pacer_catches_up_a_short_stall_at_most_catch_up_times_the_pace():
    clock = FakeClock()
    p = Pacer(rtf=1.0, period=0.04, clock=clock)
    p.anchor(0.0)
    clock.sleep(0.2)                             # a 200 ms stall (< MAX_LAG) before the first interval
    gaps = []
    for k in range(1, 20):
        before = clock.t
        clock.sleep(p.delay(0.04 * k))
        p.released()
        gaps.append(clock.t - before)
    # released no faster than CATCH_UP x the pace while behind, then on the wall clock again
    assert min(gaps[1:]) >= 0.04 / CATCH_UP - 1e-12
    assert clock.t == pytest.approx(100.0 + 19 * 0.04, abs=1e-9)
    assert p.slips == 0


def test_pacer_reanchors_instead_of_bursting_after_a_long_stall():
    clock = FakeClock()
    p = Pacer(rtf=1.0, period=0.04, clock=clock)
    p.anchor(0.0)
    clock.sleep(MAX_LAG + 0.5)
    assert p.delay(0.04) == 0.0 and p.slips == 1
    p.released()
    assert p.delay(0.08) == pytest.approx(0.04)   # paced from the new anchor, not a burst
    assert Pacer(rtf=0.0, period=0.04, clock=clock).delay(1e6) == 0.0   # free running


def test_rate_meter_reports_once_a_window_is_complete():
    clock = FakeClock()
    m = RateMeter(window=1.0, clock=clock)
    m.start(0.0)
    clock.sleep(0.5)
    assert m.update(0.5) is None
    clock.sleep(0.5)
    assert m.update(2.0) == pytest.approx(2.0)


# ---- stress pipeline parts -------------------------------------------------------------------------
def test_burst_detector_reports_once_per_burst():
    b = BurstDetector(nominal_rate=250.0)
    t, starts = 0, []

    def run(n, dt_ns):
        nonlocal t
        for _ in range(n):
            t += dt_ns
            starts.append(b.add(t))

    run(100, 4_000_000)                                    # nominal: nothing
    run(100, 400_000)                                      # 10x nominal for 0.04 s: a burst
    run(1, 200_000_000)                                    # the publisher stalls 0.2 s inside it
    run(100, 400_000)                                      # and goes on at 10x: the same burst
    assert len([r for r in starts if r is not None]) == 1 and b.active
    run(100, 4_000_000)                                    # back to nominal for 0.4 s: still held
    assert b.active
    run(100, 4_000_000)                                    # 0.8 s of nominal: the burst ended
    rates = [r for r in starts if r is not None]
    assert len(rates) == 1 and rates[0] > 3 * 250.0
    assert not b.active and b.peak > 3 * 250.0
    run(100, 400_000)                                      # a new burst is a second one
    assert len([r for r in starts if r is not None]) == 2


def test_fault_hold_returns_to_ok_after_the_hold_and_keeps_the_count():
    clock = FakeClock()
    h = HealthStatus("n")
    hold = FaultHold(h, 10.0, clock=clock)
    hold.fault("gap", "1 sample lost")
    hold.fault("gap", "1 sample lost")
    status = {s.name: s for s in h.snapshot()}["n: fault gap"]
    assert status.level == WARN and "(gap x2)" in status.message
    clock.sleep(5.0)
    hold.release()
    assert {s.name: s for s in h.snapshot()}["n: fault gap"].level == WARN
    clock.sleep(6.0)
    hold.release(ongoing=frozenset({"gap"}))               # still going on: held
    assert {s.name: s for s in h.snapshot()}["n: fault gap"].level == WARN
    hold.release()
    status = {s.name: s for s in h.snapshot()}["n: fault gap"]
    assert status.level == OK and "2 in total" in status.message and h.faults["gap"] == 2


# ---- the simulation loop (real simulator, no DDS) -----------------------------------------------
@pytest.fixture(scope="module")
def simulator(config_dir):
    from track_sim import Simulator, Vehicle

    return Simulator(Vehicle.from_yaml(config_dir / "vehicle.yaml"))


def test_reset_before_the_first_sample_and_a_monotonic_stream_across_a_reset(simulator):
    from track_twin.runtime.sim_loop import SimRunner

    published = []
    health = HealthStatus("sim")
    runner = SimRunner(simulator, every=10, duration=0.2, rtf=0.0, health=health,
                       publish=lambda t, step, snap: published.append((t, step, snap.step)))
    runner.reset()                                         # before anything was published: no crash
    assert runner.command(float("nan")) is not None and runner.command(1.0) is None
    assert runner.run() == 0 and health.worst() == OK
    first = [s for _, s, _ in published]
    assert first == list(range(10, 10 * (len(first) + 1), 10)) and len(first) == 50

    published.clear()
    runner2 = SimRunner(simulator, every=10, duration=0.2, rtf=0.0, health=health,
                        publish=lambda t, step, snap: (published.append((t, step, snap.step)),
                                                       len(published) == 5 and runner2.reset()))
    assert runner2.run() == 0
    steps = [s for _, s, _ in published]
    sim_steps = [s for _, _, s in published]
    assert all(b - a == 10 for a, b in zip(steps, steps[1:]))   # the stream goes on ...
    assert sim_steps[5] == 10                                   # ... while the simulator restarted
    assert len(steps) == 50 and runner2.resets == 1             # --duration counts published sim time


def test_a_reset_while_paused_is_applied_and_the_sim_stays_paused(simulator):
    import threading
    import time

    from track_twin.runtime.sim_loop import SimRunner

    published = []
    health = HealthStatus("sim")

    def publish(t, step, snap):
        published.append((step, snap.step))
        if len(published) == 3:
            runner.pause()
            runner.reset()

    runner = SimRunner(simulator, every=10, duration=0.1, rtf=0.0, health=health, publish=publish)
    th = threading.Thread(target=runner.run)
    th.start()
    deadline = time.monotonic() + 60
    while runner.resets == 0 and time.monotonic() < deadline:
        time.sleep(0.01)
    assert runner.resets == 1 and runner.paused, "the reset was applied while paused, the sim stayed paused"
    n = len(published)
    time.sleep(0.3)
    assert len(published) == n                                  # nothing published while paused
    runner.resume()
    th.join(60)
    steps = [s for s, _ in published]
    assert all(b - a == 10 for a, b in zip(steps, steps[1:])) and len(steps) == 25
    assert published[3][1] == 10                                # resumed from the settled state
    assert "reset" in {s.name.split(": ")[-1] for s in health.snapshot()}


# ---- composition and shutdown over DDS ----------------------------------------------------------
@pytest.mark.dds
@pytest.mark.slow
def test_sim_and_stress_nodes_composed_in_one_process(config_dir):
    """Both nodes and a listener in one process, one context, one executor: every published
    instant gets its LinkStress."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter

    from track_twin.nodes.sim_node import SimNode
    from track_twin.nodes.stress_node import StressNode
    from track_twin.suite_config import load_suite_params
    from track_twin.topics import message_class, qos_profile

    cfg, _ = load_suite_params(config_dir / "suite.yaml")
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    try:
        listener = rclpy.create_node("composition_listener", context=ctx)
        got = []
        listener.create_subscription(message_class("track_msgs/msg/LinkStress"), "/track/link_stress",
                                     lambda m: got.append(m.step), qos_profile("/track/link_stress"))
        sim = SimNode(cfg, wait_subscribers=1, context=ctx,
                      parameter_overrides=[Parameter("real_time_factor", Parameter.Type.DOUBLE, 0.0),
                                           Parameter("duration", Parameter.Type.DOUBLE, 0.4),
                                           Parameter("markers_rate_hz", Parameter.Type.DOUBLE, 0.0)])
        stress = StressNode(cfg, wait_subscribers=1, context=ctx)
        ex = SingleThreadedExecutor(context=ctx)
        for n in (listener, sim, stress):
            ex.add_node(n)
        stress.start()
        sim.start()
        n_expected = round(0.4 * cfg.sim_node.publish_rate_hz)
        ok = False
        for _ in range(20000):
            ex.spin_once(timeout_sec=0.01)
            if sim.done and len(got) >= n_expected:
                ok = True
                break
        sim.stop()
        stress.stop()
        assert ok, (sim.done, len(got), n_expected)
        assert got == sorted(got) and len(set(got)) == n_expected and sim.exit_code == 0
        for n in (listener, sim, stress):
            n.destroy_node()
    finally:
        ctx.try_shutdown()


@pytest.mark.dds
@pytest.mark.slow
@pytest.mark.parametrize("module", ["track_twin.nodes.sim_node", "track_twin.nodes.stress_node"])
def test_sigterm_stops_a_node_cleanly(module):
    """SIGTERM while the node runs (the sim node mid-stream): exit 0, nothing on stderr that looks
    like a traceback."""
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray

    from track_twin.topics import qos_profile

    rclpy.init()
    node = rclpy.create_node("sigterm_watch")
    seen = []
    node.create_subscription(DiagnosticArray, "/diagnostics", lambda m: seen.extend(s.message for s in m.status),
                             qos_profile("/diagnostics"))
    try:
        with Proc("-m", module, "--ros-args", "-p", "duration:=0.0") as p:
            want = "running" if module.endswith("sim_node") else "waiting for link loads"
            spin_until(node, lambda: want in seen, 180.0, f"{module} {want}", (p,))
            rc = p.stop(signal.SIGTERM, timeout=30.0)
            out = p.output()
        assert rc == 0, out[-3000:]
        assert "Traceback" not in out and "Error" not in out, out[-3000:]
    finally:
        node.destroy_node()
        rclpy.shutdown()
