"""Contact events: which integration steps are redone as sub-steps (compiled with numba).

The modal filters of the link FE are forced linearly between the simulation's instants. Where a
link's loads change course inside a step (a contact starts or ends, a contact force turns), the
straight line between the two instants misses what the link's modes see: the dynamic correction
then depends on dt (``bench/bench_convergence.py --sampling --events``). With
``simulation.event_substeps`` K > 1 the kernel (:func:`track_sim.dynamics.advance`) saves the state
before each step, integrates the step at dt and, when :func:`redo` says so, throws it away and
integrates it again as K sub-steps of dt / K from the saved state; every sub-step is recorded for
the stress estimator. A step is redone when, after it,

* the set of contact pairs (link, partner, with multiplicity) differs from the instant before
  (with ``simulation.event_onset_force`` N > 0: a contact started or ended in the step with its
  normal force above N after its start or before its end; a contact of the Hunt-Crossley law
  starts and ends at zero force, so most of them do not), or
* with ``simulation.event_kink`` > 0, a link's contact-force sum or its front-pin force (x or y)
  leaves the straight line through the two instants before by more than that many newtons.

K = 1 is the plain fixed-step integration (nothing saved, nothing checked).
"""

from __future__ import annotations

from track_sim._jit import leaf
from track_sim.contact import CF_FN, CF_FX, CF_FY
from track_sim.model import P_ONSET

__all__ = ["save", "restore", "link_forces", "redo", "push_history"]


@leaf
def _c1(src, dst, n):
    for i in range(n):
        dst[i] = src[i]


@leaf
def _c2(src, dst, n):
    for i in range(n):
        for j in range(src.shape[1]):
            dst[i, j] = src[i, j]


@leaf
def _copy(src, dst):
    """Every array of one StateArrays into another of the same shapes (contacts: the active rows)."""
    _c2(src.q, dst.q, src.q.shape[0])
    _c2(src.v, dst.v, src.v.shape[0])
    _c2(src.a, dst.a, src.a.shape[0])
    _c1(src.lam, dst.lam, src.lam.shape[0])
    _c2(src.g, dst.g, src.g.shape[0])
    _c2(src.band, dst.band, src.band.shape[0])
    _c2(src.aux, dst.aux, src.aux.shape[0])
    _c1(src.drive, dst.drive, src.drive.shape[0])
    n = src.ncont[0]
    _c2(src.cf, dst.cf, n)
    _c2(src.ci, dst.ci, n)
    dst.ncont[0] = n
    _c1(src.ints, dst.ints, src.ints.shape[0])
    _c1(src.flts, dst.flts, src.flts.shape[0])
    _c1(src.work, dst.work, src.work.shape[0])
    _c1(src.ext, dst.ext, src.ext.shape[0])
    for r in range(2):
        _c2(src.hist[r], dst.hist[r], src.hist.shape[1])


@leaf
def save(S, B):
    """The state S into the backup B (before a step)."""
    _copy(S, B)


@leaf
def restore(S, B):
    """The backup B back into S (to redo the step)."""
    _copy(B, S)


@leaf
def link_forces(M, S, front, out):
    """Per link (chain order): the sum of its contact forces and its front-pin force (on the link,
    ground frame; x, y) at the current instant into out (n_links, 4)."""
    for li in range(out.shape[0]):
        for k in range(4):
            out[li, k] = 0.0
    links = M.links
    nl = links.shape[0]
    if nl == 0:
        return
    l0 = links[0]
    for c in range(S.ncont[0]):
        li = S.ci[c, 0] - l0
        if 0 <= li < nl and links[li] == S.ci[c, 0]:
            out[li, 0] += S.cf[c, CF_FX]
            out[li, 1] += S.cf[c, CF_FY]
    for li in range(nl):
        jk = front[li]
        if jk >= 0:
            r = M.jrow[jk]
            out[li, 2], out[li, 3] = -S.lam[r], -S.lam[r + 1]


@leaf
def _sorted_pairs(ci, n, out, fine):
    """The contact pairs of the first n contacts as codes body * 4096 + partner, sorted (insertion
    sort: n is ~100 and the order is nearly the same from step to step); ``fine``: each contact's
    own code, its kind and tooth space or grouser (:func:`_code`)."""
    for c in range(n):
        code = _code(ci, c, fine)
        j = c
        while j > 0 and out[j - 1] > code:
            out[j] = out[j - 1]
            j -= 1
        out[j] = code


@leaf
def _code(ci, c, fine):
    code = ci[c, 0] * 4096 + ci[c, 1]
    if fine:
        code = (code * 8 + ci[c, 2]) * 128 + min(ci[c, 3] + 1, 127)
    return code


@leaf
def _has(sorted_codes, n, code):
    """Whether code is among the first n (sorted) codes (bisection)."""
    lo, hi = 0, n
    while lo < hi:
        mid = (lo + hi) // 2
        if sorted_codes[mid] < code:
            lo = mid + 1
        else:
            hi = mid
    return lo < n and sorted_codes[lo] == code


@leaf
def _forceful_change(S, B, onset, pa, pb):
    """A contact of S that B does not have with a normal force above ``onset`` after the step, or
    one of B that S lost with its force above it before the step (pa, pb: the sorted fine codes)."""
    n, n0 = S.ncont[0], B.ncont[0]
    for c in range(n):
        if S.cf[c, CF_FN] > onset and not _has(pb, n0, _code(S.ci, c, True)):
            return True
    for c in range(n0):
        if B.cf[c, CF_FN] > onset and not _has(pa, n, _code(B.ci, c, True)):
            return True
    return False


@leaf
def redo(M, S, B, front, kink, n_hist, cur, pa, pb):
    """Whether the step just taken (S, from the state B before it) is to be redone as sub-steps:
    its set of contact pairs differs from B's (with ``P_ONSET`` > 0: a contact started or ended
    with its normal force above that many newtons on its side of the step), or (``kink`` > 0 and
    two instants in S.hist) a link force of ``cur`` (:func:`link_forces` of S) leaves the line
    through them by more than ``kink``. ``pa``, ``pb``: scratch (MAX_CONTACTS,) int64."""
    n, n0 = S.ncont[0], B.ncont[0]
    onset = M.par[P_ONSET]
    fine = onset > 0.0
    _sorted_pairs(S.ci, n, pa, fine)
    _sorted_pairs(B.ci, n0, pb, fine)
    changed = n != n0
    for c in range(min(n, n0)):
        if pa[c] != pb[c]:
            changed = True
            break
    if changed and (not fine or _forceful_change(S, B, onset, pa, pb)):
        return True
    if kink > 0.0 and n_hist >= 2:
        h = S.hist
        for li in range(cur.shape[0]):
            for k in range(4):
                if abs(cur[li, k] - 2.0 * h[1, li, k] + h[0, li, k]) > kink:
                    return True
    return False


@leaf
def push_history(S, cur):
    """The accepted instant's link forces become the latest of S.hist."""
    h = S.hist
    for li in range(cur.shape[0]):
        for k in range(4):
            h[0, li, k] = h[1, li, k]
            h[1, li, k] = cur[li, k]
