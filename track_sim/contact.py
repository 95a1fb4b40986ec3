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
* **ground vs grouser tips.** The ground is the terrain profile (:mod:`track_sim.terrain`; the
  line ``y = 0`` on a flat road) and its stones; each of the three tips ``(grouser_x[k],
  grouser_y)`` penetrates by its distance to the closest point of the profile (``-y_tip`` on a
  flat road), normal along it. A stone touches the grousers' envelope (the segment from the first
  to the last tip) by ``radius - distance from the stone's axis``, normal from the axis, with the
  roller pair's stiffness and damping (a rock is hard; the ground's stiffness is soil's). Ground
  that rises between the first and last tips more than the grousers' height (``plate_y -
  grouser_y``: a step's edge, a sharp crest) touches the shoe plate (:func:`_plate`), with the
  ground's law, on the tip line below its highest point.
  Friction is Coulomb, regularised near zero slip: ``f_t = -mu f_n v_t / sqrt(v_t^2 + eps^2)``
  (``eps = friction_slip_speed``): smooth, no stick state, and within 1 % of Coulomb above ~7 eps of slip speed.

Reported per contact point: link, partner, the point on the link's surface (rail point, bushing
surface point along the normal, grouser tip) in the link frame, the force on the link (ground
frame), its normal component and the penetration.

Buffers: ``cf`` (MAX_CONTACTS, 13) floats, columns ``CF_*``; ``ci`` (MAX_CONTACTS, 4) ints
(link body, partner body, kind ``K_*``, tooth space; for the ground the grouser 0-2, 3 + s for stone s,
3 + the number of stones for the shoe plate; else -1).
"""

from __future__ import annotations

import math

from track_sim._jit import leaf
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
    P_DG,
    P_DR,
    P_DS,
    P_EPS,
    P_FLANKA,
    P_FLANKH,
    P_GROUND,
    P_GX0,
    P_GY,
    P_KG,
    P_KR,
    P_KS,
    P_LAW,
    P_MARGIN,
    P_MAXPEN,
    P_MU,
    P_PINY,
    P_PITCH,
    P_PLATEY,
    P_RAILH,
    P_RAILR,
    P_RAILY,
    P_RSEAT,
    P_SPROCKET_BODY,
    P_TEETH,
    P_TIPR,
    P_TX0,
    P_TYMAX,
)
from track_sim.terrain import BIN, depth

# float buffer columns
CF_RLX, CF_RLY, CF_RPX, CF_RPY, CF_NX, CF_NY, CF_DELTA, CF_K, CF_C, CF_MU, CF_FX, CF_FY, CF_FN = range(13)
CF_DREF, CF_DDOT, CF_VT = 13, 14, 15  # Hunt-Crossley reference depth; penetration rate, slip speed (last forces())
N_CF = 16


@leaf
def _tread_geom(lx, ly, cb, sb, h, ry0, rr, wx, wy, radius):
    """Wheel (centre wx, wy; tread radius) against the running surface of a link at (lx, ly) with
    axes (cb, sb): the flat ``y = ry0, |x| <= h`` (link frame) and, beyond each end, an arc of
    radius ``rr`` tangent to it that turns away from the wheels (rr = 0: a sharp end, a point).
    Returns (penetration, contact point x, y); penetration <= 0: no contact."""
    ax = lx - cb * h - sb * ry0
    ay = ly - sb * h + cb * ry0
    tau = (wx - ax) * cb + (wy - ay) * sb
    if 0.0 <= tau <= 2.0 * h:  # the flat part: the closest point is the projection
        qx, qy = ax + tau * cb, ay + tau * sb
        dx, dy = wx - qx, wy - qy
        dist = math.sqrt(dx * dx + dy * dy)
        if dist >= radius or dist == 0.0 or dx * (-sb) + dy * cb <= 0.0:  # the wheel on the inner (+y) side
            return -1.0, qx, qy
        return radius - dist, qx, qy
    if tau > 2.0 * h:  # the front end
        ax, ay = ax + 2.0 * h * cb, ay + 2.0 * h * sb
    cx, cy = ax + rr * sb, ay - rr * cb  # centre of the end arc, rr inside the running surface
    dx, dy = wx - cx, wy - cy
    d = math.sqrt(dx * dx + dy * dy)
    if d == 0.0 or d >= radius + rr or dx * (-sb) + dy * cb <= 0.0:  # beyond the quarter arc: no contact
        return -1.0, cx, cy
    return radius + rr - d, cx + rr * dx / d, cy + rr * dy / d


@leaf
def _flank_geom(t, r, sg, t0, rs, rb, lf, ca, sa, rt):
    """Bushing centre at (t, r) in a tooth space's local frame against its flank on side sg (+1
    right, -1 left) and the flank's rounded tip (radius rt, tangent to the flank at its end; 0: a
    sharp tip, a point). Returns (penetration, normal t, normal r, kind); penetration <= 0: none."""
    bt, br = sg * t0, rs - rb  # flank base point; direction (sg sa, ca); normal (-sg ca, sa)
    lt, lr = t - bt, r - br
    u = sg * sa * lt + ca * lr
    if u < 0.0:
        return -1.0, 0.0, 0.0, K_FLANK
    if u <= lf:
        dist = -sg * ca * lt + sa * lr
        if dist < -rb:  # far behind the flank: the bushing is in the next space, not in this tooth
            return -1.0, 0.0, 0.0, K_FLANK
        return rb - dist, -sg * ca, sa, K_FLANK
    # beyond the flank: the tip circle, its centre rt behind the flank's end (inside the tooth)
    vt = t - (bt + lf * sg * sa - rt * (-sg * ca))
    vr = r - (br + lf * ca - rt * sa)
    dist = math.sqrt(vt * vt + vr * vr)
    if dist == 0.0:
        return -1.0, 0.0, 0.0, K_TIP
    return rb + rt - dist, vt / dist, vr / dist, K_TIP


@leaf
def _store(cf, ci, n, rlx, rly, rpx, rpy, nx, ny, delta, k, c, dref, mu, link, partner, kind, space):
    """Write contact n (if it fits in the buffers) and return n + 1 (the count goes on past the
    capacity, so the caller sees an overflow)."""
    if n < cf.shape[0]:
        cf[n, CF_RLX], cf[n, CF_RLY], cf[n, CF_RPX], cf[n, CF_RPY] = rlx, rly, rpx, rpy
        cf[n, CF_NX], cf[n, CF_NY], cf[n, CF_DELTA] = nx, ny, delta
        cf[n, CF_K], cf[n, CF_C], cf[n, CF_DREF], cf[n, CF_MU] = k, c, dref, mu
        ci[n, 0], ci[n, 1], ci[n, 2], ci[n, 3] = link, partner, kind, space
    return n + 1


@leaf
def _ground(par, M, b, lx, ly, cb, sb, cf, ci, n):
    """The three grouser tips of link b against the terrain profile and its stones
    (:mod:`track_sim.terrain`); friction along the surface, normal from the closest point."""
    gy = par[P_GY]
    reach = par[P_MAXPEN] + par[P_MARGIN]
    for k in range(3):
        gx = par[P_GX0 + k]
        rx = cb * gx - sb * gy
        ry = sb * gx + cb * gy
        px, py = lx + rx, ly + ry
        delta, nx, ny = depth(px, py, M.terrain_pts, M.terrain_ptr, M.terrain_seg, par[P_TX0], reach)
        if delta > 0.0:
            n = _store(cf, ci, n, rx, ry, px, py, nx, ny, delta, par[P_KG], par[P_CG], par[P_DG], par[P_MU], b, 0,
                       K_GROUND, k)
    # the grousers' envelope: the segment from the first to the last tip (stones and the plate)
    ax, ay = lx + cb * par[P_GX0] - sb * gy, ly + sb * par[P_GX0] + cb * gy
    ex, ey = lx + cb * par[P_GX0 + 2] - sb * gy, ly + sb * par[P_GX0 + 2] + cb * gy
    for s in range(M.stones.shape[0]):
        n = _stone(par, M.stones[s, 0], M.stones[s, 1], M.stones[s, 2], ax, ay, ex, ey, b, lx, ly, cf, ci, n, 3 + s)
    return _plate(par, M.terrain_pts, M.terrain_ptr, M.terrain_seg, par[P_TX0], ax, ay, ex, ey, b, lx, ly, cb, sb,
                  cf, ci, n, 3 + M.stones.shape[0])


@leaf
def _plate(par, pts, ptr, seg, x0, ax, ay, ex, ey, b, lx, ly, cb, sb, cf, ci, n, tag):
    """The ground between the first and last grouser tips (ax, ay), (ex, ey) of link b against its
    shoe plate: of the profile's vertices (a step's edge, a crest) between the tips (along them;
    candidates: the vertices of the segments in the bins over the tips' x, a contiguous run, each
    once), the one furthest above the tip line, if it is above the plate's
    underside (``plate_y - grouser_y`` above the tips) and within the link's height (below the
    running surface); none for a link whose underside faces up. Penetration: the depth above the
    plate, normal the link's +y, the ground's stiffness and damping. The
    force acts on the tip line below the point (the FE loads split it between the two tips either
    side, exactly); its moment arm about the plate differs by the grouser height times its
    tangential part (friction, mu = 0.1)."""
    allowance = par[P_PLATEY] - par[P_GY]
    if not allowance < math.inf or cb <= 0.0:          # no plate, or the link's underside faces up
        return n
    body = par[P_RAILY] - par[P_PLATEY]                 # a point further in is above the link, not in it
    xlo, xhi = min(ax, ex), max(ax, ex)
    nbins = ptr.shape[0] - 1
    b0 = min(max(int((xlo - x0) / BIN), 0), nbins - 1)
    b1 = min(max(int((xhi - x0) / BIN), 0), nbins - 1)
    if ptr[b1 + 1] <= ptr[b0]:
        return n
    dx, dy = ex - ax, ey - ay
    L2 = dx * dx + dy * dy
    best, bu = 0.0, 0.0
    # a bin lists its segments in ascending order and the polyline is ordered in x, so the segments
    # of bins b0..b1 run from the first of b0 to the last of b1: their vertices, each once
    for v in range(seg[ptr[b0]], seg[ptr[b1 + 1] - 1] + 2):
        px, py = pts[v, 0], pts[v, 1]
        u = ((px - ax) * dx + (py - ay) * dy) / L2                # along the tips, 0 .. 1 between them
        h = (px - ax) * -sb + (py - ay) * cb - allowance        # above the plate, along the link's +y
        if 0.0 < u < 1.0 and best < h < body:
            best, bu = h, u
    if best > 0.0:
        qx, qy = ax + bu * dx, ay + bu * dy
        n = _store(cf, ci, n, qx - lx, qy - ly, qx, qy, -sb, cb, best, par[P_KG], par[P_CG], par[P_DG], par[P_MU],
                   b, 0, K_GROUND, tag)
    return n


@leaf
def _stone(par, sx, sy, r, ax, ay, ex, ey, b, lx, ly, cf, ci, n, tag):
    """A stone (axis sx, sy, radius r) against the grousers of link b: the segment from the first
    grouser tip (ax, ay) to the last (ex, ey) (the grousers' envelope: a stone larger than the grouser spacing cannot
    pass between them), penetration ``r - distance(axis, segment)``, normal from the axis. A rock
    is as stiff as steel on steel: the roller pair's stiffness and damping (the ground's 1e6 N/m
    per tip is soil; under a roller's share of the weight a tip would sink through the stone)."""
    dx, dy = ex - ax, ey - ay
    L2 = dx * dx + dy * dy
    u = ((sx - ax) * dx + (sy - ay) * dy) / L2 if L2 > 0.0 else 0.0
    u = min(max(u, 0.0), 1.0)
    px, py = ax + u * dx, ay + u * dy
    ox, oy = px - sx, py - sy
    d2 = ox * ox + oy * oy
    if d2 < r * r and d2 > 0.0:
        d = math.sqrt(d2)
        n = _store(cf, ci, n, px - lx, py - ly, px, py, ox / d, oy / d, r - d, par[P_KR], par[P_CR], par[P_DR],
                   par[P_MU], b, 0, K_GROUND, tag)
    return n


@leaf
def _treads(q, par, wheels, wheel_r, b, lx, ly, cb, sb, rail_reach, cf, ci, n):
    """The running surface of link b against every tread wheel within reach."""
    h, ry0 = par[P_RAILH], par[P_RAILY]
    for wi in range(wheels.shape[0]):
        w = wheels[wi]
        wx, wy = q[w, 0], q[w, 1]
        reach = wheel_r[wi] + rail_reach
        if (lx - wx) ** 2 + (ly - wy) ** 2 >= reach * reach:
            continue
        delta, qx, qy = _tread_geom(lx, ly, cb, sb, h, ry0, par[P_RAILR], wx, wy, wheel_r[wi])
        if delta > 0.0:
            dist = wheel_r[wi] - delta
            n = _store(cf, ci, n, qx - lx, qy - ly, qx - wx, qy - wy, (qx - wx) / dist, (qy - wy) / dist, delta,
                       par[P_KR], par[P_CR], par[P_DR], 0.0, b, w, K_TREAD, -1)
    return n


@leaf
def _sprocket_constants(par):
    """The tooth geometry, once per collection: (dphi, cos/sin of the flank angle, cos/sin of
    dphi, seat half width t0, flank length lf, pin reach, link reach)."""
    hp, py, margin = 0.5 * par[P_PITCH], par[P_PINY], par[P_MARGIN]
    rb, z = par[P_BUSH], max(par[P_TEETH], 1.0)  # no sprocket (teeth 0): any value, unused
    dphi = 2.0 * math.pi / z
    ca, sa = math.cos(par[P_FLANKA]), math.sin(par[P_FLANKA])
    t0 = (rb + par[P_CLEAR] - rb * sa) / ca  # half width of the seat line (ca > 0: flank angle < 80 deg)
    lf = par[P_FLANKH] / ca  # flank length
    pin_reach = par[P_RSEAT] + par[P_FLANKH] + margin
    return (dphi, ca, sa, math.cos(dphi), math.sin(dphi), t0, lf, pin_reach,
            pin_reach + math.sqrt(hp * hp + py * py))


@leaf
def _sprocket(q, par, sp, tooth, b, lx, ly, cb, sb, cf, ci, n):
    """The bushing on link b's front pin against its nearest tooth space (seat and both flanks) and
    the facing flanks of the two neighbouring spaces; ``tooth``: :func:`_sprocket_constants`."""
    dphi, ca, sa, cd, sd, t0, lf, pin_reach, link_reach = tooth
    hp, py = 0.5 * par[P_PITCH], par[P_PINY]
    rb, rs, z = par[P_BUSH], par[P_RSEAT], par[P_TEETH]
    sx, sy = q[sp, 0], q[sp, 1]
    if (lx - sx) ** 2 + (ly - sy) ** 2 > link_reach * link_reach:
        return n
    xx, xy = lx + cb * hp - sb * py, ly + sb * hp + cb * py  # pin centre
    dxs, dys = xx - sx, xy - sy
    if dxs * dxs + dys * dys > pin_reach * pin_reach:
        return n
    s_near = int(math.floor((math.atan2(dys, dxs) - q[sp, 2]) / dphi + 0.5))
    beta = q[sp, 2] + s_near * dphi
    cn, sn = math.cos(beta), math.sin(beta)
    for ds in range(-1, 2):
        erx, ery = (cn, sn) if ds == 0 else (cn * cd - ds * sn * sd, sn * cd + ds * cn * sd)  # beta + ds dphi
        etx, ety = -ery, erx
        t, r = dxs * etx + dys * ety, dxs * erx + dys * ery
        for surf in range(3):  # 0 seat (own space only), 1 right flank, 2 left flank
            if surf == 0:
                if ds != 0 or abs(t) > t0:
                    continue
                delta, nt, nr, kind = rs - r, 0.0, 1.0, K_SEAT
                if delta >= rb:
                    continue
            else:
                if (ds == -1 and surf == 2) or (ds == 1 and surf == 1):
                    continue  # of the neighbouring spaces only the flanks facing this bushing
                delta, nt, nr, kind = _flank_geom(t, r, 1.0 if surf == 1 else -1.0, t0, rs, rb, lf, ca, sa,
                                                  par[P_TIPR])
            if delta <= 0.0:
                continue
            nx, ny = nt * etx + nr * erx, nt * ety + nr * ery
            px, pyy = xx - nx * rb, xy - ny * rb  # bushing surface point
            n = _store(cf, ci, n, px - lx, pyy - ly, px - sx, pyy - sy, nx, ny, delta, par[P_KS], par[P_CS],
                       par[P_DS], 0.0, b, sp, kind, (s_near + ds) % int(z))
    return n


@leaf
def collect(q, cs, M, cf, ci):
    """Contact geometry of every active contact point at positions q (trig ``cs``) of the model
    arrays M; returns their count (more than ``cf.shape[0]``: overflow, the extra ones are not
    stored)."""
    par, links, wheels, wheel_r = M.par, M.links, M.wheels, M.wheel_r
    n = 0
    sp = int(par[P_SPROCKET_BODY])
    ground = par[P_GROUND] > 0.5
    margin = par[P_MARGIN]
    rail_reach = math.sqrt((par[P_RAILH] + par[P_RAILR]) ** 2 + par[P_RAILY] ** 2) + margin
    tip_reach = 0.0
    for k in range(3):
        tip_reach = max(tip_reach, math.sqrt(par[P_GX0 + k] ** 2 + par[P_GY] ** 2))
    tooth = _sprocket_constants(par)
    for li in range(links.shape[0]):
        b = links[li]
        lx, ly = q[b, 0], q[b, 1]
        cb, sb = cs[b, 0], cs[b, 1]
        if ground and ly < par[P_TYMAX] + tip_reach + margin:
            n = _ground(par, M, b, lx, ly, cb, sb, cf, ci, n)
        n = _treads(q, par, wheels, wheel_r, b, lx, ly, cb, sb, rail_reach, cf, ci, n)
        if sp >= 0:
            n = _sprocket(q, par, sp, tooth, b, lx, ly, cb, sb, cf, ci, n)
    return n


@leaf
def forces(v, n, par, cf, ci, Q):
    """Evaluate the ``n`` collected contacts at velocities v: store force columns (and the
    penetration rate and slip speed) and add the generalised forces to Q (nb, 3), on the link and
    (reaction) on the partner. Normal force: ``k d + c d'`` (linear) or ``k d + c (d / d_ref) d'``
    (Hunt-Crossley), never pulling."""
    eps = par[P_EPS]
    hunt_crossley = par[P_LAW] > 0.5
    for c in range(n):
        b, p = ci[c, 0], ci[c, 1]
        rlx, rly, rpx, rpy = cf[c, CF_RLX], cf[c, CF_RLY], cf[c, CF_RPX], cf[c, CF_RPY]
        vx = (v[b, 0] - v[b, 2] * rly) - (v[p, 0] - v[p, 2] * rpy)
        vy = (v[b, 1] + v[b, 2] * rlx) - (v[p, 1] + v[p, 2] * rpx)
        nx, ny = cf[c, CF_NX], cf[c, CF_NY]
        ddot = -(nx * vx + ny * vy)
        damping = cf[c, CF_C] * (cf[c, CF_DELTA] / cf[c, CF_DREF] if hunt_crossley else 1.0)
        fn = cf[c, CF_K] * cf[c, CF_DELTA] + damping * ddot
        if fn < 0.0:
            fn = 0.0
        fx, fy = fn * nx, fn * ny
        mu = cf[c, CF_MU]
        tx, ty = -ny, nx
        vt = tx * vx + ty * vy
        if mu > 0.0:
            ft = -mu * fn * vt / math.sqrt(vt * vt + eps * eps)
            fx += ft * tx
            fy += ft * ty
        cf[c, CF_FX] = fx
        cf[c, CF_FY] = fy
        cf[c, CF_FN] = fn
        cf[c, CF_DDOT] = ddot
        cf[c, CF_VT] = vt
        Q[b, 0] += fx
        Q[b, 1] += fy
        Q[b, 2] += rlx * fy - rly * fx
        Q[p, 0] -= fx
        Q[p, 1] -= fy
        Q[p, 2] -= rpx * fy - rpy * fx
