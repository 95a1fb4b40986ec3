"""The simulation node's loop, without ROS: settle, wait until the consumers are ready, then
simulate interval by interval, paced (:class:`track_twin.runtime.pacing.Pacer`), handing every
published sample to a callback; commands, the live chassis wrench
(:mod:`track_twin.runtime.wrench`), pause, resume and reset from any thread.

Published time and step keep increasing across a reset (the simulator goes back to its settled
state, the stream goes on), so consumers and bags see one monotonic stream. A reset before the
first sample just restores the settled state. A divergence is reported on the ``simulation``
status (ERROR) and ends the loop with exit code 3.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable

from track_core.contract import EXIT_DISCOVERY, EXIT_DIVERGED, EXIT_OK
from track_twin.runtime.health import ERROR, OK, WARN, HealthStatus
from track_twin.runtime.pacing import Pacer, RateMeter
from track_twin.runtime.validate import MAX_COMMAND, check_command
from track_twin.runtime.wrench import WrenchLimits, check_wrench, planar

__all__ = ["SimRunner", "MAX_COMMAND"]


class SimRunner:
    """Runs ``sim`` (a :class:`track_sim.Simulator`) in samples of ``every`` integration steps.

    publish(t, step, snapshot): called for each sample with the published (monotonic) time and
    step. duration: sim seconds after settling (0: until stopped). rtf: real-time factor (0: as
    fast as possible). wait_ready(stop_event) -> bool: called once after settling, before the
    first sample (the node waits for its subscribers there); False ends the run with exit 4.
    on_reset(): called after a reset (the node restarts its marker throttle). wrench_limits: the
    largest accepted chassis wrench (None: no magnitude limit, only finiteness and frame).
    on_behind(achieved) (an attribute, default None): called from the stepping thread for each
    window of about a second in which the run fell below 95 % of the requested pace.
    """

    def __init__(self, sim, every: int, duration: float, rtf: float, publish: Callable, health: HealthStatus,
                 wait_ready: Callable[[threading.Event], bool] | None = None,
                 on_reset: Callable[[], None] | None = None, wrench_limits: WrenchLimits | None = None,
                 sleep: Callable[[float], None] = time.sleep, clock: Callable[[], float] = time.monotonic):
        self.sim, self.every, self.duration = sim, int(every), float(duration)
        self.publish, self.health = publish, health
        self.wait_ready, self.on_reset, self.sleep = wait_ready, on_reset, sleep
        self.on_behind: Callable[[float], None] | None = None
        self._looping = False
        self.period = self.every * sim.dt
        self.pacer = Pacer(rtf, self.period, clock=clock)
        self.meter = RateMeter(clock=clock)
        self._lock = threading.Lock()
        self._running = threading.Event()
        self._running.set()
        self._stop = threading.Event()
        self._reset_requested = False
        self._cmd: float | None = None
        self._wrench: tuple[float, float, float] | None = None
        self.wrench_limits = wrench_limits or WrenchLimits(math.inf, math.inf)
        self.step_offset, self.t_offset = 0, 0.0
        self.last_t: float | None = None
        self.last_step: int | None = None
        self.published = 0
        self.resets = 0
        self.exit_code = EXIT_OK
        self.error = ""
        health.set("simulation", OK, "starting")

    # ---- inputs (any thread) --------------------------------------------------------------------
    def command(self, omega: float) -> str | None:
        """Queue a sprocket speed command (rad/s); returns why it was rejected
        (:func:`~track_twin.runtime.validate.check_command`), or None."""
        bad = check_command(omega)
        if bad is None:
            with self._lock:
                self._cmd = float(omega)
        return bad

    def chassis_wrench(self, frame_id: str, force, torque) -> tuple[str, str] | None:
        """Queue a live chassis wrench (``force``, ``torque``: x, y, z in ``frame_id``, N and N m),
        applied from the next interval and held until the next one. A rejected one
        (:func:`~track_twin.runtime.wrench.check_wrench`) is counted as a fault of its kind on the
        ``chassis wrench`` status and ignored (the wrench in force stays); returns ``(fault kind,
        reason)`` then, else None."""
        bad = check_wrench(frame_id, force, torque, self.wrench_limits)
        if bad is not None:
            self.health.fault(bad[0], "chassis wrench", bad[1])
            return bad
        with self._lock:
            self._wrench = planar(force, torque)
        return None

    def pause(self) -> None:
        self._running.clear()
        self.health.set("simulation", OK, "paused")

    def resume(self) -> None:
        self._running.set()
        if self._looping:  # settling or waiting for subscribers says so itself
            self.health.set("simulation", OK, "running")

    def reset(self) -> None:
        """Back to the settled initial state at the next interval (time and step go on; a paused
        simulation is reset and stays paused)."""
        with self._lock:
            self._reset_requested = True

    def stop(self) -> None:
        self._stop.set()
        self._running.set()

    @property
    def stopped(self) -> bool:
        return self._stop.is_set()

    @property
    def paused(self) -> bool:
        return not self._running.is_set()

    @property
    def sim_time(self) -> float:
        """The sim time of the last published sample, s (0, the start of the published stream,
        before the first one; it goes on across a reset): what the node stamps its /diagnostics
        with, so its health sits on the same time line as its data."""
        t = self.last_t
        return 0.0 if t is None else t

    # ---- the loop ----------------------------------------------------------------------------------
    def run(self) -> int:
        """Settle, wait until ready, simulate until the duration, a stop or a divergence. Returns
        the exit code (0, 3 diverged, 4 not ready)."""
        from track_sim import SimulationDiverged

        try:
            self.health.set("simulation", OK, "settling")
            self.sim.settle()
            if self.wait_ready is not None and not self.wait_ready(self._stop):
                self.exit_code = EXIT_DISCOVERY
                return self.exit_code
            self._loop()
            self.health.set("simulation", OK, "finished", sim_time=f"{self.sim.t + self.t_offset:.3f}",
                            last_step=-1 if self.last_step is None else self.last_step, published=self.published)
        except SimulationDiverged as e:
            self.error = f"simulation diverged: {e}"
            self.health.set("simulation", ERROR, f"diverged: {e}")
            self.exit_code = EXIT_DIVERGED
        finally:
            self._stop.set()
        return self.exit_code

    def _now(self) -> float:
        """The published (continuous) sim time: it goes on across resets."""
        return self.sim.t + self.t_offset

    def _end_time(self) -> float:
        """``duration`` s of published sim time from the start (resets do not restart it)."""
        return self._now() + self.duration if self.duration > 0 else math.inf

    def _loop(self) -> None:
        sim = self.sim
        t_end = self._end_time()
        self.pacer.anchor(self._now())
        self.meter.start(self._now())
        self._looping = True
        self.health.set("simulation", OK, "running" if self._running.is_set() else "paused")
        while not self._stop.is_set() and self._now() < t_end - 1e-9:
            if not self._running.is_set():
                self._apply_inputs()           # a reset while paused is applied; it stays paused
                self._running.wait(0.1)
                self.pacer.anchor(self._now())
                self.meter.start(self._now())
                continue
            self._apply_inputs()
            for snap in sim.run(duration=self.period, every=self.every, record=True):
                self._emit(snap)
            wait = self.pacer.delay(self._now())
            if wait > 0:
                self.sleep(wait)
            self.pacer.released()
            achieved = self.meter.update(self._now())
            if achieved is not None:
                self._report_pace(achieved)

    def _apply_inputs(self) -> None:
        """Apply a queued command, chassis wrench and reset (the end time is in published sim time, so a reset
        does not move it)."""
        with self._lock:
            cmd, self._cmd = self._cmd, None
            wrench, self._wrench = self._wrench, None
            reset, self._reset_requested = self._reset_requested, False
        sim = self.sim
        if reset:
            sim.reset()
            if self.last_step is not None:  # the next sample (one interval on) continues the stream
                self.step_offset, self.t_offset = self.last_step - sim.step, self.last_t - sim.t
            if self.on_reset is not None:
                self.on_reset()
            self.resets += 1
            self.health.set("reset", OK, f"reset to the settled state after step {self.last_step}",
                            resets=self.resets, sim_time=f"{self._now():.3f}")
            self.pacer.anchor(self._now())
        if cmd is not None:
            sim.set_sprocket_speed(cmd)
        if wrench is not None:
            sim.set_chassis_wrench(*wrench)

    def _emit(self, snap) -> None:
        t, step = snap.t + self.t_offset, snap.step + self.step_offset
        self.publish(t, step, snap)
        self.published += 1
        self.last_t, self.last_step = t, step

    def _report_pace(self, achieved: float) -> None:
        rtf = self.pacer.rtf
        values = dict(sim_time=f"{self.sim.t + self.t_offset:.3f}", last_step=self.last_step,
                      achieved_rtf=f"{achieved:.3f}", requested_rtf=rtf, slips=self.pacer.slips,
                      published=self.published, sprocket_speed=f"{self.sim.sprocket_speed:.4f}",
                      chassis_wrench=" ".join(f"{v:.6g}" for v in self.sim.chassis_wrench),
                      **tension_values(self.sim.tensions()))
        if rtf > 0 and achieved < 0.95 * rtf:
            self.health.set("pace", WARN, f"cannot keep pace: achieved real-time factor {achieved:.2f} < requested "
                            f"{rtf:g}", **values)
            if self.on_behind is not None:
                self.on_behind(achieved)
        else:
            self.health.set("pace", OK, "keeping pace" if rtf > 0 else "free running", **values)


def tension_values(tensions: dict[str, float]) -> dict[str, str]:
    """Diagnostic values of :meth:`track_sim.Simulator.tensions`: the span tensions and the
    tensioner's force in N, the idler's travel in mm."""
    return {(f"{k}_mm" if k == "idler_travel" else f"{k}_N"): (f"{v * 1e3:.3f}" if k == "idler_travel" else f"{v:.0f}")
            for k, v in tensions.items()}
