"""What every node of the suite shares: parameters from the suite YAML (validated, then
overridable the ROS way), and a ``main`` wrapper with clean shutdown and meaningful exit codes.

Exit codes of every node and tool: 0 done (or stopped by SIGINT/SIGTERM), 1 unexpected error,
2 configuration error (one line on stderr), 3 the simulation diverged, 4 a required peer never
matched (discovery timeout).
"""

from __future__ import annotations

import argparse
import signal
import sys
from collections.abc import Callable, Sequence

from track_twin.config import ConfigError, Section

EXIT_OK, EXIT_ERROR, EXIT_CONFIG, EXIT_DIVERGED, EXIT_DISCOVERY = 0, 1, 2, 3, 4


def split_args(argv: Sequence[str] | None, description: str,
               add_args: Callable[[argparse.ArgumentParser], None] | None = None
               ) -> tuple[argparse.Namespace, list[str]]:
    """Parse the suite's own options (``--params``, ``--vehicle`` ...) and return the rest for rclpy
    (``--ros-args ...``)."""
    from track_twin.paths import default_config

    argv = list(sys.argv[1:] if argv is None else argv)
    if "--ros-args" in argv:
        i = argv.index("--ros-args")
        own, ros = argv[:i], argv[i:]
    else:
        own, ros = argv, []
    p = argparse.ArgumentParser(description=description)
    p.add_argument("--params", default=str(default_config("suite.yaml")), help="suite parameter YAML")
    if add_args is not None:
        add_args(p)
    return p.parse_args(own), ros


def declare_section(node, cfg: Section, section: str) -> dict:
    """Declare every key of ``cfg[section]`` as a ROS parameter (default: the file's value) and
    return the effective values, each checked against the schema (ConfigError if an override is
    bad)."""
    from track_twin.params import check_override

    out = {}
    sec = cfg[section]
    for key in sec:
        default = sec[key]
        if isinstance(default, tuple):
            default = list(default)
        value = node.declare_parameter(key, default).value
        out[key] = check_override(section, key, value) if value != default else sec[key]
    return out


def run_node(make: Callable[[list[str], argparse.Namespace], int], argv: Sequence[str] | None,
             description: str, name: str,
             add_args: Callable[[argparse.ArgumentParser], None] | None = None) -> int:
    """Run ``make(ros_args, own_args)`` (which inits rclpy, builds the node and spins) with the
    suite's error handling. SIGTERM is turned into the same clean shutdown as SIGINT."""
    own, ros = split_args(argv, description, add_args)

    def _term(signum, frame):
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, _term)
    from track_twin.dds import use_short_heartbeat

    use_short_heartbeat()
    try:
        return int(make(ros, own) or EXIT_OK)
    except ConfigError as e:
        print(f"{name}: config error: {e}", file=sys.stderr)
        return EXIT_CONFIG
    except KeyboardInterrupt:
        return EXIT_OK
    finally:
        try:
            import rclpy

            rclpy.try_shutdown()
        except Exception:
            pass
