"""Linear-elastic solid: scikit-fem assembly, modes, static solves, stress recovery.

Elements are 20-node serendipity bricks (``skfem.ElementHexS2``) on a trilinear hexahedral mesh;
plain 8-node bricks lock on a link of this kind (see ``shared/notes/lessons-fe.md``). Assembly is
scikit-fem's: the stiffness is assembled block by block on the scalar S2 basis (the nine
component blocks of ``lambda div u div v + 2 mu eps(u):eps(v)``; ~10x faster than the vector
form here) and interleaved. Unknowns are numbered ``3 * s + c``: s the scalar S2 degree of
freedom (vertices first, then edge midpoints), c = 0, 1, 2 for x, y, z.

Quadrature: ``intorder=4`` (3 x 3 x 3 Gauss points), exact for the S2 mass matrix on affine
bricks. Units: SI throughout (m, N, Pa, kg, s).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from skfem import Basis, BilinearForm, ElementHex1, ElementHexS2, Functional, MeshHex, asm
from skfem.helpers import dot

__all__ = [
    "Solid", "skfem_mesh", "assemble", "rigid_modes", "fixed_dofs", "factorize", "eigenmodes", "solid_modes",
    "mass_properties", "average_gradients", "stress_from_gradients", "element_stresses", "lame",
]

VTK_TO_SKFEM = np.array([0, 4, 3, 1, 7, 5, 2, 6])
"""Corner permutation: skfem's MeshHex corner k is VTK corner ``VTK_TO_SKFEM[k]``."""


def lame(E: float, nu: float) -> tuple[float, float]:
    """Lame parameters (lambda, mu) in Pa from Young's modulus E (Pa) and Poisson's ratio nu."""
    return E * nu / ((1 + nu) * (1 - 2 * nu)), E / (2 * (1 + nu))


def skfem_mesh(nodes: np.ndarray, hexes: np.ndarray) -> MeshHex:
    """scikit-fem mesh from nodes (N, 3) m and hexes (E, 8) in VTK order."""
    return MeshHex(np.ascontiguousarray(np.asarray(nodes, dtype=float).T),
                   np.ascontiguousarray(np.asarray(hexes)[:, VTK_TO_SKFEM].T))


@dataclass(frozen=True)
class Solid:
    """Assembled solid: scalar S2 basis, stiffness K and consistent mass M (3 n_s square CSR)."""

    mesh: MeshHex
    basis: Basis
    K: sp.csr_matrix
    M: sp.csr_matrix
    E: float
    nu: float
    rho: float

    @property
    def n_dofs(self) -> int:
        return self.K.shape[0]

    @property
    def doflocs(self) -> np.ndarray:
        """(n_s, 3) position of every scalar DOF (vertex or edge midpoint), m."""
        return self.basis.doflocs.T


def _interleave(blocks: dict[tuple[int, int], sp.spmatrix], n: int) -> sp.csr_matrix:
    rows, cols, vals = [], [], []
    for (a, b), blk in blocks.items():
        c = blk.tocoo()
        rows.append(3 * c.row + a)
        cols.append(3 * c.col + b)
        vals.append(c.data)
        if a != b:                       # K_ba = K_ab^T
            rows.append(3 * c.col + b)
            cols.append(3 * c.row + a)
            vals.append(c.data)
    return sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(3 * n, 3 * n))


def assemble(nodes: np.ndarray, hexes: np.ndarray, E: float, nu: float, rho: float, intorder: int = 4) -> Solid:
    """Assemble K and M of an isotropic linear-elastic solid (E Pa, nu -, rho kg/m^3)."""
    mesh = skfem_mesh(nodes, hexes)
    basis = Basis(mesh, ElementHexS2(), intorder=intorder)
    lam, mu = lame(E, nu)
    blocks = {}
    for a in range(3):
        for b in range(a, 3):
            def form(u, v, w, a=a, b=b):
                out = lam * v.grad[a] * u.grad[b] + mu * v.grad[b] * u.grad[a]
                return out + mu * dot(u.grad, v.grad) if a == b else out
            blocks[a, b] = asm(BilinearForm(form), basis)
    K = _interleave(blocks, basis.N)
    m = asm(BilinearForm(lambda u, v, w: rho * u * v), basis)
    M = _interleave({(0, 0): m, (1, 1): m, (2, 2): m}, basis.N)
    return Solid(mesh, basis, K, M, E, nu, rho)


def rigid_modes(doflocs: np.ndarray) -> np.ndarray:
    """(3 n_s, 6) rigid-body fields: translations x, y, z, then rotations about x, y, z through
    the origin (unit rad). doflocs (n_s, 3) m."""
    n = len(doflocs)
    R = np.zeros((3 * n, 6))
    x, y, z = doflocs.T
    for c in range(3):
        R[c::3, c] = 1.0
    R[1::3, 3], R[2::3, 3] = -z, y          # about x: (0, -z, y)
    R[0::3, 4], R[2::3, 4] = z, -x          # about y: (z, 0, -x)
    R[0::3, 5], R[1::3, 5] = -y, x          # about z: (-y, x, 0)
    return R


def fixed_dofs(basis: Basis, fixed: np.ndarray) -> np.ndarray:
    """Unknowns held by a vertex-wise constraint ``fixed`` (N_vertices, 3) bool. An edge DOF is
    held in component c when both end vertices of its edge are held in c: constraints on a face
    or an edge of 20-node bricks must hold the mid-edge unknowns too (holding vertices only gave
    2-8 % low frequencies with no warning, lessons-fe)."""
    fixed = np.asarray(fixed, dtype=bool)
    mesh = basis.mesh
    nd = basis.nodal_dofs[0]                 # scalar dof of each vertex
    ed = basis.edge_dofs[0]                  # scalar dof of each edge midpoint
    out = []
    for c in range(3):
        fv = fixed[:, c]
        out.append(3 * nd[fv] + c)
        fe = fv[mesh.edges[0]] & fv[mesh.edges[1]]
        out.append(3 * ed[fe] + c)
    return np.sort(np.concatenate(out))


def _nd_permutation(A: sp.spmatrix) -> np.ndarray | None:
    """Nested-dissection ordering (METIS via pymetis) of the node graph of A (3 unknowns per
    node, interleaved); None when pymetis is missing."""
    try:
        import pymetis
    except ImportError:  # pragma: no cover - pymetis is pinned in constraints.txt
        return None
    n = A.shape[0] // 3
    G = A[0::3, 0::3].tocsr().astype(bool).astype(np.int8)
    G = (G + A[1::3, 1::3].astype(bool) + A[2::3, 2::3].astype(bool)).tocsr()
    G.setdiag(0)
    G.eliminate_zeros()
    G.sort_indices()
    perm, _ = pymetis.nested_dissection(pymetis.CSRAdjacency(G.indptr, G.indices))
    perm = np.asarray(perm, dtype=np.int64)
    if perm.size != n:  # pragma: no cover
        return None
    return (3 * perm[:, None] + np.arange(3)).ravel()


def factorize(A: sp.spmatrix) -> Callable[[np.ndarray], np.ndarray]:
    """LU factorisation of a symmetric positive definite sparse matrix (SuperLU, symmetric mode,
    no pivoting, METIS nested-dissection ordering when the size is a multiple of 3 and pymetis is
    there, else minimum degree on A^T + A). Returns solve(b), b of shape (n,) or (n, k)."""
    A = sp.csc_matrix(A)
    perm = _nd_permutation(A) if A.shape[0] % 3 == 0 else None
    opts = dict(SymmetricMode=True)
    if perm is None:
        lu = spla.splu(A, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options=opts)
        return lu.solve
    inv = np.empty_like(perm)
    inv[perm] = np.arange(perm.size)
    lu = spla.splu(A[perm][:, perm].tocsc(), permc_spec="NATURAL", diag_pivot_thresh=0.0, options=opts)

    def solve(b: np.ndarray) -> np.ndarray:
        return lu.solve(np.asarray(b, dtype=float)[perm])[inv]

    return solve


def default_shift(K: sp.spmatrix, M: sp.spmatrix) -> float:
    """A positive shift s (rad^2/s^2) for ``K + s M``: 1e-6 of the median diagonal ratio, far
    below the first elastic eigenvalue of any reasonable mesh and far above round-off."""
    return 1e-6 * float(np.median(K.diagonal() / M.diagonal()))


def eigenmodes(K: sp.spmatrix, M: sp.spmatrix, n_modes: int, shift: float | None = None,
               solve: Callable | None = None, tol: float = 1e-10, deflate: np.ndarray | None = None
               ) -> tuple[np.ndarray, np.ndarray]:
    """Lowest ``n_modes`` eigenpairs of K phi = w^2 M phi by shift-invert Lanczos about
    ``-shift`` (a small negative shift keeps rigid-body modes of a free body apart). ``solve``:
    a factorisation of ``K + shift M`` to reuse. ``deflate`` (n, r): known null-space vectors of K
    (rigid-body modes); the operator works in their M-orthogonal complement, so only the other
    modes are sought (fewer Lanczos steps). Returns (w^2 (n_modes,) ascending, Phi (n, n_modes)
    M-orthonormal)."""
    s = default_shift(K, M) if shift is None else shift
    if solve is None:
        solve = factorize(K + s * M)
    v0 = np.random.default_rng(12345).uniform(-1.0, 1.0, K.shape[0])   # generic start: every symmetry class
    if deflate is not None:
        R = np.asarray(deflate, dtype=float)
        RM = (M @ R).T
        G = np.linalg.inv(RM @ R)

        def proj(u):
            return u - R @ (G @ (RM @ u))

        def base_solve(b, _solve=solve):
            return proj(_solve(b))

        solve = base_solve
        v0 = proj(v0)
    op = spla.LinearOperator(K.shape, matvec=solve, dtype=float)
    w2, Phi = spla.eigsh(K, k=n_modes, M=M, sigma=-s, which="LM", OPinv=op, tol=tol, v0=v0)
    order = np.argsort(w2)
    w2, Phi = w2[order], Phi[:, order]
    # M-orthonormalise explicitly (Cholesky of the small Gram matrix)
    G = Phi.T @ (M @ Phi)
    L = np.linalg.cholesky(0.5 * (G + G.T))
    Phi = np.linalg.solve(L, Phi.T).T
    return w2, Phi


def solid_modes(nodes: np.ndarray, hexes: np.ndarray, E: float, nu: float, rho: float, fixed: np.ndarray,
                n_modes: int) -> tuple[np.ndarray, np.ndarray]:
    """Natural frequencies and mode shapes of a solid meshed with bricks (20-node serendipity
    elements on the given corners).

    nodes (N, 3) m; hexes (n_el, 8) int, VTK hexahedron order; E Pa, nu -, rho kg/m^3; fixed
    (N, 3) bool: displacement component held at a corner node (the mid-edge unknowns of edges
    whose two corners are held are held too). Returns freqs_hz (n_modes,) ascending (rigid-body
    modes of an unsupported body come first, at ~0) and shapes (3N, n_modes): the corner-node
    displacements (x, y, z interleaved, node by node) of the mass-normalised modes.
    """
    solid = assemble(nodes, hexes, E, nu, rho)
    held = fixed_dofs(solid.basis, fixed)
    free = np.setdiff1d(np.arange(solid.n_dofs), held)
    K = solid.K[free][:, free]
    M = solid.M[free][:, free]
    w2, Phi = eigenmodes(K, M, n_modes)
    full = np.zeros((solid.n_dofs, n_modes))
    full[free] = Phi
    vert = solid.basis.nodal_dofs[0]
    vdofs = (3 * vert[:, None] + np.arange(3)).ravel()
    return np.sqrt(np.maximum(w2, 0.0)) / (2 * np.pi), full[vdofs]


def mass_properties(nodes: np.ndarray, hexes: np.ndarray, rho: float) -> dict[str, np.ndarray | float]:
    """Mass (kg), centre of mass (3,) m and inertia tensor about the CoM (3, 3) kg m^2 of the
    meshed solid of density rho, by scikit-fem quadrature on the trilinear bricks."""
    basis = Basis(skfem_mesh(nodes, hexes), ElementHex1(), intorder=3)
    x = [Functional(lambda w, i=i: w.x[i]).assemble(basis) for i in range(3)]
    vol = Functional(lambda w: 1.0 + 0.0 * w.x[0]).assemble(basis)
    com = np.array(x) / vol
    S = np.array([[Functional(lambda w, i=i, j=j: (w.x[i] - com[i]) * (w.x[j] - com[j])).assemble(basis)
                   for j in range(3)] for i in range(3)]) * rho
    inertia = np.trace(S) * np.eye(3) - S
    return {"mass": rho * vol, "volume": vol, "com": com, "inertia": inertia}


def average_gradients(basis: Basis, elements: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Volume average over each element of the gradient of each of its 20 scalar basis
    functions: (G (n_el, 20, 3) 1/m, dofs (n_el, 20) scalar dofs). The element-average stress of a
    field u is then linear in G (Gauss-point average with the quadrature weights)."""
    b = basis if elements is None else Basis(basis.mesh, basis.elem, quadrature=basis.quadrature,
                                             elements=np.asarray(elements))
    dx = b.dx                                                    # (n_el, n_qp)
    vol = dx.sum(axis=1)
    G = np.stack([np.einsum("dek,ek->ed", b.basis[i][0].grad, dx) / vol[:, None] for i in range(b.Nbfun)], axis=1)
    return G, b.element_dofs.T


def stress_from_gradients(G: np.ndarray, dofs: np.ndarray, U: np.ndarray, E: float, nu: float) -> np.ndarray:
    """Element-average stresses from :func:`average_gradients` and displacement field(s) U
    (3 n_s,) or (3 n_s, k). Returns (n_el, 6) or (n_el, 6, k): sxx, syy, szz, sxy, syz, szx (Pa)."""
    lam, mu = lame(E, nu)
    U = np.asarray(U)
    single = U.ndim == 1
    Uc = U.reshape(-1, 3, 1) if single else U.reshape(-1, 3, U.shape[1])     # (n_s, 3, k)
    ue = Uc[dofs]                                               # (n_el, 20, 3, k)
    grad = np.einsum("eid,eick->ecdk", G, ue)                   # du_c/dx_d, (n_el, 3, 3, k)
    eps = 0.5 * (grad + grad.transpose(0, 2, 1, 3))
    tr = eps[:, 0, 0] + eps[:, 1, 1] + eps[:, 2, 2]
    s = np.stack([lam * tr + 2 * mu * eps[:, 0, 0], lam * tr + 2 * mu * eps[:, 1, 1], lam * tr + 2 * mu * eps[:, 2, 2],
                  2 * mu * eps[:, 0, 1], 2 * mu * eps[:, 1, 2], 2 * mu * eps[:, 2, 0]], axis=1)
    return s[..., 0] if single else s


def point_gradients(basis: Basis, elements: np.ndarray, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Gradients of the 20 scalar basis functions of ``elements[k]`` at ``points[k]`` (m):
    (G (n, 20, 3) 1/m, dofs (n, 20)), the point analogue of :func:`average_gradients`."""
    elements = np.asarray(elements)
    pts = np.asarray(points, dtype=float)
    G = np.empty((len(elements), basis.Nbfun, 3))
    dofs = np.empty((len(elements), basis.Nbfun), dtype=np.int64)
    for k, (e, x) in enumerate(zip(elements, pts)):
        X = basis.mapping.invF(x.reshape(3, 1, 1), tind=np.array([e]))[:, 0, :]     # (3, 1) reference point
        b = Basis(basis.mesh, basis.elem, elements=np.array([e]), quadrature=(X, np.array([1.0])))
        G[k] = np.stack([b.basis[i][0].grad[:, 0, 0] for i in range(b.Nbfun)])
        dofs[k] = b.element_dofs[:, 0]
    return G, dofs


def stress_operator(basis: Basis, elements: np.ndarray, E: float, nu: float, points: np.ndarray | None = None
                    ) -> sp.csr_matrix:
    """Sparse (6 n_el, 3 n_s) matrix S with S @ u = the element-average stresses of ``elements``
    (row 6 e + k: component k of element elements[e], order sxx syy szz sxy syz szx); with
    ``points`` (n_el, 3) m, the stresses at those points of the elements instead."""
    G, dofs = average_gradients(basis, elements) if points is None else point_gradients(basis, elements, points)
    n_el = len(elements)
    lam, mu = lame(E, nu)
    rows, cols, vals = [], [], []
    comps = [(0, 0), (1, 1), (2, 2), (0, 1), (1, 2), (2, 0)]
    for e in range(n_el):
        for k, (a, b) in enumerate(comps):
            for i in range(dofs.shape[1]):
                g = G[e, i]
                for c in range(3):
                    # stress_ab of the field phi_i e_c: lam d_ab g_c + mu (d_ac g_b + d_bc g_a)
                    v = (lam * g[c] if a == b else 0.0) + mu * ((g[b] if a == c else 0.0) + (g[a] if b == c else 0.0))
                    if v != 0.0:
                        rows.append(6 * e + k)
                        cols.append(3 * dofs[e, i] + c)
                        vals.append(v)
    return sp.csr_matrix((vals, (rows, cols)), shape=(6 * n_el, 3 * basis.N))


def element_stresses(basis: Basis, U: np.ndarray, E: float, nu: float) -> np.ndarray:
    """(n_el, 6) element-average stress (Pa) of displacement field U (3 n_s,) in every element."""
    G, dofs = average_gradients(basis)
    return stress_from_gradients(G, dofs, U, E, nu)
