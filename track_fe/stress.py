"""Stress measures from the six components (sxx, syy, szz, sxy, syz, szx), vectorised.

All functions take arrays whose last axis has the six components in that order (Pa) and return
Pa. Principal stresses are the eigenvalues of the symmetric tensor, ordered s1 >= s2 >= s3, by
the closed-form (trigonometric) solution of the characteristic cubic (numba): exact for the
degenerate cases (uniaxial, hydrostatic), within ~1e-9 of the tensor's norm otherwise.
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
    for n in range(s.shape[0]):
        a, b, c, d, e, f = s[n, 0], s[n, 1], s[n, 2], s[n, 3], s[n, 4], s[n, 5]   # xx yy zz xy yz zx
        q = (a + b + c) / 3.0
        p1 = d * d + e * e + f * f
        p2 = (a - q) ** 2 + (b - q) ** 2 + (c - q) ** 2 + 2.0 * p1
        if p2 <= 0.0:
            out[n, 0] = out[n, 1] = out[n, 2] = q
            continue
        p = math.sqrt(p2 / 6.0)
        A, B, C = (a - q) / p, (b - q) / p, (c - q) / p
        D, E, F = d / p, e / p, f / p
        r = 0.5 * (A * (B * C - E * E) - D * (D * C - E * F) + F * (D * E - B * F))
        r = min(1.0, max(-1.0, r))
        phi = math.acos(r) / 3.0
        e1 = q + 2.0 * p * math.cos(phi)
        e3 = q + 2.0 * p * math.cos(phi + 2.0 * math.pi / 3.0)
        out[n, 0] = e1
        out[n, 1] = 3.0 * q - e1 - e3
        out[n, 2] = e3


def principal(s: np.ndarray) -> np.ndarray:
    """(..., 3) principal stresses s1 >= s2 >= s3 of components (..., 6)."""
    s = np.asarray(s, dtype=float)
    flat = np.ascontiguousarray(s.reshape(-1, 6))
    out = np.empty((flat.shape[0], 3))
    _principal(flat, out)
    return out.reshape(s.shape[:-1] + (3,))


def tau_max(p: np.ndarray) -> np.ndarray:
    """Maximum shear stress (s1 - s3)/2 from principal stresses (..., 3)."""
    return 0.5 * (p[..., 0] - p[..., 2])


def measures(s: np.ndarray) -> dict[str, np.ndarray]:
    """von_mises, s1, s2, s3, tau_max of components (..., 6)."""
    p = principal(s)
    return {"von_mises": von_mises(s), "s1": np.ascontiguousarray(p[..., 0]), "s2": np.ascontiguousarray(p[..., 1]),
            "s3": np.ascontiguousarray(p[..., 2]), "tau_max": tau_max(p)}
