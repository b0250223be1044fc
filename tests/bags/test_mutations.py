"""A seeded, bounded mutation test of bags and their metadata (issue #17, item 7).

Over the small bag of ``conftest.py`` (12 chunks), a fixed seed draws mutations of the MCAP
file (byte flips, zeroed ranges, truncations, swapped chunks, duplicated records, corrupted
schema texts) and of ``metadata.yaml`` (wrong types, missing keys, huge numbers, aliases, text
that is no YAML). For each, ``tipover info``, ``tipover evaluate`` (through the CLI's Python
entry point) and ``recover`` must end in one line naming the problem, or in a result whose
counts say what was lost: never a traceback, never a hang, never a count that changed
silently. A mutation that the tools accept without a word must leave what they read (every
message, the evaluation's summary) exactly as it was.
"""

from __future__ import annotations

import io
import logging
import random
import shutil
import signal
from collections.abc import Callable
from pathlib import Path

import pytest
import yaml

pytestmark = pytest.mark.ros

SEED = 17
PER_MUTATION_S = 20  # far above what one takes (about 0.3 s): only a hang reaches it


class Hang(BaseException):
    """A mutation ran longer than ``PER_MUTATION_S`` (a BaseException: no handler eats it)."""


def _mcap(bag: Path) -> Path:
    return next(bag.glob("*.mcap"))


def _chunks(mcap: Path) -> list:
    from mcap.reader import make_reader

    with mcap.open("rb") as f:
        return make_reader(f).get_summary().chunk_indexes


def _edit_bytes(edit: Callable[[bytearray], bytes | bytearray]) -> Callable[[Path], None]:
    def apply(bag: Path) -> None:
        mcap = _mcap(bag)
        mcap.write_bytes(bytes(edit(bytearray(mcap.read_bytes()))))

    return apply


def _flip(rng: random.Random, size: int) -> Callable[[Path], None]:
    spots = [(rng.randrange(size), rng.randrange(1, 256)) for _ in range(rng.randint(1, 6))]

    def edit(d: bytearray) -> bytearray:
        for at, mask in spots:
            d[at] ^= mask
        return d

    return _edit_bytes(edit)


def _zero(start: int, length: int) -> Callable[[Path], None]:
    def edit(d: bytearray) -> bytearray:
        d[start : start + length] = bytes(len(d[start : start + length]))
        return d

    return _edit_bytes(edit)


def _swap(a, b) -> Callable[[Path], None]:
    a, b = sorted((a, b), key=lambda c: c.chunk_start_offset)
    ea, eb = a.chunk_start_offset + a.chunk_length, b.chunk_start_offset + b.chunk_length

    def edit(d: bytearray) -> bytes:
        sa, sb = a.chunk_start_offset, b.chunk_start_offset
        return bytes(d[:sa] + d[sb:eb] + d[ea:sb] + d[sa:ea] + d[eb:])

    return _edit_bytes(edit)


def _truncate(size: int) -> Callable[[Path], None]:
    return _edit_bytes(lambda d: d[:size])


def _duplicate(start: int, end: int) -> Callable[[Path], None]:
    return _edit_bytes(lambda d: d[:end] + d[start:end] + d[end:])


def _schema(rng: random.Random, names: list[str]) -> Callable[[Path], None]:
    """Rewrite the file with one schema's text corrupted (the messages stay as they were)."""
    name = rng.choice(names)
    how = rng.choice(["cut", "garbage line", "type", "drop line", "bad bytes", "rename"])
    seed = rng.random()

    def corrupt(text: bytes) -> bytes:
        r = random.Random(seed)
        lines = text.split(b"\n")
        i = r.randrange(len(lines))
        if how == "cut":
            return text[: r.randrange(len(text))]
        if how == "garbage line":
            lines[i] = bytes(r.randrange(32, 127) for _ in range(r.randint(1, 40)))
        elif how == "type":
            return text.replace(b"float64", b"int8", 1)
        elif how == "drop line":
            del lines[i]
        elif how == "bad bytes":
            lines[i] += b"\xff\xfe"
        return b"\n".join(lines)

    def apply(bag: Path) -> None:
        from mcap.reader import make_reader
        from mcap.writer import Writer

        mcap = _mcap(bag)
        data = mcap.read_bytes()
        with mcap.open("wb") as fout:
            reader = make_reader(io.BytesIO(data))
            summary = reader.get_summary()
            w = Writer(fout)
            w.start(profile="ros2")
            ids = {}
            for sid, s in summary.schemas.items():
                new_name = s.name
                text = s.data
                if s.name == name:
                    if how == "rename":
                        new_name = "this/msg/Zen"
                    else:
                        text = corrupt(text)
                ids[sid] = w.register_schema(new_name, s.encoding, text)
            chans = {
                cid: w.register_channel(c.topic, c.message_encoding, ids[c.schema_id], c.metadata)
                for cid, c in summary.channels.items()
            }
            for _, channel, m in reader.iter_messages():
                w.add_message(chans[channel.id], m.log_time, m.data, m.publish_time)
            w.finish()

    return apply


_WRONG = [3, -1, 10**30, 2.5, "text", None, True, [], {}, [1, "a"], {"k": [1]}]


def _metadata(rng: random.Random) -> Callable[[Path], None]:
    how = rng.choice(["wrong type", "missing key", "huge", "alias", "bomb", "not yaml",
                      "deep", "topic field", "file entry"])  # fmt: skip
    key = rng.choice(["version", "storage_identifier", "duration", "starting_time",
                      "message_count", "topics_with_message_count", "relative_file_paths",
                      "files", "custom_data", "ros_distro", "compression_format"])  # fmt: skip
    value = rng.choice(_WRONG)
    huge_key = rng.choice(["message_count", "version"])

    def apply(bag: Path) -> None:
        meta = bag / "metadata.yaml"
        data = yaml.safe_load(meta.read_text())
        info = data["rosbag2_bagfile_information"]
        if how == "wrong type":
            info[key] = value
        elif how == "missing key":
            info.pop(key)
        elif how == "huge":
            info[huge_key] = 10**40
        elif how == "topic field":
            entry = info["topics_with_message_count"][0]
            target = entry if value is None else entry["topic_metadata"]
            target[rng.choice(list(target))] = value
        elif how == "file entry":
            info["files"][0][rng.choice(list(info["files"][0]))] = value
        if how == "alias":
            text = meta.read_text().replace("rosbag2_bagfile_information:", "x: &x 1\n"
                                            "rosbag2_bagfile_information:", 1)  # fmt: skip
            meta.write_text(text + "  extra: *x\n")
        elif how == "bomb":
            meta.write_text("a: &a [x, x, x, x, x, x, x, x]\n"
                            + "".join(f"{c}: &{c} [{', '.join(['*' + p] * 8)}]\n"
                                      for p, c in zip("abcdefg", "bcdefgh", strict=True))
                            + "rosbag2_bagfile_information: *h\n")  # fmt: skip
        elif how == "not yaml":
            meta.write_bytes(meta.read_bytes()[: rng.randrange(200)] + b"\n\t: [\xff")
        elif how == "deep":
            meta.write_text("rosbag2_bagfile_information: " + "[" * 5000 + "]" * 5000 + "\n")
        else:
            meta.write_text(yaml.safe_dump(data))

    return apply


def mutations(small_bag: Path) -> list[tuple[str, Callable[[Path], None]]]:
    """The seeded list of (name, apply(bag)) mutations."""
    from mcap.reader import make_reader

    rng = random.Random(SEED)
    mcap = _mcap(small_bag)
    size = mcap.stat().st_size
    chunks = _chunks(mcap)
    with mcap.open("rb") as f:
        names = sorted(s.name for s in make_reader(f).get_summary().schemas.values())
    out: list[tuple[str, Callable[[Path], None]]] = []
    for i in range(14):
        out.append((f"flip {i}", _flip(rng, size)))
    for i in range(7):
        start = rng.randrange(size)
        out.append((f"zero {i}", _zero(start, rng.choice([8, 64, 512, 4096]))))
    for i in range(2):
        c = rng.choice(chunks)
        out.append((f"zero chunk {i}", _zero(c.chunk_start_offset, c.chunk_length)))
    for i in range(6):
        out.append((f"truncate {i}", _truncate(rng.randrange(size))))
    for i in range(5):
        a, b = rng.sample(chunks, 2)
        out.append((f"swap chunks {i}", _swap(a, b)))
    for i in range(4):
        c = rng.choice(chunks)
        end = c.chunk_start_offset + c.chunk_length
        span = (c.chunk_start_offset, end) if i % 2 else (end, end + c.message_index_length)
        out.append((f"duplicate record {i}", _duplicate(*span)))
    for i in range(10):
        out.append((f"schema {i}", _schema(rng, names)))
    for i in range(16):
        out.append((f"metadata {i}", _metadata(rng)))
    return out


def _read_all(bag: Path) -> list[tuple[str, int, bytes]]:
    from tipover_predictor.bags.reader import BagReader

    with BagReader(bag) as r:
        return [(m.topic, m.log_ns, m.data) for m in r.messages()]


def _run(capsys: pytest.CaptureFixture, *argv: str) -> tuple[int, str, str]:
    """``tipover <argv>`` in this process: exit code, stdout, stderr with the log's warnings."""
    from tipover_predictor.bags.cli import main

    capsys.readouterr()
    with _LogCapture() as logged:
        code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err + "".join(f"WARNING: {m}\n" for m in logged.messages)


class _LogCapture(logging.Handler):
    """The warnings logged while it is entered (the CLI's handler writes to a stale stderr)."""

    def __init__(self) -> None:
        super().__init__(logging.WARNING)
        self.messages: list[str] = []

    def emit(self, record: logging.LogRecord) -> None:
        self.messages.append(record.getMessage())

    def __enter__(self) -> _LogCapture:
        logging.getLogger().addHandler(self)
        return self

    def __exit__(self, *exc: object) -> None:
        logging.getLogger().removeHandler(self)


def _one_line(code: int, err: str, command: str) -> None:
    assert code == 1, err
    assert "Traceback" not in err
    assert err.strip().splitlines()[-1].startswith(f"tipover {command}: "), err


def _on_alarm(signum: int, frame: object) -> None:
    raise Hang


@pytest.mark.timeout(600)
def test_mutated_bags_end_in_one_line_or_counted_losses(small_bag, tmp_path, capsys):
    clean = _read_all(small_bag)
    code, clean_eval, err = _run(capsys, "evaluate", str(small_bag), "--no-output")
    assert code == 0, err
    cases = mutations(small_bag)
    assert 60 <= len(cases) <= 120
    previous = signal.signal(signal.SIGALRM, _on_alarm)
    outcomes = dict.fromkeys(("one line", "losses counted", "warned", "unchanged"), 0)
    try:
        for i, (name, apply) in enumerate(cases):
            bag = tmp_path / f"m{i}"
            shutil.copytree(small_bag, bag)
            apply(bag)
            signal.alarm(PER_MUTATION_S)
            try:
                outcome = _check(bag, clean, clean_eval, capsys)
            except Hang:
                pytest.fail(f"{name}: still running after {PER_MUTATION_S} s")
            except AssertionError as err:
                raise AssertionError(f"{name}: {err}") from None
            finally:
                signal.alarm(0)
            outcomes[outcome] += 1
            shutil.rmtree(bag)
    finally:
        signal.signal(signal.SIGALRM, previous)
    print(f"{len(cases)} mutations: {outcomes}")
    assert all(outcomes.values()), outcomes  # the mix reaches every kind of ending


def _check(bag: Path, clean: list, clean_eval: str, capsys: pytest.CaptureFixture) -> str:
    """One mutated bag through info, evaluate and recover; how it ended."""
    from tipover_predictor.bags.errors import BagError
    from tipover_predictor.bags.reader import BagReader
    from tipover_predictor.bags.recover import recover

    code, out, err = _run(capsys, "info", str(bag))
    if code != 0:
        _one_line(code, err, "info")
        outcome = "one line"
    else:
        assert "Traceback" not in err
        with BagReader(bag) as r:
            read = sum(1 for _ in r.messages())
            if r.losses:  # counted: read + lost is what the summary recorded
                assert r.lost_count is not None and read + r.lost_count == r.message_count
                assert f"({r.lost_count} of them lost" in out
                outcome = "losses counted"
            elif "warning:" in out:  # e.g. a topic that cannot be decoded, named
                outcome = "warned"
            else:
                assert _read_all(bag) == clean, "accepted silently, but reads differently"
                assert f"messages {len(clean)}" in out
                outcome = "unchanged"
    code, out, err = _run(capsys, "evaluate", str(bag), "--no-output")
    if code != 0:
        _one_line(code, err, "evaluate")
    elif outcome == "unchanged":
        assert out == clean_eval, "evaluated silently to other figures"
    elif outcome == "losses counted":
        assert "lost messages" in out, out
    else:  # what info warned of, evaluate warns of too, if its figures differ
        assert out == clean_eval or "WARNING: " in err, err
    try:
        reports = recover(bag)
    except BagError as err:
        assert "\n" not in str(err)
        return outcome
    with BagReader(bag) as r:
        assert r.check() == [], "recovered, but still damaged"
        assert r.message_count == sum(rep.messages for rep in reports)
    return outcome
