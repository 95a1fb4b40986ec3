"""Event sub-stepping (``simulation.event_substeps``, :mod:`track_sim.events`): the dynamic correction
it gives against the uniform-dt study, and what it costs.

    .venv/bin/python bench/bench_onset_substep.py [--dt 4e-4] [--substeps 1,8] [--modes 20,40,80]
        [--law hunt_crossley|linear] [--kink N,...] [--ritz N] [--rail-table M,...]
        [--rail-interpolation linear,cubic] [--crank-blend M,...] [--duration S] [--json OUT]

``bench_convergence.py --sampling --events`` showed that the dynamic correction D depends on dt
through what the modal filters see between their samples (a fine simulation's loads fed every 8th
step give a coarse simulation's D), and that the fine steps around each change of the contact set
carry most of what is missing. The simulation kernel therefore redoes such a step as K sub-steps of
dt / K from its saved start (``event_substeps`` K; ``event_kink`` N also redoes a step where a
link's contact-force sum or front-pin force leaves the line through the two instants before by
more than N newtons: friction reversals, seat-to-flank transitions, which keep the set of pairs).
This bench runs the product's path, as the live suite does: ``Simulator.run(..., record=True)``
blocks of 250 Hz with every step and sub-step (LinkLoads ``divisions``) into one StressEstimator
per retained-mode count. Printed: D per monitored point (max over one revolution and all links of
|vM(sigma) - vM(H^T f)|) against the study's finest (docs/convergence.json), the redone steps, the
integration steps in all against a uniform dt / K run, and the simulation's wall time. K = 1 is
the plain run. ``--ritz N`` adds, per mode count m, an estimator of m modes + N load-dependent Ritz
vectors (link_fe.yaml ``modal.ritz_vectors``; row "m+NR", compared with the finest at 80 modes).
``--rail-table`` (running-surface table steps, m), ``--rail-interpolation`` (linear, cubic) and
``--crank-blend`` (m) add one estimator per mode count and combination (rows "m t0.625mm cubic
b5mm" etc.; link_fe.yaml ``loads.rail_table_step`` / ``rail_interpolation`` / ``rail_crank_blend``;
combinations whose table does not resolve the blend are left out), all fed the same simulation's
loads: the rail top's D is the response to a roller crossing a crank of the rail, where the
modelled running surface steps sideways (README, convergence paragraph).
"""

from __future__ import annotations

import argparse
import itertools
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "bench"))

from bench_convergence import SAMPLE, configs, link_model  # noqa: E402

from track_core.config import ConfigError  # noqa: E402
from track_fe import LinkModel, StressEstimator  # noqa: E402
from track_sim import Simulator, Vehicle  # noqa: E402
from track_sim import dynamics as dyn  # noqa: E402


def with_events(vehicle: Path, k: int, kink: float | None, onset: float | None = None) -> Path:
    """A copy of the vehicle config with simulation.event_substeps k, event_kink (0: off) and
    event_onset_force (None: the config's)."""
    data = yaml.safe_load(vehicle.read_text())
    data["simulation"]["event_substeps"]["value"] = int(k)
    data["simulation"]["event_kink"]["value"] = float(kink or 0.0)
    if onset is not None:
        data["simulation"]["event_onset_force"]["value"] = float(onset)
    out = vehicle.with_name(f"vehicle_k{k}_{kink or 0:g}_{onset}.yaml")
    out.write_text(yaml.safe_dump(data, sort_keys=False))
    return out


def run(vehicle: Path, dt: float, k: int, links: dict[str, LinkModel], duration: float | None,
        kink: float | None = None, onset: float | None = None) -> dict:
    veh = Vehicle.from_yaml(with_events(vehicle, k, kink, onset))
    sim = Simulator(veh, dt=dt)
    sim.settle()
    g = veh.cfg.simulation.gravity
    ests = {m: StressEstimator(lk, dt=SAMPLE, step_dt=dt, gravity=g) for m, lk in links.items()}
    first = next(iter(links.values()))
    n_mon = len(first.monitored_elements)
    best = {m: np.zeros(n_mon) for m in links}
    every = max(1, int(round(SAMPLE / dt)))
    t_sim = t_fe = 0.0
    t0 = time.perf_counter()
    for snap in sim.run(duration or veh.revolution_time, every=every, record=True):
        t1 = time.perf_counter()
        t_sim += t1 - t0
        for m, est in ests.items():
            est.update_block(snap.loads, snap.step)
            best[m] = np.maximum(best[m], est.dynamic_correction[0].max(axis=0))
        t0 = time.perf_counter()
        t_fe += t0 - t1
    redone = int(sim.system.ints[dyn.I_REDONE])
    return {"dt": dt, "substeps": k, "kink_N": kink, "onset_N": veh.cfg.simulation.event_onset_force,
            "steps": sim.step, "redone": redone,
            "integration_steps": sim.step + redone * (k - 1), "sim_s": t_sim, "fe_s": t_fe,
            "rtf": sim.t / t_sim, "names": list(first.monitored_names),
            "D_Pa": {m: best[m].tolist() for m in links}}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dt", type=float, default=4e-4)
    ap.add_argument("--substeps", default="1,8")
    ap.add_argument("--modes", default="20,40,80")
    ap.add_argument("--law", default="hunt_crossley", choices=("linear", "hunt_crossley"))
    ap.add_argument("--kink", default="", help="also redo a step whose link forces (contact sum, front pin; N) "
                                               "leave the line through the last two instants by more than "
                                               "this (comma list: one run each)")
    ap.add_argument("--onset", default="", help="contact start/end force thresholds (N, comma list: one run "
                                                "each; 0: every change of the contact set; default: the config's)")
    ap.add_argument("--ritz", type=int, default=0, help="also each mode count + this many Ritz vectors")
    ap.add_argument("--rail-table", default="", help="running-surface table steps (m, comma list) to add")
    ap.add_argument("--rail-interpolation", default="", help="rail interpolations to add (linear, cubic)")
    ap.add_argument("--crank-blend", default="", help="crank blend lengths (m, comma list) to add")
    ap.add_argument("--duration", type=float, default=None)
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    modes = [int(x) for x in args.modes.split(",")]
    study = json.loads((REPO / "docs" / "convergence.json").read_text())[args.law]
    finest = min(study, key=lambda r: r["dt"])
    ref = {str(m): finest["modes"][str(m)]["D_Pa"] for m in modes if str(m) in finest["modes"]}
    if args.ritz and "80" in finest["modes"]:
        ref.update({f"{m}+{args.ritz}R": finest["modes"]["80"]["D_Pa"] for m in modes})
    rows = []
    with tempfile.TemporaryDirectory() as td:
        tmp = Path(td)
        vehicle = configs(args.law, tmp)
        links = {str(m): link_model(m, vehicle, tmp) for m in modes}
        if args.ritz:
            links.update({f"{m}+{args.ritz}R": link_model(m, vehicle, tmp, args.ritz) for m in modes})
        tables = [float(x) for x in args.rail_table.split(",") if x.strip()] or [None]
        interps = [x.strip() for x in args.rail_interpolation.split(",") if x.strip()] or [None]
        blends = [float(x) for x in args.crank_blend.split(",") if x.strip()] or [None]
        for m, tab, how, b in itertools.product(modes, tables, interps, blends):
            if (tab, how, b) == (None, None, None):
                continue
            tail = (f" t{tab * 1e3:g}mm" if tab else "") + (f" {how}" if how else "") + \
                (f" b{b * 1e3:g}mm" if b is not None else "")
            for r in sorted({0, args.ritz}):
                name = f"{m}" + (f"+{r}R" if r else "") + tail
                try:
                    links[name] = link_model(m, vehicle, tmp, r, rail_table=tab, rail_interpolation=how,
                                             crank_blend=b)
                except ConfigError as e:                       # e.g. a blend its table does not resolve
                    print(f"  link model {name}: left out ({e.reason})", flush=True)
                    continue
                print(f"  link model {name}: built or loaded", flush=True)
        kinks = [None] + [float(x) for x in args.kink.split(",") if x.strip()]
        onsets = [float(x) for x in args.onset.split(",") if x.strip()] or [None]
        for k in (int(x) for x in args.substeps.split(",")):
            for kink, onset in (itertools.product(kinks, onsets) if k > 1 else [(None, None)]):
                rows.append(run(vehicle, args.dt, k, links, args.duration, kink, onset))
                r = rows[-1]
                print(f"  K {k}, kink {kink}, onset {r['onset_N']:g} N: simulation {r['sim_s']:.0f} s "
                      f"(RTF {r['rtf']:.2f}), estimators {r['fe_s']:.0f} s", flush=True)
    names = rows[0]["names"]
    print(f"\n## {args.law}, dt {args.dt:g} s; steps at contact events redone as K sub-steps (the product's "
          f"path); D (MPa) against the study's finest, dt {finest['dt']:.1e} s at the same mode count")
    print("| K | kink (N) | onset (N) | modes | " + " | ".join(f"D {n}" for n in names) + " | redone steps | "
          "integration steps (uniform dt/K) | simulation RTF |")
    print("|" + "---|" * (7 + len(names)))
    for r in rows:
        for m in r["D_Pa"]:
            d = r["D_Pa"][m]
            cells = [f"{x / 1e6:.3f}" + (f" ({(x / y - 1) * 100:+.0f} %)" if m in ref else "")
                     for x, y in zip(d, ref.get(m, d), strict=True)]
            kk = "-" if r["kink_N"] is None else f"{r['kink_N']:g}"
            print(f"| {r['substeps']} | {kk} | {r['onset_N']:g} | {m} | " + " | ".join(cells) +
                  f" | {r['redone']} | {r['integration_steps']} ({r['steps'] * r['substeps']}) | {r['rtf']:.2f} |")
    if args.json:
        Path(args.json).write_text(json.dumps({"law": args.law, "reference_dt": finest["dt"], "rows": rows}, indent=1))


if __name__ == "__main__":
    main()
