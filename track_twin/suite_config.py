"""Schema of the suite parameter YAML (``config/suite.yaml``): one section per node or tool.

Each node declares its section's keys as ROS parameters with the file's values as defaults, so
the usual ROS overrides work on top (``track-sim-node --ros-args -p real_time_factor:=0``); an
override is checked against the same schema (:func:`check_override`).
"""

from __future__ import annotations

from pathlib import Path

from track_core.config import ConfigError, Param, Section, check_value, load
from track_core.contract import BodyNumbering
from track_core.paths import config_dir

SUITE_SCHEMA = {
    "sim_node": {
        "vehicle_config": Param(str, "-", doc="vehicle YAML, absolute or relative to the config folder"),
        "publish_rate_hz": Param(float, "Hz", gt=0.0, le=10000.0,
                                 doc="state topics rate; 1/rate must be a whole number of integration steps"),
        "real_time_factor": Param(float, "-", ge=0.0, le=100.0,
                                  doc="1 = paced to the wall clock, 0 = as fast as possible"),
        "duration": Param(float, "s", ge=0.0, le=1.0e6, doc="simulated time after settling; 0 = until stopped"),
        "markers_rate_hz": Param(float, "Hz", ge=0.0, le=100.0, doc="/track/markers throttle; 0 = off"),
        "joint_states": Param(bool, "-", doc="publish /joint_states"),
        "tf_rate_hz": Param(float, "Hz", ge=0.0, le=10000.0,
                            doc="/tf throttle (every sample at or above the publish rate); 0 = off"),
        "max_chassis_force": Param(float, "N", gt=0.0, le=1.0e9,
                                   doc="a /track/chassis_wrench force (x, y) above this is a fault and ignored"),
        "max_chassis_torque": Param(float, "N m", gt=0.0, le=1.0e10,
                                    doc="a /track/chassis_wrench torque (z) above this is a fault and ignored"),
        "realtime_priority": Param(int, "-", ge=0, le=99, optional=True, default=0,
                                   doc="SCHED_RR priority of the node's process while it keeps pace (0 = normal "
                                       "scheduling; dropped for good once it falls behind; never when free running)"),
    },
    "stress_node": {
        "link_config": Param(str, "-", doc="link FE YAML, absolute or relative to the config folder"),
        "monitored_links": Param(str, "-", doc="'all' or a list like '13,20-25' (the vehicle's link numbers)"),
        "quasi_static": Param(bool, "-", doc="also publish the static-analysis stresses (quasi_static: true)"),
        "realtime_priority": Param(int, "-", ge=0, le=99, optional=True, default=0,
                                   doc="SCHED_RR priority of the node's process (0 = normal scheduling); above the "
                                       "simulation node's, so a stress is computed as soon as its loads arrive"),
    },
    "recorder": {
        "topics": Param(str, "-", doc="'all' suite topics or a comma-separated list"),
        "nice": Param(int, "-", ge=0, le=19, optional=True, default=0,
                      doc="the recorder's niceness (every thread, its DDS threads included): a sink with deep "
                          "queues yields the CPU to the live simulation and stress nodes"),
        "compression": Param(str, "-", choices=("zstd", "lz4", "none"), optional=True, default="zstd",
                             doc="chunk compression of the bag (track-record --compression)"),
    },
    "launcher": {
        "discovery_timeout": Param(float, "s", gt=0.0, le=600.0, doc="wait for every node to match"),
        "peer_check": Param(float, "s", ge=0.0, le=60.0, optional=True, default=5.0,
                            doc="listen this long for another twin in the namespace before recording"),
        "shutdown_timeout": Param(float, "s", gt=0.0, le=600.0, doc="SIGINT, then SIGTERM/SIGKILL after this"),
        "restart": Param(str, "-", choices=("never", "on-failure"), doc="restart a node that died"),
        "max_restarts": Param(int, "-", ge=0, le=100),
    },
    "diagnostics": {
        "period": Param(float, "s", gt=0.0, le=60.0, doc="/diagnostics publishing period"),
    },
    "dashboard": {
        "host": Param(str, "-", doc="bind address of both servers; loopback unless you mean to expose them"),
        "port": Param(int, "-", ge=0, le=65535, doc="HTTP + WebSocket port of the page; 0 = any free port"),
        "foxglove_port": Param(int, "-", ge=0, le=65535, doc="Foxglove WebSocket server port; 0 = any free port"),
        "frame_rate_hz": Param(float, "Hz", gt=0.0, le=60.0, doc="frames to the browser (latest state)"),
        "history_bin": Param(float, "s", gt=0.0, le=1.0, doc="sim time per history point (min/max kept per bin)"),
        "history_window": Param(float, "s", gt=0.0, le=600.0, doc="sim time of history held for the plot"),
        "stale_after": Param(float, "s", gt=0.0, le=60.0, doc="a state topic silent this long is shown as silent"),
        "alarm_fraction": Param(float, "-", gt=0.0, le=1.0, doc="stress alarm above this fraction of yield"),
        "yield_strength": Param(float, "Pa", gt=0.0, le=5.0e9, doc="yield strength of the link material"),
        "alarm_hold": Param(float, "s", ge=0.0, le=60.0, doc="a stress alarm stays listed this long after it cleared"),
    },
}


def vehicle_of(c: Section):
    """(path, loaded config) of the vehicle YAML a suite config names (ConfigError if bad)."""
    from track_sim.config import load_vehicle_config

    path = resolve_config_path(c.sim_node.vehicle_config)
    return path, load_vehicle_config(path)[0]


def _check_links(c: Section):
    try:
        vehicle = vehicle_of(c)[1]
    except ConfigError as e:  # named from the suite file, the referenced file's error kept
        return ("sim_node.vehicle_config", str(e))
    bodies = BodyNumbering.of_vehicle(vehicle)
    try:
        bodies.parse_links(c.stress_node.monitored_links)
    except ValueError as e:
        return ("stress_node.monitored_links", str(e))
    return None


def recorded_topics(c: Section) -> list[str] | None:
    """The topics ``recorder.topics`` names (stripped, as written), or None for ``all``."""
    spec = c.recorder.topics.strip()
    return None if spec == "all" else [t.strip() for t in spec.split(",")]


def _check_topics(c: Section):
    from track_twin.topics import BY_NAME

    bad = [t for t in recorded_topics(c) or () if t not in BY_NAME]
    if bad:
        return ("recorder.topics", f"'{bad[0]}' is not a suite topic")
    return None


def load_suite_params(path: str | Path | None = None) -> tuple[Section, str]:
    """Load and validate the suite parameter YAML (default: config/suite.yaml)."""
    return load(path or config_dir() / "suite.yaml", SUITE_SCHEMA, (_check_links, _check_topics))


def steps_per_sample(rate_hz: float, dt: float, where: str = "suite.yaml") -> int:
    """Integration steps between two published samples: 1/rate_hz must be a whole number of
    steps of dt (ConfigError naming ``where`` and sim_node.publish_rate_hz otherwise)."""
    every = 1.0 / (rate_hz * dt)
    if abs(every - round(every)) > 1e-6 or round(every) < 1:
        raise ConfigError(where, "sim_node.publish_rate_hz",
                          f"1/{rate_hz} Hz is not a whole number of integration steps of {dt} s")
    return int(round(every))


def publish_sampling(path: str | Path | None = None) -> tuple[float, int]:
    """(publish rate in samples/s, integration steps per sample) of a suite parameter YAML
    (default config/suite.yaml) and the vehicle config it names."""
    cfg, _ = load_suite_params(path)
    vcfg = vehicle_of(cfg)[1]
    rate = float(cfg.sim_node.publish_rate_hz)
    return rate, steps_per_sample(rate, vcfg.simulation.dt, str(path or "suite.yaml"))


def stress_estimator(cfg: Section, link_config: str | None = None, monitored_links: str | None = None):
    """The :class:`track_fe.StressEstimator` of a suite config, built as the stress node, the
    batch ``simulate`` path and the tests build it: the monitored links (``monitored_links``,
    default the ``stress_node`` section's, numbered by the vehicle), the link model of
    ``link_config`` (default the section's), the publish interval as its sample interval and the
    vehicle's integration step as its step unit."""
    from track_fe import LinkModel, StressEstimator

    vcfg = vehicle_of(cfg)[1]
    links = BodyNumbering.of_vehicle(vcfg).parse_links(monitored_links or cfg.stress_node.monitored_links)
    link = LinkModel.from_yaml(resolve_config_path(link_config or cfg.stress_node.link_config))
    return StressEstimator(link, links=links, dt=1.0 / cfg.sim_node.publish_rate_hz,
                           gravity=vcfg.simulation.gravity, step_dt=vcfg.simulation.dt,
                           numbering=BodyNumbering.of_vehicle(vcfg))


def resolve_config_path(name: str) -> Path:
    """A config file named in the suite YAML: absolute, or relative to the config folder."""
    p = Path(name)
    return p if p.is_absolute() else config_dir() / p


def check_override(section: str, key: str, value, source: str = "ROS parameter override"):
    """Validate one overridden value against the schema; returns the checked value."""
    return check_value(source, f"{section}.{key}", SUITE_SCHEMA[section][key], value)


__all__ = ["SUITE_SCHEMA", "load_suite_params", "vehicle_of", "stress_estimator", "publish_sampling",
           "steps_per_sample", "resolve_config_path", "check_override", "ConfigError"]
