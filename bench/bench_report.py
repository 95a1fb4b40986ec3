"""Benchmarks and one study of the report (issue 6), printed as tables.

    .venv/bin/python bench/bench_report.py [--bag BAG] [--keep DIR] [--sampling-study]

* **Report build time** on a bag of one full track revolution (issue 6, must-be-true 1: < 2 min):
  simulates one (``track-twin simulate --duration 8``, link 13's full cycle) unless ``--bag`` is
  given, then builds the report ``--repeat`` times and prints every stage's wall time.
* ``--sampling-study``: is the report's "static = dynamic" finding an artefact of the bag's
  sampling? Runs the simulator for the same 8 s and the estimator for link 13 at the full
  integration rate (every step, 2.5 kHz), at 500 Hz and at the suite's publish rate, 250 Hz
  (every 5th and 10th step), and
  prints, for the monitored points of link 13, the peak dynamic and static von Mises over the run
  and the largest |dynamic - static| relative to the peak at each rate.
"""

from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))


def make_bag(path: Path, duration: float) -> float:
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "track_twin.cli", "simulate", "--duration", str(duration), "--out", str(path),
                    "--params", str(REPO / "config" / "suite.yaml"), "--quiet"], check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - t0


def bench_build(bag: Path, out: Path, repeat: int) -> None:
    from track_twin.report.build import build_report

    walls = []
    summary = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        summary = build_report(bag, out, progress=False)
        walls.append(time.perf_counter() - t0)
    assert summary is not None
    print(f"\nreport build from {bag} ({summary.context.data.n} samples, {summary.context.data.t[-1]:.2f} s): "
          f"best {min(walls):.1f} s, all {', '.join(f'{w:.1f}' for w in walls)} s (target < 120 s)")
    print(f"  {'stage':32s} {'wall s':>8s}")
    for k, v in summary.timings["stages"].items():
        print(f"  {k:32s} {v:8.2f}")
    print(f"  {'(total in build_report)':32s} {walls[-1]:8.2f}")
    print("  " + summary.line())


def sampling_study(duration: float) -> None:
    from track_fe import LinkModel, StressEstimator
    from track_fe.stress import von_mises
    from track_sim import Simulator, Vehicle

    veh = Vehicle.from_yaml(REPO / "config" / "vehicle.yaml")
    link = LinkModel.from_yaml(REPO / "config" / "link_fe.yaml")
    sim = Simulator(veh)
    g = float(veh.cfg.simulation.gravity)
    strides = (1, 5, 10)
    est = {s: StressEstimator(link, links=[13], dt=s * sim.dt, gravity=g, step_dt=sim.dt) for s in strides}
    out = {s: {"dyn": [], "st": [], "warm": []} for s in strides}
    sim.settle()
    t0 = time.perf_counter()
    for snap in sim.run(duration=duration, every=1):
        for s in strides:
            if snap.step % s:
                continue
            c = est[s].update(snap.bodies, snap.contacts, snap.joints, snap.step)
            st = est[s].static(snap.bodies, snap.contacts, snap.joints, snap.step)
            out[s]["dyn"].append(np.stack([c[k] for k in ("sxx", "syy", "szz", "sxy", "syz", "szx")], -1))
            out[s]["st"].append(np.stack([st[k] for k in ("sxx", "syy", "szz", "sxy", "syz", "szx")], -1))
            out[s]["warm"].append(c["warmup"])
    wall = time.perf_counter() - t0
    print(f"\nsampling study: link 13 over {duration:.1f} s, simulator dt {sim.dt:g} s ({wall:.1f} s wall)")
    print(f"  {'rate':>9s} {'point':22s} {'peak dyn MPa':>13s} {'peak st MPa':>12s} {'max|dyn-st|/peak':>17s}")
    for s in strides:
        keep = ~np.array(out[s]["warm"])
        dyn = von_mises(np.array(out[s]["dyn"]))[keep]
        st = von_mises(np.array(out[s]["st"]))[keep]
        for k, name in enumerate(link.monitored_names):
            pk = dyn[:, k].max()
            print(f"  {1 / (s * sim.dt):7.0f}Hz {name:22s} {pk / 1e6:13.3f} {st[:, k].max() / 1e6:12.3f} "
                  f"{np.max(np.abs(dyn[:, k] - st[:, k])) / pk:17.2e}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bag", type=Path, default=None, help="a one-revolution bag (default: simulate one)")
    ap.add_argument("--duration", type=float, default=8.0, help="simulated seconds of the bag made (default 8)")
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--keep", type=Path, default=None, help="write the report here (default: a temp folder)")
    ap.add_argument("--sampling-study", action="store_true")
    args = ap.parse_args(argv)
    print(f"machine: {platform.node()}, {os.cpu_count()} cores, Python {platform.python_version()}")
    with tempfile.TemporaryDirectory() as tmp:
        bag = args.bag
        if bag is None:
            bag = Path(tmp) / "rev"
            print(f"simulating {args.duration:g} s into {bag}: {make_bag(bag, args.duration):.1f} s wall")
        bench_build(bag, args.keep or Path(tmp) / "report", args.repeat)
    if args.sampling_study:
        sampling_study(args.duration)
    return 0


if __name__ == "__main__":
    sys.exit(main())
