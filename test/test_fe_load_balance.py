"""Complete link loads: every force and torque the simulation applies to a link reaches the FE model.

On recorded bags (``track-twin simulate``: the default's 2 s, and 1.5 s in which the front links
meet a stone, whose ground contacts lie between the grouser tips), for every link and every
integration step of the LinkLoads blocks checked: the resultant of the FE nodal loads the
estimator builds from the contacts, pin forces and pin torques (the unprojected unit-load columns
of the link model, combined as the estimator combines them) equals m (a - g) (force, link frame)
and J alpha (moment about the centre of mass), within 0.1 % of the largest load on the link. The
rigid balance is the
simulation's (m, J of vehicle.yaml); the FE resultants are computed from the FE nodal forces, so
a load left out (as the pin damping torques were) or put at the wrong place shows up.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from track_core.contract import GROUND
from track_fe import LinkModel
from track_fe.link_loads import (
    TIP_SNAP,
    LoadBlock,
    LoadTables,
    accumulate_step,
    block_from_loads,
    classify_loads,
    ground_weights,
    rail_weights,
)
from track_fe.loads import resultant
from track_sim.config import load_vehicle_config
from track_twin.bag import BagReader
from track_twin.flat_cdr import decode, plan_of

pytestmark = pytest.mark.slow


def column_resultants(link: LinkModel):
    """(Fx, Fy, Mz about the CoM) of every unprojected unit-load column of the link model."""
    raw, xyz = link.raw_loads(), link.doflocs

    def of(f):
        F, M = resultant(np.asarray(f).ravel(), xyz)
        return np.array([F[0], F[1], M[2]])

    def scalar(w):  # nodal weights of a unit force: in x and in y
        w = np.asarray(w).ravel()
        return of(np.column_stack([w, 0 * w, 0 * w])), of(np.column_stack([0 * w, w, 0 * w]))

    rail = [scalar(raw["rail"][:, i].toarray()) for i in range(raw["rail"].shape[1])]
    ground = [scalar(raw["ground"][:, k]) for k in range(raw["ground"].shape[1])]
    bearing = [[of(B[:, k].toarray()) for k in range(B.shape[1])] for B in raw["bearing"]]
    torque = [of(raw["torque"][:, s]) for s in range(raw["torque"].shape[1])]
    return rail, ground, bearing, torque


def fe_resultant(L: dict, li: int, R, T: LoadTables) -> np.ndarray:
    """(Fx, Fy, Mz) of the contact, pin and torque loads on monitored link li, from the columns."""
    rail, ground, bearing, torque = R
    out = np.zeros(3)
    n_x = len(rail)
    for x, fx, fy in zip(*(L[k][L["r_link"] == li] for k in ("r_x", "r_fx", "r_fy")), strict=True):
        iw = rail_weights(float(x), T.rail_x0, T.rail_dx, n_x, T.rail_cubic)
        out += sum(w * (fx * rail[i][0] + fy * rail[i][1]) for i, w in zip(iw[::2], iw[1::2], strict=True))
    for k, fx, fy in zip(*(L[c][L["g_link"] == li] for c in ("g_k", "g_fx", "g_fy")), strict=True):
        out += fx * ground[k][0] + fy * ground[k][1]
    nd = len(bearing[0])
    for s, fx, fy in zip(*(L[c][L["b_link"] == li] for c in ("b_site", "b_fx", "b_fy")), strict=True):
        k = min(int(np.mod(np.arctan2(fy, fx), 2 * np.pi) / T.bearing_step), nd - 1)
        a, b = T.bearing_inv[s, k] @ np.array([fx, fy])
        out += a * bearing[s][k] + b * bearing[s][(k + 1) % nd]
    for s, mz in zip(L["t_site"][L["t_link"] == li], L["t_mz"][L["t_link"] == li], strict=True):
        out += mz * torque[s]
    return out


def balance(bag: Path, config_dir: Path, rail_cubic: bool = False, on_stone: bool = False):
    """The worst force and moment residuals (fractions of the load scale) over every link and step
    of every 10th LinkLoads block of the bag (``on_stone``: of every block with a ground contact
    between two grouser tips), the link-steps checked, the largest pin torque and the ground
    contacts between two tips in those blocks (count, largest force N)."""
    vcfg, _ = load_vehicle_config(config_dir / "vehicle.yaml")
    m, J, g = vcfg.chain.link_mass, vcfg.chain.link_inertia, vcfg.simulation.gravity
    link = LinkModel.from_yaml(config_dir / "link_fe.yaml")
    T = LoadTables.of(link.tables, link.mesh.grouser_tips[:, 0], rail_cubic)
    R = column_resultants(link)
    from track_msgs.msg import LinkLoads

    plan = plan_of(LinkLoads)
    worst = {"force": 0.0, "moment": 0.0}
    n_checked, torque_moment, between, between_f = 0, 0.0, 0, 0.0
    for k_msg, msg in enumerate(BagReader(bag).messages(["/track/link_loads"])):
        B = block_from_loads(decode(msg.raw, plan)[2])
        ground = B.contact_partner == GROUND
        off = ground & (np.abs(B.contact[:, 0, None] - T.grouser_x[None, :]).min(axis=1) > 1e-3)
        wanted = off.any() if on_stone else k_msg % 10 == 0
        if not wanted:
            continue
        between += int(off.sum())
        between_f = max(between_f, float(np.hypot(B.contact[off, 2], B.contact[off, 3]).max(initial=0.0)))
        ids = B.link_id
        for k in range(B.n_steps):
            L = classify_loads(B, k, ids, g, T)
            th, bax, bay, al = B.kin[k, :, 0], B.kin[k, :, 2], B.kin[k, :, 3], B.kin[k, :, 4]
            c, s = np.cos(th), np.sin(th)
            gx, gy = -s * g, -c * g                                              # gravity, link frame
            want = np.column_stack([m * (c * bax + s * bay - gx), m * (-s * bax + c * bay - gy), J * al])
            for li in range(ids.size):
                got = fe_resultant(L, li, R, T)
                scale_f = (np.abs(L["b_fx"][L["b_link"] == li]).sum() + np.abs(L["b_fy"][L["b_link"] == li]).sum()
                           + m * g + np.abs(L["r_fy"][L["r_link"] == li]).sum()
                           + np.abs(L["g_fy"][L["g_link"] == li]).sum())
                scale_m = 0.1 * scale_f + np.abs(L["t_mz"][L["t_link"] == li]).sum()
                worst["force"] = max(worst["force"], np.abs(got[:2] - want[li, :2]).max() / scale_f)
                worst["moment"] = max(worst["moment"], abs(got[2] - want[li, 2]) / scale_m)
                torque_moment = max(torque_moment, np.abs(L["t_mz"][L["t_link"] == li]).max())
                n_checked += 1
    print(f"\n{n_checked} link-steps: worst force residual {worst['force']:.2e}, moment {worst['moment']:.2e} "
          f"of the load scale; largest pin torque {torque_moment:.1f} N m; {between} ground contacts between "
          f"two tips (largest {between_f / 1e3:.1f} kN)")
    return worst, n_checked, torque_moment, between, between_f


@pytest.mark.parametrize("rail_cubic", [False, True], ids=["linear", "cubic"])
def test_fe_loads_balance_the_rigid_motion_of_every_link(batch_bag, config_dir, rail_cubic):
    """Both splits of a roller force between the running-surface table points (link_fe.yaml
    ``loads.rail_interpolation``) keep the balance."""
    worst, n_checked, torque_moment, _, _ = balance(batch_bag, config_dir, rail_cubic)
    assert n_checked > 40 * 100
    assert worst["force"] < 1e-3 and worst["moment"] < 1e-3, worst
    assert torque_moment > 1.0          # the pin torques are there and matter for the balance


STONE = """description: {value: "a 100 mm stone met within a second", unit: "-", source: "assumed: test"}
vehicle:
  terrain:
    stones: {value: [[1.95, 0.05]], unit: m, source: "assumed: just ahead of the track's front end (1.87 m)"}
  drive:
    ramp_time: {value: 0.3, unit: s, source: "assumed: test"}
suite:
  sim_node:
    duration: {value: 1.5, unit: s, source: "assumed: test"}
"""


@pytest.fixture(scope="module")
def stone_bag(tmp_path_factory) -> Path:
    """1.5 s of `track-twin simulate --scenario` with a stone met by the front links: their ground
    contacts lie between the grouser tips (the flat road's are at the tips)."""
    import subprocess
    import sys

    d = tmp_path_factory.mktemp("stone")
    (d / "stone.yaml").write_text(STONE)
    r = subprocess.run([sys.executable, "-m", "track_twin.cli", "simulate", "--scenario", str(d / "stone.yaml"),
                        "--out", str(d / "bag"), "--quiet"], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    return d / "bag"


def test_fe_loads_balance_a_link_on_a_stone(stone_bag, config_dir):
    """The same balance on every step of every block in which a ground contact lies between two
    grouser tips (a link on the stone): with the nearest-tip reading the moment was off by up to
    14 % of the load scale on the stone scenario."""
    worst, n_checked, _, between, between_f = balance(stone_bag, config_dir, on_stone=True)
    assert between > 500 and between_f > 5e4 and n_checked > 40 * 100
    assert worst["force"] < 1e-3 and worst["moment"] < 1e-3, worst


def test_leaving_out_the_pin_torques_breaks_the_moment_balance(batch_bag, config_dir):
    """The check above would see a missing load: without the pin torques the moments do not close."""
    vcfg, _ = load_vehicle_config(config_dir / "vehicle.yaml")
    J, g = vcfg.chain.link_inertia, vcfg.simulation.gravity
    link = LinkModel.from_yaml(config_dir / "link_fe.yaml")
    T = LoadTables.of(link.tables, link.mesh.grouser_tips[:, 0])
    R = column_resultants(link)
    from track_msgs.msg import LinkLoads

    msg = list(BagReader(batch_bag).messages(["/track/link_loads"]))[-1]
    B = block_from_loads(decode(msg.raw, plan_of(LinkLoads))[2])
    L = classify_loads(B, B.n_steps - 1, B.link_id, g, T)
    L["t_mz"] = np.zeros_like(L["t_mz"])
    worst = max(abs(fe_resultant(L, li, R, T)[2] - J * B.kin[-1, li, 4]) for li in range(B.link_id.size))
    assert worst > 1.0, worst


def _one_ground_contact(px: float, py: float, fx: float, fy: float) -> LoadBlock:
    """A block of one step: a chain of three links at rest (theta 0, no pin forces) with one ground
    contact on the middle link at (px, py) in its frame."""
    ids = np.array([13, 14, 15])
    kin, pin = np.zeros((1, 3, 5)), np.zeros((1, 3, 3))
    return LoadBlock(ids, kin, pin, np.array([1]), np.array([14]), np.array([GROUND]),
                     np.array([[px, py, fx, fy]]), np.ones(1, dtype=np.int64))


@pytest.mark.parametrize("px", [-0.065, -0.05, -0.0325, -0.01, 0.0, 1e-7, 0.02, 0.0325, 0.064, 0.065, 0.08])
def test_a_ground_force_between_grouser_tips_keeps_its_moment(config_dir, px):
    """A stone touches the grousers' envelope between two tips: the FE loads (both readings, the
    numpy one behind the full fields and the compiled one behind the estimator) carry the force
    and its moment about the centre of mass exactly (m x F with the contact point on the tip
    line), so the load does not jump as the contact passes between tips. Beyond the end tips the
    force sits on the end tip (the simulation's envelope ends there)."""
    link = LinkModel.from_yaml(config_dir / "link_fe.yaml")
    tips = link.mesh.grouser_tips
    T = LoadTables.of(link.tables, tips[:, 0])
    R = column_resultants(link)
    fx, fy = 3.0e4, 2.0e5
    py = float(tips[0, 1])
    B = _one_ground_contact(px, py, fx, fy)
    L = classify_loads(B, 0, B.link_id, 0.0, T)
    got = fe_resultant(L, 1, R, T)
    x = float(np.clip(px, tips[0, 0], tips[-1, 0]))
    np.testing.assert_allclose(got[:2], [fx, fy], rtol=1e-9)
    # a contact on (within TIP_SNAP of) a tip goes on the FE mesh's tip, ~3e-8 m from the vehicle's
    assert abs(got[2] - (x * fy - py * fx)) <= TIP_SNAP * np.hypot(fx, fy) + 1e-9 * abs(x * fy - py * fx)
    # the compiled reading gives the same modal forces and static stresses as the numpy one's loads
    acc = np.zeros((1, 3, T.rail.shape[2]))
    accumulate_step(acc, False, False, T, B, 0, np.arange(3), np.array([-1] * 13 + [0, 1, 2]), 0.0, np.empty((3, 2)))
    want = sum(w_fx * T.ground[k, 0] + w_fy * T.ground[k, 1]
               for k, w_fx, w_fy in zip(L["g_k"], L["g_fx"], L["g_fy"], strict=True))
    np.testing.assert_allclose(acc[0, 1], want, rtol=1e-12, atol=1e-9 * np.abs(want).max())


def test_ground_weights_are_continuous_along_the_tip_line():
    """The split of a ground force between tips: weights sum to 1, reproduce x (a linear function)
    exactly between the end tips, and change continuously (no step as a contact passes a tip or a
    midpoint; the nearest-tip reading stepped by the whole force at each midpoint)."""
    gx = np.array([-0.065, 0.0, 0.065])
    xs = np.linspace(-0.08, 0.08, 3201)
    w = np.zeros((xs.size, 3))
    for i, x in enumerate(xs):
        k0, w0, k1, w1 = ground_weights(float(x), gx)
        w[i, k0] += w0
        w[i, k1] += w1
    np.testing.assert_allclose(w.sum(axis=1), 1.0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(w @ gx, np.clip(xs, gx[0], gx[-1]), rtol=0, atol=1.01e-6)
    assert np.abs(np.diff(w, axis=0)).max() < 2 * (xs[1] - xs[0]) / 0.065
    with pytest.raises(ValueError, match="ascending"):
        LoadTables.of(None, gx[::-1])                  # checked before the tables are read
