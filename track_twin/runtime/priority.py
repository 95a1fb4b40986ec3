"""CPU scheduling of the suite's processes (rclpy-free, Linux).

On a machine with few cores the simulation node, the stress node and the recorder compete for the
CPU at every published instant: the simulation publishes, and the stress node and the recorder
wake at once while the simulation goes on stepping. Under the fair scheduler the stress node then
waits behind the others now and then, and its state->stress latency gets a tail of tens of
milliseconds (bench/bench_soak.py). Two settings bound it:

* :func:`set_realtime`: ``SCHED_RR`` at a priority, for the two latency-critical nodes (the stress
  node above the simulation node). A waking real-time thread runs at once. Their CPU is bounded
  by the published rate (the simulation is paced, the stress node works only when loads arrive),
  so the recorder and everything else still get the rest. Needs ``CAP_SYS_NICE`` or an
  ``RLIMIT_RTPRIO`` (``ulimit -r``) at or above the priority; refused, the process goes on at
  normal priority and the caller reports why.
* :func:`lower_priority`: a higher niceness for the recorder, a sink with deep queues.

Both set every thread of the process: the threads to come (DDS's, the simulation loop's) inherit
the setting from the thread that creates them, and the ones already running (numpy's BLAS pool,
the DDS threads that ``rclpy.init`` started) are set one by one: on Linux a policy or niceness
belongs to a thread.
"""

from __future__ import annotations

import os
from pathlib import Path

MAX_PRIORITY = 99
"""The largest ``SCHED_RR`` priority on Linux (``sched_get_priority_max``)."""


def _threads() -> list[int]:
    tasks = Path("/proc/self/task")
    return [int(t.name) for t in tasks.iterdir()] if tasks.is_dir() else [0]


def _set_all(policy: int, priority: int) -> None:
    param = os.sched_param(priority)
    os.sched_setscheduler(0, policy, param)  # this thread first: a refusal raises before any other changed
    for tid in _threads():
        try:
            os.sched_setscheduler(tid, policy, param)
        except ProcessLookupError:  # the thread ended meanwhile
            pass


def set_realtime(priority: int) -> str | None:
    """Put every thread of this process in ``SCHED_RR`` at ``priority`` (1..99). Returns None
    when done, else the one-line reason it was not (the process is left as it was)."""
    if not 1 <= priority <= MAX_PRIORITY:
        return f"real-time priority {priority} is outside 1..{MAX_PRIORITY}"
    if not hasattr(os, "SCHED_RR"):
        return "real-time scheduling is not available on this platform"
    try:
        _set_all(os.SCHED_RR, priority)
    except PermissionError:
        return (f"SCHED_RR priority {priority} not permitted (needs CAP_SYS_NICE or ulimit -r >= {priority}); "
                "normal scheduling")
    except OSError as e:
        return f"SCHED_RR priority {priority} refused ({e.strerror or e}); normal scheduling"
    return None


def set_normal() -> None:
    """Every thread of this process back to normal (``SCHED_OTHER``) scheduling; always allowed."""
    if hasattr(os, "SCHED_OTHER"):
        _set_all(os.SCHED_OTHER, 0)


def policy_name(pid: int = 0) -> str:
    """``"SCHED_RR <priority>"`` or ``"SCHED_OTHER"`` (etc.) of a process (0: this one)."""
    policy = os.sched_getscheduler(pid)
    names = {getattr(os, n): n for n in ("SCHED_OTHER", "SCHED_FIFO", "SCHED_RR", "SCHED_BATCH", "SCHED_IDLE")
             if hasattr(os, n)}
    name = names.get(policy, str(policy))
    return f"{name} {os.sched_getparam(pid).sched_priority}" if name in ("SCHED_RR", "SCHED_FIFO") else name


def lower_priority(increment: int) -> None:
    """Raise the niceness of every thread of this process by ``increment`` (see module doc)."""
    new = os.nice(increment)
    for tid in _threads():
        try:
            os.setpriority(os.PRIO_PROCESS, tid, new)
        except (ProcessLookupError, PermissionError):   # ended meanwhile; raising is always allowed
            pass
