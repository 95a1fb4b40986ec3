"""The modal reduction against a full-FE reference (test/helpers/full_fe.py: Newmark on the whole
link, inertia relief, Rayleigh damping on both sides), see bench/bench_fe_reference.py for the
tables and the convergence of the reference.

Cases (T1 = period of the first elastic mode): a unit roller force on the running surface at x = 0
(track_fe.loads.rail_distributions, -y) ramped linearly over 0.5, 1 and 5 T1 and held 2 T1
(reference dt 10 us: within 0.7 % of dt 2.5 us in the bench), applied as a step within one step of
5 us and held 2 T1 (reference dt 5 us: the same load ramped over 10 us moves by <= 0.8 % from dt
5 to 2.5 us at these points), and a 40 kN half-sine roller crossing the running surface at 1.17 m/s
(reference dt 400 us, within 0.3 % of dt 50 us). The reduction under test: the shipped
40 free-free modes plus 64 load-dependent Ritz vectors (track_fe.ritz, 4 Krylov blocks
from every unit load pattern of the estimator's tables), built by the product (LinkModel with
link_fe.yaml ``modal.ritz_vectors`` 64) and driven like the estimator (mode acceleration,
ModalFilter at the reference step). The shipped default (40 modes, no Ritz vectors) misses the
step by ~19 % at the rail top, like 20 modes (the README's reference paragraph).
"""

from __future__ import annotations

import numpy as np
import pytest
import yaml
from helpers.full_fe import (
    monitor_operator,
    newmark,
    rail_load,
    rail_loads,
    rayleigh,
    rayleigh_zeta,
    static_solve,
)
from helpers.reduced import mode_acceleration, ramp_weights, ratios, rel_errors, step_to_ramp

from track_fe import LinkModel, ModalFilter
from track_fe.solid import factorize

pytestmark = pytest.mark.slow

DT_RAMP, DT_STEP, DT_ROLL = 1e-5, 5e-6, 4e-4
HOLD = 2.0                                    # T1 held after the rise
TOL = 0.05
N_MODES_RITZ, N_RITZ, DEPTH = 40, 64, 4


@pytest.fixture(scope="module")
def model(config_dir, tmp_path_factory):
    """The link with 20 free-free modes (the method under test is modes + Ritz vectors against the
    full FE; the shipped config keeps 40 for the vehicle's contact transients)."""
    data = yaml.safe_load((config_dir / "link_fe.yaml").read_text())
    data["modal"]["n_modes"]["value"] = 20
    data["vehicle_config"]["value"] = str(config_dir / "vehicle.yaml")
    path = tmp_path_factory.mktemp("link20") / "link_fe.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    link = LinkModel.from_yaml(path)
    s = link.solid
    f1 = float(link.frequencies_hz[0])
    return {"link": link, "K": s.K, "M": s.M, "R": link.rigid_modes, "S": monitor_operator(link), "T1": 1 / f1,
            "damping": rayleigh(0.01, f1, float(link.frequencies_hz[19])), "f": rail_load(link, 0.0),
            "H": link.static_influence.reshape(link.n_dofs, -1)}


@pytest.fixture(scope="module")
def reduction(config_dir, tmp_path_factory):
    """The chosen reduction, as the product builds it: a LinkModel of the shipped 40 modes with
    ``modal.ritz_vectors`` 64 in ``DEPTH`` blocks (link_fe.yaml). Returns (omega, V). (20 modes +
    64 were within 3.4 % until the rail's cranks were blended, whose two-line unit loads change
    the Ritz vectors' load patterns: 5.5 % on the step; 40 + 64: 3.3 %.)"""
    data = yaml.safe_load((config_dir / "link_fe.yaml").read_text())
    data["modal"]["n_modes"]["value"] = N_MODES_RITZ
    data["modal"]["ritz_vectors"] = {"value": N_RITZ, "unit": "-", "source": "assumed: test"}
    data["modal"]["ritz_blocks"] = {"value": DEPTH, "unit": "-", "source": "assumed: test"}
    data["vehicle_config"]["value"] = str(config_dir / "vehicle.yaml")
    path = tmp_path_factory.mktemp("link40ritz") / "link_fe.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    link = LinkModel.from_yaml(path)
    assert link.meta.get("ritz_vectors", N_RITZ) == N_RITZ and link.n_modes == N_MODES_RITZ + N_RITZ
    return link.omega, link.modes


def _probe_modes(link, f) -> np.ndarray:
    """Three of modes 2-10 that the load drives most (largest static modal response |p| / w^2);
    mode 1 is left out: its Rayleigh ratio is exactly the config's 1 %."""
    p = link.modes[:, 1:10].T @ f
    return 1 + np.argsort(np.abs(p) / link.omega[1:10] ** 2)[::-1][:3]


@pytest.fixture(scope="module")
def step_run(model):
    """Newmark response to the roller force at x = 0 applied within one 5 us step: stresses at the
    monitored points and the M-projections phi_k^T M u on three modes (:func:`_probe_modes`)."""
    link, M = model["link"], model["M"]
    a, b = model["damping"]
    n = 1 + int(round(HOLD * model["T1"] / DT_STEP))
    Phi3 = link.modes[:, _probe_modes(link, model["f"])]
    out = np.vstack((model["S"].toarray(), np.asarray(M @ Phi3).T))
    solve = factorize((1 + 2 * b / DT_STEP) * model["K"] + (4 / DT_STEP**2 + 2 * a / DT_STEP) * M)
    res = newmark(model["K"], M, DT_STEP, n, lambda i: model["f"] * (i >= 1), out, R=model["R"],
                  damping=model["damping"], solve=solve)
    return {"y": res.y[:, :, 0], "n": n, "solve": solve, "rigid": res.rigid, "out": out}


@pytest.fixture(scope="module")
def ramp_run(model):
    """Newmark response (stresses) to the same force applied within one 10 us step, held for
    5 + 2 T1: every ramp follows by superposition (exact for Newmark, shown in the bench)."""
    n = int(round(5 * model["T1"] / DT_RAMP)) + int(round(HOLD * model["T1"] / DT_RAMP))
    res = newmark(model["K"], model["M"], DT_RAMP, n, lambda i: model["f"] * (i >= 1), model["S"], R=model["R"],
                  damping=model["damping"])
    return res.y[:, :, 0]


@pytest.fixture(scope="module")
def roll_run(model):
    link = model["link"]
    P = link.chain.pitch / 2
    xg = np.arange(-P, P + 1e-9, 1e-3) - link.com_pin_frame[0]
    T = (xg[-1] - xg[0]) / 1.17
    n = int(round(T / DT_ROLL))
    t = np.arange(n + 1) * DT_ROLL
    u = np.clip(1.17 * t / 1e-3, 0, len(xg) - 1 - 1e-12)
    i = u.astype(int)
    W = np.zeros((n + 1, len(xg)))
    F = 4e4 * np.maximum(np.sin(np.pi * t / T), 0.0)
    F[0] = 0.0
    W[np.arange(n + 1), i] = (1 - (u - i)) * F
    W[np.arange(n + 1), i + 1] += (u - i) * F
    Dv = rail_loads(link, xg)
    res = newmark(model["K"], model["M"], DT_ROLL, n, lambda k: Dv @ W[k], model["S"], R=model["R"],
                  damping=model["damping"])
    return {"y": res.y[:, :, 0], "W": W, "Dv": Dv, "S0": np.asarray(Dv.T @ model["H"])}


def _reduced(model, w, V, dt, W, D, S0):
    return mode_acceleration(w, rayleigh_zeta(*model["damping"], w), dt, W, np.asarray(D.T @ V), S0,
                             (model["S"] @ V).T)


def _cases(model, ramp_run, step_run, roll_run, w, V):
    """{case: (n_mon, 4) relative errors of vM peak, vM end, comp peak, comp end}."""
    ss = model["H"].T @ model["f"]
    f = model["f"][:, None]
    out = {}
    for name, rise in (("ramp 0.5 T1", 0.5), ("ramp 1 T1", 1.0), ("ramp 5 T1", 5.0)):
        nr = int(round(rise * model["T1"] / DT_RAMP))
        n_end = nr + int(round(HOLD * model["T1"] / DT_RAMP))
        fe = ratios(step_to_ramp(ramp_run.reshape(len(ramp_run), -1, 6), nr)[: n_end + 1], ss.reshape(-1, 6), n_end)
        sig = _reduced(model, w, V, DT_RAMP, ramp_weights(n_end, nr)[:, None], f, ss[None])
        out[name] = (ratios(sig.reshape(n_end + 1, -1, 6), ss.reshape(-1, 6), n_end), fe)
    n = step_run["n"]
    fe = ratios(step_run["y"][:, :18].reshape(n + 1, -1, 6), ss.reshape(-1, 6), n)
    sig = _reduced(model, w, V, DT_STEP, ramp_weights(n, 1)[:, None], f, ss[None])
    out["step"] = (ratios(sig.reshape(n + 1, -1, 6), ss.reshape(-1, 6), n), fe)
    W, S0 = roll_run["W"], roll_run["S0"]
    st = (W @ S0).reshape(len(W), -1, 6)
    mid = (len(W) - 1) // 2
    fe = ratios(roll_run["y"].reshape(len(W), -1, 6), st, mid)
    sig = _reduced(model, w, V, DT_ROLL, W, roll_run["Dv"], S0)
    out["rolling"] = (ratios(sig.reshape(len(W), -1, 6), st, mid), fe)
    return {k: rel_errors(red, ref) for k, (red, ref) in out.items()}, out


def test_static_limit_is_the_inertia_relief_solve(model, ramp_run):
    """The full FE's static solution (saddle-point solve, no shift, no iteration) gives the
    estimator's inertia-relief stresses H^T f; the Newmark run settles on it after a slow ramp."""
    link, f = model["link"], model["f"]
    u = static_solve(model["K"], model["M"], model["R"], f)
    fe = model["S"] @ u
    scale = np.abs(fe).max()
    assert np.abs(fe - model["H"].T @ f).max() < 1e-8 * scale
    assert np.abs(fe.reshape(-1, 6) - link.monitored_stresses(link.static_displacement(f))).max() < 1e-8 * scale
    assert np.abs(fe - link.monitored_stresses(u).ravel()).max() < 1e-10 * scale     # same stress operator
    # the reference's own static limit: end of the 5 T1 ramp (2 T1 after it), residual ringing < 1 %
    nr = int(round(5 * model["T1"] / DT_RAMP))
    n_end = nr + int(round(HOLD * model["T1"] / DT_RAMP))
    y = step_to_ramp(ramp_run, nr)[n_end]
    big = np.abs(fe) > 0.2 * scale
    assert np.all(np.abs(y[big] / fe[big] - 1) < 0.01), y[big] / fe[big]


def test_reference_projected_on_modes_is_the_modal_filter(model, step_run):
    """phi_k^T M u(t) of the full-FE run = the single-mode response of the ModalFilter with the
    Rayleigh damping ratio of that mode: Newmark, inertia relief and damping agree with the modal
    side (Newmark's period error at 5 us is < 1e-4 for these modes)."""
    link = model["link"]
    k = _probe_modes(link, model["f"])
    w = link.omega[k]
    zeta = rayleigh_zeta(*model["damping"], w)
    p = link.modes[:, k].T @ model["f"]
    n = step_run["n"]
    P = ramp_weights(n, 1)[1:, None] * p[None]
    q = ModalFilter(w, zeta, DT_STEP).run(P)
    q_fe = step_run["y"][1:, 18:]
    err = np.abs(q_fe - q).max(axis=0) / np.abs(q).max(axis=0)            # per mode
    assert np.all(err < 2e-3), err
    # with another damping (constant 1 %, the config's) they no longer agree
    q1 = ModalFilter(w, 0.01, DT_STEP).run(P)
    err1 = np.abs(q_fe - q1).max(axis=0) / np.abs(q1).max(axis=0)
    assert np.all(err1 > 5 * err), (err, err1)
    assert step_run["rigid"] < 1e-6


def test_raw_load_with_rigid_motion_removed_equals_inertia_relief(model, step_run):
    """Applying the unbalanced load (the link accelerates as a rigid body) and projecting the rigid
    motion out gives the same stresses as applying it with its inertia relief."""
    raw = newmark(model["K"], model["M"], DT_STEP, 100, lambda i: model["f"] * (i >= 1), step_run["out"], R=model["R"],
                  damping=model["damping"], relief=False, solve=step_run["solve"])
    ref = step_run["y"][:101]
    assert raw.rigid > 1e-3                                    # it did move as a rigid body
    assert np.abs(raw.y[:, :, 0] - ref).max() < 1e-6 * np.abs(ref).max()


def test_ritz_vectors_are_modes_of_the_augmented_basis(model, reduction):
    link, K, M, R = model["link"], model["K"], model["M"], model["R"]
    w, V = reduction
    m = N_MODES_RITZ
    Ve, we = V[:, m:], w[m:]
    assert Ve.shape[1] == N_RITZ
    assert np.allclose(w[:link.n_modes], link.omega)           # the same lowest modes (up to sign)
    assert np.allclose(Ve.T @ (M @ Ve), np.eye(N_RITZ), atol=1e-8)
    assert np.allclose(Ve.T @ (K @ Ve), np.diag(we**2), atol=1e-8 * we.max() ** 2)
    assert np.abs(V[:, :m].T @ (M @ Ve)).max() < 1e-8
    assert np.abs(R.T @ (M @ Ve)).max() < 1e-8 * np.abs(R.T @ (M @ R)).max() ** 0.5
    assert we.min() > w[m - 1]                                 # above the retained modes


def test_chosen_reduction_within_5_percent(model, reduction, ramp_run, step_run, roll_run):
    """40 modes + 64 Ritz vectors: every case, every monitored point, von Mises and dominant
    component, peak and end of the window, within 5 % of the full FE."""
    err, _ = _cases(model, ramp_run, step_run, roll_run, *reduction)
    worst = {k: float(np.abs(e).max()) for k, e in err.items()}
    print("\nchosen reduction, worst relative error per case:", {k: f"{v:.1%}" for k, v in worst.items()})
    assert all(v < TOL for v in worst.values()), worst


def test_plain_20_modes_fail_the_step_but_not_the_ramps(model, ramp_run, step_run, roll_run):
    """20 modes alone: right for the ramps and the rolling roller, but the step
    overshoot at the rail top is missed (it lives in modes above 4 kHz)."""
    link = model["link"]
    err, out = _cases(model, ramp_run, step_run, roll_run, link.omega, link.modes)
    worst = {k: float(np.abs(e).max()) for k, e in err.items()}
    print("\n20 modes, worst relative error per case:", {k: f"{v:.1%}" for k, v in worst.items()})
    assert worst["step"] > 2 * TOL, worst
    red, fe = out["step"]
    assert fe["vm_peak"][0] > 1.15 and red["vm_peak"][0] < 1.05          # rail top: FE overshoots, 20 modes do not
    for k in ("ramp 0.5 T1", "ramp 1 T1", "ramp 5 T1", "rolling"):
        assert worst[k] < TOL, (k, worst)
