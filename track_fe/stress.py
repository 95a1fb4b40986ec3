"""Stress measures from the six components (sxx, syy, szz, sxy, syz, szx), vectorised.

All functions take arrays whose last axis has the six components in that order (Pa) and return
Pa. Principal stresses are the eigenvalues of the symmetric tensor, ordered s1 >= s2 >= s3, by
cyclic Jacobi rotations (numba; accurate to round-off also for repeated principal stresses,
where the closed-form cubic loses half the digits).
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = ["von_mises", "tensor", "principal", "tau_max", "measures"]


def von_mises(s: np.ndarray) -> np.ndarray:
    """sqrt(((sx-sy)^2 + (sy-sz)^2 + (sz-sx)^2)/2 + 3 (txy^2 + tyz^2 + tzx^2)) (the paper's eq. 29)."""
    s = np.asarray(s, dtype=float)
    sx, sy, sz, txy, tyz, tzx = np.moveaxis(s, -1, 0)
    return np.sqrt(0.5 * ((sx - sy) ** 2 + (sy - sz) ** 2 + (sz - sx) ** 2) + 3.0 * (txy**2 + tyz**2 + tzx**2))


def tensor(s: np.ndarray) -> np.ndarray:
    """(..., 3, 3) symmetric tensors from (..., 6) components."""
    s = np.asarray(s, dtype=float)
    sx, sy, sz, txy, tyz, tzx = np.moveaxis(s, -1, 0)
    return np.stack([np.stack([sx, txy, tzx], -1), np.stack([txy, sy, tyz], -1), np.stack([tzx, tyz, sz], -1)], -2)


@numba.njit(cache=True)
def _principal(s: np.ndarray, out: np.ndarray) -> None:
    """Eigenvalues of symmetric 3x3 tensors by cyclic Jacobi rotations (full accuracy also for
    repeated principal stresses), sorted descending."""
    for n in range(s.shape[0]):
        a = np.empty((3, 3))
        a[0, 0], a[1, 1], a[2, 2] = s[n, 0], s[n, 1], s[n, 2]
        a[0, 1] = a[1, 0] = s[n, 3]
        a[1, 2] = a[2, 1] = s[n, 4]
        a[2, 0] = a[0, 2] = s[n, 5]
        scale = abs(a[0, 0]) + abs(a[1, 1]) + abs(a[2, 2]) + abs(a[0, 1]) + abs(a[1, 2]) + abs(a[2, 0])
        for _sweep in range(50):
            off = abs(a[0, 1]) + abs(a[1, 2]) + abs(a[0, 2])
            if off <= 1e-300 or off <= 1e-17 * scale:
                break
            for p, q in ((0, 1), (1, 2), (0, 2)):
                apq = a[p, q]
                if apq == 0.0:
                    continue
                theta = (a[q, q] - a[p, p]) / (2.0 * apq)
                t = (1.0 if theta >= 0.0 else -1.0) / (abs(theta) + math.sqrt(theta * theta + 1.0))
                c = 1.0 / math.sqrt(t * t + 1.0)
                sn = t * c
                for k in range(3):            # A <- J^T A J, rotation in the (p, q) plane
                    akp, akq = a[k, p], a[k, q]
                    a[k, p] = c * akp - sn * akq
                    a[k, q] = sn * akp + c * akq
                for k in range(3):
                    apk, aqk = a[p, k], a[q, k]
                    a[p, k] = c * apk - sn * aqk
                    a[q, k] = sn * apk + c * aqk
        e0, e1, e2 = a[0, 0], a[1, 1], a[2, 2]
        if e0 < e1:
            e0, e1 = e1, e0
        if e1 < e2:
            e1, e2 = e2, e1
        if e0 < e1:
            e0, e1 = e1, e0
        out[n, 0], out[n, 1], out[n, 2] = e0, e1, e2


def principal(s: np.ndarray) -> np.ndarray:
    """(..., 3) principal stresses s1 >= s2 >= s3 of components (..., 6)."""
    s = np.asarray(s, dtype=float)
    flat = np.ascontiguousarray(s.reshape(-1, 6))
    out = np.empty((flat.shape[0], 3))
    _principal(flat, out)
    return out.reshape(s.shape[:-1] + (3,))


@numba.njit(cache=True)
def _measures(s: np.ndarray, out: np.ndarray) -> None:
    """out (5, n): von Mises, s1, s2, s3, tau_max of s (n, 6)."""
    p = np.empty((s.shape[0], 3))
    _principal(s, p)
    for n in range(s.shape[0]):
        sx, sy, sz, txy, tyz, tzx = s[n, 0], s[n, 1], s[n, 2], s[n, 3], s[n, 4], s[n, 5]
        out[0, n] = math.sqrt(0.5 * ((sx - sy) ** 2 + (sy - sz) ** 2 + (sz - sx) ** 2)
                              + 3.0 * (txy * txy + tyz * tyz + tzx * tzx))
        out[1, n], out[2, n], out[3, n] = p[n, 0], p[n, 1], p[n, 2]
        out[4, n] = 0.5 * (p[n, 0] - p[n, 2])


def tau_max(p: np.ndarray) -> np.ndarray:
    """Maximum shear stress (s1 - s3)/2 from principal stresses (..., 3)."""
    return 0.5 * (p[..., 0] - p[..., 2])


def measures(s: np.ndarray) -> dict[str, np.ndarray]:
    """von_mises, s1, s2, s3, tau_max of components (..., 6); each a new contiguous array."""
    s = np.asarray(s, dtype=float)
    flat = np.ascontiguousarray(s.reshape(-1, 6))
    out = np.empty((5, flat.shape[0]))
    _measures(flat, out)
    shape = s.shape[:-1]
    return {k: out[i].reshape(shape) for i, k in enumerate(("von_mises", "s1", "s2", "s3", "tau_max"))}
