"""Test helpers for suite processes: start a node or tool as a subprocess, capture its output,
stop it cleanly (SIGINT, then SIGKILL), and spin an rclpy node until a condition holds (no fixed
sleeps: every wait is on a condition with a deadline)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable


class Proc:
    """A suite process; output goes to a temp file (no pipe to fill up)."""

    def __init__(self, *argv: str, env: dict | None = None):
        self.log = tempfile.NamedTemporaryFile("w+", prefix="proc_", suffix=".log", delete=False)
        self.argv = [sys.executable, *argv]
        self.p = subprocess.Popen(self.argv, stdout=self.log, stderr=subprocess.STDOUT,
                                  env={**os.environ, **(env or {})}, start_new_session=True)

    def output(self) -> str:
        self.log.flush()
        with open(self.log.name) as f:
            return f.read()

    def alive(self) -> bool:
        return self.p.poll() is None

    def stop(self, sig=signal.SIGINT, timeout: float = 20.0) -> int:
        if self.p.poll() is None:
            self.p.send_signal(sig)
            try:
                self.p.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                self.p.kill()
                self.p.wait()
        return self.p.returncode

    def wait(self, timeout: float) -> int:
        return self.p.wait(timeout=timeout)

    def __enter__(self) -> Proc:
        return self

    def __exit__(self, *exc) -> None:
        self.stop()
        self.log.close()
        os.unlink(self.log.name)


def spin_until(node, pred: Callable[[], bool], timeout: float, what: str, procs: tuple[Proc, ...] = ()) -> None:
    """Spin ``node`` until ``pred()``; fail with ``what`` (and the processes' output) on timeout or
    if a process died."""
    import rclpy

    deadline = time.monotonic() + timeout
    while not pred():
        for p in procs:
            if not p.alive():
                raise AssertionError(f"{' '.join(p.argv[1:3])} exited ({p.p.returncode}) while waiting for "
                                     f"{what}:\n{p.output()[-3000:]}")
        if time.monotonic() > deadline:
            tails = "\n".join(p.output()[-2000:] for p in procs)
            raise AssertionError(f"timeout ({timeout} s) waiting for {what}\n{tails}")
        rclpy.spin_once(node, timeout_sec=0.02)
