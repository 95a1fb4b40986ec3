"""solid_modes (scikit-fem, 20-node serendipity bricks) against beam theory and NAFEMS FV52
(issue 4, test 2)."""

from __future__ import annotations

import numpy as np
import pytest

from track_fe import solid_modes
from track_fe.solid import assemble, fixed_dofs


def box(n, size, origin=(0.0, 0.0, 0.0)):
    """Structured brick mesh of a box: n = (nx, ny, nz) cells, size (Lx, Ly, Lz) m; VTK order."""
    axes = [np.linspace(o, o + L, k + 1) for o, L, k in zip(origin, size, n)]
    X, Y, Z = np.meshgrid(*axes, indexing="ij")
    nodes = np.column_stack((X.ravel(), Y.ravel(), Z.ravel()))
    idx = np.arange(len(nodes)).reshape(n[0] + 1, n[1] + 1, n[2] + 1)
    i, j, k = (a.ravel() for a in np.meshgrid(*(np.arange(m) for m in n), indexing="ij"))
    hexes = np.column_stack([idx[i, j, k], idx[i + 1, j, k], idx[i + 1, j + 1, k], idx[i, j + 1, k],
                             idx[i, j, k + 1], idx[i + 1, j, k + 1], idx[i + 1, j + 1, k + 1], idx[i, j + 1, k + 1]])
    return nodes, hexes


E, NU, RHO = 2.1e11, 0.3, 7850.0


def test_slender_bar_bending_and_torsion():
    """Cantilever steel bar 1 m x 40 mm x 30 mm, 40 x 4 x 3 bricks, clamped face at x = 0."""
    L, b, h = 1.0, 0.04, 0.03
    nodes, hexes = box((40, 4, 3), (L, b, h), (0.0, -b / 2, -h / 2))
    fixed = np.zeros(nodes.shape, dtype=bool)
    fixed[np.isclose(nodes[:, 0], 0.0)] = True
    f, shapes = solid_modes(nodes, hexes, E, NU, RHO, fixed, 10)
    A, G = b * h, E / (2 * (1 + NU))
    beta = (1.875104, 4.694091)

    def euler_bernoulli(inertia, n):
        return beta[n] ** 2 / (2 * np.pi * L**2) * np.sqrt(E * inertia / (RHO * A))

    def timoshenko_factor(inertia, n):
        # first-order Timoshenko correction of a cantilever (rotary inertia + shear, kappa = 5/6)
        r2 = inertia / A
        return 1.0 - 0.5 * (beta[n] / L) ** 2 * r2 * (1 + E / (5 / 6 * G))

    Iz, Iy = b * h**3 / 12, h * b**3 / 12           # bending in z (thin) and in y
    tip = np.isclose(nodes[:, 0], L)
    u = shapes.reshape(len(nodes), 3, -1)[tip]      # (n_tip, 3, modes)
    uy, uz = np.abs(u[:, 1].mean(0)), np.abs(u[:, 2].mean(0))        # tip translations
    p = nodes[tip]
    r2 = np.mean(p[:, 1] ** 2 + p[:, 2] ** 2)
    rot = np.abs((p[:, 1, None] * u[:, 2] - p[:, 2, None] * u[:, 1]).mean(0)) / np.sqrt(r2)   # twist x radius
    z_modes = [k for k in range(10) if uz[k] > 5 * uy[k] and uz[k] > 5 * rot[k]]
    y_modes = [k for k in range(10) if uy[k] > 5 * uz[k] and uy[k] > 5 * rot[k]]
    t_modes = [k for k in range(10) if rot[k] > 5 * max(uy[k], uz[k])]
    for inertia, modes in ((Iz, z_modes), (Iy, y_modes)):
        for n in (0, 1):
            fe = f[modes[n]]
            eb = euler_bernoulli(inertia, n)
            assert abs(fe / eb - 1) < 0.03, (fe, eb)
            assert abs(fe / (eb * timoshenko_factor(inertia, n)) - 1) < 0.01
    # Saint-Venant torsion of a rectangle, clamped-free: f = sqrt(G J / (rho Ip)) / (4 L)
    a, c = max(b, h), min(b, h)
    series = sum(np.tanh(k * np.pi * a / (2 * c)) / k**5 for k in range(1, 400, 2))
    J = a * c**3 / 3 * (1 - 192 / np.pi**5 * c / a * series)
    Ip = b * h * (b * b + h * h) / 12
    ft = np.sqrt(G * J / (RHO * Ip)) / (4 * L)
    assert t_modes, "no torsion mode among the first ten"
    assert abs(f[t_modes[0]] / ft - 1) < 0.03, (f[t_modes[0]], ft)


def test_nafems_fv52_thick_plate_on_its_benchmark_mesh():
    """NAFEMS FV52: simply supported thick square plate 10 x 10 x 1 m, E 200 GPa, nu 0.3, rho
    8000; u_z = 0 along the four bottom edges. Reference (NAFEMS, Test FV52): modes 4-10
    45.897, 109.44 (x2), 167.89, 193.59, 206.19 (x2) Hz after three rigid in-plane modes. The
    reference values are themselves a 4 x 4 x 1 20-node-brick solution and are quoted with < 2 %
    uncertainty for such a mesh; published 20-node results on that mesh are 0.976 (mode 4) to
    1.010 of them. A line support softens as the mesh refines (8 x 8 x 2 here gives -4.8 % on
    mode 4), so the benchmark is only meaningful on its own mesh: tolerance 3 %."""
    nodes, hexes = box((4, 4, 1), (10.0, 10.0, 1.0), (0.0, 0.0, -0.5))
    fixed = np.zeros(nodes.shape, dtype=bool)
    x, y, z = nodes.T
    edge = np.isclose(z, -0.5) & (np.isclose(x, 0) | np.isclose(x, 10) | np.isclose(y, 0) | np.isclose(y, 10))
    fixed[edge, 2] = True
    f, _ = solid_modes(nodes, hexes, 2.0e11, 0.3, 8000.0, fixed, 10)
    assert np.all(f[:3] < 1e-3 * f[3])                 # three in-plane rigid-body modes
    ref = np.array([45.897, 109.44, 109.44, 167.89, 193.59, 206.19, 206.19])
    ratio = f[3:] / ref
    assert np.all(np.abs(ratio - 1) < 0.03), ratio
    # the published 20-node (HEXA20, 4x4x1) ratios 0.976, 1.010, 1.007, 1.002, 1.002: same element, same numbers
    assert np.allclose(ratio[[0, 1, 3, 4, 5]], [0.976, 1.010, 1.007, 1.002, 1.002], atol=1.5e-3)


def test_constraints_hold_mid_edge_unknowns():
    nodes, hexes = box((2, 1, 1), (2.0, 1.0, 1.0))
    s = assemble(nodes, hexes, E, NU, RHO)
    fixed = np.zeros(nodes.shape, dtype=bool)
    fixed[np.isclose(nodes[:, 0], 0.0)] = True
    held = fixed_dofs(s.basis, fixed)
    # the x = 0 face of a 1 x 1 face grid: 4 vertices + 4 edges, 3 components each
    assert held.size == 3 * 8
    locs = s.doflocs[held // 3]
    assert np.allclose(locs[:, 0], 0.0)


def test_free_body_has_six_rigid_modes():
    nodes, hexes = box((4, 2, 2), (0.4, 0.1, 0.1))
    f, shapes = solid_modes(nodes, hexes, E, NU, RHO, np.zeros(nodes.shape, bool), 8)
    assert np.all(f[:6] < 1e-3 * f[6])
    assert f[7] >= f[6] > 0


@pytest.mark.parametrize("bad", ["negative_volume"])
def test_inverted_brick_is_rejected(bad):
    from track_fe.blocks import Block, extrude
    prof = Block(np.array([[0, 0], [0, 1.0], [1, 1], [1, 0]]), np.array([[0, 1, 2, 3]]), ("a",))   # clockwise
    with pytest.raises(ValueError):
        extrude(prof, np.array([0.0, 1.0]), {"a": (0.0, 1.0)})
