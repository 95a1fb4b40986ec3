"""Speed of track_sim: real-time factor of the full 54-body model over one track revolution.

    .venv/bin/python bench/bench_sim.py [--dt 4e-4] [--every 10] [--config config/vehicle.yaml]
                                         [--dt-study] [--no-profile]

Prints (one core; the kernels are single-threaded): sim time, wall time, RTF = sim s / wall s,
steps/s and us/step for (a) the bare kernel (no snapshots) and (b) a run yielding a Snapshot every
``--every`` steps, each after the settle phase; then a profile of one step: each part of it timed
alone inside compiled loops on a driving state. ``--dt-study`` adds the convergence table of the
peak lower-roller force on link 13 (and other link-13 quantities) over one cycle for several dt.
Numba compilation of the kernels is cached on disk and excluded (a warm-up runs first); the
profile loops here are compiled on each start (a few seconds).
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import numpy as np
from numba import njit

from track_sim import SimulationDiverged, Simulator, Vehicle, banded, contact, joints
from track_sim import dynamics as dyn
from track_sim.model import P_ONSET

REPO = Path(__file__).resolve().parent.parent


def revolution_time(veh: Vehicle) -> float:
    """Sim time (s) for one revolution of the track after the ramp: chain length / track speed
    plus the half ramp lost while accelerating."""
    c = veh.cfg
    v = c.drive.sprocket_speed * veh.pitch_radius * 0.985  # polygon mean speed
    return c.chain.links * c.chain.pitch / v + 0.5 * c.drive.ramp_time


def bench_run(veh: Vehicle, dt: float, every: int | None, repeat: int = 1, onset: float | None = None) -> dict:
    """One revolution after settling; the best wall time of ``repeat`` runs (the machine is shared:
    the minimum is the least disturbed). ``onset``: ``simulation.event_onset_force`` for this run
    (None: the config's)."""
    duration = revolution_time(veh)
    nsteps = int(round(duration / dt))
    walls = []
    for _ in range(repeat):
        sim = Simulator(veh, dt=dt)
        par = sim.system.model_arrays.par        # the vehicle's: every Simulator of veh shares it
        configured = par[P_ONSET]
        if onset is not None:
            par[P_ONSET] = onset
        try:
            sim.settle()
            t0 = time.perf_counter()
            if every is None:
                sim.advance(nsteps)
                nsnap = 0
            else:
                nsnap = sum(1 for _ in sim.run(duration, every=every))
            walls.append(time.perf_counter() - t0)
        finally:
            par[P_ONSET] = configured
    wall = min(walls)
    return {"sim_s": nsteps * dt, "wall_s": wall, "rtf": nsteps * dt / wall, "steps_s": nsteps / wall,
            "us_step": wall / nsteps * 1e6, "snapshots": nsnap, "redone": sim.redone_steps, "skips": sim.skip_count,
            "median_wall_s": float(np.median(walls)),
            "viol": sim.max_constraint_violation, "iters": sim.projection_iterations}


# --- profile: each part of a step alone, in compiled loops ------------------------------------
@njit
def _loop_trig(q, cs, n):
    for _ in range(n):
        joints.trig(q, cs)


@njit
def _loop_residual(q, cs, jb, ju, jrow, db, drow, tau, C, n):
    for _ in range(n):
        joints.residual(q, cs, jb, ju, jrow, db, drow, tau, C)


@njit
def _loop_entries(cs, jb, ju, db, g, n):
    for _ in range(n):
        joints.jacobian_entries(cs, jb, ju, db, g)


@njit
def _loop_copy_factor(band0, band, groups, aux, W, n):
    for _ in range(n):
        band[:, :] = band0
        banded.factor(band, groups, aux, W)


@njit
def _loop_copy(band0, band, n):
    for _ in range(n):
        band[:, :] = band0


@njit
def _loop_assemble(g, ent_row, body_ptr, body_ent, W, row_hub, band, n):
    for _ in range(n):
        banded.assemble(g, ent_row, body_ptr, body_ent, W, row_hub, band)


@njit
def _loop_solve(band, groups, aux, x, n):
    for _ in range(n):
        banded.solve(band, groups, aux, x)


@njit
def _loop_jac(g, ent_row, ent_body, x, out, lam, outq, n):
    for _ in range(n):
        joints.jac_times(g, ent_row, ent_body, x, out)
        joints.jac_t_times(g, ent_row, ent_body, lam, outq)


@njit
def _loop_collect(q, cs, M, cf, ci, n):
    k = 0
    for _ in range(n):
        k = contact.collect(q, cs, M, cf, ci)
    return k


@njit
def _loop_forces(M, S, nc, Q, n):
    for _ in range(n):
        dyn.applied_forces(M, S, nc, Q)


@njit
def _loop_check(M, S, nc, n):
    for _ in range(n):
        dyn._check(M, S, nc)


def profile(veh: Vehicle, dt: float, n: int = 20000) -> list[tuple[str, float, float]]:
    """[(part, us per call, calls per step)] on a state 2 s into the steady drive."""
    sim = Simulator(veh, dt=dt)
    sim.settle()
    sim.advance(int(round((veh.cfg.drive.ramp_time + 2.0) / dt)))
    s, m = sim.system, veh.model
    cs = np.zeros((m.nb, 2))
    joints.trig(s.q, cs)
    C = np.zeros(m.nrows)
    tau = np.zeros(1)
    band = s.band.copy()
    band0 = np.zeros_like(band)
    banded.assemble(s.g, m.ent_row, m.body_ptr, m.body_ent, m.W, m.row_hub, band0)
    aux = s.aux.copy()
    x = np.ones(m.nrows)
    out = np.zeros(m.nrows)
    outq = np.zeros((m.nb, 3))
    cf, ci = s.cf.copy(), s.ci.copy()
    nc = contact.collect(s.q, cs, m.arrays, cf, ci)
    Q = np.zeros((m.nb, 3))
    S = s.arrays._replace(cf=cf, ci=ci, ints=s.ints.copy(), flts=s.flts.copy())
    mean_it = sim.projection_iterations[0] if sim.step else 1.0
    parts = [
        ("trig (cos, sin of 54 angles)", lambda k: _loop_trig(s.q, cs, k), 1.0),
        ("constraint residual C(q)", lambda k: _loop_residual(s.q, cs, m.jb, m.ju, m.jrow, m.db, m.drow, tau, C, k),
         1.0 + mean_it),
        ("Jacobian entries", lambda k: _loop_entries(cs, m.jb, m.ju, m.db, s.g, k), 1.0),
        ("assemble S = Cq M^-1 Cq^T", lambda k: _loop_assemble(s.g, m.ent_row, m.body_ptr, m.body_ent, m.W, m.row_hub,
                                                                 band, k),
         1.0),
        ("factor + copy", lambda k: _loop_copy_factor(band0, band, m.groups, aux, m.W, k), 0.0),
        ("copy", lambda k: _loop_copy(band0, band, k), 0.0),
        ("structured solve (banded chain + Woodbury chassis)", lambda k: _loop_solve(s.band, m.groups, s.aux, x, k),
         2.0 + mean_it),
        ("Cq x and Cq^T lam", lambda k: _loop_jac(s.g, m.ent_row, m.ent_body, s.v, out, s.lam, outq, k),
         2.0 + mean_it),
        ("contact detection + geometry", lambda k: _loop_collect(s.q, cs, m.arrays, cf, ci, k), 1.0),
        ("applied forces (contact forces, gravity, damping)",
         lambda k: _loop_forces(m.arrays, S, nc, Q, k), 2.0),
        ("divergence checks + engagement invariant",
         lambda k: _loop_check(m.arrays, S, nc, k), 1.0),
    ]
    res = []
    for name, f, per_step in parts:
        f(10)
        t0 = time.perf_counter()
        f(n)
        res.append((name, (time.perf_counter() - t0) / n * 1e6, per_step))
    # the factor alone = (copy + factor) - copy
    res[4] = ("factor (banded Cholesky of the chain block, Woodbury 3x3 of the chassis block)",
              res[4][1] - res[5][1], 1.0)
    del res[5]
    return res, nc


def dt_study(veh: Vehicle, dts: list[float]) -> None:
    print("\n## dt study: link 13 over one cycle after settling (peaks over every step)")
    print("| dt (s) | peak lower-roller force (N) | change vs dt/2 | peak sprocket force (N) | peak |joint 13-54| (N)"
          " | rms alpha link 13 (rad/s^2) | speed ratio at end | wall (s) |")
    print("|---|---|---|---|---|---|---|---|")
    rows = {}
    for dt in sorted(dts):
        sim = Simulator(veh, dt=dt)
        t0 = time.perf_counter()
        try:
            sim.settle()
            q = {"roller": 0.0, "sprocket": 0.0, "joint": 0.0}
            al = []
            for snap in sim.run(revolution_time(veh) + 1.0, every=1):
                c = snap.contacts
                m13 = c["link_id"] == 13
                p = c["partner_id"]
                for key, mask in (("roller", (p >= 5) & (p <= 11)), ("sprocket", p == 3)):
                    mm = m13 & mask
                    if mm.any():
                        q[key] = max(q[key], float(c["normal_force"][mm].max()))
                j = snap.joints
                q["joint"] = max(q["joint"], math.hypot(j["fx"][41], j["fy"][41]))
                al.append(snap.bodies["alpha"][12])
            q["alpha"] = float(np.sqrt(np.mean(np.square(al))))
            q["ratio"] = snap.bodies["vx"][1] / (snap.sprocket_speed * veh.pitch_radius)
            rows[dt] = q
        except SimulationDiverged as e:
            rows[dt] = None
            print(f"| {dt:.1e} | diverged: {e} |")
            continue
        q["wall"] = time.perf_counter() - t0
    for dt in sorted(rows):
        q = rows[dt]
        if q is None:
            continue
        half = rows.get(min(rows, key=lambda d: abs(d - dt / 2)))
        ch = f"{(q['roller'] / half['roller'] - 1) * 100:+.3f} %" if half and half is not q else "-"
        print(f"| {dt:.1e} | {q['roller']:.1f} | {ch} | {q['sprocket']:.1f} | {q['joint']:.1f} | {q['alpha']:.1f} |"
              f" {q['ratio']:.4f} | {q['wall']:.1f} |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--config", default=str(REPO / "config" / "vehicle.yaml"))
    ap.add_argument("--dt", type=float, default=None, help="time step (default: simulation.dt of the config)")
    ap.add_argument("--every", type=int, default=10, help="snapshot every N steps in run (b)")
    ap.add_argument("--repeat", type=int, default=3, help="runs per row; the best is shown (median in brackets)")
    ap.add_argument("--dt-study", action="store_true")
    ap.add_argument("--no-profile", action="store_true")
    args = ap.parse_args()
    veh = Vehicle.from_yaml(args.config)
    dt = args.dt or veh.cfg.simulation.dt
    bench_run(veh, dt, 100)  # warm-up: loads/compiles the cached kernels
    print(f"# track_sim speed: full model (54 bodies, {veh.dof} DOF), dt = {dt:g} s, one track revolution"
          f" ({revolution_time(veh):.2f} s sim) after settling; one core\n")
    print(f"| run (best of {args.repeat}) | sim time (s) | wall (s) [median] | RTF | steps/s | us/step | snapshots "
          f"| steps redone at contact events (K = {veh.cfg.simulation.event_substeps}) |")
    print("|---|---|---|---|---|---|---|---|")
    onset = veh.cfg.simulation.event_onset_force
    runs = ((f"kernel only (sim.advance), event_onset_force {onset:g} N", None, None),
            (f"sim.run(every={args.every}) with Snapshots", args.every, None))
    if onset > 0:   # before/after: every change of the contact set an event
        runs += (("kernel only, event_onset_force 0 (every change of the contact set)", None, 0.0),)
    for label, every, ons in runs:
        r = bench_run(veh, dt, every, args.repeat, ons)
        print(f"| {label} | {r['sim_s']:.2f} | {r['wall_s']:.3f} [{r['median_wall_s']:.3f}] | {r['rtf']:.1f} |"
              f" {r['steps_s']:.0f} |"
              f" {r['us_step']:.1f} | {r['snapshots']} | {r['redone']} |")
    print(f"\nmax constraint violation after projection {r['viol']:.1e} m; projection iterations mean/max "
          f"{r['iters'][0]:.2f}/{r['iters'][1]}; tooth skips {r['skips']}")
    if not args.no_profile:
        res, nc = profile(veh, dt)
        total = sum(us * k for _, us, k in res)
        print(f"\n## profile of one step (each part alone in a compiled loop; {nc} active contacts)")
        print("| part | us per call | calls per step | us per step | share |")
        print("|---|---|---|---|---|")
        for name, us, k in res:
            if k:
                print(f"| {name} | {us:.2f} | {k:.2f} | {us * k:.2f} | {us * k / total * 100:.0f} % |")
        print(f"| sum of parts | | | {total:.1f} | |")
    if args.dt_study:
        dt_study(veh, [1e-4, 2e-4, 3e-4, 4e-4, 6e-4, 8e-4])


if __name__ == "__main__":
    main()
