"""Geometry of one track link and its hexahedral mesh.

The link (the paper's Section 6, Figure 12): a shoe plate ``shoe_length`` long and ``width`` wide
with three tapered grousers across the width, and two offset rails ("tracks") standing on it.
Each rail has a bushing boss at its front end (inboard, ``rail_inner_z <= |z| <= rail_inner_z +
rail_width``) and a pin boss at its rear end (outboard, the next ``rail_width`` outwards), joined by
a cranked web with a lightening window. The bushing is pressed into the front bosses and spans
between them; the pin (hollow: a lubricant bore) is pressed into the rear bosses and spans between
them, where the previous link's bushing surrounds it. Rail top (running surface) flat over
``|x| <= pitch/2`` and rounded at the ends.

Frames. The mesh is built in a *pin-line frame* (x from the midpoint of the two pin centres, y from
the pin line, z across the width) and then shifted by its computed centre of mass into the *link
frame* of ``track_sim/config.py``: origin at the CoM, pins at (+-pitch/2, pin_y), running surface at
y = rail_y, grouser tips at (grouser_x[k], grouser_y). The dimensions that the contract fixes come
from ``vehicle.yaml``; the rest from ``link_fe.yaml``.

Mesh. Block-structured (see :mod:`track_fe.blocks`): O-grids around the bores, structured web,
plate and grousers, swept along z; element numbers are stable for a given configuration (slab by
slab from -z to +z, profile cells in block order: rear boss, front boss, web, plate, grousers).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from track_fe.blocks import Block, extrude, merge, ogrid_block, structured_block

__all__ = ["LinkGeometry", "LinkMesh", "build_link_mesh", "geometry_from_config", "element_at", "locate", "PARTS"]

PARTS = ("pin", "rear_boss", "bushing", "front_boss", "web", "plate", "grouser")
"""Part names; ``LinkMesh.part`` holds an index into this tuple per element."""


@dataclass(frozen=True)
class LinkGeometry:
    """Dimensions of the link, metres. ``rail_half_height`` is the rail top above the pin line
    (``rail_y - pin_y``): the rails are symmetric about the pin line, so it is also the boss
    half-size and the depth of the rail bottom (the plate top) below the pin line. ``grouser_tip``
    is the grouser tip depth below the pin line, negative (``grouser_y - pin_y``)."""

    pitch: float
    rail_half_height: float
    grouser_tip: float
    grouser_x: tuple[float, float, float]
    width: float
    shoe_length: float
    bushing_radius: float
    pin_radius: float
    pin_bore_radius: float
    plate_thickness: float
    grouser_tip_width: float
    rail_width: float
    rail_inner_z: float
    window_half_length: float
    window_bottom: float
    window_top: float
    n_side: int = 6
    n_plate_rows: int = 1
    n_grouser_rows: int = 2
    n_z_centre: int = 1
    n_z_overhang: int = 3

    def check(self) -> None:
        """Raise ValueError naming the first inconsistent dimension."""
        B, P = self.rail_half_height, self.pitch / 2
        rules = [
            (0 < self.pin_bore_radius < self.pin_radius < self.bushing_radius < B,
             "need 0 < pin_bore_radius < pin_radius < bushing_radius < rail_half_height"),
            (0 < self.window_half_length < P - B, "window_half_length must lie in (0, pitch/2 - rail_half_height)"),
            (-B < self.window_bottom < self.window_top < B, "need -rail_half_height < window_bottom < window_top"),
            (self.plate_thickness > 0 and -B - self.plate_thickness > self.grouser_tip,
             "plate_thickness must leave a grouser: grouser tip below the plate bottom"),
            (self.rail_inner_z > 0 and self.rail_inner_z + 2 * self.rail_width < self.width / 2,
             "rails must fit inside the width: rail_inner_z + 2 rail_width < width/2"),
            (P - B < self.shoe_length / 2 < P + B, "shoe ends must lie under the bosses"),
            (all(abs(g) + self.grouser_tip_width / 2 < self.shoe_length / 2 for g in self.grouser_x),
             "grousers must lie on the shoe plate"),
            (self.n_side % 6 == 0, "n_side must be a multiple of 6 (two rows per chord and window)"),
        ]
        for ok, msg in rules:
            if not ok:
                raise ValueError(f"link geometry: {msg}")

    @property
    def z_inner_rail(self) -> tuple[float, float]:
        """|z| range of the front (bushing-end, inboard) rail bosses."""
        return (self.rail_inner_z, self.rail_inner_z + self.rail_width)

    @property
    def z_outer_rail(self) -> tuple[float, float]:
        """|z| range of the rear (pin-end, outboard) rail bosses."""
        return (self.rail_inner_z + self.rail_width, self.rail_inner_z + 2 * self.rail_width)

    @property
    def z_web(self) -> tuple[float, float]:
        """|z| range of the cranked web between the bosses (half a rail width outboard)."""
        return (self.rail_inner_z + self.rail_width / 2, self.rail_inner_z + 1.5 * self.rail_width)


@dataclass(frozen=True)
class LinkMesh:
    """Hexahedral mesh of one link. nodes (N, 3) m, hexes (E, 8) VTK order, part (E,) index into
    :data:`PARTS`. ``offset`` is the pin-line-frame position of this mesh's origin (the CoM after
    :meth:`shifted`); ``geometry`` the dimensions it was built from."""

    nodes: np.ndarray
    hexes: np.ndarray
    part: np.ndarray
    geometry: LinkGeometry
    offset: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def shifted(self, origin_in_pin_frame: np.ndarray) -> LinkMesh:
        """The same mesh with its origin moved to ``origin_in_pin_frame`` (pin-line frame, m)."""
        o = np.asarray(origin_in_pin_frame, dtype=float)
        return LinkMesh(self.nodes - (o - self.offset), self.hexes, self.part, self.geometry, o.copy())

    def to_link(self, p_pin_frame) -> np.ndarray:
        """Pin-line-frame point(s) (..., 2 or 3) to this mesh's frame."""
        p = np.asarray(p_pin_frame, dtype=float)
        return p - self.offset[: p.shape[-1]]

    @property
    def pin_centres(self) -> np.ndarray:
        """(2, 2): rear and front pin centres (x, y) in this mesh's frame, m."""
        P = self.geometry.pitch / 2
        return self.to_link(np.array([[-P, 0.0], [P, 0.0]]))

    @property
    def rail_top_y(self) -> float:
        return float(self.to_link(np.array([0.0, self.geometry.rail_half_height]))[1])

    @property
    def grouser_tips(self) -> np.ndarray:
        """(3, 2) grouser tip centres (x, y) in this mesh's frame, m."""
        g = self.geometry
        return self.to_link(np.array([[x, g.grouser_tip] for x in g.grouser_x]))

    def rail_top_z(self, x_link: float) -> tuple[float, float]:
        """|z| range of the running surface of one rail at link-frame x (m)."""
        g = self.geometry
        x = x_link + self.offset[0]
        edge = g.pitch / 2 - g.rail_half_height
        if x > edge:
            return g.z_inner_rail
        if x < -edge:
            return g.z_outer_rail
        return g.z_web

    @property
    def rail_cranks(self) -> tuple[float, float]:
        """Link-frame x (m) of the two steps of the running surface's |z| range (rear boss | web |
        front boss: the cranked rail, whose lateral offset the mesh makes a step)."""
        g = self.geometry
        edge = g.pitch / 2 - g.rail_half_height
        return -edge - self.offset[0], edge - self.offset[0]

    def rail_top_shares(self, x_link: float, blend: float = 0.0) -> list[tuple[float, tuple[float, float], float]]:
        """Where a roller force at link-frame x acts on the running surface: [(x, |z| range, share)].
        One line across the range at x (share 1), or within ``blend`` (m) around a crank x_c a line
        on each side's range, the far side's share b rising linearly across the blend, the far line
        at the crank and the near one moved away from it so that the shares' mean x is x (the
        resultant and the moment stay exact; the load crosses the step over the blend length
        instead of at once)."""
        for xc in self.rail_cranks:
            if blend > 0.0 and abs(x_link - xc) < blend / 2:
                b = (x_link - xc) / blend + 0.5                        # share of the range beyond the crank
                eps = 1e-7
                if x_link < xc:                                        # near side before the crank
                    xl, xr = (x_link - b * xc) / (1.0 - b), xc + eps
                else:
                    xl, xr = xc - eps, (x_link - (1.0 - b) * xc) / b
                return [(xl, self.rail_top_z(xc - blend), 1.0 - b), (xr, self.rail_top_z(xc + blend), b)]
        return [(x_link, self.rail_top_z(x_link), 1.0)]


def _profile(g: LinkGeometry) -> Block:
    """The x-y profile of the link in the pin-line frame as one merged quad block."""
    P, B, ns = g.pitch / 2, g.rail_half_height, g.n_side
    L2 = g.shoe_length / 2
    rear = ogrid_block((-P, 0.0), B, ns, [g.pin_bore_radius, g.pin_radius, g.bushing_radius],
                       ["pin", "rear_boss", "rear_boss"], rounded_quadrant=1, bottom_snap=(-L2,))
    front = ogrid_block((P, 0.0), B, ns, [g.pin_radius, g.bushing_radius], ["bushing", "front_boss"],
                        rounded_quadrant=0, bottom_snap=(L2,))
    # web: post | three chord columns | post; rows: bottom chord | window | top chord
    e, xw = P - B, g.window_half_length
    xs = np.array([-e, -xw, -xw / 3, xw / 3, xw, e])
    nb = ns // 3
    uniform = np.linspace(-B, B, ns + 1)
    remapped = np.concatenate((np.linspace(-B, g.window_bottom, nb + 1)[:-1],
                               np.linspace(g.window_bottom, g.window_top, ns - 2 * nb + 1)[:-1],
                               np.linspace(g.window_top, B, nb + 1)))
    Y = np.array([uniform if i in (0, len(xs) - 1) else remapped for i in range(len(xs))])
    X = np.repeat(xs[:, None], ns + 1, axis=1)
    tags = np.full((len(xs) - 1, ns), "web", dtype=object)
    tags[1:4, nb:ns - nb] = ""
    web = structured_block(X, Y, tags)
    # plate: columns at the rail-bottom nodes under the shoe
    bottom = []
    for blk in (rear, web, front):
        sel = np.isclose(blk.nodes[:, 1], -B) & (np.abs(blk.nodes[:, 0]) <= L2 + 1e-9)
        bottom.append(blk.nodes[sel, 0])
    px = np.unique(np.round(np.concatenate(bottom), 10))
    if not (np.isclose(px[0], -L2) and np.isclose(px[-1], L2)):
        raise ValueError("shoe ends do not land on rail-bottom nodes")
    ny = g.n_plate_rows
    py = np.linspace(-B - g.plate_thickness, -B, ny + 1)
    plate = structured_block(np.repeat(px[:, None], ny + 1, axis=1), np.repeat(py[None, :], px.size, axis=0),
                             np.full((px.size - 1, ny), "plate", dtype=object))
    grousers = []
    centres = 0.5 * (px[1:] + px[:-1])
    ng = g.n_grouser_rows
    gy = np.linspace(g.grouser_tip, -B - g.plate_thickness, ng + 1)
    s = np.linspace(0.0, 1.0, ng + 1)                     # 0 at the tip, 1 at the root
    for gx in g.grouser_x:
        j = int(np.argmin(np.abs(centres - gx)))
        xa, xb = px[j], px[j + 1]
        tw = g.grouser_tip_width / 2
        Xg = np.array([(gx - tw) + s * (xa - (gx - tw)), (gx + tw) + s * (xb - (gx + tw))])
        grousers.append(structured_block(Xg, np.repeat(gy[None, :], 2, axis=0),
                                         np.full((1, ng), "grouser", dtype=object)))
    return merge([rear, front, web, plate, *grousers])


def _z_nodes(g: LinkGeometry) -> np.ndarray:
    w, zi = g.rail_width, g.rail_inner_z
    breaks = [0.0, zi, zi + w / 2, zi + w, zi + 1.5 * w, zi + 2 * w, g.width / 2]
    counts = [g.n_z_centre, 1, 1, 1, 1, g.n_z_overhang]
    half = np.concatenate([np.linspace(a, b, n + 1)[:-1] for a, b, n in zip(breaks, breaks[1:], counts)]
                          + [[g.width / 2]])
    return np.concatenate((-half[:0:-1], half))


def build_link_mesh(g: LinkGeometry) -> LinkMesh:
    """Mesh the link in its pin-line frame (call :meth:`LinkMesh.shifted` with the CoM after)."""
    g.check()
    prof = _profile(g)
    W2 = g.width / 2
    presence = {
        "grouser": (0.0, W2), "plate": (0.0, W2),
        "bushing": (0.0, g.z_inner_rail[1]), "front_boss": g.z_inner_rail,
        "pin": (0.0, g.z_outer_rail[1]), "rear_boss": g.z_outer_rail,
        "web": g.z_web,
    }
    nodes, hexes, quad_of = extrude(prof, _z_nodes(g), presence)
    part = np.array([PARTS.index(prof.tags[q]) for q in quad_of], dtype=np.int8)
    return LinkMesh(nodes, hexes, part, g)


# --- point location ---------------------------------------------------------------------------



def _trilinear(ref: np.ndarray) -> np.ndarray:
    """VTK hex trilinear shape functions at reference points (n, 3) in [0, 1]^3 -> (n, 8)."""
    r, s, t = ref[:, 0], ref[:, 1], ref[:, 2]
    a, b, c = 1 - r, 1 - s, 1 - t
    return np.column_stack((a * b * c, r * b * c, r * s * c, a * s * c, a * b * t, r * b * t, r * s * t, a * s * t))


def _trilinear_grad(ref: np.ndarray) -> np.ndarray:
    r, s, t = ref[:, 0], ref[:, 1], ref[:, 2]
    a, b, c = 1 - r, 1 - s, 1 - t
    dr = np.column_stack((-b * c, b * c, s * c, -s * c, -b * t, b * t, s * t, -s * t))
    ds = np.column_stack((-a * c, -r * c, r * c, a * c, -a * t, -r * t, r * t, a * t))
    dt = np.column_stack((-a * b, -r * b, -r * s, -a * s, a * b, r * b, r * s, a * s))
    return np.stack((dr, ds, dt), axis=1)          # (n, 3, 8)


def locate(nodes: np.ndarray, hexes: np.ndarray, points: np.ndarray, tol: float = 1e-9
           ) -> tuple[np.ndarray, np.ndarray]:
    """Element containing each point and the point's reference coordinates in it.

    points (n, 3) m. Returns (elements (n,) int, ref (n, 3) in [0, 1]^3 in VTK corner order:
    r along corner 0->1, s along 0->3, t along 0->4; scikit-fem's reference coordinates of the
    same brick are 1 - ref, its reference cube being numbered from the opposite corner). A point on a shared
    face or edge goes to the lowest-numbered element holding it. Raises ValueError for a point
    more than ``tol`` m outside every element. Inverse trilinear map by Newton's method, all
    (point, candidate element) pairs at once.
    """
    pts = np.atleast_2d(np.asarray(points, dtype=float))
    corners = nodes[hexes]                                    # (E, 8, 3)
    lo, hi = corners.min(axis=1) - tol, corners.max(axis=1) + tol
    inside_box = np.all((lo[None] <= pts[:, None]) & (pts[:, None] <= hi[None]), axis=2)   # (n, E)
    ip, ie = np.nonzero(inside_box)                           # candidate pairs, ie ascending per point
    X = corners[ie]                                           # (k, 8, 3)
    x = pts[ip]
    ref = np.full((ip.size, 3), 0.5)
    for _ in range(40):
        f = np.einsum("ka,kad->kd", _trilinear(ref), X) - x
        J = np.einsum("kia,kad->kid", _trilinear_grad(ref), X)      # d x_d / d ref_i
        d = np.linalg.solve(np.transpose(J, (0, 2, 1)), -f[..., None])[..., 0]
        ref = ref + d
        if np.max(np.abs(d), initial=0.0) < 1e-13:
            break
    outside = np.max(np.maximum(0.0, np.maximum(-ref, ref - 1.0)), axis=1) * np.max(hi[ie] - lo[ie], axis=1)
    ok = outside <= tol
    elems = np.full(len(pts), -1, dtype=np.int64)
    refs = np.zeros((len(pts), 3))
    best = np.full(len(pts), np.inf)
    for k in np.flatnonzero(ok):                              # first (lowest-numbered) exact hit wins
        p = ip[k]
        if outside[k] < best[p] - 1e-15:
            best[p], elems[p], refs[p] = outside[k], ie[k], np.clip(ref[k], 0.0, 1.0)
    missing = np.flatnonzero(elems < 0)
    if missing.size:
        raise ValueError(f"point {tuple(np.round(pts[missing[0]], 6))} m is outside the mesh")
    return elems, refs


def element_at(mesh: LinkMesh, point) -> int:
    """Number of the element containing ``point`` (x, y, z) m in the mesh's frame."""
    return int(locate(mesh.nodes, mesh.hexes, np.asarray(point, dtype=float)[None, :])[0][0])


def geometry_from_config(fe, chain, **overrides) -> LinkGeometry:
    """LinkGeometry from the ``link_fe.yaml`` tree ``fe`` and the ``chain`` section of
    ``vehicle.yaml``; keyword overrides replace single fields (used by :mod:`track_fe.tune`)."""
    g, m = fe.geometry, fe.mesh
    kw = dict(
        pitch=chain.pitch, rail_half_height=chain.rail_y - chain.pin_y, grouser_tip=chain.grouser_y - chain.pin_y,
        grouser_x=tuple(chain.grouser_x), width=chain.width, shoe_length=chain.shoe_length,
        bushing_radius=chain.bushing_radius, pin_radius=g.pin_radius, pin_bore_radius=g.pin_bore_radius,
        plate_thickness=g.plate_thickness, grouser_tip_width=g.grouser_tip_width, rail_width=g.rail_width,
        rail_inner_z=g.rail_inner_z, window_half_length=g.window_half_length, window_bottom=g.window_bottom,
        window_top=g.window_top, n_side=m.boss_cells_per_side, n_plate_rows=m.plate_rows,
        n_grouser_rows=m.grouser_rows, n_z_centre=m.z_centre_slabs, n_z_overhang=m.z_overhang_slabs,
    )
    kw.update(overrides)
    return LinkGeometry(**kw)
