"""The vehicle of the paper's Figure 1b as a :class:`~track_sim.model.Model`: bodies, joints, driver,
contact parameters and the assembled initial state, all from ``config/vehicle.yaml``.

Body ids (paper numbering; array index = id - 1): 1 ground, 2 chassis, 3 sprocket, 4 idler,
5-11 lower rollers, 12 upper roller, 13-54 track links. Joints, in the order of
``Snapshot.joints``: the 42 chain pins (13, 14), ..., (53, 54), (54, 13) with body_i = n at its
front pin and body_j = n + 1 at its rear pin, then the 10 wheel pins (wheel 3..12, chassis 2) at
the wheel centre. One angle driver prescribes the sprocket rotation relative to the chassis.
162 coordinates - (3 ground + 84 chain + 20 wheel + 1 driver) = 54 degrees of freedom.

With ``idler.mount: tensioner`` the idler's pin is replaced by a slide along the sprocket-idler
line (1 row instead of 2: 55 degrees of freedom) with the recoil spring-damper along it, installed
with the idler at exact closure; its JointForces entry (4, 2) stays in place and carries the whole
mount's force on the idler (``Vehicle.joint_order``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from track_core.contract import CHASSIS, FIRST_LINK, IDLER, LOWER_ROLLERS, SPROCKET, UPPER_ROLLER, BodyNumbering
from track_sim import assembly
from track_sim.config import ConfigError, load_vehicle_config
from track_sim.drive import profile_segments
from track_sim.model import (
    D_MODE,
    D_RAMP,
    D_REL0,
    D_W0,
    N_DRIVE,
    N_PAR,
    P_BUSH,
    P_CG,
    P_CHASSIS_BODY,
    P_CLEAR,
    P_CONTACTS,
    P_CR,
    P_CS,
    P_DG,
    P_DR,
    P_DRAWBAR,
    P_DRAWEPS,
    P_DS,
    P_EPS,
    P_FLANKA,
    P_FLANKH,
    P_GRAVITY,
    P_GROUND,
    P_GX0,
    P_GY,
    P_INV0,
    P_KG,
    P_KINK,
    P_KR,
    P_KS,
    P_LAW,
    P_LOADX,
    P_LOADY,
    P_MARGIN,
    P_MAXIT,
    P_MAXPEN,
    P_MAXSPEED,
    P_MU,
    P_ONSET,
    P_PINY,
    P_PITCH,
    P_PLATEY,
    P_RAILH,
    P_RAILR,
    P_RAILY,
    P_RSEAT,
    P_SPROCKET_BODY,
    P_SUBSTEPS,
    P_TEETH,
    P_TIPR,
    P_TOL,
    Model,
    build_model,
    interleaved,
)
from track_sim.terrain import build_terrain


@dataclass(frozen=True)
class Layout:
    """Assembled geometry (chassis frame unless stated)."""

    seat_radius: float  # m, sprocket pin-centre radius
    idler_wrap_radius: float  # m, pin-centre radius on the idler
    idler_x_closure: float  # m, idler x at exact closure
    idler_x: float  # m, idler x used (closure + pretension_offset)
    closure_gap: float  # m
    pitch_error: float  # m
    chassis_height: float  # m, chassis centre of mass above the ground at assembly
    first_pin_angle: float  # rad, polar angle of pin 0 (link 13's rear pin) about the sprocket
    path_length: float  # m, belt path length at closure


class Vehicle:
    """The planar vehicle model built from a validated config.

    Attributes: ``cfg`` (read-only config tree), ``sha256`` (of the YAML file), ``model`` (arrays),
    ``q0`` (assembled positions, (54, 3)), ``layout``, ``total_mass`` (kg, all moving bodies),
    ``link_ids`` (13..54), ``body_ids`` (1..54), ``body_names`` ({id: name}).
    """

    def __init__(self, cfg, sha256: str = "", path: str | None = None):
        self.cfg, self.sha256, self.path = cfg, sha256, path  # path first: errors name the file
        self._build()

    @classmethod
    def from_yaml(cls, path: str | Path) -> Vehicle:
        """Load and validate ``path`` (raises :class:`track_core.config.ConfigError`) and build."""
        cfg, digest = load_vehicle_config(path)
        return cls(cfg, digest, str(path))

    # ------------------------------------------------------------------------------------------
    def _build(self) -> None:
        c = self.cfg
        self.bodies = bodies = BodyNumbering.of_vehicle(c)
        wrap, rs, r_idler = _wrap(c, self.path)
        idler_x = wrap.idler_x + c.idler.pretension_offset
        poses = assembly.link_poses(wrap.pins, c.chain.pin_y)
        height = _chassis_height(c, poses)
        mass, inertia = _mass_properties(c, bodies)
        W = np.zeros((bodies.n_bodies, 3))
        moving = mass > 0
        W[moving, 0] = W[moving, 1] = 1.0 / mass[moving]
        W[moving, 2] = 1.0 / inertia[moving]
        wheel_pos = _wheel_positions(c, idler_x)
        q0 = np.zeros((bodies.n_bodies, 3))
        q0[CHASSIS - 1] = (0.0, height, 0.0)
        for b, (x, y) in wheel_pos.items():
            q0[b - 1] = (x, y + height, 0.0)
        q0[SPROCKET - 1, 2] = wrap.first_pin_angle  # tooth space 0 centred on pin 0
        q0[FIRST_LINK - 1:] = poses + np.array([0.0, height, 0.0])
        joints, drivers, row_order, jdamp, slides, springs = _joints(c, bodies, wheel_pos)
        tread = bodies.treads
        radii = [c.idler.radius] + [c.lower_rollers.radius] * len(LOWER_ROLLERS) + [c.upper_roller.radius]
        self.model: Model = build_model(W, mass, joints, drivers, row_order, links=[n - 1 for n in bodies.links],
                                        wheels=[b - 1 for b in tread], wheel_r=radii, par=model_parameters(c, rs),
                                        jdamp=jdamp, slides=slides, springs=springs)
        self.joint_order = joint_order(self.model)
        self.terrain = _terrain(c, self.path, poses)
        self.model.set_terrain(self.terrain)
        self.model.profile = profile_segments(c.drive.profile or ((c.drive.ramp_time, c.drive.sprocket_speed),))
        self.q0 = q0
        self.layout = Layout(seat_radius=rs, idler_wrap_radius=r_idler, idler_x_closure=wrap.idler_x,
                             idler_x=idler_x, closure_gap=wrap.closure_gap, pitch_error=wrap.pitch_error,
                             chassis_height=height, first_pin_angle=wrap.first_pin_angle,
                             path_length=wrap.path.length)
        self.mass, self.inertia = mass, inertia
        self.body_names = dict(bodies.names)
        self.body_ids = np.arange(1, bodies.n_bodies + 1, dtype=np.uint16)
        self.link_ids = np.array(bodies.links, dtype=np.uint16)
        self.wheel_ids = np.array(bodies.wheels, dtype=np.uint16)
        self.wheel_positions = {b: np.array(xy) for b, xy in wheel_pos.items()}  # chassis frame
        self.total_mass = float(mass.sum())
        self.pin_points = (np.array((-c.chain.pitch / 2.0, c.chain.pin_y)),
                           np.array((c.chain.pitch / 2.0, c.chain.pin_y)))  # link frame (m)

    # ------------------------------------------------------------------------------------------
    @property
    def dof(self) -> int:
        return self.model.dof

    @property
    def n_coordinates(self) -> int:
        return self.model.n_coordinates

    @property
    def n_constraints(self) -> int:
        return self.model.n_constraints

    @property
    def pin_damping(self) -> float:
        """Rotational damping (N m s/rad) of each chain pin: moment ``c (omega_j - omega_i)`` on
        body_i of a chain joint, the opposite on body_j (needed for the links' moment balance)."""
        return float(self.cfg.simulation.pin_damping)

    @property
    def pitch_radius(self) -> float:
        """Sprocket pitch (seat) radius (m): ideal track speed = omega x this."""
        return self.layout.seat_radius

    @property
    def revolution_time(self) -> float:
        """Time (s, from the start of the drive) for a link to go once around the loop with the
        configured drive profile: when the sprocket has turned the chain length over the track
        advance per radian (``teeth x tooth_pitch / 2 pi``; by default the steady time plus half
        the ramp time); ``inf`` if the profile never gets there. Creep (~1 %) not included."""
        c = self.cfg
        need = c.chain.links * c.chain.pitch * 2.0 * np.pi / (c.sprocket.teeth * c.sprocket.tooth_pitch)
        return profile_time_to(self.model.profile, need)

    def chassis_load(self, t: float) -> tuple[float, float]:
        """External force on the chassis (N, chassis frame, at ``chassis_load.point``) at time t
        after settling: linear between the profile's rows, held after the last, 0 before the first."""
        rows = self.cfg.chassis_load.profile
        if not rows or t < rows[0][0]:
            return 0.0, 0.0
        tt = [r[0] for r in rows]
        return float(np.interp(t, tt, [r[1] for r in rows])), float(np.interp(t, tt, [r[2] for r in rows]))

    def drive_state(self) -> np.ndarray:
        """Initial drive state: the configured profile (cosine ramp to ``drive.sprocket_speed``)."""
        d = np.zeros(N_DRIVE)
        d[D_MODE] = 1.0
        d[D_RAMP] = self.cfg.drive.ramp_time
        d[D_W0] = self.cfg.drive.sprocket_speed
        d[D_REL0] = self.q0[SPROCKET - 1, 2] - self.q0[CHASSIS - 1, 2]
        return d


# ---- the parts of the build, each from the config alone ---------------------------------------------
def _wrap(c, path: str | None):
    """Exact wrap of the chain around the wheels, the idler placed for closure (see
    :mod:`track_sim.assembly`). Returns (wrap, sprocket seat radius, idler wrap radius)."""
    ch, sp = c.chain, c.sprocket
    p, z = ch.pitch, sp.teeth
    t_rail = ch.rail_y - ch.pin_y
    rs = assembly.seat_radius(p, z)
    r_idler = math.hypot(c.idler.radius + t_rail, p / 2.0)
    dphi = 2.0 * math.pi / z

    def circles(idler_x: float):
        out = [(np.array(sp.position, float), rs)]
        out += [(np.array([x, c.lower_rollers.y]), c.lower_rollers.radius + t_rail) for x in c.lower_rollers.x]
        out.append((np.array([idler_x, c.idler.position[1]]), r_idler))
        out.append((np.array(c.upper_roller.position, float), c.upper_roller.radius + t_rail))
        return out

    def first_pin_angle(belt: assembly.BeltPath) -> float:
        # link 13 seated at the bottom of the sprocket: its front pin half a tooth pitch before the
        # lower span leaves the wrap, its rear pin two tooth pitches before that
        _, _, _, a0, sweep = belt.arc_of(0)
        return a0 + sweep - 0.5 * dphi - 2.0 * dphi

    try:
        wrap = assembly.solve_closure(circles, c.idler.position[0], p, ch.links, 0, first_pin_angle)
    except ValueError as e:
        raise ConfigError(path or "<config>", "idler.position", f"exact wrap failed: {e}") from None
    return wrap, rs, r_idler


def _chassis_height(c, poses) -> float:
    """Chassis height (m) that puts the lowest grouser tip ``drop_height`` above the ground."""
    ch = c.chain
    tips = []
    for _x, y, th in poses:
        cs, sn = math.cos(th), math.sin(th)
        tips += [y + sn * gx + cs * ch.grouser_y for gx in ch.grouser_x]
    return float(c.simulation.drop_height - min(tips))


def _mass_properties(c, bodies: BodyNumbering) -> tuple[np.ndarray, np.ndarray]:
    """(mass kg, inertia kg m^2) per body (index = id - 1; the ground 0)."""
    mass = np.zeros(bodies.n_bodies)
    inertia = np.zeros(bodies.n_bodies)
    mass[CHASSIS - 1], inertia[CHASSIS - 1] = c.chassis.mass, c.chassis.inertia
    mass[SPROCKET - 1], inertia[SPROCKET - 1] = c.sprocket.mass, c.sprocket.inertia
    mass[IDLER - 1], inertia[IDLER - 1] = c.idler.mass, c.idler.inertia
    for b in LOWER_ROLLERS:
        mass[b - 1], inertia[b - 1] = c.lower_rollers.mass, c.lower_rollers.inertia
    mass[UPPER_ROLLER - 1], inertia[UPPER_ROLLER - 1] = c.upper_roller.mass, c.upper_roller.inertia
    mass[FIRST_LINK - 1:], inertia[FIRST_LINK - 1:] = c.chain.link_mass, c.chain.link_inertia
    return mass, inertia


def _wheel_positions(c, idler_x: float) -> dict[int, tuple[float, float]]:
    """Wheel centres in the chassis frame (m), by body id."""
    pos = {SPROCKET: tuple(c.sprocket.position), IDLER: (idler_x, c.idler.position[1]),
           UPPER_ROLLER: tuple(c.upper_roller.position)}
    for k, b in enumerate(LOWER_ROLLERS):
        pos[b] = (c.lower_rollers.x[k], c.lower_rollers.y)
    return dict(sorted(pos.items()))


def _joints(c, bodies: BodyNumbering, wheel_pos: dict) -> tuple[list, list, list, np.ndarray, list, list]:
    """Chain pins (link n's front pin to link n+1's rear pin), wheel pins at the wheel centres (the
    idler's a slide with its spring if it is on the tensioner), the sprocket driver; the row order
    that makes S banded; the pin damping of each joint."""
    p, n_links = c.chain.pitch, bodies.n_links
    front, rear = (p / 2.0, c.chain.pin_y), (-p / 2.0, c.chain.pin_y)
    li = [n - 1 for n in bodies.links]
    joints = [(li[k], li[(k + 1) % n_links], front, rear) for k in range(n_links)]
    slides, springs = _idler_slide(c, wheel_pos)
    pinned = [b for b in bodies.wheels if not (b == IDLER and slides)]
    joints += [(b - 1, CHASSIS - 1, (0.0, 0.0), wheel_pos[b]) for b in pinned]
    drivers = [(SPROCKET - 1, CHASSIS - 1)]
    row_order = [[("j", k) for k in interleaved(n_links)],
                 [("j", n_links + k) for k in range(len(pinned))] + [("s", k) for k in range(len(slides))]
                 + [("d", 0)]]
    jdamp = np.zeros(len(joints))
    jdamp[:n_links] = c.simulation.pin_damping
    return joints, drivers, row_order, jdamp, slides, springs


def _idler_slide(c, wheel_pos: dict) -> tuple[list, list]:
    """The tensioner (``idler.mount: tensioner``): the idler's centre slides along the line from
    the sprocket centre through the idler centre (chassis frame), installed at exact closure, with
    the recoil spring-damper along it. ([], []) for a pinned idler."""
    if c.idler.mount != "tensioner":
        return [], []
    at = np.asarray(wheel_pos[IDLER], float)
    direction = at - np.asarray(wheel_pos[SPROCKET], float)
    i = c.idler
    return ([(IDLER - 1, CHASSIS - 1, tuple(at), tuple(direction))],
            [(i.tensioner_stiffness, i.tensioner_preload, i.tensioner_damping)])


def joint_order(model: Model) -> np.ndarray:
    """Columns of the exported joint forces (the revolute joints, then the slides) in the order of
    the contract (``Snapshot.joints``): the chain pins, then the wheel mounts by body id."""
    body_i = np.concatenate([model.jb[:, 0], model.sb[:, 0]])
    n_chain = len(model.links)
    key = np.where(np.arange(body_i.size) < n_chain, np.arange(body_i.size), n_chain + body_i)
    return np.argsort(key, kind="stable")


def model_parameters(c, seat_radius: float) -> np.ndarray:
    """The float parameter vector ``par`` (layout ``P_*`` of :mod:`track_sim.model`) of a vehicle
    config: integration bounds, link geometry, sprocket teeth, contact laws, drawbar."""
    ch, sp, s, ct, dr = c.chain, c.sprocket, c.simulation, c.contact, c.drive
    par = np.zeros(N_PAR)
    par[P_GRAVITY] = s.gravity
    par[P_TOL] = s.projection_tolerance
    par[P_MAXIT] = s.projection_iterations
    par[P_MAXPEN] = s.max_penetration
    par[P_MAXSPEED] = s.max_speed
    par[P_SUBSTEPS], par[P_KINK], par[P_ONSET] = s.event_substeps, s.event_kink, s.event_onset_force
    par[P_CONTACTS] = 1.0
    par[P_GROUND] = 1.0
    par[P_PITCH], par[P_PINY], par[P_RAILY], par[P_RAILH] = ch.pitch, ch.pin_y, ch.rail_y, ch.rail_half_length
    par[P_BUSH], par[P_GY] = ch.bushing_radius, ch.grouser_y
    par[P_PLATEY] = math.inf if ch.plate_y is None else ch.plate_y
    par[P_GX0:P_GX0 + 3] = ch.grouser_x
    par[P_RSEAT], par[P_TEETH] = seat_radius, sp.teeth
    par[P_FLANKA], par[P_FLANKH], par[P_CLEAR] = math.radians(sp.flank_angle), sp.flank_height, sp.seat_clearance
    par[P_KS], par[P_CS] = ct.sprocket_stiffness, ct.sprocket_damping
    par[P_KR], par[P_CR] = ct.roller_stiffness, ct.roller_damping
    par[P_KG], par[P_CG] = ct.ground_stiffness, ct.ground_damping
    par[P_MU], par[P_EPS] = ct.friction, ct.friction_slip_speed
    par[P_DRAWBAR], par[P_DRAWEPS] = dr.drawbar_force, dr.drawbar_speed_scale
    par[P_MARGIN] = ct.search_margin
    par[P_SPROCKET_BODY] = SPROCKET - 1
    par[P_CHASSIS_BODY] = CHASSIS - 1
    par[P_INV0] = 0.0  # pin 0 in space 0, pin k in space 2k
    par[P_LAW] = {"linear": 0.0, "hunt_crossley": 1.0}[ct.law]
    par[P_DS], par[P_DR], par[P_DG] = ct.sprocket_damping_depth, ct.roller_damping_depth, ct.ground_damping_depth
    par[P_RAILR], par[P_TIPR] = ch.rail_end_radius, sp.tip_radius
    par[P_LOADX], par[P_LOADY] = c.chassis_load.point
    return par


def _terrain(c, path: str | None, poses: np.ndarray):
    """The terrain of the config; the ground under the assembled chain must be level at y = 0
    (the vehicle is assembled and settled there)."""
    where = path or "<config>"
    terrain = build_terrain(c.terrain, Path(path).parent if path else None, where)
    x_lo, x_hi = float(poses[:, 0].min()) - c.chain.shoe_length, float(poses[:, 0].max()) + c.chain.shoe_length
    xs = np.linspace(x_lo, x_hi, 400)
    near_stone = any(x_lo - r <= x <= x_hi + r for x, _, r in terrain.stones)
    if near_stone or np.abs(terrain.height(xs)).max() > 1e-3:
        raise ConfigError(where, "terrain", f"the ground under the vehicle at the start (x {x_lo:.2f} .. {x_hi:.2f} m)"
                                            " must be level at y = 0: put obstacles and the random road's start "
                                            f"beyond x = {x_hi:.2f} m or before x = {x_lo:.2f} m")
    return terrain


def profile_time_to(profile: np.ndarray, phi: float) -> float:
    """First time (s, from the drive start) at which the profile's |rotation| reaches ``phi`` rad
    (sampled at 1 ms within the segments, exact after the last); inf if never."""
    for t0, T, wa, wb, pa in profile:
        s = np.linspace(0.0, T, max(2, int(T / 1e-3) + 1))
        ph = np.abs(pa + wa * s + (wb - wa) / 2.0 * (s - T / np.pi * np.sin(np.pi * s / T)))
        hit = np.flatnonzero(ph >= phi)
        if hit.size:
            k = hit[0]
            return float(t0 + s[k])
    if profile.shape[0] == 0:
        return math.inf
    t0, T, wa, wb, pa = profile[-1]
    end = pa + (wa + wb) / 2.0 * T                      # rotation at the end; then end + wb tau
    if wb == 0.0:
        return math.inf
    towards = end * wb >= 0.0                           # moving away from zero: |phi| grows at once
    return float(t0 + T + (phi - abs(end) if towards else phi + abs(end)) / abs(wb))
