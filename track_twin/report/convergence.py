"""The convergence of the report's stresses in dt and retained modes, for the report.

The study itself is ``bench/bench_convergence.py --json docs/convergence.json`` (one revolution
per contact law, integration step and mode count, every step's loads into the modal filters;
minutes, so it is stored, not rerun by every report). The section shows its table for the
report's contact law, says where the report's own setting (dt, modes) stands against the finest
one, and whether the stored figures were made from the same config files as the report (sha256):
if not, it says so and how to re-run it. D is the dynamic correction, max over the revolution and
all links of |vM(sigma) - vM(H^T f)| (the stress less its quasi-static part of the same loads).
"""

from __future__ import annotations

import json
from pathlib import Path

__all__ = ["STUDY", "convergence_section"]

STUDY = Path(__file__).resolve().parents[2] / "docs" / "convergence.json"
"""The stored study (a source checkout's docs/; an installed package has none)."""


def convergence_section(ctx, study: Path = STUDY) -> list[str]:
    """Markdown blocks of the convergence section for the report's configs (``ctx.cfg``)."""
    head = "## Convergence in dt and retained modes\n"
    rerun = f"`.venv/bin/python bench/bench_convergence.py --json {study.name if study == STUDY else study}`"
    if not study.is_file():
        return [head, f"No stored convergence study ({study} is missing); {rerun} makes one (a few minutes).\n"]
    try:
        s = json.loads(study.read_text())
        law = str(ctx.cfg.veh.cfg.contact.law)
        rows = s[law]
    except (ValueError, KeyError, AttributeError) as e:
        return [head, f"The stored study {study} cannot be read ({type(e).__name__}: {e}); re-run {rerun}.\n"]
    names = rows[0]["names"]
    same = s.get("config_sha256", {}) == {"vehicle.yaml": ctx.cfg.vehicle_sha256, "link_fe.yaml": ctx.cfg.link_sha256}
    origin = (f"`{s.get('command', 'bench/bench_convergence.py')}`, {s.get('machine', '?')}, {s.get('date', '?')}; "
              + ("from the same config files as this report (sha256)" if same else
                 f"**from other config files than this report's** (sha256 differ): its figures describe those; "
                 f"re-run {rerun}"))
    table = ["| dt (s) | modes (f_max Hz) | " + " | ".join(f"D {n} (MPa)" for n in names) + " | "
             + " | ".join(f"peak vM {n} (MPa)" for n in names) + " |",
             "|" + "---|" * (2 + 2 * len(names))]
    for r in rows:
        for m, v in sorted(r["modes"].items(), key=lambda kv: int(kv[0])):
            table.append(f"| {_setting(r)} | {m} ({v['f_max_hz']:.0f}) | "
                         + " | ".join(f"{x / 1e6:.3f}" for x in v["D_Pa"]) + " | "
                         + " | ".join(f"{x / 1e6:.2f}" for x in v["peak_Pa"]) + " |")
    laws = [k for k, v in s.items() if isinstance(v, list) and v and isinstance(v[0], dict) and "modes" in v[0]]
    return [head, f"Stored study ({origin}), contact law `{law}`, one revolution, loads sampled at every "
                  f"integration step. D = max over the revolution and all links of |vM(sigma) - vM(H^T f)|. "
                  f"Rows 'dt + K sub-steps at events' redo each step in which a contact starts or ends with more "
                  f"normal force than the row's onset threshold (or that bends a link's contact or pin force off "
                  f"the line of the two instants before by more than N newtons) as K sub-steps of dt / K, all of "
                  f"them fed to the filters (`simulation.event_substeps`, `event_kink`, `event_onset_force`).\n",
            "\n".join(table) + "\n", *_sampling(rows, names), _verdict(ctx, rows, names),
            "Per contact law of the study, the coarsest setting whose D is within 10 % of that law's finest at "
            "every monitored point: " + "; ".join(f"`{k}` {_coarsest_converged(s[k])}" for k in laws) + ".\n"]


def _sampling(rows: list[dict], names: list[str]) -> list[str]:
    """The load-sampling table (``bench_convergence.py --sampling``): the same simulation's loads
    fed every K-th step only, so what a smaller dt buys is split into the loads themselves and how
    often the filters see them. [] when the study has none."""
    lines = []
    for r in rows:
        for m, v in sorted(r["modes"].items(), key=lambda kv: int(kv[0])):
            fed = [(k, f"{int(k) * r['dt']:.1e}", d) for k, d in v.get("sampled_D_Pa", {}).items()]
            fed += [(k, f"{int(k) * r['dt']:.1e} + both steps of each contact change", d)
                    for k, d in v.get("evented_D_Pa", {}).items()]
            for _, how, d in sorted(fed, key=lambda x: (int(x[0]), len(x[1]))):
                lines.append(f"| {r['dt']:.1e} | {m} | {how} | "
                             + " | ".join(f"{x / 1e6:.3f} ({(x / y - 1) * 100:+.0f} %)" if y > 0 else f"{x / 1e6:.3f}"
                                          for x, y in zip(d, v["D_Pa"], strict=True)) + " |")
    if not lines:
        return []
    head = ["| simulation dt (s) | modes | loads fed every (s) | " + " | ".join(f"D {n} (MPa; vs every step)"
                                                                           for n in names) + " |",
            "|" + "---|" * (3 + len(names))]
    return ["Load sampling: the same simulation's loads, fed to the filters only every K-th step (the forcing "
            "linear between them). Where D stays near its every-step value, that sampling resolves the "
            "loads this simulation makes, and a smaller dt changes D through the loads themselves (the "
            "contact transients the simulation resolves), not through the filters' input rate. Where it "
            "falls to the D of a simulation run at that coarser dt, it is the input rate that matters, "
            "not the simulation's loads. Rows '+ both steps of each contact change' feed, besides every "
            "K-th step, the two steps around every step where the set of contact pairs changes (onsets "
            "and ends at the simulation's resolution).\n",
            "\n".join(head + lines) + "\n"]


def _setting(r: dict, unit: str = "") -> str:
    """A study row's integration setting: its dt (with ``unit`` after it), and its contact-event
    sub-steps if any."""
    k = int(r.get("substeps", 1))
    return f"{r['dt']:.1e}{unit}" + (f" + {k} sub-steps at events ({r.get('kink_N', 0):g} N kink, "
                                     f"{r.get('onset_N', 0):g} N onset)" if k > 1 else "")


def _finest(rows: list[dict]) -> dict:
    """The study's reference row: the smallest uniform dt."""
    return min((r for r in rows if int(r.get("substeps", 1)) == 1), key=lambda r: r["dt"])


def _coarsest_converged(rows: list[dict], tol: float = 0.10) -> str:
    finest = _finest(rows)
    top = max(finest["modes"], key=int)
    ref = finest["modes"][top]["D_Pa"]
    for r in sorted(rows, key=lambda r: (-r["dt"], -int(r.get("substeps", 1)))):
        for m in sorted(r["modes"], key=int):
            if (r is finest and m == top) or not all(abs(x / y - 1) <= tol for x, y in zip(r["modes"][m]["D_Pa"], ref,
                                                                                          strict=True) if y > 0):
                continue
            return f"dt {_setting(r, ' s')} with {m} modes"
    return f"none coarser than the finest (dt {finest['dt']:.1e} s, {top} modes): not shown converged"


def _verdict(ctx, rows: list[dict], names: list[str]) -> str:
    """Where the report's setting stands against the study's finest dt and mode count."""
    dt, modes = ctx.cfg.step_dt, str(ctx.cfg.link.n_modes)
    sim = getattr(ctx.cfg.veh.cfg, "simulation", None)
    k, kink = int(getattr(sim, "event_substeps", 1)), float(getattr(sim, "event_kink", 0.0))
    onset = float(getattr(sim, "event_onset_force", 0.0))
    finest = _finest(rows)
    top = max(finest["modes"], key=int)
    mine = next((r for r in rows if abs(r["dt"] - dt) <= 1e-12 * max(dt, 1e-30) and int(r.get("substeps", 1)) == k
                 and (k == 1 or (abs(float(r.get("kink_N", 0.0)) - kink) <= 1e-9
                                 and abs(float(r.get("onset_N", 0.0)) - onset) <= 1e-9))), None)
    setting = f"dt {dt:.1e} s" + (f" + {k} sub-steps at events ({kink:g} N kink, {onset:g} N onset)" if k > 1
                                  else "") + f", {modes} modes"
    if mine is None or modes not in mine["modes"]:
        return (f"This report's setting ({setting}) is not in the study; its convergence is not known from it.\n")
    a, b = mine["modes"][modes], finest["modes"][top]
    peak = ", ".join(f"{n} {(x / y - 1) * 100:+.2f} %" for n, x, y in zip(names, a["peak_Pa"], b["peak_Pa"],
                                                                           strict=True))
    d = ", ".join(f"{n} {x / 1e6:.3f} vs {y / 1e6:.3f} MPa" for n, x, y in zip(names, a["D_Pa"], b["D_Pa"],
                                                                               strict=True))
    worst = max(abs(x / y - 1) for x, y in zip(a["D_Pa"], b["D_Pa"], strict=True) if y > 0)
    verdict = ("converged to 5 %" if worst <= 0.05 else
               f"converged to 10 % ({worst * 100:.0f} % off the finest at worst)" if worst <= 0.10 else
               f"**not converged** (up to {worst * 100:.0f} % off the finest): the dynamic part this report "
               "states at its setting is not a converged figure")
    return (f"This report's setting ({setting}) against the finest of the study "
            f"(dt {finest['dt']:.1e} s, {top} modes): peak von Mises {peak}; the dynamic correction D {d}, "
            f"{verdict}.\n")
