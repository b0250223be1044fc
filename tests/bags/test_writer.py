"""BagWriter: what it writes reads back through rosbags, mcap and our reader, field by field."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest
import yaml
from bag_helpers import assert_fields_equal, sample_messages

pytestmark = pytest.mark.ros

N = 40


def _write(path: Path, **kwargs) -> dict[str, list]:
    """A bag of N samples per project topic; returns the rclpy messages written, per topic."""
    from tipover_predictor.bags.metadata import qos_dict
    from tipover_predictor.bags.topics import PROJECT_TOPICS
    from tipover_predictor.bags.types import from_ros, project_typestore
    from tipover_predictor.bags.writer import BagWriter

    store = project_typestore()
    written: dict[str, list] = {}
    with BagWriter(path, **kwargs) as w:
        for i in range(N):
            for j, (topic, msg) in enumerate(sample_messages(i).items()):
                msgtype, profile = PROJECT_TOPICS[topic]
                w.add_topic(topic, msgtype, [qos_dict(profile)])
                w.write_message(topic, from_ros(msg, msgtype, store), i * 10_000_000 + j)
                written.setdefault(topic, []).append(msg)
    return written


def test_rosbags_anyreader_decodes_every_field(tmp_path):
    from rosbags.highlevel import AnyReader

    written = _write(tmp_path / "bag")
    got: dict[str, list] = {}
    with AnyReader([tmp_path / "bag"]) as reader:
        for conn, _, raw in reader.messages():
            got.setdefault(conn.topic, []).append(reader.deserialize(raw, conn.msgtype))
    assert set(got) == set(written)
    for topic, msgs in written.items():
        assert len(got[topic]) == N
        for i, (e, a) in enumerate(zip(msgs, got[topic], strict=True)):
            assert_fields_equal(e, a, f"{topic}[{i}]")


def test_mcap_ros2_decoder_decodes_every_field(tmp_path):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    written = _write(tmp_path / "bag")
    got: dict[str, list] = {}
    for f in sorted((tmp_path / "bag").glob("*.mcap")):
        with f.open("rb") as stream:
            reader = make_reader(stream, decoder_factories=[DecoderFactory()])
            for schema, channel, _, decoded in reader.iter_decoded_messages():
                assert schema.encoding == "ros2msg"
                got.setdefault(channel.topic, []).append(decoded)
    for topic, msgs in written.items():
        assert len(got[topic]) == N
        for i, (e, a) in enumerate(zip(msgs, got[topic], strict=True)):
            assert_fields_equal(e, a, f"{topic}[{i}]")


def test_own_reader_in_log_time_order(tmp_path):
    from tipover_predictor.bags.reader import BagReader

    written = _write(tmp_path / "bag", flush_s=0.05)
    with BagReader(tmp_path / "bag") as r:
        assert r.chunk_count > 3  # flushed by log time
        assert not r.undecodable
        msgs = list(r.messages())
        assert [m.log_ns for m in msgs] == sorted(m.log_ns for m in msgs)
        per_topic: dict[str, list] = {}
        for m in msgs:
            per_topic.setdefault(m.topic, []).append(r.decode(m))
    for topic, expected in written.items():
        for e, a in zip(expected, per_topic[topic], strict=True):
            assert_fields_equal(e, a, topic)


def test_own_reader_orders_as_mcap_does_with_overlapping_chunks_and_ties(tmp_path):
    """The reader's merge gives mcap's log-time order, message for message.

    A file of small chunks whose log times run backwards, overlap across chunks and tie, read
    whole and by topic; and the example bags.
    """
    import random

    from mcap.reader import make_reader
    from mcap.writer import Writer

    from tipover_predictor.bags.reader import BagReader

    rng = random.Random(4)
    path = tmp_path / "shuffled.mcap"
    with path.open("wb") as stream:
        w = Writer(stream, chunk_size=300)
        w.start()
        schema = w.register_schema("std_msgs/msg/Empty", "ros2msg", b"")
        channels = [w.register_channel(f"/t{k}", "cdr", schema) for k in range(3)]
        for i in range(600):
            t = rng.choice([i * 10, i * 10 - 3000, 500, i * 10 + rng.randrange(-200, 200)])
            w.add_message(rng.choice(channels), max(t, 0), bytes([i % 256]) * 8, 0, sequence=i)
        w.finish()
    bags = [path, *sorted(Path(__file__).parents[2].joinpath("bags").glob("*/*.mcap"))]
    for f in bags:
        with f.open("rb") as stream:
            reader = make_reader(stream)
            topics = sorted({ch.topic for ch in reader.get_summary().channels.values()})
            for wanted in (None, topics[:2]):
                expected = [(ch.topic, m.log_time, m.data) for _, ch, m in
                            reader.iter_messages(topics=wanted, log_time_order=True)]  # fmt: skip
                with BagReader(f) as r:
                    got = [(m.topic, m.log_ns, m.data) for m in r.messages(wanted)]
                assert got == expected, f
    with BagReader(path) as r:
        assert r.chunk_count > 20
        times = [m.log_ns for m in r.messages()]
    assert times == sorted(times) and len(set(times)) < len(times)  # ties were there


def _share_hash(msgtype: str) -> str:
    """Rosidl's RIHS01 hash of ``msgtype`` from the installed ``<type>.json``."""
    package, _, name = msgtype.partition("/msg/")
    for prefix in os.environ["AMENT_PREFIX_PATH"].split(os.pathsep):
        path = Path(prefix, "share", package, "msg", f"{name}.json")
        if path.is_file():
            hashes = json.loads(path.read_text())["type_hashes"]
            return next(h["hash_string"] for h in hashes if h["type_name"] == msgtype)
    pytest.fail(f"no installed type description for {msgtype}")


def test_metadata_has_what_jazzy_rosbag2_reads(tmp_path):
    from tipover_predictor.bags.topics import PROJECT_TOPICS

    _write(tmp_path / "bag")
    info = yaml.safe_load((tmp_path / "bag/metadata.yaml").read_text())
    info = info["rosbag2_bagfile_information"]
    assert info["version"] == 9
    assert info["storage_identifier"] == "mcap"
    assert info["ros_distro"] == "jazzy"
    assert info["compression_mode"] == "" and info["compression_format"] == ""
    assert info["relative_file_paths"] == ["bag_0.mcap"]
    assert info["message_count"] == N * 9 == info["files"][0]["message_count"]
    assert info["starting_time"]["nanoseconds_since_epoch"] == 0
    assert info["duration"]["nanoseconds"] == (N - 1) * 10_000_000 + 8
    assert isinstance(info["custom_data"], dict)
    for entry in info["topics_with_message_count"]:
        t = entry["topic_metadata"]
        assert entry["message_count"] == N
        assert t["serialization_format"] == "cdr"
        assert t["type"] == PROJECT_TOPICS[t["name"]][0]
        assert t["type_description_hash"] == _share_hash(t["type"])
        (qos,) = t["offered_qos_profiles"]  # a YAML list in version 9
        expected = PROJECT_TOPICS[t["name"]][1]
        assert qos["reliability"] == expected.reliability.name.lower()
        assert qos["durability"] == expected.durability.name.lower()
        assert qos["history"] == "keep_last" and qos["depth"] == expected.depth
        assert set(qos) == {
            "history",
            "depth",
            "reliability",
            "durability",
            "deadline",
            "lifespan",
            "liveliness",
            "liveliness_lease_duration",
            "avoid_ros_namespace_conventions",
        }


def test_mcap_channels_carry_qos_and_type_hash(tmp_path):
    from mcap.reader import make_reader

    _write(tmp_path / "bag")
    info = yaml.safe_load((tmp_path / "bag/metadata.yaml").read_text())
    meta = {
        e["topic_metadata"]["name"]: e["topic_metadata"]
        for e in info["rosbag2_bagfile_information"]["topics_with_message_count"]
    }
    with (tmp_path / "bag/bag_0.mcap").open("rb") as f:
        reader = make_reader(f)
        assert reader.get_header().profile == "ros2"
        summary = reader.get_summary()
        records = {m.name: m.metadata for m in reader.iter_metadata()}
    for ch in summary.channels.values():
        assert ch.message_encoding == "cdr"
        assert (
            yaml.safe_load(ch.metadata["offered_qos_profiles"])
            == meta[ch.topic]["offered_qos_profiles"]
        )
        assert ch.metadata["topic_type_hash"] == meta[ch.topic]["type_description_hash"]
    stored = yaml.safe_load(records["rosbag2"]["serialized_metadata"])
    assert stored["version"] == 9 and stored["message_count"] == N * 9


def test_split_by_size_and_duration(tmp_path):
    from tipover_predictor.bags.reader import BagReader

    _write(tmp_path / "by_time", split_s=0.1)
    _write(tmp_path / "by_size", split_bytes=4000, flush_s=0.02)
    for name in ("by_time", "by_size"):
        info = yaml.safe_load((tmp_path / name / "metadata.yaml").read_text())
        info = info["rosbag2_bagfile_information"]
        files = info["relative_file_paths"]
        assert len(files) > 2, name
        assert sum(f["message_count"] for f in info["files"]) == N * 9
        with BagReader(tmp_path / name) as r:
            msgs = list(r.messages())
            assert len(msgs) == N * 9
            assert [m.log_ns for m in msgs] == sorted(m.log_ns for m in msgs)
    spans = [f["duration"]["nanoseconds"] for f in info["files"]]
    assert max(spans) < 0.5e9
    # by time: samples every 10 ms (topic j at +j ns), a new file every 0.1 s of log time
    info = yaml.safe_load((tmp_path / "by_time" / "metadata.yaml").read_text())
    info = info["rosbag2_bagfile_information"]
    files = info["files"]
    assert [f["message_count"] for f in files] == [90] * 4
    assert [f["starting_time"]["nanoseconds_since_epoch"] for f in files] == [0, 1e8, 2e8, 3e8]
    assert [f["duration"]["nanoseconds"] for f in files] == [90_000_008] * 4
    assert info["starting_time"]["nanoseconds_since_epoch"] == 0
    assert info["duration"]["nanoseconds"] == 390_000_008


def test_log_times_out_of_order_span_the_file_from_the_earliest(tmp_path):
    from tipover_predictor.bags.writer import BagWriter

    with BagWriter(tmp_path / "bag") as w:
        w.add_topic("/valves/boom", "tipover_msgs_sim/msg/ValveCommand")
        for log_ns in (50, 10, 30):
            w.write("/valves/boom", b"\x00\x01\x00\x00" + bytes(16), log_ns)
    info = yaml.safe_load((tmp_path / "bag" / "metadata.yaml").read_text())
    info = info["rosbag2_bagfile_information"]
    for span in (info, info["files"][0]):
        assert span["starting_time"]["nanoseconds_since_epoch"] == 10
        assert span["duration"]["nanoseconds"] == 40


def test_publish_time_is_kept_apart_from_the_log_time(tmp_path):
    from mcap.reader import make_reader

    from tipover_predictor.bags.writer import BagWriter

    with BagWriter(tmp_path / "bag") as w:
        w.add_topic("/valves/boom", "tipover_msgs_sim/msg/ValveCommand")
        for k in range(3):
            w.write("/valves/boom", b"\x00\x01\x00\x00" + bytes(16), 1000 * k + 10,
                    publish_ns=1000 * k + 5)  # fmt: skip
        w.write("/valves/boom", b"\x00\x01\x00\x00" + bytes(16), 4000)
    with next((tmp_path / "bag").glob("*.mcap")).open("rb") as f:
        times = [(m.log_time, m.publish_time) for _, _, m in make_reader(f).iter_messages()]
    assert times == [(10, 5), (1010, 1005), (2010, 2005), (4000, 4000)]


def test_refuses_an_existing_bag_and_undeclared_topics(tmp_path):
    from tipover_predictor.bags.errors import BagError
    from tipover_predictor.bags.writer import BagWriter

    (tmp_path / "there").mkdir()
    with pytest.raises(BagError, match="there: exists already"):
        BagWriter(tmp_path / "there")
    with BagWriter(tmp_path / "new") as w:
        with pytest.raises(BagError, match="/nope was not declared"):
            w.write("/nope", b"", 0)
        with pytest.raises(BagError, match="unknown message type 'no_pkg/msg/Thing'"):
            w.add_topic("/thing", "no_pkg/msg/Thing")
