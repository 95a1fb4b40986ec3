"""The link model (issue 4, test 3) and its cross-check against vehicle.yaml's link-frame contract."""

from __future__ import annotations

import numpy as np
import pytest

from track_fe import LinkModel
from track_fe.link import monitor_point
from track_fe.mesh import PARTS
from track_fe.solid import mass_properties, rigid_modes
from track_sim.config import load_vehicle_config

PAPER_FREQS = (600.27, 633.47, 875.96, 876.94, 1439.16, 1726.65)


@pytest.fixture(scope="module")
def link(config_dir):
    return LinkModel.from_yaml(config_dir / "link_fe.yaml")


@pytest.fixture(scope="module")
def chain(config_dir):
    return load_vehicle_config(config_dir / "vehicle.yaml")[0].chain


def test_counts_mass_and_frequencies(link):
    # the paper: 1030 bricks, 2046 nodes (8-node); ours: ~1000 20-node bricks
    assert 900 <= link.n_elements <= 1300
    assert link.n_vertices == len(link.mesh.nodes) == int(link.mesh.hexes.max()) + 1
    assert link.n_nodes > link.n_vertices and link.n_dofs == 3 * link.n_nodes
    assert set(np.unique(link.mesh.part)) == set(range(len(PARTS)))
    f = link.frequencies_hz
    assert f.size >= 12 and np.all(f > 0) and np.all(np.diff(f) >= 0)
    assert 200.0 < f[0] < 5000.0
    print("\nfirst frequencies (Hz):", np.round(f[:12], 1), "paper:", PAPER_FREQS)


def test_matrices_symmetric_and_modes_orthonormal(link):
    K, M = link.solid.K, link.solid.M
    for A in (K, M):
        assert abs(A - A.T).max() <= 1e-12 * abs(A).max()
    Phi = link.modes
    G = Phi.T @ (M @ Phi)
    assert np.max(np.abs(G - np.eye(link.n_modes))) < 1e-8
    Kd = Phi.T @ (K @ Phi)
    w2 = link.omega**2
    assert np.max(np.abs(Kd - np.diag(w2))) < 1e-8 * w2.max()
    R = rigid_modes(link.doflocs)
    # elastic modes carry no momentum about the CoM (mean axes): M-orthogonal to rigid motion
    RM = R.T @ (M @ Phi)
    assert np.max(np.abs(RM)) < 1e-9 * np.sqrt(link.mass)
    # and rigid motion costs no strain energy
    assert np.max(np.abs(K @ R)) < 1e-6 * abs(K).max() * np.abs(R).max()


def test_mesh_matches_vehicle_yaml(link, chain):
    """Pin bores centred at (+-pitch/2, pin_y), running surface at rail_y, grouser tips at
    (grouser_x, grouser_y), mass = link_mass within 1 %, CoM at the origin."""
    nodes = link.mesh.nodes
    g = link.geometry
    # pin bores: least-squares circle through the corner nodes on each bearing cylinder
    for sign, radius in ((1, g.pin_radius), (-1, g.pin_radius), (1, g.bushing_radius)):
        c0 = np.array([sign * chain.pitch / 2, chain.pin_y])
        r = np.hypot(nodes[:, 0] - c0[0], nodes[:, 1] - c0[1])
        ring = nodes[np.abs(r - radius) < 2e-3]
        A = np.column_stack((2 * ring[:, 0], 2 * ring[:, 1], np.ones(len(ring))))
        cx, cy, _ = np.linalg.lstsq(A, ring[:, 0] ** 2 + ring[:, 1] ** 2, rcond=None)[0]
        assert len(ring) >= 24
        assert np.hypot(cx - c0[0], cy - c0[1]) < 1e-3
    # running surface: the top of the mesh, flat over the pitch
    top = nodes[:, 1].max()
    assert abs(top - chain.rail_y) < 1e-3
    on_top = nodes[np.abs(nodes[:, 1] - top) < 1e-9]
    assert on_top[:, 0].min() <= -chain.rail_half_length and on_top[:, 0].max() >= chain.rail_half_length
    # grouser tips
    bottom = nodes[:, 1].min()
    assert abs(bottom - chain.grouser_y) < 1e-3
    tips = nodes[np.abs(nodes[:, 1] - bottom) < 1e-9]
    # the shoe plate's underside, where the simulation's ground meets the plate between the grousers
    plate = np.unique(link.mesh.hexes[link.mesh.part == PARTS.index("plate")])
    assert abs(nodes[plate, 1].min() - chain.plate_y) < 1e-4, (nodes[plate, 1].min(), chain.plate_y)
    for gx in chain.grouser_x:
        near = tips[np.abs(tips[:, 0] - gx) < 0.02]
        assert len(near) > 0 and abs(near[:, 0].mean() - gx) < 1e-3
        assert np.isclose(near[:, 2].min(), -chain.width / 2) and np.isclose(near[:, 2].max(), chain.width / 2)
    # mass and centre of mass, recomputed from the link-frame mesh
    props = mass_properties(nodes, link.mesh.hexes, link.config.material.density)
    assert abs(props["mass"] / chain.link_mass - 1) < 0.01
    assert np.max(np.abs(props["com"])) < 1e-6
    assert abs(props["inertia"][2, 2] - link.planar_inertia) < 1e-9
    # the rigid link of the simulation has the FE link's rotational inertia (the inertia loads the
    # estimator applies come from the simulation's accelerations of that rigid body)
    assert abs(chain.link_inertia / link.planar_inertia - 1) < 0.01, (chain.link_inertia, link.planar_inertia)
    # the symmetric width
    assert np.isclose(nodes[:, 2].min(), -chain.width / 2) and np.isclose(nodes[:, 2].max(), chain.width / 2)
    print(f"\nmass {props['mass']:.4f} kg, CoM {props['com']} m, J_zz {props['inertia'][2, 2]:.5f} kg m^2")


def test_element_at_and_monitored_element(link):
    hexes, nodes = link.mesh.hexes, link.mesh.nodes
    rng = np.random.default_rng(0)
    for e in rng.choice(link.n_elements, 40, replace=False):
        assert link.element_at(nodes[hexes[e]].mean(axis=0)) == e
    with pytest.raises(ValueError):
        link.element_at((0.0, 1.0, 0.0))
    # the element-361 analogue: on the rail top (running surface), mid-span, in the +z rail
    e = link.monitored_elements[link.monitored_names.index("rail_top_mid")]
    corners = nodes[hexes[e]]
    assert np.isclose(corners[:, 1].max(), link.mesh.rail_top_y)
    assert abs(corners[:, 0].mean()) < 0.01
    z0, z1 = link.mesh.rail_top_z(0.0)
    assert z0 - 1e-9 <= corners[:, 2].min() and corners[:, 2].max() <= z1 + 1e-9
    assert PARTS[link.mesh.part[e]] == "web"
    assert link.element_at(monitor_point(link.mesh, "rail_top_mid")) == e


def test_cache_round_trip(config_dir, link, tmp_path, monkeypatch):
    again = LinkModel.from_yaml(config_dir / "link_fe.yaml")
    assert again.meta["cache_hit"]
    assert np.array_equal(again.frequencies_hz, link.frequencies_hz)
    assert np.array_equal(again.tables.rail, link.tables.rail)
    assert again.monitored_elements == link.monitored_elements


def test_cache_key_ignores_sections_outside_the_model(config_dir, link, tmp_path):
    """Editing the S-N curve, the rail interpolation (a ``section.key`` entry of _NOT_CACHED) or the
    estimator settings reuses the cached model (they are read live from the config, not from the
    cached arrays), and the edit is seen."""
    text = (config_dir / "link_fe.yaml").read_text()
    (tmp_path / "vehicle.yaml").write_text((config_dir / "vehicle.yaml").read_text())
    p = tmp_path / "link_fe.yaml"
    for old, new in (("reference_range: {value: 1.6e8", "reference_range: {value: 1.7e8"),
                     ("rail_interpolation: {value: linear", "rail_interpolation: {value: cubic"),
                     ("max_gap: {value: 0.05", "max_gap: {value: 0.06")):
        assert old in text
        p.write_text(text.replace(old, new))
        edited = LinkModel.from_yaml(p)
        assert edited.meta["cache_hit"], old
        assert edited.rail_cubic == ("cubic" in new)
    assert edited.config.estimator.max_gap == 0.06
