"""Initial state by exact wrap: the chain laid around the wheels with exact pitch, closed by the idler.

The belt path is the convex hull of the *pin-centre circles* of the wheels (every radius is where the
pin centres lie when the link touches that wheel):

* sprocket: the seat radius ``p / (2 sin(2 pi / z))``, so that the chord over two tooth spaces is
  exactly the chain pitch ``p`` and every pin on the wrap sits in a tooth space;
* idler (wrapped): ``sqrt((R + t)^2 + (p/2)^2)`` with ``t = rail_y - pin_y``: the chord of two pins
  at that radius has its running surface tangent to the idler tread;
* rollers (on straight spans): ``R + t``: the pin line runs at the rail offset from the tread.

Walking 42 chords of exactly ``p`` along that path from a seated first pin, the idler position is
solved (Brent) so that chord 42 lands on pin 1: closure and pitch errors ~1e-15 m. Everything here
is plain Python/numpy and runs once per :class:`~track_sim.vehicle.Vehicle`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

__all__ = ["BeltPath", "Wrap", "belt_path", "walk_chain", "solve_closure", "link_poses", "seat_radius"]


def seat_radius(pitch: float, teeth: int) -> float:
    """Radius (m) of the pin centres seated on the sprocket: chord over two tooth spaces = pitch."""
    return pitch / (2.0 * math.sin(2.0 * math.pi / teeth))


@dataclass(frozen=True)
class BeltPath:
    """Closed convex path of pin centres, traversed counter-clockwise (interior on the left).

    ``pieces`` is a list of ``("arc", centre(2), radius, start_angle, sweep)`` and
    ``("line", start(2), end(2))`` in order; ``starts`` the arc length (m) at which each begins,
    ``length`` the total (m).
    """

    pieces: tuple
    starts: np.ndarray
    length: float

    def point(self, s: float) -> np.ndarray:
        """Point (m) at arc length ``s`` (any real; taken modulo the length)."""
        s = s % self.length
        k = int(np.searchsorted(self.starts, s, side="right")) - 1
        piece, ds = self.pieces[k], s - self.starts[k]
        if piece[0] == "arc":
            _, c, r, a0, _ = piece
            a = a0 + ds / r
            return np.array([c[0] + r * math.cos(a), c[1] + r * math.sin(a)])
        _, a, b = piece
        d = b - a
        return a + d * (ds / float(np.hypot(*d)))

    def arc_of(self, index: int) -> tuple:
        """The arc piece of circle ``index`` (in the order given to :func:`belt_path`)."""
        return self.pieces[2 * index]


def _tangent_normal(c1: np.ndarray, r1: float, c2: np.ndarray, r2: float) -> np.ndarray:
    """Outward unit normal of the external tangent leaving circle 1 towards circle 2 (CCW path)."""
    d = c2 - c1
    L = float(np.hypot(*d))
    dh = d / L
    left = np.array([-dh[1], dh[0]])
    s = (r1 - r2) / L
    return s * dh - math.sqrt(max(0.0, 1.0 - s * s)) * left


def belt_path(circles: list[tuple[np.ndarray, float]]) -> BeltPath:
    """Convex path around ``circles`` [(centre (m), radius (m)), ...] given in counter-clockwise
    order. Raises ValueError if a circle is not on the hull (negative wrap)."""
    n = len(circles)
    normals = [_tangent_normal(*circles[i], *circles[(i + 1) % n]) for i in range(n)]
    pieces, starts, s = [], [], 0.0
    for i in range(n):
        c, r = circles[i]
        n_in, n_out = normals[i - 1], normals[i]
        a_in, a_out = math.atan2(n_in[1], n_in[0]), math.atan2(n_out[1], n_out[0])
        sweep = (a_out - a_in) % (2.0 * math.pi)
        if sweep > 2.0 * math.pi - 1e-9:
            sweep = 0.0
        if sweep > 1.9 * math.pi:
            raise ValueError(f"wheel circle {i} at {tuple(c)} is not on the convex belt path")
        pieces.append(("arc", np.asarray(c, float), float(r), a_in, sweep))
        starts.append(s)
        s += r * sweep
        c2, r2 = circles[(i + 1) % n]
        a = np.asarray(c, float) + r * n_out
        b = np.asarray(c2, float) + r2 * n_out
        pieces.append(("line", a, b))
        starts.append(s)
        s += float(np.hypot(*(b - a)))
    return BeltPath(tuple(pieces), np.array(starts), s)


def walk_chain(path: BeltPath, s0: float, pitch: float, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Walk ``n`` chords of exactly ``pitch`` along ``path`` from arc length ``s0``.

    Returns (points (n+1, 2) m, arc lengths (n+1,) m); point n is where chord n ends (closure wants
    it on point 0, i.e. ``s[n] == s0 + path.length``).
    """
    pts = [path.point(s0)]
    ss = [s0]
    for _ in range(n):
        p0, sk = pts[-1], ss[-1]
        f = lambda s, p0=p0: float(np.hypot(*(path.point(s) - p0))) - pitch
        lo = sk + pitch
        if f(lo) >= -1e-15:  # straight: the chord is the arc
            s_next = lo
        else:
            s_next = brentq(f, lo, sk + 1.6 * pitch, xtol=1e-15, rtol=1e-15, maxiter=200)
        pts.append(path.point(s_next))
        ss.append(s_next)
    return np.array(pts), np.array(ss)


@dataclass(frozen=True)
class Wrap:
    """Result of the closure solve: pin centres in the chassis frame and the closed idler x."""

    pins: np.ndarray  # (n, 2) m, pin k = rear pin of link k (link k's front pin is pin k+1)
    idler_x: float  # m, idler centre x in the chassis frame at exact closure
    path: BeltPath
    closure_gap: float  # m, |pin n - pin 0| after the walk
    pitch_error: float  # m, max | |pin k+1 - pin k| - pitch |
    first_pin_angle: float  # rad, polar angle of pin 0 about the sprocket centre


def solve_closure(make_circles, idler_x0: float, pitch: float, n: int, sprocket_index: int,
                  first_pin_angle_fn, search: float = 0.3) -> Wrap:
    """Solve the idler x so that ``n`` chords close the loop exactly.

    make_circles(idler_x) -> circles for :func:`belt_path`; circle ``sprocket_index`` is the
    sprocket. first_pin_angle_fn(path) -> polar angle (rad) about the sprocket centre of pin 0,
    which must lie on the sprocket arc (it is put in a tooth space).
    """

    def start_s(path: BeltPath) -> tuple[float, float]:
        _, c, r, a0, sweep = path.arc_of(sprocket_index)
        ang = first_pin_angle_fn(path)
        da = (ang - a0) % (2.0 * math.pi)
        if da > sweep:
            raise ValueError("first pin is not on the sprocket wrap")
        return path.starts[2 * sprocket_index] + r * da, ang

    def residual(x: float) -> float:
        path = belt_path(make_circles(x))
        s0, _ = start_s(path)
        _, ss = walk_chain(path, s0, pitch, n)
        return (ss[-1] - s0) - path.length

    lo, hi = idler_x0 - search, idler_x0 + search
    r_lo, r_hi = residual(lo), residual(hi)
    if r_lo * r_hi > 0:
        raise ValueError(f"chain of {n} x {pitch} m cannot close with the idler x in [{lo:.3f}, {hi:.3f}] m "
                         f"(residuals {r_lo:.4f}, {r_hi:.4f} m): check the wheel layout against the chain length")
    x = brentq(residual, lo, hi, xtol=1e-14, rtol=1e-15, maxiter=200)
    path = belt_path(make_circles(x))
    s0, ang = start_s(path)
    pts, _ = walk_chain(path, s0, pitch, n)
    chords = np.hypot(*(np.diff(pts, axis=0).T))
    return Wrap(pins=pts[:n].copy(), idler_x=float(x), path=path,
                closure_gap=float(np.hypot(*(pts[n] - pts[0]))),
                pitch_error=float(np.max(np.abs(chords - pitch))), first_pin_angle=ang)


def link_poses(pins: np.ndarray, pin_y: float) -> np.ndarray:
    """Link centre-of-mass poses (n, 3) = (x, y, theta) from the pin centres (n, 2).

    Link k runs from pin k (rear) to pin k+1 (front, cyclic); its x axis points rear -> front, its
    y axis to the left of that (inside the counter-clockwise loop, towards the wheels); the pins lie
    at ``(+-pitch/2, pin_y)`` in the link frame, so the centre of mass is ``pin_y`` below the chord.
    """
    front = np.roll(pins, -1, axis=0)
    d = front - pins
    th = np.arctan2(d[:, 1], d[:, 0])
    e = d / np.hypot(d[:, 0], d[:, 1])[:, None]
    nrm = np.stack([-e[:, 1], e[:, 0]], axis=1)
    com = 0.5 * (pins + front) - pin_y * nrm
    return np.column_stack([com, th])
