"""Prototype (offline, not the product's path yet): sub-step only the steps that change the contact set.

    .venv/bin/python bench/bench_onset_substep.py [--dt 4e-4] [--substeps 1,8] [--modes 20,40,80]
        [--law hunt_crossley|linear] [--kink N,...] [--duration S] [--json OUT]

``bench_convergence.py --sampling --events`` showed that the dynamic correction D depends on dt
through what the modal filters see between their samples (a fine simulation's loads fed every 8th
step give a coarse simulation's D), and that the two fine steps around each change of the contact
set carry most of what is missing. This bench tests the method that follows, with the simulation
itself at the coarse dt: each step is integrated at ``--dt``; a step after which the set of contact
pairs (link, partner, with multiplicity) differs from the step before is thrown away and
integrated again as K sub-steps of dt / K from the saved state (the trajectory goes on from the
sub-stepped result). Every step's loads, and the K sub-steps' where a step was redone, feed one
StressEstimator per retained-mode count (exact recursion over each interval, the forcing linear in
it). Printed: D per monitored point (max over one revolution and all links of
|vM(sigma) - vM(H^T f)|) against the study's finest (docs/convergence.json), the number of redone
steps and the integration steps the simulation took in all against a uniform dt / K run. K = 1 is
the plain coarse run. ``--kink N`` also redoes a step where any link's contact-force sum or front
pin force leaves the straight line through the two instants before by more than N newtons (a kink
the linear forcing between steps would round off: friction reversals, seat-to-flank transitions,
which do not change the set of pairs).
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "bench"))

from bench_convergence import SAMPLE, configs, contact_codes, link_model, pick  # noqa: E402

from track_fe import LinkModel, StressEstimator  # noqa: E402
from track_sim import Simulator, Vehicle  # noqa: E402
from track_sim import dynamics as dyn  # noqa: E402
from track_sim.system import step_record  # noqa: E402


def _link_forces(loads: dict, i: int) -> np.ndarray:
    """Per link (body id), the contact force sum and the front pin force (x, y) of step i."""
    n = np.asarray(loads["link_id"]).size
    end = np.asarray(loads["contact_end"], dtype=np.int64)
    a = 0 if i == 0 else int(end[i - 1])
    ids = np.asarray(loads["contact_link_id"], dtype=np.int64)[a:end[i]]
    out = np.zeros((4, 64))
    out[0] = np.bincount(ids, weights=np.asarray(loads["fx"])[a:end[i]], minlength=64)[:64]
    out[1] = np.bincount(ids, weights=np.asarray(loads["fy"])[a:end[i]], minlength=64)[:64]
    lid = np.asarray(loads["link_id"], dtype=np.int64)
    out[2, lid] = np.asarray(loads["pin_fx"]).reshape(-1, n)[i]
    out[3, lid] = np.asarray(loads["pin_fy"]).reshape(-1, n)[i]
    return out


def run(vehicle: Path, dt: float, k: int, links: dict[int, LinkModel], duration: float | None,
        kink: float | None = None) -> dict:
    veh = Vehicle.from_yaml(vehicle)
    sim = Simulator(veh, dt=dt)
    sim.settle()
    s = sim.system
    g = veh.cfg.simulation.gravity
    ests = {m: StressEstimator(lk, dt=SAMPLE, step_dt=dt / k, gravity=g) for m, lk in links.items()}
    n_mon = len(links[min(links)].monitored_elements)
    best = {m: np.zeros(n_mon) for m in links}
    rec1, reck = step_record(veh.model, 1), step_record(veh.model, k)
    nsteps = int(round((duration or veh.revolution_time) / dt))
    prev, redone, t_wall = None, 0, time.perf_counter()
    hist: list[np.ndarray] = []  # the link forces of the last two (coarse) instants

    def feed(loads: dict, i: int, fine_step: int) -> None:
        one = pick(loads, np.array([i]), dt / k)
        for m, est in ests.items():
            est.update_block(one, fine_step)
            best[m] = np.maximum(best[m], est.dynamic_correction[0].max(axis=0))

    for _ in range(nsteps):
        saved, step0, t0 = s.state_copy(), int(s.ints[dyn.I_STEP]), float(s.flts[dyn.F_T])
        rec1.count[0] = 0
        s.advance(1, rec1)
        loads = sim._loads(rec1)
        codes = contact_codes(loads, 0)
        change = prev is not None and (codes.size != prev.size or (codes != prev).any())
        if kink is not None and len(hist) == 2:  # the step's forces against the line through the last two
            change = change or float(np.abs(_link_forces(loads, 0) - 2 * hist[1] + hist[0]).max()) > kink
        if k > 1 and change:
            s.restore(saved)
            s.flts[dyn.F_DT] = dt / k
            reck.count[0] = 0
            s.advance(k, reck)
            s.flts[dyn.F_DT], s.flts[dyn.F_T], s.ints[dyn.I_STEP] = dt, t0 + dt, step0 + 1
            loads = sim._loads(reck)
            for i in range(k):
                feed(loads, i, step0 * k + i + 1)
            codes = contact_codes(loads, k - 1)
            redone += 1
        else:
            feed(loads, 0, (step0 + 1) * k)
        prev = codes
        if kink is not None:
            hist = [*hist[-1:], _link_forces(loads, int(loads["n_steps"]) - 1)]
    return {"dt": dt, "substeps": k, "kink_N": kink, "steps": nsteps, "redone": redone,
            "integration_steps": nsteps + redone * (k - 1),
            "wall_s": time.perf_counter() - t_wall, "names": list(links[min(links)].monitored_names),
            "D_Pa": {str(m): best[m].tolist() for m in links}}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dt", type=float, default=4e-4)
    ap.add_argument("--substeps", default="1,8")
    ap.add_argument("--modes", default="20,40,80")
    ap.add_argument("--law", default="hunt_crossley", choices=("linear", "hunt_crossley"))
    ap.add_argument("--kink", default="", help="also redo a step whose link forces (contact sum, front pin; N) "
                                               "leave the line through the last two instants by more than "
                                               "this (comma list: one run each)")
    ap.add_argument("--duration", type=float, default=None)
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    modes = [int(x) for x in args.modes.split(",")]
    study = json.loads((REPO / "docs" / "convergence.json").read_text())[args.law]
    finest = min(study, key=lambda r: r["dt"])
    ref = {m: finest["modes"][str(m)]["D_Pa"] for m in modes if str(m) in finest["modes"]}
    rows = []
    with tempfile.TemporaryDirectory() as td:
        tmp = Path(td)
        vehicle = configs(args.law, tmp)
        links = {m: link_model(m, vehicle, tmp) for m in modes}
        kinks = [None] + [float(x) for x in args.kink.split(",") if x.strip()]
        for k in (int(x) for x in args.substeps.split(",")):
            for kink in (kinks if k > 1 else [None]):
                rows.append(run(vehicle, args.dt, k, links, args.duration, kink))
                print(f"  K {k}, kink {kink}: {rows[-1]['wall_s']:.0f} s", flush=True)
    names = rows[0]["names"]
    print(f"\n## {args.law}, dt {args.dt:g} s; steps that change the contact set redone as K sub-steps; "
          f"D (MPa) against the study's finest, dt {finest['dt']:.1e} s at the same mode count")
    print("| K | kink (N) | modes | " + " | ".join(f"D {n}" for n in names) + " | redone steps | integration steps "
          "(uniform dt/K) |")
    print("|" + "---|" * (5 + len(names)))
    for r in rows:
        for m in modes:
            d = r["D_Pa"][str(m)]
            cells = [f"{x / 1e6:.3f}" + (f" ({(x / y - 1) * 100:+.0f} %)" if m in ref else "")
                     for x, y in zip(d, ref.get(m, d), strict=True)]
            kk = "-" if r["kink_N"] is None else f"{r['kink_N']:g}"
            print(f"| {r['substeps']} | {kk} | {m} | " + " | ".join(cells) +
                  f" | {r['redone']} | {r['integration_steps']} ({r['steps'] * r['substeps']}) |")
    if args.json:
        Path(args.json).write_text(json.dumps({"law": args.law, "reference_dt": finest["dt"], "rows": rows}, indent=1))


if __name__ == "__main__":
    main()
