"""What ``track-twin up`` learns before its simulation publishes, without ROS: the launcher
(:mod:`track_twin.launch`) feeds it the statuses it hears on its namespace's /diagnostics and its
recorder's output lines, and asks it two questions.

* :meth:`StartupWatch.refusal`: is another twin running, or starting, in this namespace? Another
  twin's simulation reports (a live one, told by its reports, not by the DDS graph, which keeps a
  SIGKILLed process's nodes for the participant lease), or another launcher's claim
  (``track_twin_launcher: run``, its run id and wall-clock start, every 0.5 s from its first
  moment) came from a launcher that started before this one (the earlier start wins, then the
  lower run id; both launchers order the pair alike, so exactly one of them refuses).
* :meth:`StartupWatch.unmatched`: which consumer has not yet matched the simulation *from its
  side*? A DDS reader drops what a writer sends before the reader itself matched it, though the
  writer's count (the simulation's start gate) already includes the reader; so the simulation
  starts paused and is resumed once the stress node's input (its ``subscriber`` status), the
  launcher's own poll and the recorder (its ``matched TOPIC from NODES`` lines, every topic it
  records, the stress node's on the stress topic) name their publishers.
"""

from __future__ import annotations

import math
import re
import time
from collections.abc import Iterable, Mapping

from track_core.contract import LAUNCHER_NODE, SIM_NODE, STRESS_NODE, Topics

__all__ = ["StartupWatch", "recorder_matched", "recorder_matched_line"]

_RECORDER_MATCHED = re.compile(r"(?:^|track-record: )matched (\S+) from (.+)$")


def recorder_matched_line(topic: str, nodes: Iterable[str]) -> str:
    """The recorder's line (it prints it after ``track-record: ``) when its subscription to
    ``topic`` has matched every publisher the graph shows, ``nodes`` their names: matched from the
    reader's side, so nothing those publishers send from now on is dropped for want of a match."""
    return f"matched {topic} from {', '.join(nodes)}"


def recorder_matched(lines: Iterable[str]) -> dict[str, list[str]]:
    """{topic: publisher nodes} from the recorder's output lines (:func:`recorder_matched_line`,
    with or without its prefix; the latest line of a topic counts)."""
    return {m.group(1): m.group(2).split(", ") for m in (_RECORDER_MATCHED.search(x.strip()) for x in lines) if m}


def _float(text, default: float) -> float:
    try:
        return float(text)
    except (TypeError, ValueError):
        return default


class StartupWatch:
    """The launcher's start-up knowledge; ``started`` is the wall-clock start of this launcher."""

    def __init__(self, run_id: int, started: float | None = None):
        self.run_id = run_id
        self.started = time.time() if started is None else started
        self.peers: dict[str, float] = {}    # other launchers' claims heard: run id -> their start
        self.other_sim = ""                  # another twin's simulation heard before this one started
        self.sim_heard = False               # this twin's simulation node reported
        self.sim_time = 0.0                  # its last reported sim time (the launcher's diagnostics stamp)
        self.sim_status = ""                 # its last pace / simulation status, for the progress line
        self.stress_input_from: list[str] = []  # the publisher nodes the stress node's input matched
        self.sim_last_step = -1              # the last step the simulation reported publishing
        self.sim_finished = False            # it reported its end (finished or diverged)

    def claim(self) -> dict[str, str]:
        """The values of this launcher's ``run`` status."""
        return {"run_id": str(self.run_id), "started": repr(self.started)}

    def on_status(self, name: str, message: str, values: Mapping[str, str], sim_started: bool) -> None:
        """One status heard on /diagnostics; ``sim_started``: this twin's simulation was started."""
        if name.startswith(f"{SIM_NODE}:"):
            if not sim_started and not self.other_sim:
                self.other_sim = f"'{name}' at sim time {values.get('sim_time', '?')} s"
            elif sim_started:
                self.sim_heard = True
                self.sim_time = _float(values.get("sim_time"), self.sim_time)
                self.sim_last_step = max(self.sim_last_step, int(_float(values.get("last_step"), -1)))
                if name == f"{SIM_NODE}: simulation" and message in ("finished", "diverged") or \
                        message.startswith("diverged"):
                    self.sim_finished = True
        rid, started = values.get("run_id", ""), _float(values.get("started"), math.nan)
        if name == f"{LAUNCHER_NODE}: run" and rid.isdigit() and rid != str(self.run_id) and math.isfinite(started):
            self.peers[rid] = started  # a garbled claim is no launcher of this suite: ignored
        if name == f"{STRESS_NODE}: subscriber":
            self.stress_input_from = values.get("matched_from", "").split(",")
        if name.startswith((f"{SIM_NODE}: pace", f"{SIM_NODE}: simulation")):
            self.sim_status = f"{message} " + " ".join(f"{k}={values[k]}" for k in ("sim_time", "achieved_rtf")
                                                       if k in values)

    def refusal(self, where: str) -> str:
        """'' if this twin may run, else the one line that refuses it (``where``: namespace and
        domain, as the line names them)."""
        advice = "stop it, or start this one with --namespace NAME or another ROS_DOMAIN_ID"
        if self.other_sim:
            return f"another twin is running in {where} (its simulation reports {self.other_sim}); {advice}"
        earlier = sorted((started, rid) for rid, started in self.peers.items()
                         if (started, rid) < (self.started, str(self.run_id)))
        if earlier:
            started, rid = earlier[0]
            return (f"another twin is running in {where} (its launcher, run {rid}, started "
                    f"{self.started - started:.1f} s before this one); {advice}")
        return ""

    def unmatched(self, poll_from: Iterable[str], recorder_lines: Iterable[str] | None,
                  recorded: Mapping[str, str]) -> list[str]:
        """Who has not matched the simulation from its side yet, as short phrases ([] when all
        have): ``poll_from`` the publisher nodes the launcher's body-state poll matched,
        ``recorder_lines`` the recorder's output (None: no recorder), ``recorded`` {topic: the node
        that must publish it} for every topic the recorder records."""
        missing = [] if SIM_NODE in self.stress_input_from else [f"the stress node's {Topics.LINK_LOADS}"]
        if SIM_NODE not in poll_from:
            missing.append(f"the launcher's {Topics.BODY_STATES}")
        if recorder_lines is not None:
            said = recorder_matched(recorder_lines)
            missing += [f"the recorder's {name}" for name, node in recorded.items() if node not in said.get(name, ())]
        return missing
