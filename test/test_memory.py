"""The memory a DDS backlog takes is given back once it drains (track_twin.dds's profile,
track_twin.runtime.memory.HeapTrim): the suite's profile (history memory DYNAMIC, rmw's other
choices kept) and when it leaves the user's settings alone; the trim's rule and its effect on a
real fragmented heap; and over DDS, a reader whose 1000-deep queue filled while nobody took from
it returns to its resident size once it is drained, which it did not under rmw_fastrtps' own
memory policy.

The heap and DDS checks run in child processes: a pytest worker's heap is not a clean one."""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET

import pytest
from helpers.procs import run_python_json

from track_twin import dds
from track_twin.runtime.memory import HeapTrim

NS = "{http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles}"


# ---- the profile -----------------------------------------------------------------------------------

def test_profile_gives_history_memory_back_and_keeps_rmw_choices():
    root = ET.fromstring(dds.profile_xml())
    writer, reader = root.find(f"{NS}data_writer"), root.find(f"{NS}data_reader")
    assert writer.get("is_default_profile") == reader.get("is_default_profile") == "true"
    for e in (writer, reader):
        assert e.findtext(f"{NS}historyMemoryPolicy") == "DYNAMIC"
        assert e.findtext(f"{NS}qos/{NS}data_sharing/{NS}kind") == "OFF"  # as rmw_fastrtps sets it
    assert writer.findtext(f"{NS}qos/{NS}publishMode/{NS}kind") == "SYNCHRONOUS"  # rmw's default
    assert writer.findtext(f"{NS}times/{NS}heartbeatPeriod/{NS}nanosec") == str(dds.HEARTBEAT_NS)
    mode = ET.fromstring(dds.profile_xml("asynchronous")).findtext(f"{NS}data_writer/{NS}qos/{NS}publishMode/{NS}kind")
    assert mode == "ASYNCHRONOUS"


@pytest.fixture
def clean_env(monkeypatch, tmp_path):
    for k in (*dds.USER_SETTINGS, "RMW_IMPLEMENTATION", "RMW_FASTRTPS_PUBLICATION_MODE"):
        monkeypatch.delenv(k, raising=False)
    monkeypatch.setenv("TMPDIR", str(tmp_path))
    import tempfile
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    return tmp_path


def test_use_suite_profile_sets_both_variables(clean_env):
    path = dds.use_suite_profile()
    assert path is not None and path.parent == clean_env
    assert os.environ["FASTRTPS_DEFAULT_PROFILES_FILE"] == str(path)
    assert os.environ["RMW_FASTRTPS_USE_QOS_FROM_XML"] == "1"
    assert path.read_text() == dds.profile_xml()


@pytest.mark.parametrize("key,value", [("FASTRTPS_DEFAULT_PROFILES_FILE", "/their/profile.xml"),
                                       ("FASTDDS_DEFAULT_PROFILES_FILE", "/their/profile.xml"),
                                       ("RMW_FASTRTPS_USE_QOS_FROM_XML", "0"),
                                       ("RMW_IMPLEMENTATION", "rmw_cyclonedds_cpp")])
def test_use_suite_profile_keeps_the_users_settings(clean_env, monkeypatch, key, value):
    monkeypatch.setenv(key, value)
    assert dds.use_suite_profile() is None
    assert {k: os.environ.get(k) for k in dds.USER_SETTINGS if k != key} == dict.fromkeys(
        (k for k in dds.USER_SETTINGS if k != key), None)
    assert os.environ[key] == value


def test_use_suite_profile_follows_the_users_publication_mode(clean_env, monkeypatch):
    monkeypatch.setenv("RMW_FASTRTPS_PUBLICATION_MODE", "ASYNCHRONOUS")
    assert "<kind>ASYNCHRONOUS</kind>" in dds.use_suite_profile().read_text()


# ---- the trim ---------------------------------------------------------------------------------------

def test_trim_rule():
    t = HeapTrim(min_growth=4)
    t._base = 100
    assert not t.due(rss=100, free=3)    # the first call: less than a backlog's worth free
    t = HeapTrim(min_growth=4)
    t._base = 100
    assert t.due(rss=100, free=30)       # the first call gives back what the start-up left free
    t._base, t._low = 100, 10
    assert not t.due(rss=103, free=12)   # neither grown nor freed by 4
    assert t.due(rss=100, free=14)       # 4 freed since the least free heap seen: a backlog drained
    t._base, t._low = 100, 10
    assert not t.due(rss=110, free=2)    # grown, but the heap has nothing free: nothing to give back
    assert t.due(rss=110, free=6)        # grown by 10 with 6 free (the least seen is now 2)
    t._base, t._low = 100, 10
    t.due(rss=130, free=0)               # a backlog in use: the least free heap is now 0...
    assert t.due(rss=130, free=8)        # ...so once 8 of it are freed the trim is due


FRAGMENT = """
import ctypes, json, random
from track_twin.runtime.memory import HeapTrim, resident_bytes
libc = ctypes.CDLL("libc.so.6")
libc.malloc.restype = ctypes.c_void_p
libc.malloc.argtypes = [ctypes.c_size_t]
libc.free.argtypes = [ctypes.c_void_p]
trim = HeapTrim()
before = resident_bytes()
random.seed(1)
blocks = []
for _ in range(1500):                   # ~39 MB of 2-60 kB payloads (below the mmap threshold)
    n = random.choice([2000, 12000, 30000, 60000])
    p = libc.malloc(n)
    ctypes.memset(p, 1, n)
    blocks.append(p)
grown = resident_bytes()
kept = blocks[::10]                      # a tenth stays in use, scattered: the heap cannot shrink at its top
for p in blocks:
    if p not in kept:
        libc.free(p)
freed = resident_bytes()
released = trim()
print(json.dumps({"before": before, "grown": grown, "freed": freed, "after": resident_bytes(),
                  "released": released, "trims": trim.trims, "again": trim()}))
"""


def test_trim_gives_a_fragmented_heap_back():
    r = run_python_json(FRAGMENT)
    mb = {k: v / 2**20 for k, v in r.items() if k not in ("trims",)}
    assert r["grown"] - r["before"] > 30 * 2**20, mb
    assert r["freed"] - r["before"] > 25 * 2**20, mb                  # free() alone gives nothing back
    assert r["trims"] == 1 and r["released"] > 20 * 2**20, mb
    assert r["after"] - r["before"] < 10 * 2**20, mb                  # only the kept tenth remains
    assert r["again"] == 0, mb                                         # not due again right after


# ---- over DDS ---------------------------------------------------------------------------------------

BACKLOG = """
import json, os, time
use_profile = os.environ["BACKLOG_PROFILE"] == "suite"
from track_twin import dds
if use_profile:
    dds.use_suite_profile()
import rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy, HistoryPolicy
from std_msgs.msg import UInt8MultiArray
from track_twin.runtime.memory import HeapTrim, resident_bytes

rclpy.init()
pub_node, sub_node = rclpy.create_node("backlog_pub"), rclpy.create_node("backlog_sub")
qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST)
pub = pub_node.create_publisher(UInt8MultiArray, "/memory_test/backlog", qos)
sub = sub_node.create_subscription(UInt8MultiArray, "/memory_test/backlog", lambda m: None, qos, raw=True)
deadline = time.monotonic() + 30
while pub.get_subscription_count() < 1 and time.monotonic() < deadline:
    time.sleep(0.05)
trim = HeapTrim()
msg = UInt8MultiArray(data=bytes(50_000))
def take_all():
    n = 0
    while sub.handle.take_message(sub.msg_type, True) is not None:
        n += 1
    return n
for _ in range(20):                      # warm: the steady state of a reader that keeps up
    pub.publish(msg); time.sleep(0.002); take_all()
time.sleep(0.5); take_all(); trim()
before = resident_bytes()
for _ in range(800):                     # nobody takes: the reader's queue holds 800 x 50 kB
    pub.publish(msg)
time.sleep(1.0)
full = resident_bytes()
taken = 0
deadline = time.monotonic() + 20
while taken < 800 and time.monotonic() < deadline:
    taken += take_all(); time.sleep(0.01)
time.sleep(0.5)
drained = resident_bytes()
trim()
print(json.dumps({"before": before, "full": full, "drained": drained, "after": resident_bytes(),
                  "taken": taken, "profile": os.environ.get("FASTRTPS_DEFAULT_PROFILES_FILE")}))
"""


@pytest.mark.dds
@pytest.mark.parametrize("profile", ["suite", "rmw"])
def test_a_drained_backlog_gives_its_memory_back(profile):
    env = dict(os.environ)  # the session's own ROS_DOMAIN_ID and localhost discovery (conftest)
    for k in dds.USER_SETTINGS:
        env.pop(k, None)
    r = run_python_json(BACKLOG, env={**env, "BACKLOG_PROFILE": profile})
    mb = {k: round(v / 2**20, 1) for k, v in r.items() if isinstance(v, int) and k != "taken"}
    assert r["taken"] == 800, r
    assert r["full"] - r["before"] > 30 * 2**20, mb            # the backlog is in memory
    kept = r["after"] - r["before"]
    if profile == "suite":
        assert kept < 8 * 2**20, mb                             # given back
    else:
        assert kept > 30 * 2**20, mb                            # rmw's policy keeps the pool: why the profile
