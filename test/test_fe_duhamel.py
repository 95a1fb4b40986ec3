"""ModalFilter (exact first-order-hold recursion) and duhamel_simpson against closed-form SDOF
responses of q'' + 2 zeta w q' + w^2 q = p (issue 4, test 1), and gap handling."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import expm

from track_fe import ModalFilter, duhamel_simpson

W = 2 * np.pi * np.array([3.0, 7.5, 40.0])


def ramp_response(w, z, t):
    """Response from rest to p = t (unit slope), underdamped or undamped, t >= 0 (0 before)."""
    t = np.maximum(t, 0.0)
    wd = w * np.sqrt(1 - z * z)
    return np.where(t > 0, (t - 2 * z / w + np.exp(-z * w * t) * (2 * z / w * np.cos(wd * t)
                                                                 + (2 * z * z - 1) / wd * np.sin(wd * t))) / w**2, 0.0)


def step_response(w, z, t):
    wd = w * np.sqrt(1 - z * z)
    return (1 - np.exp(-z * w * t) * (np.cos(wd * t) + z * w / wd * np.sin(wd * t))) / w**2


def harmonic_response(w, z, Om, t):
    """Response from rest to p = sin(Om t)."""
    D = (w**2 - Om**2) ** 2 + (2 * z * w * Om) ** 2
    A, B = (w**2 - Om**2) / D, -2 * z * w * Om / D
    wd = w * np.sqrt(1 - z * z)
    C1 = -B
    C2 = (-A * Om + z * w * C1) / wd
    return A * np.sin(Om * t) + B * np.cos(Om * t) + np.exp(-z * w * t) * (C1 * np.cos(wd * t) + C2 * np.sin(wd * t))


def expm_reference(w, z, dt, P, q0=0.0, v0=0.0):
    """Independent reference: the exact linear-hold solution through the matrix exponential of the
    augmented system [q, q', p, p'] (van Loan), sample by sample."""
    Q = np.empty(len(P))
    x = np.array([q0, v0])
    p_prev = 0.0
    Ac = np.array([[0, 1, 0, 0], [-w * w, -2 * z * w, 1, 0], [0, 0, 0, 1], [0, 0, 0, 0]], dtype=float)
    E = expm(Ac * dt)
    for k, p in enumerate(P):
        s = E @ np.array([x[0], x[1], p_prev, (p - p_prev) / dt])
        x = s[:2]
        p_prev = p
        Q[k] = x[0]
    return Q


@pytest.mark.parametrize("zeta", [0.0, 0.02, 0.3])
def test_linear_forcing_matches_closed_form(zeta):
    dt, N = 1e-3, 3000
    t = np.arange(1, N + 1) * dt
    z = np.full(W.size, zeta)
    # constant samples: forcing ramps 0 -> 1 over the first interval, then holds
    exact = (ramp_response(W, z, t[:, None]) - ramp_response(W, z, t[:, None] - dt)) / dt
    Q = ModalFilter(W, z, dt).run(np.ones((N, W.size)))
    assert np.max(np.abs(Q - exact)) / np.max(np.abs(exact)) < 1e-9
    # true step: previous forcing already 1 at the start
    f = ModalFilter(W, z, dt)
    f.reset(p=np.ones(W.size))
    Q = f.run(np.ones((N, W.size)))
    exact = step_response(W, z, t[:, None])
    assert np.max(np.abs(Q - exact)) / np.max(np.abs(exact)) < 1e-9
    # ramp p = t
    Q = ModalFilter(W, z, dt).run(np.repeat(t[:, None], W.size, axis=1))
    exact = ramp_response(W, z, t[:, None])
    assert np.max(np.abs(Q - exact)) / np.max(np.abs(exact)) < 1e-9
    # random samples, linear between them: superposition of ramps at every slope change
    rng = np.random.default_rng(3)
    n = 400
    P = rng.normal(size=n)
    tt = np.arange(1, n + 1) * dt
    pad = np.concatenate(([0.0], P))
    slopes = np.diff(pad) / dt
    dslope = np.diff(np.concatenate(([0.0], slopes)))
    for wi in W:
        exact = sum(c * ramp_response(wi, zeta, tt - k * dt) for k, c in enumerate(dslope))
        Qi = ModalFilter(wi, zeta, dt).run(P[:, None])[:, 0]
        assert np.max(np.abs(Qi - exact)) / np.max(np.abs(exact)) < 1e-9


@pytest.mark.parametrize("zeta", [1.0, 2.5])
def test_critical_and_overdamped_against_matrix_exponential(zeta):
    dt = 2e-3
    rng = np.random.default_rng(5)
    P = np.cumsum(rng.normal(size=500))
    for w in W:
        Q = ModalFilter(w, zeta, dt).run(P[:, None])[:, 0]
        ref = expm_reference(w, zeta, dt, P)
        assert np.max(np.abs(Q - ref)) / np.max(np.abs(ref)) < 1e-9


@pytest.mark.parametrize("zeta", [0.0, 0.05])
def test_second_order_convergence_smooth_forcing(zeta):
    w, Om, T_end = 2 * np.pi * 10.0, 2 * np.pi * 3.0, 0.5
    # harmonic forcing
    errs = []
    for dt in (4e-3, 2e-3, 1e-3):
        t = np.arange(1, int(round(T_end / dt)) + 1) * dt
        Q = ModalFilter(w, zeta, dt).run(np.sin(Om * t)[:, None])[:, 0]
        errs.append(np.max(np.abs(Q - harmonic_response(w, zeta, Om, t))))
    rates = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(np.abs(rates - 2.0) < 0.2), rates
    # half-sine pulse of 0.1 s, then free vibration (closed form from the state at its end)
    Tp = 0.1
    Omp = np.pi / Tp
    wd = w * np.sqrt(1 - zeta**2)

    def half_sine(t):
        q = harmonic_response(w, zeta, Omp, np.minimum(t, Tp))
        h = 1e-7
        qT = harmonic_response(w, zeta, Omp, Tp)
        vT = (harmonic_response(w, zeta, Omp, Tp + h) - harmonic_response(w, zeta, Omp, Tp - h)) / (2 * h)
        s = np.maximum(t - Tp, 0.0)
        free = np.exp(-zeta * w * s) * (qT * np.cos(wd * s) + (vT + zeta * w * qT) / wd * np.sin(wd * s))
        return np.where(t <= Tp, q, free)

    errs = []
    for dt in (5e-3, 2.5e-3, 1.25e-3):
        t = np.arange(1, int(round(T_end / dt)) + 1) * dt
        p = np.where(t <= Tp + 1e-12, np.sin(Omp * t), 0.0)
        Q = ModalFilter(w, zeta, dt).run(p[:, None])[:, 0]
        errs.append(np.max(np.abs(Q - half_sine(t))))
    rates = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(np.abs(rates - 2.0) < 0.25), rates


def test_run_equals_repeated_step_exactly():
    rng = np.random.default_rng(7)
    omega = 2 * np.pi * rng.uniform(500, 4000, size=20)
    P = rng.normal(size=(300, 42, 20))
    Q1 = ModalFilter(omega, 0.01, 1e-3).run(P)
    f = ModalFilter(omega, 0.01, 1e-3)
    Q2 = np.stack([f.step(p) for p in P])
    assert np.array_equal(Q1, Q2)
    # and continuing a run with steps
    f3 = ModalFilter(omega, 0.01, 1e-3)
    f3.run(P[:100])
    Q3 = np.stack([f3.step(p) for p in P[100:]])
    assert np.array_equal(Q3, Q1[100:])


def test_duhamel_simpson_agrees_to_discretisation_error():
    w, zeta, Om, T_end = 2 * np.pi * 10.0, 0.02, 2 * np.pi * 3.0, 0.4
    diffs = []
    for dt in (2e-3, 1e-3):
        t = np.arange(1, int(round(T_end / dt)) + 1) * dt
        P = np.sin(Om * t)[:, None]
        Qf = ModalFilter(w, zeta, dt).run(P)[:, 0]
        Qs = duhamel_simpson(w, zeta, dt, P)[:, 0]
        exact = harmonic_response(w, zeta, Om, t)
        scale = np.max(np.abs(exact))
        assert np.max(np.abs(Qs - exact)) / scale < 2e-3
        diffs.append(np.max(np.abs(Qs - Qf)) / scale)
    assert diffs[1] < diffs[0] / 3.0           # the two converge onto each other (both O(dt^2))
    assert diffs[1] < 1e-3


def test_gap_is_exact_for_linear_forcing_and_state_stays_finite():
    omega = 2 * np.pi * np.array([600.0, 1400.0, 3500.0])
    dt = 1e-3
    t = np.arange(1, 201) * dt
    shape = np.array([1.0, -2.0, 0.5])
    P = np.outer(3.0 + 50.0 * t, shape)                    # linear in time, from p(0) = 3 shape
    full = ModalFilter(omega, 0.01, dt)
    full.reset(p=3.0 * shape)
    Qfull = full.run(P)
    gappy = ModalFilter(omega, 0.01, dt)
    gappy.reset(p=3.0 * shape)
    last, k, checked = -1, 0, 0                            # sample index of the previous call
    while k < len(t):
        n = 6 if k % 17 == 0 else 1                        # every 17th call: 5 samples lost
        k = min(last + n, len(t) - 1)
        q = gappy.advance(P[k], k - last)
        assert np.allclose(q, Qfull[k], rtol=1e-9, atol=1e-12 * np.abs(Qfull).max())
        checked += 1
        last, k = k, k + 1
    assert checked < len(t) - 20
    # nonlinear forcing across a gap: finite state, coefficients cached per interval
    f = ModalFilter(omega, 0.0, dt)
    for k in range(50):
        f.advance(np.sin(k) * np.ones(3), 1 + k % 7)
    assert np.all(np.isfinite(f.q)) and np.all(np.isfinite(f.v))
    assert len(f._coef_by_h) == 7


def test_bad_arguments():
    with pytest.raises(ValueError):
        ModalFilter([1.0, -1.0], 0.0, 1e-3).step([0.0, 0.0])
    with pytest.raises(ValueError):
        ModalFilter([1.0], 0.0, 0.0)
    f = ModalFilter([10.0], 0.0, 1e-3)
    with pytest.raises(ValueError):
        f.advance([1.0], 0)
