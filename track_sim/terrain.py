"""The ground the grouser tips stand on: a height profile (a polyline, x increasing; a vertical
step is two points at the same x) and rigid stones (circles lying on it), in the ground frame.

Built from the ``terrain`` section of vehicle.yaml (:func:`build_terrain`):

* ``kind``: ``flat`` (y = 0), ``csv`` (x, y points of a file, m), or ``iso8608``: a random road of
  ISO 8608 class A-H (displacement PSD ``G_d(n) = G_d(n0) (n / n0)^-2``, ``n0 = 0.1`` cycle/m,
  ``G_d(n0) = 4^(k-1) 16e-6 m^3`` for class k = 1 (A) .. 8 (H), the geometric means of the
  standard's bands) synthesised as a sum of cosines with random phases over the wavelength band
  (``Delta n`` spacing; amplitude ``sqrt(2 G_d(n) Delta n)``), seeded; flat before ``start`` and
  faded in over one metre;
* ``steps``: ``[x, height]``: the ground changes level by ``height`` at x (up > 0, a vertical wall);
* ``bumps``: ``[x, height, length]``: a half-sine ``height sin(pi (s - x) / length)``;
* ``stones``: ``[x, radius]``: a rigid cylinder of that radius lying on the profile at x.

Contact (:func:`track_sim.contact.collect`): a tip below the profile penetrates by its distance
to the closest point of the polyline, along the line to that point (on a face: the face normal;
past a convex corner: radial from it), so slopes, walls and edges need no special case; a stone
touches the segment joining a link's first and last grouser tips (so it cannot slip between the
grousers into the shoe) by ``radius - distance to its axis``; a profile point between the first and
last tips that rises above the shoe plate's underside (``chain.plate_y``) presses the plate. The
lookup is a uniform grid of bins over x, each listing the segments that overlap it: a tip tests the
few segments within ``reach`` of it.
Beyond the polyline (padded by ``PAD`` of level ground at both ends) the ground goes on level at
the end's height for ever: a run of any length stays on the road (the flat road once ended 100 m
ahead, and a 10-min soak at 4.2 km/h drove off it at 88 s: the links fell through and the run
diverged).
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from track_core.errors import ConfigError
from track_sim._jit import leaf

__all__ = ["Terrain", "build_terrain", "flat_terrain", "iso8608_profile", "ISO8608_CLASSES", "depth"]

ISO8608_CLASSES = "ABCDEFGH"
N0 = 0.1        # cycle/m, ISO 8608 reference spatial frequency
PAD = 50.0      # m of level ground added beyond both ends of a profile
BIN = 0.05      # m, width of the lookup bins


@dataclass(frozen=True)
class Terrain:
    """Polyline ``points`` (n, 2) with x non-decreasing, ``stones`` (ns, 3) = x, y of the axis,
    radius; the lookup (``ptr`` CSR over bins of ``BIN`` from ``x0``, ``seg`` segment indices) and
    ``y_max`` (the highest point of ground and stones, m)."""

    points: np.ndarray
    stones: np.ndarray
    x0: float
    ptr: np.ndarray
    seg: np.ndarray
    y_max: float

    def height(self, x) -> np.ndarray:
        """Profile height at x (m; at a wall, the level beyond it)."""
        p = self.points
        return np.interp(x, p[:, 0], p[:, 1])

    @property
    def is_flat(self) -> bool:
        return bool(np.all(self.points[:, 1] == 0.0)) and self.stones.shape[0] == 0


def _index(points: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    """Bins of width BIN over the polyline's x range, each listing the segments overlapping it."""
    x0, x1 = float(points[0, 0]), float(points[-1, 0])
    nb = max(1, int(math.ceil((x1 - x0) / BIN)))
    lo = np.clip(((points[:-1, 0] - x0) / BIN).astype(np.int64), 0, nb - 1)
    hi = np.clip(((points[1:, 0] - x0) / BIN).astype(np.int64), 0, nb - 1)
    counts = np.zeros(nb, np.int64)
    for a, b in zip(lo, hi, strict=True):
        counts[a:b + 1] += 1
    ptr = np.zeros(nb + 1, np.int64)
    ptr[1:] = np.cumsum(counts)
    seg = np.empty(ptr[-1], np.int64)
    fill = ptr[:-1].copy()
    for s, (a, b) in enumerate(zip(lo, hi, strict=True)):
        for k in range(a, b + 1):
            seg[fill[k]] = s
            fill[k] += 1
    return x0, ptr, seg


def make_terrain(points, stones=()) -> Terrain:
    """A :class:`Terrain` from polyline points (padded level beyond both ends) and stones."""
    p = np.asarray(points, float).reshape(-1, 2)
    if p.shape[0] < 2 or np.any(np.diff(p[:, 0]) < 0):
        raise ValueError("terrain points need at least two, with x non-decreasing")
    p = np.vstack([[p[0, 0] - PAD, p[0, 1]], p, [p[-1, 0] + PAD, p[-1, 1]]])
    st = np.asarray(stones, float).reshape(-1, 3)
    x0, ptr, seg = _index(p)
    y_max = max(float(p[:, 1].max()), float((st[:, 1] + st[:, 2]).max()) if st.size else -np.inf)
    return Terrain(np.ascontiguousarray(p), np.ascontiguousarray(st), x0, ptr, seg, y_max)


def flat_terrain() -> Terrain:
    """Level ground y = 0 (today's road)."""
    return make_terrain([[-PAD, 0.0], [PAD, 0.0]])


def iso8608_profile(road_class: str, seed: int, wavelengths, length: float, spacing: float) -> tuple:
    """(x, y) samples (m) of a random road of ISO 8608 ``road_class`` over ``[0, length]`` with the
    wavelength band ``(shortest, longest)`` m: sum of cosines, random phases from ``seed``."""
    k = ISO8608_CLASSES.index(road_class)
    gd0 = 16e-6 * 4.0 ** k                                   # m^3, geometric mean of the class
    n_lo, n_hi = 1.0 / wavelengths[1], 1.0 / wavelengths[0]
    dn = 1.0 / max(length, wavelengths[1])                   # one cycle over the length
    n = np.arange(n_lo, n_hi + 0.5 * dn, dn)
    amp = np.sqrt(2.0 * gd0 * (n / N0) ** -2 * dn)
    phase = np.random.default_rng(seed).uniform(0.0, 2.0 * np.pi, n.size)
    x = np.arange(0.0, length + 0.5 * spacing, spacing)
    y = np.zeros_like(x)
    for a, f, ph in zip(amp, n, phase, strict=True):      # a few hundred terms: no big temporaries
        y += a * np.cos(2.0 * np.pi * f * x + ph)
    return x, y


def _base_profile(t, base_dir: Path | None, where: str) -> tuple[np.ndarray, np.ndarray]:
    if t.kind == "flat":
        return np.array([0.0, 1.0]), np.zeros(2)
    if t.kind == "csv":
        return _read_csv(t.csv_file, base_dir, where)
    x, y = iso8608_profile(t.iso_class, t.iso_seed, t.iso_wavelengths, t.iso_length, t.spacing)
    x = x + t.start
    fade = np.clip(x - t.start, 0.0, 1.0)
    return x, y * 0.5 * (1.0 - np.cos(np.pi * fade))


def _read_csv(name: str, base_dir: Path | None, where: str) -> tuple[np.ndarray, np.ndarray]:
    path = Path(name)
    if not path.is_absolute() and base_dir is not None:
        path = base_dir / path
    try:
        with open(path, newline="") as f:
            rows = [r for r in csv.reader(f) if r and not r[0].lstrip().startswith("#")]
        if rows and not _is_number(rows[0][0]):
            rows = rows[1:]                                   # a header line
        xy = np.array([[float(r[0]), float(r[1])] for r in rows])
    except (OSError, ValueError, IndexError) as e:
        raise ConfigError(where, "terrain.csv_file", f"cannot read an x, y profile from {path}: {e}") from None
    if xy.shape[0] < 2 or np.any(np.diff(xy[:, 0]) <= 0):
        raise ConfigError(where, "terrain.csv_file", f"{path}: need >= 2 rows with x strictly increasing")
    return xy[:, 0], xy[:, 1]


def _is_number(s: str) -> bool:
    try:
        float(s)
    except ValueError:
        return False
    return True


def build_terrain(t, base_dir: Path | None = None, where: str = "<config>") -> Terrain:
    """The :class:`Terrain` of a validated ``terrain`` config section (see module doc)."""
    if t.kind == "flat" and not (t.steps or t.bumps or t.stones):
        return flat_terrain()
    x, y = _base_profile(t, base_dir, where)
    grid = x if t.kind == "iso8608" else np.unique(np.concatenate([x, np.arange(x[0], x[-1], t.spacing)]))
    for b in t.bumps:
        grid = np.unique(np.concatenate([grid, np.linspace(b[0], b[0] + b[2], max(3, int(b[2] / t.spacing) + 1))]))
    grid = np.unique(np.round(grid, 9))                       # no near-duplicate samples (1 nm)
    yy = np.interp(grid, x, y)
    for bx, bh, bl in t.bumps:
        on = (grid >= bx) & (grid <= bx + bl)
        yy[on] += bh * np.sin(np.pi * (grid[on] - bx) / bl)
    pts = np.column_stack([grid, yy])
    for sx, sh in sorted(t.steps):                            # a wall: the level just before and after x
        before = float(np.interp(sx, pts[:, 0], pts[:, 1]))
        pts = pts[pts[:, 0] != sx]
        pts[pts[:, 0] > sx, 1] += sh
        k = int(np.searchsorted(pts[:, 0], sx))
        pts = np.insert(pts, k, [[sx, before], [sx, before + sh]], axis=0)
    stones = [[sx, float(np.interp(sx, pts[:, 0], pts[:, 1])) + r, r] for sx, r in t.stones]
    return make_terrain(pts, stones)


@leaf
def depth(px, py, pts, ptr, seg, x0, reach):
    """Penetration of the point (px, py) into the profile polyline ``pts``: returns (depth,
    normal x, normal y), depth <= 0 outside. The normal points out of the ground, towards the
    closest point of the profile from the tip (see module doc). ``reach``: how far to look (m)."""
    last = pts.shape[0] - 1
    if px < pts[0, 0] or px >= pts[last, 0]:                 # beyond the profile: level for ever
        y_end = pts[0, 1] if px < pts[0, 0] else pts[last, 1]
        return y_end - py, 0.0, 1.0
    nbins = ptr.shape[0] - 1
    b0 = min(max(int((px - reach - x0) / BIN), 0), nbins - 1)
    b1 = min(max(int((px + reach - x0) / BIN), 0), nbins - 1)
    inside = False
    best, bx, by, sx, sy = 1e300, 0.0, 0.0, 1.0, 0.0
    for b in range(b0, b1 + 1):
        for a in range(ptr[b], ptr[b + 1]):
            s = seg[a]
            ax, ay, cx, cy = pts[s, 0], pts[s, 1], pts[s + 1, 0], pts[s + 1, 1]
            dx, dy = cx - ax, cy - ay
            if ax <= px < cx and py < ay + dy * (px - ax) / dx:
                inside = True
            if dy == 0.0 and ax <= px <= cx:                  # level ground: exactly below the tip
                qx, qy = px, ay
            else:
                L2 = dx * dx + dy * dy
                u = ((px - ax) * dx + (py - ay) * dy) / L2 if L2 > 0.0 else 0.0
                u = min(max(u, 0.0), 1.0)
                qx, qy = ax + u * dx, ay + u * dy
            d2 = (px - qx) ** 2 + (py - qy) ** 2
            if d2 < best:
                best, bx, by, sx, sy = d2, qx, qy, dx, dy
    if not inside:
        return -1.0, 0.0, 1.0
    d = math.sqrt(best)
    if d > 0.0:
        return d, (bx - px) / d, (by - py) / d
    n = math.sqrt(sx * sx + sy * sy)
    return 0.0, -sy / n, sx / n
