"""``track-twin up``: the suite's launcher (ROS ``launch`` is not available from PyPI).

Starts the recorder, the stress node and the simulation node as separate processes with the
suite parameter YAML, in that order, and waits for discovery before the simulation publishes its
first sample:

1. the stress node starts; for ``launcher.peer_check`` seconds the launcher listens on its
   namespace's /diagnostics for another twin's simulation node (it reports at 1 Hz from start-up):
   if one is there, the run is refused (exit 2, one line naming it) before this twin records or
   publishes anything, so two twins never mix their streams on one domain and namespace (with
   different namespaces both run). A live simulation is told by its reports, not by the DDS graph,
   which keeps a SIGKILLed process's nodes for the participant lease (20 s). Each launcher also
   claims its namespace on /diagnostics from its first moment (``track_twin_launcher: run``, run
   id and start time), so of two ``up`` started within seconds of each other, before either
   simulation reports, the later one is refused too. Then the recorder (if ``--record``) starts;
2. the launcher (itself a small rclpy node, with a second one, ``track_twin_launcher_steps``, that
   polls the last step of the two full-rate streams) waits until the stress node subscribed to
   /track/link_loads: started with ``--wait-node`` for the launcher's poll and the recorder, it
   subscribes to its input only once its ``/track/link_stress`` publisher matched both by name
   (also when it is restarted);
3. the simulation node starts with ``--wait-node`` for the stress node (/track/link_loads), the
   launcher's poll (/track/body_states) and the recorder (every topic), and publishes nothing until
   each of them, and every other compatible subscription the DDS graph shows, matched
   (:func:`track_twin.nodes.common.unmatched_subscribers`): a dashboard's or a stranger's early
   subscription cannot stand in for the recorder and cost the bag its first samples;
4. that gate counts the readers the *writer* matched, but a DDS reader drops what a writer sends
   before the reader itself matched it (discovery runs each way on its own; a CI run lost the
   first 23 stresses so). So the simulation starts paused (``--start-paused``) and the launcher
   resumes it (``~/resume``) once the stress node's input (its ``subscriber`` status), the
   launcher's poll and the recorder (``matched TOPIC from NODE`` lines) name the simulation node,
   and the recorder names the stress node on /track/link_stress
   (:func:`track_twin.nodes.common.matched_publishers`).

Stopping (``--duration`` reached, Ctrl-C, SIGTERM, or a node failure) goes the other way: the
simulation stops first, the launcher waits until the stress node has answered the last published
step (drain), then stops the stress node and finally the recorder, which finalises the bag, each with
SIGTERM (:mod:`track_twin.children`). A child that does not exit within ``launcher.shutdown_timeout``
gets SIGKILL. Children
run in their own sessions (a terminal's Ctrl-C reaches only the launcher, which keeps the order)
and die with the launcher if it is killed (PR_SET_PDEATHSIG).

``--namespace NAME`` runs the twin under ``/NAME`` (every node gets ``--ros-args -r
__ns:=/NAME``, the recorder ``--namespace NAME``, the launcher's own node lives there too): its
topics are ``/NAME/track/...``, ``/NAME/clock``, ``/NAME/diagnostics`` (see
:func:`track_twin.topics.resolve`), so twins in different namespaces share a DDS domain without
cross-talk, each with its own bag.

``--restart on-failure`` restarts a stress node or recorder that died (up to
``launcher.max_restarts`` times each); a restarted stress node starts its filters again (warm-up),
a restarted recorder records into ``<bag>.restart<n>`` beside the first bag (the bag of the one that
died is left unfinalised for ``track-twin bag repair``); messages published while it was down are
not in either. The simulation is never restarted (its exit ends the run).

Exit codes: 0 clean run; 2 configuration error, or another twin runs in the namespace; 3 the
simulation diverged; 4 discovery timeout; 5 a node failed and was not (or no longer) restarted,
or a recorded run holds no simulation state (stopped or reset before the first sample);
6 the run completed after restarting a failed node (``--restart on-failure``).
"""

from __future__ import annotations

import os
import secrets
import signal
import sys
import threading
import time
from pathlib import Path

from track_core.contract import (
    EXIT_CONFIG,
    EXIT_DISCOVERY,
    EXIT_DIVERGED,
    EXIT_NODE_FAILED,
    EXIT_OK,
    EXIT_RESTARTED,
    LAUNCHER_NODE,
    LAUNCHER_STEPS_NODE,
    RECORDER_NODE,
    SIM_NODE,
    STRESS_NODE,
    Topics,
    describe_exit,
)
from track_twin.argtypes import new_bag_dir, non_negative, seconds_or_zero
from track_twin.bag.cdr import header_step_and_run
from track_twin.children import Child
from track_twin.runtime.health import OK
from track_twin.startup import StartupWatch
from track_twin.suite_config import recorded_topics


class Launcher:
    """Runs the suite; :meth:`run` returns the launcher's exit code."""

    def __init__(self, params: Path, duration: float | None, record: Path | None, restart: str | None = None,
                 quiet: bool = False, real_time_factor: float | None = None, extra_sim_args: list[str] | None = None,
                 namespace: str = ""):
        from track_twin.suite_config import load_suite_params
        from track_twin.topics import normalize_namespace

        self.namespace = normalize_namespace(namespace)  # ValueError (one line) for a bad name
        self.params = Path(params)
        self.cfg, _ = load_suite_params(self.params)  # fail early with one line on a bad file
        self.duration = duration
        self.record = Path(record) if record else None
        self.restart = restart or self.cfg.launcher.restart
        self.quiet = quiet
        py = sys.executable
        base = ["--params", str(self.params)]
        ns_args = ["-r", f"__ns:={self.namespace}"] if self.namespace else []
        # the run's id: the sim node stamps it on every message, the stress node and this launcher
        # take that run's messages only, the recorder keeps it in the bag's metadata
        self.run_id = secrets.randbits(62) + 1
        run_arg = ["-p", f"run_id:={self.run_id}"]
        ros = ["--ros-args", *ns_args, *run_arg]
        if duration is not None:
            ros += ["-p", f"duration:={float(duration)}"]
        if real_time_factor is not None:
            ros += ["-p", f"real_time_factor:={float(real_time_factor)}"]
        n_subs = 1 + (1 if self.record else 0)
        self.children: dict[str, Child] = {}
        self.bags: list[Path] = []
        if self.record:
            names = recorded_topics(self.cfg)
            self._record_topics = [] if names is None else ["--topics", *names]
            self.bags.append(self.record)
            self.children["record"] = Child("record", self._record_argv(self.record))
        # the stress node subscribes to the states only once the launcher (and the recorder) matched
        # its output, so no stress goes unrecorded, also after a restart (--restart on-failure)
        # by name: another node's subscription (a dashboard's, a test's, a stranger's) must not
        # stand in for the recorder's or the launcher's (track_twin.nodes.common.unmatched_subscribers)
        rec_wait = ["--wait-node", RECORDER_NODE] if self.record else []
        self.children["stress"] = Child("stress", [py, "-m", "track_twin.nodes.stress_node", *base,
                                                   "--wait-subscribers", str(n_subs),
                                                   "--wait-node", LAUNCHER_STEPS_NODE, *rec_wait,
                                                   "--wait-timeout", str(self.cfg.launcher.discovery_timeout),
                                                   "--ros-args", *ns_args, *run_arg])
        self.children["sim"] = Child("sim", [py, "-m", "track_twin.nodes.sim_node", *base,
                                             "--wait-subscribers", str(n_subs),
                                             "--wait-state", "1" if self.record else "0",
                                             "--wait-others", "1" if self.record else "0",
                                             "--wait-node", f"{STRESS_NODE}:{Topics.LINK_LOADS}",
                                             "--wait-node", f"{LAUNCHER_STEPS_NODE}:{Topics.BODY_STATES}", *rec_wait,
                                             "--start-paused",
                                             "--wait-timeout", str(self.cfg.launcher.discovery_timeout),
                                             *(extra_sim_args or []), *ros])
        self.last_state_step = -1
        self.last_stress_step = -1
        self.last_stress_wall = 0.0
        self.undecodable = 0  # polled messages without a readable step (foreign publishers)
        self.foreign = 0  # polled messages of another run
        self.watch = StartupWatch(self.run_id)  # peers, claims, who matched the simulation (track_twin.startup)
        self.unmatched = ""  # what has not matched the simulation yet (start-up)
        self._recorded: dict[str, str] | None = None  # recorded topic -> its publisher node (start-up)
        self.why = ""  # why the run failed or was refused (one line), if the launcher knows better than its code
        self._stop = threading.Event()

    def _record_argv(self, bag: Path) -> list[str]:
        ns = ["--namespace", self.namespace] if self.namespace else []
        opts = ["--nice", str(self.cfg.recorder.nice)] if self.cfg.recorder.nice else []
        opts += ["--compression", self.cfg.recorder.compression]
        return [sys.executable, "-m", "track_twin.record", "-o", str(bag), "--run-id", str(self.run_id), *ns, *opts,
                *self._record_topics]

    def _continuation_bag(self, n: int) -> Path:
        """A restarted recorder cannot reopen the bag its predecessor left (unfinalised): it records
        into ``<bag>.restart<n>`` beside it."""
        return self.record.with_name(f"{self.record.name}.restart{n}")

    # ---- the launcher's own small node ----------------------------------------------------------
    def _start_node(self):
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray

        from track_twin.dds import use_suite_profile
        from track_twin.nodes.common import add_heap_trim
        from track_twin.topics import message_class, qos_profile, topic

        use_suite_profile()  # the children inherit it (the same profile: they would set it themselves)
        self._ctx = rclpy.Context()
        rclpy.init(context=self._ctx, args=["track-twin-up"])
        ns = self.namespace or None
        self.node = rclpy.create_node(LAUNCHER_NODE, context=self._ctx, namespace=ns,
                                      start_parameter_services=False)
        # the two full-rate streams are only polled for their last step (a few times a second, on a
        # node no executor spins): a callback per message cost the launcher ~0.3 of a core at 500 Hz
        self._poll_node = rclpy.create_node(LAUNCHER_STEPS_NODE, context=self._ctx, namespace=ns,
                                            start_parameter_services=False)
        self._steps = []
        for name, attr in ((Topics.BODY_STATES, "last_state_step"), (Topics.LINK_STRESS, "last_stress_step")):
            t = topic(name)
            qos = qos_profile(t)
            qos.depth = 10  # only the newest step matters (reliable still; the writers keep their history)
            sub = self._poll_node.create_subscription(message_class(t.type_name), self._name(name), lambda _: None,
                                                      qos, raw=True)
            self._steps.append((sub, attr))
        self.node.create_subscription(DiagnosticArray, self._name(Topics.DIAGNOSTICS), self._on_diag,
                                      qos_profile(Topics.DIAGNOSTICS))
        self._claim_run()
        from rclpy.executors import SingleThreadedExecutor

        self._ex = SingleThreadedExecutor(context=self._ctx)
        self._ex.add_node(self.node)
        add_heap_trim(self.node)

    def _claim_run(self) -> None:
        """Say on this namespace's /diagnostics, from the start and every 0.5 s, that this launcher
        runs a twin (status ``track_twin_launcher: run``, its run id and wall-clock start): two
        launchers started within a few seconds of each other, before either simulation reports,
        hear each other's claim and the later one (the earlier start, then the lower run id, wins)
        refuses. A SIGKILLed launcher stops claiming at once, unlike its nodes, which the DDS graph
        keeps for the participant lease (20 s)."""
        from track_twin.nodes.common import DiagnosticsPublisher
        from track_twin.runtime.health import HealthStatus

        self.health = HealthStatus(LAUNCHER_NODE)
        self.health.set("run", OK, "starting", **self.watch.claim())
        self._claim = DiagnosticsPublisher(self.node, self.health, 0.5, sim_time=lambda: self.watch.sim_time)
        self._claim.publish()

    def _name(self, suite_topic: str) -> str:
        """A suite topic's name in this twin's namespace."""
        from track_twin.topics import resolve

        return resolve(suite_topic, self.namespace)

    def _spin_once(self, timeout: float) -> None:
        self._ex.spin_once(timeout_sec=timeout)
        self._poll_steps()

    def _poll_steps(self) -> None:
        """The newest step of each polled stream; a message without a readable step (a foreign
        publisher's garbage) is counted in ``undecodable``, one of another run in ``foreign``, and
        skipped, never raised."""
        for sub, attr in self._steps:
            step = None
            while True:
                got = sub.handle.take_message(sub.msg_type, True)
                if got is None:
                    break
                try:
                    s, run = header_step_and_run(got[0])
                except ValueError:
                    self.undecodable += 1
                    continue
                if run == self.run_id:
                    step = s
                else:
                    self.foreign += 1
            if step is not None:
                setattr(self, attr, step)
                if attr == "last_stress_step":
                    self.last_stress_wall = time.monotonic()

    def _on_diag(self, msg) -> None:
        started = self.children["sim"].proc is not None
        for st in msg.status:
            self.watch.on_status(st.name, st.message, {kv.key: kv.value for kv in st.values}, started)

    def _spin_for(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self._spin_once(min(0.05, max(0.0, end - time.monotonic())))

    def _wait(self, what: str, pred, timeout: float, while_children_live: bool = True) -> bool:
        """Spin until ``pred()``; False on a stop request, on timeout (said), and, with
        ``while_children_live``, as soon as a started child is dead."""
        deadline = time.monotonic() + timeout
        while not pred():
            if self._stop.is_set() and while_children_live:
                return False
            dead = [c for c in self.children.values() if c.proc is not None and not c.alive()]
            if dead and while_children_live:
                return False
            if time.monotonic() > deadline:
                print(f"[launcher] timeout after {timeout:g} s waiting for {what}", flush=True)
                return False
            self._spin_once(0.05)
        return True

    def _subscribers(self, suite_topic: str, node_name: str) -> int:
        return sum(1 for i in self.node.get_subscriptions_info_by_topic(self._name(suite_topic))
                   if i.node_name == node_name)

    # ---- run --------------------------------------------------------------------------------------
    def run(self) -> int:
        def on_signal(signum, frame):
            self._stop.set()

        old = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
        self._start_node()
        code = EXIT_OK
        try:
            code = self._run()
        finally:
            for s, h in old.items():
                signal.signal(s, h)
            self.node.destroy_node()
            self._poll_node.destroy_node()
            self._ctx.try_shutdown()
        return code

    def _log(self, text: str) -> None:
        print(f"[launcher] {text}", flush=True)

    def _run(self) -> int:
        timeout = self.cfg.launcher.discovery_timeout
        rec = self.children.get("record")
        stress, sim = self.children["stress"], self.children["sim"]
        stress.start(self.quiet)
        if self._other_twin():
            return self._shutdown(EXIT_CONFIG)
        if self._stop.is_set():
            self._log("stop requested during start-up")
            return self._shutdown(EXIT_OK)
        if rec:
            rec.start(self.quiet)
        # the stress node subscribes to its input only once its output matched the launcher's poll
        # and the recorder by name (--wait-node); the simulation then waits for the recorder's
        # subscription to each of its topics (it subscribes to each as the publisher appears)
        ok = self._wait("the stress node and recorder to subscribe and match", lambda: (
            self._subscribers(Topics.LINK_LOADS, STRESS_NODE) >= 1
            and (rec is None or self._subscribers(Topics.LINK_STRESS, RECORDER_NODE) >= 1)), timeout)
        if not ok:
            if self._stop.is_set():
                self._log("stop requested during start-up")
                return self._shutdown(EXIT_OK)
            return self._shutdown(self._failure_code(EXIT_DISCOVERY))
        self._log("stress node" + (" and recorder" if rec else "") + " ready; starting the simulation")
        sim.start(self.quiet)
        code = self._resume_when_matched()
        if code is not None:
            return self._shutdown(code)
        last_print = time.monotonic()
        while True:
            self._spin_once(0.05)
            if self._stop.is_set():
                self._log("stop requested")
                return self._shutdown(EXIT_OK)
            if not sim.alive():
                code = sim.proc.returncode
                self._log(f"simulation {describe_exit(code)}")
                if code == 0:
                    return self._shutdown(EXIT_RESTARTED if self._restarted() else EXIT_OK)
                return self._shutdown({3: EXIT_DIVERGED, 4: EXIT_DISCOVERY, 2: EXIT_CONFIG}.get(code,
                                                                                            EXIT_NODE_FAILED))
            for c in (stress, rec):
                if c is not None and not c.alive():
                    self._log(f"{c.name} node {describe_exit(c.proc.returncode)}")
                    if self.restart == "on-failure" and c.restarts < self.cfg.launcher.max_restarts:
                        c.restarts += 1
                        self._log(f"restarting {c.name} ({c.restarts}/{self.cfg.launcher.max_restarts})")
                        if c is rec:
                            bag = self._continuation_bag(c.restarts)
                            self._log(f"the recorder continues in {bag}; {self.bags[-1]} was left unfinalised "
                                      f"(track-twin bag repair {self.bags[-1]} recovers its complete chunks)")
                            self.bags.append(bag)
                            c.argv = self._record_argv(bag)
                        c.start(self.quiet)
                    else:
                        return self._shutdown(EXIT_NODE_FAILED)
            if not self.quiet and time.monotonic() - last_print > 5.0:
                self._log(f"sim: {self.watch.sim_status}  last step {self.last_state_step}, "
                          f"stress answered {self.last_stress_step}")
                last_print = time.monotonic()

    def _resume_when_matched(self) -> int | None:
        """The simulation starts paused; resume it once its consumers matched it *from their side*
        (a DDS reader drops what an unmatched writer sends, though the writer's gate counted the
        reader): the stress node's input and the launcher's poll name the simulation node, the
        recorder said it matched every topic it records from its publisher. None to go on, else
        the exit code to stop with."""
        sim = self.children["sim"]
        if not self._wait("the simulation node to come up", lambda: self.watch.sim_heard, 3600.0) or \
                not self._wait("the stress node and recorder to match the simulation", self._sim_matched,
                               self.cfg.launcher.discovery_timeout):
            if self._stop.is_set():
                self._log("stop requested during start-up")
                return EXIT_OK
            if not sim.alive():
                return None  # the main loop says how it ended
            dead = [c for c in self.children.values() if c.proc is not None and not c.alive()]
            for c in dead:
                self._log(f"{c.name} node {describe_exit(c.proc.returncode)}")
            if not dead:
                self.why = f"discovery timeout: not matched from the simulation: {self.unmatched}"
            return EXIT_NODE_FAILED if dead else EXIT_DISCOVERY
        from std_srvs.srv import Trigger

        self._log("the simulation is matched from the consumers' side; resuming it")
        client = self.node.create_client(Trigger, f"{SIM_NODE}/resume")
        try:
            if not client.wait_for_service(timeout_sec=self.cfg.launcher.discovery_timeout):
                self._log("the simulation node's resume service never appeared")
                return EXIT_DISCOVERY
            done = client.call_async(Trigger.Request())
            if not self._wait("the simulation to resume", done.done, self.cfg.launcher.discovery_timeout):
                return None if not sim.alive() else (EXIT_OK if self._stop.is_set() else EXIT_DISCOVERY)
        finally:
            self.node.destroy_client(client)
        return None

    def _sim_matched(self) -> bool:
        from track_twin.nodes.common import matched_publishers
        from track_twin.topics import TOPICS

        poll = [n for sub, attr in self._steps if attr == "last_state_step"
                for n in matched_publishers(self._poll_node, sub)]
        rec = self.children.get("record")
        if self._recorded is None:  # {topic: its publisher} of what the recorder records, once
            names = recorded_topics(self.cfg)
            wanted = None if names is None else {"/" + t.lstrip("/") for t in names}
            self._recorded = {self._name(t.name): STRESS_NODE if t.name == Topics.LINK_STRESS else SIM_NODE
                              for t in TOPICS if t.publisher == "sim" or t.name == Topics.LINK_STRESS
                              if wanted is None or t.name in wanted}
        missing = self.watch.unmatched(poll, None if rec is None else list(rec.lines), self._recorded)
        self.unmatched = ", ".join(missing)  # said if it times out
        return not missing

    def _other_twin(self) -> bool:
        """Listen ``launcher.peer_check`` s for another twin's simulation in this namespace, or the
        claim of a launcher that started before this one (:class:`track_twin.startup.StartupWatch`);
        True (and the line saying so in ``why``) if one reports."""
        end = time.monotonic() + self.cfg.launcher.peer_check
        while time.monotonic() < end and not self.watch.other_sim and not self._stop.is_set():
            self._spin_once(0.05)
        self.why = self.watch.refusal(f"namespace {self.namespace or '/'}, "
                                      f"ROS_DOMAIN_ID {os.environ.get('ROS_DOMAIN_ID', '0')}")
        if not self.why:
            self.health.set("run", OK, "running", **self.watch.claim())
        return bool(self.why)

    def _restarted(self) -> bool:
        return any(c.restarts for c in self.children.values())

    def _failure_code(self, default: int) -> int:
        for c in self.children.values():
            if c.proc is not None and not c.alive() and c.proc.returncode == 2:
                return EXIT_CONFIG
        return default

    def _shutdown(self, code: int) -> int:
        t = self.cfg.launcher.shutdown_timeout
        sim, stress, rec = self.children["sim"], self.children["stress"], self.children.get("record")
        if sim.alive():
            sim.stop(t)
        if stress.alive() and self.last_state_step >= 0:
            # drain: the stress node answers every published step before it is stopped, up to the
            # simulation's own last step (its final report), not only the last one the poll saw,
            # which lags on a loaded machine (a run lost its last 64 stresses so); the simulation
            # has exited, which must not end these waits (it used to end them at once)
            self._wait("the simulation's final report", lambda: self.watch.sim_finished, min(2.0, t),
                       while_children_live=False)
            target = max(self.last_state_step, self.watch.sim_last_step)
            self._wait("the stress node to answer the last step",
                       lambda: self.last_stress_step >= target or not stress.alive(), t, while_children_live=False)
        if stress.alive():
            stress.stop(t)
        if rec is not None and rec.alive():
            self._spin_for(0.3)
            rc = rec.stop(t)
            if rc != 0:
                self._log(f"recorder {describe_exit(rc)}")
                code = code or EXIT_NODE_FAILED
        for c in self.children.values():
            if c.proc is not None and c.proc.returncode not in (0, None) and not c.expected_exit:
                if code == 0:
                    code = EXIT_NODE_FAILED
                if self.quiet:  # its output was not echoed: show why it failed (a config error's line)
                    if c.pump is not None:
                        c.pump.join(timeout=2.0)
                    for line in [x for x in c.lines if x.strip()][-3:]:
                        print(f"[{c.name}] {line}", flush=True)
        if code == EXIT_OK and rec is not None and rec.proc is not None and self.last_state_step < 0:
            # a bag without a single simulation step is no successful run (a reset or a stop before
            # the first sample, a simulation that never published)
            self.why = f"no simulation state was recorded: {self.record} holds none"
            code = EXIT_NODE_FAILED
        if self.foreign or self.undecodable:  # counted while polling: said once, not per message
            self._log(f"ignored on {Topics.BODY_STATES} and {Topics.LINK_STRESS}: {self.foreign} message(s) of "
                      f"other runs, {self.undecodable} without a readable step")
        if self.record and rec is not None and rec.proc is not None and self.record.exists():
            self._log(f"bag: {self.record}")
            for i, bag in enumerate(self.bags[1:], 1):
                self._log(f"bag after recorder restart {i}: {bag}")
        return code


def add_up_command(sub) -> None:
    from track_core.paths import default_config

    p = sub.add_parser("up", help="run the live suite (sim, stress, recorder) over DDS")
    p.add_argument("--duration", type=seconds_or_zero, default=None, help="simulated seconds after settling (default: "
                   "sim_node.duration of the params file; 0 = until Ctrl-C)")
    p.add_argument("--record", type=new_bag_dir, default=None, help="record every topic into this bag directory "
                   "(new, or an empty directory)")
    p.add_argument("--params", type=Path, default=default_config("suite.yaml"), help="suite parameter YAML")
    p.add_argument("--scenario", default=None, help="scenario NAME (config/scenarios) or FILE over --params; "
                   "resolved beside the --record bag (<bag>.scenario) or in a temporary folder")
    p.add_argument("--restart", choices=("never", "on-failure"), default=None, help="restart a failed node")
    p.add_argument("--real-time-factor", type=non_negative, default=None, help="override sim_node.real_time_factor")
    p.add_argument("--quiet", action="store_true", help="do not echo the nodes' output")
    p.add_argument("--namespace", default="", help="run the twin under /NAME: topics /NAME/track/..., "
                   "/NAME/clock, ... (default: the root namespace, topics /track/...)")
    p.set_defaults(func=_cmd_up)


def _cmd_up(args) -> int:
    from track_twin.scenario import run_params

    params = run_params(args.scenario, args.params, args.record, "track-twin up")
    try:
        launcher = Launcher(params, args.duration, args.record, args.restart, args.quiet, args.real_time_factor,
                            namespace=args.namespace)
    except ValueError as e:
        print(f"track-twin up: {e}", file=sys.stderr)
        return EXIT_CONFIG
    code = launcher.run()
    if code not in (EXIT_OK, EXIT_RESTARTED):
        print(f"track-twin up: {launcher.why or describe_launcher_exit(code)}", file=sys.stderr)
    return code


def describe_launcher_exit(code: int) -> str:
    return describe_exit(code)


if os.name != "posix":  # pragma: no cover
    raise ImportError("track_twin.launch needs a POSIX system")
