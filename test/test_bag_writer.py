"""BagWriter output is a rosbag2-layout MCAP that independent readers accept strictly.

* rosbags AnyReader reads every message using only the schemas embedded in the file (no typestore
  registration here) and checks each topic's RIHS01 hash against them;
* the mcap library sees profile ros2, ros2msg schemas with dependencies, cdr channels with
  offered_qos_profiles and topic_type_hash, zstd chunks with message indexes, statistics and the
  rosbag2 metadata record;
* metadata.yaml is rosbag2 version 9 and agrees with the file.
"""

from __future__ import annotations

import numpy as np
import pytest
import rclpy  # noqa: F401  (a missing dependency fails, never skips)
import yaml
from helpers.bag_samples import sample
from mcap.reader import make_reader
from rosbags.highlevel import AnyReader

from track_twin.bag import (
    BagExistsError,
    BagReader,
    BagTruncatedError,
    BagWriteError,
    BagWriter,
    MissingTopicsError,
    encode,
    repair,
)
from track_twin.bag import qos as bag_qos
from track_twin.bag import schema as bag_schema
from track_twin.topics import SUITE_TOPICS

N = 20
T0 = 1_700_000_000_000_000_000


def write_suite_bag(path, n=N, chunk_size=16 * 1024):
    """Every suite topic, n messages each, interleaved per step; returns [(topic, log_time, raw)]."""
    written = []
    with BagWriter(path, chunk_size=chunk_size) as w:
        for spec in SUITE_TOPICS.values():
            w.add_topic(spec.name, spec.type_name, qos_profiles=[spec.qos])
        for step in range(n):
            for k, topic in enumerate(SUITE_TOPICS):
                raw = encode(sample(topic, step))
                t = T0 + step * 1_000_000 + k
                w.write(topic, raw, t, t - 500)
                written.append((topic, t, raw))
    return written


@pytest.fixture(scope="module")
def suite_bag(tmp_path_factory):
    path = tmp_path_factory.mktemp("bags") / "suite"
    return path, write_suite_bag(path)


def test_anyreader_reads_every_message_strictly(suite_bag):
    path, written = suite_bag
    got = []
    with AnyReader([path]) as r:  # no default_typestore: only the embedded schemas
        assert {c.topic: c.msgtype for c in r.connections} == {t.name: t.type_name for t in SUITE_TOPICS.values()}
        for conn, t, raw in r.messages():
            got.append((conn.topic, t, bytes(raw), r.deserialize(raw, conn.msgtype)))
    assert [(a, b, c) for a, b, c, _ in got] == written
    by_topic = {}
    for topic, _, _, msg in got:
        by_topic.setdefault(topic, []).append(msg)
    assert all(len(v) == N for v in by_topic.values())
    bs = by_topic["/track/body_states"][5]
    assert np.array_equal(bs.x.view(np.uint64), np.asarray(sample("/track/body_states", 5).x).view(np.uint64))
    assert bs.step == 5 and bs.header.frame_id == "ground"
    assert by_topic["/joint_states"][0].name[:2] == ["sprocket", "idler"]
    assert len(by_topic["/track/markers"][3].markers) == 53
    assert by_topic["/diagnostics"][7].status[0].values[1].value == "7"
    assert by_topic["/clock"][9].clock.nanosec == 9_000_000
    assert by_topic["/track/link_stress"][2].warmup is True


def test_metadata_yaml_is_rosbag2_v9(suite_bag):
    path, written = suite_bag
    info = yaml.safe_load((path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["version"] == 9 and info["storage_identifier"] == "mcap"
    assert info["relative_file_paths"] == ["suite_0.mcap"]
    assert info["message_count"] == len(written)
    times = [t for _, t, _ in written]
    assert info["starting_time"]["nanoseconds_since_epoch"] == min(times)
    assert info["duration"]["nanoseconds"] == max(times) - min(times)
    assert info["files"][0]["path"] == "suite_0.mcap" and info["files"][0]["message_count"] == len(written)
    assert info["ros_distro"] == "jazzy" and info["compression_mode"] == ""
    topics = {t["topic_metadata"]["name"]: t for t in info["topics_with_message_count"]}
    for spec in SUITE_TOPICS.values():
        t = topics[spec.name]
        assert t["message_count"] == N
        assert t["topic_metadata"]["type"] == spec.type_name
        assert t["topic_metadata"]["serialization_format"] == "cdr"
        assert t["topic_metadata"]["type_description_hash"] == bag_schema.type_hash(spec.type_name)
        assert bag_qos.load(t["topic_metadata"]["offered_qos_profiles"]) == [spec.qos]


def test_mcap_layout_follows_rosbag2(suite_bag):
    path, written = suite_bag
    with open(path / "suite_0.mcap", "rb") as f:
        r = make_reader(f)
        assert r.get_header().profile == "ros2"
        summary = r.get_summary()
        assert summary.statistics.message_count == len(written)
        assert summary.statistics.channel_count == len(SUITE_TOPICS)
        for s in summary.schemas.values():
            assert s.encoding == "ros2msg" and s.name.count("/") == 2
            text = s.data.decode()
            assert text.startswith(bag_schema.definition_file(s.name).read_text())
            if s.name.startswith("track_msgs/"):
                assert ("=" * 80 + "\nMSG: std_msgs/Header\n") in text
                assert ("=" * 80 + "\nMSG: builtin_interfaces/Time\n") in text
        for c in summary.channels.values():
            assert c.message_encoding == "cdr"
            assert set(c.metadata) == {"offered_qos_profiles", "topic_type_hash"}
            assert c.metadata["topic_type_hash"].startswith("RIHS01_")
            assert isinstance(yaml.safe_load(c.metadata["offered_qos_profiles"]), list)
        assert len(summary.chunk_indexes) > 3
        for ci in summary.chunk_indexes:
            assert ci.compression == "zstd" and ci.message_index_offsets
        md = [m for m in r.iter_metadata() if m.name == "rosbag2"]
        assert len(md) == 1
        inner = yaml.safe_load(md[0].metadata["serialized_metadata"])
        on_disk = yaml.safe_load((path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
        assert inner == on_disk
        pub_times = [m.publish_time for _, _, m in r.iter_messages()]
        assert len(pub_times) == len(written) and min(pub_times) > 0


def test_bag_reader_round_trip(suite_bag):
    path, written = suite_bag
    with BagReader(path, strict=True) as r:
        assert r.finalised and not r.problems
        assert {k: v.message_count for k, v in r.topics.items()} == dict.fromkeys(SUITE_TOPICS, N)
        assert [(m.topic, m.log_time, m.raw) for m in r.messages()] == written
        only = list(r.messages(["/track/contacts"]))
        assert len(only) == N and all(m.topic == "/track/contacts" for m in only)
        assert r.decode(only[3]).step == 3
        assert r.time_range() == (written[0][1], written[-1][1])
        with pytest.raises(MissingTopicsError, match="/nope"):
            list(r.messages(["/nope"]))


def test_writer_refuses_misuse(tmp_path):
    with BagWriter(tmp_path / "b") as w:
        w.add_topic("/a", "std_msgs/Float64")  # pkg/Type is accepted
        w.add_topic("/a", "std_msgs/msg/Float64")  # idempotent
        with pytest.raises(BagWriteError, match="already added"):
            w.add_topic("/a", "std_msgs/msg/String")
        with pytest.raises(BagWriteError, match="not added"):
            w.write("/b", b"\x00\x01\x00\x00", 5)
        with pytest.raises(BagWriteError, match="> 0"):
            w.write("/a", b"\x00\x01\x00\x00", 0)
        with pytest.raises(BagWriteError, match="absolute"):
            w.add_topic("relative", "std_msgs/msg/Float64")
    with pytest.raises(BagWriteError, match="closed"):
        w.write("/a", b"\x00\x01\x00\x00", 5)
    with pytest.raises(BagExistsError):
        BagWriter(tmp_path / "b").open()
    with pytest.raises(BagWriteError, match="directory"):
        BagWriter(tmp_path / "x.mcap")


def test_crash_leaves_complete_chunks_readable(tmp_path):
    """A writer that dies (abandon = SIGKILL) loses only the open chunk; repair finalises it."""
    path = tmp_path / "crash"
    raw = encode(sample("/track/body_states", 1))
    w = BagWriter(path, chunk_size=64 * 1024).open()
    w.add_topic("/track/body_states", "track_msgs/msg/BodyStates")
    for i in range(100):
        w.write("/track/body_states", raw, T0 + i)
    w.flush()  # 100 messages are now in complete chunks
    for i in range(100, 110):
        w.write("/track/body_states", raw, T0 + i)  # these stay in the open chunk
    w.abandon()
    with BagReader(path) as r:
        assert not r.finalised
        assert any("did not finish" in p for p in r.problems)
        assert len(list(r.messages())) == 100
    with pytest.raises(BagTruncatedError, match="did not finish"):
        BagReader(path, strict=True)
    rep = repair(path)
    assert rep.messages_recovered == 100 and rep.unfinished and not rep.intact
    assert rep.kept_damaged and rep.kept_damaged[0].name == "crash_0.mcap.damaged"
    with AnyReader([path]) as r:
        assert sum(1 for _ in r.messages()) == 100
    assert repair(path).intact


def test_flush_interval_zero_bounds_the_loss_to_nothing(tmp_path):
    path = tmp_path / "f"
    raw = encode(sample("/track/cmd_sprocket_speed", 1))
    w = BagWriter(path, flush_interval=0.0).open()
    w.add_topic("/track/cmd_sprocket_speed", "std_msgs/msg/Float64")
    for i in range(10):
        w.write("/track/cmd_sprocket_speed", raw, T0 + i)
    w.abandon()
    with BagReader(path) as r:
        assert len(list(r.messages())) == 10


def test_split_bag_rolls_files_and_reads_as_one(tmp_path):
    """max_file_bytes: several complete files (natural order past _9), metadata.yaml lists them
    all, rosbags reads the bag strictly as one, BagReader in order, nothing lost."""
    path = tmp_path / "split"
    written = []
    with BagWriter(path, chunk_size=16 * 1024, max_file_bytes=48 * 1024) as w:
        for spec in SUITE_TOPICS.values():
            w.add_topic(spec.name, spec.type_name, qos_profiles=[spec.qos])
        for step in range(160):
            for k, topic in enumerate(("/track/body_states", "/track/link_stress", "/clock")):
                raw = encode(sample(topic, step))
                t = T0 + step * 1_000_000 + k
                w.write(topic, raw, t)
                written.append((topic, t, raw))
    files = sorted(p.name for p in path.glob("*.mcap"))
    assert len(files) > 10, files  # _10 and beyond: the order must be natural, not lexicographic
    meta = yaml.safe_load((path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    listed = meta["relative_file_paths"]
    assert listed == [f"split_{i}.mcap" for i in range(len(files))]
    assert sum(f["message_count"] for f in meta["files"]) == len(written) == meta["message_count"]
    for name in listed:  # each file complete on its own: every channel, a summary
        with open(path / name, "rb") as f:
            summary = make_reader(f).get_summary()
        assert summary is not None and len(summary.channels) == len(SUITE_TOPICS)
    with BagReader(path, strict=True) as r:
        got = [(m.topic, m.log_time, m.raw) for m in r.messages()]
    assert got == written
    with AnyReader([path]) as r:
        assert sum(1 for _ in r.messages()) == len(written)


def test_crash_of_a_split_bag_loses_at_most_the_open_chunk(tmp_path):
    """A SIGKILL while writing file n: files 0..n-1 are complete and listed, file n is found
    although unlisted, and repair recovers everything but the open chunk."""
    path = tmp_path / "splitcrash"
    raw = encode(sample("/track/body_states", 1))
    w = BagWriter(path, chunk_size=16 * 1024, max_file_bytes=40 * 1024).open()
    w.add_topic("/track/body_states", "track_msgs/msg/BodyStates")
    for i in range(300):
        w.write("/track/body_states", raw, T0 + i)
    w.flush()
    n_flushed = w.message_count
    for i in range(300, 305):
        w.write("/track/body_states", raw, T0 + i)
    w.abandon()
    files = list(path.glob("*.mcap"))
    assert len(files) >= 3
    with BagReader(path) as r:
        salvaged = len(list(r.messages()))
    assert n_flushed <= salvaged <= 305  # the 5 late messages may have completed another chunk
    rep = repair(path)
    assert rep.messages_recovered == salvaged
    with AnyReader([path]) as r:
        assert sum(1 for _ in r.messages()) == salvaged


@pytest.mark.parametrize("compression", ["lz4", "none"])
def test_other_chunk_compressions_read_back_with_rosbags(tmp_path, compression):
    """BagWriter(compression=) (track-record --compression, suite.yaml recorder.compression): the
    chunks carry that compression and rosbags (a reader nobody here wrote) gives back every message."""
    from mcap.records import Chunk
    from mcap.stream_reader import StreamReader

    written = []
    with BagWriter(tmp_path / "b", chunk_size=4096, compression=compression) as w:
        for spec in SUITE_TOPICS.values():
            w.add_topic(spec.name, spec.type_name, qos_profiles=[spec.qos])
        for step in range(20):
            for k, topic in enumerate(SUITE_TOPICS):
                raw = encode(sample(topic, step))
                w.write(topic, raw, T0 + step * 1_000_000 + k)
                written.append((topic, raw))
    with open(tmp_path / "b" / "b_0.mcap", "rb") as f:
        kinds = {r.compression for r in StreamReader(f, emit_chunks=True).records if isinstance(r, Chunk)}
    assert kinds == {"" if compression == "none" else compression}
    with AnyReader([tmp_path / "b"]) as r:
        got = [(c.topic, bytes(raw)) for c, _, raw in r.messages()]
    assert got == written
    with pytest.raises(BagWriteError, match="compression 'gzip' is not one of zstd, lz4, none"):
        BagWriter(tmp_path / "c", compression="gzip")


def test_the_recorder_settings_offer_exactly_the_writers_compressions():
    """suite.yaml's recorder.compression is validated without importing the writer (mcap, zstd and
    lz4 stay out of every config load), so its choices are written twice: this ties them."""
    from track_twin.bag.writer import COMPRESSIONS
    from track_twin.suite_config import SUITE_SCHEMA

    param = SUITE_SCHEMA["recorder"]["compression"]
    assert set(param.choices) == set(COMPRESSIONS)
    assert param.default in COMPRESSIONS
