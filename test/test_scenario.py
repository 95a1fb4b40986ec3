"""Scenarios (config/scenarios/*.yaml): every shipped one resolves, merges its overrides into the
base configs and gets a stable hash; bad scenarios give one-line errors naming the scenario file
and the key; each shipped scenario simulates a short run whose bag reads back."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from track_core.config import ConfigError
from track_sim.config import load_vehicle_config
from track_twin.scenario import resolve_scenario, scenario_folder, shipped_scenarios
from track_twin.suite_config import load_suite_params

SHIPPED = ("drawbar", "flat", "flat_3kmh", "iso_c_10kmh", "iso_c_4kmh", "reverse", "step_50mm", "stone_100mm",
           "top_speed")
ALL = SHIPPED + ("tensioner",)  # and the flat run with the idler on the recoil-spring tensioner


def test_the_issue_scenarios_are_shipped():
    assert set(ALL) <= set(shipped_scenarios())


@pytest.mark.parametrize("name", ALL)
def test_shipped_scenario_resolves(name, tmp_path):
    sc = resolve_scenario(name, tmp_path / "a")
    vehicle, _ = load_vehicle_config(sc.vehicle)
    suite, _ = load_suite_params(sc.suite)
    assert Path(suite.sim_node.vehicle_config) == sc.vehicle.resolve()
    assert suite.sim_node.duration > 0.0
    doc = yaml.safe_load(sc.file.read_text())
    for section, keys in doc.get("vehicle", {}).items():       # every override arrived, unit and source kept
        for key, entry in keys.items():
            assert _plain(vehicle[section][key]) == entry["value"], (section, key)
            assert vehicle[section].source_of(key) == entry["source"]
    again = resolve_scenario(sc.file, tmp_path / "elsewhere")       # the hash does not depend on the folder
    assert again.sha256 == sc.sha256
    assert yaml.safe_load((sc.folder / "scenario.yaml").read_text())["sha256"] == sc.sha256


def _plain(v):
    """A loaded value as YAML would write it (tuples as lists)."""
    return [_plain(x) for x in v] if isinstance(v, tuple) else v


def test_scenarios_differ_in_hash(tmp_path):
    hashes = {resolve_scenario(n, tmp_path / n).sha256 for n in ("flat", "stone_100mm", "reverse")}
    assert len(hashes) == 3


def _scenario(tmp_path, text: str) -> Path:
    p = tmp_path / "s.yaml"
    p.write_text(text)
    return p


BAD = [
    ("vehicle:\n  terrain:\n    rocks: {value: [], unit: m, source: 'assumed: x'}\n", "vehicle.terrain.rocks",
     "unknown key"),
    ("vehicle:\n  terrain:\n    stones: {value: [[2.5, 0.05]], unit: mm, source: 'assumed: x'}\n",
     "vehicle.terrain.stones", "unit must be 'm'"),
    ("vehicle:\n  terrain:\n    stones: {value: [[2.5, 0.0]], unit: m, source: 'assumed: x'}\n",
     "vehicle.terrain.stones", "radius > 0"),
    ("vehicle:\n  terrain:\n    bumps: {value: [[2.5, 0.05, 0.0]], unit: m, source: 'assumed: x'}\n",
     "vehicle.terrain.bumps", "length > 0"),
    ("vehicle:\n  terrain:\n    iso_class: {value: Z, unit: '-', source: 'assumed: x'}\n",
     "vehicle.terrain.iso_class", "not one of"),
    ("vehicle:\n  terrain:\n    kind: {value: csv, unit: '-', source: 'assumed: x'}\n"
     "    csv_file: {value: nope.csv, unit: '-', source: 'assumed: x'}\n", "vehicle.terrain.csv_file", "no such file"),
    ("vehicle:\n  drive:\n    profile: {value: [[0.0, 4.0]], unit: 's, rad/s', source: 'assumed: x'}\n",
     "vehicle.drive.profile", "duration > 0"),
    ("vehicle:\n  chassis_load:\n    profile: {value: [[1.0, 0, 0], [0.5, 0, 0]], unit: 's, N, N', "
     "source: 'assumed: x'}\n", "vehicle.chassis_load.profile", "strictly increasing"),
    ("suite:\n  sim_node:\n    duration: {value: 5.0, unit: s}\n", "suite.sim_node.duration", "missing 'source'"),
    ("weather: {value: rain, unit: '-', source: 'assumed: x'}\n", "weather", "unknown key"),
]


@pytest.mark.parametrize("text,key,reason", BAD)
def test_bad_scenario_is_one_line_naming_file_and_key(tmp_path, text, key, reason):
    f = _scenario(tmp_path, text)
    with pytest.raises(ConfigError) as e:
        resolve_scenario(f, tmp_path / "out")
    msg = str(e.value)
    assert "\n" not in msg and str(f) in msg and key in msg and reason in msg, msg


def test_unknown_scenario_name_lists_the_shipped(tmp_path):
    with pytest.raises(ConfigError, match="no such scenario .*stone_100mm"):
        resolve_scenario("moon_dust", tmp_path)


def test_csv_terrain_is_relative_to_the_scenario(tmp_path):
    (tmp_path / "road.csv").write_text("x,y\n0,0\n3.0,0\n4.0,0.05\n9.0,0.05\n")
    f = _scenario(tmp_path, "vehicle:\n  terrain:\n    kind: {value: csv, unit: '-', source: 'measured: x'}\n"
                            "    csv_file: {value: road.csv, unit: '-', source: 'measured: x'}\n")
    sc = resolve_scenario(f, tmp_path / "out")
    assert load_vehicle_config(sc.vehicle)[0].terrain.csv_file == str((tmp_path / "road.csv").resolve())


@pytest.mark.slow
def test_each_shipped_scenario_simulates_and_its_bag_reads(tmp_path):
    from track_core.contract import Topics
    from track_twin.bag import BagReader
    from track_twin.simulate import simulate

    for name in ALL:
        bag = tmp_path / name
        summary = simulate(bag, 0.1, progress=False, scenario=name)
        assert summary.samples == 25, name
        with BagReader(bag, strict=True) as r:
            assert r.finalised
            assert r.metadata_record() is not None
            counts: dict[str, int] = {}
            for m in r.messages([Topics.LINK_STRESS, Topics.LINK_LOADS]):
                counts[m.topic] = counts.get(m.topic, 0) + 1
            assert counts == {Topics.LINK_STRESS: 25, Topics.LINK_LOADS: 25}, name
        assert (scenario_folder(bag) / "vehicle.yaml").is_file()


def test_obstacle_under_the_parked_vehicle_is_refused_against_the_scenario(tmp_path):
    from track_twin.simulate import simulate

    f = _scenario(tmp_path, "vehicle:\n  terrain:\n    stones: {value: [[0.5, 0.05]], unit: m, source: 'assumed: x'}\n")
    with pytest.raises(ConfigError) as e:
        simulate(tmp_path / "bag", 0.1, progress=False, scenario=f)
    msg = str(e.value)
    assert "\n" not in msg and msg.startswith(str(f)) and "terrain" in msg and "level" in msg, msg
    assert not (tmp_path / "bag").exists()                     # nothing written but the resolved folder


def test_up_resolves_the_scenario_beside_the_bag(tmp_path, capsys):
    from track_twin.cli import build_parser
    from track_twin.scenario import run_params

    args = build_parser().parse_args(["up", "--scenario", "stone_100mm", "--record", str(tmp_path / "bag")])
    assert args.scenario == "stone_100mm"
    params = run_params(args.scenario, args.params, args.record, "track-twin up")
    assert params == tmp_path / "bag.scenario" / "suite.yaml"
    assert load_vehicle_config(load_suite_params(params)[0].sim_node.vehicle_config)[0].terrain.stones == ((2.3, 0.05),)
    assert "scenario stone_100mm" in capsys.readouterr().out
    assert run_params(None, args.params, args.record, "x") == Path(args.params)
