"""Checks on incoming state messages before they reach the stress estimator (pure numpy).

Each check returns ``None`` when the columns are usable, or ``(fault_kind, message)`` naming the
topic and field, so the stress node can count the fault, report it on /diagnostics and drop the
message. The estimator never sees NaN, inf, ragged arrays, unknown ids or absurd magnitudes.

Fault kinds: ``length_mismatch`` (arrays of one message of different lengths), ``non_finite``
(NaN or inf in a float field), ``out_of_range`` (a finite float beyond :data:`MAX_ABS`: no
position, velocity, acceleration or force of the vehicle comes near it, and such inputs could
overflow the filters to inf), ``unknown_id`` (a body, link or contact partner id that does not
exist), ``duplicate_id`` and ``missing_body`` (BodyStates must hold every link once).

The sprocket speed command (``/track/cmd_sprocket_speed``) is checked by :func:`check_command`,
the one check of that input wherever it comes from (the simulation node's DDS subscription, a
Foxglove client publishing through ``track-twin dashboard``).
"""

from __future__ import annotations

import math
from functools import cache

import numpy as np

from track_core.contract import BodyNumbering

MAX_ABS = 1.0e12
"""Largest magnitude accepted in any float field (SI units)."""

MAX_COMMAND = 50.0
"""rad/s: a sprocket speed command beyond this (or not finite) is rejected (the bound of
``drive.sprocket_speed`` in the vehicle schema)."""

FAULT_KINDS = ("length_mismatch", "non_finite", "out_of_range", "unknown_id", "duplicate_id", "missing_body")


def check_command(omega: float) -> str | None:
    """Why a sprocket speed command ``omega`` (rad/s) is rejected (one line), or None if it is
    usable: finite and ``|omega| <= MAX_COMMAND``."""
    v = float(omega)
    if not math.isfinite(v) or abs(v) > MAX_COMMAND:
        return f"sprocket speed command {v} rad/s rejected (must be finite, |v| <= {MAX_COMMAND:g} rad/s)"
    return None


def _mask(ids) -> np.ndarray:
    ids = list(ids)
    m = np.zeros(max(ids) + 1, dtype=bool)
    m[ids] = True
    return m


@cache
def _id_rules(bodies: BodyNumbering) -> dict[str, tuple[np.ndarray, str]]:
    every = (_mask(bodies.all), f"a body 1-{bodies.n_bodies}")
    return {
        "body_id": every,
        "link_id": (_mask(bodies.links), f"a link {bodies.first_link}-{bodies.last_link}"),
        "partner_id": (_mask(bodies.contact_partners), "ground 1 or a wheel 3-12"),
        "body_i": every,
        "body_j": every,
    }


def check_columns(topic: str, cols: dict[str, np.ndarray], bodies: BodyNumbering, same_length: bool = True
                  ) -> tuple[str, str] | None:
    """Same length in every array, finite floats of sane magnitude, ids of the vehicle's numbering
    ``bodies``; body_states must hold every link once. (One pass over all float fields at once
    when the message is good, ~10 us; the field by field search only once something is wrong.)"""
    n = {k: len(v) for k, v in cols.items()}
    if same_length and len(set(n.values())) > 1:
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
        rule = _id_rules(bodies).get(k)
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
        counts = np.bincount(cols["body_id"], minlength=bodies.last_link + 1)
        if counts.max(initial=0) > 1:
            return "duplicate_id", f"{topic}: body_id {int(np.argmax(counts))} appears twice"
        links = counts[bodies.first_link:bodies.last_link + 1]
        if links.min() == 0:
            return "missing_body", f"{topic}: link {bodies.first_link + int(np.argmin(links))} missing"
    return None


_PER_STEP = ("theta", "omega", "ax", "ay", "alpha", "pin_fx", "pin_fy", "pin_torque")
_PER_CONTACT = ("contact_link_id", "contact_partner_id", "px", "py", "fx", "fy")


def check_loads(topic: str, cols: dict, numbering: BodyNumbering) -> tuple[str, str] | None:
    """A LinkLoads block (columns and its scalars ``n_steps``, ``dt``): the chain's links in
    order, ``n_steps x links`` entries per step column, ``contact_end`` non-decreasing and ending at
    the contact count, finite floats of sane magnitude, known contact links and partners."""
    n_steps, ids = int(cols.get("n_steps", 0)), cols["link_id"]
    if not n_steps >= 1 or not (0 < float(cols.get("dt", 0.0)) < 1.0):
        return "out_of_range", f"{topic}: n_steps {n_steps} / dt {cols.get('dt')} out of range"
    want = n_steps * ids.size
    ragged = {k: cols[k].size for k in _PER_STEP if cols[k].size != want}
    ends = cols["contact_end"]
    n_c = int(ends[-1]) if ends.size else -1
    ragged.update({k: cols[k].size for k in _PER_CONTACT if cols[k].size != n_c})
    div = cols.get("divisions", np.zeros(0, np.uint8))
    if div.size not in (0, n_steps):
        ragged["divisions"] = div.size
    if ends.size != n_steps or ragged or (ends.size > 1 and (np.diff(ends.astype(np.int64)) < 0).any()):
        return "length_mismatch", f"{topic}: arrays do not match n_steps {n_steps} x {ids.size} links: {ragged}"
    if div.size:
        from track_fe.link_loads import step_of_rows  # here: the command checks of this module stay light

        try:
            step_of_rows(div)
        except ValueError as e:
            return "out_of_range", f"{topic}: {e}"
    chain = np.arange(numbering.first_link, numbering.last_link + 1)
    if ids.size != chain.size or not np.array_equal(ids, chain):
        counts = np.bincount(ids, minlength=numbering.last_link + 1)
        if counts.max(initial=0) > 1:
            return "duplicate_id", f"{topic}: link_id {int(np.argmax(counts))} appears twice"
        extra = sorted(set(ids.tolist()) - set(chain.tolist()))
        if extra:
            return "unknown_id", (f"{topic}: link_id {extra[0]} is not a link "
                                  f"{numbering.first_link}-{numbering.last_link}")
        missing = sorted(set(chain.tolist()) - set(ids.tolist()))
        if missing:
            return "missing_body", f"{topic}: link {missing[0]} missing"
        return "unknown_id", f"{topic}: link_id not in chain order"
    floats = {k: v for k, v in cols.items() if isinstance(v, np.ndarray) and v.dtype.kind == "f"}
    bad = check_columns(topic, {"link_id": cols["contact_link_id"], "partner_id": cols["contact_partner_id"],
                                **floats}, numbering, same_length=False)
    return bad
