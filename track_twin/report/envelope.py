"""The paper's question asked of one recording: is a static analysis conservative here?

:func:`scenario_summary` (scenario name, bag) computes, per monitored point, over every link and
every integration step of the bag's /track/link_loads (:class:`track_fe.steps.StepPass`), the
largest dynamic von Mises stress, where (link, region) and when it occurs, the static analysis at
that instant and its largest value at any instant, and the dynamic amplification (peak dynamic /
peak static), for two pairs:

* ``free-free``: the estimator's model (inertia-relief statics of the contact and joint forces
  against the mode-acceleration dynamic stress of every load);
* ``supported``: the paper-consistent pair, the link held as in the paper's Fig. 14
  (:mod:`track_fe.supports`): supported statics with inertia neglected, against the supported
  modal solution of every load (:class:`track_fe.supported.SupportedLinkModel`).

It also runs the artefact table (:mod:`track_fe.artefacts`) on the link of the supported pair's
largest stress at the first monitored point, and measures the conditions of the run from the bag
(speed, distance, peak roller force, the fastest roller-load change in periods of the first
mode, and the same for the ground's force on a link). The first step of the free-free pass at
every sample is checked against the bag's own /track/link_stress (the estimator's output):
``consistency``. A ``window`` (t0, t1) reports the peaks and the conditions over that phase of
the run only (a drawbar pull, an obstacle); the passes still run from the bag's start, so the
window opens on the history before it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from track_core.contract import CHASSIS, GROUND, STATE_TOPICS
from track_fe import StressEstimator
from track_fe.artefacts import VARIANTS, variant_stresses
from track_fe.link_loads import block_steps
from track_fe.steps import StepPass
from track_fe.stress import von_mises
from track_fe.supported import SupportedLinkModel
from track_twin.bag.errors import MissingTopicsError
from track_twin.report.cycle import REGIONS, regions
from track_twin.report.data import LOADS_TOPIC, STRESS_TOPIC, ReportInputError, read_bag
from track_twin.report.recompute import ROLLERS, load_configs

__all__ = ["PointPeak", "ArtefactRow", "ScenarioSummary", "scenario_summary", "PAIRS"]

PAIRS = ("free-free", "supported")
"""The two static/dynamic pairs (see the module doc)."""


@dataclass(frozen=True)
class PointPeak:
    """Static vs dynamic at one monitored point over a run (stresses Pa, times s)."""

    point: str
    dynamic: float              # largest dynamic von Mises, any link, any step after the warm-up
    link: int                   # where
    t: float                    # when
    region: str                 # the link's region then
    static_then: float          # the static analysis at that link and step
    static_peak: float          # the largest static analysis, any link, any step after the warm-up
    static_link: int
    static_t: float

    @property
    def amplification(self) -> float:
        """Peak dynamic / peak static (-)."""
        return self.dynamic / self.static_peak if self.static_peak > 0 else float("nan")

    @property
    def under(self) -> float:
        """How much the peak static analysis underestimates the peak dynamic stress (-)."""
        return 1.0 - self.static_peak / self.dynamic if self.dynamic > 0 else float("nan")

    @property
    def under_then(self) -> float:
        """How much the static analysis of the peak's instant underestimates it (-)."""
        return 1.0 - self.static_then / self.dynamic if self.dynamic > 0 else float("nan")


@dataclass(frozen=True)
class ArtefactRow:
    """One variant of the artefact table on one link: per monitored point, peak dynamic / peak
    static over the bag, and dynamic / static at the instant of the link's largest roller force."""

    variant: str
    peak_ratio: tuple[float, ...]
    instant_ratio: tuple[float, ...]
    samples: int


@dataclass
class ScenarioSummary:
    """The paper's question for one (scenario, bag); see the module doc."""

    name: str
    bag: Path
    points: tuple[str, ...]
    pairs: dict[str, list[PointPeak]]
    conditions: dict[str, float]
    given: dict[str, str] = field(default_factory=dict)        # conditions stated by the caller
    artefact_link: int = 0
    artefact_instant: float = float("nan")
    artefacts: list[ArtefactRow] = field(default_factory=list)
    frequencies: dict[str, tuple[float, ...]] = field(default_factory=dict)   # first modes, Hz
    support_kind: str = ""
    consistency: float = float("nan")        # max |pass - bag| / max bag of the free-free von Mises
    steps: int = 0
    window: tuple[float, float] | None = None  # the analysed interval of sim time (s); None: the whole run


def _time_of(data, steps, dt: float) -> np.ndarray:
    """t (s) of positions in the bag's step numbering (float: a sub-step's row ends between two)."""
    return data.t[0] + (np.asarray(steps) - int(data.step[0])) * dt


def _step_times(data) -> tuple[np.ndarray, float]:
    """(t of every step from the first block's first step, the step length s)."""
    dt = float(data.loads[0]["dt"])
    first = int(data.step[0]) - block_steps(data.loads[0]) + 1
    return _time_of(data, np.arange(first, int(data.step[-1]) + 1), dt), dt


def _warmup_time(model, data, dt: float) -> float:
    """The estimator's warm-up window (s) for this model (its lowest mode and damping)."""
    return StressEstimator(model, links=[int(data.loads[0]["link_id"][0])], dt=data.sample_dt,
                           step_dt=dt).warmup_time


def _in_window(t: np.ndarray, window: tuple[float, float] | None) -> np.ndarray:
    """Which instants ``t`` (s) lie in ``window`` (t0, t1), ends included (all if None)."""
    if window is None:
        return np.ones(np.shape(t), dtype=bool)
    return (t >= window[0] - 1e-12) & (t <= window[1] + 1e-12)


def _peaks(h, links, t, warm: float, reg, sample_t, names, window=None) -> list[PointPeak]:
    """The :class:`PointPeak` of each monitored point of a pass's history ``h`` (its rows after
    the warm-up and in ``window``)."""
    keep = (t >= t[0] + warm - 1e-12) & _in_window(t, window)
    out = []
    for j, name in enumerate(names):
        d = np.where(keep[:, None], h.vm_dynamic[:, :, j], -np.inf)
        s = np.where(keep[:, None], h.vm_static[:, :, j], -np.inf)
        k, li = np.unravel_index(int(np.argmax(d)), d.shape)
        ks, ls = np.unravel_index(int(np.argmax(s)), s.shape)
        si = min(int(np.searchsorted(sample_t, t[k] - 1e-12)), reg.shape[0] - 1)
        out.append(PointPeak(name, float(d[k, li]), int(links[li]), float(t[k]), REGIONS[reg[si, li]],
                             float(h.vm_static[k, li, j]), float(s[ks, ls]), int(links[ls]), float(t[ks])))
    return out


def _consistency(h, data, links, names) -> float:
    """Largest |von Mises of the pass - the bag's /track/link_stress| at the samples, relative to
    the bag's largest (NaN if the bag has no common entries)."""
    if not data.stress_present.any():
        return float("nan")
    idx = np.searchsorted(h.step, data.step)
    worst, top = 0.0, 0.0
    for j in range(len(names)):
        for li, link in enumerate(links):
            hit = np.flatnonzero(data.stress_link == link)
            if hit.size <= j:
                continue
            bag = data.stress["von_mises"][data.stress_present, hit[j]]
            mine = h.vm_dynamic[idx[data.stress_present], li, j]
            worst = max(worst, float(np.max(np.abs(bag - mine))))
            top = max(top, float(np.max(bag)))
    return worst / top if top > 0 else float("nan")


def _contact_rates(data, dt: float, groups, window=None) -> list[tuple[float, float]]:
    """Per group of contact partners in ``groups``: (largest contact force from those partners on
    any link (N, the magnitude of each contact summed per link), the largest change of that force
    in one step divided by the step (N/s)), from every step of /track/link_loads (in ``window``);
    one pass over the steps for all groups."""
    peak, rate = np.zeros(len(groups)), np.zeros(len(groups))
    prev = None
    for i, b in enumerate(data.loads):
        ce, lo = np.asarray(b["contact_end"]), 0
        n_links = b["link_id"].size
        first = int(b["link_id"][0])
        div = np.asarray(b.get("divisions", ()), dtype=np.int64)
        rows = np.cumsum(1.0 / div) if div.size else np.arange(1.0, int(b["n_steps"]) + 1)
        inside = _in_window(_time_of(data, int(data.step[i]) - block_steps(b) + rows, dt), window)
        for k in range(int(b["n_steps"])):
            sl = slice(lo, int(ce[k]))
            lo = int(ce[k])
            if not inside[k]:
                prev = None
                continue
            partner, link = b["contact_partner_id"][sl], b["contact_link_id"][sl] - first
            force = np.hypot(b["fx"][sl], b["fy"][sl])
            f = np.zeros((len(groups), n_links))
            for g, partners in enumerate(groups):
                sel = np.isin(partner, partners)
                np.add.at(f[g], link[sel], force[sel])
            peak = np.maximum(peak, f.max(axis=1))
            if prev is not None:
                rate = np.maximum(rate, np.abs(f - prev).max(axis=1) / (dt / (int(div[k]) if div.size else 1)))
            prev = f
    return [(float(p), float(r)) for p, r in zip(peak, rate, strict=True)]


def _conditions(data, t: np.ndarray, dt: float, f1: float, window=None) -> dict[str, float]:
    """What the bag says about the run (or its ``window``): duration (s), distance (m), mean speed
    (km/h), peak roller force (N), the fastest roller-load change as the time to ramp the peak at
    that rate (s) and in periods of the free-free first mode (-), and the same of the ground's
    force on a link (grouser tips and stones: how fast an obstacle loads a link)."""
    ch = data.body(CHASSIS)
    inside = _in_window(np.asarray(data.t), window)
    x, y = np.asarray(ch["x"])[inside], np.asarray(ch["y"])[inside]
    dist = float(np.sum(np.hypot(np.diff(x), np.diff(y))))
    tw = t[_in_window(t, window)]
    dur = float(tw[-1] - tw[0])
    (peak, rate), (g_peak, g_rate) = _contact_rates(data, dt, (ROLLERS, (GROUND,)), window)
    ramp = peak / rate if rate > 0 else float("inf")
    g_ramp = g_peak / g_rate if g_rate > 0 else float("inf")
    return {"duration_s": dur, "distance_m": dist, "speed_kmh": 3.6 * dist / dur if dur > 0 else float("nan"),
            "peak_roller_force_N": peak, "fastest_ramp_s": ramp, "fastest_ramp_periods": ramp * f1,
            "peak_ground_force_N": g_peak, "fastest_ground_ramp_s": g_ramp, "fastest_ground_ramp_periods": g_ramp * f1}


def _artefacts(model, h, t, data, link: int, names) -> tuple[list[ArtefactRow], float]:
    """Every variant of :data:`track_fe.artefacts.VARIANTS` on one link's histories; the instant
    (s) of its largest roller force."""
    roll = data.contact_sum(link, ROLLERS)
    t_inst = float(data.t[int(np.argmax(roll))])
    psi = model.stress_shapes.reshape(model.n_modes, -1)
    rows = []
    n_mon = len(names)
    for v in VARIANTS:
        tt, sig, st = variant_stresses(v, t, h.p[:, 0], h.s_all[:, 0], h.s_static[:, 0], model.omega, model.zeta, psi)
        vd, vs = von_mises(sig.reshape(-1, n_mon, 6)), von_mises(st.reshape(-1, n_mon, 6))
        i = min(int(np.searchsorted(tt, t_inst - 1e-12)), tt.size - 1)
        rows.append(ArtefactRow(v.name, tuple(float(x) for x in vd.max(0) / np.maximum(vs.max(0), 1e-30)),
                                tuple(float(x) for x in vd[i] / np.maximum(vs[i], 1e-30)), int(tt.size)))
    return rows, t_inst


def _read(bag):
    """The bag's state topics and per-step loads (and its stresses if recorded)."""
    try:
        data = read_bag(bag, topics=(*STATE_TOPICS, LOADS_TOPIC, STRESS_TOPIC))
    except MissingTopicsError as e:                          # no /track/link_stress: the loads suffice
        if STRESS_TOPIC not in str(e):
            raise
        data = read_bag(bag, topics=(*STATE_TOPICS, LOADS_TOPIC))
    if data.loads is None:
        raise ReportInputError(f"{data.path}: /track/link_loads does not cover every sample (the envelope analysis "
                               "needs every integration step's loads)")
    return data


def _check_window(data, t: np.ndarray, warm: float, window) -> None:
    """ReportInputError unless ``window`` holds a step after the warm-up of the bag."""
    if window is None:
        return
    t0, t1 = window
    if not (t0 < t1 and np.any(_in_window(t, window) & (t >= t[0] + warm - 1e-12))):
        raise ReportInputError(f"{data.path}: window {t0:g}-{t1:g} s holds no step after the estimator's warm-up "
                               f"(the bag: t {t[0]:.3f}-{t[-1]:.3f} s, warm-up {warm:.3f} s)")


def scenario_summary(name: str, bag, cfg=None, given: dict[str, str] | None = None, data=None,
                     progress=None, window: tuple[float, float] | None = None) -> ScenarioSummary:
    """The paper's question for the recording ``bag`` of scenario ``name`` (see the module doc).
    ``cfg``: :func:`track_twin.report.recompute.load_configs` (default: the project's configs);
    ``given``: conditions of the scenario as its definition states them (printed with the
    answer); ``data``: the bag already read (BagData with loads); ``window``: (t0, t1) s of sim
    time, the interval whose peaks and conditions are reported (a phase of the run: a pull, an
    obstacle); the modal passes still run over the whole bag, so the window's start carries the
    history before it."""
    cfg = load_configs() if cfg is None else cfg
    data = _read(bag) if data is None else data
    ff = cfg.link
    sup = SupportedLinkModel.from_link(ff)
    t, dt = _step_times(data)
    warm = {pair: _warmup_time(model, data, dt) for pair, model in zip(PAIRS, (ff, sup))}
    _check_window(data, t, warm["free-free"], window)
    links = np.asarray(cfg.numbering.links)
    reg = regions(data, cfg.veh)
    names = ff.monitored_names
    summary = ScenarioSummary(name, Path(data.path), names, {},
                              _conditions(data, t, dt, ff.frequencies_hz[0], window), dict(given or {}),
                              support_kind=sup.kind, frequencies={"free-free": tuple(ff.frequencies_hz[:6]),
                                                                  "supported": tuple(sup.frequencies_hz[:6])},
                              steps=int(t.size), window=window)
    for pair, model in zip(PAIRS, (ff, sup)):
        # every row: the sub-steps of a redone step are instants too (a peak between steps counts)
        h = StepPass(model, links, dt, cfg.gravity, cfg.numbering.first_link, rows=True).run(
            data.loads, data.step, progress)
        n_steps = np.unique(np.ceil(h.step - 1e-9)).size
        if n_steps != t.size:
            raise ReportInputError(f"{data.path}: /track/link_loads has gaps ({n_steps} steps for {t.size})")
        summary.pairs[pair] = _peaks(h, links, _time_of(data, h.step, dt), warm[pair], reg, data.t, names, window)
        if pair == "free-free":
            summary.consistency = _consistency(h, data, links, names)
    link = summary.pairs["supported"][0].link
    h = StepPass(sup, [link], dt, cfg.gravity, cfg.numbering.first_link, keep=(link,)).run(data.loads, data.step)
    summary.artefact_link = link
    summary.artefacts, summary.artefact_instant = _artefacts(sup, h, t, data, link, names)
    return summary
