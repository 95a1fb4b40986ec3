"""``track-twin bag info|repair``: the sub-commands, to be registered by ``track_twin.cli``::

    from track_twin.bag.cli import add_bag_commands
    add_bag_commands(sub)          # sub = parser.add_subparsers(...)

Each handler returns an exit code and prints problems as single lines (no traceback):
``info``: 0 healthy, 1 readable but damaged (problems listed), 2 unreadable;
``repair``: 0 repaired or intact, 2 nothing recoverable.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from track_twin.bag.errors import BagError


def _fmt_ns(ns: int) -> str:
    from datetime import datetime, timezone

    if ns <= 0:
        return "-"
    return datetime.fromtimestamp(ns / 1e9, tz=timezone.utc).strftime("%Y-%m-%d %H:%M:%S.%f UTC")


def cmd_info(args: argparse.Namespace) -> int:
    """Print what a bag holds: files, time range, topics with type, count and QoS; problems."""
    from track_twin.bag.reader import BagReader

    try:
        with BagReader(args.bag, strict=False) as r:
            topics = r.topics
            if args.verify:
                for _ in r.messages():
                    pass
            start, end = r.time_range()
            size = sum(p.stat().st_size for p in r.files)
            state = "finalised" if r.finalised else "NOT finalised (run: track-twin bag repair)"
            print(f"bag:       {args.bag}")
            print(f"files:     {', '.join(p.name for p in r.files)} ({size / 1e6:.2f} MB), {state}")
            print(f"messages:  {r.message_count}")
            print(f"time:      {_fmt_ns(start)} .. {_fmt_ns(end)} ({max(0, end - start) / 1e9:.3f} s)")
            print("topics:")
            for t in topics.values():
                rel = ",".join(sorted({q.get("reliability", "?") for q in t.qos_profiles})) or "-"
                print(f"  {t.name:32s} {t.type_name:38s} {t.message_count:9d}  {rel}")
            problems = list(r.problems)
            if Path(args.bag).is_dir() and not (Path(args.bag) / "metadata.yaml").is_file():
                problems.append(f"{args.bag}: no metadata.yaml (rosbag2 tools need it; repair writes it)")
            for p in problems:
                print(f"track-twin bag: warning: {p}", file=sys.stderr)
            return 1 if problems else 0
    except BagError as e:
        print(f"track-twin bag: {e}", file=sys.stderr)
        return 2
    except OSError as e:
        print(f"track-twin bag: {args.bag}: {e.strerror or e}", file=sys.stderr)
        return 2


def cmd_repair(args: argparse.Namespace) -> int:
    """Rebuild a finalised bag from what is intact; print recovered and lost message counts."""
    from track_twin.bag.repair import repair

    try:
        report = repair(args.bag, args.output, force=args.force)
    except BagError as e:
        print(f"track-twin bag: {e}", file=sys.stderr)
        return 2
    except OSError as e:
        print(f"track-twin bag: {args.bag}: {e.strerror or e}", file=sys.stderr)
        return 2
    for p in report.problems:
        print(f"track-twin bag: found: {p}", file=sys.stderr)
    print(report.summary())
    if report.kept_damaged:
        print(f"damaged file(s) kept as: {', '.join(str(p) for p in report.kept_damaged)}")
    return 0


def add_bag_commands(subparsers: Any) -> argparse.ArgumentParser:
    """Register ``bag info BAG [--verify]`` and ``bag repair BAG [-o OUT] [--force]``."""
    bag = subparsers.add_parser("bag", help="inspect or repair a recorded bag (rosbag2 MCAP)")
    sub = bag.add_subparsers(dest="bag_command", required=True)
    info = sub.add_parser("info", help="topics, counts, time range and problems of a bag")
    info.add_argument("bag", type=Path, help="bag directory or .mcap file")
    info.add_argument("--verify", action="store_true", help="also decompress and CRC-check every chunk")
    info.set_defaults(func=cmd_info)
    rep = sub.add_parser("repair", help="rebuild a finalised bag from the intact chunks of a damaged one")
    rep.add_argument("bag", type=Path, help="bag directory or .mcap file")
    rep.add_argument("-o", "--output", type=Path, default=None,
                     help="write the repaired bag here (default: in place, damaged file kept as *.damaged)")
    rep.add_argument("--force", action="store_true", help="rewrite even if the bag is intact")
    rep.set_defaults(func=cmd_repair)
    return bag


def main(argv: list[str] | None = None) -> int:
    """Stand-alone entry (``python -m track_twin.bag.cli info BAG``) until track-twin wires it."""
    p = argparse.ArgumentParser(prog="track-twin")
    add_bag_commands(p.add_subparsers(dest="command", required=True))
    args = p.parse_args(argv)
    return int(args.func(args))


if __name__ == "__main__":
    sys.exit(main())
