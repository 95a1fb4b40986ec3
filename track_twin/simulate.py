"""``track-twin simulate``: the simulation and stress estimation without DDS, into the same bag.

The batch path for offline use and CI. It runs the same :class:`track_sim.Simulator`, builds the
same messages (:class:`track_twin.streams.StateStream`), runs the same
:class:`track_fe.StressEstimator` on the same sample columns and writes every message as the exact
CDR bytes DDS would carry (:func:`track_twin.bag.encode`) into a rosbag2-layout MCAP with the same
topics, types, QoS metadata and stamps as a live ``track-twin up --record`` run.

Timing: a message's log time is ``epoch + sim time`` (epoch = the wall clock at the start of the
run minus the settled sim time), i.e. the bag looks like a real-time run. /diagnostics is written
once per ``diagnostics.period`` of sim time for the simulation and for the stress estimation (live,
the nodes publish them once per period of wall time, so their count is the one that may differ).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

from track_twin.params import load_suite_params, parse_link_list, resolve_config_path, steps_per_sample
from track_twin.summary import RunSummary
from track_twin.topics import TOPICS


def _diag_array(stamp, node: str, level: int, message: str, values: dict):
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

    msg = DiagnosticArray()
    msg.header.stamp = stamp
    st = DiagnosticStatus(level=bytes([level]), name=node, message=message, hardware_id="track-twin")
    st.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
    msg.status.append(st)
    return msg


def simulate(out: Path, duration: float, params: Path | None = None, progress: bool = True,
             overwrite: bool = False) -> RunSummary:
    """Settle, then simulate ``duration`` s and write the bag ``out``. Returns a summary."""
    from track_fe import LinkModel, StressEstimator
    from track_sim import Simulator, Vehicle
    from track_sim.config import load_vehicle_config
    from track_twin.bag import BagWriter, encode
    from track_twin.bag.topics import offered_qos_for
    from track_twin.convert import stamp_of
    from track_twin.streams import StateStream, link_stress_msg

    suite, _ = load_suite_params(params)
    vpath = resolve_config_path(suite.sim_node.vehicle_config)
    vcfg, _ = load_vehicle_config(vpath)
    sim = Simulator(Vehicle.from_yaml(vpath))
    rate = suite.sim_node.publish_rate_hz
    every = steps_per_sample(rate, sim.dt, str(params or "suite.yaml"))
    links = parse_link_list(suite.stress_node.monitored_links)
    est = StressEstimator(LinkModel.from_yaml(resolve_config_path(suite.stress_node.link_config)), links=links,
                          dt=1.0 / rate, gravity=vcfg.simulation.gravity, step_dt=sim.dt)
    stream = StateStream(vcfg, suite.sim_node.markers_rate_hz, suite.sim_node.joint_states)
    quasi_static = suite.stress_node.quasi_static
    period = suite.diagnostics.period
    n_samples = int(round(duration * rate))
    peak = {k: 0.0 for k in links}
    wall0 = time.monotonic()
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=n_samples, desc="simulate", unit="sample", file=sys.stderr, disable=not sys.stderr.isatty())
    with BagWriter(out, overwrite=overwrite, custom_data={"track_twin.source": "track-twin simulate"}) as bag:
        for t in TOPICS:
            if t.publisher in ("sim", "stress", "every node"):
                bag.add_topic(t.name, t.type_name, qos_profiles=[offered_qos_for(t.name)])
        sim.settle()
        epoch = time.time_ns() - int(round(sim.t * 1e9))
        next_diag = sim.t
        count = 0
        for snap in sim.run(duration=duration, every=every):
            t_ns = epoch + int(round(snap.t * 1e9))
            for topic, msg in stream.messages(snap.t, snap.step, snap.bodies, snap.contacts, snap.joints):
                bag.write(topic, encode(msg), t_ns)
            cols = est.update(snap.bodies, snap.contacts, snap.joints, snap.step)
            bag.write("/track/link_stress", encode(link_stress_msg(cols, snap.step, snap.t)), t_ns)
            if quasi_static:
                static = est.static(snap.bodies, snap.contacts, snap.joints, snap.step)
                bag.write("/track/link_stress", encode(link_stress_msg(static, snap.step, snap.t)), t_ns)
            vm = np.asarray(cols["von_mises"])
            for k in links:
                peak[k] = max(peak[k], float(vm[cols["link_id"] == k].max(initial=0.0)))
            if snap.t >= next_diag - 1e-9:
                stamp = stamp_of(snap.t)
                bag.write("/diagnostics", encode(_diag_array(stamp, "track_sim_node: simulation", 0, "running",
                                                             {"sim_time": f"{snap.t:.3f}", "step": snap.step})),
                          t_ns)
                bag.write("/diagnostics", encode(_diag_array(stamp, "track_stress_node: output", 0, "publishing",
                                                             {"samples": count + 1})), t_ns)
                next_diag += period
            count += 1
            if bar is not None:
                bar.update(1)
    if bar is not None:
        bar.close()
    return RunSummary(Path(out), count, count / rate, time.monotonic() - wall0, peak)


def add_simulate_command(sub) -> None:
    from track_twin.paths import default_config

    p = sub.add_parser("simulate", help="simulate + estimate stresses without DDS, write a bag (batch path)")
    p.add_argument("--duration", type=float, required=True, help="simulated seconds after settling")
    p.add_argument("--out", type=Path, required=True, help="bag directory to write")
    p.add_argument("--params", type=Path, default=default_config("suite.yaml"), help="suite parameter YAML")
    p.add_argument("--overwrite", action="store_true", help="replace an existing bag")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_simulate)


def _cmd_simulate(args) -> int:
    summary = simulate(args.out, args.duration, args.params, progress=not args.quiet, overwrite=args.overwrite)
    print(summary.table())
    return 0
