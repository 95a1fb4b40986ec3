"""Modal truncation augmentation: load-dependent Ritz vectors beyond the retained modes.

A free-free modal basis Phi of the lowest modes represents the *static* response of a load
exactly only through the mode-acceleration term (sigma = H^T f + Psi^T (q - p / omega^2)); the
dynamic response of everything above the last retained mode is dropped. Under a slow load that
is right; under a fast one (a step, a ramp shorter than ~T1) the higher modes respond too and the
truncated basis misses their overshoot (bench/bench_fe_reference.py measures by how much).

:func:`ritz_vectors` adds a few vectors that carry exactly that missing part for the loads the
link actually sees (the unit load patterns of the running surface, the grousers, the pin
bearings, ...):

1. residual static shapes: X = F_e P F - Phi Omega^-2 Phi^T F for the load columns F (N), i.e.
   the inertia-relief static response (m per N) minus what the retained modes already hold,
   M-orthogonal to the rigid-body fields R and to Phi;
2. optionally further Krylov blocks X_{j+1} = F_e M X_j (the load-dependent Ritz sequence of
   Wilson, Yuan & Dickens, 1982), each orthogonalised against everything before it;
3. each block compressed to its dominant directions (eigen-decomposition of its Gram matrix in
   the energy norm X^T K X, or the mass norm X^T M X);
4. a reduced eigenproblem K_r y = w^2 M_r y on the span of the collected vectors. Since Phi are
   eigenvectors and the vectors are M-orthogonal to them, Phi^T K X = Omega^2 Phi^T M X = 0:
   the span decouples from Phi and the Ritz pairs of the extra span alone are those of
   [Phi, X]; Phi itself stays as it is (only the extra pairs are returned).

The result (omega_extra, V) is M-orthonormal and K-orthogonal (V^T M V = I, V^T K V =
diag(omega_extra^2)), M-orthogonal to Phi and R: a modal filter integrates its coordinates like
modes (with p = V^T f, stress shapes S V), and mode acceleration stays exact at the static limit
(the residual the extra vectors carry is subtracted from H^T f by their own -p / omega^2 term).
With Rayleigh damping C = a M + b K the per-vector damping a / (2 w) + b w / 2 is exact too
(V^T C V is diagonal). Pure numpy/scipy: arrays in, arrays out.

Units: K N/m, M kg, Phi and V m kg^-0.5 (mass-normalised), F N (one column per unit load),
omega rad/s, shift rad^2/s^2.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

__all__ = ["load_columns", "ritz_vectors"]


def load_columns(rail, ground: np.ndarray, bearing: list, centrifugal: np.ndarray) -> np.ndarray:
    """(3 n_s, c) every unit load pattern the estimator applies (the unprojected columns of its
    tables, :meth:`track_fe.LinkModel.raw_loads`): the running surface at each table x, fx and fy
    (2 n_x); the grouser tips, fx and fy (2 x 3); the three bearing sites at each tabulated
    direction (3 n_dir); the centrifugal load per unit omega^2. Rigid inertia and gravity are left
    out: their inertia-relief response is zero. ``rail`` (n_s, n_x) and ``ground`` (n_s, 3) are
    nodal weights, ``bearing`` (3 n_s, n_dir) columns, dense or sparse."""
    def xy(D) -> np.ndarray:
        D = D.toarray() if sp.issparse(D) else np.asarray(D, dtype=float)
        X = np.zeros((3 * D.shape[0], 2 * D.shape[1]))
        X[0::3, 0::2] = D                                   # column 2 j: fx at pattern j, 2 j + 1: fy
        X[1::3, 1::2] = D
        return X
    bear = [B.toarray() if sp.issparse(B) else np.asarray(B, dtype=float) for B in bearing]
    return np.hstack([xy(rail), xy(ground), *bear, np.asarray(centrifugal, dtype=float)[:, None]])


def _m_orthogonalise(X: np.ndarray, bases: list[tuple[np.ndarray, np.ndarray]], passes: int = 2) -> np.ndarray:
    """X minus its M-projections on M-orthonormal bases [(B, M B), ...] (repeated Gram-Schmidt)."""
    for _ in range(passes):
        for B, MB in bases:
            X = X - B @ (MB.T @ X)
    return X


def _compress(X: np.ndarray, N: sp.spmatrix, n_keep: int, rtol: float) -> np.ndarray:
    """The n_keep dominant N-orthonormal directions of span(X) (eigenvectors of X^T N X)."""
    G = X.T @ (N @ X)
    lam, W = np.linalg.eigh(0.5 * (G + G.T))
    order = np.argsort(lam)[::-1]
    lam, W = lam[order], W[:, order]
    ok = lam > rtol * lam[0]
    n = min(n_keep, int(ok.sum()))
    return X @ (W[:, :n] / np.sqrt(lam[:n]))


def ritz_vectors(K: sp.spmatrix, M: sp.spmatrix, Phi: np.ndarray, F: np.ndarray | sp.spmatrix, n_extra: int,
                 R: np.ndarray | None = None, shift: float = 0.0, solve: Callable | None = None, depth: int = 1,
                 norm: str = "energy", iters: int = 0, rtol: float = 1e-12) -> tuple[np.ndarray, np.ndarray]:
    """Load-dependent Ritz vectors augmenting the retained modes Phi (see module doc).

    K, M (n, n) sparse stiffness (N/m) and mass (kg); Phi (n, m) retained mass-normalised modes
    (m kg^-0.5), exact eigenvectors; F (n, c) unit load columns (N); n_extra: number of vectors
    wanted (split evenly over ``depth`` Krylov blocks; fewer if the loads span fewer directions);
    R (n, 6) rigid-body fields of a free body (None: K is non-singular); shift s (rad^2/s^2) and
    ``solve``: a factorisation of K + s M (built here if None; s > 0 needed when R is given): the
    inertia-relief solve is u = (K + s M)^-1 P f, then ``iters`` fixed-point corrections
    u <- (K + s M)^-1 (P f + s M u). Without them the response in mode k is too small by the
    factor s / (w_k^2 + s); the components in the retained modes are removed anyway, so what is
    left is off by at most s / (w_(m+1)^2 + s) (6e-6 for a 10 Hz shift and a 4 kHz first
    dropped mode): ``iters=0`` is the default. ``norm``: "energy" (X^T K X) or "mass" (X^T M X),
    the norm of the compression (an SVD of the block in that norm).

    Returns (omega_extra (k,) rad/s ascending, V (n, k) M-orthonormal, K-orthogonal, M-orthogonal
    to Phi and R), k <= n_extra.
    """
    if norm not in ("energy", "mass"):
        raise ValueError("norm must be 'energy' or 'mass'")
    if depth < 1 or n_extra < 1:
        raise ValueError("need depth >= 1 and n_extra >= 1")
    if R is not None and shift <= 0:
        raise ValueError("a free body (R given) needs a positive shift")
    K = sp.csr_matrix(K)
    M = sp.csr_matrix(M)
    if solve is None:
        A = sp.csc_matrix(K + shift * M) if shift else sp.csc_matrix(K)
        lu = spla.splu(A, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options=dict(SymmetricMode=True))
        solve = lu.solve
    F = F.toarray() if sp.issparse(F) else np.asarray(F, dtype=float)
    F = F.reshape(F.shape[0], -1)
    bases = []
    if R is not None:
        MR = np.asarray(M @ R)
        L = np.linalg.cholesky(R.T @ MR)
        Rn = sla.solve_triangular(L, R.T, lower=True).T             # M-orthonormal rigid fields
        bases.append((Rn, sla.solve_triangular(L, MR.T, lower=True).T))
    bases.append((Phi, np.asarray(M @ Phi)))

    def solve_all(B: np.ndarray) -> np.ndarray:
        # SuperLU's solve slows down per column with very many right-hand sides: chunks of 32
        return np.hstack([solve(np.asfortranarray(B[:, j:j + 32])) for j in range(0, B.shape[1], 32)])

    def static(B: np.ndarray) -> np.ndarray:
        """Inertia-relief static response F_e B (M-orthogonal to R)."""
        if R is None:
            return solve_all(B)
        Rn, MRn = bases[0]
        rhs = B - MRn @ (Rn.T @ B)                                  # P B
        U = solve_all(rhs)
        U = U - Rn @ (MRn.T @ U)
        for _ in range(iters):
            U = solve_all(rhs + shift * (M @ U))
            U = U - Rn @ (MRn.T @ U)
        return U

    N = K if norm == "energy" else M
    sizes = [n_extra // depth + (1 if j < n_extra % depth else 0) for j in range(depth)]
    blocks: list[np.ndarray] = []
    X = static(F)
    for j, n_b in enumerate(sizes):
        if j > 0:
            X = static(np.asarray(M @ blocks[-1]))
        X = _m_orthogonalise(X, bases + [(B, np.asarray(M @ B)) for B in blocks])
        if n_b == 0 or not np.any(X):
            break
        Y = _compress(X, N, n_b, rtol)
        Y = _m_orthogonalise(Y, bases + [(B, np.asarray(M @ B)) for B in blocks])
        if Y.shape[1] == 0:
            break
        blocks.append(Y)
    Q = np.hstack(blocks)
    Mr = Q.T @ (M @ Q)                                              # M-orthonormalise the span first
    lam, W = np.linalg.eigh(0.5 * (Mr + Mr.T))
    keep = lam > 1e-10 * lam.max()
    Q = Q @ (W[:, keep] / np.sqrt(lam[keep]))
    Kr = Q.T @ (K @ Q)
    w2, Y = np.linalg.eigh(0.5 * (Kr + Kr.T))
    return np.sqrt(np.maximum(w2, 0.0)), Q @ Y
