"""The simulation's loads on each monitored link, in the link's frame: how message columns become
FE loads.

The input is a *block*: the loads of every link at each integration step of an interval (the
``LinkLoads`` message, or one instant of BodyStates/ContactForces/JointForces as a block of one
step). Per step and per monitored link it is read as the contract says:

* rigid kinematics: the acceleration of the CoM and gravity rotated into the link frame with its
  theta, the angular acceleration, omega^2 (inertia, gravity and centrifugal body loads);
* the front pin (joint (n, n+1)): its force on link n (ground frame) rotated into the link's frame
  on the front bore, and its pin torque (the pin damping, about z) on the same bore;
* the rear pin: minus the previous link's front-pin force and torque, on the rear pin;
* contacts: with a tread wheel (idler, rollers) on the running surface, the force applied where
  its line of action crosses the running surface of the FE tables (statically exact also at a
  rounded rail end); with the ground on the grouser tip lines, a contact between two tips (a
  stone under the grousers' envelope) split linearly between them (:func:`ground_weights`:
  statically exact, the contact point and the tips lie on one line); with the sprocket on the
  bushing (px > 0, front end) or, through the previous link's bushing, on the pin (px < 0).

Two implementations of the same reading: :func:`classify_loads` (numpy, returns the loads, used
for full fields and checks) and :func:`accumulate_step` (numba, sums the projected unit-load
tables directly; the hot path). Tests check they agree.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from track_core.contract import DEFAULT_NUMBERING, GROUND, SPROCKET, BodyNumbering
from track_sim._jit import leaf

__all__ = ["LOAD_GROUPS", "STATIC_GROUPS", "LoadTables", "LoadBlock", "step_of_rows", "block_steps", "block_from_loads",
           "block_from_state", "classify_loads", "accumulate_step", "bearing_angle", "rail_weights", "ground_weights"]

LOAD_GROUPS = ("roller", "ground", "sprocket", "joint", "inertia", "centrifugal", "gravity")
"""Force groups: roller (rollers 5-12 and idler 4 on the running surface), ground (1, grouser
tips), sprocket (3, bushing / pin), joint (chain pins: forces and pin torques), inertia (rigid-body
translational and angular acceleration), centrifugal (omega^2), gravity."""
STATIC_GROUPS = ("roller", "ground", "sprocket", "joint")
"""The paper's static analysis: contact and joint forces only, inertia terms neglected."""
_G = {g: i for i, g in enumerate(LOAD_GROUPS)}
_G_ROLLER, _G_GROUND, _G_SPROCKET, _G_JOINT, _G_INERTIA, _G_CENTRIFUGAL, _G_GRAVITY = range(7)
_TREADS = DEFAULT_NUMBERING.treads
_FIRST_TREAD, _LAST_TREAD = min(_TREADS), max(_TREADS)
_KIN = ("theta", "omega", "ax", "ay", "alpha")
_PIN = ("pin_fx", "pin_fy", "pin_torque")


class LoadTables(NamedTuple):
    """The link model's projected unit-load tables as the compiled kernel reads them (see
    :class:`track_fe.link.Tables`; each row has W = n_modes + 6 n_mon entries)."""

    rail_x0: float            # m, first x of the running-surface table
    rail_dx: float            # m, its step
    rail_cubic: bool          # C1 cubic weights between table points (else linear; rail_weights)
    rail_y: float             # m, y of the running surface the table loads (link frame)
    rail: np.ndarray          # (n_x, 2, W)
    ground: np.ndarray        # (3, 2, W), grouser k
    grouser_x: np.ndarray     # (3,) m, x of the grouser tips
    bearing: np.ndarray       # (3 sites, n_dir, W)
    bearing_inv: np.ndarray   # (3, n_dir, 2, 2)
    bearing_step: float       # rad between tabulated bearing directions
    torque: np.ndarray        # (3 sites, W) unit pin torque
    inertia: np.ndarray       # (3, W)
    centrifugal: np.ndarray   # (W,)
    gravity: np.ndarray       # (2, W)

    @classmethod
    def of(cls, tables, grouser_x, rail_cubic: bool = False) -> LoadTables:
        if np.any(np.diff(np.asarray(grouser_x, dtype=float)) <= 0.0):
            raise ValueError(f"grouser tips must be in ascending x: {list(grouser_x)}")
        return cls(float(tables.rail_x[0]), float(tables.rail_x[1] - tables.rail_x[0]), bool(rail_cubic),
                   float(tables.rail_y),
                   tables.rail, tables.ground, np.ascontiguousarray(grouser_x, dtype=float), tables.bearing,
                   tables.bearing_inv, 2 * np.pi / tables.bearing.shape[1], tables.torque, tables.inertia,
                   tables.centrifugal, tables.gravity)


class LoadBlock(NamedTuple):
    """The loads of every link of the chain at each step of a block (kernel form)."""

    link_id: np.ndarray         # (n_links,) chain order
    kin: np.ndarray             # (n_steps, n_links, 5) theta omega ax ay alpha (ground frame)
    pin: np.ndarray             # (n_steps, n_links, 3) front-pin fx fy (on the link, ground frame), torque
    contact_end: np.ndarray     # (n_steps,) contacts after each step, cumulative
    contact_link: np.ndarray    # (n_c,) link of each contact
    contact_partner: np.ndarray
    contact: np.ndarray         # (n_c, 4) px py (link frame) fx fy (ground frame)
    divisions: np.ndarray       # (n_steps,) 1: a step of dt; K: one of the K sub-steps (dt / K) of a redone step

    @property
    def n_steps(self) -> int:
        """Rows of the block: integration steps and sub-steps."""
        return int(self.kin.shape[0])


def step_of_rows(divisions: np.ndarray) -> tuple[int, np.ndarray]:
    """(steps of dt the block spans, per row the step it ends in counted from 0) of a block's
    ``divisions``; ValueError unless they are whole steps (K rows of dt / K for each redone step)."""
    div = np.asarray(divisions, dtype=np.int64)
    if div.size and div.min() < 1:
        raise ValueError("LinkLoads: divisions must be >= 1")
    ends = np.cumsum(1.0 / div) if div.size else np.zeros(0)
    n = int(round(ends[-1])) if div.size else 0
    if div.size and abs(ends[-1] - n) > 1e-6:
        raise ValueError(f"LinkLoads: divisions {div.tolist()[:12]} do not make whole steps")
    return n, np.ceil(ends - 1e-9).astype(np.int64) - 1


def block_steps(loads: dict) -> int:
    """Steps of dt a block of LinkLoads columns spans (its ``n_steps`` rows less the extra rows of
    its redone steps' sub-steps)."""
    div = loads.get("divisions", ())
    return step_of_rows(div)[0] if len(div) else int(loads["n_steps"])


def block_from_loads(loads: dict) -> LoadBlock:
    """A block from the columns of a LinkLoads message (or a Snapshot's ``loads``)."""
    ids = np.ascontiguousarray(loads["link_id"], dtype=np.int64)
    n, n_steps = ids.size, int(loads["n_steps"])
    kin = np.stack([np.asarray(loads[k], dtype=float).reshape(n_steps, n) for k in _KIN], axis=-1)
    pin = np.stack([np.asarray(loads[k], dtype=float).reshape(n_steps, n) for k in _PIN], axis=-1)
    contact = np.column_stack([np.asarray(loads[k], dtype=float) for k in ("px", "py", "fx", "fy")])
    div = np.ascontiguousarray(loads.get("divisions", ()), dtype=np.int64)
    if div.size == 0:
        div = np.ones(n_steps, dtype=np.int64)                 # no sub-steps (older recordings: no field)
    elif div.size != n_steps:
        raise ValueError(f"LinkLoads: {div.size} divisions for n_steps {n_steps}")
    return LoadBlock(ids, kin, pin, np.ascontiguousarray(loads["contact_end"], dtype=np.int64),
                     np.ascontiguousarray(loads["contact_link_id"], dtype=np.int64),
                     np.ascontiguousarray(loads["contact_partner_id"], dtype=np.int64), contact.reshape(-1, 4), div)


def block_from_state(bodies: dict, contacts: dict, joints: dict, numbering: BodyNumbering = DEFAULT_NUMBERING
                     ) -> LoadBlock:
    """One instant of BodyStates/ContactForces/JointForces columns as a block of one step. A link
    missing from BodyStates raises ValueError; a chain joint missing from JointForces counts as
    zero (old recordings have no ``torque`` column: zero pin torque)."""
    links = np.array(numbering.links, dtype=np.int64)
    bid = np.asarray(bodies["body_id"], dtype=np.int64)
    row = np.full(max(int(bid.max(initial=0)), numbering.n_bodies) + 1, -1, dtype=np.int64)
    row[bid] = np.arange(bid.size)
    rows = row[links]
    if (rows < 0).any():
        raise ValueError(f"BodyStates lacks monitored link(s) {links[rows < 0][:5].tolist()}")
    kin = np.stack([np.asarray(bodies[k], dtype=float)[rows] for k in _KIN], axis=-1)[None]
    bi = np.asarray(joints.get("body_i", ()), dtype=np.int64)
    bj = np.asarray(joints.get("body_j", ()), dtype=np.int64)
    pin = np.zeros((1, links.size, 3))
    chain = numbering.is_link(bi) & numbering.is_link(bj)
    idx = bi[chain] - numbering.first_link
    for c, key in enumerate(("fx", "fy", "torque")):
        if key in joints:
            pin[0, idx, c] = np.asarray(joints[key], dtype=float)[chain]
    contact = np.column_stack([np.asarray(contacts.get(k, ()), dtype=float) for k in ("px", "py", "fx", "fy")])
    link_id = np.ascontiguousarray(contacts.get("link_id", ()), dtype=np.int64)
    return LoadBlock(links, kin, pin, np.array([link_id.size], dtype=np.int64), link_id,
                     np.ascontiguousarray(contacts.get("partner_id", ()), dtype=np.int64), contact.reshape(-1, 4),
                     np.ones(1, dtype=np.int64))


# ---- numpy reading ------------------------------------------------------------------------------------
def _rot_to_local(theta, fx, fy):
    c, s = np.cos(theta), np.sin(theta)
    return c * fx + s * fy, -s * fx + c * fy


def classify_loads(B: LoadBlock, k: int, link_ids, gravity: float, T: LoadTables) -> dict[str, np.ndarray]:
    """Loads of step ``k`` of block ``B`` on the monitored links ``link_ids``, in each link's frame.

    Returns arrays: per link ``ax ay alpha omega2 gx gy`` (link-frame CoM acceleration m/s^2,
    angular acceleration rad/s^2, omega^2 rad^2/s^2, gravity m/s^2); rail loads ``r_link r_x r_fx
    r_fy`` (link index, x m on the table's running surface, force N); ground loads ``g_link g_k g_fx
    g_fy`` (grouser index); bearing loads ``b_link b_site b_fx b_fy b_grp`` (site 0 front bore,
    1 rear pin, 2 front bushing; group index); pin torques ``t_link t_site t_mz`` (N m).
    """
    link_ids = np.asarray(link_ids, dtype=np.int64)
    chain = {int(n): i for i, n in enumerate(B.link_id)}
    ci = np.array([chain[int(n)] for n in link_ids])
    prev = (ci - 1) % B.link_id.size
    th = B.kin[k, ci, 0]
    ax, ay = _rot_to_local(th, B.kin[k, ci, 2], B.kin[k, ci, 3])
    gx, gy = _rot_to_local(th, np.zeros_like(th), np.full_like(th, -gravity))
    out = {"ax": ax, "ay": ay, "alpha": B.kin[k, ci, 4], "omega2": B.kin[k, ci, 1] ** 2, "gx": gx, "gy": gy}
    lut = {int(n): i for i, n in enumerate(link_ids)}
    lo = int(B.contact_end[k - 1]) if k > 0 else 0
    sl = slice(lo, int(B.contact_end[k]))
    cl, partner = B.contact_link[sl], B.contact_partner[sl]
    px, py, cfx, cfy = B.contact[sl].T
    keep = np.array([int(n) in lut for n in cl], dtype=bool)
    li = np.array([lut[int(n)] for n in cl[keep]], dtype=np.int64)
    theta_c = B.kin[k, [chain[int(n)] for n in cl[keep]], 0] if keep.any() else np.zeros(0)
    fx, fy = _rot_to_local(theta_c, cfx[keep], cfy[keep])
    partner, px, py = partner[keep], px[keep], py[keep]
    treads = (partner >= _FIRST_TREAD) & (partner <= _LAST_TREAD)
    unknown = ~(treads | (partner == GROUND) | (partner == SPROCKET))
    if np.any(unknown):
        raise ValueError(f"ContactForces: unknown partner_id {sorted(set(partner[unknown].tolist()))}")
    shift = np.where(np.abs(fy) > 1e-12 * (np.abs(fx) + 1.0), (T.rail_y - py) * fx / np.where(fy == 0, 1, fy), 0.0)
    out.update(r_link=li[treads], r_x=(px + shift)[treads], r_fx=fx[treads], r_fy=fy[treads])
    gr = np.flatnonzero(partner == GROUND)
    split = np.array([ground_weights(float(px[i]), T.grouser_x) for i in gr]).reshape(-1, 4)
    two = np.repeat(gr, 2)                                          # each ground contact on two tips
    gk, gw = split[:, [0, 2]].ravel().astype(np.int64), split[:, [1, 3]].ravel()
    on = gw != 0.0
    out.update(g_link=li[two][on], g_k=gk[on], g_fx=(fx[two] * gw)[on], g_fy=(fy[two] * gw)[on])
    sk = partner == SPROCKET
    n = link_ids.size
    ffx, ffy = _rot_to_local(th, B.pin[k, ci, 0], B.pin[k, ci, 1])           # front pin, own frame
    rfx, rfy = _rot_to_local(th, -B.pin[k, prev, 0], -B.pin[k, prev, 1])     # rear pin: minus the previous link's
    ar = np.arange(n)
    out.update(b_link=np.concatenate([li[sk], ar, ar]),
               b_site=np.concatenate([np.where(px[sk] > 0, 2, 1), np.zeros(n, int), np.ones(n, int)]),
               b_fx=np.concatenate([fx[sk], ffx, rfx]), b_fy=np.concatenate([fy[sk], ffy, rfy]),
               b_grp=np.concatenate([np.full(int(sk.sum()), _G["sprocket"]), np.full(2 * n, _G["joint"])]),
               t_link=np.concatenate([ar, ar]), t_site=np.concatenate([np.zeros(n, int), np.ones(n, int)]),
               t_mz=np.concatenate([B.pin[k, ci, 2], -B.pin[k, prev, 2]]))
    return out


# ---- compiled reading ---------------------------------------------------------------------------------
TIP_SNAP = 1e-6
"""m: a ground contact this close to a grouser tip (or beyond the end tips) is on that tip alone
(the FE mesh's tips sit ~3e-8 m from the vehicle's, where the simulation puts a tip's contact)."""


@leaf
def ground_weights(x, grouser_x):
    """(k0, w0, k1, w1): a ground force at link-frame x on the grouser tip lines k0, k1 with weights
    w0 + w1 = 1: split linearly between the two tips either side (a stone touching the grousers'
    envelope between two tips), so that its resultant and its moment about any point are the
    force's (the contact point lies on the tip line); on one tip (w1 = 0) within TIP_SNAP of it
    or beyond the end tips. ``grouser_x`` ascending. The earlier reading put the whole force on the
    nearest tip: a stone's force jumped by the tip spacing as the contact passed a midpoint, a
    load step the link answered dynamically."""
    last = grouser_x.size - 1
    if x <= grouser_x[0] + TIP_SNAP:
        return 0, 1.0, 0, 0.0
    if x >= grouser_x[last] - TIP_SNAP:
        return last, 1.0, last, 0.0
    j = 0
    while j < last - 1 and x > grouser_x[j + 1]:
        j += 1
    if x - grouser_x[j] < TIP_SNAP:
        return j, 1.0, j, 0.0
    if grouser_x[j + 1] - x < TIP_SNAP:
        return j + 1, 1.0, j + 1, 0.0
    t = (x - grouser_x[j]) / (grouser_x[j + 1] - grouser_x[j])
    return j, 1.0 - t, j + 1, t


@leaf
def rail_weights(x, x0, dx, nx, cubic):
    """The running-surface table rows (i0..i3) and weights (w0..w3) of a roller force at x (link
    frame): the table points either side, split linearly (w0 = w3 = 0), or the four around it with
    Catmull-Rom weights (C1 in x: the modal forces of a rolling load then have no jumps of their
    rate at the table points, which the linear split puts there; this mattered where the table
    held a jump, a crank of the rail without ``loads.rail_crank_blend``, README; with the blend the
    linear split is table-independent). Both reproduce constant and linear functions of x exactly,
    so the resultant and the moment of the force are exact (beyond the table's ends the missing
    neighbour is the linear extrapolation of the last two rows); a contact beyond the table is
    held at its end."""
    u = min(max((x - x0) / dx, 0.0), nx - 1.0)
    i = min(int(u), nx - 2)
    t = u - i
    if not cubic:
        return i, 0.0, i, 1.0 - t, i + 1, t, i + 1, 0.0
    t2 = t * t
    t3 = t2 * t
    wm, w0, w1, w2 = 0.5 * (-t + 2.0 * t2 - t3), 0.5 * (2.0 - 5.0 * t2 + 3.0 * t3), 0.5 * (t + 4.0 * t2 - 3.0 * t3), \
        0.5 * (t3 - t2)
    im, i2 = i - 1, i + 2
    if im < 0:                                  # row -1 = 2 row 0 - row 1
        w0, w1, wm, im = w0 + 2.0 * wm, w1 - wm, 0.0, i
    if i2 > nx - 1:                             # row n = 2 row n-1 - row n-2
        w1, w0, w2, i2 = w1 + 2.0 * w2, w0 - w2, 0.0, i + 1
    return im, wm, i, w0, i + 1, w1, i2, w2


@leaf
def _rail(acc, g, li, T, x, fx, fy):
    i0, w0, i1, w1, i2, w2, i3, w3 = rail_weights(x, T.rail_x0, T.rail_dx, T.rail.shape[0], T.rail_cubic)
    out, R = acc[g, li], T.rail
    for w in range(out.size):
        out[w] += (fx * (w0 * R[i0, 0, w] + w1 * R[i1, 0, w] + w2 * R[i2, 0, w] + w3 * R[i3, 0, w])
                   + fy * (w0 * R[i0, 1, w] + w1 * R[i1, 1, w] + w2 * R[i2, 1, w] + w3 * R[i3, 1, w]))


@leaf
def _angle(fy, fx):
    """atan2(fy, fx) in [0, 2 pi), to ~1e-5 rad (a polynomial; it only picks the tabulated
    bearing directions a force is split between, and the split is exact for any pair)."""
    ax, ay = abs(fx), abs(fy)
    if ax == 0.0 and ay == 0.0:
        return 0.0
    t = min(ax, ay) / max(ax, ay)
    t2 = t * t
    a = t * (0.99997726 + t2 * (-0.33262347 + t2 * (0.19354346 + t2 * (-0.11643287 + t2 * (0.05265332
                                                                                      - t2 * 0.01172120)))))
    if ay > ax:
        a = 0.5 * math.pi - a
    if fx < 0.0:
        a = math.pi - a
    if fy < 0.0:
        a = 2.0 * math.pi - a
    return a


def bearing_angle(fy, fx) -> np.ndarray:
    """:func:`_angle` for arrays (numpy): the same polynomial, so the numpy and the compiled reading
    split a force between the same tabulated directions."""
    fx, fy = np.asarray(fx, dtype=float), np.asarray(fy, dtype=float)
    ax, ay = np.abs(fx), np.abs(fy)
    big = np.maximum(ax, ay)
    t = np.divide(np.minimum(ax, ay), big, out=np.zeros_like(big), where=big > 0)
    t2 = t * t
    a = t * (0.99997726 + t2 * (-0.33262347 + t2 * (0.19354346 + t2 * (-0.11643287 + t2 * (0.05265332
                                                                                      - t2 * 0.01172120)))))
    a = np.where(ay > ax, 0.5 * np.pi - a, a)
    a = np.where(fx < 0.0, np.pi - a, a)
    return np.where(fy < 0.0, 2.0 * np.pi - a, a)


@leaf
def _split(T, s, fx, fy):
    """The tabulated directions k, k+1 of bearing site s a force (fx, fy) lies between, and the
    weights (a, b) of their columns whose resultant is exactly the force."""
    nd = T.bearing.shape[1]
    k = min(int(_angle(fy, fx) / T.bearing_step), nd - 1)
    inv = T.bearing_inv
    return k, (k + 1) % nd, inv[s, k, 0, 0] * fx + inv[s, k, 0, 1] * fy, inv[s, k, 1, 0] * fx + inv[s, k, 1, 1] * fy


@leaf
def _bearing(acc, g, li, T, s, fx, fy):
    k, k1, a, b = _split(T, s, fx, fy)
    out, r0, r1 = acc[g, li], T.bearing[s, k], T.bearing[s, k1]
    for w in range(out.size):
        out[w] += a * r0[w] + b * r1[w]


@leaf
def _body_loads(acc, per_group, T, B, k, ci, li, gravity, c, s):
    """Rigid inertia, centrifugal and gravity loads of link ci (monitored index li) at step k;
    (c, s): cos, sin of its angle."""
    om, bax, bay, al = B.kin[k, ci, 1], B.kin[k, ci, 2], B.kin[k, ci, 3], B.kin[k, ci, 4]
    ax, ay = c * bax + s * bay, -s * bax + c * bay
    gx, gy = -s * gravity, -c * gravity                 # (0, -g) ground -> link frame
    om2 = om * om
    gi, gc, gv = (_G_INERTIA, _G_CENTRIFUGAL, _G_GRAVITY) if per_group else (0, 0, 0)
    oi, oc, og = acc[gi, li], acc[gc, li], acc[gv, li]
    i0, i1, i2, cf, g0, g1 = T.inertia[0], T.inertia[1], T.inertia[2], T.centrifugal, T.gravity[0], T.gravity[1]
    for w in range(oi.size):
        oi[w] += i0[w] * ax + i1[w] * ay + i2[w] * al
        oc[w] += cf[w] * om2
        og[w] += g0[w] * gx + g1[w] * gy


@leaf
def _pin_loads(acc, per_group, T, B, k, ci, li, c, s):
    """Front pin (own joint) on the front bore, rear pin (minus the previous link's) on the pin,
    their pin torques on the same sites; (c, s): cos, sin of the link's angle. One pass over the
    table rows."""
    cp = (ci - 1) % B.link_id.size
    fx, fy = B.pin[k, ci, 0], B.pin[k, ci, 1]
    k0, k1, a0, b0 = _split(T, 0, c * fx + s * fy, -s * fx + c * fy)
    fx, fy = -B.pin[k, cp, 0], -B.pin[k, cp, 1]
    k2, k3, a1, b1 = _split(T, 1, c * fx + s * fy, -s * fx + c * fy)
    t_front, t_rear = B.pin[k, ci, 2], -B.pin[k, cp, 2]
    out = acc[_G_JOINT if per_group else 0, li]
    f0, f1, r0, r1, q0, q1 = T.bearing[0, k0], T.bearing[0, k1], T.bearing[1, k2], T.bearing[1, k3], T.torque[0], \
        T.torque[1]
    for w in range(out.size):
        out[w] += a0 * f0[w] + b0 * f1[w] + a1 * r0[w] + b1 * r1[w] + t_front * q0[w] + t_rear * q1[w]


@leaf
def _contact_load(acc, per_group, T, B, n, li, c, s):
    """Contact n on monitored link li ((c, s): cos, sin of its angle). Returns an unknown partner,
    or 0."""
    px, py, gfx, gfy = B.contact[n, 0], B.contact[n, 1], B.contact[n, 2], B.contact[n, 3]
    fx, fy = c * gfx + s * gfy, -s * gfx + c * gfy
    partner = B.contact_partner[n]
    if _FIRST_TREAD <= partner <= _LAST_TREAD:
        x = px
        if abs(fy) > 1e-12 * (abs(fx) + 1.0):  # along the line of action onto the table's surface
            x += (T.rail_y - py) * fx / fy
        _rail(acc, _G_ROLLER if per_group else 0, li, T, x, fx, fy)
    elif partner == GROUND:
        k0, w0, k1, w1 = ground_weights(px, T.grouser_x)
        out = acc[_G_GROUND if per_group else 0, li]
        a0, b0, a1, b1 = T.ground[k0, 0], T.ground[k0, 1], T.ground[k1, 0], T.ground[k1, 1]
        for w in range(out.size):
            out[w] += w0 * (a0[w] * fx + b0[w] * fy) + w1 * (a1[w] * fx + b1[w] * fy)
    elif partner == SPROCKET:
        _bearing(acc, _G_SPROCKET if per_group else 0, li, T, 2 if px > 0 else 1, fx, fy)
    else:
        return partner
    return 0


@leaf
def accumulate_step(acc, per_group, static_only, T, B, k, chain_of, link_of, gravity, cs):
    """Every load of step k of block B on the monitored links into acc (n_groups or 1, n_links, W).
    chain_of: monitored index -> chain index in B; link_of: link id -> monitored index (-1: not
    monitored). static_only: contact and joint loads only (the paper's static analysis). cs:
    scratch (n_links, 2) for the links' cos, sin. Returns an unknown contact partner id, or 0."""
    for li in range(chain_of.size):
        ci = chain_of[li]
        th = B.kin[k, ci, 0]
        c, s = math.cos(th), math.sin(th)
        cs[li, 0], cs[li, 1] = c, s
        if not static_only:
            _body_loads(acc, per_group, T, B, k, ci, li, gravity, c, s)
        _pin_loads(acc, per_group, T, B, k, ci, li, c, s)
    lo = B.contact_end[k - 1] if k > 0 else 0
    for n in range(lo, B.contact_end[k]):
        body = B.contact_link[n]
        if body < 0 or body >= link_of.size or link_of[body] < 0:
            continue
        li = link_of[body]
        bad = _contact_load(acc, per_group, T, B, n, li, cs[li, 0], cs[li, 1])
        if bad:
            return bad
    return 0
