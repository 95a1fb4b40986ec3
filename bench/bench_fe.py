"""Benchmarks of track_fe (issue 4 speed targets), printed as a table.

    .venv/bin/python bench/bench_fe.py [--quick]

* ModalFilter stepping sample by sample over 42 links x all retained modes (target >= 1e7
  mode-updates/s on one core);
* ModalFilter.run on a (1e5 steps x 42 links x n_modes) array vs scipy.signal.lfilter running the
  same recursion (as the equivalent second-order IIR filter) on the same array (target: run at
  least as fast);
* ModalFilter.run vs duhamel_simpson (O(N) vs O(N^2)) at N = 1e5 steps, one mode (target >= 1000x);
* link model build + modal analysis, cold (no cache) and from the disk cache (target < 5 s);
* StressEstimator cost per instant for all 42 links (update, update with groups, static).
``--quick`` shrinks the sizes (for a smoke run). Timings are wall-clock, best of a few repeats.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np
import scipy.sparse as sp
from scipy.signal import lfilter

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from track_fe import LinkModel, ModalFilter, StressEstimator, duhamel_simpson  # noqa: E402
from track_fe.synthetic import synthetic_instant  # noqa: E402


def best(fn, repeat=3):
    times = []
    out = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), out


def iir_coefficients(filt: ModalFilter) -> tuple[np.ndarray, np.ndarray]:
    """(b (3, n_modes), a (3, n_modes)) of the transfer function p -> q of the recursion."""
    c = filt.coefficients()
    a11, a12, b0q, b1q, a21, a22, b0v, b1v = c
    b = np.stack([b1q, b0q - a22 * b1q + a12 * b1v, -a22 * b0q + a12 * b0v])
    a = np.stack([np.ones_like(a11), -(a11 + a22), a11 * a22 - a12 * a21])
    return b, a


def bearing_vertices(link: LinkModel) -> np.ndarray:
    """(N_vertices,) bool: corner nodes on the front bore and on the rear pin where the
    neighbouring links bear (the surfaces the joint forces act on)."""
    nodes, g = link.mesh.nodes, link.geometry
    (xr, yr), (xf, yf) = link.mesh.pin_centres
    out = np.zeros(len(nodes), dtype=bool)
    for xc, yc in ((xr, yr), (xf, yf)):
        r = np.hypot(nodes[:, 0] - xc, nodes[:, 1] - yc)
        out |= (np.abs(r - g.pin_radius) < 1e-7) & (np.abs(nodes[:, 2]) <= g.z_inner_rail[1] + 1e-9)
    return out


def reference_conditions(link: LinkModel, row) -> None:
    """First six frequencies of the link free-free (used) and with both pin bearing surfaces clamped."""
    from track_fe import solid_modes
    m = link.config.material
    fixed = np.zeros(link.mesh.nodes.shape, dtype=bool)
    fixed[bearing_vertices(link)] = True
    f_cl, _ = solid_modes(link.mesh.nodes, link.mesh.hexes, m.youngs_modulus, m.poisson_ratio, m.density, fixed, 6)
    paper = (600.27, 633.47, 875.96, 876.94, 1439.16, 1726.65)
    row("first six modes, paper (Hz)", " ".join(f"{f:.0f}" for f in paper))
    row("first six modes, free-free (used) (Hz)", " ".join(f"{f:.0f}" for f in link.frequencies_hz[:6]))
    row("first six modes, both pin bearing surfaces clamped (Hz)", " ".join(f"{f:.0f}" for f in f_cl))


def moving_roller(link: LinkModel, zeta: float, dt: float = 4e-4, speed: float = 1.17, force: float = 4e4):
    """Peak von Mises (Pa) at rail_top_mid of one link while a roller crosses its running surface
    at ``speed`` m/s (force switched on over 2 ms as it arrives), the link resting on its grousers
    (ground reactions balance it). Returns (peak dynamic, peak static)."""
    from track_fe.synthetic import LINKS
    e = link.monitored_names.index("rail_top_mid")
    n_mon = len(link.monitored_elements)
    est = StressEstimator(link, links=[13], dt=dt, zeta=zeta)
    gx = link.mesh.grouser_tips[:, 0]
    L = 0.17
    T = L / speed + 0.02
    bodies = {k: np.zeros(54) for k in ("x", "y", "theta", "vx", "vy", "omega", "ax", "ay", "alpha")}
    bodies["body_id"] = np.arange(1, 55)
    joints = {"body_i": LINKS, "body_j": np.roll(LINKS, -1), **{k: np.zeros(42) for k in ("fx", "fy", "fx_local",
                                                                                         "fy_local")}}
    peak_d = peak_s = 0.0
    for k in range(int(T / dt)):
        t = k * dt
        x = -L / 2 + speed * t
        on = min(1.0, t / 2e-3) if x <= L / 2 else max(0.0, 1 - (x - L / 2) / (speed * 2e-3))
        F = force * on
        xr = min(x, L / 2)
        w = np.array([1 / 3, 1 / 3, 1 / 3]) + np.array([-0.5, 0, 0.5]) * xr / (gx[2] - gx[0]) * 2 / 1.0 * 0.5
        contacts = {"link_id": np.full(4, 13), "partner_id": np.array([5, 1, 1, 1]),
                    "px": np.array([xr, *gx]), "py": np.zeros(4), "fx": np.zeros(4),
                    "fy": np.array([-F, *(F * w)])}
        d = est.update(bodies, contacts, joints, k)["von_mises"][e::n_mon][0]
        s = est.static(bodies, contacts, joints)["von_mises"][e::n_mon][0]
        peak_d, peak_s = max(peak_d, d), max(peak_s, s)
    return peak_d, peak_s


def damping_study(link: LinkModel, row) -> None:
    for z in (0.0, 0.01, 0.03):
        d, s = moving_roller(link, z)
        row(f"roller crossing at 1.17 m/s, 40 kN: peak vM rail_top_mid, zeta {z}", f"{d / 1e6:.1f} MPa "
            f"(static {s / 1e6:.1f}, ratio {d / s:.3f})")


def static_monitor_stresses(**mesh) -> tuple[int, np.ndarray]:
    """(elements, stresses (2 loads, n_mon, 6) Pa per N) of the monitored elements, inertia
    relief, for a unit downward roller force at x = 0 and a unit upward ground force on the middle
    grouser, on the mesh of link_fe.yaml with ``mesh`` fields of LinkGeometry overridden."""
    from track_fe.config import load_link_fe_config
    from track_fe.link import _inertia_relief_solve, monitor_point
    from track_fe.loads import ground_distributions, rail_distributions, vector_load
    from track_fe.mesh import build_link_mesh, element_at, geometry_from_config
    from track_fe.solid import assemble, factorize, mass_properties, rigid_modes, stress_operator
    from track_sim.config import load_vehicle_config
    fe, _ = load_link_fe_config(REPO / "config" / "link_fe.yaml")
    chain = load_vehicle_config(REPO / "config" / "vehicle.yaml")[0].chain
    mat = fe.material
    pin = build_link_mesh(geometry_from_config(fe, chain, **mesh))
    lm = pin.shifted(mass_properties(pin.nodes, pin.hexes, mat.density)["com"])
    sol = assemble(lm.nodes, lm.hexes, mat.youngs_modulus, mat.poisson_ratio, mat.density)
    sft = (2 * np.pi * fe.modal.shift_hz) ** 2
    solve = factorize(sol.K + sft * sol.M)
    names = [x.strip() for x in fe.monitor.elements.split(",")]
    mon = np.array([element_at(lm, monitor_point(lm, nm)) for nm in names])
    pts = np.array([monitor_point(lm, nm) for nm in names])
    S = sp.vstack((stress_operator(sol.basis, mon, mat.youngs_modulus, mat.poisson_ratio),
                   stress_operator(sol.basis, mon, mat.youngs_modulus, mat.poisson_ratio, points=pts)))
    F = np.column_stack((vector_load(rail_distributions(sol.basis, lm, np.array([0.0]))[:, 0], [0.0, -1.0]),
                         vector_load(ground_distributions(sol.basis, lm)[:, 1], [0.0, 1.0])))
    U = _inertia_relief_solve(solve, sol.M, rigid_modes(sol.doflocs), sft, F)
    return len(lm.hexes), (S @ U).T.reshape(2, 2, len(names), 6)        # (load, average|point, element, comp)


def sensitivity(row) -> None:
    """Base mesh vs a mesh with twice the cells in x-y and twice the slabs (the rails keep two
    slabs across each width)."""
    n0, s0 = static_monitor_stresses()
    n1, s1 = static_monitor_stresses(n_side=12, n_plate_rows=2, n_grouser_rows=4, n_z_centre=2, n_z_overhang=6)
    names = ("rail_top_mid", "rail_bottom_mid", "plate_overhang_root")
    row("mesh sensitivity: elements base / refined", f"{n0} / {n1}")
    cases = (("roller at mid-span", 0, 0), ("ground, middle grouser", 1, 0), ("ground, middle grouser", 1, 2))
    for load, k, comp in cases:
        for e, nm in enumerate(names):
            for j, how in enumerate(("element average", "at the monitor point")):
                a, b = s0[k, j, e, comp], s1[k, j, e, comp]
                label = f"  {nm} {('sxx', 'syy', 'szz')[comp]}/N, {load}, {how}"
                row(label, f"{a:.0f} / {b:.0f} Pa ({b / a - 1:+.0%})")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--sensitivity", action="store_true", help="also the mesh study (a refined mesh, ~1-2 min)")
    args = ap.parse_args(argv)
    rows = []

    def row(what, value, target=""):
        rows.append((what, value, target))
        print(f"  {what:<62} {value:>26}  {target}", flush=True)

    cpu = platform.processor() or "?"
    try:
        cpu = next(ln.split(":", 1)[1].strip() for ln in open("/proc/cpuinfo") if ln.startswith("model name"))
    except (OSError, StopIteration):
        pass
    print(f"machine: {os.cpu_count()} cores, {cpu}; load average {os.getloadavg()[0]:.2f}; "
          f"python {platform.python_version()}, numpy {np.__version__}")

    # -- link model ------------------------------------------------------------------------------
    cfg = REPO / "config" / "link_fe.yaml"
    t_cold, link = best(lambda: LinkModel.from_yaml(cfg, cache=False), repeat=1 if args.quick else 2)
    LinkModel.from_yaml(cfg)                                   # make sure the cache exists
    t_warm, _ = best(lambda: LinkModel.from_yaml(cfg), repeat=5)
    row("link build + modal analysis, cold (no cache)", f"{t_cold:.2f} s wall, {link.meta['build_cpu_time']:.2f} s CPU",
        "target < 5 s")
    steps = ", ".join(f"{k} {v:.2f}" for k, v in link.meta["timings"].items())
    row("  of which (s)", steps)
    row("link model from the disk cache", f"{t_warm * 1e3:.0f} ms")
    m = link.n_modes
    omega = link.omega
    n_links = 42

    # -- ModalFilter stepping --------------------------------------------------------------------
    n_step = 2000 if args.quick else 20000
    P = np.random.default_rng(0).normal(size=(n_step, n_links, m))
    f = ModalFilter(omega, link.zeta, 1e-3)
    f.step(P[0])

    def stepping():
        for p in P:
            f.step(p)

    t, _ = best(stepping)
    row(f"ModalFilter.step, {n_links} links x {m} modes, per step", f"{t / n_step * 1e6:.2f} us")
    row("  mode-updates per second, stepping", f"{n_step * n_links * m / t:.3g}", "target >= 1e7")

    # -- ModalFilter.run vs lfilter ----------------------------------------------------------------
    n_run = 10000 if args.quick else 100000
    P = np.random.default_rng(1).normal(size=(n_run, n_links, m))
    t_run, Q = best(lambda: ModalFilter(omega, link.zeta, 1e-3).run(P), repeat=2)
    b, a = iir_coefficients(ModalFilter(omega, link.zeta, 1e-3))

    def with_lfilter():
        out = np.empty_like(P)
        for k in range(m):                 # one IIR per distinct mode, all links at once
            out[:, :, k] = lfilter(b[:, k], a[:, k], P[:, :, k], axis=0)
        return out

    t_lf, Qlf = best(with_lfilter, repeat=2)
    diff = np.max(np.abs(Qlf - Q)) / np.max(np.abs(Q))
    n_upd = n_run * n_links * m
    row(f"ModalFilter.run ({n_run} x {n_links * m})", f"{t_run:.3f} s = {n_upd / t_run:.3g} /s")
    row(f"scipy.signal.lfilter, same recursion ({n_run} x {n_links * m})", f"{t_lf:.3f} s = {n_upd / t_lf:.3g} /s")
    row("  run / lfilter speed ratio; max rel. difference", f"{t_lf / t_run:.2f}x; {diff:.1e}", "target >= 1x")

    # -- ModalFilter.run vs duhamel_simpson ------------------------------------------------------
    n_s = 20000 if args.quick else 100000
    Ps = np.sin(2 * np.pi * 50 * np.arange(1, n_s + 1) * 1e-4)[:, None]
    duhamel_simpson(omega[:1], link.zeta, 1e-4, Ps[:100])      # compile
    t_f, Qf = best(lambda: ModalFilter(omega[:1], link.zeta, 1e-4).run(Ps), repeat=5)
    t_s, Qs = best(lambda: duhamel_simpson(omega[:1], link.zeta, 1e-4, Ps), repeat=1)
    row(f"ModalFilter.run, one mode, N = {n_s}", f"{t_f * 1e3:.2f} ms")
    row(f"duhamel_simpson, one mode, N = {n_s}", f"{t_s:.2f} s")
    row("  speed ratio; max rel. difference", f"{t_s / t_f:.0f}x; {np.max(np.abs(Qs - Qf)) / np.max(np.abs(Qf)):.1e}",
        "target >= 1000x")

    # -- StressEstimator -------------------------------------------------------------------------
    insts = [synthetic_instant(scale=1 + 0.1 * np.sin(k), seed=k % 7) for k in range(200)]
    for groups in (False, True):
        est = StressEstimator(link, dt=1e-3, groups=groups)
        est.update(*insts[0], 0)

        def run_est(est=est, groups=groups):
            for k, inst in enumerate(insts):
                est.update(*inst, k + 1 + run_est.base, by_group=groups)
            run_est.base += len(insts)
        run_est.base = 0
        t, _ = best(run_est, repeat=3)
        label = "with 7 group banks, by_group=True" if groups else "total"
        row(f"StressEstimator.update, 42 links x {len(link.monitored_elements)} elements, {label}",
            f"{t / len(insts) * 1e6:.0f} us/instant", "target < 1 ms")
    est = StressEstimator(link, dt=1e-3)
    t, _ = best(lambda: [est.static(*inst) for inst in insts], repeat=3)
    row("StressEstimator.static (the paper's static analysis), 42 links", f"{t / len(insts) * 1e6:.0f} us/instant")
    reference_conditions(link, row)
    damping_study(link, row)
    if args.sensitivity:
        sensitivity(row)
    print(f"\nfirst frequencies (Hz): {np.round(link.frequencies_hz[:12], 1).tolist()}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
