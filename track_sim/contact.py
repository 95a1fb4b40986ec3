"""Continuous contact forces on the track links (paper section 5, eq. 1): ``F = k delta + c delta'``,
never pulling (``F >= 0``), parameters per contact pair.

Three kinds of pairs, each with cheap candidate detection (a bounding-circle test before any
geometry):

* **sprocket teeth vs bushings.** Every link carries the bushing of its *front* pin, at
  ``(+pitch/2, pin_y)`` in its frame (so the bushing of joint (n, n+1) belongs to link n). The
  tooth space ``s`` (0..z-1) is centred at the sprocket angle ``theta_3 + s 2 pi / z``. In its local
  frame (t tangential, r radial from the sprocket centre) the three surfaces of Figure 8 are
  straight lines: the *seat* ``r = R_seat - r_b`` (a bushing whose pin centre is at the seat radius
  ``R_seat = p / (2 sin(2 pi / z))`` touches it), and the *left* and *right flanks*, inclined by
  ``flank_angle`` from the radial direction, ``flank_height`` tall, ``seat_clearance`` away from a
  seated bushing. A flank ends in a sharp tip, handled as a point (a rounded tip of zero radius).
  A bushing is tested against its nearest space and the flanks of both neighbours, so several
  teeth can touch several pins at once. Penetration of a bushing (radius r_b) into a surface
  line is ``r_b - distance(pin centre, line)``.
* **rollers and idler vs the running surface.** The running surface of a link is the segment
  ``y = rail_y, |x| <= rail_half_length`` (link frame) with rounded ends of zero radius; the
  penetration is ``R - distance(wheel centre, segment)``, counted only with the wheel on the inner
  side. Frictionless (the paper gives no friction there), so the wheels get no torque.
* **ground vs grouser tips.** The ground is the line ``y = 0``; each of the three tips
  ``(grouser_x[k], grouser_y)`` penetrates by ``-y_tip``. Friction is Coulomb, regularised near
  zero slip: ``f_t = -mu f_n v_t / sqrt(v_t^2 + eps^2)`` (``eps = friction_slip_speed``): smooth,
  no stick state, and within 1 % of Coulomb above ~7 eps of slip speed.

Reported per contact point: link, partner, the point on the link's surface (rail point, bushing
surface point along the normal, grouser tip) in the link frame, the force on the link (ground
frame), its normal component and the penetration.

Buffers: ``cf`` (MAX_CONTACTS, 13) floats, columns ``CF_*``; ``ci`` (MAX_CONTACTS, 4) ints
(link body, partner body, kind ``K_*``, tooth space or -1).
"""

from __future__ import annotations

import math

from numba import njit

from track_sim.model import (
    K_FLANK,
    K_GROUND,
    K_SEAT,
    K_TIP,
    K_TREAD,
    P_BUSH,
    P_CG,
    P_CLEAR,
    P_CR,
    P_CS,
    P_EPS,
    P_FLANKA,
    P_FLANKH,
    P_GROUND,
    P_GX0,
    P_GY,
    P_KG,
    P_KR,
    P_KS,
    P_MARGIN,
    P_MU,
    P_PINY,
    P_PITCH,
    P_RAILH,
    P_RAILY,
    P_RSEAT,
    P_SPROCKET_BODY,
    P_TEETH,
)

# float buffer columns
CF_RLX, CF_RLY, CF_RPX, CF_RPY, CF_NX, CF_NY, CF_DELTA, CF_K, CF_C, CF_MU, CF_FX, CF_FY, CF_FN = range(13)
N_CF = 13


@njit(cache=True)
def _push(cf, ci, n, link, partner, kind, space, rlx, rly, rpx, rpy, nx, ny, delta, k, c, mu):
    if n >= cf.shape[0]:
        return n + 1  # counted, not stored: the caller reports the overflow
    cf[n, CF_RLX] = rlx
    cf[n, CF_RLY] = rly
    cf[n, CF_RPX] = rpx
    cf[n, CF_RPY] = rpy
    cf[n, CF_NX] = nx
    cf[n, CF_NY] = ny
    cf[n, CF_DELTA] = delta
    cf[n, CF_K] = k
    cf[n, CF_C] = c
    cf[n, CF_MU] = mu
    cf[n, CF_FX] = 0.0
    cf[n, CF_FY] = 0.0
    cf[n, CF_FN] = 0.0
    ci[n, 0] = link
    ci[n, 1] = partner
    ci[n, 2] = kind
    ci[n, 3] = space
    return n + 1


@njit(cache=True)
def _ground(q, par, b, cf, ci, n):
    cb, sb = math.cos(q[b, 2]), math.sin(q[b, 2])
    gy = par[P_GY]
    for k in range(3):
        gx = par[P_GX0 + k]
        rx = cb * gx - sb * gy
        ry = sb * gx + cb * gy
        delta = -(q[b, 1] + ry)
        if delta > 0.0:
            n = _push(cf, ci, n, b, 0, K_GROUND, -1, rx, ry, q[b, 0] + rx, q[b, 1] + ry, 0.0, 1.0, delta,
                      par[P_KG], par[P_CG], par[P_MU])
    return n


@njit(cache=True)
def _tread(q, par, b, w, radius, cf, ci, n):
    """Wheel w (tread radius) against the running surface of link b."""
    cb, sb = math.cos(q[b, 2]), math.sin(q[b, 2])
    h, ry0 = par[P_RAILH], par[P_RAILY]
    ax = q[b, 0] + cb * (-h) - sb * ry0
    ay = q[b, 1] + sb * (-h) + cb * ry0
    ex, ey = cb, sb  # rail direction (link x axis), length 2h
    wx, wy = q[w, 0], q[w, 1]
    tau = (wx - ax) * ex + (wy - ay) * ey
    if tau < 0.0:
        tau = 0.0
    elif tau > 2.0 * h:
        tau = 2.0 * h
    qx, qy = ax + tau * ex, ay + tau * ey
    dx, dy = qx - wx, qy - wy
    dist = math.sqrt(dx * dx + dy * dy)
    if dist >= radius or dist == 0.0:
        return n
    # the wheel must be on the inner side of the running surface (link +y)
    if (wx - qx) * (-sb) + (wy - qy) * cb <= 0.0:
        return n
    nx, ny = dx / dist, dy / dist
    return _push(cf, ci, n, b, w, K_TREAD, -1, qx - q[b, 0], qy - q[b, 1], qx - wx, qy - wy, nx, ny,
                 radius - dist, par[P_KR], par[P_CR], 0.0)


@njit(cache=True)
def _sprocket(q, par, b, sp, cf, ci, n):
    """Teeth of the sprocket (body sp) against the bushing on link b's front pin."""
    cb, sb = math.cos(q[b, 2]), math.sin(q[b, 2])
    hp, py = 0.5 * par[P_PITCH], par[P_PINY]
    xx = q[b, 0] + cb * hp - sb * py  # pin centre
    xy = q[b, 1] + sb * hp + cb * py
    rb, rs = par[P_BUSH], par[P_RSEAT]
    dxs, dys = xx - q[sp, 0], xy - q[sp, 1]
    rho = math.sqrt(dxs * dxs + dys * dys)
    if rho > rs + par[P_FLANKH] + par[P_MARGIN]:
        return n
    z = par[P_TEETH]
    dphi = 2.0 * math.pi / z
    alpha, hf, clr = par[P_FLANKA], par[P_FLANKH], par[P_CLEAR]
    ca, sa = math.cos(alpha), math.sin(alpha)
    t0 = (rb + clr - rb * sa) / ca  # half width of the seat line
    lf = hf / ca  # flank length
    ang = math.atan2(dys, dxs) - q[sp, 2]
    s_near = int(math.floor(ang / dphi + 0.5))
    ks, cs = par[P_KS], par[P_CS]
    for ds in range(-1, 2):
        s = s_near + ds
        beta = q[sp, 2] + s * dphi
        erx, ery = math.cos(beta), math.sin(beta)
        etx, ety = -ery, erx
        t = dxs * etx + dys * ety
        r = dxs * erx + dys * ery
        space = s % int(z)
        if ds == 0 and abs(t) <= t0:  # seat
            delta = rs - r
            if 0.0 < delta < rb:
                n = _push(cf, ci, n, b, sp, K_SEAT, space, -erx * rb + xx - q[b, 0], -ery * rb + xy - q[b, 1],
                          xx - erx * rb - q[sp, 0], xy - ery * rb - q[sp, 1], erx, ery, delta, ks, cs, 0.0)
        for side in range(2):  # side 0: right flank (+t), side 1: left flank (-t)
            if (ds == -1 and side == 1) or (ds == 1 and side == 0):
                continue  # only the flanks of the neighbouring spaces that face this bushing
            sg = 1.0 if side == 0 else -1.0
            # local (t, r): base point (sg t0, rs - rb), direction (sg sa, ca), normal (-sg ca, sa)
            bt, br = sg * t0, rs - rb
            lt, lr = t - bt, r - br
            u = sg * sa * lt + ca * lr
            if u < 0.0:
                continue
            if u <= lf:
                dist = -sg * ca * lt + sa * lr
                delta = rb - dist
                if delta <= 0.0 or dist < -rb:
                    continue
                nt, nr = -sg * ca, sa
                kind = K_FLANK
            else:
                tt, tr = bt + lf * sg * sa, br + lf * ca
                vt, vr = t - tt, r - tr
                dist = math.sqrt(vt * vt + vr * vr)
                delta = rb - dist
                if delta <= 0.0 or dist == 0.0:
                    continue
                nt, nr = vt / dist, vr / dist
                kind = K_TIP
            nx = nt * etx + nr * erx
            ny = nt * ety + nr * ery
            px, py2 = xx - nx * rb, xy - ny * rb
            n = _push(cf, ci, n, b, sp, kind, space, px - q[b, 0], py2 - q[b, 1], px - q[sp, 0], py2 - q[sp, 1],
                      nx, ny, delta, ks, cs, 0.0)
    return n


@njit(cache=True)
def collect(q, par, links, wheels, wheel_r, cf, ci):
    """Contact geometry of every active contact point at positions q; returns their count."""
    n = 0
    sp = int(par[P_SPROCKET_BODY])
    ground = par[P_GROUND] > 0.5
    margin = par[P_MARGIN]
    h, ry0 = par[P_RAILH], par[P_RAILY]
    rail_reach = math.sqrt(h * h + ry0 * ry0) + margin
    tip_reach = 0.0
    for k in range(3):
        tip_reach = max(tip_reach, math.sqrt(par[P_GX0 + k] ** 2 + par[P_GY] ** 2))
    for li in range(links.shape[0]):
        b = links[li]
        if ground and q[b, 1] < tip_reach + margin:
            n = _ground(q, par, b, cf, ci, n)
        for wi in range(wheels.shape[0]):
            w = wheels[wi]
            dx, dy = q[b, 0] - q[w, 0], q[b, 1] - q[w, 1]
            reach = wheel_r[wi] + rail_reach
            if dx * dx + dy * dy < reach * reach:
                n = _tread(q, par, b, w, wheel_r[wi], cf, ci, n)
        if sp >= 0:
            n = _sprocket(q, par, b, sp, cf, ci, n)
    return n


@njit(cache=True)
def forces(v, n, par, cf, ci, Q):
    """Evaluate the ``n`` collected contacts at velocities v: store force columns and add the
    generalised forces to Q (nb, 3), on the link and (reaction) on the partner."""
    eps = par[P_EPS]
    for c in range(n):
        b, p = ci[c, 0], ci[c, 1]
        rlx, rly, rpx, rpy = cf[c, CF_RLX], cf[c, CF_RLY], cf[c, CF_RPX], cf[c, CF_RPY]
        vx = (v[b, 0] - v[b, 2] * rly) - (v[p, 0] - v[p, 2] * rpy)
        vy = (v[b, 1] + v[b, 2] * rlx) - (v[p, 1] + v[p, 2] * rpx)
        nx, ny = cf[c, CF_NX], cf[c, CF_NY]
        ddot = -(nx * vx + ny * vy)
        fn = cf[c, CF_K] * cf[c, CF_DELTA] + cf[c, CF_C] * ddot
        if fn < 0.0:
            fn = 0.0
        fx, fy = fn * nx, fn * ny
        mu = cf[c, CF_MU]
        if mu > 0.0:
            tx, ty = -ny, nx
            vt = tx * vx + ty * vy
            ft = -mu * fn * vt / math.sqrt(vt * vt + eps * eps)
            fx += ft * tx
            fy += ft * ty
        cf[c, CF_FX] = fx
        cf[c, CF_FY] = fy
        cf[c, CF_FN] = fn
        Q[b, 0] += fx
        Q[b, 1] += fy
        Q[b, 2] += rlx * fy - rly * fx
        Q[p, 0] -= fx
        Q[p, 1] -= fy
        Q[p, 2] -= rpx * fy - rpy * fx
