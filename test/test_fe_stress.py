"""von Mises, principal stresses and tau_max against hand-computed tensors."""

from __future__ import annotations

import numpy as np

from track_fe.stress import measures, principal, tensor, von_mises


def test_hand_computed_states():
    cases = [  # (sxx, syy, szz, sxy, syz, szx) -> (von Mises, s1, s2, s3)
        ((100.0, 0, 0, 0, 0, 0), (100.0, 100.0, 0.0, 0.0)),                     # uniaxial tension
        ((0, -80.0, 0, 0, 0, 0), (80.0, 0.0, 0.0, -80.0)),                      # uniaxial compression
        ((0, 0, 0, 50.0, 0, 0), (np.sqrt(3) * 50, 50.0, 0.0, -50.0)),          # pure shear
        ((-30.0, -30.0, -30.0, 0, 0, 0), (0.0, -30.0, -30.0, -30.0)),          # hydrostatic
        ((120.0, 40.0, 0, 0, 0, 0), (np.sqrt(120**2 - 120 * 40 + 40**2), 120.0, 40.0, 0.0)),   # biaxial
        ((50.0, 10.0, 0, 30.0, 0, 0), None),                                    # plane stress with shear
    ]
    for comps, expect in cases:
        m = measures(np.array(comps))
        if expect is None:     # Mohr's circle: centre 30, radius sqrt(20^2 + 30^2)
            r = np.hypot(20.0, 30.0)
            expect = (np.sqrt((30 + r) ** 2 - (30 + r) * (30 - r) + (30 - r) ** 2), 30 + r, 30 - r, 0.0)
            expect = (expect[0], max(expect[1:]), sorted(expect[1:])[1], min(expect[1:]))
        vm, s1, s2, s3 = expect
        assert np.isclose(m["von_mises"], vm, rtol=1e-12, atol=1e-12)
        assert np.allclose([m["s1"], m["s2"], m["s3"]], [s1, s2, s3], rtol=1e-12, atol=1e-9)
        assert np.isclose(m["tau_max"], (s1 - s3) / 2, rtol=1e-12, atol=1e-9)


def test_rotated_tensor_with_known_eigenvalues():
    lam = np.array([3.0, 1.0, -2.0]) * 1e8
    a, b = 0.7, -0.4
    Rz = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
    Rx = np.array([[1, 0, 0], [0, np.cos(b), -np.sin(b)], [0, np.sin(b), np.cos(b)]])
    Q = Rz @ Rx
    T = Q @ np.diag(lam) @ Q.T
    comps = np.array([T[0, 0], T[1, 1], T[2, 2], T[0, 1], T[1, 2], T[2, 0]])
    assert np.allclose(tensor(comps), T)
    assert np.allclose(principal(comps), lam, rtol=1e-12, atol=1e-4)
    # von Mises is invariant: sqrt(((l1-l2)^2 + (l2-l3)^2 + (l3-l1)^2) / 2)
    vm = np.sqrt(((lam[0] - lam[1]) ** 2 + (lam[1] - lam[2]) ** 2 + (lam[2] - lam[0]) ** 2) / 2)
    assert np.isclose(von_mises(comps), vm, rtol=1e-12)


def test_vectorised_against_lapack():
    rng = np.random.default_rng(9)
    s = rng.normal(size=(5, 7, 6)) * 1e8
    p = principal(s)
    ref = np.linalg.eigvalsh(tensor(s))[..., ::-1]
    assert p.shape == (5, 7, 3)
    assert np.max(np.abs(p - ref)) < 1e-9 * np.abs(s).max()
    assert np.all(p[..., 0] >= p[..., 1]) and np.all(p[..., 1] >= p[..., 2])
