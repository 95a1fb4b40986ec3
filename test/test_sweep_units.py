"""track-twin sweep without an engine: the sweep file's validation (one-line errors before
anything runs), the expansion into cases, the case hash over the resolved config, cases planned
as failed, the Parquet rows, progress and the command line."""

from __future__ import annotations

import io
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from track_core.config import ConfigError
from track_twin.sweep.engine import Engine, run
from track_twin.sweep.plan import plan, unique
from track_twin.sweep.progress import Progress, fmt_duration
from track_twin.sweep.spec import load_sweep
from track_twin.sweep.table import read_rows, write_row

REPO = Path(__file__).resolve().parent.parent
HEAD = {"name": {"value": "t", "unit": "-", "source": "assumed: test"},
        "base": {"value": "shipped", "unit": "-", "source": "assumed: test"},
        "duration": {"value": 0.1, "unit": "s", "source": "assumed: test"}}


def entry(value, unit="-"):
    return {"value": value, "unit": unit, "source": "assumed: test"}


def write(tmp_path: Path, **sections) -> Path:
    path = tmp_path / "sweep.yaml"
    path.write_text(yaml.safe_dump({"sweep": sections.pop("sweep", HEAD), **sections}))
    return path


def test_example_sweep_expands_to_its_grid():
    spec = load_sweep(REPO / "config" / "sweeps" / "speed_and_contact_law.yaml")
    cases = spec.expand()
    assert spec.swept == ("vehicle.drive.sprocket_speed", "vehicle.contact.law")
    assert len(cases) == 6
    # first key slowest; every case carries the fixed override first
    assert [(c.value_of("vehicle.drive.sprocket_speed"), c.value_of("vehicle.contact.law")) for c in cases][:3] == [
        (2.0, "linear"), (2.0, "hunt_crossley"), (4.0, "linear")]
    assert all(c.overrides[0].key == "suite.stress_node.monitored_links" for c in cases)
    assert cases[1].name == "sprocket_speed=2.0 law=hunt_crossley"


@pytest.mark.parametrize("name", sorted(p.name for p in (REPO / "config" / "sweeps").glob("*.yaml")))
def test_shipped_sweeps_plan_every_case(tmp_path, name):
    """Every shipped sweep file validates and plans: each case's config passes the whole check, its
    cases are distinct, and each swept value is in the case's own config file."""
    planned = plan(load_sweep(REPO / "config" / "sweeps" / name), tmp_path / "out")
    assert planned and all(p.error is None for p in planned), [p.error for p in planned if p.error]
    assert unique(planned)[1] == 0
    for p in planned:
        for o in p.case.overrides:
            file, section, key = o.key.split(".")
            own = yaml.safe_load((p.folder / {"suite": "suite.yaml", "vehicle": "vehicle.yaml",
                                              "link": "link_fe.yaml"}[file]).read_text())
            assert own[section][key]["value"] == _plain(o.value), (p.case.name, o.key)


def _plain(v):
    """A checked value as YAML reads it back (tuples as lists)."""
    return [_plain(x) for x in v] if isinstance(v, (list, tuple)) else v


def test_listed_cases_cross_the_grid(tmp_path):
    path = write(tmp_path, grid={"vehicle.drive.sprocket_speed": {"values": [1.0, 2.0], "unit": "rad/s",
                                                                  "source": "assumed: test"}},
                 cases=[{"name": "soft", "overrides": {"vehicle.contact.law": entry("linear")}},
                        {"name": "hc", "overrides": {"vehicle.contact.law": entry("hunt_crossley")}}])
    cases = load_sweep(path).expand()
    assert [c.name for c in cases] == ["soft sprocket_speed=1.0", "soft sprocket_speed=2.0",
                                       "hc sprocket_speed=1.0", "hc sprocket_speed=2.0"]
    assert [c.group for c in cases] == ["soft", "soft", "hc", "hc"]


@pytest.mark.parametrize("sections, key, words", [
    ({"fixed": {"vehicle.drive.sprocket_sped": entry(1.0, "rad/s")}}, "fixed.vehicle.drive.sprocket_sped",
     "did you mean vehicle.drive.sprocket_speed"),
    ({"fixed": {"vehicle.drive.sprocket_speed": entry(1.0, "m/s")}}, "fixed.vehicle.drive.sprocket_speed", "unit"),
    ({"fixed": {"vehicle.drive": entry(1.0)}}, "fixed.vehicle.drive", "a section, not a value"),
    ({"fixed": {"engine.speed": entry(1.0)}}, "fixed.engine.speed", "must be one of suite, vehicle, link"),
    ({"fixed": {"suite.sim_node.duration": entry(1.0, "s")}}, "fixed.suite.sim_node.duration", "sweep.duration"),
    ({"fixed": {"vehicle.contact.law": entry("glue")}}, "fixed.vehicle.contact.law", "glue"),
    ({"grid": {"vehicle.drive.sprocket_speed": {"values": [1.0, 1.0], "unit": "rad/s", "source": "assumed: x"}}},
     "grid.vehicle.drive.sprocket_speed", "listed twice"),
    ({"grid": {"vehicle.drive.sprocket_speed": {"values": [], "unit": "rad/s", "source": "assumed: x"}}},
     "grid.vehicle.drive.sprocket_speed", "non-empty"),
    ({"fixed": {"vehicle.drive.sprocket_speed": entry(1.0, "rad/s")},
      "grid": {"vehicle.drive.sprocket_speed": {"values": [2.0], "unit": "rad/s", "source": "assumed: x"}}},
     "grid.vehicle.drive.sprocket_speed", "already set in fixed"),
    ({"cases": [{"name": "a"}, {"name": "a"}]}, "cases[1].name", "unique"),
    ({"sweep": {**HEAD, "duration": entry(-1.0, "s")}}, "sweep.duration", "> 0"),
    ({"sweep": {**HEAD, "base": entry("elsewhere")}, "fixed": {}}, None, None),
    ({"extra": {}}, "extra", "unknown section"),
])
def test_bad_sweep_files_give_one_line_naming_the_key(tmp_path, sections, key, words):
    path = write(tmp_path, **sections)
    if key is None:       # an unknown base passes the file's schema; planning refuses it
        with pytest.raises(ConfigError, match="unknown base 'elsewhere'"):
            plan(load_sweep(path), tmp_path / "out")
        return
    with pytest.raises(ConfigError) as e:
        load_sweep(path)
    msg = str(e.value)
    assert "\n" not in msg and e.value.key == key and words in msg, msg


def test_case_hash_is_over_the_resolved_values(tmp_path):
    """An override equal to the shipped value is the shipped case (same key); another value, or
    only another duration, is another case; the source text is not part of the key."""
    shipped = yaml.safe_load((REPO / "config" / "vehicle.yaml").read_text())["drive"]["sprocket_speed"]["value"]
    speed = {"values": [float(shipped), float(shipped) + 1.0], "unit": "rad/s", "source": "assumed: one"}
    path = write(tmp_path, grid={"vehicle.drive.sprocket_speed": speed})
    planned = plan(load_sweep(path), tmp_path / "a")
    bare = plan(load_sweep(write(tmp_path, cases=[{"name": "bare", "overrides": {}}])), tmp_path / "b")
    assert planned[0].hash == bare[0].hash != planned[1].hash
    speed["source"] = "assumed: another text"
    again = plan(load_sweep(write(tmp_path, grid={"vehicle.drive.sprocket_speed": speed})), tmp_path / "c")
    assert [p.hash for p in again] == [p.hash for p in planned]
    longer = plan(load_sweep(write(tmp_path, sweep={**HEAD, "duration": entry(0.2, "s")},
                                   grid={"vehicle.drive.sprocket_speed": speed})), tmp_path / "d")
    assert {p.hash for p in longer}.isdisjoint(p.hash for p in planned)
    assert unique(planned + again)[1] == 2
    case = yaml.safe_load((planned[1].folder / "vehicle.yaml").read_text())
    assert case["drive"]["sprocket_speed"]["value"] == float(shipped) + 1.0


def test_case_that_fails_the_whole_config_check_is_a_failed_row_and_nothing_runs(tmp_path):
    """A publish rate that is no whole number of integration steps passes the schema but not the
    case's config: planned as failed, recorded with its one-line reason, never run."""
    path = write(tmp_path, grid={"suite.sim_node.publish_rate_hz": {"values": [333.0, 301.0], "unit": "Hz",
                                                                     "source": "assumed: test"}})
    planned, _ = unique(plan(load_sweep(path), tmp_path / "out"))
    assert all(p.error and "publish" in p.error for p in planned)
    err = io.StringIO()
    store, complete = run(planned, tmp_path / "out", 0.1, Engine(workers=0), keep_bags=False, stream=err)
    assert complete and len(store.rows) == 2
    rows = read_rows(tmp_path / "out")
    assert {r["failure"] for r in rows.values()} == {"config"}
    assert all("\n" not in r["reason"] and str(planned[0].folder) in r["reason"] or
               str(planned[1].folder) in r["reason"] for r in rows.values())
    assert "0 to run" in err.getvalue()


def test_rows_round_trip_with_units_and_a_torn_file_is_not_a_row(tmp_path):
    import pyarrow.parquet as pq

    row = {"case_hash": "abc", "case_index": 3, "case_name": "x", "status": "ok", "von_mises_peak": 1.5e8,
           "amplification.rail_top_mid": float("nan"), "vehicle.drive.sprocket_speed": 2.0}
    path = write_row(tmp_path, row)
    (tmp_path / "rows" / "torn.parquet").write_bytes(b"PAR1 not a whole file")
    back = read_rows(tmp_path)
    assert list(back) == ["abc"]
    assert back["abc"]["von_mises_peak"] == 1.5e8 and back["abc"]["amplification.rail_top_mid"] is None
    schema = pq.read_schema(path)
    assert schema.field("von_mises_peak").metadata[b"unit"] == b"Pa"
    assert schema.field("amplification.rail_top_mid").metadata[b"unit"] == b"-"


def test_progress_counts_and_eta():
    now = [100.0]
    out = io.StringIO()
    prog = Progress(total=10, skipped=2, stream=out, clock=lambda: now[0])
    assert prog.eta() is None and "ETA -" in prog.line()
    now[0] = 120.0
    prog.finished({"status": "ok", "case_index": 0, "case_name": "a", "wall_time": 20.0}, running=2)
    prog.finished({"status": "failed", "failure": "diverged", "reason": "step 9: NaN", "case_index": 1,
                   "case_name": "b"}, running=1)
    assert prog.eta() == pytest.approx(6 / (2 / 20.0))
    text = out.getvalue()
    assert "4/10 done, 1 failed, 1 running, ETA 1m00s" in text and "FAILED (diverged: step 9: NaN)" in text
    assert fmt_duration(3725) == "1h02m" and fmt_duration(7) == "7s"


@pytest.mark.parametrize("args, words", [
    (["--workers", "-1"], "--workers: must be 0 or more"),
    (["--scheduler", "localhost:8786"], "is no address like tcp://HOST:8786"),
    (["--scheduler", "tcp://127.0.0.1:9", "--workers", "2"], "applies to the embedded cluster only"),
])
def test_bad_command_line_is_one_line_and_writes_nothing(tmp_path, args, words):
    out = tmp_path / "out"
    r = subprocess.run([sys.executable, "-m", "track_twin.cli", "sweep", str(write(tmp_path)), "--out", str(out),
                        *args], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and words in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert not out.exists()


def _unused_port() -> int:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.parametrize("earlier", [False, True], ids=["new folder", "earlier sweep in it"])
def test_unreachable_scheduler_is_one_line_exit_2_and_nothing_written(tmp_path, earlier):
    """--scheduler at a port nothing listens on: exit 2 within the connect timeout with one line,
    before the sweep plans anything: a new --out is not created, an earlier sweep's folder is left
    byte for byte as it was (its rows not touched, no case folders, no manifest rewritten)."""
    out = tmp_path / "out"
    before = {}
    if earlier:
        (out / "rows").mkdir(parents=True)
        (out / "sweep.json").write_text('{"name": "t"}')
        write_row(out, {"case_hash": "abc", "case_index": 0, "case_name": "c0", "status": "ok"})
        before = {p: p.read_bytes() for p in out.rglob("*") if p.is_file()}
    address = f"tcp://127.0.0.1:{_unused_port()}"
    r = subprocess.run([sys.executable, "-m", "track_twin.cli", "sweep", str(write(tmp_path)), "--out", str(out),
                        "--scheduler", address], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert f"--scheduler: no Dask scheduler answered at {address} within" in r.stderr
    assert "nothing was written" in r.stderr
    if earlier:
        assert {p: p.read_bytes() for p in out.rglob("*") if p.is_file()} == before
    else:
        assert not out.exists()


def test_out_folder_of_something_else_is_refused(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "precious.txt").write_text("keep")
    r = subprocess.run([sys.executable, "-m", "track_twin.cli", "sweep", str(write(tmp_path)), "--out", str(out),
                        "--workers", "0"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "holds no sweep" in r.stderr, r.stderr
    assert sorted(p.name for p in out.iterdir()) == ["precious.txt"]


def test_report_heat_map_worst_cases_and_failures(tmp_path):
    """A two-key grid: heat maps, the worst cases by damage in descending order with their
    reproducing command, hot spot and span tension range, the failed case with its reason."""
    import json

    from track_twin.sweep.report import build
    from track_twin.sweep.table import write_results

    speeds, laws = [1.0, 2.0], ["linear", "hunt_crossley"]
    cases, rows = [], []
    for i, (s, law) in enumerate((s, law) for s in speeds for law in laws):
        over = {"vehicle.drive.sprocket_speed": s, "vehicle.contact.law": law}
        cases.append({"index": i, "name": f"c{i}", "group": "", "hash": f"h{i}", "overrides": over})
        row = {"case_hash": f"h{i}", "case_index": i, "case_name": f"c{i}", "status": "ok", **over,
               "command": f"track-twin simulate --params cases/h{i}/suite.yaml", "damage_per_hour": 1e-6 * (i + 1),
               "amplification": 1.0 + 0.1 * i, "von_mises_peak": 1e8,
               "damage_per_hour.rail_top_mid": 1e-6 * (i + 1), "amplification.rail_top_mid": 1.0 + 0.1 * i,
               "von_mises_peak.rail_top_mid": 1e8, "hot_spot": f"link {13 + i}, element 361 (rail_top_mid): 100 MPa",
               "span_tension_range": 1000.0 * (i + 1)}
        if i == 3:
            row = {k: v for k, v in row.items() if "." not in k or k.startswith("vehicle")}
            row.update(status="failed", failure="diverged", reason="step 12: state not finite",
                       damage_per_hour=None, amplification=None, von_mises_peak=None)
        rows.append(row)
    (tmp_path / "sweep.json").write_text(json.dumps({"name": "t", "file": "t.yaml", "base": "shipped", "duration": 1.0,
                                                     "swept": ["vehicle.drive.sprocket_speed", "vehicle.contact.law"],
                                                     "cases": cases}))
    write_results(tmp_path, rows)
    md = build(tmp_path).read_text()
    assert (tmp_path / "report" / "amplification.png").stat().st_size > 1000
    worst = md.split("## Worst cases by damage")[1].split("##")[0]
    order = [line.split("|")[1].strip() for line in worst.splitlines() if line.startswith("| ") and "simulate" in line]
    assert order == ["2 c2", "1 c1", "0 c0"]
    assert "`track-twin simulate --params cases/h2/suite.yaml`" in worst
    assert "| hot spot | span tension range (kN) |" in worst
    assert "| 2 c2 | 3e-06 | link 15, element 361 (rail_top_mid): 100 MPa | 3 |" in worst
    assert "Not computed" not in md and "null" not in md
    assert "| 3 c3 | diverged | step 12: state not finite |" in md


def test_a_case_that_breaks_on_its_worker_is_a_failed_row_not_an_exception(tmp_path, monkeypatch):
    """run_case never raises for the case's own fault: a simulation that diverges or breaks is
    a row with the failure kind and one line; the case's temporary files are gone."""
    import tempfile

    from track_sim.errors import SimulationDiverged
    from track_twin import simulate as sim_mod
    from track_twin.sweep.case import run_case
    from track_twin.sweep.plan import payload

    planned = plan(load_sweep(write(tmp_path)), tmp_path / "out")[0]
    p = payload(planned, 0.1, None)
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))

    def diverge(*a, **k):
        raise SimulationDiverged(0.0028, 7, 13, "nan", float("nan"))

    diverged = "simulation diverged at t = 0.002800 s (step 7): nan = nan at body 13"
    for fault, kind, words in ((diverge, "diverged", diverged),
                               (lambda *a, **k: 1 / 0, "error", "ZeroDivisionError: division by zero")):
        monkeypatch.setattr(sim_mod, "simulate", fault)
        row = run_case(p)
        assert (row["status"], row["failure"], row["reason"]) == ("failed", kind, words)
        assert row["case_hash"] == planned.hash and row["wall_time"] >= 0
    assert not list(tmp_path.glob("sweep_*"))


def test_a_scenario_is_a_sweep_base():
    """base: a shipped scenario NAME: the cases start from the scenario's merged configuration."""
    from track_twin.sweep.resolve import resolve_base

    shipped, stone = resolve_base("shipped"), resolve_base("stone_100mm")
    assert stone.vehicle["terrain"]["stones"]["value"] == [[2.3, 0.05]]
    assert "stones" not in shipped.vehicle.get("terrain", {}) or shipped.vehicle["terrain"]["stones"]["value"] == []
    assert stone.suite["sim_node"]["duration"]["value"] == 7.0
    with pytest.raises(ConfigError, match="unknown base 'nowhere'.*stone_100mm"):
        resolve_base("nowhere")
