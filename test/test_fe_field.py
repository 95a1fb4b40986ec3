"""The whole-link stress field's load reading (track_fe.field): reading a step through one-hot
tables gives coefficients c whose combination of the real tables reproduces the estimator's own
reading of that step (modal forces and monitored static stresses, every link of a synthetic block
with every kind of load), so the field E c is the statics of the same loads."""

from __future__ import annotations

import numpy as np
import pytest

from track_core.contract import DEFAULT_NUMBERING
from track_fe import LinkModel
from track_fe.field import last_step, unit_layout, unit_tables
from track_fe.link_loads import LoadTables, block_from_loads
from track_fe.steps import project_block
from track_fe.synthetic import synthetic_block


@pytest.fixture(scope="module")
def model(config_dir):
    return LinkModel.from_yaml(config_dir / "link_fe.yaml")


def _stacked(T: LoadTables, layout: dict) -> np.ndarray:
    """The real tables' rows (n_unit, W) in the order of the unit layout."""
    parts = {"rail": T.rail, "ground": T.ground, "bearing": T.bearing, "torque": T.torque, "inertia": T.inertia,
             "centrifugal": T.centrifugal[None], "gravity": T.gravity}
    return np.concatenate([parts[k].reshape(-1, parts[k].shape[-1]) for k in layout])


@pytest.mark.parametrize("rail_cubic", [False, True], ids=["linear", "cubic"])
def test_one_hot_coefficients_reproduce_the_estimator_reading(model, rail_cubic):
    gx = model.mesh.grouser_tips[:, 0]
    real = LoadTables.of(model.tables, gx, rail_cubic)
    ones, n = unit_tables(model.tables, gx, rail_cubic)
    B = last_step(block_from_loads(synthetic_block(n_steps=3, scale=1.0, seed=4)))
    links = np.asarray(DEFAULT_NUMBERING.links)
    chain_of = (links - links[0]).astype(np.int64)
    link_of = np.full(links.max() + 1, -1, dtype=np.int64)
    link_of[links] = np.arange(links.size)
    g = 9.81
    c = project_block(ones, B, chain_of, link_of, g)[0]                       # (n_links, n_unit)
    want = project_block(real, B, chain_of, link_of, g)[0]                    # (n_links, W)
    got = c @ _stacked(real, unit_layout(model.tables))
    assert c.shape == (links.size, n) and np.abs(want).max() > 0
    assert np.max(np.abs(got - want)) <= 1e-9 * np.abs(want).max()
    kinds = {k for k, (a, s) in unit_layout(model.tables).items() if np.any(c[:, a:a + int(np.prod(s))] != 0)}
    assert {"rail", "ground", "bearing", "inertia"} <= kinds                 # every kind of load present
    a, s = unit_layout(model.tables)["rail"]
    rail = c[:, a:a + int(np.prod(s))].reshape(links.size, *s)
    used = (np.abs(rail).sum(axis=2) > 0).sum(axis=1)                         # table rows each link's contacts use
    lin = project_block(unit_tables(model.tables, gx, False)[0], B, chain_of, link_of, g)[0]
    if rail_cubic:                                       # four rows per contact, not the linear split's two
        assert used.max() > 2 and not np.allclose(c, lin)
    else:
        assert np.array_equal(c, lin)
