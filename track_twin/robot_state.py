"""Standard ROS views of one instant for generic tools: ``sensor_msgs/JointState`` (wheel and pin
relative angles and rates) and ``visualization_msgs/MarkerArray`` (links, wheels, chassis, ground,
contact force arrows). Pure functions of the snapshot columns and the vehicle config."""

from __future__ import annotations

import math

import numpy as np

from track_twin.config import Section

CHASSIS, SPROCKET, IDLER = 2, 3, 4
WHEELS = tuple(range(3, 13))
FIRST_LINK, LAST_LINK = 13, 54
WHEEL_NAMES = {3: "sprocket", 4: "idler", 12: "upper_roller", **{b: f"lower_roller_{b - 4}" for b in range(5, 12)}}
PIN_NAMES = tuple(f"pin_{n}_{n + 1 if n < LAST_LINK else FIRST_LINK}" for n in range(FIRST_LINK, LAST_LINK + 1))
JOINT_NAMES = tuple(WHEEL_NAMES[b] for b in WHEELS) + PIN_NAMES


def _index(bodies: dict) -> dict[int, int]:
    return {int(b): i for i, b in enumerate(bodies["body_id"])}


def joint_state_columns(bodies: dict) -> tuple[tuple[str, ...], np.ndarray, np.ndarray]:
    """Names, relative angles (rad) and rates (rad/s): each wheel relative to the chassis, each
    pin n-(n+1) as theta_(n+1) - theta_n wrapped to (-pi, pi]."""
    idx = _index(bodies)
    th, om = np.asarray(bodies["theta"]), np.asarray(bodies["omega"])
    c = idx[CHASSIS]
    w = np.array([idx[b] for b in WHEELS])
    links = np.array([idx[n] for n in range(FIRST_LINK, LAST_LINK + 1)])
    nxt = np.roll(links, -1)
    pos = np.concatenate([th[w] - th[c], np.angle(np.exp(1j * (th[nxt] - th[links])))])
    vel = np.concatenate([om[w] - om[c], om[nxt] - om[links]])
    return JOINT_NAMES, pos, vel


def joint_state_msg(bodies: dict, stamp):
    from sensor_msgs.msg import JointState

    names, pos, vel = joint_state_columns(bodies)
    msg = JointState()
    msg.header.stamp = stamp
    msg.header.frame_id = "chassis"
    msg.name = list(names)
    msg.position = pos.tolist()
    msg.velocity = vel.tolist()
    return msg


def wheel_radii(vcfg: Section) -> dict[int, float]:
    r = {SPROCKET: vcfg.sprocket.pitch_diameter / 2.0, IDLER: vcfg.idler.radius, 12: vcfg.upper_roller.radius}
    r.update({b: vcfg.lower_rollers.radius for b in range(5, 12)})
    return r


def marker_array_msg(vcfg: Section, bodies: dict, contacts: dict, stamp, force_scale: float = 2.0e-5):
    """Links as one LINE_LIST of pin-to-pin segments, wheels as cylinders (axis across the track),
    the chassis as a box, the ground as a line, and an arrow per contact force (1 m per
    ``1/force_scale`` N)."""
    from geometry_msgs.msg import Point
    from visualization_msgs.msg import Marker, MarkerArray

    idx = _index(bodies)
    x, y, th = (np.asarray(bodies[k]) for k in ("x", "y", "theta"))
    p2, py = vcfg.chain.pitch / 2.0, vcfg.chain.pin_y
    out = MarkerArray()

    def base(mid: int, ns: str, mtype: int) -> Marker:
        m = Marker()
        m.header.stamp = stamp
        m.header.frame_id = "ground"
        m.ns, m.id, m.type, m.action = ns, mid, mtype, Marker.ADD
        m.pose.orientation.w = 1.0
        m.color.a = 1.0
        return m

    chain = base(0, "links", Marker.LINE_LIST)
    chain.scale.x = 0.02
    chain.color.r, chain.color.g, chain.color.b = 0.2, 0.2, 0.25
    for n in range(FIRST_LINK, LAST_LINK + 1):
        i = idx[n]
        c, s = math.cos(th[i]), math.sin(th[i])
        for lx in (-p2, p2):
            chain.points.append(Point(x=float(x[i] + c * lx - s * py), y=float(y[i] + s * lx + c * py), z=0.0))
    out.markers.append(chain)

    for b, r in wheel_radii(vcfg).items():
        i = idx[b]
        m = base(b, "wheels", Marker.CYLINDER)
        m.pose.position.x, m.pose.position.y = float(x[i]), float(y[i])
        m.pose.orientation.z, m.pose.orientation.w = math.sin(th[i] / 2.0), math.cos(th[i] / 2.0)
        m.scale.x = m.scale.y = 2.0 * r
        m.scale.z = 0.1
        m.color.r, m.color.g, m.color.b = (0.8, 0.5, 0.1) if b == SPROCKET else (0.4, 0.4, 0.45)
        out.markers.append(m)

    i = idx[CHASSIS]
    ch = base(2, "chassis", Marker.CUBE)
    ch.pose.position.x, ch.pose.position.y = float(x[i]), float(y[i])
    ch.pose.orientation.z, ch.pose.orientation.w = math.sin(th[i] / 2.0), math.cos(th[i] / 2.0)
    ch.scale.x, ch.scale.y, ch.scale.z = 2.6, 0.25, 0.3
    ch.color.r, ch.color.g, ch.color.b, ch.color.a = 0.9, 0.75, 0.1, 0.6
    out.markers.append(ch)

    gnd = base(1, "ground", Marker.LINE_STRIP)
    gnd.scale.x = 0.01
    gnd.color.r = gnd.color.g = gnd.color.b = 0.3
    xc = float(x[i])
    gnd.points = [Point(x=xc - 5.0, y=0.0, z=0.0), Point(x=xc + 5.0, y=0.0, z=0.0)]
    out.markers.append(gnd)

    arrows = base(0, "contact_forces", Marker.LINE_LIST)
    arrows.scale.x = 0.005
    arrows.color.r, arrows.color.g, arrows.color.b = 0.9, 0.1, 0.1
    for k in range(len(contacts["link_id"])):
        i = idx[int(contacts["link_id"][k])]
        c, s = math.cos(th[i]), math.sin(th[i])
        px, pyy = contacts["px"][k], contacts["py"][k]
        gx, gy = x[i] + c * px - s * pyy, y[i] + s * px + c * pyy
        arrows.points.append(Point(x=float(gx), y=float(gy), z=0.0))
        arrows.points.append(Point(x=float(gx + force_scale * contacts["fx"][k]),
                                   y=float(gy + force_scale * contacts["fy"][k]), z=0.0))
    out.markers.append(arrows)
    return out
