"""StressEstimator: static vs modal consistency (issue 4, test 4), superposition of load groups
(test 5), inertia relief against an independent supported solve, gaps, warm-up, columns."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.sparse.linalg as spla

from track_fe import LOAD_GROUPS, STRESS_COMPONENTS, LinkModel, StressEstimator
from track_fe.solid import stress_operator
from track_fe.synthetic import synthetic_instant


@pytest.fixture(scope="module")
def link(config_dir):
    return LinkModel.from_yaml(config_dir / "link_fe.yaml")


def comps(cols):
    return np.column_stack([cols[c] for c in STRESS_COMPONENTS])


@pytest.mark.parametrize("zeta", [0.0, None])
def test_slow_loads_give_static_stresses(link, zeta):
    """A load varying at 2 Hz (the first mode is ~700 Hz): dynamic = static within 1 % at the
    monitored elements. The plain mode-displacement sum of the same retained modes is far off."""
    dt, f_load = 1e-3, 2.0
    est = StressEstimator(link, dt=dt, zeta=zeta)
    n_mon = len(link.monitored_elements)
    psi = link.stress_shapes.reshape(link.n_modes, -1)
    dyn, sta, md = [], [], []
    for k in range(400):
        scale = 0.5 * (1 - math.cos(2 * math.pi * f_load * k * dt))
        inst = synthetic_instant(scale=scale, seed=11, kinematics=0.0)   # no rigid-body motion: nothing neglected
        dyn.append(comps(est.update(*inst, k)))
        sta.append(comps(est.static(*inst)))
        md.append((est.q[0] @ psi).reshape(-1, 6))
    dyn, sta, md = np.array(dyn), np.array(sta), np.array(md)
    # per monitored element: worst difference over time and links, relative to its peak stress
    for e in range(n_mon):
        d, s, m = dyn[:, e::n_mon], sta[:, e::n_mon], md[:, e::n_mon]
        peak = np.abs(s).max()
        assert np.abs(d - s).max() < 0.01 * peak
        md_err = np.abs(m - s).max() / peak
        assert md_err > 0.05
        print(f"\n{link.monitored_names[e]}: mode acceleration {np.abs(d - s).max() / peak:.2e}, "
              f"mode displacement ({link.n_modes} modes) {md_err:.2f} of the peak static stress")


def test_groups_superpose_to_the_total(link):
    """Every group in its own filter bank; their sum equals an estimator run on all loads together
    (a separate filter bank) to round-off. Inertia and gravity groups are zero (mean axes)."""
    tot = StressEstimator(link, dt=1e-3)
    grp = StressEstimator(link, dt=1e-3, groups=True)
    for k in range(60):
        inst = synthetic_instant(scale=1 + 0.3 * math.sin(0.7 * k), seed=k % 5)
        a = tot.update(*inst, k)
        g = grp.update(*inst, k, by_group=True)
        total = comps(a)
        summed = sum(comps(g[name]) for name in LOAD_GROUPS)
        scale = np.abs(total).max()
        assert np.abs(summed - total).max() < 1e-10 * scale
        assert np.abs(comps(g["total"]) - total).max() < 1e-10 * scale
        for name in ("inertia", "gravity"):
            assert np.abs(comps(g[name])).max() < 1e-9 * scale
        for name in ("roller", "ground", "sprocket", "joint", "centrifugal"):
            assert np.abs(comps(g[name])).max() > 0
        assert np.allclose(g["total"]["von_mises"], a["von_mises"], rtol=1e-9)
    with pytest.raises(ValueError):
        tot.update(*inst, 61, by_group=True)


def test_inertia_relief_equals_a_statically_determinate_support(link):
    """For a balanced load, the inertia-relief stresses (tables) equal a direct sparse solve with a
    3-2-1 support (no shift, no iteration: an independent path)."""
    est = StressEstimator(link, links=[20], dt=1e-3)
    inst = synthetic_instant(seed=3)
    est.update(*inst, 0)
    f = est.load_vector(20)
    s = link.solid
    R = link.rigid_modes
    M = s.M
    f = f - M @ (R @ np.linalg.solve(R.T @ M @ R, R.T @ f))        # balance it: a pure self-equilibrated load
    nodes = link.doflocs
    vert = s.basis.nodal_dofs[0]

    def nearest(p):
        return int(vert[np.argmin(np.linalg.norm(nodes[vert] - p, axis=1))])

    a, b, c = nearest((-0.1, -0.02, -0.2)), nearest((0.1, -0.02, -0.2)), nearest((0.0, -0.02, 0.2))
    held = [3 * a, 3 * a + 1, 3 * a + 2, 3 * b + 1, 3 * b + 2, 3 * c + 1]
    free = np.setdiff1d(np.arange(link.n_dofs), held)
    u = np.zeros(link.n_dofs)
    lu = spla.splu(s.K[free][:, free].tocsc(), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                   options=dict(SymmetricMode=True))
    u[free] = lu.solve(f[free])
    direct = link.monitored_stresses(u)
    # and the element averages, from an operator built here
    S = stress_operator(s.basis, np.array(link.monitored_elements), link.config.material.youngs_modulus,
                        link.config.material.poisson_ratio)
    assert np.allclose((S @ u).reshape(-1, 6), link.element_stresses(u)[list(link.monitored_elements)], rtol=1e-10,
                       atol=1e-10 * np.abs(direct).max())
    tables = (link.static_influence.reshape(link.n_dofs, -1).T @ f).reshape(-1, 6)
    assert np.abs(direct - tables).max() < 1e-7 * np.abs(direct).max()


def test_gaps_are_bridged_exactly_for_linear_forcing(link):
    """Stride 5 (500 Hz publishing of a 2500 Hz simulation), loads linear in time; a stream with
    lost messages gives the full stream's stresses at the samples it has."""
    dt, stride = 2e-3, 5
    full = StressEstimator(link, dt=dt, step_dt=dt / stride)
    gappy = StressEstimator(link, dt=dt, step_dt=dt / stride)
    lost = {7, 8, 9, 20, 31, 32}
    for k in range(40):
        inst = synthetic_instant(scale=1.0 + 25.0 * k * dt, seed=2)
        a = full.update(*inst, stride * k)
        if k in lost:
            continue
        b = gappy.update(*inst, stride * k)
        assert np.allclose(comps(b), comps(a), rtol=1e-9, atol=1e-9 * np.abs(comps(a)).max())
        if k in (10, 21, 33):
            assert b["gap"] == {10: 3, 21: 1, 33: 2}[k]
        else:
            assert b["gap"] == 0
    assert gappy.lost_samples == len(lost) and gappy.restarts == 0
    # the same step again: the previous answer, nothing advances
    again = gappy.update(*inst, stride * 39)
    assert gappy.duplicates == 1 and np.array_equal(comps(again), comps(b)) and gappy.restarts == 0
    # a step that goes back, or a gap longer than max_gap, restarts the filters (warm-up again)
    c = gappy.update(*inst, 0)
    assert gappy.restarts == 1 and c["warmup"]
    far = int(round(1.5 * gappy.max_gap / gappy.step_dt))
    gappy.update(*inst, far)
    assert gappy.restarts == 2 and gappy.samples == 1


def test_warmup_window_and_start_transient(link):
    dt = 1e-3
    est = StressEstimator(link, dt=dt)
    w1, zeta = link.omega[0], link.zeta
    cfg = link.config.estimator
    expect = math.ceil(max(cfg.warmup_periods * 2 * math.pi / w1, math.log(1 / cfg.warmup_decay) / (zeta * w1)) / dt)
    assert est.warmup_steps == expect
    assert StressEstimator(link, dt=dt, zeta=0.0).warmup_steps == math.ceil(cfg.warmup_periods * 2 * math.pi / w1 / dt)
    # a late start vs one started long before: the difference rings out at least as e^(-zeta w1 t)
    early, late = StressEstimator(link, links=[13, 30], dt=dt), StressEstimator(link, links=[13, 30], dt=dt)

    def inst(k):
        return synthetic_instant(scale=1 + 0.5 * math.sin(2 * math.pi * 350 * k * dt), seed=6)

    for k in range(-300, 0):
        early.update(*inst(k), k + 300)
    flags, amp = [], []
    for k in range(est.warmup_steps + 5):
        early.update(*inst(k), k + 300)
        flags.append(late.update(*inst(k), k)["warmup"])
        dq = early.q - late.q
        amp.append(np.sqrt(np.sum(dq**2 * link.omega**2)))          # free-vibration amplitude (energy norm)
    n = est.warmup_steps
    assert all(flags[:n]) and not any(flags[n:])
    assert amp[n] < 1.2 * cfg.warmup_decay * max(amp[:5])


def test_columns_static_and_fields(link):
    links = [13, 14, 40]
    est = StressEstimator(link, links=links, dt=1e-3)
    twin = StressEstimator(link, links=links, dt=1e-3)
    n_mon = len(link.monitored_elements)
    for k in range(5):
        inst = synthetic_instant(scale=1 + 0.1 * k, seed=8)
        cols = est.update(*inst, k)
        st = est.static(*inst, k)                    # must not disturb the filters
        assert np.array_equal(comps(twin.update(*inst, k)), comps(cols))
    assert cols["link_id"].dtype == np.uint16 and cols["element_id"].dtype == np.uint32
    assert list(cols["link_id"]) == [lk for lk in links for _ in range(n_mon)]
    assert list(cols["element_id"]) == list(link.monitored_elements) * len(links)
    for name in (*STRESS_COMPONENTS, "von_mises", "s1", "s2", "s3", "tau_max"):
        assert cols[name].dtype == np.float64 and cols[name].shape == (len(links) * n_mon,)
    assert st["quasi_static"] and not cols["quasi_static"] and cols["step"] == 4
    assert np.all(cols["s1"] >= cols["s2"]) and np.all(cols["s2"] >= cols["s3"])
    # the full displacement fields give the tabulated columns at the monitored elements
    for kind, ref in (("static", st), ("dynamic", cols)):
        field = est.field(14, kind)
        assert field.shape == (link.n_elements, 6)
        rows = comps(ref)[n_mon:2 * n_mon]
        got = link.monitored_stresses(est.displacement(14, kind))
        assert np.allclose(got, rows, rtol=1e-8, atol=1e-8 * np.abs(rows).max())
    est.reset()
    assert est.update(*inst, 100)["warmup"]
