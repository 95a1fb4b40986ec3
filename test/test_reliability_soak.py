"""Issue 8, point 7 (CI version): the soak benchmark for ~86 s of wall time (bench/bench_soak.py; the
10 minute run at real time is the benchmark itself).

``track-twin up --duration 30 --real-time-factor 0.35 --record`` paced at 0.35 of real time with all 42
links, watched from this process (see bench/bench_soak.py for how each figure is measured). Asserted:

* the run completes (exit 0) and the bag is finalised;
* zero lost messages on the reliable topics: every instant the simulation published is in the bag
  once on /clock, the three state topics and /joint_states, and has its /track/link_stress;
* no backlog growth: the bench's ``backlog_flat`` verdict (second half of the run against the
  first, start-up window left out: p50 within +50 % + 1 ms, p99 within 2x + 5 ms, pending peak
  within 2x + 10; the last window's p50 under 50 ms; a stress node slower than its input
  would let the latency climb by seconds within a minute);
* resident memory growth < 5 % for every process from t = 20 s (the 10 minute benchmark: after
  the first minute; DDS history and receive pools grow while the first bursts are absorbed, then
  stay) to the end.

The table is printed (``pytest -s`` shows it).
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from track_twin.suite_config import publish_sampling

pytestmark = [pytest.mark.dds, pytest.mark.slow, pytest.mark.serial]  # alone: it measures backlog and memory

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "bench"))

DURATION, WINDOW, MEMORY_REF = 30.0, 10.0, 20.0
# ~86 s of wall time; a test checks loss and backlog, the benchmark measures speed at 1. At 0.5 the
# suite used 1.77 of the 2 cores (sim 0.65, stress 0.58, recorder 0.54; 2026-12-17), so the backlog
# check measured the machine's spare capacity (a fresh clone, load average 3.7: p50 108 -> 178 ms,
# failed; the same commit alone: 24 -> 36 ms, passed); at 0.35 it runs below saturation and still
# sees a stress node slower than its input (its latency would climb by seconds within the run)
RTF = 0.35
RATE, _ = publish_sampling()


@pytest.fixture(scope="module")
def soak(tmp_path_factory):
    from bench_soak import run_soak

    return run_soak(DURATION, WINDOW, workdir=tmp_path_factory.mktemp("soak"), memory_ref=MEMORY_REF, rtf=RTF)


def test_soak_completes_and_bag_is_finalised(soak):
    assert soak["verdict"]["run_completed"], soak["launcher_tail"]
    assert soak["verdict"]["bag_finalised"], soak["bag"]
    assert soak["published"] == DURATION * RATE


def test_soak_loses_no_message_on_reliable_topics(soak):
    assert soak["verdict"]["zero_loss"], (soak["lost"], soak["duplicates"])
    assert soak["live_seen_stresses"] == soak["published"]


def test_soak_backlog_does_not_grow(soak):
    assert soak["verdict"]["backlog_flat"], (soak["trend"], [(w["p50_ms"], w["p99_ms"], w["pending_max"])
                                                             for w in soak["windows"]], soak["loadavg_mean"])


def test_soak_memory_growth_below_5_percent(soak):
    assert soak["verdict"]["memory_growth_below_5pct"], soak["memory_growth"]
