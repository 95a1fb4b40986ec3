"""Bad input (issue 3, point 7): a diverging step raises SimulationDiverged naming time, body and
quantity; nothing is clipped silently."""

from __future__ import annotations

import copy

import numpy as np
import pytest
import yaml

from track_sim import SimulationDiverged, Simulator, Vehicle


@pytest.fixture(scope="module")
def veh(config_dir):
    return Vehicle.from_yaml(config_dir / "vehicle.yaml")


def variant(tmp_path, config_dir, **changes) -> Vehicle:
    data = yaml.safe_load((config_dir / "vehicle.yaml").read_text())
    data = copy.deepcopy(data)
    for key, value in changes.items():
        sec, name = key.split("__")
        data[sec][name]["value"] = value
    p = tmp_path / "vehicle.yaml"
    p.write_text(yaml.safe_dump(data))
    return Vehicle.from_yaml(p)


def test_nan_in_the_state_raises_naming_the_body(veh):
    sim = Simulator(veh)
    sim.advance(10)
    sim.system.v[30, 1] = np.nan  # link 31
    with pytest.raises(SimulationDiverged) as ei:
        sim.advance(10)
    e = ei.value
    assert e.quantity == "nan" and e.body is not None and 1 <= e.body <= 54
    assert e.t == pytest.approx(11 * sim.dt) and e.step == 11
    msg = str(e)
    assert "nan" in msg and f"body {e.body}" in msg and "t = 0.004400 s" in msg


def test_soft_ground_exceeds_the_penetration_bound(tmp_path, config_dir):
    veh = variant(tmp_path, config_dir, contact__ground_stiffness=2.0e3, contact__ground_damping=1.0e3)
    sim = Simulator(veh)
    with pytest.raises(SimulationDiverged) as ei:
        sim.settle()
    e = ei.value
    assert e.quantity == "penetration" and 13 <= e.body <= 54 and e.partner == 1
    assert e.value > veh.cfg.simulation.max_penetration and e.t > 0
    assert "penetration" in str(e) and "contact with body 1" in str(e)


def test_too_large_a_time_step_diverges_loudly(veh):
    sim = Simulator(veh, dt=8e-3)
    with pytest.raises(SimulationDiverged) as ei:
        sim.settle()
    assert ei.value.quantity in ("nan", "penetration", "speed", "constraint projection")
    assert ei.value.t > 0


def test_speed_beyond_the_bound_raises(veh):
    sim = Simulator(veh)
    # the whole vehicle thrown forward (a velocity the constraints allow, so no projection removes it)
    sim.system.v[1:, 0] = 1.5 * veh.cfg.simulation.max_speed
    with pytest.raises(SimulationDiverged) as ei:
        sim.advance(5)
    e = ei.value
    assert e.quantity == "speed" and e.body == 2 and e.value > veh.cfg.simulation.max_speed and e.step == 1


def test_invalid_dt_argument(veh):
    with pytest.raises(ValueError):
        Simulator(veh, dt=0.0)
