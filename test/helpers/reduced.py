"""The estimator's reduction driven directly (no tables, no snapshots), and the stress ratios that
compare it with the full-FE reference (test/helpers/full_fe.py).

Loads are given as patterns D (n, n_pat) of nodal forces and weights W (n_steps + 1, n_pat): the
load at t_i = i dt is D @ W[i], W[0] = 0 (both models start at rest). The reduced model of a basis
V (modes, or modes plus Ritz vectors) with frequencies omega and damping ratios zeta is

    p = V^T f,  q from ModalFilter (exact first-order hold at dt),
    sigma = H^T f + Psi^T (q - p / omega^2)      (mode acceleration, Psi = (S V)^T)

with H^T f the exact inertia-relief static stress (all modes). Units SI (Pa, N, s).
"""

from __future__ import annotations

import numpy as np

from track_fe.duhamel import ModalFilter
from track_fe.ritz import load_columns
from track_fe.solid import eigenmodes, factorize
from track_fe.stress import von_mises

__all__ = ["mode_acceleration", "ramp_weights", "step_to_ramp", "ratios", "rel_errors", "free_modes",
           "unit_load_matrix"]


def free_modes(link, n_modes: int, solve=None) -> tuple[np.ndarray, np.ndarray]:
    """(omega (n_modes,) rad/s, Phi (n, n_modes)) lowest free-free elastic modes of the link, by the
    same procedure as the LinkModel build (shift-invert Lanczos with the rigid modes deflated, made
    exactly M-orthogonal to them, M-orthonormal), for more modes than the config keeps."""
    s = link.solid
    R = link.rigid_modes
    shift = (2 * np.pi * link.config.modal.shift_hz) ** 2
    if solve is None:
        solve = factorize(s.K + shift * s.M)
    w2, Phi = eigenmodes(s.K, s.M, n_modes, shift=shift, solve=solve, deflate=R)
    Phi = Phi - R @ np.linalg.solve(R.T @ (s.M @ R), R.T @ (s.M @ Phi))
    L = np.linalg.cholesky(Phi.T @ (s.M @ Phi))
    return np.sqrt(w2), np.linalg.solve(L, Phi.T).T


def unit_load_matrix(link) -> np.ndarray:
    """(n, c) every unit load pattern the estimator applies (track_fe.ritz.load_columns of the
    link's unprojected tables)."""
    raw = link.raw_loads()
    return load_columns(raw["rail"], raw["ground"], raw["bearing"], raw["centrifugal"])


def mode_acceleration(omega: np.ndarray, zeta: np.ndarray, dt: float, W: np.ndarray, P0: np.ndarray,
                      S0: np.ndarray, Psi: np.ndarray) -> np.ndarray:
    """Stress history (n_steps + 1, n_out) of the reduced model.

    omega (m,) rad/s, zeta (m,) -; W (n_steps + 1, n_pat) load weights (W[0] = 0); P0 (n_pat, m)
    modal forces V^T D of the patterns (N kg^-0.5); S0 (n_pat, n_out) their static stresses H^T D
    (Pa); Psi (m, n_out) stress shapes S V (Pa per unit modal coordinate, i.e. per m kg^0.5)."""
    W = np.asarray(W, dtype=float)
    if np.any(W[0]):
        raise ValueError("the load must start at zero (W[0] = 0): both models start at rest")
    p = W @ P0                                              # (T, m)
    q = np.zeros_like(p)
    q[1:] = ModalFilter(omega, zeta, dt).run(p[1:])
    return W @ S0 + (q - p / np.asarray(omega) ** 2) @ Psi


def ramp_weights(n_steps: int, n_rise: int) -> np.ndarray:
    """(n_steps + 1,) linear ramp 0 -> 1 over n_rise steps, then held (n_rise = 1: a step applied
    within one time step)."""
    i = np.arange(n_steps + 1)
    return np.minimum(i / n_rise, 1.0)


def step_to_ramp(y_step: np.ndarray, n_rise: int) -> np.ndarray:
    """Response to a linear ramp over n_rise steps from the response y_step (T, ...) of a linear
    time-invariant discrete system to the step load [i >= 1] applied from rest:
    y_ramp[i] = (1 / n_rise) sum_{j < n_rise} y_step[i - j] (y_step[i < 1] = 0). Exact for
    Newmark (linear, constant dt, zero initial state, zero load at t_0)."""
    y = np.asarray(y_step, dtype=float)
    c = np.cumsum(y, axis=0)
    out = c.copy()
    out[n_rise:] -= c[:-n_rise]
    return out / n_rise


def ratios(sig: np.ndarray, sig_static: np.ndarray, i_end: int) -> dict[str, np.ndarray]:
    """Dynamic / static stress ratios per monitored point.

    sig (T, n_mon, 6) Pa; sig_static (n_mon, 6) (a load held constant after its rise) or
    (T, n_mon, 6) (a load history: the static response at every instant). Returns arrays
    (n_mon,): ``vm_peak`` = max_t vM(sig) / max_t vM(static), ``vm_end`` = vM at i_end over static
    vM at i_end; ``comp`` the dominant component (largest |static| where the static vM peaks) and
    ``c_peak`` = max_t of that component (signed like the static one) / its static peak,
    ``c_end`` the same at i_end."""
    sig = np.asarray(sig, dtype=float)
    st = np.asarray(sig_static, dtype=float)
    if st.ndim == 2:
        st = np.broadcast_to(st, sig.shape)
    vm, vs = von_mises(sig), von_mises(st)                  # (T, n_mon)
    i_pk = np.argmax(vs, axis=0)
    n = sig.shape[1]
    s_at = st[i_pk, np.arange(n)]                           # (n_mon, 6) static at its vM peak
    comp = np.argmax(np.abs(s_at), axis=1)
    sgn = np.sign(s_at[np.arange(n), comp])
    c_dyn = sig[:, np.arange(n), comp] * sgn                # (T, n_mon)
    c_st = st[:, np.arange(n), comp] * sgn
    return {"vm_peak": vm.max(axis=0) / vs.max(axis=0), "vm_end": vm[i_end] / vs[i_end], "comp": comp,
            "c_peak": c_dyn.max(axis=0) / c_st.max(axis=0), "c_end": c_dyn[i_end] / c_st[i_end]}


def rel_errors(red: dict, ref: dict) -> np.ndarray:
    """(n_mon, 4) relative errors red / ref - 1 of vm_peak, vm_end, c_peak, c_end."""
    keys = ("vm_peak", "vm_end", "c_peak", "c_end")
    return np.column_stack([red[k] / ref[k] - 1.0 for k in keys])
