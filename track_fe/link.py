"""LinkModel: the meshed link, its free-free modes, stress shapes and load tables, cached on disk.

Reference conditions: **free-free** (mean axes). The link in the chain has no support; every
load on it comes from the simulation (contacts, pins) and is balanced by its rigid-body inertia.
The elastic modes of the unsupported link (the six rigid-body modes removed) are M-orthogonal to
the rigid-body motion, so their frame is the CoM frame of the rigid simulation, and every
applied load (joint forces included) does work on them. Statics use **inertia relief**: a load f
is first balanced by the rigid-body inertia of the FE mass, P f = f - M R (R^T M R)^-1 R^T f, and
K u = P f is solved with u M-orthogonal to the rigid modes (u = F_e f, F_e = sum over *all*
elastic modes of phi phi^T / omega^2). A statically determinate support would give the same
stresses for a balanced load but support-dependent ones for a single load group.

Monitored stresses are read at a fixed point inside each monitored element (``monitor_point``;
``monitor.sampling: average`` gives the element's Gauss-point average instead): point values
moved 0-7 % between this mesh and one with 3x the elements, element averages 7-150 %, since the
averaging volume changes with the mesh (bench/bench_fe.py --sensitivity). The stress for a load
f and modal state q is the mode-acceleration sum  sigma = H^T f + Psi^T (q - p / omega^2),
p = Phi^T f: the exact static response (all modes) plus the dynamic correction of the retained
ones. ``modal.ritz_vectors`` > 0 appends that many load-dependent Ritz vectors (track_fe.ritz: the
residual static shapes of the estimator's own unit loads and their Krylov blocks) to the modes:
the filters integrate them like modes, and they carry the fast response above the last mode
(a load step; test/test_fe_reference.py).

Build (mesh, assembly, free-free modes, inertia-relief influences, load tables) takes a few
seconds; the result is cached in ``.cache/track_fe/`` (repository root, else ``~/.cache``, or
``$TRACK_FE_CACHE``) under a key of the two config files' values and this package's sources.
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from track_fe.config import load_link_fe_config
from track_fe.loads import (
    bearing_loads,
    bearing_sites,
    bearing_torque,
    body_loads,
    ground_distributions,
    rail_distributions,
)
from track_fe.mesh import LinkMesh, build_link_mesh, element_at, geometry_from_config
from track_fe.ritz import load_columns, ritz_vectors
from track_fe.solid import (
    Solid,
    assemble,
    eigenmodes,
    element_stresses,
    factorize,
    mass_properties,
    rigid_modes,
    stress_operator,
)
from track_sim.config import load_vehicle_config

__all__ = ["LinkModel", "Tables", "monitor_point"]

_SOURCES = ("blocks.py", "mesh.py", "solid.py", "loads.py", "ritz.py", "link.py")


def monitor_point(mesh: LinkMesh, name: str) -> np.ndarray:
    """Link-frame point (3,) m of a named monitored element (see config.MONITOR_POINTS), 1 mm
    inside the surface it names, all on the +z rail / half. ``rail_top_mid``: 1 mm under the
    running surface at mid-span (x = 0), mid-width of the web: the analogue of the paper's
    element 361. ``rail_bottom_mid``: 1 mm above the rail foot at mid-span. ``plate_overhang_root``:
    mid-thickness of the shoe plate at x = 0, 1 mm outboard of the web. ``grouser_root``: middle
    grouser, 1 mm below the plate. ``bushing_boss``: 1 mm under the top of the front boss."""
    g = mesh.geometry
    B, P, d = g.rail_half_height, g.pitch / 2, 1e-3
    zw = 0.5 * sum(g.z_web)
    pts = {
        "rail_top_mid": (0.0, B - d, zw),
        "rail_bottom_mid": (0.0, -B + d, zw),
        "plate_overhang_root": (0.0, -B - g.plate_thickness / 2, g.z_web[1] + d),
        "grouser_root": (g.grouser_x[1], -B - g.plate_thickness - d, d),
        "bushing_boss": (P, B - d, 0.5 * sum(g.z_inner_rail)),
    }
    return mesh.to_link(np.array(pts[name]))


@dataclass(frozen=True)
class Tables:
    """Projected unit-load tables. Each row has W = n_modes + 6 n_mon entries: the modal forces
    Phi^T f (N/kg^0.5 per N) then the static stresses H^T f (Pa per N) of the monitored elements
    (element-major, components sxx syy szz sxy syz szx)."""

    rail_x: np.ndarray            # (n_x,) link-frame x of the running-surface table
    rail_y: np.ndarray            # () link-frame y of the running surface the table loads
    rail: np.ndarray              # (n_x, 2, W) unit fx, fy at rail_x
    ground: np.ndarray            # (3, 2, W) unit fx, fy on grouser k
    bearing: np.ndarray           # (3 sites, n_dir, W) tabulated bearing directions
    bearing_inv: np.ndarray       # (3, n_dir, 2, 2) sector split matrices
    torque: np.ndarray            # (3 sites, W) unit torque (1 N m about +z) on each bearing site
    inertia: np.ndarray           # (3, W) unit a_x, a_y (m/s^2), alpha (rad/s^2), link frame
    centrifugal: np.ndarray       # (W,) unit omega^2 (rad^2/s^2)
    gravity: np.ndarray           # (2, W) unit g along link x, y (m/s^2)


def _cache_dir() -> Path:
    env = os.environ.get("TRACK_FE_CACHE")
    if env:
        return Path(env)
    repo = Path(__file__).resolve().parent.parent
    if (repo / ".git").exists() and os.access(repo, os.W_OK):
        return repo / ".cache" / "track_fe"
    return Path.home() / ".cache" / "track_fe"


_NOT_CACHED = ("estimator", "fatigue", "supports", "loads.rail_interpolation")
"""link_fe.yaml sections (or ``section.key`` entries) that do not enter the cached arrays (read
live from the config), so editing them does not rebuild the model."""


def _cached_config(fe_cfg) -> dict:
    """The plain link_fe.yaml values that enter the cached arrays (all but :data:`_NOT_CACHED`)."""
    return {k: ({kk: vv for kk, vv in v.items() if f"{k}.{kk}" not in _NOT_CACHED} if isinstance(v, dict) else v)
            for k, v in fe_cfg.to_plain().items() if k not in _NOT_CACHED}


def _key(fe_cfg, chain) -> str:
    h = hashlib.sha256()
    fe = _cached_config(fe_cfg)
    h.update(json.dumps({"fe": fe, "chain": chain.to_plain()}, sort_keys=True, default=str).encode())
    here = Path(__file__).resolve().parent
    for name in _SOURCES:
        h.update((here / name).read_bytes())
    return h.hexdigest()[:20]


def _inertia_relief_solve(solve, M: sp.spmatrix, R: np.ndarray, s: float, B: np.ndarray, iters: int = 2
                          ) -> np.ndarray:
    """u = F_e B: K u = P B with u M-orthogonal to the rigid modes R, using a factorisation of
    K + s M (fixed point u <- (K + s M)^-1 (P B + s M u), contraction s / (omega_1^2 + s))."""
    RM = R.T @ M                                               # (6, n)
    G = np.linalg.inv(RM @ R)

    def P(X):
        return X - M @ (R @ (G @ (R.T @ X)))

    def proj(U):
        return U - R @ (G @ (RM @ U))

    rhs = P(B)
    U = proj(solve(rhs))
    for _ in range(iters):
        U = proj(solve(rhs + s * (M @ U)))
    return U


class LinkModel:
    """FE model of one track link (see module doc). Build with :meth:`from_yaml`."""

    def __init__(self, arrays: dict[str, np.ndarray], meta: dict, fe_cfg, chain):
        self.config, self.chain = fe_cfg, chain
        self.geometry = geometry_from_config(fe_cfg, chain)
        self._a = arrays
        self.meta = meta
        self.mesh = LinkMesh(arrays["nodes"], arrays["hexes"], arrays["part"], self.geometry, arrays["offset"])
        self.frequencies_hz = arrays["omega"] / (2 * np.pi)
        self.omega = arrays["omega"]
        self.zeta = float(fe_cfg.modal.damping_ratio)
        self.modes = arrays["modes"]
        self.monitored_elements = tuple(int(e) for e in arrays["monitored"])
        self.monitored_names = tuple(meta["monitored_names"])
        self.stress_shapes = arrays["psi"]                          # (n_modes, n_mon, 6)
        self.static_influence = arrays["H"]                         # (3 n_s, n_mon, 6)
        self.tables = Tables(**{k: arrays["T_" + k] for k in Tables.__dataclass_fields__})
        self._solid: Solid | None = None
        self._solve = None

    # -- construction ----------------------------------------------------------------------------
    @classmethod
    def from_yaml(cls, path: str | Path | None = None, vehicle: str | Path | None = None,
                  cache: bool = True) -> LinkModel:
        """Load ``link_fe.yaml`` (default: the project's, see track_core.paths) and the
        vehicle.yaml it names (or ``vehicle``); build the model or reuse the cached one."""
        if path is None:
            from track_core.paths import default_config
            path = default_config("link_fe.yaml")
        path = Path(path)
        fe_cfg, _ = load_link_fe_config(path)
        vpath = Path(vehicle) if vehicle is not None else path.parent / fe_cfg.vehicle_config
        chain = load_vehicle_config(vpath)[0].chain
        key = _key(fe_cfg, chain)
        f = _cache_dir() / f"link-{key}.npz"
        if cache and f.is_file():
            t0 = time.perf_counter()
            try:
                with np.load(f, allow_pickle=False) as z:
                    arrays = {k: z[k] for k in z.files if k != "meta"}
                    meta = json.loads(str(z["meta"]))
                meta.update(cache_file=str(f), cache_hit=True, load_time=time.perf_counter() - t0)
                return cls(arrays, meta, fe_cfg, chain)
            except (OSError, ValueError, KeyError):
                pass                                               # unreadable cache: rebuild
        arrays, meta = build_arrays(fe_cfg, chain)
        meta.update(cache_key=key, cache_hit=False)
        if cache:
            f.parent.mkdir(parents=True, exist_ok=True)
            tmp = f.with_name(f.name + f".{os.getpid()}.tmp.npz")
            np.savez(tmp, meta=np.array(json.dumps(meta)), **arrays)
            os.replace(tmp, f)
            meta["cache_file"] = str(f)
        return cls(arrays, meta, fe_cfg, chain)

    # -- counts and properties -------------------------------------------------------------------
    @property
    def n_elements(self) -> int:
        return int(self.mesh.hexes.shape[0])

    @property
    def n_nodes(self) -> int:
        """FE nodes of the 20-node bricks: corners plus mid-edge nodes (3 unknowns each)."""
        return int(self._a["doflocs"].shape[0])

    @property
    def n_vertices(self) -> int:
        """Corner nodes only (the count comparable with an 8-node brick mesh such as the paper's)."""
        return int(self.mesh.nodes.shape[0])

    @property
    def n_dofs(self) -> int:
        return 3 * self.n_nodes

    @property
    def n_modes(self) -> int:
        return int(self.omega.size)

    @property
    def rail_cubic(self) -> bool:
        """A roller force between running-surface table points is split with cubic weights
        (link_fe.yaml ``loads.rail_interpolation``; :func:`track_fe.link_loads.rail_weights`)."""
        return self.config.loads.rail_interpolation == "cubic"

    @property
    def mass(self) -> float:
        """Mass of the meshed link, kg (geometry times density)."""
        return float(self._a["mass"])

    @property
    def com_pin_frame(self) -> np.ndarray:
        """CoM in the pin-line frame (3,) m (the link frame's origin)."""
        return self.mesh.offset.copy()

    @property
    def inertia(self) -> np.ndarray:
        """Inertia tensor about the CoM (3, 3), kg m^2."""
        return self._a["inertia"]

    @property
    def planar_inertia(self) -> float:
        """Moment of inertia about z through the CoM, kg m^2 (vehicle.yaml chain.link_inertia)."""
        return float(self._a["inertia"][2, 2])

    @property
    def doflocs(self) -> np.ndarray:
        """(n_nodes, 3) positions of the FE nodes, m (link frame)."""
        return self._a["doflocs"]

    @property
    def rigid_modes(self) -> np.ndarray:
        return rigid_modes(self.doflocs)

    def element_at(self, point) -> int:
        """Element containing a link-frame point (x, y, z) m."""
        return element_at(self.mesh, point)

    def mode_shape(self, k: int) -> np.ndarray:
        """(n_vertices, 3) displacement of the corner nodes in mode k (0-based), mass-normalised
        (m kg^-0.5): for drawing the mesh deformed (the paper's Figure 13)."""
        v = self._a["vertex_dofs"]
        return self.modes[:, k].reshape(-1, 3)[v]

    # -- matrices and solves (assembled on demand, not cached on disk) ---------------------------
    @property
    def solid(self) -> Solid:
        """Assembled K, M and the S2 basis (built on first use, ~1 s)."""
        if self._solid is None:
            m = self.config.material
            self._solid = assemble(self.mesh.nodes, self.mesh.hexes, m.youngs_modulus, m.poisson_ratio, m.density,
                                   intorder=self.config.mesh.intorder)
        return self._solid

    @cached_property
    def _shift(self) -> float:
        return (2 * np.pi * self.config.modal.shift_hz) ** 2

    def static_displacement(self, f: np.ndarray) -> np.ndarray:
        """Inertia-relief static displacement u = F_e f (3 n_s,) or (3 n_s, k) for nodal forces f."""
        s = self.solid
        if self._solve is None:
            self._solve = factorize(s.K + self._shift * s.M)
        F = np.asarray(f, dtype=float)
        U = _inertia_relief_solve(self._solve, s.M, self.rigid_modes, self._shift, F.reshape(F.shape[0], -1))
        return U.reshape(F.shape)

    @property
    def monitor_points(self) -> np.ndarray:
        """(n_mon, 3) link-frame points where the monitored stresses are read (m)."""
        return self._a["monitor_points"]

    def monitored_stresses(self, u: np.ndarray) -> np.ndarray:
        """(n_mon, 6) stresses (Pa) of displacement field u at the monitored elements, sampled as
        configured (``monitor.sampling``: at the monitor point, or the element average)."""
        m = self.config.material
        pts = self.monitor_points if self.config.monitor.sampling == "point" else None
        S = stress_operator(self.solid.basis, np.array(self.monitored_elements), m.youngs_modulus, m.poisson_ratio,
                            points=pts)
        return (S @ u).reshape(-1, 6)

    def element_stresses(self, u: np.ndarray) -> np.ndarray:
        """(n_elements, 6) element-average stresses (Pa) of a displacement field u (3 n_s,)."""
        m = self.config.material
        return element_stresses(self.solid.basis, u, m.youngs_modulus, m.poisson_ratio)

    def raw_loads(self) -> dict[str, object]:
        """Unprojected unit-load data (nodal weights, bearing columns, body loads) for full-field
        stresses: keys rail (n_s, n_x), ground (n_s, 3), bearing (list of 3 (3 n_s, n_dir)),
        torque (3 n_s, 3 sites), inertia (3 n_s, 3), centrifugal (3 n_s,), gravity (3 n_s, 2)."""
        a = self._a
        bearing = [sp.csc_matrix((a[f"B{k}_data"], a[f"B{k}_indices"], a[f"B{k}_indptr"]),
                                 shape=tuple(a[f"B{k}_shape"])) for k in range(3)]
        return {"rail": sp.csc_matrix((a["Dr_data"], a["Dr_indices"], a["Dr_indptr"]), shape=tuple(a["Dr_shape"])),
                "ground": a["Dg"], "bearing": bearing, "torque": a["L_torque"], "inertia": a["L_inertia"],
                "centrifugal": a["L_centrifugal"], "gravity": a["L_gravity"]}


def _node_graph(hexes: np.ndarray) -> sp.csr_matrix:
    """Corner-node adjacency of a hex mesh (nodes sharing an element)."""
    e = np.repeat(np.arange(len(hexes)), hexes.shape[1])
    inc = sp.csr_matrix((np.ones(e.size), (hexes.ravel(), e)), shape=(int(hexes.max()) + 1, len(hexes)))
    return (inc @ inc.T).tocsr()


def build_arrays(fe_cfg, chain) -> tuple[dict[str, np.ndarray], dict]:
    """Everything a LinkModel holds, from the two configs (no cache). Returns (arrays, meta)."""
    t = {"start": time.perf_counter()}
    cpu0 = time.process_time()
    mat, modal = fe_cfg.material, fe_cfg.modal
    pin_mesh = build_link_mesh(geometry_from_config(fe_cfg, chain))
    props = mass_properties(pin_mesh.nodes, pin_mesh.hexes, mat.density)
    mesh = pin_mesh.shifted(props["com"])
    t["mesh"] = time.perf_counter()
    solid = assemble(mesh.nodes, mesh.hexes, mat.youngs_modulus, mat.poisson_ratio, mat.density,
                     intorder=fe_cfg.mesh.intorder)
    t["assembly"] = time.perf_counter()
    shift = (2 * np.pi * modal.shift_hz) ** 2
    solve = factorize(solid.K + shift * solid.M)
    t["factorisation"] = time.perf_counter()
    w2, Phi, R = _free_free_modes(solid, mesh, modal, shift, solve)
    t["modes"] = time.perf_counter()
    unit = _unit_loads(fe_cfg, chain, solid, mesh)
    n_free = Phi.shape[1]
    if modal.ritz_vectors:
        we, V = ritz_vectors(solid.K, solid.M, Phi, load_columns(unit["Dr"], unit["Dg"], unit["bearing"],
                                                                 unit["body"]["centrifugal"]),
                             modal.ritz_vectors, R=R, shift=shift, solve=solve, depth=modal.ritz_blocks)
        w2, Phi = np.concatenate((w2, we**2)), np.hstack((Phi, V))
        t["ritz"] = time.perf_counter()
    names = [x.strip() for x in fe_cfg.monitor.elements.split(",") if x.strip()]
    points = np.array([monitor_point(mesh, nm) for nm in names])
    monitored = np.array([element_at(mesh, pt) for pt in points])
    S = stress_operator(solid.basis, monitored, mat.youngs_modulus, mat.poisson_ratio,
                        points=points if fe_cfg.monitor.sampling == "point" else None)   # (6 n_mon, 3 n_s)
    H = _inertia_relief_solve(solve, solid.M, R, shift, S.T.toarray())                   # (3 n_s, 6 n_mon)
    psi = (S @ Phi).T                                                                    # (n_modes, 6 n_mon)
    t["influence"] = time.perf_counter()
    proj = np.hstack((Phi, H))                                                           # (3 n_s, W)
    arrays = _load_tables(mesh, unit, proj)
    t["tables"] = time.perf_counter()
    arrays.update({
        "nodes": mesh.nodes, "hexes": mesh.hexes, "part": mesh.part, "offset": mesh.offset,
        "doflocs": solid.doflocs, "vertex_dofs": solid.basis.nodal_dofs[0].astype(np.int64),
        "mass": np.array(props["mass"]),
        "inertia": mass_properties(mesh.nodes, mesh.hexes, mat.density)["inertia"],
        "omega": np.sqrt(w2), "modes": Phi, "monitored": monitored, "monitor_points": points,
        "psi": psi.reshape(Phi.shape[1], len(names), 6), "H": H.reshape(-1, len(names), 6)})
    keys = list(t)
    timings = {k: t[k] - t[p] for p, k in zip(keys, keys[1:])}
    meta = {"monitored_names": names, "timings": timings, "build_time": t[keys[-1]] - t["start"],
            "build_cpu_time": time.process_time() - cpu0, "W": proj.shape[1],
            "free_free_modes": n_free, "ritz_vectors": Phi.shape[1] - n_free}
    return arrays, meta


def _free_free_modes(solid: Solid, mesh: LinkMesh, modal, shift: float, solve):
    """(omega^2, mass-normalised elastic modes exactly M-orthogonal to the rigid motion, rigid
    modes R) of the unsupported link."""
    n_parts, _ = connected_components(_node_graph(mesh.hexes), directed=False)
    if n_parts != 1:
        raise RuntimeError(f"the link mesh falls apart into {n_parts} pieces (more than six rigid-body modes)")
    R = rigid_modes(solid.doflocs)
    M = solid.M
    w2, Phi = eigenmodes(solid.K, M, modal.n_modes, shift=shift, solve=solve, deflate=R)   # rigid modes deflated
    Phi = Phi - R @ np.linalg.solve(R.T @ M @ R, R.T @ (M @ Phi))    # exactly M-orthogonal to rigid motion
    L = np.linalg.cholesky(Phi.T @ (M @ Phi))
    Phi = np.linalg.solve(L, Phi.T).T
    if np.sqrt(w2[0]) / (2 * np.pi) < 10 * modal.shift_hz:
        raise RuntimeError(f"first elastic mode at {np.sqrt(abs(w2[0])) / (2 * np.pi):.1f} Hz: a mechanism?")
    return w2, Phi, R


def _unit_loads(fe_cfg, chain, solid: Solid, mesh: LinkMesh) -> dict[str, object]:
    """The unprojected unit loads: running-surface table (x_tab, nodal weights Dr), grouser tips
    Dg, the bearing columns and their direction lookup per site, the pin torques, the body loads."""
    step = fe_cfg.loads.rail_table_step
    P = chain.pitch / 2
    x_tab = np.linspace(-P, P, int(np.ceil(2 * P / step)) + 1) - mesh.offset[0]   # flat running surface, link frame
    bearing, inv, torque = [], [], []
    for site in bearing_sites(mesh):
        F, _, iv = bearing_loads(solid.basis, mesh, site, fe_cfg.loads.bearing_directions,
                                 intorder=fe_cfg.mesh.intorder)
        bearing.append(F)
        inv.append(iv)
        torque.append(bearing_torque(solid.basis, mesh, site, intorder=fe_cfg.mesh.intorder))
    return {"x_tab": x_tab, "Dr": rail_distributions(solid.basis, mesh, x_tab, fe_cfg.loads.rail_crank_blend),
            "Dg": ground_distributions(solid.basis, mesh), "bearing": bearing, "bearing_inv": inv,
            "torque": np.column_stack(torque), "body": body_loads(solid.M, solid.doflocs)}


def _load_tables(mesh: LinkMesh, unit: dict, proj: np.ndarray) -> dict[str, np.ndarray]:
    """The unit loads (:func:`_unit_loads`) projected on ``proj`` = [modes, static influences]
    (the ``T_*`` arrays of :class:`Tables`) and the unprojected distributions kept for full fields."""
    x_tab, Dr, Dg, Bcols, body = unit["x_tab"], unit["Dr"], unit["Dg"], unit["bearing"], unit["body"]
    comp = [proj[c::3] for c in range(3)]
    bear = [F.T @ proj for F in Bcols]
    inv = unit["bearing_inv"]
    L_torque = unit["torque"]                                                             # (3 n_s, 3 sites)
    arrays = {
        "T_rail_x": x_tab, "T_rail_y": np.array(mesh.rail_top_y),
        "T_rail": np.stack([Dr.T @ comp[0], Dr.T @ comp[1]], axis=1),                       # (n_x, 2, W)
        "T_ground": np.stack([Dg.T @ comp[0], Dg.T @ comp[1]], axis=1),
        "T_bearing": np.stack(bear), "T_bearing_inv": np.stack(inv), "T_torque": L_torque.T @ proj,
        "T_inertia": body["inertia"].T @ proj, "T_centrifugal": body["centrifugal"] @ proj,
        "T_gravity": body["gravity"].T @ proj,
        "Dg": Dg, "L_inertia": body["inertia"], "L_centrifugal": body["centrifugal"], "L_gravity": body["gravity"],
        "L_torque": L_torque,
    }
    Drs = sp.csc_matrix(np.where(np.abs(Dr) > 0, Dr, 0.0))
    arrays.update(Dr_data=Drs.data, Dr_indices=Drs.indices, Dr_indptr=Drs.indptr, Dr_shape=np.array(Drs.shape))
    for k, F in enumerate(Bcols):
        arrays.update({f"B{k}_data": F.data, f"B{k}_indices": F.indices, f"B{k}_indptr": F.indptr,
                       f"B{k}_shape": np.array(F.shape)})
    return arrays
