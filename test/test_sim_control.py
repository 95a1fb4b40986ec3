"""Running the simulator: resumable runs, commanded sprocket speed with bounded acceleration,
reset to the settled state, state copy/restore (what the ROS sim node uses)."""

from __future__ import annotations

import numpy as np
import pytest

from track_sim import Simulator, Vehicle


@pytest.fixture(scope="module")
def veh(config_dir):
    return Vehicle.from_yaml(config_dir / "vehicle.yaml")


@pytest.fixture(scope="module")
def settled(veh):
    sim = Simulator(veh)
    sim.settle()
    return sim.state_copy()


def test_run_is_resumable(veh):
    a, b = Simulator(veh), Simulator(veh)
    a.settle()
    b.settle()
    snaps_a = list(a.run(0.3, every=10)) + list(a.run(0.3, every=10))
    snaps_b = list(b.run(0.6, every=10))
    assert [s.step for s in snaps_a] == [s.step for s in snaps_b] == list(range(10, 1501, 10))
    assert snaps_a[-1].t == pytest.approx(0.6) and a.step == b.step == 1500
    for sa, sb in zip(snaps_a, snaps_b, strict=True):
        assert sa.t == sb.t
        for k in sa.bodies:
            np.testing.assert_array_equal(sa.bodies[k], sb.bodies[k])
        for k in sa.joints:
            np.testing.assert_array_equal(sa.joints[k], sb.joints[k])
    # a run whose length is not a multiple of `every` still continues on the global step grid
    c = Simulator(veh)
    c.settle()
    steps = [s.step for s in c.run(0.0102, every=10)] + [s.step for s in c.run(0.0102, every=10)]
    assert steps == [10, 20, 30, 40, 50] and c.step == 52  # 2 x round(0.0102 / 4e-4) steps


def test_settle_flag_and_settle_report(veh):
    sim = Simulator(veh)
    assert not sim.settled
    first = next(iter(sim.run(0.04, every=10, settle=True)))
    assert sim.settled and first.step == 10 and first.t == pytest.approx(0.004)
    rep = sim.settle_report
    assert set(rep) >= {"ground_force_ratio", "pretension", "span_tensions", "roller_loads", "pin_gaps"}


def test_commanded_speed_is_followed_with_bounded_acceleration(veh, settled):
    sim = Simulator(veh)
    sim.restore(settled)
    amax = veh.cfg.drive.max_acceleration
    dt = sim.dt
    sim.set_sprocket_speed(2.0)
    assert sim.sprocket_speed_command == 2.0 and sim.sprocket_speed == 0.0
    rec = [(s.t, s.sprocket_speed, s.bodies["vx"][1], s.sprocket_speed_command) for s in sim.run(2.5, every=5)]
    t, w, vx, cmd = map(np.array, zip(*rec, strict=True))
    rate = np.diff(w) / np.diff(t)
    assert np.all(np.abs(rate) <= amax * (1 + 1e-9))
    assert np.all(cmd == 2.0)
    t_reach = 2.0 / amax
    assert w[t < t_reach - 5 * dt].max() < 2.0
    assert np.all(w[t > t_reach + 5 * dt] == pytest.approx(2.0, abs=1e-12))
    # the chassis follows: forward speed near omega x pitch radius once the drive is steady
    late = t > t_reach + 1.0
    ratio = vx[late].mean() / (2.0 * veh.pitch_radius)
    assert 0.95 < ratio < 1.0
    # a new command while running: down to 0.5 rad/s at the same bound, then reverse
    sim.set_sprocket_speed(0.5)
    w2 = np.array([s.sprocket_speed for s in sim.run(1.0, every=5)])
    assert np.all(np.diff(w2) <= 0.0) and np.all(np.abs(np.diff(w2)) <= amax * 5 * dt * (1 + 1e-9))
    assert w2[-1] == pytest.approx(0.5)
    sim.set_sprocket_speed(-0.5)
    w3 = np.array([s.sprocket_speed for s in sim.run(1.0, every=5)])
    assert w3[-1] == pytest.approx(-0.5)
    assert sim.skip_count == 0


def test_reset_returns_to_the_settled_state_and_replays_identically(veh):
    sim = Simulator(veh)
    sim.settle()
    ref = sim.snapshot()
    first = [s for s in sim.run(0.4, every=100)]
    sim.set_sprocket_speed(3.0)
    list(sim.run(0.2, every=100))
    sim.reset()
    assert sim.t == 0.0 and sim.step == 0 and sim.skip_count == 0
    assert sim.sprocket_speed_command == veh.cfg.drive.sprocket_speed  # back on the configured profile
    again = sim.snapshot()
    for k in ref.bodies:
        np.testing.assert_array_equal(again.bodies[k], ref.bodies[k])
    second = [s for s in sim.run(0.4, every=100)]
    for a, b in zip(first, second, strict=True):
        assert a.step == b.step
        np.testing.assert_array_equal(a.bodies["x"], b.bodies["x"])
        np.testing.assert_array_equal(a.contacts["fy"], b.contacts["fy"])


def test_state_copy_and_restore(veh, settled):
    sim = Simulator(veh)
    sim.restore(settled)
    list(sim.run(0.2, every=50))
    mid = sim.state_copy()
    a = [s.bodies["y"].copy() for s in sim.run(0.2, every=50)]
    sim.restore(mid)
    b = [s.bodies["y"].copy() for s in sim.run(0.2, every=50)]
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x, y)
