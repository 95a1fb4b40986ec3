"""Event sub-stepping (track_sim.events): the kernel's redo of a step at a contact event against the
same redo done step by step from Python with the plain kernel (saved state, a step, the criterion
in numpy, restore, K sub-steps), and the estimator's per-row intervals against feeding every row as
its own step of the right length."""

from __future__ import annotations

import numpy as np
import pytest

from track_fe import LinkModel, StressEstimator
from track_fe.link_loads import step_of_rows
from track_sim import Simulator, Vehicle
from track_sim import dynamics as dyn
from track_sim.model import P_KINK, P_ONSET, P_SUBSTEPS
from track_sim.system import step_record

K, KINK = 8, 500.0


@pytest.fixture(scope="module")
def driving(config_dir):
    """A simulator of the default vehicle driving at speed, its state then (counters of redone
    steps at 0) and the config's event settings (each test sets its own and puts them back)."""
    sim = Simulator(Vehicle.from_yaml(config_dir / "vehicle.yaml"))
    sim.settle()
    sim.advance(int(round(4.0 / sim.dt)))
    sim.system.ints[dyn.I_REDONE] = 0
    par = sim.system.model_arrays.par
    yield sim, sim.state_copy()
    cfg = sim.vehicle.cfg.simulation
    assert (par[P_SUBSTEPS], par[P_KINK], par[P_ONSET]) == (cfg.event_substeps, cfg.event_kink, cfg.event_onset_force)


def _set_events(sim, k: float, kink: float, onset: float = 0.0) -> None:
    par = sim.system.model_arrays.par
    par[P_SUBSTEPS], par[P_KINK], par[P_ONSET] = k, kink, onset


def _config_events(sim) -> None:
    cfg = sim.vehicle.cfg.simulation
    _set_events(sim, cfg.event_substeps, cfg.event_kink, cfg.event_onset_force)


def _codes(s) -> np.ndarray:
    n = int(s.ncont[0])
    return np.sort(s.ci[:n, 0] * 4096 + s.ci[:n, 1])


def _contacts(s) -> dict:
    """Each contact by its identity (link, partner, kind, tooth space or grouser): its normal force."""
    n = int(s.ncont[0])
    return {tuple(int(x) for x in s.ci[c, :4]): float(s.cf[c, 12]) for c in range(n)}


def _forceful(before: dict, after: dict, onset: float) -> bool:
    """A contact started with more than ``onset`` N after the step, or ended with more before it."""
    return any(f > onset for key, f in after.items() if key not in before) or \
        any(f > onset for key, f in before.items() if key not in after)


def _forces(s, rec) -> np.ndarray:
    """Per link the contact-force sum and the front-pin force (x, y) now, (n_links, 4)."""
    m = s.model
    n = int(s.ncont[0])
    out = np.zeros((m.links.size, 4))
    li = s.ci[:n, 0] - m.links[0]
    np.add.at(out[:, 0], li, s.cf[:n, 10])
    np.add.at(out[:, 1], li, s.cf[:n, 11])
    rows = m.jrow[rec.front_joint]
    out[:, 2], out[:, 3] = -s.lam[rows], -s.lam[rows + 1]
    return out


def _python_redo(sim, start, n_steps, onset=0.0):
    """The method written out with the plain kernel: returns the per-row link records, the rows'
    divisions and the number of redone steps."""
    s = sim.system
    _set_events(sim, 1.0, 0.0)
    sim.restore(start)
    dt = s.dt
    rec1, reck = step_record(s.model, 1), step_record(s.model, K)
    rows, divs, hist, redone = [], [], [], 0
    for _ in range(n_steps):
        saved, step0, t0, codes0, contacts0 = s.state_copy(), s.step, s.t, _codes(s), _contacts(s)
        rec1.count[0] = 0
        s.advance(1, rec1)
        cur = _forces(s, rec1)
        change = not np.array_equal(_codes(s), codes0)
        if change and onset > 0:
            change = _forceful(contacts0, _contacts(s), onset)
        if len(hist) == 2:
            change = change or float(np.abs(cur - 2 * hist[1] + hist[0]).max()) > KINK
        if change:
            s.restore(saved)
            s.flts[dyn.F_DT] = dt / K
            reck.count[0] = 0
            s.advance(K, reck)
            s.flts[dyn.F_DT], s.flts[dyn.F_T], s.ints[dyn.I_STEP] = dt, t0 + dt, step0 + 1
            rows.append(reck.links[:K].copy())
            divs += [K] * K
            cur = _forces(s, reck)
            redone += 1
        else:
            rows.append(rec1.links[:1].copy())
            divs.append(1)
        hist = [*hist[-1:], cur]
    return np.concatenate(rows), np.array(divs), redone


@pytest.mark.parametrize("onset", [0.0, KINK])
def test_kernel_redoes_the_steps_a_python_redo_does(driving, onset):
    """onset 0: every change of the contact set is an event; 500 N: only a contact that starts or
    ends with more normal force than that (simulation.event_onset_force)."""
    sim, start = driving
    s = sim.system
    n_steps = 500
    try:
        ref_rows, ref_div, ref_redone = _python_redo(sim, start, n_steps, onset)
        q_ref, v_ref, work_ref = s.q.copy(), s.v.copy(), s.work.copy()
        assert 5 <= ref_redone < n_steps // 2          # the window holds events, and not only events
        _set_events(sim, K, KINK, onset)
        sim.restore(start)
        s.ints[dyn.I_HIST] = 0                       # the history starts here, as in the Python loop
        rec = step_record(s.model, n_steps * K)
        s.advance(n_steps, rec)
        k = int(rec.count[0])
        assert int(s.ints[dyn.I_REDONE]) == ref_redone
        assert s.step == start["ints"][dyn.I_STEP] + n_steps
        assert s.t == pytest.approx(start["flts"][dyn.F_T] + n_steps * s.dt, abs=1e-12)
        np.testing.assert_array_equal(rec.divisions[:k], ref_div)
        np.testing.assert_allclose(rec.links[:k], ref_rows, rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(s.q, q_ref, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(s.v, v_ref, rtol=1e-12, atol=1e-10)
        np.testing.assert_allclose(s.work, work_ref, rtol=1e-10, atol=1e-9)
    finally:
        _config_events(sim)


def _von_mises(s: np.ndarray) -> np.ndarray:
    sx, sy, sz, txy, tyz, tzx = np.moveaxis(s, -1, 0)
    return np.sqrt(0.5 * ((sx - sy) ** 2 + (sy - sz) ** 2 + (sz - sx) ** 2) + 3 * (txy**2 + tyz**2 + tzx**2))


def test_rows_of_a_redone_step_reach_the_filters_at_their_own_interval(driving, config_dir):
    """A block with sub-steps into the product estimator (step_dt = dt, per-row divisions) equals
    the same rows fed one by one to an estimator whose unit step is dt / K. Its dynamic correction
    (the largest |vM(sigma) - vM(H^T f)| of the block and the step where it occurs: the convergence
    study's D) is the one written out from each row's stress and modal state: sigma - H^T f =
    Psi^T (q - p / omega^2), the mode-acceleration split."""
    sim, start = driving
    _set_events(sim, K, KINK)
    try:
        sim.restore(start)
        blocks = []
        for snap in sim.run(0.2, every=10, record=True):
            blocks.append((snap.loads, snap.step))
    finally:
        _config_events(sim)
    divs = np.concatenate([b["divisions"] for b, _ in blocks])
    assert (divs == K).any() and (divs == 1).any()
    link = LinkModel.from_yaml(config_dir / "link_fe.yaml")
    dt = sim.dt
    block_est = StressEstimator(link, links=[13, 30], dt=10 * dt, step_dt=dt)
    row_est = StressEstimator(link, links=[13, 30], dt=10 * dt, step_dt=dt / K)
    fine = (blocks[0][1] - 10) * K                # the fine-grid index of the instant before the first block
    psi, w2 = link.stress_shapes, link.omega**2                                  # (m, n_mon, 6), (m,)
    comps = ("sxx", "syy", "szz", "sxy", "syz", "szx")
    n_dyn = 0
    for loads, step in blocks:
        out = block_est.update_block(loads, step)
        d_block, d_step = block_est.dynamic_correction
        n, row_step = step_of_rows(loads["divisions"])
        assert n == 10 and row_step[-1] == 9
        per_row = []
        nl = loads["link_id"].size
        ends = np.asarray(loads["contact_end"])
        for r, d in enumerate(np.asarray(loads["divisions"], dtype=int)):
            lo = 0 if r == 0 else int(ends[r - 1])
            one = {"n_steps": 1, "dt": dt / K, "link_id": loads["link_id"], "contact_end": np.array([ends[r] - lo]),
                   **{k: np.asarray(loads[k])[r * nl:(r + 1) * nl] for k in
                      ("theta", "omega", "ax", "ay", "alpha", "pin_fx", "pin_fy", "pin_torque")},
                   **{k: np.asarray(loads[k])[lo:ends[r]] for k in
                      ("contact_link_id", "contact_partner_id", "px", "py", "fx", "fy")}}
            fine += K // d
            ref = row_est.update_block(one, fine)
            sig = np.stack([ref[c] for c in comps], axis=-1).reshape(2, -1, 6)         # (links, n_mon, 6)
            dyn = np.einsum("lj,jes->les", row_est.q[0] - row_est.p[0] / w2, psi)
            per_row.append(np.abs(_von_mises(sig) - _von_mises(sig - dyn)))
        np.testing.assert_allclose(out["von_mises"], ref["von_mises"], rtol=1e-9, atol=1.0)
        per_row = np.array(per_row)                                               # (rows, links, n_mon)
        np.testing.assert_allclose(d_block, per_row.max(axis=0), rtol=1e-7, atol=1e-3)
        np.testing.assert_array_equal(d_step, row_step[per_row.argmax(axis=0)] + step - n + 1)
        n_dyn += int((d_block > 1e3).sum())
    assert n_dyn > 0                                          # dynamic corrections above 1 kPa were compared
    assert block_est.restarts == row_est.restarts == 0 and block_est.lost_samples == 0


def test_a_sub_stepped_run_is_recorded_and_read_back(tmp_path):
    """``simulate`` with event sub-stepping on: the bag's LinkLoads carry the sub-steps (read with
    rosbags, a reader nobody here wrote), and the report's per-step pass over them reproduces the
    bag's live-path stresses (the stress estimator of ``simulate``) at every sample."""
    import subprocess
    import sys

    from rosbags.highlevel import AnyReader

    from track_twin.report.envelope import scenario_summary

    scen = tmp_path / "events.yaml"
    scen.write_text(
        "description: {value: events, unit: '-', source: 'assumed: test'}\n"
        "vehicle:\n  simulation:\n"
        f"    event_substeps: {{value: {K}, unit: '-', source: 'assumed: test'}}\n"
        f"    event_kink: {{value: {KINK}, unit: N, source: 'assumed: test'}}\n")
    bag = tmp_path / "bag"
    r = subprocess.run([sys.executable, "-m", "track_twin.cli", "simulate", "--scenario", str(scen), "--duration",
                        "1.5", "--out", str(bag), "--quiet"], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    rows = steps = redone = 0
    with AnyReader([bag]) as reader:
        conns = [c for c in reader.connections if c.topic == "/track/link_loads"]
        for conn, _, raw in reader.messages(connections=conns):
            m = reader.deserialize(raw, conn.msgtype)
            div = np.asarray(m.divisions)
            assert div.size == m.n_steps and m.theta.size == m.n_steps * m.link_id.size
            n, _ = step_of_rows(div)
            rows, steps, redone = rows + int(m.n_steps), steps + n, redone + int((div == K).sum()) // K
    assert redone >= 5 and rows == steps + redone * (K - 1)
    summary = scenario_summary("events", bag)
    assert summary.steps == steps
    assert summary.consistency < 1e-6
    # the per-step pass with every row: the sub-steps' instants besides the step grid, whose rows
    # are the grid pass's to the bit; a sub-step j of K of step s ends at s - 1 + (j + 1) / K
    from track_core.contract import STATE_TOPICS
    from track_fe import LinkModel
    from track_fe.steps import StepPass
    from track_twin.report.data import LOADS_TOPIC, read_bag

    data = read_bag(bag, topics=(*STATE_TOPICS, LOADS_TOPIC))
    link = LinkModel.from_yaml()
    cfg = Vehicle.from_yaml(bag.parent / "bag.scenario" / "vehicle.yaml").cfg
    links = np.arange(13, 55)
    args = (link, links, float(data.loads[0]["dt"]), cfg.simulation.gravity, 13)
    grid = StepPass(*args).run(data.loads, data.step)
    every = StepPass(*args, rows=True).run(data.loads, data.step)
    assert grid.step.size == steps and every.step.size == rows
    on_grid = np.isin(every.step, grid.step)
    assert on_grid.sum() == steps and np.array_equal(every.vm_dynamic[on_grid], grid.vm_dynamic)
    sub = every.step[~on_grid]
    frac = (sub - np.floor(sub)) * K
    assert sub.size == redone * (K - 1) and np.allclose(frac, np.round(frac)) and (np.diff(every.step) > 0).all()
