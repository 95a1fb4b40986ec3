"""The estimator's compiled inner loop: a block of integration steps through every monitored
link's modal filters, in one call.

Per step k of the block and per monitored link (and load group, when groups are kept):

1. the loads of the step projected on the unit-load tables (:func:`track_fe.link_loads.accumulate_step`):
   modal forces p (first n_modes entries) and static stresses H^T f (the rest);
2. the exact first-order-hold recursion of each mode (:mod:`track_fe.duhamel`, coefficients of
   the step length, or of the sub-step's for the sub-steps of a step redone at a contact event
   (``divisions`` K > 1: dt / K); of the first interval's own length for step 0, or the static
   start q = p / omega^2, q' = 0 when the filters (re)start there);
3. the mode-acceleration stress sigma = H^T f + Psi^T (q - p / omega^2) at the monitored points,
   and its von Mises stress, whose maximum over the block is kept (the interval's peak), and the
   largest dynamic correction |vM(sigma) - vM(H^T f)| (the von Mises stress less that of the
   quasi-static stress of the same loads) with the step where it occurs.

The state is updated in place; the stress of the last step (per group) and the peak are returned
in the output arrays. Nothing here allocates per step.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba
import numpy as np

from track_fe.link_loads import accumulate_step
from track_sim._jit import leaf

__all__ = ["ModalState", "BlockOutput", "advance_block", "START_CONTINUE", "START_STATIC", "START_REST"]

START_CONTINUE, START_STATIC, START_REST = 0, 1, 2
"""How the block's first step is reached: the recursion from the previous state (with the first
interval's coefficients), a static start (q = p / omega^2, q' = 0), or from rest (q = q' = p = 0,
then the first interval)."""


class ModalState(NamedTuple):
    """Filter bank state and constants, flat over (group, link, mode)."""

    c_first: np.ndarray     # (8, G L m) recursion coefficients of the block's first interval
    c_step: np.ndarray      # (8, G L m) coefficients of one integration step
    c_sub: np.ndarray       # (8, G L m) coefficients of one sub-step of the block's redone steps (dt / K)
    w2: np.ndarray          # (m,) omega^2
    psi: np.ndarray         # (m, 6 n_mon) stress shapes
    q: np.ndarray           # (G, L, m) modal coordinates
    v: np.ndarray           # (G, L, m) their rates
    p: np.ndarray           # (G, L, m) modal forces of the last step (the start of the next interval)


class BlockOutput(NamedTuple):
    acc: np.ndarray         # (G, L, W) work array: the projected loads of a step
    sig: np.ndarray         # (G, L, 6 n_mon) stress of the block's last step (Pa)
    peak: np.ndarray        # (L, n_mon) largest von Mises stress of the block (Pa)
    dyn: np.ndarray         # (L, n_mon) largest |vM(sigma) - vM(quasi-static sigma)| of the block (Pa)
    dyn_k: np.ndarray       # (L, n_mon) the step of the block where it occurs


@leaf
def _von_mises(s, j):
    sx, sy, sz, txy, tyz, tzx = s[j], s[j + 1], s[j + 2], s[j + 3], s[j + 4], s[j + 5]
    return math.sqrt(0.5 * ((sx - sy) ** 2 + (sy - sz) ** 2 + (sz - sx) ** 2) + 3.0 * (txy * txy + tyz * tyz
                                                                                     + tzx * tzx))


@leaf
def _filter_step(F, acc, c, start):
    """Advance every (group, link, mode) to the modal forces in acc over one interval."""
    G, L, m = F.q.shape
    for g in range(G):
        for li in range(L):
            for j in range(m):
                pn = acc[g, li, j]
                i = (g * L + li) * m + j
                if start == START_STATIC:
                    F.q[g, li, j], F.v[g, li, j] = pn / F.w2[j], 0.0
                else:
                    q0, v0, p0 = F.q[g, li, j], F.v[g, li, j], F.p[g, li, j]
                    if start == START_REST:
                        q0 = v0 = p0 = 0.0
                    F.q[g, li, j] = c[0, i] * q0 + c[1, i] * v0 + c[2, i] * p0 + c[3, i] * pn
                    F.v[g, li, j] = c[4, i] * q0 + c[5, i] * v0 + c[6, i] * p0 + c[7, i] * pn
                F.p[g, li, j] = pn


@leaf
def _stress(F, out, total, qs, qd, k):
    """sigma per group into out.sig; von Mises of their sum into the peak, the dynamic correction
    against their quasi-static part. (Inner loops run over contiguous rows, so the compiler
    vectorises them; q - p / omega^2 once per link and mode.)"""
    G, L, m = F.q.shape
    ns = out.sig.shape[2]
    for li in range(L):
        total[:] = 0.0
        qs[:] = 0.0
        for g in range(G):
            q, p, sig, acc = F.q[g, li], F.p[g, li], out.sig[g, li], out.acc[g, li]
            for j in range(m):
                qd[j] = q[j] - p[j] / F.w2[j]
            for a in range(ns):
                sig[a] = acc[m + a]
            for j in range(m):
                row = F.psi[j]
                d = qd[j]
                for a in range(ns):
                    sig[a] += d * row[a]
            for a in range(ns):
                total[a] += sig[a]
                qs[a] += acc[m + a]
        for e in range(ns // 6):
            vm = _von_mises(total, 6 * e)
            if vm > out.peak[li, e]:
                out.peak[li, e] = vm
            d = abs(vm - _von_mises(qs, 6 * e))
            if d > out.dyn[li, e]:
                out.dyn[li, e] = d
                out.dyn_k[li, e] = k


@numba.njit(cache=True)
def advance_block(T, B, F, out, chain_of, link_of, gravity, per_group, start):
    """Advance the filters through every step of block B (see module doc). Returns an unknown
    contact partner id (then nothing was advanced past that step), or 0."""
    total = np.empty(out.sig.shape[2])
    qs = np.empty(out.sig.shape[2])
    cs = np.empty((out.sig.shape[1], 2))
    qd = np.empty(F.q.shape[2])
    out.peak[:, :] = 0.0
    out.dyn[:, :] = 0.0
    out.dyn_k[:, :] = 0
    for k in range(B.kin.shape[0]):
        out.acc[:, :, :] = 0.0
        bad = accumulate_step(out.acc, per_group, False, T, B, k, chain_of, link_of, gravity, cs)
        if bad:
            return bad
        if k == 0:
            _filter_step(F, out.acc, F.c_first, start)
        elif B.divisions[k] > 1:
            _filter_step(F, out.acc, F.c_sub, START_CONTINUE)
        else:
            _filter_step(F, out.acc, F.c_step, START_CONTINUE)
        _stress(F, out, total, qs, qd, k)
    return 0
