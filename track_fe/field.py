"""Stresses in every element of a link at any instant, as a linear map of its loads and modal state.

The loads of a step are a combination of the link model's unit loads (running-surface table
points, grouser tips, tabulated bearing directions, pin torques, body loads): reading a step with
*one-hot* tables (:func:`unit_tables`, one column per unit load) through the estimator's own
kernel gives its coefficients c (n_unit,). With E the element-average stresses of each unit load
(inertia-relief statics, all modes) and Psi_f those of each retained mode, the whole field by mode
acceleration is

    sigma(t) = E c(t) + Psi_f (q - p / omega^2)(t)      (n_elements x 6 components)

(:class:`FieldModel`, built once per link model in ~1 min and cached). This is the full-field
stress history the fatigue hot-spot search screens (:mod:`track_fe.hot_spot`).
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numpy as np
import scipy.sparse as sp

from track_fe.link import LinkModel, _cache_dir
from track_fe.link_loads import LoadBlock, LoadTables
from track_fe.solid import average_gradients, stress_from_gradients
from track_fe.steps import project_block

__all__ = ["unit_layout", "unit_tables", "unit_load_vectors", "FieldModel", "last_step"]


def unit_layout(tables) -> dict[str, tuple[int, tuple[int, ...]]]:
    """Where each kind of unit load sits in c: name -> (first column, shape of its block)."""
    shapes = {"rail": tables.rail.shape[:2], "ground": tables.ground.shape[:2], "bearing": tables.bearing.shape[:2],
              "torque": tables.torque.shape[:1], "inertia": tables.inertia.shape[:1], "centrifugal": (1,),
              "gravity": tables.gravity.shape[:1]}
    out, start = {}, 0
    for k, s in shapes.items():
        out[k] = (start, tuple(int(x) for x in s))
        start += int(np.prod(s))
    return out


def _one_hot(layout: dict, name: str, n: int) -> np.ndarray:
    start, shape = layout[name]
    size = int(np.prod(shape))
    out = np.zeros((size, n))
    out[np.arange(size), start + np.arange(size)] = 1.0
    return out.reshape(*shape, n)


def unit_tables(tables, grouser_x, rail_cubic: bool = False) -> tuple[LoadTables, int]:
    """Kernel tables whose rows are unit vectors (see module doc), and the number of unit loads."""
    lay = unit_layout(tables)
    n = sum(int(np.prod(s)) for _, s in lay.values())
    T = LoadTables.of(tables, grouser_x, rail_cubic)._replace(
        rail=_one_hot(lay, "rail", n), ground=_one_hot(lay, "ground", n), bearing=_one_hot(lay, "bearing", n),
        torque=_one_hot(lay, "torque", n), inertia=_one_hot(lay, "inertia", n),
        centrifugal=_one_hot(lay, "centrifugal", n)[0], gravity=_one_hot(lay, "gravity", n))
    return T, n


def unit_load_vectors(link: LinkModel) -> sp.csc_matrix:
    """(3 n_s, n_unit) nodal forces of every unit load, in the order of :func:`unit_layout`."""
    raw = link.raw_loads()
    Dr, Dg = sp.csc_matrix(raw["rail"]), sp.csc_matrix(raw["ground"])
    n_s = Dr.shape[0]

    def spread(D, c):                       # scalar distributions (n_s, k) -> component c of 3 n_s
        D = sp.coo_matrix(D)
        return sp.csc_matrix((D.data, (3 * D.row + c, D.col)), shape=(3 * n_s, D.shape[1]))

    rail = [spread(Dr[:, [i]], d) for i in range(Dr.shape[1]) for d in range(2)]
    ground = [spread(Dg[:, [i]], d) for i in range(Dg.shape[1]) for d in range(2)]
    cols = [*rail, *ground, *raw["bearing"], sp.csc_matrix(raw["torque"]), sp.csc_matrix(raw["inertia"]),
            sp.csc_matrix(raw["centrifugal"].reshape(-1, 1)), sp.csc_matrix(raw["gravity"])]
    return sp.hstack(cols).tocsc()


def last_step(B: LoadBlock) -> LoadBlock:
    """The block's last step as a block of one step."""
    lo = int(B.contact_end[-2]) if B.n_steps > 1 else 0
    hi = int(B.contact_end[-1])
    return B._replace(kin=B.kin[-1:], pin=B.pin[-1:], contact_end=np.array([hi - lo], dtype=np.int64),
                      contact_link=B.contact_link[lo:hi], contact_partner=B.contact_partner[lo:hi],
                      contact=B.contact[lo:hi], divisions=B.divisions[-1:])


def _key(link: LinkModel) -> str:
    h = hashlib.sha256(str(link.meta.get("cache_key", "")).encode())
    h.update((Path(__file__).resolve()).read_bytes())
    return h.hexdigest()[:20]


class FieldModel:
    """Element-average stresses of the whole link from unit-load coefficients and modal state
    (see module doc). ``E`` (n_el 6, n_unit) Pa per unit load, ``psi`` (n_el 6, m) Pa per unit
    modal coordinate; ``tables`` the one-hot kernel tables; ``centroids`` (n_el, 3) m."""

    def __init__(self, link: LinkModel, E: np.ndarray, psi: np.ndarray):
        self.link = link
        self.E, self.psi = E, psi
        self.tables, self.n_unit = unit_tables(link.tables, link.mesh.grouser_tips[:, 0], link.rail_cubic)
        self.n_elements = link.n_elements
        self.centroids = link.mesh.nodes[link.mesh.hexes].mean(axis=1)

    @classmethod
    def of(cls, link: LinkModel, cache: bool = True) -> FieldModel:
        """Build (unit-load statics and mode stresses, ~1 min) or read from the cache."""
        f = _cache_dir() / f"field-{_key(link)}.npz"
        if cache and f.is_file():
            try:
                with np.load(f, allow_pickle=False) as z:
                    return cls(link, z["E"], z["psi"])
            except (OSError, ValueError, KeyError):
                pass
        m = link.config.material
        G, dofs = average_gradients(link.solid.basis)
        U = link.static_displacement(unit_load_vectors(link).toarray())
        E = stress_from_gradients(G, dofs, U, m.youngs_modulus, m.poisson_ratio).reshape(-1, U.shape[1])
        psi = stress_from_gradients(G, dofs, link.modes, m.youngs_modulus, m.poisson_ratio).reshape(-1, link.n_modes)
        if cache:
            f.parent.mkdir(parents=True, exist_ok=True)
            tmp = f.with_name(f.name + f".{os.getpid()}.tmp.npz")
            np.savez(tmp, E=E, psi=psi)
            os.replace(tmp, f)
        return cls(link, E, psi)

    def coefficients(self, B: LoadBlock, chain_of: np.ndarray, link_of: np.ndarray, gravity: float) -> np.ndarray:
        """(n_links, n_unit) unit-load coefficients of the block's last step on the given links."""
        return project_block(self.tables, last_step(B), chain_of, link_of, gravity)[0]

    def stresses(self, C: np.ndarray, QD: np.ndarray, rows: np.ndarray | None = None) -> np.ndarray:
        """(n, n_el, 6) element stresses (Pa) for coefficients C (n, n_unit) and modal states
        QD = q - p / omega^2 (n, m); ``rows``: only these elements (n, len(rows), 6)."""
        if rows is None:
            E, psi = self.E, self.psi
        else:
            idx = (6 * np.asarray(rows)[:, None] + np.arange(6)).ravel()
            E, psi = self.E[idx], self.psi[idx]
        return (C @ E.T + QD @ psi.T).reshape(C.shape[0], -1, 6)
