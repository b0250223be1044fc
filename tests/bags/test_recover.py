"""Recovery of bags cut short or damaged (no DDS: the files are cut and corrupted here)."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from bag_helpers import assert_fields_equal, sample_messages

pytestmark = pytest.mark.ros

N = 200
CHUNKS = 19
"""Chunks of the N messages, 10 ms apart, with ``flush_s=0.1``: a chunk closes with its first
message 0.1 s or more after its first one, so each holds 11."""


def _bag(path: Path) -> tuple[Path, list]:
    """A bag of N joint states in chunks of 0.1 s (10 messages); returns its file and them."""
    from tipover_predictor.bags.metadata import qos_dict
    from tipover_predictor.bags.topics import PROJECT_TOPICS
    from tipover_predictor.bags.types import from_ros, project_typestore
    from tipover_predictor.bags.writer import BagWriter

    store = project_typestore()
    msgtype, profile = PROJECT_TOPICS["/joint_states"]
    sent = []
    with BagWriter(path, flush_s=0.1) as w:
        w.add_topic("/joint_states", msgtype, [qos_dict(profile)])
        for i in range(N):
            msg = sample_messages(i)["/joint_states"]
            w.write_message("/joint_states", from_ros(msg, msgtype, store), i * 10_000_000)
            sent.append(msg)
    return path / f"{path.name}_0.mcap", sent


def _chunks(mcap: Path) -> list[tuple[int, int]]:
    """(byte offset where a chunk's record ends, log time of its last message [ns]) per chunk."""
    from mcap.reader import make_reader

    with mcap.open("rb") as f:
        summary = make_reader(f).get_summary()
    return [
        (c.chunk_start_offset + c.chunk_length, c.message_end_time) for c in summary.chunk_indexes
    ]


def _decoded(bag: Path) -> list:
    from tipover_predictor.bags.reader import BagReader

    with BagReader(bag) as r:
        return [r.decode(m) for m in r.messages()]


@pytest.mark.parametrize("cut", [0.03, 0.2, 0.5, 0.77, 0.999])
def test_truncated_file_recovers_up_to_the_last_complete_chunk(tmp_path, cut):
    from tipover_predictor.bags.errors import BagError
    from tipover_predictor.bags.reader import BagReader
    from tipover_predictor.bags.recover import recover

    mcap, sent = _bag(tmp_path / "bag")
    chunks = _chunks(mcap)
    assert len(chunks) == CHUNKS
    data = mcap.read_bytes()
    size = int(len(data) * cut)
    mcap.write_bytes(data[:size])
    (tmp_path / "bag/metadata.yaml").unlink()  # as a killed recorder leaves it
    with pytest.raises(BagError, match=r"bag_0\.mcap: is truncated or damaged"):
        BagReader(tmp_path / "bag")
    (report,) = recover(tmp_path / "bag")
    last = max((t for end, t in chunks if end <= size), default=-1)  # last complete chunk
    expected = [m for i, m in enumerate(sent) if i * 10_000_000 <= last]
    got = _decoded(tmp_path / "bag")
    assert len(got) == report.messages == len(expected)
    for e, a in zip(expected, got, strict=True):
        assert_fields_equal(e, a)
    info = yaml.safe_load((tmp_path / "bag/metadata.yaml").read_text())
    assert info["rosbag2_bagfile_information"]["message_count"] == len(got)
    assert (tmp_path / "bag/bag_0.mcap.damaged").read_bytes() == data[:size]
    # what is lost lies after the last complete chunk
    kept = max((end for end, _ in chunks if end <= size), default=0)
    assert 0 <= report.lost_bytes <= size - kept


def test_a_split_bag_recovers_every_file_and_counts_them_all(tmp_path):
    """A recorder killed while writing its fourth file: every file's messages are counted."""
    from tipover_predictor.bags.metadata import qos_dict
    from tipover_predictor.bags.recover import recover
    from tipover_predictor.bags.topics import PROJECT_TOPICS
    from tipover_predictor.bags.types import from_ros, project_typestore
    from tipover_predictor.bags.writer import BagWriter

    store = project_typestore()
    msgtype, profile = PROJECT_TOPICS["/joint_states"]
    with BagWriter(tmp_path / "bag", flush_s=0.1, split_s=0.5) as w:
        w.add_topic("/joint_states", msgtype, [qos_dict(profile)])
        for i in range(N):
            msg = from_ros(sample_messages(i)["/joint_states"], msgtype, store)
            w.write_message("/joint_states", msg, i * 10_000_000)
    files = sorted((tmp_path / "bag").glob("*.mcap"))
    assert len(files) == 4
    data = files[-1].read_bytes()
    files[-1].write_bytes(data[: len(data) // 2])
    (tmp_path / "bag/metadata.yaml").unlink()
    reports = recover(tmp_path / "bag")
    got = _decoded(tmp_path / "bag")
    assert 3 * N // 4 < len(got) < N and sum(r.messages for r in reports) == len(got)
    info = yaml.safe_load((tmp_path / "bag/metadata.yaml").read_text())
    info = info["rosbag2_bagfile_information"]
    (topic,) = info["topics_with_message_count"]
    assert topic["message_count"] == info["message_count"] == len(got)
    assert sum(f["message_count"] for f in info["files"]) == len(got)


# where a chunk is overwritten: inside its compressed records, or its zstd frame's magic
# number (the records start after the chunk's opcode, length, times, sizes, CRC and the
# compression name "zstd")
_DAMAGE_AT = {"records": lambda c: c.chunk_start_offset + c.chunk_length // 2,
              "zstd frame header": lambda c: c.chunk_start_offset + 49 + len("zstd")}  # fmt: skip


@pytest.mark.parametrize("where", sorted(_DAMAGE_AT))
def test_corrupt_chunk_is_skipped_and_named(tmp_path, caplog, where):
    from tipover_predictor.bags.reader import BagReader
    from tipover_predictor.bags.recover import recover

    mcap, sent = _bag(tmp_path / "bag")
    from mcap.reader import make_reader

    with mcap.open("rb") as f:
        chunk = make_reader(f).get_summary().chunk_indexes[5]
    data = bytearray(mcap.read_bytes())
    at = _DAMAGE_AT[where](chunk)
    if where == "zstd frame header":
        assert data[at : at + 4] == b"\x28\xb5\x2f\xfd"  # the frame's magic number
    data[at : at + 8] = b"\xff" * 8
    mcap.write_bytes(bytes(data))
    lost = {
        i
        for i, m in enumerate(sent)
        if chunk.message_start_time <= i * 10_000_000 <= chunk.message_end_time
    }
    with BagReader(tmp_path / "bag") as r:  # the reader skips the chunk and names it
        assert len(list(r.messages())) == N - len(lost)
        (loss,) = r.losses
    assert loss.where == f"chunk 5 at byte {chunk.chunk_start_offset}"
    assert loss.counts == {"/joint_states": len(lost)}
    assert str(loss).endswith(f"its {len(lost)} messages on /joint_states are lost")
    mcap.write_bytes(bytes(data[: len(data) - 100]))  # and the summary is lost too
    (report,) = recover(tmp_path / "bag")
    assert report.corrupt_chunks == 1
    assert "skipping a corrupt chunk" in caplog.text
    got = _decoded(tmp_path / "bag")
    assert len(got) == N - len(lost) and lost
    for e, a in zip([m for i, m in enumerate(sent) if i not in lost], got, strict=True):
        assert_fields_equal(e, a)


def test_intact_bag_is_left_alone(tmp_path):
    from tipover_predictor.bags.recover import recover

    mcap, _ = _bag(tmp_path / "bag")
    before = mcap.read_bytes()
    (report,) = recover(tmp_path / "bag")
    assert not report.rebuilt and report.messages == N
    assert mcap.read_bytes() == before


def test_not_an_mcap_file(tmp_path):
    from tipover_predictor.bags.errors import BagError
    from tipover_predictor.bags.recover import recover

    (tmp_path / "bag").mkdir()
    (tmp_path / "bag/bag_0.mcap").write_bytes(b"this is no bag")
    with pytest.raises(BagError, match=r"bag_0\.mcap: is not an MCAP file"):
        recover(tmp_path / "bag")


def test_a_second_recovery_keeps_the_first_backup(tmp_path):
    """Each recovery's damaged original is kept, the second as ``.damaged.1``."""
    from tipover_predictor.bags.recover import recover

    mcap, _ = _bag(tmp_path / "bag")
    original = mcap.read_bytes()
    mcap.write_bytes(original[: len(original) // 2])
    (first,) = recover(tmp_path / "bag")
    assert first.backup == mcap.with_suffix(".mcap.damaged")
    recovered = mcap.read_bytes()
    mcap.write_bytes(recovered[: len(recovered) // 2])
    (second,) = recover(tmp_path / "bag")
    assert second.backup == mcap.with_suffix(".mcap.damaged.1")
    assert first.backup.read_bytes() == original[: len(original) // 2]
    assert second.backup.read_bytes() == recovered[: len(recovered) // 2]


def test_recovery_keeps_the_custom_data_and_rebuilds_a_garbled_metadata_file(tmp_path):
    import yaml

    from tipover_predictor.bags.reader import BagReader
    from tipover_predictor.bags.recover import recover

    _, sent = _bag(tmp_path / "bag")
    meta = tmp_path / "bag/metadata.yaml"
    info = yaml.safe_load(meta.read_text())
    info["rosbag2_bagfile_information"]["custom_data"] = {"site": "yard 3"}
    meta.write_text(yaml.safe_dump(info))
    recover(tmp_path / "bag")  # intact: metadata rewritten, custom data kept
    custom = yaml.safe_load(meta.read_text())["rosbag2_bagfile_information"]["custom_data"]
    assert custom == {"site": "yard 3"}
    meta.write_bytes(b"ok: 1\n\xff\xfe\n")
    (report,) = recover(tmp_path / "bag")
    assert not report.rebuilt
    with BagReader(tmp_path / "bag") as r:
        assert r.message_count == len(sent)


def test_recover_names_a_path_that_is_no_bag(tmp_path):
    from tipover_predictor.bags.errors import BagError
    from tipover_predictor.bags.recover import recover

    _bag(tmp_path / "bag")
    note = tmp_path / "bag" / "notes.txt"
    note.write_text("not a bag")
    with pytest.raises(BagError, match=r"notes\.txt: is neither a bag directory nor an \.mcap"):
        recover(note)
