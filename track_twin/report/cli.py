"""``track-twin report BAG --out DIR``, ``track-twin fatigue BAG...`` and ``track-twin envelope
NAME=BAG...``, registered by
:func:`add_report_commands` (``track_twin.cli.build_parser``).

Bad input (no such bag, not an MCAP file, a truncated or damaged bag, missing topics, a config
error) prints one line on stderr and exits 2, the project's convention; DIR is left untouched.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from track_core.config import ConfigError
from track_core.contract import FIRST_LINK
from track_twin.bag.errors import BagError

__all__ = ["add_report_commands", "cmd_report", "cmd_fatigue", "cmd_hot_spot", "cmd_envelope"]


def _fail(prog: str, msg: str) -> int:
    print(f"track-twin {prog}: {msg}", file=sys.stderr)
    return 2


def _say_ignored(prog: str, data) -> None:
    """The undecodable messages a bag read skipped, one stderr line per topic."""
    for line in data.ignored:
        print(f"track-twin {prog}: {data.path}: {line}", file=sys.stderr)


def cmd_report(args: argparse.Namespace) -> int:
    """Build the paper-reproduction report folder."""
    from track_twin.report.build import build_report

    try:
        summary = build_report(args.bag, args.out, vehicle=args.vehicle, link=args.link, link_id=args.link_id,
                               element=args.element, progress=not args.quiet, namespace=args.namespace,
                               scenario=args.scenario, envelope=not args.no_envelope, hot_spot=not args.no_hot_spot)
    except (BagError, ConfigError) as e:
        return _fail("report", str(e))
    except OSError as e:
        return _fail("report", f"{getattr(e, 'filename', None) or args.out}: {e.strerror or e}")
    _say_ignored("report", summary.context.data)
    print(summary.line())
    return 0


def _named(spec: str) -> tuple[str, Path]:
    """``NAME=BAG`` or ``BAG`` (named after the bag) -> (scenario name, path)."""
    name, sep, rest = spec.partition("=")
    if sep and name and rest and not Path(spec).exists():
        return name, Path(rest)
    p = Path(spec)
    return (p.stem if p.suffix == ".mcap" else p.name), p


def _print_table(head, rows) -> None:
    from track_twin.report.markdown import table

    print(table(head, rows))


def cmd_hot_spot(args: argparse.Namespace) -> int:
    """Full-field hot spot of every bag, damage per hour and per km; a duty-cycle mix's lives."""
    from track_twin.report.build import _bar
    from track_twin.report.duty import MIX_HEAD, SCENARIO_HEAD, load_duty, mix_life, mix_rows, scenario_rows
    from track_twin.report.envelope import _read
    from track_twin.report.field_life import field_fatigue
    from track_twin.report.recompute import load_configs

    named = [_named(b) for b in args.bags]
    try:
        if len({n for n, _ in named}) != len(named):
            raise ConfigError("command line", "BAG", "two bags with the same scenario name (use NAME=BAG)")
        duty = load_duty(args.duty) if args.duty is not None else None
        if duty is not None:
            _check_names(duty, [n for n, _ in named])
        cfg = load_configs(args.vehicle, args.link)
        results = {}
        for name, path in named:
            data = _read(path)
            _say_ignored("fatigue", data)
            bar = _bar(len(cfg.numbering.links), f"fatigue {name}", not args.quiet, unit="link")
            results[name] = field_fatigue(data, cfg, progress=_ticker(bar))
            if bar is not None:
                bar.close()
            _print_table(SCENARIO_HEAD, scenario_rows(name, results[name]))
        if duty is not None:
            lives, lives0 = mix_life(results, duty), mix_life(results, duty, cutoff=False)
            print(f"duty cycle {duty.path}: " + ", ".join(f"{k} {100 * f:g} %" for k, f in duty.fractions.items()))
            _print_table(MIX_HEAD, mix_rows(lives, lives0, next(iter(results.values()))))
            w = min(lives0, key=lambda r: r.life_hours)
            print(f"shortest life without the cut-off: link {w.link}, {w.life_hours:.3g} h")
    except (BagError, ConfigError) as e:
        return _fail("fatigue", str(e))
    except ValueError as e:
        return _fail("fatigue", str(e))
    except OSError as e:
        return _fail("fatigue", f"{getattr(e, 'filename', None) or args.bags[0]}: {e.strerror or e}")
    return 0


def _ticker(bar):
    """A progress callback advancing ``bar`` (None: no callback)."""
    return None if bar is None else (lambda i: bar.update(1))


def _check_names(duty, names: list[str]) -> None:
    """Every scenario of the duty cycle has a bag, every bag a scenario (ConfigError otherwise)."""
    missing = [k for k, f in duty.fractions.items() if f > 0 and k not in names]
    if missing:
        raise ConfigError(duty.path, f"fractions.{missing[0]}", "no bag given for this scenario (pass NAME=BAG)")
    extra = [n for n in names if n not in duty.fractions]
    if extra:
        raise ConfigError(duty.path, "fractions", f"has no scenario '{extra[0]}' (bags: {', '.join(names)})")


def cmd_fatigue(args: argparse.Namespace) -> int:
    """Print the fatigue table of a bag (monitored points), or with --hot-spot / --duty / several
    bags the full-field hot spot and the duty-cycle lives (:func:`cmd_hot_spot`)."""
    if args.hot_spot or args.duty is not None or len(args.bags) > 1:
        return cmd_hot_spot(args)
    args.bag = _named(args.bags[0])[1]
    from track_core.paths import default_config
    from track_fe.config import load_link_fe_config
    from track_sim import Vehicle
    from track_twin.report.data import BODY_TOPIC, STRESS_TOPIC, read_bag
    from track_twin.report.life import fatigue_of_bag, fatigue_summary, fatigue_table

    try:
        data = read_bag(args.bag, topics=(BODY_TOPIC, STRESS_TOPIC), namespace=args.namespace)
        _say_ignored("fatigue", data)
        veh = Vehicle.from_yaml(args.vehicle or default_config("vehicle.yaml"))
        lpath = args.link or default_config("link_fe.yaml")
        cfg, digest = load_link_fe_config(lpath)
        from track_fe import LinkModel

        model = LinkModel.from_yaml(lpath, vehicle=args.vehicle)
        res = fatigue_of_bag(data, veh, cfg.fatigue, dict(zip(model.monitored_elements, model.monitored_names)))
    except (BagError, ConfigError) as e:
        return _fail("fatigue", str(e))
    except ValueError as e:
        return _fail("fatigue", f"{args.bag}: {e}")
    except OSError as e:
        return _fail("fatigue", f"{getattr(e, 'filename', None) or args.bag}: {e.strerror or e}")
    print(f"bag: {args.bag}; link config {lpath} (sha256 {digest[:12]})")
    print(fatigue_summary(res))
    print(fatigue_table(res, per_link=not args.all_elements))
    w = res.worst()
    life = "no damage (all ranges below the cut-off)" if w.life_hours == float("inf") else f"{w.life_hours:.3g} h"
    print(f"most damaged: link {w.link} {w.name}: {w.damage:.3g} per revolution, life {life}")
    return 0


def _given(specs, names: list[str]) -> dict[str, dict[str, str]]:
    """``NAME:KEY=VALUE`` items -> {name: {key: value}} (ConfigError naming a bad item)."""
    out: dict[str, dict[str, str]] = {}
    for spec in specs or ():
        name, _, rest = spec.partition(":")
        key, eq, value = rest.partition("=")
        if not (name and key and eq and value) or name not in names:
            raise ConfigError("command line", "--given", f"'{spec}': expected NAME:KEY=VALUE with NAME one of "
                                                         f"{', '.join(names)}")
        out.setdefault(name, {})[key.strip()] = value.strip()
    return out


def _windows(specs, names: list[str]) -> dict[str, tuple[float, float]]:
    """``NAME:T0-T1`` items -> {name: (t0, t1)} s (ConfigError naming a bad item)."""
    out: dict[str, tuple[float, float]] = {}
    for spec in specs or ():
        name, _, rest = spec.partition(":")
        lo, dash, hi = rest.partition("-")
        try:
            t0, t1 = float(lo), float(hi)
        except ValueError:
            t0 = t1 = float("nan")
        if not (name in names and dash and 0.0 <= t0 < t1 < float("inf")):
            raise ConfigError("command line", "--window", f"'{spec}': expected NAME:T0-T1 (s, 0 <= T0 < T1) with "
                                                          f"NAME one of {', '.join(names)}")
        out[name] = (t0, t1)
    return out


def cmd_envelope(args: argparse.Namespace) -> int:
    """The paper's question over several (scenario, bag): the envelope section and its answer."""
    from track_twin.report.build import _bar
    from track_twin.report.envelope import _read, scenario_summary
    from track_twin.report.envelope_md import envelope_section
    from track_twin.report.recompute import load_configs

    named = [_named(b) for b in args.bags]
    try:
        given = _given(args.given, [n for n, _ in named])
        windows = _windows(args.window, [n for n, _ in named])
        if args.out is not None and args.out.is_dir():
            raise ConfigError("command line", "--out", f"{args.out} is a directory (give a .md file)")
        cfg = load_configs(args.vehicle, args.link)
        summaries = []
        for name, path in named:
            data = _read(path)
            _say_ignored("envelope", data)
            bar = _bar(2 * len(data.loads), f"envelope {name}", not args.quiet, unit="block")
            summaries.append(scenario_summary(name, path, cfg, given=given.get(name), data=data,
                                              progress=_ticker(bar), window=windows.get(name)))
            if bar is not None:
                bar.close()
        text = "\n".join(envelope_section(summaries))
        if args.out is not None:
            tmp = args.out.with_name(args.out.name + ".partial")
            tmp.write_text(text, encoding="utf-8")
            tmp.replace(args.out)
    except (BagError, ConfigError) as e:
        return _fail("envelope", str(e))
    except OSError as e:
        return _fail("envelope", f"{getattr(e, 'filename', None) or args.out}: {e.strerror or e}")
    print(text if args.out is None else f"envelope: {args.out} ({len(summaries)} scenario(s))")
    return 0


def add_report_commands(subparsers: Any) -> None:
    """Register ``report BAG --out DIR`` and ``fatigue BAG``."""
    configs = argparse.ArgumentParser(add_help=False)
    configs.add_argument("--vehicle", type=Path, default=None, help="vehicle.yaml (default: the project's)")
    configs.add_argument("--link", type=Path, default=None, help="link_fe.yaml (default: the project's)")
    common = argparse.ArgumentParser(add_help=False, parents=[configs])
    common.add_argument("bag", type=Path, help="bag directory or .mcap file (track-twin up --record / simulate)")
    common.add_argument("--namespace", default=None, help="the twin's namespace in the bag (default: found from "
                        "its topics; needed only for a bag of several twins)")
    p = subparsers.add_parser("report", parents=[common],
                              help="paper-reproduction report (figures + report.md) and fatigue from a bag")
    p.add_argument("--out", type=Path, required=True, help="report folder to write (replaced only when complete)")
    p.add_argument("--link-id", type=int, default=None,
                   help=f"track link of the figures (default {FIRST_LINK}, the paper's, or the most loaded link if "
                        "it never meets a roller in the bag)")
    p.add_argument("--element", default=None, help="monitored element name of the figures (default: the first, "
                                                   "rail_top_mid)")
    p.add_argument("--scenario", default=None, help="the bag's scenario name in the envelope section (default: "
                                                    "the bag's name)")
    p.add_argument("--no-envelope", action="store_true", help="leave out the envelope analysis (every step, two "
                                                              "static/dynamic pairs, the artefact table)")
    p.add_argument("--no-hot-spot", action="store_true", help="leave out the full-field fatigue hot spot")
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    p.set_defaults(func=cmd_report)
    f = subparsers.add_parser("fatigue", parents=[configs], help="rainflow / Miner fatigue of bags: the monitored "
                              "points, or every element (--hot-spot) and a duty-cycle mix (--duty)")
    f.add_argument("bags", nargs="+", metavar="BAG", help="bag directory or .mcap file, or NAME=BAG naming its "
                                                          "scenario (for --duty)")
    f.add_argument("--namespace", default=None, help="the twin's namespace in the bag (default: found from its "
                   "topics)")
    f.add_argument("--all-elements", action="store_true", help="one row per (link, element), not per link")
    f.add_argument("--hot-spot", action="store_true", help="search every element of every link (needs "
                                                            "/track/link_loads): damage per hour and per km")
    f.add_argument("--duty", type=Path, default=None, help="duty-cycle YAML (fractions of operating time per "
                                                           "scenario name, e.g. config/duty_cycle.yaml): life per link")
    f.add_argument("--quiet", action="store_true", help="no progress bars")
    e = subparsers.add_parser("envelope", parents=[configs], help="is a static analysis conservative? peak dynamic "
                              "vs static over every step of each scenario's bag, the artefact table, the answer")
    e.add_argument("bags", nargs="+", metavar="BAG", help="NAME=BAG (or BAG, named after it), one per scenario")
    e.add_argument("--out", type=Path, default=None, help="markdown file to write (default: print)")
    e.add_argument("--given", action="append", metavar="NAME:KEY=VALUE", help="a stated condition of a scenario "
                   "(e.g. 'stone:stone radius=50 mm'), printed with the answer; repeatable")
    e.add_argument("--window", action="append", metavar="NAME:T0-T1", help="report that scenario's peaks and "
                   "conditions over sim time T0-T1 s only (a phase: e.g. 'drawbar:4-10', the pull); repeatable")
    e.add_argument("--quiet", action="store_true", help="no progress bars")
    e.set_defaults(func=cmd_envelope)
    f.set_defaults(func=cmd_fatigue)
