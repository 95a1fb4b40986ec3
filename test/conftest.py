"""Shared test fixtures.

DDS isolation: every test session gets its own ROS_DOMAIN_ID (from the process id) and
localhost-only discovery, set before anything initialises rclpy, so parallel runs (two CI jobs,
a developer's running twin) never cross-talk. Child processes inherit the environment.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
CONFIG = REPO / "config"

os.environ.setdefault("ROS_DOMAIN_ID", str(100 + os.getpid() % 100))  # 100-199: apart from users' 0-99
_WORKER = os.environ.get("PYTEST_XDIST_WORKER", "")  # "gw0", "gw1" under pytest -n 2 (make test)
if _WORKER.startswith("gw"):  # the workers inherit one domain: worker n takes the one 50 n further in 100-199
    os.environ["ROS_DOMAIN_ID"] = str(100 + (int(os.environ["ROS_DOMAIN_ID"]) - 100 + 50 * int(_WORKER[2:])) % 100)
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.pop("ROS_LOCALHOST_ONLY", None)
os.environ.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")


@pytest.fixture(scope="session")
def repo() -> Path:
    return REPO


@pytest.fixture(scope="session")
def config_dir() -> Path:
    return CONFIG


@pytest.fixture(scope="session")
def batch_bag(tmp_path_factory) -> Path:
    """A 2 s bag of the default configuration written by ``track-twin simulate`` (no DDS): real
    messages of every suite topic, shared by the tests that replay or inspect one."""
    import subprocess
    import sys

    bag = tmp_path_factory.mktemp("batch") / "bag"
    r = subprocess.run([sys.executable, "-m", "track_twin.cli", "simulate", "--duration", "2.0", "--out", str(bag),
                        "--quiet"], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    return bag
