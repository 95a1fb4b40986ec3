"""``track-twin report`` / ``track-twin fatigue`` on a real (short) bag from ``track-twin simulate``
(issue 6, must-be-true 1, 2 and 4):

* every figure is written and non-empty, and what the figure functions plotted equals the bag
  decoded independently (rosbags' AnyReader with the bag's own schemas, not our reader);
* the recomputed stresses reproduce the bag's /track/link_stress (the report's consistency check);
* numbers are computed: another damping ratio changes the static-vs-dynamic table, another S-N
  curve the fatigue table;
* bad input (missing file, not an MCAP file, missing topics, truncated bag, a link that never
  meets a roller) gives one line on stderr, exit 2, and leaves DIR untouched;
* a failure during the build leaves DIR untouched and no partial folder behind.

The bag covers 1 s after settling; links 16-28 are on the ground then, so the figures use link 22
(link 13 is on the sprocket the whole second: the paper's t = 3.6 s needs a longer bag).
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from helpers.bag_samples import sample
from rosbags.highlevel import AnyReader

from track_core.contract import LOWER_ROLLERS, UPPER_ROLLER
from track_fe import LinkModel
from track_twin import cli
from track_twin.bag import BagWriter, encode

pytestmark = [pytest.mark.slow, pytest.mark.timeout(600)]

LINK = 22
FIGURE_NUMBERS = ("2", "3", "4", "5", "6", "7", "9", "10", "11", "13", "15", "16", "17", "18", "19", "20", "21",
                  "22", "F1")


@pytest.fixture(scope="module")
def bag(tmp_path_factory) -> Path:
    from track_twin.simulate import simulate

    path = tmp_path_factory.mktemp("report") / "short"
    simulate(path, 1.0, progress=False)
    return path


@pytest.fixture(scope="module")
def built(bag, tmp_path_factory):
    from track_twin.report.build import build_report

    out = tmp_path_factory.mktemp("out") / "rep"
    summary = build_report(bag, out, link_id=LINK, progress=False, envelope=False, hot_spot=False)
    return out, summary


def _independent(bag: Path, topic: str) -> list:
    """(stamp s, message) of a topic, decoded by rosbags from the bag's embedded schemas."""
    out = []
    with AnyReader([bag]) as r:
        conns = [c for c in r.connections if c.topic == topic]
        for c, _, raw in r.messages(connections=conns):
            m = r.deserialize(raw, c.msgtype)
            out.append((m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec, m))
    return out


def test_every_figure_written_and_shown(built):
    out, summary = built
    md = (out / "report.md").read_text()
    numbers = [f.number for f in summary.figures]
    assert sorted(numbers) == sorted(FIGURE_NUMBERS)
    for f in summary.figures:
        p = out / f.file
        assert p.is_file() and p.stat().st_size > 15_000, f.file
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert f"]({f.file})" in md and f"*Fig. {f.number} (" in md
        assert f.data and all(np.size(v) > 0 for v in f.data.values()), f.number
    for section in ("Model", "Static vs dynamic", "Separate effects", "stated results", "Discussion", "Fatigue"):
        assert section in md
    assert not list(out.parent.glob(".rep.*"))                         # no partial / old folder left


def test_plotted_data_are_the_bags(built, bag):
    """Figs. 2, 4, 7, 10, 17 and 19 against an independent decode of the bag."""
    _, summary = built
    fig = {f.number: f for f in summary.figures}
    bodies = _independent(bag, "/track/body_states")
    t = np.array([s for s, _ in bodies])
    row = list(bodies[0][1].body_id).index(LINK)
    x = np.array([m.x[row] for _, m in bodies])
    y = np.array([m.y[row] for _, m in bodies])
    th = np.array([m.theta[row] for _, m in bodies])
    np.testing.assert_array_equal(fig["2"].data["t"], t)
    np.testing.assert_array_equal(fig["2"].data["dx"], x - x[0])
    np.testing.assert_array_equal(fig["2"].data["dy"], y - y[0])
    np.testing.assert_array_equal(fig["7"].data["omega"], np.array([m.omega[row] for _, m in bodies]))
    # joint force on LINK from LINK - 1: JointForces holds (LINK - 1, LINK), the force on LINK - 1
    joints = _independent(bag, "/track/joint_forces")
    k = [i for i, (a, b) in enumerate(zip(joints[0][1].body_i, joints[0][1].body_j)) if (a, b) == (LINK - 1, LINK)][0]
    fx = -np.array([m.fx[k] for _, m in joints])
    fy = -np.array([m.fy[k] for _, m in joints])
    np.testing.assert_allclose(fig["4"].data["fx"], np.cos(th) * fx + np.sin(th) * fy, rtol=0, atol=1e-9)
    np.testing.assert_allclose(fig["4"].data["fy"], -np.sin(th) * fx + np.cos(th) * fy, rtol=0, atol=1e-9)
    contacts = _independent(bag, "/track/contacts")
    roller = np.array([m.normal_force[(m.link_id == LINK) & (m.partner_id >= 5) & (m.partner_id <= 12)].sum()
                       for _, m in contacts])
    np.testing.assert_allclose(fig["10"].data["roller"], roller, rtol=1e-12, atol=0)
    assert roller.max() > 1e3
    stress = _independent(bag, "/track/link_stress")
    e = list(zip(stress[0][1].link_id, stress[0][1].element_id)).index((LINK, 779))
    for num, comps in (("17", ("sxx", "syy", "szz")), ("19", ("s1", "s3"))):
        for c in comps:
            np.testing.assert_array_equal(fig[num].data[c], np.array([getattr(m, c)[e] for _, m in stress]))


def test_unmonitored_link_falls_back_to_recomputed(built, monkeypatch):
    """A link missing from the bag's /track/link_stress is drawn from the recomputed stresses,
    which for this bag equal the bag's."""
    from track_twin.report import figures
    from track_twin.report.data import ReportInputError

    _, summary = built
    ctx = summary.context
    bag_cols, src = figures._stress(ctx)
    assert "the bag" in src

    def missing(link, element):
        raise ReportInputError(f"no entry for link {link}, element {element}")

    monkeypatch.setattr(ctx.data, "stress_at", missing)
    ours, src2 = figures._stress(ctx)
    assert "recomputed" in src2
    for k in ("sxx", "syy", "szx", "von_mises", "s1", "s3", "tau_max"):
        np.testing.assert_allclose(ours[k], bag_cols[k], rtol=0, atol=1e-6)


def test_static_analysis_at_the_instant_is_an_independent_one(built):
    """The static-vs-dynamic table's instant: the largest roller force on the link, and its
    static stresses equal a fresh estimator's static analysis of that sample alone."""
    from track_fe import StressEstimator

    _, summary = built
    ctx = summary.context
    inst, data = ctx.rec.instant, ctx.data
    roller = data.contact_sum(LINK, range(5, 13))
    assert inst.index == int(np.argmax(roller)) and inst.roller_force == roller.max()
    est = StressEstimator(ctx.cfg.link, links=[LINK], dt=data.sample_dt, gravity=9.81, step_dt=4e-4)
    b, c, j, step = data.sample(inst.index)
    st = est.static(b, c, j, step)
    ours = np.stack([st[k] for k in ("sxx", "syy", "szz", "sxy", "syz", "szx")], axis=-1)
    np.testing.assert_allclose(inst.static, ours, rtol=1e-12, atol=1e-3)
    np.testing.assert_allclose(ctx.rec.link_static[inst.index], ours, rtol=1e-12, atol=1e-3)


def test_recomputed_stresses_reproduce_the_bag(built):
    _, summary = built
    cons = summary.timings["consistency"]
    assert cons["entries"] == 126 and cons["samples"] == summary.context.data.n
    assert cons["rel"] < 1e-9 and cons["rel_vm"] < 1e-9
    assert "They agree" in (built[0] / "report.md").read_text()


def _table_rows(md: str, first_cell: str) -> list[str]:
    return [ln for ln in md.splitlines() if ln.startswith(f"| {first_cell}")]


def _config_copy(repo: Path, dest: Path, edit) -> Path:
    dest.mkdir(parents=True, exist_ok=True)
    shutil.copy(repo / "config" / "vehicle.yaml", dest / "vehicle.yaml")
    data = yaml.safe_load((repo / "config" / "link_fe.yaml").read_text())
    edit(data)
    (dest / "link_fe.yaml").write_text(yaml.safe_dump(data, sort_keys=False))
    return dest / "link_fe.yaml"


def test_retained_modes_change_the_static_dynamic_table(built, bag, repo, tmp_path):
    """Must-be-true 2: 12 retained modes instead of the shipped 40 change the truncation columns of the
    static-vs-dynamic table (fewer modes recover less of the static stress) and nothing that does
    not depend on them (the exact static analysis). The consistency check still holds only up to
    the tiny dynamic part the dropped modes carried; the report says which configs were used."""
    from track_twin.report.build import build_report

    def edit(d):
        d["modal"]["n_modes"]["value"] = 12

    link = _config_copy(repo, tmp_path / "cfg", edit)
    out = tmp_path / "rep"
    build_report(bag, out, link=link, vehicle=tmp_path / "cfg" / "vehicle.yaml", link_id=LINK, progress=False,
                 envelope=False, hot_spot=False)
    md0, md1 = (built[0] / "report.md").read_text(), (out / "report.md").read_text()
    row0, row1 = _table_rows(md0, "779 (rail_top_mid)"), _table_rows(md1, "779 (rail_top_mid)")
    assert len(row0) == len(row1) == 1 and row0 != row1
    c0 = [float(c) for c in row0[0].split("|")[2:-1]]
    c1 = [float(c) for c in row1[0].split("|")[2:-1]]
    assert c1[0] == c0[0]                               # exact static analysis: all modes, unchanged
    # the truncated sums change with the mode count (not monotonically: signed modal projections;
    # on this bag 12 modes recover 6.2 % of the rail-top static stress, 40 recover 3.3 %) and each
    # recovered fraction is its column over the exact static
    assert c1[4] != c0[4]
    for c in (c0, c1):
        assert abs(c[6] - 100 * c[4] / c[0]) < 0.06
    n0 = LinkModel.from_yaml(repo / "config" / "link_fe.yaml").n_modes
    assert "static, 12 modes only" in md1 and f"static, {n0} modes only" in md0
    assert str(link) in md1 and "| retained elastic modes | 6 shown | 12 |" in md1


def test_sn_curve_changes_the_fatigue_table(bag, repo, tmp_path, capsys):
    """Must-be-true 2: a lower detail category (40 MPa) makes ranges damaging that the default
    (160 MPa) leaves below its cut-off; the printed table changes and follows the curve."""
    assert cli.main(["fatigue", str(bag)]) == 0
    base = capsys.readouterr().out

    def edit(d):
        d["fatigue"]["reference_range"]["value"] = 4.0e7

    link = _config_copy(repo, tmp_path / "cfg", edit)
    vehicle = tmp_path / "cfg" / "vehicle.yaml"
    assert cli.main(["fatigue", str(bag), "--link", str(link), "--vehicle", str(vehicle)]) == 0
    low = capsys.readouterr().out
    assert "ds_C 160.0 MPa" in base and "ds_C 40.0 MPa" in low
    assert "EXTRAPOLATED" in base                                   # 1 s is a fraction of a revolution
    rows0 = [ln.split() for ln in base.splitlines() if re.match(r"^\d\d\s", ln)]
    rows1 = [ln.split() for ln in low.splitlines() if re.match(r"^\d\d\s", ln)]
    assert len(rows0) == len(rows1) == 42
    d0 = np.array([float(r[6]) for r in rows0])                  # damage/rev column
    d1 = np.array([float(r[6]) for r in rows1])
    assert np.all(d1 >= d0) and np.any(d1 > 0) and not np.array_equal(d0, d1)


def _bad_cases(bag: Path, tmp: Path) -> dict[str, tuple[Path, str]]:
    """name -> (bag path, text the one-line error must contain)."""
    trunc = tmp / "trunc"
    trunc.mkdir()
    src = next(bag.glob("*.mcap"))
    data = src.read_bytes()
    (trunc / "trunc_0.mcap").write_bytes(data[: len(data) // 2])
    text = tmp / "notmcap"
    text.mkdir()
    (text / "x_0.mcap").write_text("this is not an MCAP file\n")
    clock = tmp / "clockonly"
    with BagWriter(clock) as w:
        w.add_topic("/clock", "rosgraph_msgs/msg/Clock")
        for step in range(10):
            w.write("/clock", encode(sample("/clock", step)), 1_700_000_000_000_000_000 + step * 1_000_000)
    return {"missing file": (tmp / "no-such-bag", "no-such-bag"),
            "not an mcap": (text, "x_0.mcap"),
            "missing topics": (clock, "not in the bag: /track/body_states"),
            "truncated": (trunc, "file ends inside a record")}


def test_bad_input_one_line_exit_2_dir_untouched(bag, tmp_path, capsys):
    out = tmp_path / "keep"
    out.mkdir()
    (out / "marker.txt").write_text("previous report")
    for name, (path, needle) in _bad_cases(bag, tmp_path).items():
        for argv in (["report", str(path), "--out", str(out), "--quiet"], ["fatigue", str(path)]):
            code = cli.main(argv)
            err = capsys.readouterr().err
            assert code == 2, (name, argv[0], err)
            lines = err.strip().splitlines()
            assert len(lines) == 1 and needle in lines[0], (name, err)
            assert "Traceback" not in err
            assert sorted(p.name for p in out.iterdir()) == ["marker.txt"], name
            assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".keep.")] == [], name
    # a good bag, but link 13 (asked for) never meets a roller in its first second: named, exit 2
    assert cli.main(["report", str(bag), "--out", str(out), "--link-id", "13", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "link 13 never touches a roller" in err
    assert sorted(p.name for p in out.iterdir()) == ["marker.txt"]


def test_bad_input_from_the_real_entry_point(tmp_path):
    """The installed command line: exit code 2, one line, no traceback."""
    out = tmp_path / "rep"
    r = subprocess.run([sys.executable, "-m", "track_twin.cli", "report", str(tmp_path / "nothing"), "--out",
                        str(out)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2
    assert len(r.stderr.strip().splitlines()) == 1 and "nothing" in r.stderr and "Traceback" not in r.stderr
    assert not out.exists()


def test_failure_mid_build_leaves_dir_untouched(bag, tmp_path, monkeypatch):
    from track_twin.report import build, figures_mesh

    out = tmp_path / "rep"
    out.mkdir()
    (out / "marker.txt").write_text("previous")

    def boom(ctx):
        (ctx.out / "half.png").write_bytes(b"x")
        raise RuntimeError("disk full (simulated)")

    monkeypatch.setattr(build, "MESH_FIGURES", (figures_mesh.fig13_modes, boom))
    with pytest.raises(RuntimeError, match="simulated"):
        build.build_report(bag, out, link_id=LINK, progress=False, envelope=False, hot_spot=False)
    assert sorted(p.name for p in out.iterdir()) == ["marker.txt"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rep"]


def test_existing_dir_replaced_when_complete(built, bag, tmp_path, capsys):
    out = tmp_path / "rep"
    out.mkdir()
    (out / "marker.txt").write_text("previous")
    assert cli.main(["report", str(bag), "--out", str(out), "--link-id", str(LINK), "--quiet", "--no-envelope",
                     "--no-hot-spot"]) == 0
    line = capsys.readouterr().out.strip()
    assert line.startswith(f"report: {out / 'report.md'}") and len(line.splitlines()) == 1
    names = {p.name for p in out.iterdir()}
    assert "marker.txt" not in names and "report.md" in names
    assert names == {p.name for p in built[0].iterdir()}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rep"]


def test_report_on_any_bag_most_loaded_link_envelope_and_hot_spot(bag, tmp_path, capsys):
    """Issue 14 point 5: with no --link-id, a bag in which link 13 never meets a roller is reported
    on its most loaded link (the largest roller force of any link, found here independently from
    /track/contacts decoded by rosbags) and says so; the envelope section's per-step pass
    reproduces the bag's own /track/link_stress, and the hot-spot section lists every link."""
    peak: dict[int, float] = {}
    for _, msg in _independent(bag, "/track/contacts"):
        f: dict[int, float] = {}
        for link, partner, fn in zip(msg.link_id, msg.partner_id, msg.normal_force):
            if partner in (*LOWER_ROLLERS, UPPER_ROLLER):
                f[int(link)] = f.get(int(link), 0.0) + float(fn)
        for k, v in f.items():
            peak[k] = max(peak.get(k, 0.0), v)
    assert 13 not in peak
    most = max(peak, key=peak.get)
    out = tmp_path / "any"
    assert cli.main(["report", str(bag), "--out", str(out), "--quiet", "--scenario", "flat-1s"]) == 0
    md = (out / "report.md").read_text()
    assert f"use link {most}, the most loaded" in md and f"## Link {most} through the loop" in md
    assert "## What this bag holds, and what is left out" in md
    m = re.search(r"reproduces the bag's own /track/link_stress to ([0-9.e+-]+) of its largest", md)
    assert m and float(m.group(1)) < 1e-6
    rows = _table_rows(md, "flat-1s")
    assert len([r for r in rows if "| free-free |" in r or "| supported |" in r]) == 6
    assert "### Answer" in md and "### The paper's numerical choices (artefact table)" in md
    hot = [ln for ln in md.splitlines() if re.match(r"^\| flat-1s \| \d\d \|", ln)]
    assert len(hot) == 42 and all("element " in ln for ln in hot)


def test_fatigue_hot_spot_and_duty_cycle_cli(bag, tmp_path, capsys):
    """``track-twin fatigue NAME=BAG --duty FILE``: a per-link hot-spot table (damage per hour and
    per km) and the duty cycle's life per link (here one scenario: life = 1 / its damage rate);
    a duty cycle naming a scenario without a bag fails in one line before any work."""
    duty = tmp_path / "duty.yaml"
    duty.write_text("fractions:\n  flat: {value: 0.4, unit: '-', source: 'assumed: test'}\n"
                    "  stone: {value: 0.6, unit: '-', source: 'assumed: test'}\n")
    assert cli.main(["fatigue", f"flat={bag}", "--duty", str(duty), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "fractions.stone: no bag given" in err[0]
    duty.write_text("fractions:\n  flat: {value: 1.0, unit: '-', source: 'assumed: test'}\n")
    assert cli.main(["fatigue", f"flat={bag}", "--duty", str(duty), "--quiet"]) == 0
    out = capsys.readouterr().out
    scen = [ln.split("|")[1:-1] for ln in out.splitlines() if ln.startswith("| flat | ")]
    mix = [ln.split("|")[1:-1] for ln in out.splitlines() if re.match(r"^\| \d\d \| ", ln)]
    assert len(scen) == len(mix) == 42
    for s, m in zip(scen, mix):
        rate = float(s[6])                                                # per hour, no cut-off
        assert s[5].strip() == m[4].strip() and float(m[5]) == pytest.approx(rate, rel=1e-2)
        assert rate > 0 and float(m[7]) == pytest.approx(1 / rate, rel=2e-2)


def test_envelope_over_scenarios_cli(bag, tmp_path, capsys):
    """``track-twin envelope NAME=BAG ...``: one row per (scenario, pair, point); the same bag under
    two names gives the same numbers, and the stated answer covers both scenarios; a stated
    condition (--given) is shown with its scenario."""
    out = tmp_path / "env.md"
    assert cli.main(["envelope", f"a={bag}", f"b={bag}", "--out", str(out), "--quiet", "--given",
                     "b:stone radius=50 mm"]) == 0
    md = out.read_text()
    assert [r for r in _table_rows(md, "b") if r.rstrip().endswith("| stone radius 50 mm |")]
    rows = {n: [r.split("|")[2:] for r in _table_rows(md, n) if "| free-free |" in r or "| supported |" in r]
            for n in ("a", "b")}
    assert len(rows["a"]) == 6 and rows["a"] == rows["b"]
    assert "of the 2 scenario(s)" in md or "in 2 of 2 scenario(s)" in md
    # the ground's force on a link: at least the largest at the published instants (ContactForces
    # decoded by rosbags; the pass sees every step between them too), and not far above it
    cond = [r.split("|")[1:-1] for r in _table_rows(md, "a") if "| the whole run |" in r][0]
    peak_ground, ramp_ms = float(cond[8]), float(cond[9])
    published = 0.0
    for _, m in _independent(bag, "/track/contacts"):
        g = np.asarray(m.partner_id) == 1
        per_link: dict[int, float] = {}
        for link, f in zip(np.asarray(m.link_id)[g], np.hypot(np.asarray(m.fx)[g], np.asarray(m.fy)[g])):
            per_link[int(link)] = per_link.get(int(link), 0.0) + float(f)
        published = max(published, *per_link.values(), 0.0)
    assert published / 1e3 - 0.05 <= peak_ground <= 1.1 * published / 1e3 and 0.0 < ramp_ms < float("inf")
    assert "fastest ground-load ramps" in md
    assert cli.main(["envelope", str(tmp_path / "nothing"), "--quiet"]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


def test_envelope_window_reports_a_phase(bag, tmp_path, capsys):
    """``--window NAME:T0-T1``: that scenario's peaks come from the window's instants only. A
    window around the whole run's peak gives the same peak; a window that leaves it out gives
    each pair and point a peak no larger and inside the window, and at least one smaller; the
    conditions table says what was analysed. A window with no step after the warm-up, or one
    that does not parse, fails in one line (exit 2)."""
    def peaks(md, name):
        rows = [r.split("|")[1:-1] for r in _table_rows(md, name) if "| free-free |" in r or "| supported |" in r]
        return [(r[1].strip(), r[2].strip(), float(r[3]), float(r[5])) for r in rows]

    out = tmp_path / "env.md"
    assert cli.main(["envelope", f"all={bag}", "--out", str(out), "--quiet"]) == 0
    md = out.read_text()
    assert [r for r in _table_rows(md, "all") if "| the whole run |" in r]
    whole = peaks(md, "all")
    tp = whole[0][3]
    t_end = _independent(bag, "/track/body_states")[-1][0]
    later = tp + 0.5 * (t_end - tp) < t_end - 0.05          # room after the peak for a window: else before it
    lo, hi = (tp + 0.02, 100.0) if later else (0.0, tp - 0.02)
    on_w = f"{tp - 0.01:.4f}-{tp + 0.01:.4f}"
    assert cli.main(["envelope", f"on={bag}", f"off={bag}", "--out", str(out), "--quiet", "--window",
                     f"on:{on_w}", "--window", f"off:{lo:.4f}-{hi:.4f}"]) == 0
    md = out.read_text()
    assert [r for r in _table_rows(md, "on") if f"| t {float(on_w.split('-')[0]):g}-" in r]
    on, off = peaks(md, "on"), peaks(md, "off")
    assert on[0] == whole[0]
    for w, o in zip(whole, off):
        assert o[:2] == w[:2] and o[2] <= w[2] and lo - 1e-9 <= o[3] <= hi + 1e-9
    assert off[0][2] < whole[0][2]
    capsys.readouterr()
    for window in ("on:50-60", "on:0.5", "nobody:0-1", "on:2-1"):
        assert cli.main(["envelope", f"on={bag}", "--quiet", "--window", window]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "window" in err[0]


def test_span_tensions_are_the_bags_pin_forces(built, bag):
    """The track-tension section against the pin forces decoded by rosbags: the world force on
    link n from link n+1 turned into link n's axis, averaged over the pins with both links in a
    region (the regions as the report finds them)."""
    from track_core.paths import default_config
    from track_sim import Vehicle
    from track_twin.report.cycle import regions
    from track_twin.report.data import read_bag
    from track_twin.report.tension import span_tension_histories

    md = (built[0] / "report.md").read_text()
    assert "## Track tension" in md and "| upper |" in md
    data, veh = read_bag(bag), Vehicle.from_yaml(default_config("vehicle.yaml"))
    reg = regions(data, veh)
    hist = span_tension_histories(data, reg)
    joints, bodies = _independent(bag, "/track/joint_forces"), _independent(bag, "/track/body_states")
    checked = 0
    for i in range(0, data.n, 25):
        jm, bm = joints[i][1], bodies[i][1]
        theta = dict(zip(bm.body_id, bm.theta))
        pins = sorted((int(a), fx, fy) for a, b, fx, fy in zip(jm.body_i, jm.body_j, jm.fx, jm.fy)
                      if a >= 13 and b >= 13)
        ten = np.array([fx * np.cos(theta[a]) + fy * np.sin(theta[a]) for a, fx, fy in pins])
        lab = reg[i]
        both = lab == np.roll(lab, -1)
        for r, name in enumerate(("sprocket", "upper", "idler", "ground", "lower")):
            m = both & (lab == r)
            if m.any():
                assert hist[name][i] == pytest.approx(ten[m].mean(), rel=1e-9, abs=1e-6), (i, name)
                checked += 1
    assert checked > 10 and np.nanmin(hist["upper"]) > 0
