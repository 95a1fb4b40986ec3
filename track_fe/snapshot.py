"""Snapshot columns of one instant -> the loads on each monitored link, in the link's frame.

The simulation's columns (BodyStates, ContactForces, JointForces field names) are read as the
contract says: contact forces and chain-joint reactions in the ground frame are rotated into the
link frame with the link's theta; a contact with the ground (partner 1) acts on the nearest
grouser tip line, with rollers/idler (4-12) on the running surface at px, with the sprocket (3) on
the bushing (px > 0, front end) or through the previous link's bushing on this link's pin
(px < 0, rear end); joint (n, n+1) loads link n's front bore with (fx_local, fy_local) and link
n+1's rear pin with minus (fx, fy) rotated into n+1's frame; joints with body_i or body_j outside
13..54 (wheel pins) are ignored. Two implementations of the same reading: :func:`classify_loads`
(numpy, returns the loads, used for full fields and checks) and :func:`accumulate` (numba, sums
the projected unit-load tables directly; the live hot path). Tests check they agree.
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = ["LOAD_GROUPS", "STATIC_GROUPS", "classify_loads", "accumulate", "FIRST_LINK", "LAST_LINK"]

LOAD_GROUPS = ("roller", "ground", "sprocket", "joint", "inertia", "centrifugal", "gravity")
"""Force groups: roller (rollers 5-12 and idler 4 on the running surface), ground (1, grouser
tips), sprocket (3, bushing / pin), joint (chain pins), inertia (rigid-body translational and
angular acceleration), centrifugal (omega^2), gravity."""
STATIC_GROUPS = ("roller", "ground", "sprocket", "joint")
"""The paper's static analysis: contact and joint forces only, inertia terms neglected."""
GROUND, SPROCKET = 1, 3
RUNNING_SURFACE = frozenset({4, 5, 6, 7, 8, 9, 10, 11, 12})
FIRST_LINK, LAST_LINK = 13, 54
_G = {g: i for i, g in enumerate(LOAD_GROUPS)}


def _rot_to_local(theta: np.ndarray, fx: np.ndarray, fy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    c, s = np.cos(theta), np.sin(theta)
    return c * fx + s * fy, -s * fx + c * fy


def classify_loads(link_ids: np.ndarray, bodies: dict, contacts: dict, joints: dict, gravity: float,
                   grouser_x: np.ndarray) -> dict[str, np.ndarray]:
    """Loads of one instant on the monitored links ``link_ids``, in each link's frame.

    Returns arrays: per link ``ax ay alpha omega2 gx gy`` (link-frame rigid acceleration of the
    CoM m/s^2, angular acceleration rad/s^2, omega^2 rad^2/s^2, gravity m/s^2); rail loads
    ``r_link r_x r_fx r_fy`` (link index, x m, force N); ground loads ``g_link g_k g_fx g_fy``
    (grouser index); bearing loads ``b_link b_site b_fx b_fy b_grp`` (site 0 front bore, 1 rear
    pin, 2 front bushing; group index).
    """
    link_ids = np.asarray(link_ids, dtype=np.int64)
    bid = np.asarray(bodies["body_id"], dtype=np.int64)
    order = np.argsort(bid)
    pos = np.searchsorted(bid[order], link_ids)
    if np.any(pos >= bid.size) or np.any(bid[order][np.minimum(pos, bid.size - 1)] != link_ids):
        missing = sorted(set(link_ids.tolist()) - set(bid.tolist()))
        raise ValueError(f"BodyStates lacks monitored link(s) {missing[:5]}")
    row = order[pos]
    th = np.asarray(bodies["theta"], dtype=float)[row]
    ax, ay = _rot_to_local(th, np.asarray(bodies["ax"], float)[row], np.asarray(bodies["ay"], float)[row])
    gx, gy = _rot_to_local(th, np.zeros_like(th), np.full_like(th, -gravity))
    out = {"ax": ax, "ay": ay, "alpha": np.asarray(bodies["alpha"], float)[row],
           "omega2": np.asarray(bodies["omega"], float)[row] ** 2, "gx": gx, "gy": gy}
    # map a body id to its monitored-link index (-1: not monitored)
    lut = np.full(max(int(link_ids.max()), int(bid.max()), LAST_LINK) + 2, -1, dtype=np.int64)
    lut[link_ids] = np.arange(link_ids.size)
    theta_of = np.zeros(lut.size)
    theta_of[bid] = np.asarray(bodies["theta"], dtype=float)

    def idx(ids):
        ids = np.asarray(ids, dtype=np.int64)
        ok = (ids >= 0) & (ids < lut.size)
        res = np.full(ids.shape, -1, dtype=np.int64)
        res[ok] = lut[ids[ok]]
        return res

    cl = np.asarray(contacts.get("link_id", []), dtype=np.int64)
    li = idx(cl)
    keep = li >= 0
    partner = np.asarray(contacts.get("partner_id", []), dtype=np.int64)[keep]
    cl, li = cl[keep], li[keep]
    px = np.asarray(contacts.get("px", []), float)[keep]
    fx, fy = _rot_to_local(theta_of[cl], np.asarray(contacts.get("fx", []), float)[keep],
                           np.asarray(contacts.get("fy", []), float)[keep])
    unknown = ~(np.isin(partner, list(RUNNING_SURFACE)) | (partner == GROUND) | (partner == SPROCKET))
    if np.any(unknown):
        raise ValueError(f"ContactForces: unknown partner_id {sorted(set(partner[unknown].tolist()))}")
    rs = np.isin(partner, list(RUNNING_SURFACE))
    out.update(r_link=li[rs], r_x=px[rs], r_fx=fx[rs], r_fy=fy[rs])
    gr = partner == GROUND
    k = np.argmin(np.abs(px[gr, None] - np.asarray(grouser_x)[None, :]), axis=1) if np.any(gr) else np.zeros(0, int)
    out.update(g_link=li[gr], g_k=k.astype(np.int64), g_fx=fx[gr], g_fy=fy[gr])
    sk = partner == SPROCKET
    b_link, b_site, b_fx, b_fy, b_grp = [li[sk]], [np.where(px[sk] > 0, 2, 1)], [fx[sk]], [fy[sk]], \
        [np.full(int(sk.sum()), _G["sprocket"])]
    # chain joints: force on body_i at its front pin, minus it on body_j at its rear pin
    bi = np.asarray(joints.get("body_i", []), dtype=np.int64)
    bj = np.asarray(joints.get("body_j", []), dtype=np.int64)
    chain = (bi >= FIRST_LINK) & (bi <= LAST_LINK) & (bj >= FIRST_LINK) & (bj <= LAST_LINK)
    bi, bj = bi[chain], bj[chain]
    jfx, jfy, jlx, jly = (np.asarray(joints.get(k, []), float)[chain] for k in ("fx", "fy", "fx_local", "fy_local"))
    ii, jj = idx(bi), idx(bj)
    fi, fj = ii >= 0, jj >= 0
    rx, ry = _rot_to_local(theta_of[bj[fj]], -jfx[fj], -jfy[fj])      # minus the force on body_i, body_j frame
    for lk, site, fxs, fys in ((ii[fi], 0, jlx[fi], jly[fi]), (jj[fj], 1, rx, ry)):
        b_link.append(lk)
        b_site.append(np.full(lk.size, site, np.int64))
        b_fx.append(fxs)
        b_fy.append(fys)
        b_grp.append(np.full(lk.size, _G["joint"]))
    out.update(b_link=np.concatenate(b_link).astype(np.int64), b_site=np.concatenate(b_site).astype(np.int64),
               b_fx=np.concatenate(b_fx), b_fy=np.concatenate(b_fy), b_grp=np.concatenate(b_grp).astype(np.int64))
    return out


@numba.njit(cache=True)
def _rail(acc, g, li, T, x0, dx, x, fx, fy):
    nx = T.shape[0]
    u = (x - x0) / dx
    u = min(max(u, 0.0), nx - 1.0)
    i = min(int(u), nx - 2)
    t = u - i
    for w in range(acc.shape[2]):
        acc[g, li, w] += (((1 - t) * T[i, 0, w] + t * T[i + 1, 0, w]) * fx
                          + ((1 - t) * T[i, 1, w] + t * T[i + 1, 1, w]) * fy)


@numba.njit(cache=True)
def _bearing(acc, g, li, T, inv, step, s, fx, fy):
    nd = T.shape[1]
    ang = math.atan2(fy, fx)
    if ang < 0.0:
        ang += 2.0 * math.pi
    k = min(int(ang / step), nd - 1)
    k1 = (k + 1) % nd
    a = inv[s, k, 0, 0] * fx + inv[s, k, 0, 1] * fy
    b = inv[s, k, 1, 0] * fx + inv[s, k, 1, 1] * fy
    for w in range(acc.shape[2]):
        acc[g, li, w] += a * T[s, k, w] + b * T[s, k1, w]


@numba.njit(cache=True)
def accumulate(acc, per_group, link_of, theta_of, row_of_link, b_theta, b_omega, b_ax, b_ay, b_alpha, gravity,
             c_link, c_partner, c_px, c_fx, c_fy, j_bi, j_bj, j_fx, j_fy, j_lx, j_ly, grouser_x,
             x0, dx, T_rail, T_ground, T_bear, inv, step, T_in, T_cf, T_g):
    """All loads of one instant into acc (n_groups, n_links, W); the compiled twin of
    classify_loads + table products. Returns the first unknown partner id, or 0."""
    W = acc.shape[2]
    G_ROLLER, G_GROUND, G_SPROCKET, G_JOINT, G_INERTIA, G_CENTRIFUGAL, G_GRAVITY = 0, 1, 2, 3, 4, 5, 6
    for li in range(row_of_link.size):
        r = row_of_link[li]
        c, s = math.cos(b_theta[r]), math.sin(b_theta[r])
        ax, ay = c * b_ax[r] + s * b_ay[r], -s * b_ax[r] + c * b_ay[r]
        gx, gy = -s * gravity, -c * gravity                 # (0, -g) ground -> link frame
        om2 = b_omega[r] * b_omega[r]
        gi = G_INERTIA if per_group else 0
        gc = G_CENTRIFUGAL if per_group else 0
        gv = G_GRAVITY if per_group else 0
        for w in range(W):
            acc[gi, li, w] += T_in[0, w] * ax + T_in[1, w] * ay + T_in[2, w] * b_alpha[r]
            acc[gc, li, w] += T_cf[w] * om2
            acc[gv, li, w] += T_g[0, w] * gx + T_g[1, w] * gy
    for n in range(c_link.size):
        body = c_link[n]
        if body < 0 or body >= link_of.size:
            continue
        li = link_of[body]
        if li < 0:
            continue
        c, s = math.cos(theta_of[body]), math.sin(theta_of[body])
        fx, fy = c * c_fx[n] + s * c_fy[n], -s * c_fx[n] + c * c_fy[n]
        partner = c_partner[n]
        if partner >= 4 and partner <= 12:
            _rail(acc, G_ROLLER if per_group else 0, li, T_rail, x0, dx, c_px[n], fx, fy)
        elif partner == 1:
            k = 0
            for kk in range(1, grouser_x.size):
                if abs(c_px[n] - grouser_x[kk]) < abs(c_px[n] - grouser_x[k]):
                    k = kk
            g = G_GROUND if per_group else 0
            for w in range(W):
                acc[g, li, w] += T_ground[k, 0, w] * fx + T_ground[k, 1, w] * fy
        elif partner == 3:
            _bearing(acc, G_SPROCKET if per_group else 0, li, T_bear, inv, step, 2 if c_px[n] > 0 else 1, fx, fy)
        else:
            return partner
    gj = G_JOINT if per_group else 0
    for n in range(j_bi.size):
        bi, bj = j_bi[n], j_bj[n]
        if bi < 13 or bi > 54 or bj < 13 or bj > 54:
            continue                                    # wheel pins
        lk = link_of[bi] if bi < link_of.size else -1
        if lk >= 0:
            _bearing(acc, gj, lk, T_bear, inv, step, 0, j_lx[n], j_ly[n])
        lj = link_of[bj] if bj < link_of.size else -1
        if lj >= 0:
            c, s = math.cos(theta_of[bj]), math.sin(theta_of[bj])
            _bearing(acc, gj, lj, T_bear, inv, step, 1, -(c * j_fx[n] + s * j_fy[n]), -(-s * j_fx[n] + c * j_fy[n]))
    return 0


