"""Planar loads -> nodal forces: resultants and moments equal the applied forces; the compiled
and the numpy load paths agree."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from track_fe import LinkModel, StressEstimator
from track_fe.loads import bearing_loads, bearing_sites, resultant, shape_matrix, vector_load
from track_fe.synthetic import synthetic_instant


@pytest.fixture(scope="module")
def link(config_dir):
    return LinkModel.from_yaml(config_dir / "link_fe.yaml")


def test_single_point_force_resultant_and_moment(link):
    F = np.array([3.0e3, -7.0e3, 2.0e3])
    for point in ([0.013, link.mesh.rail_top_y, 0.08], [-0.03, -0.018, 0.2], [0.0, 0.0, 0.07]):
        Q = shape_matrix(link.solid.basis, link.mesh, np.array([point]))
        f = vector_load(Q.toarray()[:, 0], F)
        R, M = resultant(f, link.doflocs)
        assert np.allclose(R, F, rtol=0, atol=1e-9 * np.abs(F).max())
        assert np.allclose(M, np.cross(point, F), rtol=0, atol=1e-9 * np.abs(F).max())
        # consistent nodal forces of a point force: only the containing element's nodes are loaded
        assert np.count_nonzero(np.abs(f) > 0) <= 60


def test_running_surface_and_ground_tables_are_statically_exact(link):
    raw = link.raw_loads()
    t = link.tables
    y = link.mesh.rail_top_y
    z = link.doflocs[:, 2]
    for i in range(0, t.rail_x.size, 7):
        d = raw["rail"][:, i].toarray()[:, 0]
        for F in ([1.0, 0.0], [0.0, -1.0]):
            R, M = resultant(vector_load(d, F), link.doflocs)
            assert np.allclose(R[:2], F, atol=1e-12) and abs(R[2]) < 1e-12
            assert np.allclose(M, np.cross([t.rail_x[i], y, 0.0], [*F, 0.0]), atol=1e-12)
        assert abs(d[z > 0].sum() - 0.5) < 1e-12          # half on each rail
    for k, (gx, gy) in enumerate(link.mesh.grouser_tips):
        d = raw["ground"][:, k]
        R, M = resultant(vector_load(d, [0.0, 1.0]), link.doflocs)
        assert np.allclose(R, [0, 1, 0], atol=1e-12)
        assert np.allclose(M, np.cross([gx, gy, 0.0], [0, 1, 0]), atol=1e-12)
        # uniform over the width: second moment of a unit uniform line load, sum d z^2 = W^2 / 12
        W = link.geometry.width
        assert abs(d @ z**2 - W**2 / 12) < 1e-12


def test_bearing_pressure_resultant_exact_and_moment_free(link):
    basis = link.solid.basis
    rng = np.random.default_rng(2)
    for site in bearing_sites(link.mesh):
        F, R, inv = bearing_loads(basis, link.mesh, site, 36)
        ang = 2 * np.pi * np.arange(36) / 36
        assert np.allclose(R, np.column_stack((np.cos(ang), np.sin(ang))), atol=0.03)
        for k in range(0, 36, 5):
            f = F[:, k].toarray()[:, 0]
            Rk, Mk = resultant(f, link.doflocs, about=(*site.centre, 0.0))
            assert np.allclose(Rk[:2], R[k], atol=1e-12)
            assert abs(Mk[2]) < 1e-12                       # radial pressure: no moment about the axis
            assert abs(Mk[0]) < 1e-12 and abs(Mk[1]) < 1e-12  # symmetric in z
            # pressure only on the half facing the force direction (inside for a pin, outside for a bore)
            loaded = np.abs(f.reshape(-1, 3)).sum(axis=1) > 1e-9
            rel = link.doflocs[loaded, :2] - np.array(site.centre)
            side = rel @ np.array([np.cos(ang[k]), np.sin(ang[k])]) * (1 if site.outward else -1)
            assert np.all(side > -0.35 * site.radius)
        for _ in range(10):
            Fxy = rng.normal(size=2) * 1e4
            a = np.mod(np.arctan2(Fxy[1], Fxy[0]), 2 * np.pi)
            k = int(a / (2 * np.pi / 36))
            w = inv[k] @ Fxy
            assert np.all(w >= -1e-9)
            assert np.allclose(w[0] * R[k] + w[1] * R[(k + 1) % 36], Fxy, rtol=1e-12)


def test_body_loads(link):
    raw = link.raw_loads()
    m = link.mass
    R, M = resultant(raw["inertia"] @ np.array([2.0, -3.0, 0.0]), link.doflocs)
    assert np.allclose(R, [-2 * m, 3 * m, 0], rtol=1e-10)
    R, M = resultant(raw["inertia"] @ np.array([0.0, 0.0, 5.0]), link.doflocs)
    assert np.allclose(R, 0, atol=1e-9) and abs(M[2] + 5.0 * link.planar_inertia) < 1e-9
    R, M = resultant(raw["centrifugal"], link.doflocs)
    assert np.allclose(R, 0, atol=1e-9) and np.allclose(M, 0, atol=1e-9)
    R, _ = resultant(raw["gravity"] @ np.array([0.0, -9.81]), link.doflocs)
    assert np.allclose(R, [0, -9.81 * m, 0], rtol=1e-10)


def _with_loads(config_dir, folder, key: str, value, unit: str):
    """A copy of the shipped link_fe.yaml (and vehicle.yaml) with ``loads.key`` set to ``value``."""
    data = yaml.safe_load((config_dir / "link_fe.yaml").read_text())
    data["loads"][key] = {"value": value, "unit": unit, "source": "assumed: test"}
    (folder / "link_fe.yaml").write_text(yaml.safe_dump(data, sort_keys=False))
    (folder / "vehicle.yaml").write_bytes((config_dir / "vehicle.yaml").read_bytes())
    return folder / "link_fe.yaml"


@pytest.fixture(scope="module")
def cubic_link(config_dir, tmp_path_factory):
    """The shipped link with ``loads.rail_interpolation: cubic`` (same cached arrays)."""
    path = _with_loads(config_dir, tmp_path_factory.mktemp("cubic"), "rail_interpolation", "cubic", "-")
    model = LinkModel.from_yaml(path)
    assert model.rail_cubic
    return model


BLEND = 0.01


@pytest.fixture(scope="module")
def unblended_link(config_dir, tmp_path_factory):
    """The shipped link with ``loads.rail_crank_blend`` 0: the mesh's step."""
    return LinkModel.from_yaml(_with_loads(config_dir, tmp_path_factory.mktemp("noblend"), "rail_crank_blend", 0.0,
                                           "m"))


@pytest.fixture(scope="module")
def blended_link(config_dir, tmp_path_factory):
    """The link with ``loads.rail_crank_blend`` 10 mm (four 2.5 mm table steps)."""
    return LinkModel.from_yaml(_with_loads(config_dir, tmp_path_factory.mktemp("blend"), "rail_crank_blend", BLEND,
                                           "m"))


def _lateral_centre(d: np.ndarray, z: np.ndarray) -> float:
    """Mean |z| of a unit rail load's weights on the z > 0 rail."""
    return float(d[z > 0] @ z[z > 0] / d[z > 0].sum())


def test_a_blended_crank_moves_the_load_across_the_step_and_keeps_it_exact(unblended_link, blended_link):
    """Across each crank of the rail (the step of the running surface's |z| range) the blended
    table's rows are statically exact (resultant, moment about the CoM, half on each rail) and
    their lateral centre moves from one side's range to the other's in steps of at most a third of
    the offset; without the blend the table jumps the whole offset between two rows."""
    z = blended_link.doflocs[:, 2]
    y = blended_link.mesh.rail_top_y
    for model, blended in ((unblended_link, False), (blended_link, True)):
        raw, x = model.raw_loads()["rail"], model.tables.rail_x
        for xc in model.mesh.rail_cranks:
            rows = np.flatnonzero(np.abs(x - xc) <= BLEND)
            centre = []
            for i in rows:
                d = raw[:, i].toarray()[:, 0]
                for F in ([1.0, 0.0], [0.0, -1.0]):
                    R, M = resultant(vector_load(d, F), model.doflocs)
                    assert np.allclose(R[:2], F, atol=1e-12) and abs(R[2]) < 1e-12
                    assert np.allclose(M, np.cross([x[i], y, 0.0], [*F, 0.0]), atol=1e-12)
                assert abs(d[z > 0].sum() - 0.5) < 1e-12
                centre.append(_lateral_centre(d, z))
            steps = np.abs(np.diff(centre))
            offset = abs(centre[-1] - centre[0])
            assert offset > 5e-3                                   # the rail steps sideways here
            if blended:
                assert steps.max() <= offset / 3 and np.count_nonzero(steps > 1e-9) >= 3
            else:
                assert steps.max() > 0.99 * offset


def test_a_crank_blend_the_table_cannot_resolve_is_one_line(config_dir, tmp_path):
    from track_core.config import ConfigError
    from track_fe.config import load_link_fe_config

    path = _with_loads(config_dir, tmp_path, "rail_crank_blend", 0.005, "m")
    with pytest.raises(ConfigError) as e:
        load_link_fe_config(path)
    assert e.value.key == "loads.rail_crank_blend" and "\n" not in str(e.value) and "blend / 4" in str(e.value)


@pytest.mark.parametrize("which", ["linear", "cubic"])
def test_compiled_and_numpy_load_paths_agree(request, which):
    link = request.getfixturevalue("link" if which == "linear" else "cubic_link")
    bodies, contacts, joints = synthetic_instant(seed=4)
    est = StressEstimator(link, dt=1e-3, groups=True)
    est.update(bodies, contacts, joints, 0)
    p = est.modal_forces(bodies, contacts, joints).sum(axis=0)              # (links, modes)
    H = link.static_influence.reshape(link.n_dofs, -1)
    static = est.static(bodies, contacts, joints)
    n_mon = len(link.monitored_elements)
    for li, lid in enumerate(est.links):
        f = est.load_vector(int(lid))
        assert np.allclose(link.modes.T @ f, p[li], rtol=1e-10, atol=1e-10 * np.abs(p).max())
        fs = est.load_vector(int(lid), ("roller", "ground", "sprocket", "joint"))
        s = (H.T @ fs).reshape(n_mon, 6)
        got = np.column_stack([static[c][li * n_mon:(li + 1) * n_mon] for c in ("sxx", "syy", "szz", "sxy", "syz",
                                                                                 "szx")])
        assert np.allclose(got, s, rtol=1e-9, atol=1e-9 * np.abs(s).max())


def test_bad_input_is_reported(link):
    bodies, contacts, joints = synthetic_instant(seed=1)
    est = StressEstimator(link, dt=1e-3)
    bad = dict(contacts, partner_id=np.where(np.asarray(contacts["partner_id"]) == 4, 99, contacts["partner_id"]))
    with pytest.raises(ValueError, match="partner_id 99"):
        est.update(bodies, bad, joints, 0)
    short = {k: v[:30] for k, v in bodies.items()}
    with pytest.raises(ValueError, match="lacks monitored link"):
        est.update(short, contacts, joints, 0)
