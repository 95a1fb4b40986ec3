"""Planar loads of the rigid simulation spread over the 3-D link, as consistent nodal forces.

Every load of one instant acts at a *site*; a site turns a planar force (link frame, N) into
nodal forces through the S2 shape functions (points on lines: exact Gauss quadrature along the
line; pressures on surfaces: scikit-fem facet quadrature):

* ``rail``: roller and idler contacts. The force at x = px is a line load across the running
  surface of both rails at y = rail_y (half on each rail, uniform across the rail's width at that
  x: inner bosses at the front, the cranked web in the middle, outer bosses at the rear).
  Tabulated at ``rail_table_step`` along x; a force between two table points is split linearly,
  which keeps its resultant and its moment exact (the load point moves linearly along x).
* ``ground``: grouser-tip contacts, uniform along a grouser's tip line across the full width (a
  flat, even ground under a stiff shoe); a contact between two tips (a stone under the grousers'
  envelope) is split linearly between their lines (``track_fe.link_loads.ground_weights``).
* bearing sites: a pin in a bore presses on the half of the surface it faces, with the pressure
  p0 cos(angle from the force), p0 = 2 |F| / (pi r length). ``front_bore``: joint force at the
  front pin on the bushing bore (|z| <= end of the bushing); ``rear_pin``: joint force at the rear
  pin, and a sprocket force at the rear end (it reaches this link through the previous link's
  bushing), on the pin where that bushing surrounds it; ``front_bushing``: a sprocket tooth on this
  link's bushing between the bosses. Tabulated for ``bearing_directions`` directions; a force is
  split onto the two neighbouring directions so that the resultant is exact (continuous in F).
* body loads of the floating frame (per kg of the consistent mass): rigid inertia -M (a + alpha x
  r), centrifugal +M omega^2 r_xy, gravity M g (link frame). Coriolis forces (2 omega x the
  elastic velocity) are neglected (small deformation, as in the paper).

Forces and points are link-frame (x, y); z = 0 is the symmetry plane. All functions are pure:
arrays in, arrays (or sparse matrices) out. Unknown numbering as in :mod:`track_fe.solid`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from skfem import Basis, FacetBasis

from track_fe.mesh import LinkMesh, locate

__all__ = ["shape_matrix", "line_points", "rail_distributions", "ground_distributions", "BearingSite",
           "bearing_sites", "bearing_loads", "bearing_torque", "body_loads", "vector_load", "resultant"]

_GAUSS3 = (np.array([-np.sqrt(0.6), 0.0, np.sqrt(0.6)]), np.array([5.0, 8.0, 5.0]) / 9.0)


def shape_matrix(basis: Basis, mesh: LinkMesh, points: np.ndarray) -> sp.csr_matrix:
    """(n_s, n_points) values of the scalar S2 shape functions at the points (m, mesh frame):
    column k applied to a force F gives the consistent nodal forces of F at point k."""
    points = np.atleast_2d(np.asarray(points, dtype=float))
    elems, _ = locate(mesh.nodes, mesh.hexes, points, tol=1e-8)
    # scikit-fem's own reference coordinates of the points (its reference cube is not VTK's)
    X = basis.mapping.invF(points.T[:, :, None], tind=elems)[:, :, 0]          # (3, n)
    dofs = basis.element_dofs[:, elems]                      # (20, n)
    vals = np.array([basis.elem.lbasis(X, i)[0] for i in range(basis.Nbfun)])   # (20, n)
    cols = np.broadcast_to(np.arange(len(elems)), dofs.shape)
    return sp.csr_matrix((vals.ravel(), (dofs.ravel(), cols.ravel())), shape=(basis.N, len(elems)))


def line_points(a: np.ndarray, b: np.ndarray, breaks: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Gauss points (3 per piece) and weights (fractions summing to 1) of a uniform line load
    from a to b (3,) m, cut at the parameters ``breaks`` in (0, 1) (element boundaries), exact
    for the S2 variation along a straight element edge."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    cuts = np.unique(np.concatenate(([0.0, 1.0], np.asarray(breaks, float)[(breaks > 0) & (breaks < 1)])))
    x, w = _GAUSS3
    s = np.concatenate([0.5 * (c0 + c1) + 0.5 * (c1 - c0) * x for c0, c1 in zip(cuts, cuts[1:])])
    ws = np.concatenate([0.5 * (c1 - c0) * w for c0, c1 in zip(cuts, cuts[1:])])
    return a + s[:, None] * (b - a), ws


def _z_breaks(mesh: LinkMesh) -> np.ndarray:
    return np.unique(np.round(mesh.nodes[:, 2], 12))


def _line_distributions(basis: Basis, mesh: LinkMesh, loads: list[list[tuple[np.ndarray, np.ndarray, float]]]
                        ) -> np.ndarray:
    """(n_s, n_loads) scalar nodal weights: load k is a unit total force spread uniformly over its
    segments (a, b, share) along z, all shape functions evaluated in one call."""
    zb = _z_breaks(mesh)
    pts, rows, wts = [], [], []
    for k, segments in enumerate(loads):
        for a, b, share in segments:
            t = (zb - a[2]) / (b[2] - a[2])
            p, w = line_points(a, b, t)
            pts.append(p)
            wts.append(share * w)
            rows.append(np.full(len(w), k))
    W = sp.csr_matrix((np.concatenate(wts), (np.arange(sum(len(w) for w in wts)), np.concatenate(rows))),
                      shape=(sum(len(w) for w in wts), len(loads)))
    return np.asarray((shape_matrix(basis, mesh, np.vstack(pts)) @ W).todense())


def rail_distributions(basis: Basis, mesh: LinkMesh, x_table: np.ndarray, crank_blend: float = 0.0) -> np.ndarray:
    """(n_s, n_x): nodal weights of a unit roller force at each x of ``x_table`` (link frame),
    spread across the running surface of both rails (half each). Within ``crank_blend`` (m) of a
    crank of the rail the force is shared between the |z| ranges either side, linearly in x
    (:meth:`track_fe.mesh.LinkMesh.rail_top_shares`; 0: the mesh's step). A contact beyond the
    table is applied at its end (the running surface is flat over |x| <= pitch/2)."""
    y = mesh.rail_top_y
    loads = []
    for x in x_table:
        loads.append([(np.array([xs, y, s * z0]), np.array([xs, y, s * z1]), 0.5 * share)
                      for xs, (z0, z1), share in mesh.rail_top_shares(float(x), crank_blend) for s in (1.0, -1.0)
                      if share > 0.0])
    return _line_distributions(basis, mesh, loads)


def ground_distributions(basis: Basis, mesh: LinkMesh) -> np.ndarray:
    """(n_s, 3): nodal weights of a unit ground force on each grouser tip line (full width)."""
    W2 = mesh.geometry.width / 2
    return _line_distributions(basis, mesh, [[(np.array([x, y, -W2]), np.array([x, y, W2]), 1.0)]
                                             for x, y in mesh.grouser_tips])


def vector_load(dist: np.ndarray, force) -> np.ndarray:
    """Nodal force vector (3 n_s,) of scalar weights ``dist`` (n_s,) times a force (fx, fy[, fz]) N."""
    f = np.zeros((dist.shape[0], 3))
    F = np.asarray(force, dtype=float)
    f[:, : F.size] = dist[:, None] * F[None, :]
    return f.ravel()


def resultant(f: np.ndarray, doflocs: np.ndarray, about=(0.0, 0.0, 0.0)) -> tuple[np.ndarray, np.ndarray]:
    """Resultant force (3,) N and moment (3,) N m about ``about`` of nodal forces f (3 n_s,)."""
    F = np.asarray(f).reshape(-1, 3)
    r = doflocs - np.asarray(about, dtype=float)
    return F.sum(axis=0), np.cross(r, F).sum(axis=0)


@dataclass(frozen=True)
class BearingSite:
    """A cylindrical bearing surface: axis (x, y) link frame m, radius m, |z| <= z_max,
    ``outward``: the solid lies outside the cylinder (a bore; pressure pushes outwards)."""

    name: str
    centre: tuple[float, float]
    radius: float
    z_max: float
    outward: bool


def bearing_sites(mesh: LinkMesh) -> tuple[BearingSite, ...]:
    """The three bearing sites of the link (see module doc), in the mesh's frame."""
    g = mesh.geometry
    (xr, yr), (xf, yf) = mesh.pin_centres
    return (BearingSite("front_bore", (xf, yf), g.pin_radius, g.z_inner_rail[1], True),
            BearingSite("rear_pin", (xr, yr), g.pin_radius, g.z_inner_rail[1], False),
            BearingSite("front_bushing", (xf, yf), g.bushing_radius, g.z_inner_rail[0], False))


def _site_facets(mesh: LinkMesh, skmesh, site: BearingSite, tol: float = 1e-7) -> np.ndarray:
    bf = skmesh.boundary_facets()
    verts = skmesh.p[:, skmesh.facets[:, bf]]                  # (3, 4, n)
    r = np.hypot(verts[0] - site.centre[0], verts[1] - site.centre[1])
    sel = np.all(np.abs(r - site.radius) < tol, axis=0) & np.all(np.abs(verts[2]) <= site.z_max + tol, axis=0)
    if not np.any(sel):
        raise ValueError(f"bearing site {site.name}: no boundary facets at r = {site.radius} m")
    return bf[sel]


def bearing_loads(basis: Basis, mesh: LinkMesh, site: BearingSite, n_dir: int, intorder: int = 4
                  ) -> tuple[sp.csc_matrix, np.ndarray, np.ndarray]:
    """Cosine bearing pressure on ``site`` for n_dir force directions (angles 2 pi k / n_dir).

    Returns (F (3 n_s, n_dir) nodal force vectors, R (n_dir, 2) their exact resultants (N, about
    1 N each), inv (n_dir, 2, 2): for a force between directions k and k+1, ``inv[k] @ F_xy`` gives
    the weights (a, b) of columns k, k+1 with a R_k + b R_{k+1} = F). The pressure is radial,
    so every column has zero moment about the pin axis."""
    facets = _site_facets(mesh, basis.mesh, site)
    fb = FacetBasis(basis.mesh, basis.elem, facets=facets, intorder=intorder)
    xq = np.asarray(fb.global_coordinates())                    # (3, n_f, n_q)
    dx = fb.dx                                                  # (n_f, n_q)
    rx, ry = xq[0] - site.centre[0], xq[1] - site.centre[1]
    rn = np.hypot(rx, ry)
    sgn = 1.0 if site.outward else -1.0
    ex, ey = sgn * rx / rn, sgn * ry / rn                       # pressure direction on the solid
    length = 2.0 * site.z_max
    p0 = 2.0 / (np.pi * site.radius * length)                   # unit force
    # Q: (n_s, n_f n_q) shape function times quadrature weight
    rows = np.concatenate([fb.element_dofs[i][:, None].repeat(dx.shape[1], 1).ravel() for i in range(fb.Nbfun)])
    cols = np.tile(np.arange(dx.size), fb.Nbfun)
    vals = np.concatenate([(np.asarray(fb.basis[i][0]) * dx).ravel() for i in range(fb.Nbfun)])
    Q = sp.csr_matrix((vals, (rows, cols)), shape=(basis.N, dx.size))
    ang = 2.0 * np.pi * np.arange(n_dir) / n_dir
    cols_out, R = [], np.empty((n_dir, 2))
    for k, a in enumerate(ang):
        c = np.maximum(0.0, ex * np.cos(a) + ey * np.sin(a)) * p0
        fx, fy = Q @ (c * ex).ravel(), Q @ (c * ey).ravel()
        f = np.zeros((basis.N, 3))
        f[:, 0], f[:, 1] = fx, fy
        cols_out.append(sp.csc_matrix(f.reshape(-1, 1)))
        R[k] = fx.sum(), fy.sum()
    inv = np.empty((n_dir, 2, 2))
    for k in range(n_dir):
        inv[k] = np.linalg.inv(np.column_stack((R[k], R[(k + 1) % n_dir])))
    return sp.hstack(cols_out).tocsc(), R, inv


def bearing_torque(basis: Basis, mesh: LinkMesh, site: BearingSite, intorder: int = 4) -> np.ndarray:
    """Nodal forces (3 n_s,) of a unit torque (1 N m about +z, on the solid) at a bearing site: a
    uniform tangential traction t ~ e_theta on its surface (what the friction or damping of a pin
    turning in its bore applies). Its resultant force is zero; it is scaled so that its moment
    about the pin axis is exactly 1 N m on the meshed surface (the faceted bore has 0.3-1 % less
    area and lever arm than the cylinder 2 pi r L, r)."""
    facets = _site_facets(mesh, basis.mesh, site)
    fb = FacetBasis(basis.mesh, basis.elem, facets=facets, intorder=intorder)
    xq = np.asarray(fb.global_coordinates())
    dx = fb.dx
    rx, ry = xq[0] - site.centre[0], xq[1] - site.centre[1]
    rn = np.hypot(rx, ry)
    tau = 1.0 / (2.0 * np.pi * site.radius**2 * (2.0 * site.z_max))
    tx, ty = -ry / rn * tau, rx / rn * tau                      # e_theta, counter-clockwise about +z
    rows = np.concatenate([fb.element_dofs[i][:, None].repeat(dx.shape[1], 1).ravel() for i in range(fb.Nbfun)])
    cols = np.tile(np.arange(dx.size), fb.Nbfun)
    vals = np.concatenate([(np.asarray(fb.basis[i][0]) * dx).ravel() for i in range(fb.Nbfun)])
    Q = sp.csr_matrix((vals, (rows, cols)), shape=(basis.N, dx.size))
    f = np.zeros((basis.N, 3))
    f[:, 0], f[:, 1] = Q @ tx.ravel(), Q @ ty.ravel()
    _, moment = resultant(f.ravel(), basis.doflocs.T, about=(*site.centre, 0.0))
    return f.ravel() / moment[2]


def bearing_split(angle_step: float, inv: np.ndarray, fx: np.ndarray, fy: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Sector k and weights (a, b) of tabulated bearing columns k, k+1 for forces (fx, fy)."""
    n = inv.shape[0]
    ang = np.mod(np.arctan2(fy, fx), 2.0 * np.pi)
    k = np.minimum((ang / angle_step).astype(np.int64), n - 1)
    ab = np.einsum("kij,kj->ki", inv[k], np.column_stack((fx, fy)))
    return k, ab[:, 0], ab[:, 1]


def body_loads(M: sp.spmatrix, doflocs: np.ndarray) -> dict[str, np.ndarray]:
    """Floating-frame body loads of the consistent mass M for unit kinematics (link frame):
    ``inertia`` (3 n_s, 3): -M times the field of unit a_x, a_y, alpha (about the origin = CoM);
    ``centrifugal`` (3 n_s,): +M (x, y, 0), times omega^2; ``gravity`` (3 n_s, 2): M times a unit
    acceleration of gravity along x, y."""
    n = len(doflocs)
    tx, ty, rz = np.zeros(3 * n), np.zeros(3 * n), np.zeros(3 * n)
    tx[0::3] = 1.0
    ty[1::3] = 1.0
    rz[0::3], rz[1::3] = -doflocs[:, 1], doflocs[:, 0]
    rxy = np.zeros(3 * n)
    rxy[0::3], rxy[1::3] = doflocs[:, 0], doflocs[:, 1]
    Mt = np.column_stack((M @ tx, M @ ty))
    return {"inertia": -np.column_stack((Mt, M @ rz)), "centrifugal": M @ rxy, "gravity": Mt}
