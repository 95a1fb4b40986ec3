"""Checks on incoming state messages before they reach the stress estimator (pure numpy).

Each check returns ``None`` when the columns are usable, or ``(fault_kind, message)`` naming the
topic and field, so the stress node can count the fault, report it on /diagnostics and drop the
message. The estimator never sees NaN, inf, ragged arrays, unknown ids or absurd magnitudes.

Fault kinds: ``length_mismatch`` (arrays of one message of different lengths), ``non_finite``
(NaN or inf in a float field), ``out_of_range`` (a finite float beyond :data:`MAX_ABS`: no
position, velocity, acceleration or force of the vehicle comes near it, and such inputs could
overflow the filters to inf), ``unknown_id`` (a body, link or contact partner id that does not
exist), ``duplicate_id`` and ``missing_body`` (BodyStates must hold every link once).
"""

from __future__ import annotations

import numpy as np

LINKS = frozenset(range(13, 55))
BODIES = frozenset(range(1, 55))
CONTACT_PARTNERS = frozenset({1, *range(3, 13)})
_FIRST_LINK, _LAST_LINK = min(LINKS), max(LINKS)
MAX_ABS = 1.0e12
"""Largest magnitude accepted in any float field (SI units)."""

FAULT_KINDS = ("length_mismatch", "non_finite", "out_of_range", "unknown_id", "duplicate_id", "missing_body")



def _mask(ids: frozenset[int]) -> np.ndarray:
    m = np.zeros(max(ids) + 1, dtype=bool)
    m[list(ids)] = True
    return m


_ID_RULES = {
    "body_id": (_mask(BODIES), "a body 1-54"),
    "link_id": (_mask(LINKS), "a link 13-54"),
    "partner_id": (_mask(CONTACT_PARTNERS), "ground 1 or a wheel 3-12"),
    "body_i": (_mask(BODIES), "a body 1-54"),
    "body_j": (_mask(BODIES), "a body 1-54"),
}


def check_columns(topic: str, cols: dict[str, np.ndarray]) -> tuple[str, str] | None:
    """Same length in every array, finite floats of sane magnitude, known ids; body_states must
    hold every link once. (One pass over all float fields at once when the message is good, ~10 us;
    the field by field search only once something is wrong.)"""
    n = {k: len(v) for k, v in cols.items()}
    if len(set(n.values())) > 1:
        return "length_mismatch", f"{topic}: arrays of different lengths {n}"
    floats = [v for v in cols.values() if v.dtype.kind == "f"]
    if floats and floats[0].size:
        peak = np.abs(np.concatenate(floats)).max()
        if not peak <= MAX_ABS:  # NaN compares False: also taken for NaN
            for k, v in cols.items():
                if v.dtype.kind != "f":
                    continue
                bad = ~np.isfinite(v)
                if bad.any():
                    return "non_finite", f"{topic}: {k}[{int(np.argmax(bad))}] = {v[bad][0]}"
            for k, v in cols.items():
                big = np.abs(v) > MAX_ABS if v.dtype.kind == "f" else None
                if big is not None and big.any():
                    i = int(np.argmax(big))
                    return "out_of_range", f"{topic}: {k}[{i}] = {v[i]:.3g}, beyond +-{MAX_ABS:.0e}"
    for k, v in cols.items():
        rule = _ID_RULES.get(k)
        if rule is None or not v.size:
            continue
        allowed, what = rule
        if int(v.max()) < allowed.size and allowed[v].all():
            continue
        ids = np.asarray(v, dtype=np.int64)
        ok = ids < allowed.size
        ok[ok] = allowed[ids[ok]]
        return "unknown_id", f"{topic}: {k} {int(ids[~ok][0])} is not {what}"
    if "body_id" in cols:
        counts = np.bincount(cols["body_id"], minlength=_LAST_LINK + 1)
        if counts.max(initial=0) > 1:
            return "duplicate_id", f"{topic}: body_id {int(np.argmax(counts))} appears twice"
        links = counts[_FIRST_LINK:_LAST_LINK + 1]
        if links.min() == 0:
            return "missing_body", f"{topic}: link {_FIRST_LINK + int(np.argmin(links))} missing"
    return None
