"""Test helpers for suite processes: start a node or tool as a subprocess, capture its output,
stop it cleanly (SIGINT, then SIGKILL), and spin an rclpy node until a condition holds (no fixed
sleeps: every wait is on a condition with a deadline)."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import tempfile
import textwrap
import time
from collections.abc import Callable


class Proc:
    """A suite process; output goes to a temp file (no pipe to fill up)."""

    def __init__(self, *argv: str, env: dict | None = None, prefix: list[str] | tuple[str, ...] = (),
                 unset: tuple[str, ...] = ()):
        """``prefix``: a command the Python process runs under (``ip netns exec NS``: it execs, so
        the pid and signals are the Python process's); ``unset``: environment variables removed."""
        self.log = tempfile.NamedTemporaryFile("w+", prefix="proc_", suffix=".log", delete=False)
        self.argv = [sys.executable, *argv]
        environ = {k: v for k, v in {**os.environ, **(env or {})}.items() if k not in unset}
        self.p = subprocess.Popen([*prefix, *self.argv], stdout=self.log, stderr=subprocess.STDOUT,
                                  env=environ, start_new_session=True)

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


def run_python_json(code: str, env: dict | None = None, timeout: float = 120.0) -> dict:
    """Run ``code`` (dedented) in a fresh interpreter, which must exit 0 (else its stderr is the
    failure) and print one JSON object as its last line; that object. For what must not happen in
    the pytest process (a scheduling change, a heap or DDS state of its own)."""
    p = subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True,
                       timeout=timeout, env=env)
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout.strip().splitlines()[-1])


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


# ---- suite-specific helpers (reliability tests) ----------------------------------------------------
def level_of(status) -> int:
    """A DiagnosticStatus level as an int (rclpy gives a one-byte ``bytes``)."""
    lv = status.level
    return lv[0] if isinstance(lv, (bytes, bytearray)) else int(lv)


def values_of(status) -> dict[str, str]:
    return {kv.key: kv.value for kv in status.values}


def instants_of(bag, topics=None) -> list[tuple[int, dict[str, bytes]]]:
    """The complete instants of a suite bag: (step, {topic: raw CDR}) in step order, of the state
    topics (default) or of ``topics``."""
    from track_twin.bag import BagReader
    from track_twin.bag.cdr import header_step
    from track_twin.topics import STATE_TOPICS

    topics = tuple(STATE_TOPICS if topics is None else topics)
    by_step: dict[int, dict[str, bytes]] = {}
    for m in BagReader(bag).messages(list(topics)):
        by_step.setdefault(header_step(m.raw), {})[m.topic] = bytes(m.raw)
    return [(s, by_step[s]) for s in sorted(by_step) if len(by_step[s]) == len(topics)]


def reference_estimator(params=None):
    """A StressEstimator built exactly as the stress node builds it from the suite params."""
    from track_twin.suite_config import load_suite_params, stress_estimator

    return stress_estimator(load_suite_params(params)[0])


def netns_available() -> str | None:
    """None if this process may create network namespaces (root with ``ip``), else why not."""
    import shutil

    if shutil.which("ip") is None:
        return "the 'ip' command (iproute2) is not installed"
    if os.geteuid() != 0:
        return f"not root (euid {os.geteuid()}); network namespaces need root (CI runs as root)"
    return None


def ip(*args: str) -> str:
    """Run ``ip ARGS`` (iproute2); its stdout, or RuntimeError with its stderr."""
    r = subprocess.run(["ip", *args], capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"ip {' '.join(args)}: {r.stderr.strip()}")
    return r.stdout


@contextlib.contextmanager
def two_namespaces(prefix: str, subnet: str, multicast: bool = False):
    """Two network namespaces joined by a veth pair, ``subnet``.1 in A and ``subnet``.2 in B (a /24
    prefix like "10.213.0"); ``multicast``: route 224.0.0.0/4 over the link (DDS discovery). Yields
    {"a", "b", "veth_b"}; everything is deleted after. Set-up failure: RuntimeError, nothing left."""
    tag = f"{os.getpid() % 100000}"
    a, b, va, vb = f"{prefix}{tag}a", f"{prefix}{tag}b", f"{prefix}v{tag}a", f"{prefix}v{tag}b"
    made = []
    try:
        for ns in (a, b):
            ip("netns", "add", ns)
            made.append(ns)
        ip("link", "add", va, "type", "veth", "peer", "name", vb)
        ip("link", "set", va, "netns", a)
        ip("link", "set", vb, "netns", b)
        for ns, dev, host in ((a, va, 1), (b, vb, 2)):
            ip("-n", ns, "addr", "add", f"{subnet}.{host}/24", "dev", dev)
            ip("-n", ns, "link", "set", "lo", "up")
            ip("-n", ns, "link", "set", dev, "up")
            if multicast:
                ip("-n", ns, "route", "add", "224.0.0.0/4", "dev", dev)
        yield {"a": a, "b": b, "veth_b": vb}
    finally:
        for ns in made:  # deleting a namespace deletes the veth end in it, and with it the pair
            subprocess.run(["ip", "netns", "del", ns], capture_output=True)
