"""Equations of motion and the time step (paper eqs. 7-11), compiled with numba.

Augmented form, centroidal body frames (diagonal mass ``M``)::

    M q'' + Cq^T lambda = Qe          Qe: gravity, contacts, pin damping, drawbar, slide springs
    Cq q''              = Qd          (eq. 10)

solved by the structured Schur complement ``S = Cq M^-1 Cq^T`` (:mod:`track_sim.banded`):
``S lambda = Cq M^-1 Qe - Qd``, ``q'' = M^-1 (Qe - Cq^T lambda)``.

**Integrator: RATTLE** (velocity Verlet for holonomic constraints; second order, symplectic and
exactly on the constraint manifold for conservative forces). One step h from (q, v, a), where
``a`` is the index-1 acceleration consistent with (q, v)::

    v_h  = v + h/2 a
    q1   = q + h v_h - M^-1 Cq(q)^T mu      Newton on mu until |C(q1, t+h)| < tol
    v_h  = (q1 - q) / h                     (exact RATTLE half-step velocity)
    v1   = v_h + h/2 M^-1 Qe(q1, v*) - M^-1 Cq(q1)^T nu     with Cq(q1) v1 = -C_t exactly
    a1   = index-1 accelerations at (q1, v1)                (eq. 11; reported, used next step)

The position projection (constraint stabilisation) is a quasi-Newton iteration on ``C(q) = 0``
along the RATTLE direction ``M^-1 Cq(q)^T`` with the factor of ``S(q)`` from the previous step; it
converges by ~1e-3 per iteration, to ``tol`` (default 1e-13 m) in one or two. The velocity
projection is exact (one linear solve). Velocity-dependent forces (contact damping, friction, pin
damping) inside the step use the predictor ``v* = v_h + h/2 a``. Accelerations, multipliers and
contact forces stored after the step are those of (q1, v1): one consistent instant, so that
``m a = sum of forces`` holds per body to solver precision.

Divergence (status codes ``S_*``) stops the kernel at the offending step: NaN, a penetration
beyond ``max_penetration``, a speed beyond ``max_speed``, a projection that does not converge, a
singular ``S``, or too many contacts.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from track_sim import banded, contact, events, joints, slides
from track_sim._jit import leaf
from track_sim.drive import drive_advance, drive_targets
from track_sim.model import (
    D_OMEGA,
    K_SEAT,
    P_CHASSIS_BODY,
    P_CONTACTS,
    P_DRAWBAR,
    P_DRAWEPS,
    P_GRAVITY,
    P_INV0,
    P_KINK,
    P_LOADX,
    P_LOADY,
    P_MAXIT,
    P_MAXPEN,
    P_MAXSPEED,
    P_SUBSTEPS,
    P_TEETH,
    P_TOL,
)

__all__ = ["prepare", "advance", "export", "applied_forces", "accelerations"]

S_OK, S_NAN, S_PENETRATION, S_SPEED, S_PROJECTION, S_SINGULAR, S_OVERFLOW = range(7)
STATUS_NAMES = ("ok", "nan", "penetration", "speed", "constraint projection", "singular constraints",
                "contact buffer overflow")

# integer counters: step, status, status body, status partner, skip count, first skip step,
# first skip body, projection iterations (total), max iterations in one step
I_STEP, I_STATUS, I_BODY, I_PARTNER, I_SKIPS, I_SKIP_STEP, I_SKIP_BODY, I_ITERS, I_MAXITERS = range(9)
# contact events (track_sim.events): instants in S.hist (0-2), steps redone as sub-steps
I_HIST, I_REDONE = 9, 10
N_COUNTERS = 11
# float scalars: time, dt, status value, max constraint violation after projection (this run)
F_T, F_DT, F_VALUE, F_MAXVIOL = range(4)
N_SCALARS = 4
# energy accounting (J, integrated with the trapezoid rule over each step from the consistent
# instants): work of the drive and the drawbar on the system, energy dissipated by the contact
# damping (normal force less its elastic part k delta, times -delta', clipping included), by
# friction, by the pin dampers and by the slide dampers, work of the external chassis load; then
# the powers of the last instant; E_VALID 1 once they are set. (The slide springs are
# conservative: their energy is a state function, track_sim.slides.spring_energy.)
E_W_DRIVE, E_W_DRAWBAR, E_D_DAMP, E_D_FRIC, E_D_PIN, E_W_EXT, E_D_SLIDE = range(7)
N_WORK = 7
E_P0 = N_WORK
E_VALID = 2 * N_WORK
N_ENERGY = 2 * N_WORK + 1


@leaf
def applied_forces(M, S, n, Q):
    """Qe: gravity, the ``n`` collected contact forces, pin damping, drawbar, slide springs (at
    the state's v)."""
    v, par, drive = S.v, M.par, S.drive
    Q[:, :] = 0.0
    grav = par[P_GRAVITY]
    for b in range(M.m.shape[0]):
        Q[b, 1] -= M.m[b] * grav
    if n > 0:
        contact.forces(v, n, par, S.cf, S.ci, Q)
    for k in range(M.jb.shape[0]):
        c = M.jdamp[k]
        if c > 0.0:
            i, j = M.jb[k, 0], M.jb[k, 1]
            tq = c * (v[j, 2] - v[i, 2])
            Q[i, 2] += tq
            Q[j, 2] -= tq
    ch = int(par[P_CHASSIS_BODY])
    if ch >= 0 and par[P_DRAWBAR] > 0.0:
        w = drive[D_OMEGA]
        e = par[P_DRAWEPS]
        Q[ch, 0] -= par[P_DRAWBAR] * w / math.sqrt(w * w + e * e)
    if ch >= 0:
        fx, fy, mz = _external(S.q, S.ext, par, ch)
        Q[ch, 0] += fx
        Q[ch, 1] += fy
        Q[ch, 2] += mz
    slides.add_forces(M, S, Q)


@leaf
def _external(q, ext, par, ch):
    """The external chassis wrench ``ext`` (chassis frame: force at the load point P_LOADX/Y, and a
    moment) in the ground frame about the chassis centre of mass: (fx, fy, mz)."""
    c, s = math.cos(q[ch, 2]), math.sin(q[ch, 2])
    fx, fy = c * ext[0] - s * ext[1], s * ext[0] + c * ext[1]
    rx, ry = c * par[P_LOADX] - s * par[P_LOADY], s * par[P_LOADX] + c * par[P_LOADY]
    return fx, fy, ext[2] + rx * fy - ry * fx


@leaf
def accelerations(M, S, cs, Q, tau_dd, rhs, tmp):
    """Index-1 solve at (q, v) with S already factored in ``band``: lam, a (eq. 11)."""
    W, lam, a = M.W, S.lam, S.a
    for b in range(W.shape[0]):
        tmp[b, 0] = W[b, 0] * Q[b, 0]
        tmp[b, 1] = W[b, 1] * Q[b, 1]
        tmp[b, 2] = W[b, 2] * Q[b, 2]
    joints.jac_times(S.g, M.ent_row, M.ent_body, tmp, lam)
    joints.accel_rhs(cs, S.v, M.jb, M.ju, M.jrow, M.db, M.drow, tau_dd, rhs)
    slides.accel_rhs(S.q, cs, S.v, M.sb, M.su, M.srow, rhs)
    for r in range(lam.shape[0]):
        lam[r] -= rhs[r]
    banded.solve(S.band, M.groups, S.aux, lam)
    joints.jac_t_times(S.g, M.ent_row, M.ent_body, lam, tmp)
    for b in range(W.shape[0]):
        a[b, 0] = W[b, 0] * (Q[b, 0] - tmp[b, 0])
        a[b, 1] = W[b, 1] * (Q[b, 1] - tmp[b, 1])
        a[b, 2] = W[b, 2] * (Q[b, 2] - tmp[b, 2])


@leaf
def _factor_and_collect(M, S, cs):
    """Jacobian, factor of S and contact geometry at the state's q (trig ``cs``). Returns a status."""
    joints.jacobian_entries(cs, M.jb, M.ju, M.db, S.g)
    slides.jacobian(S.q, cs, M.sb, M.su, 4 * M.jb.shape[0] + 2 * M.db.shape[0], S.g)
    banded.assemble(S.g, M.ent_row, M.body_ptr, M.body_ent, M.W, M.row_hub, S.band)
    bad = banded.factor(S.band, M.groups, S.aux, M.W)
    if bad >= 0:
        S.ints[I_STATUS] = S_SINGULAR
        S.ints[I_BODY] = bad
        return S_SINGULAR
    n = 0
    if M.par[P_CONTACTS] > 0.5:
        n = contact.collect(S.q, cs, M, S.cf, S.ci)
    if n > S.cf.shape[0]:
        S.ints[I_STATUS] = S_OVERFLOW
        S.ints[I_BODY] = -1
        S.flts[F_VALUE] = n
        return S_OVERFLOW
    S.ncont[0] = n
    return S_OK


@njit(cache=True)
def prepare(M, S):
    """Factor S at q and compute the consistent accelerations of (q, v). Returns a status code."""
    nb = M.W.shape[0]
    nd = M.db.shape[0]
    tau, tau_d, tau_dd = np.zeros(max(nd, 1)), np.zeros(max(nd, 1)), np.zeros(max(nd, 1))
    drive_targets(S.drive, nd, tau, tau_d, tau_dd)
    cs = np.empty((nb, 2))
    joints.trig(S.q, cs)
    st = _factor_and_collect(M, S, cs)
    if st != S_OK:
        return st
    Q = np.zeros((nb, 3))
    applied_forces(M, S, S.ncont[0], Q)
    accelerations(M, S, cs, Q, tau_dd, np.zeros(S.lam.shape[0]), np.zeros((nb, 3)))
    p = np.empty(N_WORK)  # the powers of this (consistent) instant open the next step's trapezoid
    _powers(M, S, S.ncont[0], p)
    S.work[E_P0:E_P0 + N_WORK] = p
    S.work[E_VALID] = 1.0
    return S_OK


@leaf
def _check(M, S, ncont):
    """Divergence checks after a step (NaN, speed, penetration) and the engagement invariant."""
    q, v, par, links, cf, ci, ints, flts = S.q, S.v, M.par, M.links, S.cf, S.ci, S.ints, S.flts
    nb = q.shape[0]
    for b in range(nb):
        for k in range(3):
            if not (math.isfinite(q[b, k]) and math.isfinite(v[b, k])):
                ints[I_STATUS] = S_NAN
                ints[I_BODY] = b
                flts[F_VALUE] = q[b, k] if not math.isfinite(q[b, k]) else v[b, k]
                return S_NAN
    vmax = par[P_MAXSPEED]
    for b in range(nb):
        sp = math.sqrt(v[b, 0] * v[b, 0] + v[b, 1] * v[b, 1])
        if sp > vmax:
            ints[I_STATUS] = S_SPEED
            ints[I_BODY] = b
            flts[F_VALUE] = sp
            return S_SPEED
    pmax = par[P_MAXPEN]
    for c in range(ncont):
        if cf[c, contact.CF_DELTA] > pmax:
            ints[I_STATUS] = S_PENETRATION
            ints[I_BODY] = ci[c, 0]
            ints[I_PARTNER] = ci[c, 1]
            flts[F_VALUE] = cf[c, contact.CF_DELTA]
            return S_PENETRATION
    # engagement invariant: a bushing seated in space s must have (s - 2 (chain index + 1)) % z = inv0
    if links.shape[0] > 0:
        z = int(par[P_TEETH])
        inv0 = int(par[P_INV0])
        l0 = links[0]
        for c in range(ncont):
            if ci[c, 2] == K_SEAT:
                k = ci[c, 0] - l0
                if (ci[c, 3] - 2 * (k + 1)) % z != inv0:
                    if ints[I_SKIPS] == 0:
                        ints[I_SKIP_STEP] = ints[I_STEP]
                        ints[I_SKIP_BODY] = ci[c, 0]
                    ints[I_SKIPS] += 1
    return S_OK


@leaf
def _project_positions(M, S, cs, tau, C, tmp):
    """Quasi-Newton projection of q onto C(q, t) = 0 along M^-1 Cq(q0)^T with the factor of the
    step's start (``cs``: trig of q, kept current). Returns (converged, final max |C|; a NaN sticks)."""
    q, W, nb, nr = S.q, M.W, M.W.shape[0], C.shape[0]
    tol, maxit = M.par[P_TOL], int(M.par[P_MAXIT])
    err = 0.0
    for it in range(maxit + 1):
        joints.residual(q, cs, M.jb, M.ju, M.jrow, M.db, M.drow, tau, C)
        slides.residual(q, cs, M.sb, M.su, M.srow, C)
        err = 0.0
        for r in range(nr):
            e = abs(C[r])
            if e > err or e != e:  # a NaN sticks (max() would drop it)
                err = e
        if not math.isfinite(err):
            return False, err
        if err < tol:
            S.ints[I_ITERS] += it
            S.ints[I_MAXITERS] = max(S.ints[I_MAXITERS], it)
            S.flts[F_MAXVIOL] = max(S.flts[F_MAXVIOL], err)
            return True, err
        if it == maxit:
            break
        banded.solve(S.band, M.groups, S.aux, C)
        joints.jac_t_times(S.g, M.ent_row, M.ent_body, C, tmp)
        for b in range(nb):
            for k in range(3):
                tmp[b, k] *= -W[b, k]
                q[b, k] += tmp[b, k]
        joints.trig_update(q, tmp, cs)
    return False, err


@leaf
def _project_velocities(M, S, tau_d, C, rhs, tmp):
    """Exact velocity projection: Cq v = -C_t (one solve with the current factor)."""
    v, W = S.v, M.W
    joints.jac_times(S.g, M.ent_row, M.ent_body, v, C)
    joints.velocity_rhs(M.jrow, M.drow, tau_d, rhs)
    slides.velocity_rhs(M.srow, rhs)
    for r in range(C.shape[0]):
        C[r] -= rhs[r]
    banded.solve(S.band, M.groups, S.aux, C)
    joints.jac_t_times(S.g, M.ent_row, M.ent_body, C, tmp)
    for b in range(W.shape[0]):
        for k in range(3):
            v[b, k] -= W[b, k] * tmp[b, k]


@leaf
def _powers(M, S, n, out):
    """Powers (W) of the consistent instant: drive and drawbar work rates on the system, and the
    dissipation rates of contact damping, friction, pin damping and slide damping (>= 0 when
    dissipating); layout E_* (N_WORK)."""
    v, par, cf = S.v, M.par, S.cf
    p_drive = 0.0
    for d in range(M.db.shape[0]):  # a driver's constraint force does work -lam C_t = lam tau'
        i, j = M.db[d, 0], M.db[d, 1]
        p_drive -= S.lam[M.drow[d]] * (v[i, 2] - v[j, 2])
    p_drawbar = 0.0
    ch = int(par[P_CHASSIS_BODY])
    if ch >= 0 and par[P_DRAWBAR] > 0.0:
        w, e = S.drive[D_OMEGA], par[P_DRAWEPS]
        p_drawbar = -par[P_DRAWBAR] * w / math.sqrt(w * w + e * e) * v[ch, 0]
    p_damp = p_fric = 0.0
    for c in range(n):
        fn = cf[c, contact.CF_FN]
        p_damp += (fn - cf[c, contact.CF_K] * cf[c, contact.CF_DELTA]) * cf[c, contact.CF_DDOT]
        ft = -cf[c, contact.CF_FX] * cf[c, contact.CF_NY] + cf[c, contact.CF_FY] * cf[c, contact.CF_NX]
        p_fric -= ft * cf[c, contact.CF_VT]
    p_pin = 0.0
    for k in range(M.jb.shape[0]):
        dw = v[M.jb[k, 1], 2] - v[M.jb[k, 0], 2]
        p_pin += M.jdamp[k] * dw * dw
    p_ext = 0.0
    if ch >= 0:
        fx, fy, mz = _external(S.q, S.ext, par, ch)
        p_ext = fx * v[ch, 0] + fy * v[ch, 1] + mz * v[ch, 2]
    out[0], out[1], out[2], out[3], out[4], out[5] = p_drive, p_drawbar, p_damp, p_fric, p_pin, p_ext
    out[E_D_SLIDE] = slides.damping_power(M, S)


@leaf
def _account(M, S, n, h, p):
    """Add this step's work and dissipation (trapezoid between the last instant and this one);
    ``p``: scratch (N_WORK,)."""
    E = S.work
    _powers(M, S, n, p)
    if E[E_VALID] > 0.5:
        for k in range(N_WORK):
            E[k] += 0.5 * h * (E[E_P0 + k] + p[k])
    for k in range(N_WORK):
        E[E_P0 + k] = p[k]
    E[E_VALID] = 1.0


@leaf
def _record(M, S, R, n, div):
    """Append this instant to the step record R (if it has room; see StepRecord); ``div``: 1 for a
    step of dt, K for a sub-step of dt / K."""
    k = R.count[0]
    if k >= R.links.shape[0]:
        return
    q, v, a, lam = S.q, S.v, S.a, S.lam
    for li in range(M.links.shape[0]):
        b = M.links[li]
        jk = R.front_joint[li]
        row = R.links[k, li]
        row[0], row[1], row[2], row[3], row[4] = q[b, 2], v[b, 2], a[b, 0], a[b, 1], a[b, 2]
        row[5], row[6] = -lam[M.jrow[jk]], -lam[M.jrow[jk] + 1]
        row[7] = M.jdamp[jk] * (v[M.jb[jk, 1], 2] - v[M.jb[jk, 0], 2])
    c0 = R.contact_end[k - 1] if k > 0 else 0
    m = min(n, R.contact_ids.shape[0] - c0)
    for c in range(m):
        b = S.ci[c, 0]
        cb, sb = math.cos(q[b, 2]), math.sin(q[b, 2])
        rx, ry = S.cf[c, contact.CF_RLX], S.cf[c, contact.CF_RLY]
        R.contact_ids[c0 + c, 0], R.contact_ids[c0 + c, 1] = b + 1, S.ci[c, 1] + 1
        R.contact_vals[c0 + c, 0], R.contact_vals[c0 + c, 1] = cb * rx + sb * ry, -sb * rx + cb * ry
        R.contact_vals[c0 + c, 2], R.contact_vals[c0 + c, 3] = S.cf[c, contact.CF_FX], S.cf[c, contact.CF_FY]
    R.contact_end[k] = c0 + m
    R.divisions[k] = div
    R.count[0] = k + 1


@leaf
def _step(M, S, h, q0, vh, Q, tmp, C, rhs, cs, pw, tau, tau_d, tau_dd):
    """One RATTLE step of length h from the current instant (see module doc), with its work and
    dissipation accounted; the step counter is the caller's. Returns a status code."""
    nb = M.W.shape[0]
    nd = M.db.shape[0]
    q, v, a, W, ints, flts = S.q, S.v, S.a, M.W, S.ints, S.flts
    t1 = flts[F_T] + h
    for b in range(nb):  # half kick, drift
        for k in range(3):
            q0[b, k] = q[b, k]
            vh[b, k] = v[b, k] + 0.5 * h * a[b, k]
            q[b, k] = q[b, k] + h * vh[b, k]
    drive_advance(S.drive, M.profile, t1, h)
    drive_targets(S.drive, nd, tau, tau_d, tau_dd)
    joints.trig(q, cs)
    converged, err = _project_positions(M, S, cs, tau, C, tmp)
    flts[F_T] = t1
    if not converged:
        st = _check(M, S, 0)
        if st != S_OK:
            return st
        ints[I_STATUS] = S_PROJECTION
        ints[I_BODY] = -1
        flts[F_VALUE] = err
        return S_PROJECTION
    for b in range(nb):  # exact RATTLE half-step velocity
        for k in range(3):
            vh[b, k] = (q[b, k] - q0[b, k]) / h
    st = _factor_and_collect(M, S, cs)  # Jacobian, factor, contacts at q1
    if st != S_OK:
        return st
    n = S.ncont[0]
    for b in range(nb):  # predictor velocity for the velocity-dependent forces
        for k in range(3):
            v[b, k] = vh[b, k] + 0.5 * h * a[b, k]
    applied_forces(M, S, n, Q)
    for b in range(nb):  # second half kick
        for k in range(3):
            v[b, k] = vh[b, k] + 0.5 * h * W[b, k] * Q[b, k]
    _project_velocities(M, S, tau_d, C, rhs, tmp)
    applied_forces(M, S, n, Q)  # consistent accelerations, multipliers and forces of (q1, v1)
    accelerations(M, S, cs, Q, tau_dd, rhs, tmp)
    st = _check(M, S, n)
    if st != S_OK:
        return st
    _account(M, S, n, h, pw)
    return S_OK


@njit(cache=True)
def advance(nsteps, M, S, R, B):
    """Integrate ``nsteps`` RATTLE steps in place (see module doc), accounting work and
    dissipation (``S.work``) and recording each step into ``R`` (a StepRecord; one with no room
    records nothing). With ``P_SUBSTEPS`` K > 1, a step at a contact event
    (:func:`track_sim.events.redo`) is integrated again from its start (saved in ``B``, a
    StateArrays of the same shapes) as K sub-steps of dt / K, each recorded; the step counter
    and the clock still advance by one step of dt. Returns a status code (``S_OK`` or the
    divergence that stopped it; ``S.ints``/``S.flts`` say where)."""
    nb = M.W.shape[0]
    nd = M.db.shape[0]
    nr = S.lam.shape[0]
    ints, flts = S.ints, S.flts
    h = flts[F_DT]
    q0, vh, Q, tmp = np.empty((nb, 3)), np.empty((nb, 3)), np.empty((nb, 3)), np.empty((nb, 3))
    C, rhs = np.empty(nr), np.empty(nr)
    cs = np.empty((nb, 2))
    pw = np.empty(N_WORK)
    tau, tau_d, tau_dd = np.zeros(max(nd, 1)), np.zeros(max(nd, 1)), np.zeros(max(nd, 1))
    K = int(M.par[P_SUBSTEPS])
    kink = M.par[P_KINK]
    cur = np.zeros((M.links.shape[0], 4))
    pa, pb = np.empty(S.ci.shape[0], np.int64), np.empty(S.ci.shape[0], np.int64)
    for _ in range(nsteps):
        if K > 1:
            events.save(S, B)
        ints[I_STEP] += 1
        st = _step(M, S, h, q0, vh, Q, tmp, C, rhs, cs, pw, tau, tau_d, tau_dd)
        if st != S_OK:
            return st
        if K > 1:
            events.link_forces(M, S, R.front_joint, cur)
            if events.redo(M, S, B, R.front_joint, kink, ints[I_HIST], cur, pa, pb):
                events.restore(S, B)
                ints[I_STEP] += 1
                ints[I_REDONE] += 1
                t0 = flts[F_T]
                for _j in range(K):
                    st = _step(M, S, h / K, q0, vh, Q, tmp, C, rhs, cs, pw, tau, tau_d, tau_dd)
                    if st != S_OK:
                        return st
                    _record(M, S, R, S.ncont[0], K)
                flts[F_T] = t0 + h  # the step grid stays exact
                events.link_forces(M, S, R.front_joint, cur)
            else:
                _record(M, S, R, S.ncont[0], 1)
            events.push_history(S, cur)
            ints[I_HIST] = min(ints[I_HIST] + 1, 2)
        else:
            _record(M, S, R, S.ncont[0], 1)
    return S_OK


@njit(cache=True)
def export(M, S):
    """Snapshot columns of the current instant as fresh arrays: bodies (9, nb) = x y theta vx vy
    omega ax ay alpha; contacts (6, n) = px py (link frame) fx fy normal_force penetration and
    contact ids (3, n) = link body, partner body, kind; joints (5, nj + ns) = fx fy (reaction on
    body_i, ground frame) fx_local fy_local (body_i frame) torque (moment on body_i from body_j
    about z: the pin damping), the revolute joints then the slides (body_i = the slider; its
    force is the whole mount's: the constraint's normal force plus the spring-damper's)."""
    q, v, a, lam, cf, ci = S.q, S.v, S.a, S.lam, S.cf, S.ci
    jb, jrow = M.jb, M.jrow
    nb = q.shape[0]
    bodies = np.empty((9, nb))
    for b in range(nb):
        for k in range(3):
            bodies[k, b] = q[b, k]
            bodies[3 + k, b] = v[b, k]
            bodies[6 + k, b] = a[b, k]
    n = S.ncont[0]
    con = np.empty((6, n))
    cid = np.empty((3, n), np.int64)
    for c in range(n):
        b = ci[c, 0]
        cb, sb = math.cos(q[b, 2]), math.sin(q[b, 2])
        rx, ry = cf[c, contact.CF_RLX], cf[c, contact.CF_RLY]
        con[0, c] = cb * rx + sb * ry
        con[1, c] = -sb * rx + cb * ry
        con[2, c] = cf[c, contact.CF_FX]
        con[3, c] = cf[c, contact.CF_FY]
        con[4, c] = cf[c, contact.CF_FN]
        con[5, c] = cf[c, contact.CF_DELTA]
        cid[0, c] = b
        cid[1, c] = ci[c, 1]
        cid[2, c] = ci[c, 2]
    nj = jb.shape[0]
    jf = np.empty((5, nj + M.sb.shape[0]))
    for k in range(nj):
        fx, fy = -lam[jrow[k]], -lam[jrow[k] + 1]
        th = q[jb[k, 0], 2]
        c, s = math.cos(th), math.sin(th)
        jf[0, k] = fx
        jf[1, k] = fy
        jf[2, k] = c * fx + s * fy
        jf[3, k] = -s * fx + c * fy
        jf[4, k] = M.jdamp[k] * (v[jb[k, 1], 2] - v[jb[k, 0], 2])
    slides.mount_forces(M, S, 4 * nj + 2 * M.db.shape[0], jf, nj)
    return bodies, con, cid, jf
