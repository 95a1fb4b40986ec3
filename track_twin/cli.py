"""``track-twin``: the command-line entry point of the suite.

Every sub-command turns a configuration error into one line on stderr and exit code 2.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from track_twin.config import ConfigError
from track_twin.paths import default_config


def _cmd_check_config(args: argparse.Namespace) -> int:
    """Validate the configuration files and print every parameter with its unit and source."""
    from track_sim.config import load_vehicle_config

    cfg, digest = load_vehicle_config(args.vehicle)
    print(f"{args.vehicle}: valid (sha256 {digest[:12]})")
    for section in cfg:
        sec = cfg[section]
        for key in sec:
            v = sec[key]
            print(f"  {section + '.' + key:32s} {v!s:>28} {sec.unit_of(key):10s} {sec.source_of(key)}")
    return 0


def _cmd_demo(args: argparse.Namespace) -> int:
    """The README's main job. It grows with the project; today: validate the configuration."""
    return _cmd_check_config(args)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="track-twin", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)
    for name, fn, help_ in (("check-config", _cmd_check_config, "validate config files, print parameters"),
                            ("demo", _cmd_demo, "the main job on the default config")):
        s = sub.add_parser(name, help=help_)
        s.add_argument("--vehicle", default=str(default_config("vehicle.yaml")), help="vehicle YAML")
        s.set_defaults(func=fn)
    from track_twin.launch import add_up_command

    add_up_command(sub)
    from track_twin.dashboard.cli import add_dashboard_command

    add_dashboard_command(sub)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except ConfigError as e:
        print(f"track-twin: config error: {e}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # output piped into head & co.
        sys.stderr.close()
        return 0
    except KeyboardInterrupt:
        print("track-twin: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
