"""Convergence of the dynamic part of the link stresses over one track revolution.

    .venv/bin/python bench/bench_convergence.py [--dts 4e-4,2e-4,1e-4,5e-5] [--modes 20,40,80]
        [--law linear|hunt_crossley|both] [--sampling 2,4,8] [--substeps K [--kink N]] [--duration S]
        [--json OUT [--merge]]

For each contact law and integration step dt, the default vehicle is settled and driven for one
revolution (``Vehicle.revolution_time``) with every step's link loads recorded; the blocks of steps
between 250 Hz samples feed one StressEstimator per retained-mode count (each a LinkModel built
with that ``modal.n_modes``), so every estimator sees the same loads at every step. Printed per
monitored point: the dynamic correction D = max over the revolution and all 42 links of
|von Mises(sigma) - von Mises(H^T f)| (the stress less its quasi-static part of the same loads),
with the link and time where it occurs, and the peak von Mises stress; then the change of D
between successive dt and mode counts. The old live path (the 250 Hz state samples only, the
forcing taken linear between them) is shown beside it for the shipped mode count.

``--sampling K,...`` separates the two things a smaller dt changes: the loads themselves (the
simulation resolves faster contact transients) and how often the filters see them. For each K the
same simulation's loads, every K-th step only (K * dt apart, the forcing linear between them),
feed one more estimator per mode count: if D with K = 8 at dt 5e-5 is D at dt 5e-5, a 4e-4 load
sampling is enough and what dt buys is the simulation's loads; if it falls to D at dt 4e-4, the
sampling is what matters. ``--merge`` keeps the rows of an existing ``--json`` file that this run
does not recompute (same law, dt and sub-stepping are replaced).

``--substeps K`` runs the simulation with contact-event sub-stepping (``simulation.event_substeps``
K, ``event_kink`` ``--kink`` N; :mod:`track_sim.events`): a step at a contact event is redone as K
sub-steps of dt / K and the filters get them (LinkLoads ``divisions``), as the product does. Its
rows carry ``substeps`` and ``kink_N`` (1 and 0 for the plain rows).

Nothing is tuned: the table is what the model gives. Timings are wall clock on this machine.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from track_core.contract import DEFAULT_NUMBERING  # noqa: E402
from track_fe import LinkModel, StressEstimator  # noqa: E402
from track_sim import Simulator, Vehicle  # noqa: E402
from track_sim.config import load_vehicle_config  # noqa: E402
from track_sim.simulator import LOAD_KEYS  # noqa: E402

SAMPLE = 0.004  # s between published samples (250 Hz)


def configs(law: str, tmp: Path, substeps: int = 1, kink: float = 0.0) -> Path:
    """A copy of config/ with contact.law and the contact-event sub-stepping set (``substeps`` 1:
    every step at dt; track_sim.events); returns the vehicle.yaml path."""
    d = tmp / (law if substeps == 1 else f"{law}_k{substeps}_{kink:g}")
    d.mkdir(parents=True, exist_ok=True)
    for name in ("vehicle.yaml", "link_fe.yaml"):
        text = (REPO / "config" / name).read_text()
        if name == "vehicle.yaml":
            data = yaml.safe_load(text)
            data["contact"]["law"]["value"] = law
            data["simulation"]["event_substeps"]["value"] = int(substeps)
            data["simulation"]["event_kink"]["value"] = float(kink)
            text = yaml.safe_dump(data, sort_keys=False)
        (d / name).write_text(text)
    return d / "vehicle.yaml"


def link_model(n_modes: int, vehicle: Path, tmp: Path, ritz: int = 0, rail_table: float | None = None,
               rail_interpolation: str | None = None, crank_blend: float | None = None) -> LinkModel:
    """The shipped link with ``n_modes`` modes and ``ritz`` Ritz vectors (modal.ritz_vectors), and
    optionally another running-surface table step (m), interpolation or crank blend (m) (loads.rail_*)."""
    data = yaml.safe_load((REPO / "config" / "link_fe.yaml").read_text())
    data["modal"]["n_modes"]["value"] = n_modes
    data["modal"]["ritz_vectors"] = {"value": ritz, "unit": "-", "source": "assumed: bench"}
    if rail_table is not None:
        data["loads"]["rail_table_step"]["value"] = float(rail_table)
    if rail_interpolation is not None:
        data["loads"]["rail_interpolation"] = {"value": rail_interpolation, "unit": "-", "source": "assumed: bench"}
    if crank_blend is not None:
        data["loads"]["rail_crank_blend"] = {"value": float(crank_blend), "unit": "m", "source": "assumed: bench"}
    data["vehicle_config"]["value"] = str(vehicle)
    how = rail_interpolation or "default"
    f = tmp / f"link_fe_{n_modes}_{ritz}_{rail_table or 0:g}_{how}_{crank_blend or 0:g}.yaml"
    f.write_text(yaml.safe_dump(data, sort_keys=False))
    return LinkModel.from_yaml(f)


def pick(loads: dict, keep: np.ndarray, dt: float) -> dict:
    """The steps ``keep`` (indices into the block) of a LinkLoads block as a block of their own,
    ``dt`` its step."""
    n, ns = np.asarray(loads["link_id"]).size, int(loads["n_steps"])
    out = {"n_steps": keep.size, "dt": dt, "link_id": loads["link_id"]}
    for key in LOAD_KEYS:
        out[key] = np.asarray(loads[key]).reshape(ns, n)[keep].ravel()
    end = np.asarray(loads["contact_end"], dtype=np.int64)
    begin = np.concatenate([[0], end[:-1]])
    rows = np.concatenate([np.arange(begin[i], end[i]) for i in keep]).astype(np.int64)
    for key in ("contact_link_id", "contact_partner_id", "px", "py", "fx", "fy"):
        out[key] = np.asarray(loads[key])[rows]
    out["contact_end"] = np.cumsum(end[keep] - begin[keep])
    return out


def decimate(loads: dict, step: int, k: int) -> tuple[dict, int]:
    """The steps of a LinkLoads block whose number is a multiple of ``k``, as a block of its own
    (step numbers divided by k); ``step`` is the block's last step."""
    ns = int(loads["n_steps"])
    steps = step - ns + 1 + np.arange(ns)
    keep = np.flatnonzero(steps % k == 0)
    if keep.size == 0 or steps[keep[-1]] != step:
        raise ValueError(f"sampling {k} does not divide the block ending at step {step}")
    return pick(loads, keep, float(loads["dt"]) * k), step // k


def contact_codes(loads: dict, i: int) -> np.ndarray:
    """The contact pairs of step i of a LinkLoads block, as sorted codes link * 1000 + partner."""
    end = np.asarray(loads["contact_end"], dtype=np.int64)
    a = 0 if i == 0 else int(end[i - 1])
    ids = np.asarray(loads["contact_link_id"], dtype=np.int64)[a:end[i]] * 1000
    return np.sort(ids + np.asarray(loads["contact_partner_id"], dtype=np.int64)[a:end[i]])


def contact_changes(loads: dict, last_codes: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """Indices of the block's steps whose set of contact pairs (link, partner, with multiplicity)
    differs from the step before (the block's first against ``last_codes``), and the codes of its
    last step."""
    changed, prev = [], last_codes
    for i in range(int(loads["n_steps"])):
        cur = contact_codes(loads, i)
        if prev is not None and (cur.size != prev.size or (cur != prev).any()):
            changed.append(i)
        prev = cur
    return np.array(changed, dtype=np.int64), prev


def run_case(vehicle: Path, dt: float, links: dict[int, LinkModel], duration: float | None,
             sampling: tuple[int, ...] = (), events: bool = False) -> dict:
    veh = Vehicle.from_yaml(vehicle)
    sim = Simulator(veh, dt=dt)
    every = int(round(SAMPLE / dt))
    sampling = tuple(k for k in sampling if k > 1 and every % k == 0)
    g = veh.cfg.simulation.gravity
    ests = {m: StressEstimator(lk, dt=SAMPLE, step_dt=dt, gravity=g) for m, lk in links.items()}
    sampled = {(m, k): StressEstimator(lk, dt=SAMPLE, step_dt=dt * k, gravity=g)
               for m, lk in links.items() for k in sampling}
    # every K-th step plus the two steps around every change of the contact set: the filters see
    # each contact onset and end at the simulation's resolution, and the rest K steps apart
    evented = {(m, k): StressEstimator(lk, dt=SAMPLE, step_dt=dt, gravity=g)
               for m, lk in links.items() for k in (sampling if events else ())}
    best_evented = {key: np.zeros(len(links[min(links)].monitored_elements)) for key in evented}
    codes, n_events, n_fed = None, 0, 0
    m0 = min(links)
    live = StressEstimator(links[m0], dt=SAMPLE, step_dt=dt, gravity=g)
    n_mon = len(links[m0].monitored_elements)
    best = {m: (np.zeros(n_mon), np.zeros(n_mon, int), np.zeros(n_mon, int), np.zeros(n_mon)) for m in ests}
    best_sampled = {key: np.zeros(n_mon) for key in sampled}
    live_peak = np.zeros(n_mon)
    t0 = time.perf_counter()
    sim.settle()
    dur = duration or veh.revolution_time
    for snap in sim.run(dur, every=every, record=True):
        for m, est in ests.items():
            c = est.update_block(snap.loads, snap.step)
            d, k = est.dynamic_correction
            dmax, step, link, peak = best[m]
            for e in range(n_mon):
                li = int(np.argmax(d[:, e]))
                if d[li, e] > dmax[e]:
                    dmax[e], step[e], link[e] = d[li, e], k[li, e], int(est.links[li])
                peak[e] = max(peak[e], float(c["von_mises_peak"][e::n_mon].max()))
        for (m, k), est in sampled.items():
            est.update_block(*decimate(snap.loads, snap.step, k))
            best_sampled[m, k] = np.maximum(best_sampled[m, k], est.dynamic_correction[0].max(axis=0))
        if evented:
            ns = int(snap.loads["n_steps"])
            steps = snap.step - ns + 1 + np.arange(ns)
            changed, codes = contact_changes(snap.loads, codes)
            n_events += changed.size
            for k in sorted({k for _, k in evented}):
                keep = set(np.flatnonzero(steps % k == 0).tolist()) | set(changed.tolist()) | \
                    {i - 1 for i in changed.tolist() if i > 0}
                n_fed += len(keep) if k == min(kk for _, kk in evented) else 0
                for i in sorted(keep):
                    one = pick(snap.loads, np.array([i]), dt)
                    for m in links:
                        est = evented[m, k]
                        est.update_block(one, int(steps[i]))
                        best_evented[m, k] = np.maximum(best_evented[m, k], est.dynamic_correction[0].max(axis=0))
        c = live.update(snap.bodies, snap.contacts, snap.joints, snap.step)
        live_peak = np.maximum(live_peak, c["von_mises"].reshape(-1, n_mon).max(axis=0))
    wall = time.perf_counter() - t0
    out = {"dt": dt, "every": every, "wall_s": wall, "redone": sim.redone_steps, "revolution_s": dur,
           "names": list(links[m0].monitored_names), "modes": {}}
    for m, (dmax, step, link, peak) in best.items():
        out["modes"][m] = {"D_Pa": dmax.tolist(), "t_s": (step * dt).tolist(), "link": link.tolist(),
                           "peak_Pa": peak.tolist(), "f_max_hz": float(links[m].frequencies_hz[-1])}
        out["modes"][m]["sampled_D_Pa"] = {str(k): best_sampled[m, k].tolist() for k in sampling}
        if evented:
            out["modes"][m]["evented_D_Pa"] = {str(k): best_evented[m, k].tolist() for k in sampling}
    if evented:
        out["contact_changes"] = n_events
        out["evented_fed_steps"] = n_fed
    out["live_250hz_peak_Pa"] = live_peak.tolist()
    return out


def table(law: str, rows: list[dict]) -> None:
    names = rows[0]["names"]
    print(f"\n## contact law: {law} (D = max |vM(sigma) - vM(H^T f)| over one revolution and all links, MPa;"
          " at link / time s)")
    head = "| dt (s) | modes (f_max Hz) | " + " | ".join(f"D {n}" for n in names) + " | " + \
        " | ".join(f"peak vM {n}" for n in names) + " | wall (s) |"
    print(head)
    print("|" + "---|" * (3 + 2 * len(names)))
    for r in rows:
        for m, v in sorted(r["modes"].items()):
            d = " | ".join(f"{x / 1e6:.3f} @{lk}/{t:.3f}" for x, lk, t in zip(v["D_Pa"], v["link"], v["t_s"],
                                                                               strict=True))
            pk = " | ".join(f"{x / 1e6:.2f}" for x in v["peak_Pa"])
            print(f"| {r['dt']:.1e} | {m} ({v['f_max_hz']:.0f}) | {d} | {pk} | {r['wall_s']:.0f} |")
        lp = " | ".join(f"{x / 1e6:.2f}" for x in r["live_250hz_peak_Pa"])
        print(f"| {r['dt']:.1e} | old live path: 250 Hz samples only | " + " | ".join("-" for _ in names) +
              f" | {lp} | |")
    for r in rows:
        for m, v in sorted(r["modes"].items()):
            for k, d in sorted(v.get("sampled_D_Pa", {}).items(), key=lambda kv: int(kv[0])):
                print(f"  dt {r['dt']:.1e}, {m} modes, loads every {k} steps ({int(k) * r['dt']:.1e} s): D " +
                      ", ".join(f"{n} {x / 1e6:.3f} MPa ({(x / y - 1) * 100:+.1f} %)"
                                for n, x, y in zip(names, d, v["D_Pa"], strict=True)))
            for k, d in sorted(v.get("evented_D_Pa", {}).items(), key=lambda kv: int(kv[0])):
                print(f"  dt {r['dt']:.1e}, {m} modes, every {k} steps + both steps of each contact change: D " +
                      ", ".join(f"{n} {x / 1e6:.3f} MPa ({(x / y - 1) * 100:+.1f} %)"
                                for n, x, y in zip(names, d, v["D_Pa"], strict=True)))
        if "contact_changes" in r:
            print(f"  dt {r['dt']:.1e}: {r['contact_changes']} steps change the contact set; with the finest "
                  f"sampling {r['evented_fed_steps']} of {round(r['revolution_s'] / r['dt'])} steps fed")
    print("\nrelative change of D: dt against dt/2 (same modes); modes against the next count (same dt)")
    for i, r in enumerate(rows[:-1]):
        nxt = rows[i + 1]
        for m in sorted(r["modes"]):
            a, b = np.array(r["modes"][m]["D_Pa"]), np.array(nxt["modes"][m]["D_Pa"])
            print(f"  dt {r['dt']:.1e} -> {nxt['dt']:.1e}, {m} modes: " +
                  ", ".join(f"{n} {(x / y - 1) * 100:+.1f} %" for n, x, y in zip(names, a, b, strict=True)))
    for r in rows:
        ms = sorted(r["modes"])
        for m1, m2 in zip(ms, ms[1:]):
            a, b = np.array(r["modes"][m1]["D_Pa"]), np.array(r["modes"][m2]["D_Pa"])
            print(f"  dt {r['dt']:.1e}, modes {m1} -> {m2}: " +
                  ", ".join(f"{n} {(x / y - 1) * 100:+.1f} %" for n, x, y in zip(names, a, b, strict=True)))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dts", default="4e-4,2e-4,1e-4,5e-5")
    ap.add_argument("--modes", default="20,40,80")
    ap.add_argument("--law", default="both", choices=("linear", "hunt_crossley", "both"))
    ap.add_argument("--duration", type=float, default=None, help="sim seconds (default: one revolution)")
    ap.add_argument("--sampling", default="", help="also feed every K-th step's loads (K,...; divisors of the "
                                                  "steps per sample)")
    ap.add_argument("--events", action="store_true", help="with --sampling: also every K-th step plus both steps "
                                                           "around each change of the contact set")
    ap.add_argument("--substeps", type=int, default=1, help="contact-event sub-stepping: redo a step at a "
                                                               "contact event as K sub-steps (track_sim.events)")
    ap.add_argument("--kink", type=float, default=500.0, help="with --substeps: event_kink (N)")
    ap.add_argument("--json", default=None, help="write every figure to this file")
    ap.add_argument("--merge", action="store_true", help="keep the --json file's rows this run does not recompute")
    args = ap.parse_args()
    dts = [float(x) for x in args.dts.split(",")]
    modes = [int(x) for x in args.modes.split(",")]
    sampling = tuple(int(x) for x in args.sampling.split(",") if x.strip())
    laws = ("linear", "hunt_crossley") if args.law == "both" else (args.law,)
    load_vehicle_config(REPO / "config" / "vehicle.yaml")  # a bad config stops here, in one line
    machine = (f"{os.cpu_count()} cores, "
               f"{next((ln.split(':', 1)[1].strip() for ln in open('/proc/cpuinfo') if 'model name' in ln), '')}")
    print(f"# dynamic-correction convergence: {machine}; {DEFAULT_NUMBERING.n_links} links, samples every {SAMPLE} s")
    results = {}
    with tempfile.TemporaryDirectory() as td:
        tmp = Path(td)
        for law in laws:
            kink = args.kink if args.substeps > 1 else 0.0
            vehicle = configs(law, tmp, args.substeps, kink)
            links = {m: link_model(m, vehicle, tmp) for m in modes}
            rows = []
            for dt in dts:
                rows.append(run_case(vehicle, dt, links, args.duration, sampling, args.events))
                rows[-1].update(substeps=args.substeps, kink_N=kink)
                if args.substeps > 1:
                    rows[-1]["onset_N"] = Vehicle.from_yaml(vehicle).cfg.simulation.event_onset_force
                print(f"  {law} dt {dt:g}{f' + {args.substeps} sub-steps at events' if args.substeps > 1 else ''}: "
                      f"{rows[-1]['wall_s']:.0f} s, {rows[-1]['redone']} steps redone", flush=True)
            results[law] = rows
            table(law, rows)
    command = " ".join(["bench/bench_convergence.py", *sys.argv[1:]])
    if args.json and args.merge and Path(args.json).is_file():
        old = json.loads(Path(args.json).read_text())
        if old.get("command"):                         # the rows kept came from the commands before
            command = f"{old['command']} && {command}"
        for law in ("linear", "hunt_crossley"):
            new = {(r["dt"], r.get("substeps", 1)) for r in results.get(law, [])}
            kept = [r for r in old.get(law, []) if (r["dt"], r.get("substeps", 1)) not in new]
            if kept or law in results:
                results[law] = sorted(kept + results.get(law, []), key=lambda r: (-r["dt"], r.get("substeps", 1)))
    if args.json:
        Path(args.json).write_text(json.dumps({"sample_s": SAMPLE, "config_sha256": config_digests(),
                                               "command": command,
                                               "machine": machine, "date": time.strftime("%Y-%m-%d"), **results},
                                              indent=1))


def config_digests() -> dict[str, str]:
    """sha256 of the config files the figures come from: the report shows a stored table only as
    this config's if they still match."""
    import hashlib

    return {name: hashlib.sha256((REPO / "config" / name).read_bytes()).hexdigest()
            for name in ("vehicle.yaml", "link_fe.yaml")}


if __name__ == "__main__":
    main()
