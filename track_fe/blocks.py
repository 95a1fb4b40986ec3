"""Block-structured quad meshing of a planar profile and its extrusion into hexahedra.

A link profile (the x-y section) is the union of a few mapped blocks: O-grids around the pin and
bushing bores (rings of circles, then the boss square) and structured blocks (rail web, shoe
plate, grousers). Blocks meet with identical node positions on shared edges; :func:`merge` joins
coincident nodes. :func:`extrude` sweeps the quads along z and keeps a brick where the quad's
part is present in that z slab, so plate, rails, bushing and pin share nodes by construction.

Pure numpy / scipy; every length in metres. Quads are counter-clockwise in (x, y); hexahedra
are returned in VTK order (bottom face 0-1-2-3 counter-clockwise seen from +z, top face 4-7).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

__all__ = ["Block", "ogrid_block", "structured_block", "merge", "extrude", "square_perimeter"]


@dataclass(frozen=True)
class Block:
    """A planar quad patch: nodes (n, 2) m, quads (q, 4) node indices (CCW), tags (q,) part names."""

    nodes: np.ndarray
    quads: np.ndarray
    tags: tuple[str, ...]


def square_perimeter(half: float, n_side: int) -> np.ndarray:
    """Points of a square of half-size ``half`` (centred at 0), ``n_side`` cells per side, CCW,
    starting at (half, 0) (``n_side`` even). Returns (4 n_side, 2) m."""
    if n_side % 2:
        raise ValueError("n_side must be even (a node at the middle of each side)")
    h = 2.0 * half / n_side
    tau = np.arange(4 * n_side) * h            # arc length along the perimeter from (half, 0)
    pts = np.empty((tau.size, 2))
    for k, t in enumerate(tau):
        if t <= half:                          # right side, going up
            pts[k] = (half, t)
        elif t <= 3 * half:                    # top side, going left
            pts[k] = (half - (t - half), half)
        elif t <= 5 * half:                    # left side, going down
            pts[k] = (-half, half - (t - 3 * half))
        elif t <= 7 * half:                    # bottom side, going right
            pts[k] = (-half + (t - 5 * half), -half)
        else:                                  # right side, lower half, going up
            pts[k] = (half, -half + (t - 7 * half))
    return pts


def ogrid_block(centre: tuple[float, float], half: float, n_side: int, radii: list[float], tags: list[str],
                rounded_quadrant: int | None = None, bottom_snap: tuple[float, ...] = ()) -> Block:
    """O-grid of a square boss of half-size ``half`` around ``centre`` with circular rings.

    ``radii`` (increasing, < half) are circles; the innermost bounds a hole (bore). Ring layer k
    (between circle k and circle k+1, the last one between the outermost circle and the square)
    gets ``tags[k]``; ``len(tags) == len(radii)``. Every ring has ``4 n_side`` nodes at uniform
    angles, the square boundary has its nodes at uniform spacing ``2 half / n_side`` so it matches
    structured neighbours. ``rounded_quadrant`` q in 0..3 replaces the square boundary of that
    quadrant (angles q*90..(q+1)*90 deg) by the circle of radius ``half`` (a rounded rail end).
    ``bottom_snap``: global x values; the bottom-side node nearest to each is moved there (plate
    ends that must lie on this edge).
    """
    if len(tags) != len(radii):
        raise ValueError("one tag per ring layer: len(tags) == len(radii)")
    if not all(0.0 < a < b for a, b in zip(radii, list(radii[1:]) + [half])):
        raise ValueError(f"radii must increase and stay inside the square: {radii}, half {half}")
    cx, cy = centre
    n_theta = 4 * n_side
    ang = 2.0 * np.pi * np.arange(n_theta) / n_theta
    unit = np.column_stack((np.cos(ang), np.sin(ang)))
    rings = [r * unit for r in radii]
    square = square_perimeter(half, n_side)
    if rounded_quadrant is not None:
        q = rounded_quadrant
        lo, hi = q * np.pi / 2, (q + 1) * np.pi / 2
        sel = (ang >= lo - 1e-12) & (ang <= hi + 1e-12)
        square[sel] = half * unit[sel]
    h = 2.0 * half / n_side
    for xs in bottom_snap:
        bottom = np.flatnonzero(np.isclose(square[:, 1], -half) & (np.abs(square[:, 0]) < half - 1e-12))
        k = bottom[np.argmin(np.abs(square[bottom, 0] + cx - xs))]
        if abs(square[k, 0] + cx - xs) > h / 2 + 1e-12:
            raise ValueError(f"bottom_snap x={xs} is not within half a cell of the boss bottom edge")
        square[k, 0] = xs - cx
    rings.append(square)
    pts = np.vstack(rings) + np.array([cx, cy])
    quads, qtags = [], []
    for layer, tag in enumerate(tags):
        inner = layer * n_theta
        outer = (layer + 1) * n_theta
        for k in range(n_theta):
            k1 = (k + 1) % n_theta
            quads.append((inner + k, outer + k, outer + k1, inner + k1))
            qtags.append(tag)
    return Block(pts, np.array(quads, dtype=np.int64), tuple(qtags))


def structured_block(X: np.ndarray, Y: np.ndarray, tags: np.ndarray) -> Block:
    """Structured patch from node coordinates X, Y of shape (ni+1, nj+1) (i along x, j along y)
    and ``tags`` (ni, nj) of part names, '' for a void cell."""
    ni, nj = tags.shape
    if X.shape != (ni + 1, nj + 1) or Y.shape != X.shape:
        raise ValueError("X, Y must have shape (ni+1, nj+1) for tags of shape (ni, nj)")
    idx = np.arange((ni + 1) * (nj + 1)).reshape(ni + 1, nj + 1)
    quads, qtags = [], []
    for i in range(ni):
        for j in range(nj):
            if tags[i, j]:
                quads.append((idx[i, j], idx[i + 1, j], idx[i + 1, j + 1], idx[i, j + 1]))
                qtags.append(str(tags[i, j]))
    pts = np.column_stack((X.ravel(), Y.ravel()))
    return Block(pts, np.array(quads, dtype=np.int64).reshape(-1, 4), tuple(qtags))


def merge(blocks: list[Block], tol: float = 1e-7) -> Block:
    """Join blocks, merging nodes closer than ``tol`` (m); drops nodes no quad uses. Node order:
    first use, block by block (deterministic)."""
    pts = np.vstack([b.nodes for b in blocks])
    offsets = np.cumsum([0] + [len(b.nodes) for b in blocks])
    quads = np.vstack([b.quads + off for b, off in zip(blocks, offsets[:-1]) if len(b.quads)])
    tags = tuple(t for b in blocks for t in b.tags)
    # union of coincident nodes: map each node to the smallest index within tol
    rep = np.arange(len(pts))
    for i, j in sorted(cKDTree(pts).query_pairs(tol)):
        ri, rj = rep[i], rep[j]
        while rep[ri] != ri:
            ri = rep[ri]
        while rep[rj] != rj:
            rj = rep[rj]
        rep[max(ri, rj)] = min(ri, rj)
    for i in range(len(rep)):
        r = i
        while rep[r] != r:
            r = rep[r]
        rep[i] = r
    quads = rep[quads]
    used, first = np.unique(quads.ravel(), return_index=True)
    order = used[np.argsort(first)]           # nodes numbered by first appearance in the quad list
    new = np.full(len(pts), -1)
    new[order] = np.arange(order.size)
    quads = new[quads]
    if np.any([len(set(q)) < 4 for q in quads]):
        raise ValueError("degenerate quad after merging (two corners coincide)")
    return Block(pts[order], quads, tags)


def quad_areas(nodes: np.ndarray, quads: np.ndarray) -> np.ndarray:
    """Signed areas (m^2) of quads, positive when counter-clockwise."""
    x, y = nodes[quads, 0], nodes[quads, 1]
    return 0.5 * np.sum(x * np.roll(y, -1, axis=1) - np.roll(x, -1, axis=1) * y, axis=1)


def extrude(profile: Block, z_nodes: np.ndarray, presence: dict[str, tuple[float, float]]
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Sweep a profile along z. A brick (quad q, slab k) exists when the slab's mid-plane |z| lies
    within ``presence[tag_q] = (|z|_min, |z|_max)``. Returns nodes (N, 3) m, hexes (E, 8) VTK
    order, and the index of each brick's quad in ``profile.quads``. Bricks are numbered slab by
    slab (-z to +z), quads in profile order within a slab: a stable numbering for a given profile.
    """
    z_nodes = np.asarray(z_nodes, dtype=float)
    if np.any(np.diff(z_nodes) <= 0):
        raise ValueError("z_nodes must increase")
    if np.any(quad_areas(profile.nodes, profile.quads) <= 0):
        raise ValueError("profile has a quad that is not counter-clockwise (or has zero area)")
    n2 = len(profile.nodes)
    zmid = np.abs(0.5 * (z_nodes[1:] + z_nodes[:-1]))
    hexes, quad_of = [], []
    for k, zm in enumerate(zmid):
        for q, (quad, tag) in enumerate(zip(profile.quads, profile.tags)):
            lo, hi = presence[tag]
            if lo - 1e-12 <= zm <= hi + 1e-12:
                hexes.append(np.concatenate((quad + k * n2, quad + (k + 1) * n2)))
                quad_of.append(q)
    hexes = np.array(hexes, dtype=np.int64)
    used, first = np.unique(hexes.ravel(), return_index=True)
    order = used[np.argsort(first)]
    new = np.full(n2 * len(z_nodes), -1)
    new[order] = np.arange(order.size)
    all_nodes = np.column_stack((np.tile(profile.nodes, (len(z_nodes), 1)), np.repeat(z_nodes, n2)))
    return all_nodes[order], new[hexes], np.array(quad_of, dtype=np.int64)
