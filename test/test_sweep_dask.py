"""track-twin sweep on the real engine: a ``dask scheduler`` and two ``dask worker`` processes
started as a user would (TCP on loopback), one worker SIGKILLed while it runs a case; an embedded
LocalCluster; a serial run; a resume after the sweep command is interrupted and after it is killed.
Every run of the same sweep gives the same table (identical numbers: only where and how long a
case ran differ), and every case is finished exactly once per run.

Cases are tiny (0.05 s settling, 0.1 s driven, a short estimator warm-up) so that a test takes
seconds of simulation; most of its time is processes starting.
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from helpers.procs import Proc

pytestmark = pytest.mark.slow

DASK = str(Path(sys.executable).with_name("dask"))
SPEEDS = [1.0, 2.0, 3.0]
CTRL_C_ABLE = (sys.executable, "-c", "import os, signal, sys; signal.signal(signal.SIGINT, signal.SIG_DFL); "
               "os.execv(sys.argv[1], sys.argv[1:])")
"""Prefix of a command that must see Ctrl-C: a session started in the background runs with SIGINT
ignored, and Python (like the shell's nohup convention) keeps it ignored; the exec keeps the pid."""
WHERE_AND_HOW_LONG = {"wall_time", "worker", "host", "command", "bag"}
"""Columns that differ between two runs of the same case (the command names the sweep folder)."""


def _entry(value, unit="-"):
    return {"value": value, "unit": unit, "source": "assumed: a tiny test case"}


def tiny_sweep(folder: Path) -> Path:
    """Three cases: the sprocket speed swept on a short-settling, short-warm-up vehicle."""
    doc = {"sweep": {"name": _entry("tiny"), "base": _entry("shipped"), "duration": _entry(0.1, "s")},
           "fixed": {"suite.stress_node.monitored_links": _entry("13-14"),
                     "vehicle.simulation.settle_time": _entry(0.05, "s"),
                     "link.estimator.warmup_periods": _entry(1.0),
                     "link.estimator.warmup_decay": _entry(0.5)},
           "grid": {"vehicle.drive.sprocket_speed": {"values": SPEEDS, "unit": "rad/s",
                                                     "source": "assumed: a tiny test case"}}}
    path = folder / "tiny.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


def sweep_argv(sweep: Path, out: Path, *engine: str) -> list[str]:
    return ["-m", "track_twin.cli", "sweep", str(sweep), "--out", str(out), *engine]


def table(out: Path) -> list[dict]:
    """results.parquet without the columns that say where and how long."""
    import pyarrow.parquet as pq

    rows = pq.read_table(out / "results.parquet").to_pylist()
    return [{k: v for k, v in r.items() if k not in WHERE_AND_HOW_LONG} for r in rows]


def case_lines(log: str) -> list[int]:
    """The case index of every 'case N [...] ok/FAILED' progress line."""
    return sorted(int(line.split()[2]) for line in log.splitlines() if line.startswith("sweep: case "))


def scheduler_address(info: Path):
    """The address in a scheduler's ``--scheduler-file``, or None while it is missing or half
    written (the scheduler creates the file before it writes it: a loaded machine read it empty)."""
    try:
        return json.loads(info.read_text())["address"]
    except (OSError, ValueError, KeyError):
        return None


def wait_for(pred, timeout: float, what: str, procs: tuple[Proc, ...] = ()):
    deadline = time.monotonic() + timeout
    while True:
        got = pred()
        if got:
            return got
        for p in procs:
            if not p.alive():
                raise AssertionError(f"{' '.join(p.argv[1:4])} exited ({p.p.returncode}) while waiting for "
                                     f"{what}:\n{p.output()[-3000:]}")
        if time.monotonic() > deadline:
            raise AssertionError(f"timeout ({timeout} s) waiting for {what}\n" +
                                 "\n".join(p.output()[-2000:] for p in procs))
        time.sleep(0.05)


@pytest.fixture(scope="module")
def sweep_file(tmp_path_factory) -> Path:
    return tiny_sweep(tmp_path_factory.mktemp("sweepfile"))


@pytest.fixture(scope="module")
def serial_out(sweep_file, tmp_path_factory) -> Path:
    """The reference: the same sweep run in one process, one case after another, bags kept."""
    out = tmp_path_factory.mktemp("serial") / "out"
    r = subprocess.run([sys.executable, *sweep_argv(sweep_file, out, "--workers", "0", "--keep-bags")],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    return out


@pytest.fixture(scope="module")
def serial(serial_out) -> list[dict]:
    rows = table(serial_out)
    assert [r["status"] for r in rows] == ["ok"] * len(SPEEDS)
    assert all(r["von_mises_peak"] > 0 and r["amplification"] > 0 and r["pin_force_max"] > 0 for r in rows)
    assert [r["vehicle.drive.sprocket_speed"] for r in rows] == SPEEDS
    return rows


def test_rows_agree_with_their_bags(serial_out):
    """Each row's peak von Mises and amplification, recomputed from the case's kept bag (the
    LinkStress messages after the warm-up: dynamic, and the static analysis)."""
    import numpy as np
    import pyarrow.parquet as pq

    from track_core.contract import Topics
    from track_twin.bag import BagReader

    for row in pq.read_table(serial_out / "results.parquet").to_pylist():
        dyn, static, peak, warm = [], [], 0.0, set()
        with BagReader(row["bag"]) as bag:
            for _, t, m in bag.decoded([Topics.LINK_STRESS]):
                if m.warmup or t in warm:          # the static analysis of a warm-up instant too
                    warm.add(t)
                    continue
                n_points = len(set(np.asarray(m.element_id).tolist()))
                vm = np.asarray(m.von_mises).reshape(-1, n_points).max(axis=0)
                (static if m.quasi_static else dyn).append(vm)
                if not m.quasi_static:
                    peak = max(peak, float(np.max(m.von_mises_peak)))
        assert dyn and len(static) == len(dyn)
        assert row["von_mises_peak"] == peak
        assert row["amplification"] == pytest.approx(float(np.max(np.max(dyn, axis=0) / np.max(static, axis=0))),
                                                     rel=1e-12)


def _span_tensions_from_bag(bag: Path, vehicle_yaml: Path) -> dict[str, tuple[float, float]]:
    """(min, max) over the samples of each free span's mean pin tension, from the bag alone: the
    force on link n from link n+1 (world components of /track/joint_forces) turned into link n's
    frame (its theta in /track/body_states), averaged over the pins whose two links are both in
    the span (regions by :func:`track_twin.report.cycle.regions`)."""
    import numpy as np

    from track_core.contract import FIRST_LINK
    from track_sim import Vehicle
    from track_sim.derived import REGIONS
    from track_twin.report.cycle import regions
    from track_twin.report.data import read_bag

    veh = Vehicle.from_yaml(vehicle_yaml)
    data = read_bag(bag)
    nl = int(veh.cfg.chain.links)
    ten = np.stack([data.joint_force_on(FIRST_LINK + k, FIRST_LINK + (k + 1) % nl)[0] for k in range(nl)], axis=1)
    lab = regions(data, veh)
    both = lab == np.roll(lab, -1, axis=1)
    out = {}
    for span in ("upper", "lower"):
        m = both & (lab == REGIONS.index(span))
        means = [ten[i, m[i]].mean() for i in range(data.n) if m[i].any()]
        out[span] = (min(means), max(means))
    return out


def test_span_tensions_and_hot_spot_agree_with_their_bags(serial_out):
    """Each row's span tension min / max / range against the pin forces of the span's links
    read from its bag, and its hot spot against the bag's largest LinkStress von_mises_peak
    after the warm-up (the link and element of that entry)."""
    import numpy as np
    import pyarrow.parquet as pq

    from track_core.contract import Topics
    from track_twin.bag import BagReader

    for row in pq.read_table(serial_out / "results.parquet").to_pylist():
        ref = _span_tensions_from_bag(row["bag"], serial_out / "cases" / row["case_hash"] / "vehicle.yaml")
        for span, (lo, hi) in ref.items():
            assert row[f"span_tension_min.{span}"] == pytest.approx(lo, rel=1e-9, abs=1e-6)
            assert row[f"span_tension_max.{span}"] == pytest.approx(hi, rel=1e-9, abs=1e-6)
        assert row["span_tension_range"] == pytest.approx(max(hi - lo for lo, hi in ref.values()), rel=1e-9, abs=1e-6)
        assert ref["upper"][1] > 0 and row["span_tension_range"] > 0
        best = (-1.0, None, None)
        with BagReader(row["bag"]) as bag:
            for _, _, m in bag.decoded([Topics.LINK_STRESS]):
                if m.warmup or m.quasi_static:
                    continue
                k = int(np.argmax(m.von_mises_peak))
                if m.von_mises_peak[k] > best[0]:
                    best = (float(m.von_mises_peak[k]), int(m.link_id[k]), int(m.element_id[k]))
        assert (row["hot_spot_link"], row["hot_spot_element"]) == best[1:]
        assert row["hot_spot"].startswith(f"link {best[1]}, element {best[2]} (")
        assert row["hot_spot"].endswith(f": {best[0] / 1e6:.4g} MPa")


@pytest.fixture
def cluster(tmp_path):
    """A scheduler and two workers (no nanny: a killed worker stays dead) on 127.0.0.1, and a
    client of the test's own to watch them."""
    from distributed import Client

    info = tmp_path / "scheduler.json"
    procs = [Proc(DASK, "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                  "--scheduler-file", str(info))]
    try:
        address = wait_for(lambda: scheduler_address(info), 60, "the scheduler's address file", tuple(procs))
        procs += [Proc(DASK, "worker", address, "--name", f"w{i}", "--nthreads", "1", "--no-nanny",
                       "--no-dashboard", "--host", "127.0.0.1") for i in (1, 2)]
        with Client(address, timeout=30) as client:
            client.wait_for_workers(2, timeout=120)
            yield address, client, {"w1": procs[1], "w2": procs[2]}
    finally:
        for p in reversed(procs):
            p.stop(signal.SIGTERM)


def executing_case(client) -> tuple[str, str] | None:
    """(worker name, case key) of a sweep case some worker is executing right now, if any."""
    names = {a: w["name"] for a, w in client.scheduler_info()["workers"].items()}
    for addr, keys in client.call_stack().items():
        for key in keys:
            if str(key).startswith("sweep-case-"):
                return names.get(addr), str(key)
    return None


def test_worker_sigkilled_mid_sweep_every_case_once_and_the_serial_table(cluster, sweep_file, serial, tmp_path):
    address, client, workers = cluster
    out = tmp_path / "out"
    with Proc(*sweep_argv(sweep_file, out, "--scheduler", address)) as sweep:
        victim, key = wait_for(lambda: executing_case(client), 180, "a worker executing a case", (sweep,))
        victim_addr = next(a for a, w in client.scheduler_info()["workers"].items() if w["name"] == victim)
        os.kill(workers[victim].p.pid, signal.SIGKILL)
        rc = sweep.wait(timeout=300)
        log = sweep.output()
    assert rc == 0, log[-3000:]
    assert not workers[victim].alive()
    assert case_lines(log) == [0, 1, 2], log          # each case finished exactly once
    assert table(out) == serial
    import pyarrow.parquet as pq

    rows = {r["case_hash"]: r for r in pq.read_table(out / "results.parquet").to_pylist()}
    assert rows[key.removeprefix("sweep-case-")]["worker"] != victim_addr   # the killed case ran again elsewhere


def test_local_cluster_gives_the_serial_table(sweep_file, serial, tmp_path):
    out = tmp_path / "out"
    r = subprocess.run([sys.executable, *sweep_argv(sweep_file, out, "--workers", "2")], capture_output=True,
                       text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    assert "LocalCluster of 2 worker process(es)" in r.stderr
    assert case_lines(r.stderr) == [0, 1, 2]
    assert table(out) == serial
    assert (out / "report" / "sweep.md").is_file() and (out / "report" / "amplification.png").is_file()


def test_namespace_names_the_kept_bags_topics_and_changes_no_number(sweep_file, serial, tmp_path):
    from track_twin.bag import BagReader

    out = tmp_path / "out"
    r = subprocess.run([sys.executable, *sweep_argv(sweep_file, out, "--workers", "0", "--keep-bags",
                                                    "--namespace", "robot_a")], capture_output=True, text=True,
                       timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    assert table(out) == serial
    bags = sorted((out / "bags").iterdir())
    assert len(bags) == len(SPEEDS)
    for bag in bags:
        names = set(BagReader(bag).topics)
        assert "/robot_a/track/link_stress" in names and all(n.startswith("/robot_a/") for n in names), names


def _rows_on_disk(out: Path) -> dict[str, int]:
    return {f.name: f.stat().st_mtime_ns for f in (out / "rows").glob("*.parquet")}


def test_resume_after_ctrl_c_and_after_the_command_is_killed(sweep_file, serial, tmp_path):
    """Ctrl-C (on an embedded cluster) after the first row: exit 130, the row on disk. The sweep
    again resumes; SIGKILLed after its first row, the rows stay. A third run finishes the last
    case alone, and no finished row is written again."""
    out = tmp_path / "out"
    argv = sweep_argv(sweep_file, out, "--workers", "1")
    with Proc(*argv, prefix=CTRL_C_ABLE) as first:
        wait_for(lambda: len(_rows_on_disk(out)) >= 1, 300, "the first row", (first,))
        assert first.stop(signal.SIGINT, timeout=60) == 130
        assert "interrupted: 1 of 3 rows on disk" in first.output(), first.output()[-2000:]
    assert len(table(out)) == 1
    kept = _rows_on_disk(out)
    argv = sweep_argv(sweep_file, out, "--workers", "0")      # resumes on any engine: the rows are keyed by config
    with Proc(*argv) as second:
        wait_for(lambda: len(_rows_on_disk(out)) >= 2, 300, "the second row", (second,))
        os.killpg(second.p.pid, signal.SIGKILL)
        second.p.wait(timeout=30)
        assert "1 already finished, 2 to run" in second.output()
    done = _rows_on_disk(out)
    assert len(done) == 2 and all(done[k] == kept[k] for k in kept)
    r = subprocess.run([sys.executable, *argv], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    assert "2 already finished, 1 to run" in r.stderr and len(case_lines(r.stderr)) == 1
    assert all(_rows_on_disk(out)[k] == done[k] for k in done)
    assert table(out) == serial


@pytest.fixture
def two_hosts():
    """Two network namespaces joined by a veth pair (10.214.0.1 | 10.214.0.2); deleted after."""
    from helpers.procs import netns_available, two_namespaces

    why = netns_available()
    if why is not None:
        pytest.skip(f"the two-host sweep needs network namespaces: {why}")
    with contextlib.ExitStack() as stack:
        try:
            hosts = stack.enter_context(two_namespaces("tts", "10.214.0"))
        except RuntimeError as e:
            pytest.skip(f"could not set up the network namespaces: {e}")
        yield hosts


def test_two_hosts_scheduler_and_a_worker_here_a_worker_there(two_hosts, sweep_file, serial, tmp_path):
    """The scheduler, one worker and the sweep command in namespace A, the other worker in B: the
    cases reach B over the veth (TCP), and the table is the serial one."""
    a, b = (["ip", "netns", "exec", two_hosts[k]] for k in ("a", "b"))
    info = tmp_path / "scheduler.json"
    procs = [Proc(DASK, "scheduler", "--host", "10.214.0.1", "--port", "0", "--no-dashboard",
                  "--scheduler-file", str(info), prefix=a)]
    try:
        address = wait_for(lambda: scheduler_address(info), 60, "the scheduler's address file", tuple(procs))
        for prefix, host in ((a, "10.214.0.1"), (b, "10.214.0.2")):
            procs.append(Proc(DASK, "worker", address, "--nthreads", "1", "--no-nanny", "--no-dashboard",
                              "--host", host, prefix=prefix))
        for w in procs[1:]:
            wait_for(lambda w=w: "Registered to" in w.output(), 120, "the worker's registration", (w,))
        out = tmp_path / "out"
        r = subprocess.run([*a, sys.executable, *sweep_argv(sweep_file, out, "--scheduler", address)],
                           capture_output=True, text=True, timeout=600)
        assert r.returncode == 0, r.stderr[-3000:]
    finally:
        for p in reversed(procs):
            p.stop(signal.SIGTERM)
    import pyarrow.parquet as pq

    workers = {r["worker"].rsplit(":", 1)[0] for r in pq.read_table(out / "results.parquet").to_pylist()}
    assert workers == {"tcp://10.214.0.1", "tcp://10.214.0.2"}
    assert table(out) == serial
