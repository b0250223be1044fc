"""Damaged and crafted bags (issue #17, items 6, 7 and 10): a named loss or one line, no more.

Each test here failed before the reader checked its chunks: a zeroed chunk read as an empty
one, swapped chunks ended in ``MemoryError``, a schema without its dependencies in
``KeyError``, a non-string file path or a YAML bomb in ``TypeError``, ``evaluate .`` in
``ValueError``; outputs were overwritten or written through symlinks, a bag's type name was
imported as a module, and a full disk left a partial ``.recovering`` file.
"""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.ros


def copy_bag(src: Path, dst: Path) -> tuple[Path, Path]:
    """A copy of the bag ``src`` at ``dst``; returns it and its .mcap file."""
    shutil.copytree(src, dst)
    return dst, next(dst.glob("*.mcap"))


def chunk_indexes(mcap: Path) -> list:
    from mcap.reader import make_reader

    with mcap.open("rb") as f:
        return make_reader(f).get_summary().chunk_indexes


def run_cli(capsys: pytest.CaptureFixture, *argv: str) -> tuple[int, str, str]:
    """``tipover <argv>`` in this process: exit code, stdout, stderr."""
    from tipover_predictor.bags.cli import main

    capsys.readouterr()
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def assert_one_line(code: int, err: str, *fragments: str) -> None:
    assert code == 1 and "Traceback" not in err, err
    line = err.strip().splitlines()[-1]
    for fragment in fragments:
        assert fragment in line, err


def test_a_zeroed_chunk_is_a_named_loss_in_info_and_evaluate(small_bag, tmp_path, capsys):
    from tipover_predictor.bags.reader import BagReader

    bag, mcap = copy_bag(small_bag, tmp_path / "zero")
    ci = chunk_indexes(mcap)[3]
    data = bytearray(mcap.read_bytes())
    data[ci.chunk_start_offset : ci.chunk_start_offset + ci.chunk_length] = bytes(ci.chunk_length)
    mcap.write_bytes(bytes(data))
    with BagReader(small_bag) as r:
        held = sum(1 for m in r.messages() if ci.message_start_time <= m.log_ns)
        held -= sum(1 for m in r.messages() if ci.message_end_time < m.log_ns)
        total = r.message_count
    with BagReader(bag) as r:
        assert sum(1 for _ in r.messages()) == total - held
        (loss,) = r.losses
        assert r.lost_count == held == loss.messages > 0
    assert str(loss).startswith(f"{mcap}: chunk 3 at byte {ci.chunk_start_offset}: ")
    assert str(loss).endswith(f"its {held} messages on {', '.join(loss.topics)} are lost")
    code, out, _ = run_cli(capsys, "info", str(bag))
    assert code == 0 and f"messages {total} ({held} of them lost" in out
    assert f"warning: {loss}" in out
    code, out, _ = run_cli(capsys, "evaluate", str(bag), "--no-output")
    assert code == 0 and f"lost messages   {held} in damaged chunks" in out


def test_swapped_chunks_are_losses_not_a_memory_error(small_bag, tmp_path, capsys):
    from tipover_predictor.bags.reader import BagReader

    bag, mcap = copy_bag(small_bag, tmp_path / "swap")
    a, b = chunk_indexes(mcap)[2], chunk_indexes(mcap)[5]
    d = mcap.read_bytes()
    ra = d[a.chunk_start_offset : a.chunk_start_offset + a.chunk_length]
    rb = d[b.chunk_start_offset : b.chunk_start_offset + b.chunk_length]
    mcap.write_bytes(d[: a.chunk_start_offset] + rb
                     + d[a.chunk_start_offset + a.chunk_length : b.chunk_start_offset] + ra
                     + d[b.chunk_start_offset + b.chunk_length :])  # fmt: skip
    with BagReader(small_bag) as r:
        total = r.message_count
    with BagReader(bag) as r:
        read = sum(1 for _ in r.messages())
        assert r.losses and read + r.lost_count == total
    code, out, _ = run_cli(capsys, "info", str(bag))
    assert code == 0 and f"({total - read} of them lost" in out
    code, out, _ = run_cli(capsys, "evaluate", str(bag), "--no-output")
    assert code == 0 and f"lost messages   {total - read} in damaged chunks" in out


def test_a_schema_without_its_dependencies_is_undecodable_not_a_key_error(
    small_bag, tmp_path, capsys
):
    from mcap.reader import make_reader
    from mcap.writer import Writer

    src = next(small_bag.glob("*.mcap"))
    (tmp_path / "cut").mkdir()
    with src.open("rb") as fin, (tmp_path / "cut/cut_0.mcap").open("wb") as fout:
        reader = make_reader(fin)
        summary = reader.get_summary()
        w = Writer(fout)
        w.start(profile="ros2")
        ids = {}
        for sid, s in summary.schemas.items():
            data = s.data.split(b"\n====")[0] if s.name == "sensor_msgs/msg/JointState" else s.data
            ids[sid] = w.register_schema(s.name, s.encoding, data)
        chans = {
            cid: w.register_channel(c.topic, c.message_encoding, ids[c.schema_id], c.metadata)
            for cid, c in summary.channels.items()
        }
        for _, channel, m in reader.iter_messages():
            w.add_message(chans[channel.id], m.log_time, m.data, m.publish_time)
        w.finish()
    code, out, _ = run_cli(capsys, "info", str(tmp_path / "cut"))
    assert code == 0 and "warning: /joint_states cannot be decoded" in out
    code, _, err = run_cli(capsys, "evaluate", str(tmp_path / "cut"), "--no-output")
    assert_one_line(code, err, "cannot decode /joint_states")


_BOMB = "a: &a [x, x, x, x, x, x, x, x, x]\nb: &b [*a, *a, *a, *a, *a, *a, *a, *a, *a]\n"


@pytest.mark.parametrize(
    ("edit", "cause"),
    [(lambda i: i.update(relative_file_paths=[3]),
      "relative_file_paths[0] must be a string, got int 3"),
     (lambda i: i.update(relative_file_paths="small_0.mcap"),
      "relative_file_paths must be a list, got str"),
     (lambda i: i.update(message_count=10**30), "message_count must be from 0 to 2**63-1"),
     (lambda i: i["topics_with_message_count"][0].update(topic_metadata="x"),
      "topics_with_message_count[0].topic_metadata must be a mapping"),
     (lambda i: i.pop("relative_file_paths"), "must have 'relative_file_paths'")],
    ids=["path not a string", "paths not a list", "huge count", "topic not a mapping",
         "no paths"],
)  # fmt: skip
def test_metadata_of_wrong_types_is_named(small_bag, tmp_path, capsys, edit, cause):
    import yaml

    bag, _ = copy_bag(small_bag, tmp_path / "bag")
    meta = bag / "metadata.yaml"
    data = yaml.safe_load(meta.read_text())
    edit(data["rosbag2_bagfile_information"])
    meta.write_text(yaml.safe_dump(data))
    for command in ("info", "evaluate"):
        code, _, err = run_cli(capsys, command, str(bag))
        assert_one_line(code, err, "metadata.yaml: is not a rosbag2 metadata file", cause)


def test_a_yaml_bomb_in_the_metadata_is_refused(small_bag, tmp_path, capsys):
    bag, _ = copy_bag(small_bag, tmp_path / "bag")
    (bag / "metadata.yaml").write_text(_BOMB)
    code, _, err = run_cli(capsys, "info", str(bag))
    assert_one_line(code, err, "metadata.yaml: is not a rosbag2 metadata file (a YAML alias")


def test_metadata_counts_that_differ_from_the_files_are_named(small_bag, tmp_path, capsys):
    import yaml

    bag, _ = copy_bag(small_bag, tmp_path / "bag")
    meta = bag / "metadata.yaml"
    data = yaml.safe_load(meta.read_text())
    data["rosbag2_bagfile_information"]["message_count"] = 13712
    meta.write_text(yaml.safe_dump(data))
    code, out, _ = run_cli(capsys, "info", str(bag), "--no-summary")
    assert code == 0 and "counts 13712 messages, the files' summaries 571" in out


@pytest.mark.parametrize("where", [".", "/"])
def test_evaluate_dot_and_root_give_one_line(tmp_path, capsys, monkeypatch, where):
    monkeypatch.chdir(tmp_path)
    code, _, err = run_cli(capsys, "evaluate", where)
    assert_one_line(code, err, "is not a bag")


def test_evaluate_dot_inside_a_bag_writes_beside_it(small_bag, tmp_path, capsys, monkeypatch):
    bag, _ = copy_bag(small_bag, tmp_path / "bag")
    monkeypatch.chdir(bag)
    code, _, err = run_cli(capsys, "evaluate", ".")
    assert code == 0, err
    assert (tmp_path / "bag_evaluated").is_dir() and (tmp_path / "bag_evaluated.csv").is_file()


def test_existing_outputs_need_force_and_symlinks_are_refused(small_bag, tmp_path, capsys):
    bag, _ = copy_bag(small_bag, tmp_path / "bag")
    csv = tmp_path / "bag_evaluated.csv"
    csv.write_text("an earlier evaluation\n")
    code, _, err = run_cli(capsys, "evaluate", str(bag))
    assert_one_line(code, err, "bag_evaluated.csv: exists already; --force replaces the CSV")
    assert csv.read_text() == "an earlier evaluation\n"
    code, _, err = run_cli(capsys, "evaluate", str(bag), "--force")
    assert code == 0, err
    assert csv.read_text().startswith("t") and (tmp_path / "bag_evaluated/metadata.yaml").is_file()
    code, _, err = run_cli(capsys, "evaluate", str(bag), "--force")  # a bag of ours: replaced
    assert code == 0, err
    outside = tmp_path / "outside.csv"
    csv.unlink()
    csv.symlink_to(outside)  # dangling: open() would create the target
    for force in ((), ("--force",)):
        code, _, err = run_cli(capsys, "evaluate", str(bag), "--no-output", "--csv", str(csv),
                               *force)  # fmt: skip
        assert_one_line(code, err, "bag_evaluated.csv: is a symlink")
    assert not outside.exists()


def test_play_imports_no_module_a_bag_names():
    from tipover_predictor.bags.errors import UnknownTypeError
    from tipover_predictor.bags.player import _message_class

    sys.modules.pop("this", None)
    with pytest.raises(UnknownTypeError, match="'this/msg/Zen'"):
        _message_class("this/msg/Zen")
    with pytest.raises(UnknownTypeError, match="pkg/msg/Name"):
        _message_class("os/msg/../../x")
    assert "this" not in sys.modules
    assert _message_class("sensor_msgs/msg/JointState").__name__ == "JointState"


def test_recover_on_a_full_disk_leaves_no_partial_file(small_bag, tmp_path, monkeypatch):
    from tipover_predictor.bags.errors import BagError
    from tipover_predictor.bags.recover import recover

    bag, mcap = copy_bag(small_bag, tmp_path / "bag")
    damaged = mcap.read_bytes()[:-200]
    mcap.write_bytes(damaged)
    real_open = Path.open

    def full_disk(self, mode="r", *args, **kwargs):  # the copy is created, its writes fail
        if self.name.endswith(".recovering"):
            real_open(self, mode, *args, **kwargs).close()
            return real_open(Path("/dev/full"), "wb")
        return real_open(self, mode, *args, **kwargs)

    monkeypatch.setattr(Path, "open", full_disk)
    with pytest.raises(BagError) as exc:
        recover(bag)
    assert str(exc.value) == (f"{mcap}: cannot write its recovered copy small_0.mcap.recovering "
                              "(No space left on device); the file is unchanged")  # fmt: skip
    assert sorted(p.name for p in bag.iterdir()) == ["metadata.yaml", mcap.name]
    assert mcap.read_bytes() == damaged
