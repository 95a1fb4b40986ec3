"""Config loader: the default file loads; each kind of bad input gives one clear line naming the
file, the key and the reason."""

from __future__ import annotations

import copy
import math
import subprocess
import sys

import pytest
import yaml

from track_core.config import ConfigError, read_yaml, schema_keys
from track_sim.config import VEHICLE_SCHEMA, load_vehicle_config


@pytest.fixture(scope="module")
def vehicle_data(config_dir):
    return read_yaml(config_dir / "vehicle.yaml")[0]


def write(tmp_path, data, name="vehicle.yaml"):
    p = tmp_path / name
    p.write_text(yaml.safe_dump(data, sort_keys=False))
    return p


def mutate(data, dotted, fn):
    d = copy.deepcopy(data)
    *parents, last = dotted.split(".")
    node = d
    for k in parents:
        node = node[k]
    fn(node, last)
    return d


def expect_error(path, key_part, reason_part):
    with pytest.raises(ConfigError) as ei:
        load_vehicle_config(path)
    msg = str(ei.value)
    assert "\n" not in msg
    assert str(path) in msg, msg
    assert key_part in msg, msg
    assert reason_part in msg, msg
    return msg


def test_default_vehicle_config_loads_with_paper_values(config_dir):
    cfg, digest = load_vehicle_config(config_dir / "vehicle.yaml")
    assert len(digest) == 64
    assert cfg.sprocket.teeth == 21
    assert cfg.sprocket.pitch_diameter == 0.594
    assert cfg.sprocket.tooth_pitch == 0.0875
    assert cfg.chain.pitch == 0.175 and cfg.chain.links == 42
    assert cfg.chain.link_mass == 18.7 and cfg.chain.width == 0.5 and cfg.chain.shoe_length == 0.1989
    assert len(cfg.chain.grouser_x) == 3
    c = cfg.contact
    assert (c.sprocket_stiffness, c.sprocket_damping) == (5.0e6, 1.34e4)
    assert (c.roller_stiffness, c.roller_damping) == (2.5e7, 1.52e4)
    assert (c.ground_stiffness, c.ground_damping, c.friction) == (1.0e6, 6.1e3, 0.1)
    for key in ("teeth", "pitch_diameter", "tooth_pitch"):
        assert cfg.sprocket.source_of(key) == "seed"
    assert cfg.chassis.source_of("mass").startswith("assumed:")


def test_every_schema_key_is_in_the_default_file_with_a_source(config_dir):
    cfg, _ = load_vehicle_config(config_dir / "vehicle.yaml")
    for dotted in schema_keys(VEHICLE_SCHEMA):
        sec, key = dotted.split(".")
        src = cfg[sec].source_of(key)
        assert src.split(":")[0].split(" ")[0] in ("seed", "assumed", "derived", "literature", "measured"), dotted


def test_missing_key(tmp_path, vehicle_data):
    p = write(tmp_path, mutate(vehicle_data, "chassis.mass", lambda n, k: n.pop(k)))
    expect_error(p, "chassis.mass", "missing")


def test_missing_section(tmp_path, vehicle_data):
    d = copy.deepcopy(vehicle_data)
    d.pop("ground" if "ground" in d else "contact")
    expect_error(write(tmp_path, d), "contact", "missing section")


def test_unknown_key(tmp_path, vehicle_data):
    d = mutate(vehicle_data, "sprocket.colour", lambda n, k: n.__setitem__(k, {"value": 1.0, "unit": "-",
                                                                             "source": "assumed: x"}))
    expect_error(write(tmp_path, d), "sprocket.colour", "unknown key")


def test_unknown_section(tmp_path, vehicle_data):
    d = copy.deepcopy(vehicle_data)
    d["turret"] = {}
    expect_error(write(tmp_path, d), "turret", "unknown key")


@pytest.mark.parametrize("key, bad, reason", [
    ("sprocket.teeth", 21.5, "integer"),
    ("sprocket.teeth", "21", "integer"),
    ("chassis.mass", "heavy", "number"),
    ("chassis.mass", True, "number"),
    ("chain.grouser_x", 0.1, "must be a list"),
    ("chain.grouser_x", [0.0, 0.01], "3 entries"),
    ("chain.grouser_x", [0.0, "a", 0.02], "number"),
])
def test_wrong_type(tmp_path, vehicle_data, key, bad, reason):
    d = mutate(vehicle_data, key, lambda n, k: n[k].__setitem__("value", bad))
    expect_error(write(tmp_path, d), key, reason)


@pytest.mark.parametrize("key, bad", [
    ("chassis.mass", -100.0),        # negative mass
    ("chain.link_mass", 0.0),        # zero mass
    ("chain.pitch", 0.0),            # zero pitch
    ("simulation.dt", -1e-4),        # negative step
    ("contact.friction", -0.1),      # negative friction
    ("contact.ground_damping", -1.0),
    ("sprocket.teeth", 2),
    ("chassis.mass", 1e30),          # absurdly large
])
def test_out_of_range(tmp_path, vehicle_data, key, bad):
    d = mutate(vehicle_data, key, lambda n, k: n[k].__setitem__("value", bad))
    expect_error(write(tmp_path, d), key, "out of range")


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite(tmp_path, vehicle_data, bad):
    d = mutate(vehicle_data, "chassis.inertia", lambda n, k: n[k].__setitem__("value", bad))
    expect_error(write(tmp_path, d), "chassis.inertia", "finite")


def test_wrong_unit(tmp_path, vehicle_data):
    d = mutate(vehicle_data, "chain.pitch", lambda n, k: n[k].__setitem__("unit", "mm"))
    expect_error(write(tmp_path, d), "chain.pitch", "unit must be 'm'")


def test_missing_or_bad_source(tmp_path, vehicle_data):
    d = mutate(vehicle_data, "chain.pitch", lambda n, k: n[k].pop("source"))
    expect_error(write(tmp_path, d), "chain.pitch", "missing 'source'")
    d = mutate(vehicle_data, "chain.pitch", lambda n, k: n[k].__setitem__("source", "guess"))
    expect_error(write(tmp_path, d), "chain.pitch", "source must start with")
    d = mutate(vehicle_data, "chain.pitch", lambda n, k: n[k].__setitem__("source", "assumed"))
    expect_error(write(tmp_path, d), "chain.pitch", "needs a reason")


def test_leaf_not_a_mapping(tmp_path, vehicle_data):
    d = mutate(vehicle_data, "chain.pitch", lambda n, k: n.__setitem__(k, 0.175))
    expect_error(write(tmp_path, d), "chain.pitch", "must be a mapping")


def test_cross_field_checks(tmp_path, vehicle_data):
    d = mutate(vehicle_data, "sprocket.tooth_pitch", lambda n, k: n[k].__setitem__("value", 0.1))
    expect_error(write(tmp_path, d), "chain.pitch", "twice the sprocket tooth pitch")
    d = mutate(vehicle_data, "sprocket.pitch_diameter", lambda n, k: n[k].__setitem__("value", 0.65))
    expect_error(write(tmp_path, d), "sprocket.pitch_diameter", "pins would not seat")
    d = mutate(vehicle_data, "chain.grouser_x", lambda n, k: n[k].__setitem__("value", [-0.2, 0.0, 0.065]))
    expect_error(write(tmp_path, d), "chain.grouser_x", "shoe plate")


def test_broken_yaml(tmp_path):
    p = tmp_path / "vehicle.yaml"
    p.write_text("chassis:\n  mass: {value: 1.0, unit: kg\n")
    expect_error(p, "<top>", "broken YAML at line")


def test_duplicate_key(tmp_path, config_dir):
    text = (config_dir / "vehicle.yaml").read_text()
    p = tmp_path / "vehicle.yaml"
    p.write_text(text.replace("chassis:\n", "chassis:\n  mass: {value: 1.0, unit: kg, source: seed}\n", 1))
    expect_error(p, "<top>", "given twice")


def test_not_a_mapping_and_missing_file(tmp_path):
    p = tmp_path / "vehicle.yaml"
    p.write_text("- just\n- a list\n")
    expect_error(p, "<top>", "top level must be a mapping")
    expect_error(tmp_path / "nope.yaml", "<top>", "file not found")


def test_yaml12_floats_are_numbers(tmp_path, vehicle_data):
    """5.0e6 (no sign in the exponent) is a float in YAML 1.2; PyYAML alone reads a string."""
    p = write(tmp_path, vehicle_data)
    text = p.read_text()
    assert "5000000.0" in text
    p.write_text(text.replace("5000000.0", "5.0e6"))
    cfg, _ = load_vehicle_config(p)
    assert cfg.contact.sprocket_stiffness == 5.0e6


def test_cli_prints_one_line_and_exits_2(tmp_path, vehicle_data):
    p = write(tmp_path, mutate(vehicle_data, "chassis.mass", lambda n, k: n[k].__setitem__("value", -1.0)))
    r = subprocess.run([sys.executable, "-m", "track_twin.cli", "check-config", "--vehicle", str(p)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2
    assert r.stdout == ""
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert "chassis.mass" in lines[0] and str(p) in lines[0] and "Traceback" not in r.stderr


def test_yaml_input_over_the_size_limit_is_one_line(tmp_path, config_dir):
    from track_core.config import MAX_YAML_BYTES

    text = (config_dir / "vehicle.yaml").read_text()
    p = tmp_path / "vehicle.yaml"
    p.write_text(text + "# padding\n" * ((MAX_YAML_BYTES - len(text)) // 10))  # just under: loads
    assert p.stat().st_size <= MAX_YAML_BYTES
    load_vehicle_config(p)
    p.write_text(text + "data: [" + "1, " * (MAX_YAML_BYTES // 3) + "1]\n")  # a long list, just over
    expect_error(p, "<top>", f"over {MAX_YAML_BYTES} bytes")


def test_yaml_input_over_the_depth_limit_is_one_line(tmp_path):
    from track_core.config import MAX_YAML_DEPTH

    p = tmp_path / "vehicle.yaml"
    p.write_text("a: " + "[" * (MAX_YAML_DEPTH - 1) + "]" * (MAX_YAML_DEPTH - 1) + "\n")  # top mapping + 63 lists
    node, depth = read_yaml(p)[0]["a"], 0
    while isinstance(node, list):
        node, depth = (node[0] if node else None), depth + 1
    assert depth == MAX_YAML_DEPTH - 1
    p.write_text("a: " + "[" * MAX_YAML_DEPTH + "]" * MAX_YAML_DEPTH + "\n")
    expect_error(p, "<top>", f"nested deeper than {MAX_YAML_DEPTH} levels")
    p.write_text("a: " + "[" * 30_000 + "]" * 30_000 + "\n")  # far past Python's recursion limit, under the size limit
    expect_error(p, "<top>", "nested deeper than")


def test_check_config_on_a_5000_digit_integer_is_one_line(tmp_path, vehicle_data):
    from track_core.config import MAX_INT_DIGITS

    p = write(tmp_path, vehicle_data)
    text = p.read_text()
    assert "5000000.0" in text
    p.write_text(text.replace("5000000.0", "9" * 5000, 1))
    expect_error(p, "<top>", "integer of 5000 digits")
    p.write_text(text.replace("5000000.0", "9" * MAX_INT_DIGITS, 1))  # 20 digits: still an integer
    assert read_yaml(p)[0]["contact"]["sprocket_stiffness"]["value"] == int("9" * MAX_INT_DIGITS)
    p.write_text(text.replace("5000000.0", "9" * 5000, 1))
    r = subprocess.run([sys.executable, "-m", "track_twin.cli", "check-config", "--vehicle", str(p)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and r.stdout == "", r.stderr
    assert r.stderr.count("\n") == 1 and "5000 digits" in r.stderr and "Traceback" not in r.stderr, r.stderr


def test_check_config_with_no_file_checks_the_shipped_ones(capsys, config_dir):
    """``track-twin check-config`` alone validates the three shipped files (it used to print
    nothing and exit 0, which looked like a check that passed)."""
    from track_twin import cli

    assert cli.main(["check-config", "--brief"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out == [f"{config_dir / name}: valid" for name in ("vehicle.yaml", "suite.yaml", "link_fe.yaml")]
    assert cli.main(["check-config"]) == 0
    full = capsys.readouterr().out
    assert "rail_crank_blend" in full and "sprocket_stiffness" in full      # every parameter, link and vehicle
