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

_ID_RULES = {
    "body_id": (BODIES, "a body 1-54"),
    "link_id": (LINKS, "a link 13-54"),
    "partner_id": (CONTACT_PARTNERS, "ground 1 or a wheel 3-12"),
    "body_i": (BODIES, "a body 1-54"),
    "body_j": (BODIES, "a body 1-54"),
}


def check_columns(topic: str, cols: dict[str, np.ndarray]) -> tuple[str, str] | None:
    """Same length in every array, finite floats, known ids; body_states must hold every link once."""
    n = {k: len(v) for k, v in cols.items()}
    if len(set(n.values())) > 1:
        return "length_mismatch", f"{topic}: arrays of different lengths {n}"
    for k, v in cols.items():
        if v.dtype.kind == "f":
            bad = ~np.isfinite(v)
            if bad.any():
                return "non_finite", f"{topic}: {k}[{int(np.argmax(bad))}] = {v[bad][0]}"
        elif k in _ID_RULES:
            allowed, what = _ID_RULES[k]
            unknown = [int(x) for x in v if int(x) not in allowed]
            if unknown:
                return "unknown_id", f"{topic}: {k} {unknown[0]} is not {what}"
    if "body_id" in cols:
        ids = cols["body_id"]
        if len(np.unique(ids)) != len(ids):
            return "duplicate_id", f"{topic}: a body_id appears twice"
        missing = LINKS.difference(int(x) for x in ids)
        if missing:
            return "missing_body", f"{topic}: link {min(missing)} missing"
    return None
