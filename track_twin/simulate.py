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

``--namespace NAME``: the topics are written under ``/NAME`` (``/NAME/track/body_states``,
``/NAME/clock``, ...), as ``track-twin up --namespace NAME --record`` records them (both name them
with :func:`track_twin.topics.resolve`); ``report``, ``fatigue`` and ``replay`` find the namespace
from the bag's topics.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from track_core.config import ConfigError
from track_core.contract import SIM_NODE, STRESS_NODE, Topics
from track_twin.argtypes import namespace_name, positive_seconds
from track_twin.runtime.sim_loop import tension_values
from track_twin.suite_config import load_suite_params, steps_per_sample, stress_estimator, vehicle_of
from track_twin.summary import RunSummary
from track_twin.topics import TOPICS, normalize_namespace, resolve


def _diag_array(stamp, node: str, level: int, message: str, values: dict):
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

    msg = DiagnosticArray()
    msg.header.stamp = stamp
    st = DiagnosticStatus(level=bytes([level]), name=node, message=message, hardware_id="track-twin")
    st.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
    msg.status.append(st)
    return msg


def simulate(out: Path, duration: float | None, params: Path | None = None, progress: bool = True,
             overwrite: bool = False, observer=None, scenario: str | Path | None = None,
             namespace: str = "", stop: Callable[[], bool] | None = None) -> RunSummary:
    """Settle, then simulate ``duration`` s (None: the suite's ``sim_node.duration``) and write
    the bag ``out``. Returns a summary.

    ``scenario`` (NAME or FILE): resolved over ``params`` into the folder ``<out>.scenario``
    beside the bag, its name and sha256 kept in the bag's custom data.
    ``observer`` (optional): ``observer.begin(simulator, estimator)`` after settling, then
    ``observer.sample(snapshot, stress_columns, static_columns_or_None)`` at every published
    instant (how ``track-twin sweep`` summarises a case without reading the bag back).
    ``namespace``: the twin's namespace, its topics written under it (``''``: the root one;
    ValueError, one line, for a name ROS refuses). ``stop`` (optional): asked after settling and
    after each sample; True ends the run there with the bag finalised (how the CLI stops on
    SIGINT/SIGTERM without interrupting a write half-way)."""
    from track_sim import Simulator, Vehicle
    from track_twin.bag import BagWriter
    from track_twin.streams import StateStream

    ns = normalize_namespace(namespace)
    stop = stop or (lambda: False)
    custom = {"track_twin.source": "track-twin simulate"}
    sc = None
    if scenario is not None:
        from track_twin.bag.writer import check_output
        from track_twin.scenario import resolve_scenario, scenario_folder

        check_output(out, overwrite)  # the writer's refusal, before touching <out>.scenario
        sc = resolve_scenario(scenario, scenario_folder(out), params)
        params = sc.suite
        custom.update({"track_twin.scenario": sc.name, "track_twin.scenario_sha256": sc.sha256})
    suite, _ = load_suite_params(params)
    duration = _duration(duration, suite, params)
    vpath, vcfg = vehicle_of(suite)
    try:
        sim = Simulator(Vehicle.from_yaml(vpath))
    except ConfigError as e:
        raise (sc.blame(e) if sc is not None else e) from None
    rate = suite.sim_node.publish_rate_hz
    every = steps_per_sample(rate, sim.dt, str(params or "suite.yaml"))
    est = stress_estimator(suite)
    stream = StateStream(vcfg, suite.sim_node.markers_rate_hz, suite.sim_node.joint_states, suite.sim_node.tf_rate_hz)
    n_samples = int(round(duration * rate))
    peak = dict.fromkeys(est.links.tolist(), 0.0)
    wall0 = time.monotonic()
    bar = _progress_bar(n_samples) if progress else None
    with BagWriter(out, overwrite=overwrite, custom_data=custom) as bag:
        _add_topics(bag, ns)
        sim.settle()
        if observer is not None:
            observer.begin(sim, est)
        epoch = time.time_ns() - int(round(sim.t * 1e9))
        writer = _BagStream(bag, epoch, suite.diagnostics.period, sim.t, observer, sim.tensions, ns)
        writer.latched(stream, sim.t)
        run = () if stop() else sim.run(duration=duration, every=every, record=True)   # stopped while settling
        for snap in run:
            writer.sample(snap, stream, est, suite.stress_node.quasi_static, peak)
            if bar is not None:
                bar.update(1)
            if stop():
                break
    if bar is not None:
        bar.close()
    return RunSummary(Path(out), writer.count, writer.count / rate, time.monotonic() - wall0, peak)


def _add_topics(bag, namespace: str) -> None:
    """Every topic a live run publishes (sim node, stress node, /diagnostics; not the inputs) under
    ``namespace``, with the QoS a live recording stores."""
    for t in TOPICS:
        if t.publisher in ("sim", "stress", "every node"):
            bag.add_topic(resolve(t.name, namespace), t.type_name, qos_profiles=[t.offered_qos])


def _duration(duration: float | None, suite, params) -> float:
    """The simulated time: ``duration``, else the suite's sim_node.duration if > 0."""
    if duration is None:
        duration = suite.sim_node.duration
        if duration <= 0.0:
            raise ConfigError(params or "suite.yaml", "sim_node.duration",
                              "0 (until stopped) has no end in a batch run: give --duration")
    if not duration > 0.0:
        raise ConfigError("--duration", "", f"must be > 0 s, got {duration}")
    return float(duration)


def _progress_bar(total: int):
    from tqdm import tqdm

    return tqdm(total=total, desc="simulate", unit="sample", file=sys.stderr, disable=not sys.stderr.isatty())


class _BagStream:
    """Writes the messages of each sample as the live suite would publish them: the sim node's
    state topics, the stress node's LinkStress (and its static analysis), and /diagnostics of both
    once per ``period`` of sim time, each under the twin's ``namespace``."""

    def __init__(self, bag, epoch_ns: int, period: float, t0: float, observer=None, tensions=None,
                 namespace: str = ""):
        self.bag, self.epoch, self.period, self.observer = bag, epoch_ns, period, observer
        self.names = {t.name: resolve(t.name, namespace) for t in TOPICS}
        self.tensions = tensions
        self.next_diag = t0
        self.count = 0

    def latched(self, stream, t: float) -> None:
        """/tf_static and /robot_description, once, at ``t`` (the live node publishes them at start-up)."""
        from track_twin.bag import encode

        for topic, msg in stream.latched(t):
            self.bag.write(self.names[topic], msg if isinstance(msg, bytes) else encode(msg),
                           self.epoch + int(round(t * 1e9)))

    def sample(self, snap, stream, est, quasi_static: bool, peak: dict) -> None:
        from track_msgs.msg import LinkLoads

        from track_twin.bag import encode
        from track_twin.flat_cdr import decode, plan_of
        from track_twin.streams import link_stress_cdr

        bag, t_ns = self.bag, self.epoch + int(round(snap.t * 1e9))
        loads = None
        for topic, msg in stream.messages(snap.t, snap.step, snap.bodies, snap.contacts, snap.joints, snap.loads):
            raw = msg if isinstance(msg, bytes) else encode(msg)
            bag.write(self.names[topic], raw, t_ns)
            if topic == Topics.LINK_LOADS:   # the stress node's input, as it arrives (32-bit floats)
                loads = decode(raw, plan_of(LinkLoads))[2]
        cols = est.update_block(loads, snap.step)
        bag.write(self.names[Topics.LINK_STRESS], link_stress_cdr(cols, snap.step, snap.t), t_ns)
        static = None
        if quasi_static:
            static = est.static_block(loads, snap.step)
            bag.write(self.names[Topics.LINK_STRESS], link_stress_cdr(static, snap.step, snap.t), t_ns)
        if self.observer is not None:
            self.observer.sample(snap, cols, static)
        vm = np.asarray(cols["von_mises"])
        for k in peak:
            peak[k] = max(peak[k], float(vm[cols["link_id"] == k].max(initial=0.0)))
        if snap.t >= self.next_diag - 1e-9:
            self._diagnostics(snap, t_ns)
            self.next_diag += self.period
        self.count += 1

    def _diagnostics(self, snap, t_ns: int) -> None:
        from track_twin.bag import encode
        from track_twin.convert import stamp_of

        stamp = stamp_of(snap.t)
        sim_values = {"sim_time": f"{snap.t:.3f}", "step": snap.step}
        if self.tensions is not None:
            sim_values.update(tension_values(self.tensions(snap)))
        for node, message, values in ((f"{SIM_NODE}: simulation", "running", sim_values),
                                      (f"{STRESS_NODE}: output", "publishing", {"samples": self.count + 1})):
            self.bag.write(self.names[Topics.DIAGNOSTICS], encode(_diag_array(stamp, node, 0, message, values)), t_ns)


def add_simulate_command(sub) -> None:
    from track_core.paths import default_config

    p = sub.add_parser("simulate", help="simulate + estimate stresses without DDS, write a bag (batch path)")
    p.add_argument("--duration", type=positive_seconds, default=None,
                   help="simulated seconds after settling (default: sim_node.duration of the params / scenario)")
    p.add_argument("--out", type=Path, required=True, help="bag directory to write")
    p.add_argument("--params", type=Path, default=default_config("suite.yaml"), help="suite parameter YAML")
    p.add_argument("--scenario", default=None, help="scenario NAME (config/scenarios) or FILE over --params")
    p.add_argument("--overwrite", action="store_true", help="replace an existing bag")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--namespace", type=namespace_name, default="",
                   help="write the topics under /NAME (/NAME/track/..., /NAME/clock, ...) as `up --namespace NAME "
                   "--record` does; report, fatigue and replay find it from the bag (default: /track/...)")
    p.set_defaults(func=_cmd_simulate)


def _cmd_simulate(args) -> int:
    import signal

    stopped: list[int] = []

    def _stop(signum, frame):
        """SIGINT/SIGTERM: the run ends after the sample being written, its bag finalised (an
        exception raised here could cut a bag write in half); a second signal interrupts at once."""
        if stopped:
            raise KeyboardInterrupt
        stopped.append(signum)

    previous = {sig: signal.signal(sig, _stop) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        summary = simulate(args.out, args.duration, args.params, progress=not args.quiet, overwrite=args.overwrite,
                           scenario=args.scenario, namespace=args.namespace, stop=lambda: bool(stopped))
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    print(summary.table())
    if stopped:
        print(f"track-twin: interrupted ({signal.Signals(stopped[0]).name}); the bag holds the samples up to then",
              file=sys.stderr)
        return 130
    return 0
