"""Structured solve of ``S = Cq M^-1 Cq^T``: block diagonal of independent banded SPD groups.

For the vehicle, S splits exactly into the chain-pin block (84 rows; no joint joins a link to a
wheel) and the chassis/wheel block (20 wheel-pin rows + the sprocket driver). The chain block is
cyclic block-tridiagonal; with the pins ordered 0, 41, 1, 40, ... (:func:`track_sim.model.interleaved`)
it is a band of half width 5, so the Cholesky factorisation is O(n). The chassis block (all rows
share the chassis) is dense, 21 x 21.

Storage: ``band[r, d] = S[r, r - d]`` for ``d = 0 .. bw`` (lower band, row-major), each group
``(start, end, bw)`` over rows ``start .. end-1``. The factorisation overwrites ``band`` with L.
"""

from __future__ import annotations

import math

from numba import njit


@njit(cache=True)
def assemble(g, ent_row, body_ptr, body_ent, W, band):
    """Fill ``band`` with the lower band of ``S = Cq W Cq^T`` (W = diagonal inverse mass)."""
    band[:, :] = 0.0
    nb = body_ptr.shape[0] - 1
    for b in range(nb):
        w0, w1, w2 = W[b, 0], W[b, 1], W[b, 2]
        for a in range(body_ptr[b], body_ptr[b + 1]):
            e1 = body_ent[a]
            r1 = ent_row[e1]
            h0, h1, h2 = w0 * g[e1, 0], w1 * g[e1, 1], w2 * g[e1, 2]
            for c in range(body_ptr[b], body_ptr[b + 1]):
                e2 = body_ent[c]
                r2 = ent_row[e2]
                if r2 <= r1:
                    band[r1, r1 - r2] += h0 * g[e2, 0] + h1 * g[e2, 1] + h2 * g[e2, 2]


@njit(cache=True)
def factor(band, groups):
    """In-place banded Cholesky of every group. Returns the first row whose pivot is not positive
    (singular or redundant constraints), or -1 when all are fine."""
    for gi in range(groups.shape[0]):
        s, e, bw = groups[gi, 0], groups[gi, 1], groups[gi, 2]
        for j in range(s, e):
            acc = band[j, 0]
            k0 = max(s, j - bw)
            for k in range(k0, j):
                acc -= band[j, j - k] * band[j, j - k]
            if not acc > 0.0:
                return j
            ljj = math.sqrt(acc)
            band[j, 0] = ljj
            for i in range(j + 1, min(e, j + bw + 1)):
                acc = band[i, i - j]
                for k in range(max(s, i - bw), j):
                    acc -= band[i, i - k] * band[j, j - k]
                band[i, i - j] = acc / ljj
    return -1


@njit(cache=True)
def solve(band, groups, x):
    """Solve ``S y = x`` in place with the factor from :func:`factor`."""
    for gi in range(groups.shape[0]):
        s, e, bw = groups[gi, 0], groups[gi, 1], groups[gi, 2]
        for i in range(s, e):  # L y = x
            acc = x[i]
            for k in range(max(s, i - bw), i):
                acc -= band[i, i - k] * x[k]
            x[i] = acc / band[i, 0]
        for i in range(e - 1, s - 1, -1):  # L^T z = y
            acc = x[i]
            for k in range(i + 1, min(e, i + bw + 1)):
                acc -= band[k, k - i] * x[k]
            x[i] = acc / band[i, 0]
