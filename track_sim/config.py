"""Schema of ``config/vehicle.yaml``: every parameter of the planar vehicle model.

Frames (used everywhere in the project):

* ground frame: x forward (direction of travel), y up, angles counter-clockwise;
* chassis frame: origin at the chassis centre of mass, axes parallel to the ground frame at rest;
  wheel positions are given in it;
* link frame: origin at the link's centre of mass; x along the pitch line from the link's rear
  pin, which joins link n-1, to its front pin, which joins link n+1 (54 joins 13); y normal to it
  towards the wheels (inside the track loop); z = x cross y, across the track width. The pins lie
  at ``(-pitch/2, pin_y)`` and ``(+pitch/2, pin_y)``, the running surface (rollers, idler) at
  ``y = rail_y > pin_y``, the grouser tips at ``y = grouser_y < 0``. On the ground span a link
  lies with theta ~ 0 (x forward, y up) and link numbers increase forward; the chain moves
  relative to the chassis in the link's -x direction (backwards on the ground span, forwards on
  the upper span), so link 13 goes sprocket -> upper span -> idler -> ground -> sprocket. The FE
  model of the link (track_fe) uses the same frame, so a contact point ``(px, py)`` of the
  simulation is a point of the FE mesh.
* chain joints: joint (n, n+1) acts at link n's front pin and link n+1's rear pin; its
  JointForces entry has ``body_i = n, body_j = n+1`` (and ``54, 13``). Wheel joints have
  ``body_i`` = the wheel (3-12), ``body_j = 2`` (chassis), at the wheel centre.
* contact points (ContactForces ``px, py``, link frame): sprocket teeth act on the bushing of the
  link's *front* pin (so the bushing of joint (n, n+1) belongs to link n), at the bushing surface
  point ``pin centre - bushing_radius * normal``; rollers and idler on the running surface
  ``y = rail_y, |x| <= rail_half_length`` at the closest point to the wheel centre; the ground on
  the grouser tips ``(grouser_x[k], grouser_y)``. ``fx, fy`` is the force on the link. An entry
  is listed for every penetrating point; its force is 0 while the damping term would pull.
* link balance (what the FE side can rely on): for link n at one instant,
  ``m a = sum of its contact forces + F(n, n+1) at the front pin - F(n-1, n) at the rear pin
  + m g``, and ``J alpha`` = the moments of those about the centre of mass plus the pin damping
  ``c (omega_{n+1} - omega_n) + c (omega_{n-1} - omega_n)`` (``simulation.pin_damping``).

Loading returns a :class:`track_core.config.Section` tree; :func:`load_vehicle_config` also runs
the cross-field checks (chain pitch twice the tooth pitch, pitch diameter consistent with the
tooth count, ...).
"""

from __future__ import annotations

import math
from pathlib import Path

from track_core.config import Param, Section, load
from track_core.errors import ConfigError

__all__ = ["VEHICLE_SCHEMA", "load_vehicle_config", "ConfigError"]

VEHICLE_SCHEMA = {
    "simulation": {
        "dt": Param(float, "s", gt=0.0, le=0.01, doc="integration time step"),
        "gravity": Param(float, "m/s^2", ge=0.0, le=100.0),
        "settle_time": Param(float, "s", ge=0.0, le=60.0, doc="settle phase before the drive ramps up"),
        "drop_height": Param(float, "m", ge=0.0, le=0.1, doc="grouser tips above the ground at assembly"),
        "pin_damping": Param(float, "N m s/rad", ge=0.0, le=1.0e4,
                             doc="rotational damping of each chain pin (relative rotation rate)"),
        "max_penetration": Param(float, "m", gt=0.0, le=0.5, doc="a contact deeper than this diverged"),
        "max_speed": Param(float, "m/s", gt=0.0, le=1.0e3, doc="a body faster than this diverged"),
        "projection_tolerance": Param(float, "m", gt=0.0, le=1.0e-6,
                                      doc="position projection: iterate until every constraint |C| < this"),
        "projection_iterations": Param(int, "-", ge=1, le=100,
                                       doc="position projection: more Newton iterations than this diverged"),
        "event_substeps": Param(int, "-", ge=1, le=64,
                                doc="a step at a contact event is redone as this many sub-steps (1: never; "
                                    "track_sim.events)"),
        "event_kink": Param(float, "N", ge=0.0, le=1.0e6,
                            doc="also a contact event: a link's contact-force sum or front-pin force leaves the "
                                "line through the last two instants by more than this (0: not checked)"),
        "event_onset_force": Param(float, "N", ge=0.0, le=1.0e6,
                                   doc="a contact that starts or ends in a step is an event when its normal force "
                                       "after the start (or before the end) exceeds this (0: every change of the "
                                       "contact set)"),
    },
    "drive": {
        "sprocket_speed": Param(float, "rad/s", ge=0.0, le=50.0,
                                doc="steady sprocket speed relative to the chassis (forward travel)"),
        "ramp_time": Param(float, "s", gt=0.0, le=60.0, doc="smooth ramp from rest to sprocket_speed"),
        "max_acceleration": Param(float, "rad/s^2", gt=0.0, le=1.0e3,
                                  doc="bound on the sprocket acceleration when following commands"),
        "drawbar_force": Param(float, "N", ge=0.0, le=1.0e6,
                               doc="resisting force on the chassis (at its centre of mass, along -x) while driving"),
        "drawbar_speed_scale": Param(float, "rad/s", gt=0.0, le=10.0,
                                     doc="drawbar = -F w / sqrt(w^2 + scale^2) of the drive speed w: "
                                         "zero at rest, full when driving"),
        "profile": Param(list, "s, rad/s", item=list, item_length=2, ge=-1.0e4, le=1.0e4, optional=True,
                         default=(), doc="speed profile after settling: [duration, speed] segments, each a "
                                         "cosine ramp from the previous speed to speed (hold: the same speed, "
                                         "stop: 0, reverse: < 0); empty: ramp_time to sprocket_speed"),
    },
    "chassis_load": {
        "point": Param(list, "m", length=2, ge=-20.0, le=20.0, optional=True, default=(0.0, 0.0),
                       doc="where the external force acts, chassis frame"),
        "profile": Param(list, "s, N, N", item=list, item_length=3, ge=-1.0e7, le=1.0e7, optional=True,
                         default=(), doc="[time after settling, fx, fy] (chassis frame), linear between rows, "
                                         "held after the last; empty: none"),
    },
    "terrain": {
        "kind": Param(str, "-", choices=("flat", "csv", "iso8608"), optional=True, default="flat",
                      doc="base profile: level, an x, y file, or an ISO 8608 random road"),
        "csv_file": Param(str, "-", optional=True, default="", doc="kind csv: x, y (m) rows; relative to the file"),
        "iso_class": Param(str, "-", choices=tuple("ABCDEFGH"), optional=True, default="C"),
        "iso_seed": Param(int, "-", ge=0, le=2**31, optional=True, default=1),
        "iso_wavelengths": Param(list, "m", length=2, gt=0.0, le=1.0e3, optional=True, default=(0.1, 20.0),
                                 doc="shortest and longest wavelength of the random road"),
        "iso_length": Param(float, "m", gt=0.0, le=1.0e4, optional=True, default=60.0),
        "start": Param(float, "m", ge=-1.0e3, le=1.0e3, optional=True, default=3.0,
                       doc="kind iso8608: level before this x, faded in over 1 m"),
        "spacing": Param(float, "m", gt=1.0e-4, le=1.0, optional=True, default=0.005,
                         doc="profile sample spacing"),
        "steps": Param(list, "m", item=list, item_length=2, ge=-1.0e3, le=1.0e3, optional=True, default=(),
                       doc="[x, height]: the ground level changes by height at x (up > 0)"),
        "bumps": Param(list, "m", item=list, item_length=3, ge=-1.0e3, le=1.0e3, optional=True, default=(),
                       doc="[x, height, length]: half-sine bumps"),
        "stones": Param(list, "m", item=list, item_length=2, ge=-1.0e3, le=1.0e3, optional=True, default=(),
                        doc="[x, radius]: rigid cylinders lying on the ground"),
    },
    "chassis": {
        "mass": Param(float, "kg", gt=0.0, le=1.0e6),
        "inertia": Param(float, "kg m^2", gt=0.0, le=1.0e7),
    },
    "chain": {
        "links": Param(int, "-", ge=3, le=1000),
        "pitch": Param(float, "m", gt=0.0, le=2.0, doc="distance between the two pin centres of a link"),
        "link_mass": Param(float, "kg", gt=0.0, le=1.0e4),
        "link_inertia": Param(float, "kg m^2", gt=0.0, le=1.0e3, doc="about the link's centre of mass"),
        "width": Param(float, "m", gt=0.0, le=5.0),
        "shoe_length": Param(float, "m", gt=0.0, le=2.0),
        "pin_y": Param(float, "m", ge=-0.5, le=0.5, doc="pin line in the link frame"),
        "bushing_radius": Param(float, "m", gt=0.0, le=0.5, doc="outer radius of the bushing the teeth drive"),
        "rail_y": Param(float, "m", ge=-0.5, le=0.5, doc="running surface (rollers, idler) in the link frame"),
        "rail_half_length": Param(float, "m", gt=0.0, le=1.0, doc="half length of the flat running surface along x"),
        "rail_end_radius": Param(float, "m", ge=0.0, le=0.1,
                                 doc="radius of the rounded ends of the running surface (0: sharp ends)"),
        "grouser_x": Param(list, "m", ge=-1.0, le=1.0, length=3, doc="x of the three grouser tips"),
        "grouser_y": Param(float, "m", ge=-0.5, le=0.5, doc="y of the grouser tips in the link frame"),
        "plate_y": Param(float, "m", ge=-0.5, le=0.5, optional=True, default=None,
                         doc="underside of the shoe plate in the link frame (ground between the grousers that "
                             "rises above it touches the plate; absent: no plate contact)"),
    },
    "sprocket": {
        "teeth": Param(int, "-", ge=3, le=200),
        "pitch_diameter": Param(float, "m", gt=0.0, le=5.0),
        "tooth_pitch": Param(float, "m", gt=0.0, le=1.0),
        "position": Param(list, "m", length=2, ge=-20.0, le=20.0, doc="centre in the chassis frame"),
        "mass": Param(float, "kg", gt=0.0, le=1.0e5),
        "inertia": Param(float, "kg m^2", gt=0.0, le=1.0e5),
        "flank_angle": Param(float, "deg", ge=0.0, lt=80.0, doc="flank inclination from the radial direction"),
        "flank_height": Param(float, "m", gt=0.0, le=0.5, doc="radial height of the flanks above the seat"),
        "seat_clearance": Param(float, "m", ge=0.0, le=0.05,
                                doc="gap between each flank and a bushing seated at the seat radius"),
        "tip_radius": Param(float, "m", ge=0.0, le=0.05, doc="radius of the rounded tooth tips (0: sharp tips)"),
    },
    "idler": {
        "position": Param(list, "m", length=2, ge=-20.0, le=20.0,
                          doc="centre in the chassis frame; x is the first guess of the closure solve"),
        "radius": Param(float, "m", gt=0.0, le=5.0, doc="tread radius (runs on the rails)"),
        "mass": Param(float, "kg", gt=0.0, le=1.0e5),
        "inertia": Param(float, "kg m^2", gt=0.0, le=1.0e5),
        "pretension_offset": Param(float, "m", ge=-0.1, le=0.1,
                                   doc="idler moved forward of exact chain closure by this much (tightens)"),
        "mount": Param(str, "-", choices=("pinned", "tensioner"),
                       doc="pinned: a revolute pin to the chassis (tension emergent from closure); tensioner: "
                           "the idler slides along the sprocket-idler line on a recoil spring-damper"),
        "tensioner_stiffness": Param(float, "N/m", gt=0.0, le=1.0e9,
                                     doc="recoil spring rate along the slide (mount: tensioner)"),
        "tensioner_preload": Param(float, "N", ge=0.0, le=1.0e6,
                                   doc="spring force at the installed position, the idler at exact closure"),
        "tensioner_damping": Param(float, "N s/m", ge=0.0, le=1.0e7, doc="damper along the slide"),
    },
    "lower_rollers": {
        "x": Param(list, "m", length=7, ge=-20.0, le=20.0, doc="centres in the chassis frame"),
        "y": Param(float, "m", ge=-20.0, le=20.0),
        "radius": Param(float, "m", gt=0.0, le=2.0),
        "mass": Param(float, "kg", gt=0.0, le=1.0e4),
        "inertia": Param(float, "kg m^2", gt=0.0, le=1.0e4),
    },
    "upper_roller": {
        "position": Param(list, "m", length=2, ge=-20.0, le=20.0),
        "radius": Param(float, "m", gt=0.0, le=2.0),
        "mass": Param(float, "kg", gt=0.0, le=1.0e4),
        "inertia": Param(float, "kg m^2", gt=0.0, le=1.0e4),
    },
    "contact": {
        "law": Param(str, "-", choices=("linear", "hunt_crossley"),
                     doc="normal force: linear k d + c d' (the paper's; jumps by c d' at onset) or "
                         "hunt_crossley k d + c (d / d_ref) d' (damping proportional to penetration: no jump)"),
        "sprocket_damping_depth": Param(float, "m", gt=0.0, le=0.1,
                                        doc="hunt_crossley d_ref of the sprocket pair: its damping equals c there"),
        "roller_damping_depth": Param(float, "m", gt=0.0, le=0.1, doc="hunt_crossley d_ref, rollers and idler"),
        "ground_damping_depth": Param(float, "m", gt=0.0, le=0.1, doc="hunt_crossley d_ref, ground (per tip)"),
        "sprocket_stiffness": Param(float, "N/m", gt=0.0, le=1.0e12),
        "sprocket_damping": Param(float, "N s/m", ge=0.0, le=1.0e9),
        "roller_stiffness": Param(float, "N/m", gt=0.0, le=1.0e12, doc="rollers and idler"),
        "roller_damping": Param(float, "N s/m", ge=0.0, le=1.0e9),
        "ground_stiffness": Param(float, "N/m", gt=0.0, le=1.0e12, doc="per grouser tip"),
        "ground_damping": Param(float, "N s/m", ge=0.0, le=1.0e9),
        "friction": Param(float, "-", ge=0.0, le=2.0, doc="Coulomb coefficient, ground"),
        "friction_slip_speed": Param(float, "m/s", gt=0.0, le=10.0,
                                     doc="regularisation: mu v / sqrt(v^2 + eps^2)"),
        "search_margin": Param(float, "m", ge=0.0, le=1.0,
                               doc="candidate detection: bounding circles grown by this before exact tests"),
    },
}


def _checks() -> tuple:
    def pitch_twice_tooth(c: Section):
        if not math.isclose(c.chain.pitch, 2.0 * c.sprocket.tooth_pitch, rel_tol=1e-3):
            return ("chain.pitch", f"chain pitch {c.chain.pitch} m must be twice the sprocket tooth pitch "
                                   f"{c.sprocket.tooth_pitch} m (the paper's drive)")
        return None

    def pitch_circle(c: Section):
        # Pins seat every second tooth space: the chain pitch is the chord over two tooth spaces.
        chord = c.sprocket.pitch_diameter * math.sin(2.0 * math.pi / c.sprocket.teeth)
        if not math.isclose(chord, c.chain.pitch, rel_tol=0.005):
            return ("sprocket.pitch_diameter",
                    f"chord over two tooth spaces {chord:.5f} m differs by more than 0.5 % from the chain "
                    f"pitch {c.chain.pitch} m: pins would not seat")
        return None

    def grousers_on_shoe(c: Section):
        half = c.chain.shoe_length / 2.0
        if any(abs(x) > half for x in c.chain.grouser_x):
            return ("chain.grouser_x", f"grouser tips must lie on the shoe plate (|x| <= {half} m)")
        return None

    def surfaces_ordered(c: Section):
        ch = c.chain
        if not (ch.grouser_y < ch.pin_y - ch.bushing_radius):
            return ("chain.grouser_y", "grouser tips must lie below the bushing (outside the loop)")
        if not (ch.rail_y > ch.pin_y):
            return ("chain.rail_y", "the running surface must lie inside the loop, above the pin line")
        if ch.plate_y is not None and not (ch.grouser_y < ch.plate_y < ch.rail_y):
            return ("chain.plate_y", "the shoe plate's underside must lie above the grouser tips and below the "
                                     "running surface")
        return None

    def tensioner_at_closure(c: Section):
        if c.idler.mount == "tensioner" and c.idler.pretension_offset != 0.0:
            return ("idler.pretension_offset", "must be 0 with idler.mount tensioner: the spring is installed at "
                                               "exact closure and its preload sets the tension")
        return None

    return (pitch_twice_tooth, pitch_circle, grousers_on_shoe, surfaces_ordered, tensioner_at_closure,
            *_scenario_checks())


def _scenario_checks() -> tuple:
    """Cross-checks of the optional drive profile, chassis load and terrain sections."""

    def profile_durations(c: Section):
        if any(d <= 0.0 for d, _ in c.drive.profile):
            return ("drive.profile", "every segment needs a duration > 0 s")
        return None

    def load_times(c: Section):
        tt = [r[0] for r in c.chassis_load.profile]
        if any(t < 0.0 for t in tt) or any(b <= a for a, b in zip(tt, tt[1:])):
            return ("chassis_load.profile", "times must be >= 0 s and strictly increasing")
        return None

    def obstacles(c: Section):
        t = c.terrain
        if any(length <= 0.0 for _, _, length in t.bumps):
            return ("terrain.bumps", "every bump needs a length > 0 m")
        if any(r <= 0.0 for _, r in t.stones):
            return ("terrain.stones", "every stone needs a radius > 0 m")
        if any(h == 0.0 for _, h in t.steps):
            return ("terrain.steps", "a step of height 0 m is no step")
        if len({x for x, _ in t.steps}) != len(t.steps):
            return ("terrain.steps", "two steps at the same x")
        return None

    def terrain_source(c: Section):
        t = c.terrain
        if t.kind == "csv" and not t.csv_file:
            return ("terrain.csv_file", "terrain.kind csv needs a csv_file")
        if t.kind == "iso8608" and not t.iso_wavelengths[0] < t.iso_wavelengths[1]:
            return ("terrain.iso_wavelengths", "need shortest < longest wavelength")
        if t.kind == "iso8608" and t.iso_wavelengths[0] < 2.0 * t.spacing:
            return ("terrain.iso_wavelengths", f"the shortest wavelength needs >= 2 samples of spacing {t.spacing} m")
        return None

    return (profile_durations, load_times, obstacles, terrain_source)


def load_vehicle_config(path: str | Path) -> tuple[Section, str]:
    """Load and validate ``vehicle.yaml``. Returns (config, sha256 of the file)."""
    cfg, digest = load(path, VEHICLE_SCHEMA, _checks())
    t = cfg.terrain
    if t.kind == "csv":
        csv_path = Path(t.csv_file) if Path(t.csv_file).is_absolute() else Path(path).parent / t.csv_file
        if not csv_path.is_file():
            raise ConfigError(path, "terrain.csv_file", f"no such file: {csv_path}")
    return cfg, digest
