"""Bad bags: a clear error naming the file and what is wrong, or a warning and a skip.

Never a traceback (the commands print one line and exit 1) and never a silently wrong
summary (skipped inputs are counted in it).
"""

from __future__ import annotations

import logging
import subprocess
import sys
from collections import Counter
from pathlib import Path

import pytest
from node_processes import SOURCES

pytestmark = pytest.mark.ros


def _copy(src: Path, dst: Path, change=None, drop=()) -> Path:
    """Rewrite ``src`` into ``dst``; ``change(topic, msg)`` may return a replacement message."""
    from tipover_predictor.bags.reader import BagReader
    from tipover_predictor.bags.writer import BagWriter

    with BagReader(src) as r, BagWriter(dst) as w:
        for name, t in r.topics.items():
            if name not in drop:
                w.add_topic(name, t.msgtype, t.offered_qos)
        for m in r.messages():
            if m.topic in drop:
                continue
            new = change(m.topic, r.decode(m)) if change else None
            if new is None:
                w.write(m.topic, m.data, m.log_ns)
            else:
                w.write_message(m.topic, new, m.log_ns)
    return dst


def _cli(*args: str) -> subprocess.CompletedProcess:
    import os

    env = dict(
        os.environ,
        PYTHONPATH=os.pathsep.join([*map(str, SOURCES), os.environ.get("PYTHONPATH", "")]),
    )
    return subprocess.run(
        [sys.executable, "-m", "tipover_predictor.bags", *args],
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )


def _assert_one_line_error(proc: subprocess.CompletedProcess, *fragments: str) -> None:
    assert proc.returncode == 1, proc.stdout + proc.stderr
    assert "Traceback" not in proc.stderr
    for fragment in fragments:
        assert fragment in proc.stderr, proc.stderr


def _without_joint(name: str):
    def change(topic, msg):
        if topic != "/joint_states":
            return None
        keep = [i for i, n in enumerate(msg.name) if n != name]
        return type(msg)(
            header=msg.header,
            name=[msg.name[i] for i in keep],
            position=msg.position[keep],
            velocity=msg.velocity[keep],
            effort=msg.effort[keep],
        )

    return change


def test_truncated_bag(short_bag, tmp_path):
    from tipover_predictor.bags.errors import BagError
    from tipover_predictor.bags.evaluate import evaluate_bag

    bag = _copy(short_bag, tmp_path / "cut")
    mcap = bag / "cut_0.mcap"
    mcap.write_bytes(mcap.read_bytes()[:-5000])
    with pytest.raises(BagError, match=r"cut_0\.mcap: is truncated or damaged.*recover"):
        evaluate_bag(bag)
    for command in ("evaluate", "info", "play"):
        _assert_one_line_error(_cli(command, str(bag)), "cut_0.mcap", "truncated")


def test_corrupt_chunk(short_bag, tmp_path):
    from mcap.reader import make_reader

    bag = _copy(short_bag, tmp_path / "bad")
    mcap = bag / "bad_0.mcap"
    with mcap.open("rb") as f:
        chunk = make_reader(f).get_summary().chunk_indexes[1]
    data = bytearray(mcap.read_bytes())
    at = chunk.chunk_start_offset + chunk.chunk_length // 2
    data[at : at + 16] = bytes(16)
    mcap.write_bytes(bytes(data))
    proc = _cli("evaluate", str(bag), "--no-output")  # the rest is evaluated, the loss named
    assert proc.returncode == 0 and "Traceback" not in proc.stderr, proc.stderr
    assert f"bad_0.mcap: chunk 1 at byte {chunk.chunk_start_offset}: its CRC" in proc.stderr
    assert "lost messages   553 in damaged chunks" in proc.stdout


def test_empty_bag_and_empty_file(tmp_path):
    from tipover_predictor.bags.errors import BagError
    from tipover_predictor.bags.evaluate import evaluate_bag
    from tipover_predictor.bags.reader import BagReader
    from tipover_predictor.bags.writer import BagWriter

    with BagWriter(tmp_path / "empty") as w:
        w.add_topic("/joint_states", "sensor_msgs/msg/JointState")
    with BagReader(tmp_path / "empty") as r:
        assert r.message_count == 0 and list(r.messages()) == []
    with pytest.raises(BagError, match=r"empty: has no /joint_states messages"):
        evaluate_bag(tmp_path / "empty")
    proc = _cli("info", str(tmp_path / "empty"))
    assert proc.returncode == 0 and "messages 0" in proc.stdout
    (tmp_path / "zero").mkdir()
    (tmp_path / "zero/zero_0.mcap").write_bytes(b"")
    _assert_one_line_error(_cli("info", str(tmp_path / "zero")), "zero_0.mcap", "is empty")
    (tmp_path / "nothing").mkdir()
    _assert_one_line_error(_cli("evaluate", str(tmp_path / "nothing")), "nothing", "not a bag")
    _assert_one_line_error(_cli("info", str(tmp_path / "missing")), "missing: does not exist")


@pytest.mark.parametrize(
    ("content", "cause"),
    [(b"ok: 1\n\xff\xfe\n", "not UTF-8 text at byte 6"),
     (b"a: [1, 2\n", "not YAML: did not find expected ',' or ']' at line 2"),
     (b"- 1\n", "no rosbag2_bagfile_information")],
)  # fmt: skip
def test_garbled_metadata_gives_one_line(short_bag, tmp_path, content, cause):
    import shutil

    bag = tmp_path / "bag"
    shutil.copytree(short_bag, bag)
    (bag / "metadata.yaml").write_bytes(content)
    for command in ("info", "evaluate"):
        _assert_one_line_error(_cli(command, str(bag)), "metadata.yaml: is not a rosbag2", cause)


def test_a_file_that_is_no_mcap_is_not_sent_to_recover(tmp_path):
    """``info`` used to call any unreadable file truncated and suggest ``recover``."""
    text = tmp_path / "notes.mcap"
    text.write_text("an operator's notes\n")
    proc = _cli("info", str(text))
    _assert_one_line_error(proc, "notes.mcap: is not an MCAP file (no MCAP magic")
    assert "recover" not in proc.stderr


def test_evaluating_one_file_of_a_bag_writes_beside_the_bag(short_bag, tmp_path):
    import shutil

    bag = tmp_path / "bag"
    shutil.copytree(short_bag, bag)
    (mcap,) = bag.glob("*.mcap")
    proc = _cli("evaluate", str(mcap))
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "bag_evaluated").is_dir() and (tmp_path / "bag_evaluated.csv").is_file()
    assert sorted(p.name for p in bag.iterdir()) == ["metadata.yaml", mcap.name]


def test_unknown_message_types(short_bag, tmp_path, caplog):
    """Topics whose types cannot be decoded are reported; the rest of the bag is used."""
    from mcap.writer import Writer

    from tipover_predictor.bags.evaluate import evaluate_bag
    from tipover_predictor.bags.reader import BagReader

    bag = _copy(short_bag, tmp_path / "odd")
    with (bag / "extra.mcap").open("wb") as f:  # a second file with foreign channels
        w = Writer(f)
        w.start(profile="ros2")
        json_schema = w.register_schema("my_pkg/msg/Thing", "jsonschema", b"{}")
        w.register_channel("/thing", "cdr", json_schema)
        w.register_channel("/raw", "cdr", 0)
        w.add_message(1, 5, b"\x00\x01\x00\x00", 5)
        w.add_message(2, 6, b"\x00\x01\x00\x00", 6)
        w.finish()
    (bag / "metadata.yaml").unlink()  # read the .mcap files of the directory
    with BagReader(bag) as r:
        assert "neither ros2msg nor ros2idl" in r.undecodable["/thing"]
        assert "no schema" in r.undecodable["/raw"]
    info = _cli("info", str(bag))
    assert info.returncode == 0
    assert "warning: /thing cannot be decoded: my_pkg/msg/Thing" in info.stdout
    ev = evaluate_bag(bag)
    assert ev.summary.cycles == 151


def _with_schema_edit(short_bag, dest, schema, old: bytes, new: bytes):
    """A copy of ``short_bag`` at ``dest`` whose ``schema`` definition has ``old`` → ``new``.

    The messages' bytes stay as they are, so the schema no longer matches its type hash.
    """
    from mcap.reader import make_reader
    from mcap.writer import Writer

    src = next(short_bag.glob("*.mcap"))
    dest.mkdir()
    with src.open("rb") as fin, (dest / f"{dest.name}_0.mcap").open("wb") as fout:
        reader = make_reader(fin)
        summary = reader.get_summary()
        w = Writer(fout)
        w.start(profile="ros2")
        ids = {}
        for sid, s in summary.schemas.items():
            data = s.data.replace(old, new) if s.name == schema else s.data
            ids[sid] = w.register_schema(s.name, s.encoding, data)
        chans = {
            cid: w.register_channel(c.topic, c.message_encoding, ids[c.schema_id], c.metadata)
            for cid, c in summary.channels.items()
        }
        for _, channel, m in reader.iter_messages():
            w.add_message(chans[channel.id], m.log_time, m.data, m.publish_time)
        w.finish()
    return dest


def test_broken_joint_state_schema(short_bag, tmp_path):
    """A schema that does not match its type hash is not decoded (no silently wrong fields)."""
    from tipover_predictor.bags.errors import BagError
    from tipover_predictor.bags.evaluate import evaluate_bag

    bag = _with_schema_edit(short_bag, tmp_path / "wrong", "sensor_msgs/msg/JointState",
                            b"float64[] velocity", b"float32[] velocity")  # fmt: skip
    with pytest.raises(BagError, match=r"cannot decode /joint_states: .*type hash"):
        evaluate_bag(bag)


def test_undecodable_imu_takes_the_pitch_from_the_base_state(short_bag, tmp_path, caplog):
    """An IMU topic that cannot be decoded gives way to /base/state, with a warning.

    That is ``--pitch-source auto``; before, only a run of STALE cycles could follow.
    """
    from tipover_predictor.bags.evaluate import evaluate_bag

    bag = _with_schema_edit(short_bag, tmp_path / "imu", "sensor_msgs/msg/Imu",
                            b"float64[9] orientation_covariance",
                            b"float32[9] orientation_covariance")  # fmt: skip
    ev = evaluate_bag(bag, output=None)
    assert ev.summary.cycles == 151
    assert "/base/imu" in caplog.text
    stale = [c for c in ev.cycles if c.out.level.name == "STALE"]
    assert len(stale) < 30, stale[-1].out.reason  # the alerts' start-up only


def test_joint_missing_from_every_joint_state(short_bag, tmp_path):
    from tipover_predictor.bags.errors import BagError
    from tipover_predictor.bags.evaluate import evaluate_bag

    bag = _copy(short_bag, tmp_path / "nostick", change=_without_joint("stick_joint"))
    with pytest.raises(BagError, match=r"no usable /joint_states: .*'stick_joint'"):
        evaluate_bag(bag)
    _assert_one_line_error(_cli("evaluate", str(bag), "--no-output"), "nostick", "stick_joint")


def test_joint_missing_from_some_joint_states(short_bag, tmp_path, caplog):
    from tipover_core.alerts import AlertLevel
    from tipover_predictor.bags.evaluate import evaluate_bag

    drop = _without_joint("boom_joint")
    seen = []

    def change(topic, msg):  # joint states 120..139 (1.2 s to 1.4 s) lack the boom
        if topic == "/joint_states":
            seen.append(msg)
            if 120 <= len(seen) - 1 < 140:
                return drop(topic, msg)
        return None

    bag = _copy(short_bag, tmp_path / "some", change=change)
    from tipover_predictor.bags.errors import BagError

    with pytest.raises(BagError, match=r"skipped 20 of 301 /joint_states messages \(7%"):
        evaluate_bag(bag)  # more than 5 % of the joint states: an error unless gaps are allowed
    with caplog.at_level(logging.WARNING):
        ev = evaluate_bag(bag, allow_gaps=True)
    assert ev.summary.skipped == ev.skipped["/joint_states"] == 20
    assert "skipped 20 /joint_states message(s): joint state: expected joint 'boom_joint'" in (
        caplog.text
    )
    t0 = ev.summary.t0
    bad = [c for c in ev.cycles if 1.2 <= c.time - t0 < 1.6]
    assert bad and all(c.out.level == AlertLevel.STALE for c in bad)  # reported, not hidden
    assert any("bad input" in c.out.reason for c in bad)
    assert ev.summary.time_at_level["STALE"] > 0.4
    assert ev.cycles[-1].out.level != AlertLevel.STALE  # and valid again afterwards


def test_bag_without_pitch(short_bag, tmp_path):
    from tipover_predictor.bags.errors import BagError
    from tipover_predictor.bags.evaluate import Settings, evaluate_bag

    bag = _copy(short_bag, tmp_path / "blind", drop=("/base/imu", "/base/state"))
    with pytest.raises(BagError, match="has neither /base/imu nor /base/state"):
        evaluate_bag(bag)
    noimu = _copy(short_bag, tmp_path / "noimu", drop=("/base/imu",))
    with pytest.raises(BagError, match="pitch_source imu needs /base/imu"):
        evaluate_bag(noimu, settings=Settings(pitch_source="imu"))
    assert evaluate_bag(noimu).summary.cycles == 151  # auto: from /base/state


_EXAMPLE = Path(__file__).resolve().parents[2] / "bags" / "pick_and_place"


def _one_changed(topic: str, index: int, edit):
    """A ``change`` for :func:`_copy` that edits message ``index`` of ``topic`` in place."""
    seen = Counter()

    def change(t, msg):
        seen[t] += 1
        if t == topic and seen[t] - 1 == index:
            edit(msg)
            return msg
        return None

    return change


def _ahead(msg) -> None:
    msg.header.stamp.sec += 10_000


def _spin(msg) -> None:
    msg.angular_velocity.y = 1e6


def _fast_boom(msg) -> None:
    msg.velocity = msg.velocity.copy()
    msg.velocity[0] = 1e6


@pytest.mark.parametrize(
    ("topic", "edit"),
    [("/base/imu", _spin), ("/joint_states", _fast_boom), ("/joint_states", _ahead),
     ("/base/imu", _ahead)],
    ids=["imu rate 1e6", "boom rate 1e6", "joint state 10000 s ahead", "imu 10000 s ahead"],
)  # fmt: skip
def test_one_impossible_message_changes_no_alert(tmp_path, topic, edit):
    """One message at 3 s, out of 25 s of the paper's tip-over: the same alerts as without it.

    An absurd rate used to set the payload estimate to 0 kg for tens of seconds (WARNING
    0.22 s after lift-off instead of 4.78 s before it); a stamp far ahead made every later
    input out of order (the evaluation ended at 3 s) or the STALE time negative.
    """
    from tipover_predictor.bags.evaluate import evaluate_bag

    clean = evaluate_bag(_EXAMPLE).summary
    bag = _copy(_EXAMPLE, tmp_path / "one", change=_one_changed(topic, 300, edit))
    s = evaluate_bag(bag).summary
    assert s.skipped == 1
    assert s.first == clean.first
    assert s.cycles >= clean.cycles - 1
    # STALE for stale_s (0.2 s) from the bad message, then until 0.5 s of valid input
    extra = s.time_at_level["STALE"] - clean.time_at_level["STALE"]
    assert 0.6 <= extra <= 0.75
    assert s.time_at_level["OK"] == pytest.approx(clean.time_at_level["OK"] - extra, abs=0.05)


def test_play_names_topics_it_does_not_hold_and_an_offset_past_the_end(short_bag):
    proc = _cli("play", str(short_bag), "--topics", "/tipover/alert", "/nonexistent")
    _assert_one_line_error(proc, "holds no /nonexistent")
    proc = _cli("play", str(short_bag), "--start-offset", "100")
    assert proc.returncode == 2 and "is past the end" in proc.stderr, proc.stderr


@pytest.mark.parametrize(
    ("text", "cause"),
    [("tipover_predictor:\n  ros__parameters:\n    horizon: 2.0\n",
      "unknown parameters ['horizon']"),
     ('tipover_predictor:\n  ros__parameters:\n    horizon_s: "abc"\n',
      "horizon_s must be a number, got 'abc'"),
     ("horizon_s: 2.0\n", "expected 'tipover_predictor: ros__parameters: {...}'"),
     ("a: [1, 2\n", "not YAML (did not find expected ',' or ']' at line 2)"),
     (None, "cannot read it (No such file or directory)")],
)  # fmt: skip
def test_a_bad_params_file_is_named_in_one_line(tmp_path, text, cause):
    """A typo in a key used to be ignored; a bad value or structure gave a traceback or a repr."""
    from tipover_core.errors import ModelError
    from tipover_predictor.bags.evaluate import Settings

    path = tmp_path / "p.yaml"
    if text is not None:
        path.write_text(text)
    with pytest.raises(ModelError) as exc:
        Settings.from_params_file(path)
    assert str(exc.value).startswith(f"{path}: ") and cause in str(exc.value)
    assert "\n" not in str(exc.value) and "Mark object" not in str(exc.value)


def test_the_params_file_sets_every_monitor_parameter_of_the_node(tmp_path):
    """band_every and the band widths were dropped offline, so a replay differed from the node."""
    from tipover_predictor.bags.evaluate import Settings

    path = tmp_path / "p.yaml"
    path.write_text("tipover_predictor:\n  ros__parameters:\n    band_every: 5\n"
                    "    payload_band: 0.1\n    suspension_band: 0.2\n")  # fmt: skip
    c = Settings.from_params_file(path).monitor
    assert (c.band_every, c.payload_band, c.suspension_band) == (5, 0.1, 0.2)
