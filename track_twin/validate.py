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
    hold every link once."""
    n = {k: len(v) for k, v in cols.items()}
    if len(set(n.values())) > 1:
        return "length_mismatch", f"{topic}: arrays of different lengths {n}"
    for k, v in cols.items():
        if v.dtype.kind == "f":
            bad = ~np.isfinite(v)
            if bad.any():
                return "non_finite", f"{topic}: {k}[{int(np.argmax(bad))}] = {v[bad][0]}"
            big = np.abs(v) > MAX_ABS
            if big.any():
                i = int(np.argmax(big))
                return "out_of_range", f"{topic}: {k}[{i}] = {v[i]:.3g}, beyond +-{MAX_ABS:.0e}"
        elif k in _ID_RULES:
            allowed, what = _ID_RULES[k]
            ids = np.asarray(v, dtype=np.int64)
            ok = (ids >= 0) & (ids < allowed.size)
            ok[ok] = allowed[ids[ok]]
            if not ok.all():
                return "unknown_id", f"{topic}: {k} {int(ids[~ok][0])} is not {what}"
    if "body_id" in cols:
        ids = cols["body_id"]
        if len(np.unique(ids)) != len(ids):
            return "duplicate_id", f"{topic}: a body_id appears twice"
        have = np.zeros(max(LINKS) + 1, dtype=bool)
        have[ids] = True
        if not have[min(LINKS):].all():
            return "missing_body", f"{topic}: link {min(LINKS) + int(np.argmin(have[min(LINKS):]))} missing"
    return None
