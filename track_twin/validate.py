"""Checks on incoming state messages before they reach the stress estimator (pure numpy).

Each check returns ``None`` when the columns are usable, or ``(fault_kind, message)`` naming the
topic and field, so the stress node can count the fault, report it on /diagnostics and drop the
message. The estimator never sees NaN, inf, ragged arrays or unknown ids.
"""

from __future__ import annotations

import numpy as np

LINKS = frozenset(range(13, 55))
BODIES = frozenset(range(1, 55))
CONTACT_PARTNERS = frozenset({1, *range(3, 13)})


def _table(ids: frozenset[int]) -> np.ndarray:
    t = np.zeros(65536, dtype=bool)  # every uint16 value: allowed or not
    t[list(ids)] = True
    return t

_ID_RULES = {
    "body_id": (_table(BODIES), "a body 1-54"),
    "link_id": (_table(LINKS), "a link 13-54"),
    "partner_id": (_table(CONTACT_PARTNERS), "ground 1 or a wheel 3-12"),
    "body_i": (_table(BODIES), "a body 1-54"),
    "body_j": (_table(BODIES), "a body 1-54"),
}



def check_columns(topic: str, cols: dict[str, np.ndarray]) -> tuple[str, str] | None:
    """Same length in every array, finite floats, known ids; body_states must hold every link once."""
    n = {k: len(v) for k, v in cols.items()}
    if len(set(n.values())) > 1:
        return "length_mismatch", f"{topic}: arrays of different lengths {n}"
    for k, v in cols.items():
        if v.dtype.kind == "f":
            if not np.isfinite(v).all():
                i = int(np.argmax(~np.isfinite(v)))
                return "non_finite", f"{topic}: {k}[{i}] = {v[i]}"
        elif k in _ID_RULES:
            allowed, what = _ID_RULES[k]
            ok = allowed[v.astype(np.intp)] if v.dtype.itemsize <= 2 else np.isin(v, np.flatnonzero(allowed))
            if not ok.all():
                return "unknown_id", f"{topic}: {k} {int(v[np.argmin(ok)])} is not {what}"
    if "body_id" in cols:
        counts = np.bincount(cols["body_id"].astype(np.intp), minlength=55)  # ids are known to be 1-54 here
        if counts.max(initial=0) > 1:
            return "duplicate_id", f"{topic}: body_id {int(np.argmax(counts))} appears twice"
        if not counts[13:55].all():
            return "missing_body", f"{topic}: link {13 + int(np.argmin(counts[13:55]))} missing"
    return None
