"""Markdown of the envelope analysis (:mod:`track_twin.report.envelope`) over one or many
(scenario, bag) summaries, ending with an answer generated from the numbers."""

from __future__ import annotations

import math

from track_twin.report.claims import SIGNIFICANT
from track_twin.report.envelope import PAIRS, ScenarioSummary

__all__ = ["pairs_table", "artefact_table", "conditions_table", "answer", "artefact_answer", "envelope_section"]

MPA = 1e-6
PAIR_NAMES = {"free-free": "free-free: inertia-relief statics vs mode-acceleration dynamics (the estimator)",
              "supported": "supported as the paper's Fig. 14: statics with inertia neglected vs the supported modal "
                           "solution"}


def _table(head, rows) -> str:
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    return "\n".join(lines + ["| " + " | ".join(str(c) for c in r) + " |" for r in rows])


def _window_text(s: ScenarioSummary) -> str:
    """The analysed interval: the whole run or the summary's window."""
    return "the whole run" if s.window is None else f"t {s.window[0]:g}-{s.window[1]:g} s"


def conditions_table(summaries: list[ScenarioSummary]) -> str:
    """The runs' measured conditions (over the analysed interval), one row per scenario."""
    rows = []
    for s in summaries:
        c = s.conditions
        given = "; ".join(f"{k} {v}" for k, v in s.given.items()) or "-"
        rows.append((s.name, f"`{s.bag.name}`", _window_text(s), f"{c['duration_s']:.2f}", f"{c['speed_kmh']:.2f}",
                     f"{c['peak_roller_force_N'] / 1e3:.1f}", f"{c['fastest_ramp_s'] * 1e3:.2f}",
                     f"{c['fastest_ramp_periods']:.1f}", f"{c['peak_ground_force_N'] / 1e3:.1f}",
                     f"{c['fastest_ground_ramp_s'] * 1e3:.2f}", f"{c['fastest_ground_ramp_periods']:.1f}", given))
    return _table(("scenario", "bag", "analysed", "duration (s)", "mean speed (km/h)", "peak roller force (kN)",
                   "fastest roller-load ramp (ms)", "... in periods of mode 1", "peak ground force on a link (kN)",
                   "fastest ground-load ramp (ms)", "... in periods of mode 1", "stated conditions"), rows)


def pairs_table(summaries: list[ScenarioSummary]) -> str:
    """Per scenario, pair and monitored point: the peak dynamic stress, where and when, the static
    analysis then and at its own peak, the amplification and the underestimate."""
    rows = []
    for s in summaries:
        for pair in PAIRS:
            for p in s.pairs[pair]:
                rows.append((s.name, pair, p.point, f"{p.dynamic * MPA:.3f}", f"link {p.link}, {p.region}",
                             f"{p.t:.4f}", f"{p.static_then * MPA:.3f}",
                             f"{p.static_peak * MPA:.3f} (link {p.static_link}, t {p.static_t:.4f})",
                             f"{p.amplification:.4f}", f"{100 * p.under:+.2f}", f"{100 * p.under_then:+.2f}"))
    return _table(("scenario", "pair", "point", "peak dynamic (MPa)", "where", "when t (s)",
                   "static then (MPa)", "peak static (MPa, where, when)", "peak dyn / peak static",
                   "static under peak dyn (%)", "static then under dyn (%)"), rows)


def artefact_table(s: ScenarioSummary) -> str:
    """The artefact table of one summary: each variant's peak ratio and instant ratio per point."""
    head = ("variant", *(f"{n}: peak dyn / peak static" for n in s.points),
            *(f"{n}: dyn / static at t = {s.artefact_instant:.3f} s" for n in s.points), "samples")
    rows = [(r.variant, *(f"{x:.4f}" for x in r.peak_ratio), *(f"{x:.4f}" for x in r.instant_ratio), r.samples)
            for r in s.artefacts]
    return _table(head, rows)


def _paper_like(ratio: float) -> bool:
    """The paper's direction and size of gap: static below dynamic by more than SIGNIFICANT."""
    return math.isfinite(ratio) and 1.0 - 1.0 / ratio > SIGNIFICANT


def artefact_answer(s: ScenarioSummary) -> str:
    """Which variants give the paper's gap at its element-361 analogue (the first point) at the
    instant of the largest roller force (its Fig. 16 compares there), and the converged value."""
    first = s.points[0]
    base = s.artefacts[0]
    hits = [r for r in s.artefacts[1:] if _paper_like(r.instant_ratio[0])]
    opposite = [r for r in s.artefacts[1:] if r.instant_ratio[0] < 1.0 - SIGNIFICANT]
    head = (f"On link {s.artefact_link} ({s.name}), at {first} at t = {s.artefact_instant:.3f} s (its largest roller "
            f"force), the converged supported pair gives dynamic / static = {base.instant_ratio[0]:.4f}. ")
    yes = ("The paper's direction and a gap above " f"{100 * SIGNIFICANT:.0f} % come from: "
           + "; ".join(f"{r.variant} ({r.instant_ratio[0]:.3f})" for r in hits) + ". ") if hits else (
        f"No single variant gives the paper's direction with a gap above {100 * SIGNIFICANT:.0f} % there. ")
    opp = ("The opposite direction (dynamic below static by more than the threshold) comes from: "
           + "; ".join(f"{r.variant} ({r.instant_ratio[0]:.3f})" for r in opposite) + ".") if opposite else ""
    anywhere = [r for r in s.artefacts[1:] if any(_paper_like(x) for x in r.peak_ratio)]
    peaks = (" Over the whole run (peak dynamic / peak static) a gap in the paper's direction above the threshold "
             "appears at some point with: " + "; ".join(
                 f"{r.variant} (" + ", ".join(f"{n} {x:.3f}" for n, x in zip(s.points, r.peak_ratio) if _paper_like(x))
                 + ")" for r in anywhere) + ".") if anywhere else ""
    return head + yes + opp + peaks


def _conditions_text(s: ScenarioSummary) -> str:
    """The stated and measured conditions of a run, for the answer."""
    given = "".join(f"{k} {v}, " for k, v in s.given.items())
    if s.window is not None:
        given += f"{_window_text(s)}, "
    return (f"{given}speed {s.conditions['speed_kmh']:.1f} km/h, fastest roller-load ramp "
            f"{s.conditions['fastest_ramp_periods']:.1f} periods of mode 1, fastest ground-load ramp "
            f"{s.conditions['fastest_ground_ramp_periods']:.1f}")


def answer(summaries: list[ScenarioSummary], threshold: float = SIGNIFICANT) -> str:
    """The stated answer: in which scenarios (and conditions) the static analysis underestimates
    the peak dynamic stress by more than ``threshold``, by how much and where, per pair."""
    parts = []
    for pair in PAIRS:
        hits, worst = [], None
        for s in summaries:
            for p in s.pairs[pair]:
                if worst is None or p.under > worst[1].under:
                    worst = (s, p)
                if p.under > threshold:
                    hits.append((s, p))
        if hits:
            by = {}
            for s, p in hits:
                by.setdefault(s.name, (s, []))[1].append(p)
            txt = "; ".join(f"{name} (" + ", ".join(f"{p.point} by {100 * p.under:.1f} %" for p in ps)
                            + f"; {_conditions_text(s)})" for name, (s, ps) in by.items())
            parts.append(f"With the {pair} pair the static analysis underestimates the peak dynamic stress by more "
                         f"than {100 * threshold:.0f} % in {len(by)} of {len(summaries)} scenario(s): {txt}.")
        else:
            s, p = worst
            parts.append(f"With the {pair} pair the static analysis underestimates the peak dynamic stress by more "
                         f"than {100 * threshold:.0f} % in none of the {len(summaries)} scenario(s); the largest "
                         f"underestimate is {100 * p.under:+.2f} % ({s.name}, {p.point}, link {p.link} at "
                         f"t = {p.t:.3f} s).")
    ramps = [s.conditions["fastest_ramp_periods"] for s in summaries]
    ground = [s.conditions["fastest_ground_ramp_periods"] for s in summaries]
    parts.append(f"The runs' fastest roller-load ramps span {min(ramps):.1f}-{max(ramps):.1f} periods of the link's "
                 f"first mode, their fastest ground-load ramps {min(ground):.1f}-{max(ground):.1f}: a load that rises "
                 "over many periods is quasi-static for the link.")
    return " ".join(parts)


def envelope_section(summaries: list[ScenarioSummary]) -> list[str]:
    """The markdown blocks of the section: method, conditions, pairs, artefacts, the answer."""
    s0 = summaries[0]
    ff, sup = s0.frequencies["free-free"], s0.frequencies["supported"]
    blocks = [
        "## When is a static analysis unsafe? (the paper's question, computed)\n",
        "Over every link and every integration step (and sub-step of a redone step) of each bag's "
        "/track/link_loads (the pass reproduces the bag's own /track/link_stress to "
        + ", ".join(f"{s.consistency:.1e}" for s in summaries) + " of its largest "
        "von Mises stress), per monitored point: the largest dynamic von Mises stress, where and when, the static "
        "analysis of that instant and its own largest value at any instant (warm-up left out). Two pairs: "
        + "; ".join(PAIR_NAMES[p] for p in PAIRS) + f". Supports ({s0.support_kind}, inferred: the paper's Fig. 14 "
        "is lost, its text calls it the end conditions; see `track_fe/supports.py`) give first frequencies "
        + ", ".join(f"{f:.0f}" for f in sup) + " Hz (free-free " + ", ".join(f"{f:.0f}" for f in ff)
        + " Hz; the paper 600, 633, 876, 877, 1439, 1727 Hz).\n",
        conditions_table(summaries) + "\n",
        pairs_table(summaries) + "\n",
        "### The paper's numerical choices (artefact table)\n",
        "The paper states its direction (static analysis not conservative: static below dynamic) but no number "
        "survives in its text (its Fig. 16 is lost); 'significant' is taken as more than "
        f"{100 * SIGNIFICANT:.0f} %. Each variant changes one of its choices on the supported pair of one link, from "
        "the same per-step loads: Simpson's rule for the Duhamel integral (one step for every mode against the "
        "first mode's period T1, or each mode its own step against its period T_k), an undamped start from rest with "
        "the t = 0 loads applied as a step, and the truncated mode-displacement sum instead of mode acceleration. "
        "Each variant is checked against an independent solution in the tests (closed-form SDOF responses, the "
        "O(N^2) Simpson reference).\n",
    ]
    for s in summaries:
        blocks += [f"**{s.name}** (link {s.artefact_link}):\n", artefact_table(s) + "\n", artefact_answer(s) + "\n"]
    blocks += ["### Answer\n", answer(summaries) + "\n"]
    return blocks
