"""The planar multibody model as flat arrays (what the compiled kernels read).

A :class:`Model` is built once (by :class:`track_sim.vehicle.Vehicle`, or by
:func:`hanging_chain` for the conservative check) and never changes while simulating. It holds:

* bodies: inverse mass ``W`` (nb, 3) = (1/m, 1/m, 1/J) (zeros = fixed body, e.g. the ground) and
  the mass ``m`` (nb,) for gravity;
* revolute joints ``jb`` (nj, 2) = (body_i, body_j), ``ju`` (nj, 4) = joint point in body_i's frame
  and in body_j's frame (m); constraint ``R_i + A_i u_i - R_j - A_j u_j = 0``; rows ``jrow``;
* angle drivers ``db`` (nd, 2): ``theta_i - theta_j - tau_d(t) = 0``; rows ``drow``;
* slides (prismatic joints) ``sb`` (ns, 2) = (slider, guide), ``su`` (ns, 4) = a point of the
  line and its unit direction in the guide's frame (see :mod:`track_sim.joints`); rows ``srow``;
  ``sk`` (ns, 3) = stiffness (N/m), preload (N), damping (N s/m) of a spring-damper along each
  slide, pushing the slider along +e with ``preload - stiffness s - damping s'``;
* the sparse constraint Jacobian as *entries* (one per constraint row and body it touches), the
  body -> entries index (CSR) and the row *groups*: independent diagonal blocks of
  ``S = Cq M^-1 Cq^T``, each banded with its own half bandwidth (see :mod:`track_sim.banded`);
* contact geometry: which bodies are links, which are wheels, and the float parameter vector
  ``par`` laid out by the ``P_*`` indices below.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from track_sim.terrain import Terrain, flat_terrain

_FLAT = flat_terrain()

# ---- layout of the float parameter vector `par` (module constants are compile-time in numba) ----
P_GRAVITY = 0
P_TOL = 1  # position projection tolerance (m, rad)
P_MAXIT = 2  # max Newton iterations of the position projection
P_MAXPEN = 3  # divergence bound on penetration (m)
P_MAXSPEED = 4  # divergence bound on body speed (m/s)
P_CONTACTS = 5  # 1.0: wheel/sprocket/ground contacts on
P_PITCH = 6
P_PINY = 7
P_RAILY = 8
P_RAILH = 9
P_BUSH = 10  # bushing radius
P_GY = 11  # grouser tip y
P_GX0 = 12  # grouser tip x, 3 entries (12, 13, 14)
P_RSEAT = 15  # sprocket seat (pin-centre) radius
P_TEETH = 16
P_FLANKA = 17  # flank angle from the radial direction (rad)
P_FLANKH = 18  # flank height above the seat line (m)
P_CLEAR = 19  # clearance bushing - flank when seated (m)
P_KS = 20  # sprocket stiffness, damping
P_CS = 21
P_KR = 22  # rollers and idler
P_CR = 23
P_KG = 24  # ground (per tip)
P_CG = 25
P_MU = 26  # ground Coulomb coefficient
P_EPS = 27  # friction regularisation slip speed (m/s)
P_DRAWBAR = 28  # resisting force on the chassis at full drive (N)
P_DRAWEPS = 29  # drive speed (rad/s) regularising the drawbar sign
P_GROUND = 30  # 1.0: ground contact on
P_MARGIN = 31  # candidate search margin (m)
P_SPROCKET_BODY = 32  # body index of the sprocket (-1: none)
P_CHASSIS_BODY = 33  # body index of the chassis (-1: none)
P_INV0 = 34  # engagement invariant (seat index - 2 pin index) mod teeth at assembly
P_LAW = 35  # normal force law: 0 linear k d + c d', 1 Hunt-Crossley k d + c (d / d_ref) d'
P_DS = 36  # Hunt-Crossley reference depths d_ref (m): sprocket, rollers/idler, ground
P_DR = 37
P_DG = 38
P_RAILR = 39  # radius of the rounded ends of the running surface (m)
P_TIPR = 40  # radius of the rounded tooth tips (m)
P_LOADX = 41  # point of the external chassis load, chassis frame (m)
P_LOADY = 42
P_TX0 = 43  # terrain lookup: x of the first bin (m)
P_TYMAX = 44  # terrain: highest point of ground and stones (m)
P_SUBSTEPS = 45  # contact events (track_sim.events): a step at one is redone as this many sub-steps (1: never)
P_KINK = 46  # a link force leaving the line through the last two instants by more than this is one (N; 0: off)
P_ONSET = 47  # a contact that starts or ends is one if its force on either side of the step exceeds this (N; 0: every)
P_PLATEY = 48  # underside of the shoe plate, link frame (m; +inf: no plate contact)
N_PAR = 49

# ---- layout of the drive state vector `drive` ----
D_MODE = 0  # 0 hold, 1 profile (cosine ramps, ModelArrays.profile), 2 follow command with bounded acceleration
D_PHI = 1  # forward sprocket rotation relative to the chassis (rad), at the current step
D_OMEGA = 2  # its rate (rad/s)
D_ACC = 3  # its acceleration (rad/s^2) from the current step on
D_CMD = 4  # commanded speed (rad/s), mode 2
D_AMAX = 5  # acceleration bound (rad/s^2), mode 2
D_T0 = 6  # profile: start time (s)
D_RAMP = 7  # profile: ramp duration of the first segment (s)
D_W0 = 8  # profile: target speed of the current segment (rad/s)
D_REL0 = 9  # sprocket angle relative to the chassis at phi = 0 (rad)
N_DRIVE = 10

# contact kinds (column of the integer contact buffer)
K_GROUND, K_TREAD, K_SEAT, K_FLANK, K_TIP = 0, 1, 2, 3, 4

MAX_CONTACTS = 1024


class ModelArrays(NamedTuple):
    """The constant arrays of a :class:`Model`, bundled for the compiled kernels (a numba named
    tuple: a kernel call names what it passes, and adding an array edits one place)."""

    W: np.ndarray          # (nb, 3) inverse mass 1/m, 1/m, 1/J (0: fixed body)
    m: np.ndarray          # (nb,) mass (kg), for gravity
    jb: np.ndarray         # (nj, 2) revolute joints: body_i, body_j
    ju: np.ndarray         # (nj, 4) joint point in body_i's and body_j's frame (m)
    jdamp: np.ndarray      # (nj,) rotational damping of each joint (N m s/rad)
    jrow: np.ndarray       # (nj,) first constraint row of each joint
    db: np.ndarray         # (nd, 2) angle drivers: body_i, body_j
    drow: np.ndarray       # (nd,) constraint row of each driver
    sb: np.ndarray         # (ns, 2) slides: slider, guide
    su: np.ndarray         # (ns, 4) point p and unit direction e of the line, guide frame (m, -)
    srow: np.ndarray       # (ns,) constraint row of each slide
    sk: np.ndarray         # (ns, 3) spring along each slide: stiffness, preload, damping
    groups: np.ndarray     # (ng, 4) row groups of S (see track_sim.banded)
    row_hub: np.ndarray    # (nrows,) hub body of the row's star group, or -1
    ent_row: np.ndarray    # (ne,) Jacobian entries: constraint row ...
    ent_body: np.ndarray   # (ne,) ... and the body it touches
    body_ptr: np.ndarray   # (nb + 1,) body -> entries (CSR)
    body_ent: np.ndarray   # entries of each body in increasing row order
    links: np.ndarray      # body indices of the track links (chain order)
    wheels: np.ndarray     # body indices of the tread wheels (idler, rollers)
    wheel_r: np.ndarray    # their tread radii (m)
    par: np.ndarray        # (N_PAR,) float parameters, layout P_*
    profile: np.ndarray    # (nseg, 5) drive profile segments: start, duration (s), from, to speed (rad/s), phi at start
    terrain_pts: np.ndarray  # (np, 2) ground profile polyline (track_sim.terrain)
    terrain_ptr: np.ndarray  # (nbins + 1,) its lookup bins (CSR) ...
    terrain_seg: np.ndarray  # ... of segment indices
    stones: np.ndarray     # (ns, 3) stones: axis x, y, radius (m)


class StateArrays(NamedTuple):
    """The state arrays of a system in motion (:class:`track_sim.system.MultibodySystem`), bundled
    for the compiled kernels; they are updated in place."""

    q: np.ndarray          # (nb, 3) positions x, y, theta
    v: np.ndarray          # (nb, 3) velocities
    a: np.ndarray          # (nb, 3) accelerations consistent with (q, v)
    lam: np.ndarray        # (nrows,) Lagrange multipliers
    g: np.ndarray          # (ne, 3) Jacobian entries at q
    band: np.ndarray       # (nrows, bw + 1) factor of S
    aux: np.ndarray        # (ng, 9) Woodbury 3x3 of the star groups
    drive: np.ndarray      # (N_DRIVE,) drive state, layout D_*
    cf: np.ndarray         # (MAX_CONTACTS, N_CF) contact floats (track_sim.contact)
    ci: np.ndarray         # (MAX_CONTACTS, 4) contact ints
    ncont: np.ndarray      # (1,) active contacts
    ints: np.ndarray       # integer counters (track_sim.dynamics I_*)
    flts: np.ndarray       # float scalars (track_sim.dynamics F_*)
    work: np.ndarray       # (N_ENERGY,) work and dissipation integrals, layout E_* (track_sim.dynamics)
    ext: np.ndarray        # (3,) external wrench on the chassis, chassis frame: fx, fy (N) at P_LOADX/Y, mz (N m)
    hist: np.ndarray       # (2, n_links, 4) contact events (track_sim.events): per link the contact-force sum
    #                        and front-pin force (x, y) of the last two instants, row 1 the latest


class StepRecord(NamedTuple):
    """Per-step buffers the kernel fills while it integrates (a block of steps between two
    samples): what the link FE needs at every integration step, and at every sub-step of a step
    redone at a contact event (:mod:`track_sim.events`). Sized by the caller; a kernel call
    records at most ``links.shape[0]`` rows."""

    count: np.ndarray          # (1,) steps recorded
    front_joint: np.ndarray    # (n_links,) index of each link's front-pin joint (body_i = the link)
    links: np.ndarray          # (cap, n_links, 8): theta omega ax ay alpha pin_fx pin_fy pin_torque
    contact_end: np.ndarray    # (cap,) contacts recorded after each step (cumulative)
    contact_ids: np.ndarray    # (cap_c, 2) link, partner (paper body ids)
    contact_vals: np.ndarray   # (cap_c, 4) px py (link frame), fx fy (on the link, ground frame)
    divisions: np.ndarray      # (cap,) per row: 1 = a step of dt, K = one of the K sub-steps (dt / K) of a redone step


@dataclass
class Model:
    """Flat arrays of one planar multibody system (see module docstring)."""

    W: np.ndarray
    m: np.ndarray
    jb: np.ndarray
    ju: np.ndarray
    jdamp: np.ndarray  # (nj,) rotational damping of each joint (N m s/rad)
    db: np.ndarray
    jrow: np.ndarray
    drow: np.ndarray
    ent_row: np.ndarray
    ent_body: np.ndarray
    body_ptr: np.ndarray
    body_ent: np.ndarray
    groups: np.ndarray  # (ng, 4) = (first row, end row, half bandwidth, hub body or -1), see banded
    row_hub: np.ndarray  # (nrows,) hub body of the row's star group, or -1
    nrows: int
    bw_max: int  # band array width - 1
    links: np.ndarray  # body indices of the track links (chain order), may be empty
    wheels: np.ndarray  # body indices of the tread wheels (idler, rollers), may be empty
    wheel_r: np.ndarray  # their tread radii (m)
    par: np.ndarray = field(default_factory=lambda: np.zeros(N_PAR))
    sb: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), np.int64))  # slides, see ModelArrays
    su: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))
    srow: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    sk: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    profile: np.ndarray = field(default_factory=lambda: np.zeros((0, 5)))
    terrain_pts: np.ndarray = field(default_factory=lambda: _FLAT.points)
    terrain_ptr: np.ndarray = field(default_factory=lambda: _FLAT.ptr)
    terrain_seg: np.ndarray = field(default_factory=lambda: _FLAT.seg)
    stones: np.ndarray = field(default_factory=lambda: _FLAT.stones)

    def set_terrain(self, terrain: Terrain) -> None:
        """Use ``terrain`` for the ground contact (its lookup origin and height into ``par``)."""
        self.terrain_pts, self.terrain_ptr, self.terrain_seg, self.stones = (terrain.points, terrain.ptr,
                                                                              terrain.seg, terrain.stones)
        self.par[P_TX0], self.par[P_TYMAX] = terrain.x0, terrain.y_max

    @property
    def nb(self) -> int:
        return self.W.shape[0]

    @property
    def arrays(self) -> ModelArrays:
        """The arrays the kernels read, as one :class:`ModelArrays`."""
        return ModelArrays(**{k: getattr(self, k) for k in ModelArrays._fields})

    @property
    def n_coordinates(self) -> int:
        return 3 * self.nb

    @property
    def n_constraints(self) -> int:
        """Constraint equations, counting 3 for each fixed body (the ground)."""
        return self.nrows + 3 * int(np.sum(np.all(self.W == 0.0, axis=1)))

    @property
    def dof(self) -> int:
        return self.n_coordinates - self.n_constraints


def build_model(W, m, joints, drivers, row_order, links=(), wheels=(), wheel_r=(), par=None,
                jdamp=None, slides=(), springs=None) -> Model:
    """Assemble a :class:`Model`.

    joints: [(body_i, body_j, (uix, uiy), (ujx, ujy)), ...] revolute joints (body indices, points
    in each body's frame, m). drivers: [(body_i, body_j), ...] angle drivers. slides: [(slider,
    guide, (px, py), (ex, ey)), ...] prismatic joints (a point of the line and its direction in
    the guide's frame; e is normalised here); springs: (ns, 3) stiffness, preload, damping along
    each slide (default none).
    row_order: list of groups, each a list of ``("j", k)`` / ``("d", k)`` / ``("s", k)`` items in
    the row order wanted (the band structure). Every joint, driver and slide must appear exactly once.
    """
    W = np.ascontiguousarray(W, float)
    nb = W.shape[0]
    nj, nd = len(joints), len(drivers)
    jb = np.array([[a, b] for a, b, _, _ in joints], np.int64).reshape(nj, 2)
    ju = np.array([[*ui, *uj] for _, _, ui, uj in joints], float).reshape(nj, 4)
    db = np.array(drivers, np.int64).reshape(nd, 2)
    sb, su, sk = _slide_arrays(slides, springs)
    jrow, drow, srow, groups, r = _constraint_rows(row_order, nj, nd, sb.shape[0])
    ent_row, ent_body = _jacobian_entries(jb, db, jrow, drow, sb, srow)
    moving = ~np.all(W == 0.0, axis=1)
    body_ent_lists = [[] for _ in range(nb)]
    for e, b in enumerate(ent_body):
        if moving[b]:
            body_ent_lists[b].append(e)
    body_ent_lists = [sorted(lst, key=lambda e: ent_row[e]) for lst in body_ent_lists]
    body_ptr = np.zeros(nb + 1, np.int64)
    body_ptr[1:] = np.cumsum([len(x) for x in body_ent_lists])
    body_ent = np.array([e for x in body_ent_lists for e in x], np.int64)
    _half_bandwidths(groups, r, body_ent_lists, ent_row)
    hubs = [_star_hub(g, jb, ju, db, jrow, drow, ent_row, ent_body, moving, sb, srow) for g in groups]
    groups = np.array([[*g, h] for g, h in zip(groups, hubs, strict=True)], np.int64).reshape(-1, 4)
    row_hub = -np.ones(r, np.int64)
    for s, e, _, h in groups:
        row_hub[s:e] = h
    bw_banded = [g[2] for g in groups if g[3] < 0]
    width = max([*bw_banded, 3 if (groups[:, 3] >= 0).any() else 0, 0])
    return Model(
        W=W, m=np.ascontiguousarray(m, float), jb=jb, ju=ju,
        jdamp=np.zeros(nj) if jdamp is None else np.ascontiguousarray(jdamp, float),
        db=db, jrow=jrow, drow=drow, ent_row=ent_row, ent_body=ent_body, body_ptr=body_ptr,
        body_ent=body_ent, groups=groups, row_hub=row_hub, nrows=r, bw_max=int(width),
        links=np.asarray(links, np.int64), wheels=np.asarray(wheels, np.int64),
        wheel_r=np.asarray(wheel_r, float), par=_with_flat_ground(_default_par() if par is None else par),
        sb=sb, su=su, srow=srow, sk=sk)


def _default_par() -> np.ndarray:
    """Zero parameters, no shoe-plate contact (vehicle.py fills them from the config)."""
    par = np.zeros(N_PAR)
    par[P_PLATEY] = math.inf
    return par


def _with_flat_ground(par: np.ndarray) -> np.ndarray:
    par[P_TX0], par[P_TYMAX] = _FLAT.x0, _FLAT.y_max
    return par


def _slide_arrays(slides, springs) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(sb, su, sk) of the slides; the direction normalised, no spring where none is given."""
    ns = len(slides)
    sb = np.array([[a, b] for a, b, _, _ in slides], np.int64).reshape(ns, 2)
    su = np.array([[*p, *e] for _, _, p, e in slides], float).reshape(ns, 4)
    norm = np.hypot(su[:, 2], su[:, 3])
    if not (norm > 0.0).all():
        raise ValueError("a slide direction is zero")
    su[:, 2:] /= norm[:, None]
    sk = np.zeros((ns, 3)) if springs is None else np.array(springs, float).reshape(ns, 3)
    return sb, su, sk


_ROW_KINDS = {"j": ("joint", 2), "d": ("driver", 1), "s": ("slide", 1)}


def _constraint_rows(row_order, nj: int, nd: int, ns: int = 0) -> tuple:
    """First row of each joint (2 rows), driver (1 row) and slide (1 row) in ``row_order``; the
    groups [first row, end row, 0] and the row count."""
    first = {"j": -np.ones(nj, np.int64), "d": -np.ones(nd, np.int64), "s": -np.ones(ns, np.int64)}
    groups, r = [], 0
    for grp in row_order:
        start = r
        for kind, k in grp:
            rows, (name, width) = first[kind], _ROW_KINDS[kind]
            if rows[k] >= 0:
                raise ValueError(f"{name} {k} given twice in row_order")
            rows[k] = r
            r += width
        groups.append([start, r, 0])
    if any((rows < 0).any() for rows in first.values()):
        raise ValueError("row_order misses a joint, driver or slide")
    return first["j"], first["d"], first["s"], groups, r


def _jacobian_entries(jb, db, jrow, drow, sb, srow) -> tuple[np.ndarray, np.ndarray]:
    """Rows and bodies of the Jacobian entries: a joint has 4 (rows x, y on body i, then on body
    j), a driver 2, a slide 2 (slider, guide), in that order."""
    ent_row, ent_body = [], []
    for k in range(jb.shape[0]):
        for body in jb[k]:
            ent_row += [jrow[k], jrow[k] + 1]
            ent_body += [body, body]
    for k in range(db.shape[0]):
        for body in db[k]:
            ent_row.append(drow[k])
            ent_body.append(body)
    for k in range(sb.shape[0]):
        for body in sb[k]:
            ent_row.append(srow[k])
            ent_body.append(body)
    return np.array(ent_row, np.int64), np.array(ent_body, np.int64)


def _half_bandwidths(groups: list, nrows: int, body_ent_lists: list, ent_row: np.ndarray) -> None:
    """Set each group's half bandwidth from the couplings S_rs (rows sharing a moving body); rows
    of different groups must not couple."""
    gid = np.empty(nrows, np.int64)
    for g, (s, e, _) in enumerate(groups):
        gid[s:e] = g
    for lst in body_ent_lists:
        rows = ent_row[lst]
        for r1 in rows:
            for r2 in rows:
                if gid[r1] != gid[r2]:
                    raise ValueError(f"rows {r1} and {r2} couple through a body but are in different groups")
                groups[gid[r1]][2] = max(groups[gid[r1]][2], abs(int(r1) - int(r2)))


def _star_hub(group, jb, ju, db, jrow, drow, ent_row, ent_body, moving, sb, srow) -> int:
    """The hub body if the group is a star (see :mod:`track_sim.banded`), else -1: one moving body
    touches every row, and each other moving body touches its rows only through mutually
    orthogonal entries of constant length (a revolute joint at its centre of mass, an angle
    driver, or the slider of a slide guided by the hub: a unit translation entry N that only
    turns with the hub, so D stays diagonal)."""
    s, e, _ = group
    rows = set(range(s, e))
    if len(rows) < 4:
        return -1
    touching: dict[int, set] = {}
    for row, body in zip(ent_row, ent_body, strict=True):
        if row in rows and moving[body]:
            touching.setdefault(int(body), set()).add(int(row))
    hubs = [b for b, rs in touching.items() if rs == rows]
    if len(hubs) != 1:
        return -1
    hub = hubs[0]
    coords: dict[int, list] = {}
    for k in range(jb.shape[0]):
        if jrow[k] not in rows:
            continue
        for side in range(2):
            b = int(jb[k, side])
            if b == hub or not moving[b]:
                continue
            if np.any(ju[k, 2 * side:2 * side + 2] != 0.0):
                return -1  # not at the centre of mass: entries depend on theta and couple rows
            coords.setdefault(b, []).extend([0, 1])
    for d in range(db.shape[0]):
        if drow[d] not in rows:
            continue
        for b in db[d]:
            if int(b) != hub and moving[b]:
                coords.setdefault(int(b), []).append(2)
    for k in range(sb.shape[0]):
        if srow[k] not in rows:
            continue
        slider, guide = int(sb[k, 0]), int(sb[k, 1])
        if moving[guide] and guide != hub:
            return -1  # the guide's entry depends on q and couples its rotation to the row
        if moving[slider] and slider != hub:
            coords.setdefault(slider, []).extend([0, 1])  # N spans both translations
    if any(len(c) != len(set(c)) for c in coords.values()):
        return -1
    return hub


def interleaved(n: int) -> list[int]:
    """Cyclic chain pins ordered 0, n-1, 1, n-2, ...: neighbours (and n-1, 0) at most two apart,
    so the cyclic block-tridiagonal chain block becomes a band of half width 5 rows."""
    out = []
    lo, hi = 0, n - 1
    while lo <= hi:
        out.append(lo)
        if hi != lo:
            out.append(hi)
        lo, hi = lo + 1, hi - 1
    return out


def hanging_chain(n_links: int = 12, pitch: float = 0.175, mass: float = 18.7, inertia: float = 0.09,
                  pin_y: float = 0.03, span: tuple[float, float] = (1.5, 0.3),
                  gravity: float = 9.81) -> tuple[Model, np.ndarray]:
    """An open chain of ``n_links`` links whose end pins are pinned to the ground at (0, 0) and
    ``span`` (m); no contacts, no damping, no drive: a conservative system for the energy check.

    The initial shape is the circular arc of equal chords through both pins, hanging below them; it
    is not the catenary, so the chain swings. Returns (model, q0 (nb, 3)); body 0 is the ground.
    """
    from scipy.optimize import brentq

    D = math.hypot(*span)
    L = n_links * pitch
    if D >= L:
        raise ValueError("span longer than the chain")
    # arc radius: n chords of `pitch` (each subtending 2 asin(p / 2r)) span the endpoint chord D;
    # the chord is monotonic in r, from ~0 (full circle) to L (straight)
    f = lambda rad: 2.0 * rad * math.sin(n_links * math.asin(pitch / (2.0 * rad))) - D
    rad = brentq(f, L / (2 * math.pi) * 1.0001, 1e6 * L, xtol=1e-15)
    step = 2.0 * math.asin(pitch / (2.0 * rad))
    if n_links * step >= math.pi:
        raise ValueError("span too short: the arc would be more than a semicircle")
    u = np.array(span) / D
    up = np.array([-u[1], u[0]])
    c = np.array(span) / 2.0 + math.sqrt(rad * rad - D * D / 4.0) * up  # centre above the chord
    a0 = math.atan2(-c[1], -c[0])  # pin 0 at the origin; walk counter-clockwise through the bottom
    pins = np.array([c + rad * np.array([math.cos(a0 + step * k), math.sin(a0 + step * k)])
                     for k in range(n_links + 1)])
    assert np.hypot(*(pins[-1] - np.array(span))) < 1e-9
    nb = n_links + 1
    W = np.zeros((nb, 3))
    W[1:, 0] = W[1:, 1] = 1.0 / mass
    W[1:, 2] = 1.0 / inertia
    m = np.zeros(nb)
    m[1:] = mass
    q0 = np.zeros((nb, 3))
    for k in range(n_links):
        d = pins[k + 1] - pins[k]
        th = math.atan2(d[1], d[0])
        nrm = np.array([-math.sin(th), math.cos(th)])
        q0[k + 1, :2] = 0.5 * (pins[k] + pins[k + 1]) - pin_y * nrm
        q0[k + 1, 2] = th
    rear, front = (-pitch / 2, pin_y), (pitch / 2, pin_y)
    joints = [(0, 1, tuple(pins[0]), rear)]
    joints += [(k, k + 1, front, rear) for k in range(1, n_links)]
    joints += [(n_links, 0, front, tuple(pins[-1]))]
    model = build_model(W, m, joints, [], [[("j", k) for k in range(len(joints))]], links=np.arange(1, nb))
    model.par[P_GRAVITY] = gravity
    model.par[P_TOL] = 1e-13
    model.par[P_MAXIT] = 20
    model.par[P_MAXPEN] = 1.0
    model.par[P_MAXSPEED] = 1e3
    model.par[P_CONTACTS] = 0.0
    model.par[P_SPROCKET_BODY] = -1
    model.par[P_CHASSIS_BODY] = -1
    return model, q0
