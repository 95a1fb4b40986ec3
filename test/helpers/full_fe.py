"""Reference for the modal reduction: direct time integration of the FULL FE link.

Nothing of the estimator's reduction is used here: no modes, no unit-load tables, no ModalFilter,
no inertia-relief influence H. Only the assembled stiffness K and consistent mass M of the link
(``link.solid``, scikit-fem, 20-node bricks), its rigid-body fields and a stress operator.

Physical situation (the same one the estimator models):

* **free-free link, inertia relief.** A load f on the unsupported link is applied together with
  the rigid-body inertia it causes: the elastic problem is driven by the self-equilibrated
  ``P f = f - M R (R^T M R)^-1 R^T f`` (R the six rigid-body fields, :func:`balanced`). From rest
  ``R^T P f = 0`` and ``R^T K = 0`` keep the rigid part of u at zero (with Rayleigh damping
  ``R^T C = a R^T M``: r'' + a r' = 0 from rest); what round-off leaves is removed by projecting u
  M-orthogonal to R before the stress is read (:func:`project_rigid`). The same elastic motion
  follows from applying the raw f and removing the rigid motion afterwards (shown in
  test/test_fe_reference.py).
* **damping**: Rayleigh ``C = a M + b K`` (:func:`rayleigh`); its per-mode ratio on any
  M-orthonormal, K-orthogonal vector of frequency w is ``a / (2 w) + b w / 2``, which is what the
  modal side is given (:func:`rayleigh_zeta`). ``a = b = 0``: undamped.
* **time integration**: Newmark average acceleration (gamma = 1/2, beta = 1/4: the trapezoidal
  rule, unconditionally stable, no numerical damping, period error ~ (w dt)^2 / 12 for modes with
  w dt << 1), constant step dt, zero initial displacement and velocity, loads given at the step
  times t_n = n dt. One factorisation of ``K + 2/dt C + 4/dt^2 M`` (SuperLU with METIS ordering,
  ``track_fe.solid.factorize``), then one sparse solve per step for all load columns together.
* **static limit**: ``K u = P f`` with ``R^T M u = 0``, solved as a saddle-point system with a
  general sparse LU (:func:`static_solve`): a path independent of ``LinkModel.static_displacement``
  (shifted factorisation and fixed-point iteration).

Units: SI (m, N, kg, s, Pa). Unknowns numbered as in :mod:`track_fe.solid` (3 s + c).
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from track_fe.loads import bearing_loads, bearing_sites, ground_distributions, rail_distributions, vector_load
from track_fe.solid import factorize, stress_operator

__all__ = ["rayleigh", "rayleigh_zeta", "balanced", "project_rigid", "static_solve", "newmark", "NewmarkResult",
           "monitor_operator", "rail_load", "rail_loads", "bearing_load", "ground_load"]


def monitor_operator(link) -> sp.csr_matrix:
    """(6 n_mon, n) stresses (Pa) at the link's monitored points (or element averages, as
    configured in ``monitor.sampling``), built here from the basis (track_fe.solid.stress_operator)."""
    m = link.config.material
    pts = link.monitor_points if link.config.monitor.sampling == "point" else None
    return stress_operator(link.solid.basis, np.array(link.monitored_elements), m.youngs_modulus, m.poisson_ratio,
                           points=pts)


def rail_loads(link, x, force=(0.0, -1.0)) -> sp.csc_matrix:
    """(n, len(x)) nodal forces of a roller force ``force`` (N, link frame) on the running surface
    of both rails at each link-frame x (m): track_fe.loads.rail_distributions, the estimator's
    contact patch (with its ``loads.rail_crank_blend``). Default: 1 N towards -y (a roller pressing
    down on the rails)."""
    Dg = rail_distributions(link.solid.basis, link.mesh, np.atleast_1d(np.asarray(x, dtype=float)),
                            link.config.loads.rail_crank_blend)
    c = sp.coo_matrix(np.where(np.abs(Dg) > 0, Dg, 0.0))
    rows = [3 * c.row + k for k in range(2) if force[k]]
    vals = [c.data * force[k] for k in range(2) if force[k]]
    cols = [c.col for k in range(2) if force[k]]
    return sp.csc_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                         shape=(3 * Dg.shape[0], Dg.shape[1]))


def rail_load(link, x: float, force=(0.0, -1.0)) -> np.ndarray:
    """(n,) nodal forces of one roller force at x (see :func:`rail_loads`)."""
    return rail_loads(link, [x], force).toarray()[:, 0]


def bearing_load(link, site: int = 0, direction: int = 0, n_dir: int = 72) -> np.ndarray:
    """(n,) unit-resultant (1 N) cosine bearing pressure on bearing site ``site`` (0 front bore,
    1 rear pin, 2 front bushing) pushing along angle 2 pi direction / n_dir (0: +x, link frame):
    track_fe.loads.bearing_loads, the estimator's joint-load patch."""
    F, Rs, _ = bearing_loads(link.solid.basis, link.mesh, bearing_sites(link.mesh)[site], n_dir,
                             intorder=link.config.mesh.intorder)
    return F[:, direction].toarray()[:, 0] / np.hypot(*Rs[direction])


def ground_load(link, grouser: int = 1, force=(0.0, 1.0)) -> np.ndarray:
    """(n,) nodal forces of a ground force (N, link frame) on the tip line of grouser ``grouser``."""
    return vector_load(ground_distributions(link.solid.basis, link.mesh)[:, grouser], force)


def rayleigh(zeta: float, f1_hz: float, f2_hz: float) -> tuple[float, float]:
    """(a 1/s, b s) of C = a M + b K with damping ratio ``zeta`` at the two frequencies (Hz)."""
    w1, w2 = 2 * np.pi * f1_hz, 2 * np.pi * f2_hz
    b = 2 * zeta / (w1 + w2)
    return b * w1 * w2, b


def rayleigh_zeta(a: float, b: float, omega) -> np.ndarray:
    """Damping ratio of Rayleigh damping (a, b) on a mode of circular frequency omega (rad/s)."""
    w = np.asarray(omega, dtype=float)
    return a / (2 * w) + b * w / 2


def _rigid_gram(M: sp.spmatrix, R: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    MR = np.asarray(M @ R)                                    # (n, 6)
    return MR, np.linalg.inv(R.T @ MR)


def balanced(M: sp.spmatrix, R: np.ndarray, f: np.ndarray) -> np.ndarray:
    """P f = f - M R (R^T M R)^-1 R^T f: the load together with its rigid-body inertia relief
    (zero resultant force and moment)."""
    MR, G = _rigid_gram(M, R)
    return f - MR @ (G @ (R.T @ f))


def project_rigid(M: sp.spmatrix, R: np.ndarray, u: np.ndarray) -> np.ndarray:
    """u minus its rigid-body part: M-orthogonal to the columns of R."""
    MR, G = _rigid_gram(M, R)
    return u - R @ (G @ (MR.T @ u))


def static_solve(K: sp.spmatrix, M: sp.spmatrix, R: np.ndarray, f: np.ndarray) -> np.ndarray:
    """Inertia-relief static displacement: K u = P f, R^T M u = 0, from the saddle-point system
    [[K, M R], [R^T M, 0]] [u; lam] = [P f; 0] (sparse LU, no shift, no iteration). f (n,) or (n, k)."""
    MR = sp.csr_matrix(np.asarray(M @ R))
    A = sp.bmat([[K, MR], [MR.T, None]], format="csc")
    F = np.asarray(f, dtype=float)
    F2 = F.reshape(F.shape[0], -1)
    rhs = np.vstack((balanced(M, R, F2), np.zeros((R.shape[1], F2.shape[1]))))
    lu = spla.splu(A, permc_spec="COLAMD")
    u = lu.solve(rhs)[: F.shape[0]]
    return u.reshape(F.shape)


class NewmarkResult:
    """Output of :func:`newmark`: ``t`` (n_steps + 1,) s; ``y`` (n_steps + 1, n_out, k) the output
    operator applied to the rigid-free displacement at every step (row 0: the initial state);
    ``u``, ``v`` the final displacement and velocity (n, k); ``rigid`` the largest rigid-body
    coordinate met, relative to the largest elastic displacement (round-off diagnostic);
    ``timings`` (s): factorisation, stepping."""

    def __init__(self, t, y, u, v, rigid, timings):
        self.t, self.y, self.u, self.v, self.rigid, self.timings = t, y, u, v, rigid, timings


def newmark(K: sp.spmatrix, M: sp.spmatrix, dt: float, n_steps: int, load: Callable[[int], np.ndarray],
            out: sp.spmatrix | np.ndarray, R: np.ndarray | None = None, damping: tuple[float, float] = (0.0, 0.0),
            relief: bool = True, solve: Callable | None = None) -> NewmarkResult:
    """Newmark average-acceleration integration of M u'' + C u' + K u = f(t) from rest.

    K, M (n, n) sparse; dt s; ``load(i)`` -> nodal forces (n,) or (n, k) N at t_i = i dt (k load
    cases integrated together, one solve per step); ``out`` (n_out, n): the output operator (e.g.
    the stress operator at the monitored points, Pa per m); R (n, 6) rigid-body fields of a free
    body: the load is balanced by its inertia relief (``relief``) and the output is read from the
    displacement made M-orthogonal to R; ``damping`` (a, b) Rayleigh coefficients; ``solve``: a
    factorisation of K + 2/dt C + 4/dt^2 M to reuse (it depends on dt and the damping).
    If ``load(0)`` is not zero the initial acceleration is solved from M a0 = f0.
    """
    a, b = damping
    t0 = time.perf_counter()
    if solve is None:
        solve = factorize((1.0 + 2.0 * b / dt) * K + (4.0 / dt**2 + 2.0 * a / dt) * M)
    t1 = time.perf_counter()
    if R is not None:
        MR, G = _rigid_gram(M, R)
    f = np.asarray(load(0), dtype=float)
    single = f.ndim == 1
    f = f.reshape(f.shape[0], -1)
    if R is not None and relief:
        f = f - MR @ (G @ (R.T @ f))
    n, k = f.shape
    u = np.zeros((n, k))
    v = np.zeros((n, k))
    acc = np.zeros((n, k))
    if np.any(f):
        acc = factorize(M)(f)
    out_is_sparse = sp.issparse(out)
    y = np.empty((n_steps + 1, out.shape[0], k))
    y[0] = 0.0
    rigid_max, elastic_max = 0.0, 0.0
    c_u, c_v = 4.0 / dt**2, 4.0 / dt
    for i in range(1, n_steps + 1):
        f = np.asarray(load(i), dtype=float).reshape(n, -1)
        if R is not None and relief:
            f = f - MR @ (G @ (R.T @ f))
        w = c_u * u + c_v * v + acc
        rhs = f + M @ (w + a * (2.0 / dt * u + v))
        if b:
            rhs += b * (K @ (2.0 / dt * u + v))
        u_new = solve(rhs)
        acc_new = c_u * (u_new - u) - c_v * v - acc
        v = v + 0.5 * dt * (acc + acc_new)
        u, acc = u_new, acc_new
        if R is not None:
            r = G @ (MR.T @ u)                                  # rigid coordinates (6, k)
            ue = u - R @ r
            rigid_max = max(rigid_max, float(np.abs(R @ r).max()))
            elastic_max = max(elastic_max, float(np.abs(ue).max()))
        else:
            ue = u
        y[i] = out @ ue if out_is_sparse else np.asarray(out) @ ue
    t2 = time.perf_counter()
    tt = dt * np.arange(n_steps + 1)
    rel = rigid_max / elastic_max if elastic_max > 0 else 0.0
    if single:
        u, v = u[:, 0], v[:, 0]
    return NewmarkResult(tt, y, u, v, rel, {"factorisation": t1 - t0, "stepping": t2 - t1})
