"""``track-twin``: the command-line entry point of the suite.

Every sub-command turns a configuration error into one line on stderr and exit code 2.
"""

from __future__ import annotations

import argparse
import signal
import sys
import threading
from collections.abc import Sequence

from track_core.config import ConfigError
from track_core.paths import default_config
from track_twin.argtypes import OneLineParser
from track_twin.bag.errors import BagError


def _print_section(path, cfg, digest) -> None:
    print(f"{path}: valid (sha256 {digest[:12]})")

    def walk(sec, prefix):
        for key in sec:
            v = sec[key]
            if hasattr(v, "source_of"):
                walk(v, f"{prefix}{key}.")
            else:
                print(f"  {prefix + key:34s} {v!s:>28} {sec.unit_of(key):10s} {sec.source_of(key)}")

    walk(cfg, "")


CONFIG_KINDS = {
    "vehicle": ("vehicle.yaml", "track_sim.config", "load_vehicle_config"),
    "suite": ("suite.yaml", "track_twin.suite_config", "load_suite_params"),
    "link": ("link_fe.yaml", "track_fe.config", "load_link_fe_config"),
}


def load_config_kind(kind: str, path):
    """Load a config file of one kind ('vehicle', 'suite', 'link'); ConfigError on bad input."""
    import importlib

    _, module, fn = CONFIG_KINDS[kind]
    return getattr(importlib.import_module(module), fn)(path)


def _cmd_check_config(args: argparse.Namespace) -> int:
    """Validate configuration files and print every parameter with its unit and source (with no
    file named: the shipped ones)."""
    given = {kind: getattr(args, kind) for kind in CONFIG_KINDS}
    if all(p is None for p in given.values()):
        given = {kind: str(default_config(fname)) for kind, (fname, _, _) in CONFIG_KINDS.items()}
    for kind, path in given.items():
        if path is None:
            continue
        cfg, digest = load_config_kind(kind, path)
        if not args.brief:
            _print_section(path, cfg, digest)
        else:
            print(f"{path}: valid")
    return 0


def _cmd_demo(args: argparse.Namespace) -> int:
    """The README's main job: one full track revolution through the live suite (``track-twin up``:
    simulation, stress estimation and recorder over DDS), then a summary read back from the bag and
    the paper-reproduction report of the run."""
    import os
    import time
    from datetime import datetime
    from pathlib import Path

    from track_sim import Vehicle
    from track_sim.config import load_vehicle_config
    from track_twin.launch import EXIT_OK, Launcher, describe_launcher_exit
    from track_twin.suite_config import load_suite_params, resolve_config_path
    from track_twin.summary import RunSummary

    suite, _ = load_suite_params(args.params)
    vpath = resolve_config_path(suite.sim_node.vehicle_config)
    load_vehicle_config(vpath)
    duration = Vehicle.from_yaml(vpath).revolution_time
    out = Path(args.out or Path("runs") / datetime.now().strftime("demo_%Y%m%d_%H%M%S"))
    out.mkdir(parents=True, exist_ok=True)
    bag = out / "bag"
    # a private DDS domain unless the user chose one: the demo must not meet other ROS graphs
    os.environ.setdefault("ROS_DOMAIN_ID", str(200 + os.getpid() % 30))
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    print(f"track-twin demo: one track revolution ({duration:.2f} s simulated after settling) through "
          f"track-twin up, recording to {bag}", flush=True)
    t0 = time.monotonic()
    code = Launcher(Path(args.params), duration, bag, quiet=not args.verbose).run()
    wall = time.monotonic() - t0
    if code != EXIT_OK:
        print(f"track-twin demo: the live run failed: {describe_launcher_exit(code)}", file=sys.stderr)
        return code
    print(RunSummary.from_bag(bag, wall, suite.sim_node.publish_rate_hz).table())
    from track_twin.report.build import build_report

    print("building the paper-reproduction report from the bag ...", flush=True)
    build_report(bag, out / "report", vehicle=vpath)
    print(f"report: {out / 'report' / 'report.md'}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = OneLineParser(prog="track-twin", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)
    s = sub.add_parser("check-config", help="validate config files, print parameters with units and sources")
    for kind, (fname, _, _) in CONFIG_KINDS.items():
        s.add_argument(f"--{kind}", default=None, help=f"{kind} YAML (e.g. config/{fname})")
    s.add_argument("--brief", action="store_true", help="only say valid / invalid")
    s.set_defaults(func=_cmd_check_config)
    s = sub.add_parser("demo", help="the main job: one revolution live (simulate, estimate stresses, record), "
                       "summary and report")
    s.add_argument("--params", default=str(default_config("suite.yaml")), help="suite parameter YAML")
    s.add_argument("--out", default=None, help="output folder (default runs/demo_<date>_<time>)")
    s.add_argument("--verbose", action="store_true", help="echo the nodes' output")
    s.set_defaults(func=_cmd_demo)
    from track_twin.bag.cli import add_bag_commands
    from track_twin.dashboard.cli import add_dashboard_command
    from track_twin.launch import add_up_command
    from track_twin.report.cli import add_report_commands
    from track_twin.simulate import add_simulate_command
    from track_twin.sweep.cli import add_sweep_command

    add_up_command(sub)
    add_simulate_command(sub)
    add_bag_commands(sub)
    add_dashboard_command(sub)
    add_report_commands(sub)
    add_sweep_command(sub)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    # SIGTERM is a Ctrl-C until a command installs its own handlers (the launcher, simulate, the
    # dashboard do): a stop during imports or set-up exits 130 with one line, nothing half-started
    old = None
    if threading.current_thread() is threading.main_thread():
        old = signal.signal(signal.SIGTERM, signal.default_int_handler)
    try:
        args = build_parser().parse_args(argv)
        return int(args.func(args) or 0)
    except ConfigError as e:
        print(f"track-twin: config error: {e}", file=sys.stderr)
        return 2
    except BagError as e:  # an output bag that cannot be written, an input bag that cannot be read
        print(f"track-twin: {str(e).splitlines()[0] if str(e) else type(e).__name__}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # output piped into head & co.
        sys.stderr.close()
        return 0
    except KeyboardInterrupt:
        print("track-twin: interrupted", file=sys.stderr)
        return 130
    finally:
        if old is not None:
            signal.signal(signal.SIGTERM, old)


if __name__ == "__main__":
    sys.exit(main())
