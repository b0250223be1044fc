"""``tipover recover``: make a bag readable again after its recorder died (SIGKILL, power loss).

A recorder that is killed leaves an MCAP file without summary and footer, possibly ending in
a half-written chunk, and no ``metadata.yaml``. :func:`recover` reads each damaged file from
the start, record by record, keeps every complete chunk whose CRC and compression check out
(a corrupt chunk in the middle is skipped with a warning), stops at the first incomplete
record, and rewrites the file with its summary, index and rosbag2 metadata record. A file
whose summary is intact but whose chunks fail the reader's checks (see :mod:`.reader`) is
rebuilt from its good chunks, each damaged one named with the messages it held. The
damaged original is kept beside it as ``<name>.mcap.damaged`` (``.damaged.1``, ... when an
earlier recovery's is there already). Files that are intact are left as they are. Finally
``metadata.yaml`` is rebuilt from the files' contents, keeping the ``custom_data`` of the one
it replaces where that is readable. A write that fails (a full disk) removes its partial file
and is reported in one line; the damaged file is then left as it was.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from pathlib import Path

from mcap.reader import SeekingReader
from mcap.records import Channel, Chunk, Message, Metadata, Schema
from mcap.stream_reader import StreamReader, breakup_chunk
from mcap.writer import LIBRARY_IDENTIFIER, MCAP0_MAGIC, CompressionType
from mcap.writer import Writer as McapWriter

from tipover_predictor.bags import metadata as md
from tipover_predictor.bags.errors import BagError
from tipover_predictor.bags.mcap_file import DAMAGE, Loss, McapFile
from tipover_predictor.bags.reader import bag_files, read_metadata

log = logging.getLogger(__name__)


@dataclass
class FileReport:
    """What recovery did to one file.

    Attributes:
        path: the file.
        rebuilt: it was damaged and has been rewritten (else it was intact).
        messages: messages it holds now.
        corrupt_chunks: chunks skipped because they failed a check (CRC, compression, ...).
        lost_messages: messages of those chunks, where their index tells (else 0).
        lost_bytes: bytes at the end that did not form a complete record.
        end_ns: log time of its last message [ns] (0 if none).
        backup: where the damaged original went (``None`` if intact).
    """

    path: Path
    rebuilt: bool
    messages: int = 0
    corrupt_chunks: int = 0
    lost_messages: int = 0
    lost_bytes: int = 0
    end_ns: int = 0
    backup: Path | None = None


def _backup_path(f: Path) -> Path:
    """``<name>.mcap.damaged``, or the first free ``.damaged.N`` (an earlier recovery's)."""
    path, n = f.with_suffix(".mcap.damaged"), 0
    while path.exists():
        n += 1
        path = f.with_suffix(f".mcap.damaged.{n}")
    return path


def _custom_data(bag_dir: Path) -> dict[str, str]:
    """The ``custom_data`` of the bag's ``metadata.yaml``, if it has a readable one."""
    try:
        data = read_metadata(bag_dir / "metadata.yaml").get("custom_data")
    except BagError:
        return {}
    return {str(k): str(v) for k, v in data.items()} if isinstance(data, dict) else {}


@dataclass
class _Channels:
    """Channels of one file: their topics, types and metadata; ids in the new file."""

    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    new_schema: dict[int, int] = field(default_factory=dict)
    new_channel: dict[int, int] = field(default_factory=dict)


def _chunk_losses(path: Path) -> list[Loss] | None:
    """The damaged chunks of a file with a valid summary ([] when intact); None: no summary."""
    try:
        f = McapFile(path)
    except BagError:
        return None
    try:
        for n, ci in enumerate(f.summary.chunk_indexes):
            f.chunk(n, ci)
        f.reconcile()
        return list(f.losses.values())
    finally:
        f.stream.close()


def _rebuild_from_summary(
    src: Path, dst: Path
) -> tuple[FileReport, dict[str, md.TopicStats], md.FileStats]:
    """Copy the good chunks of ``src``, whose summary is intact, into ``dst``."""
    report = FileReport(src, rebuilt=True)
    topics: dict[str, md.TopicStats] = {}
    stats = md.FileStats(dst.name)
    f = McapFile(src)
    try:
        ch = _Channels(dict(f.summary.schemas), dict(f.summary.channels))
        with dst.open("xb") as fout:
            out = McapWriter(fout, compression=CompressionType.ZSTD)
            out.start(profile="ros2", library=f"tipover recover; {LIBRARY_IDENTIFIER}")
            indexes = enumerate(f.summary.chunk_indexes)
            order = sorted(indexes, key=lambda c: c[1].chunk_start_offset)
            for n, ci in order:
                for m in f.chunk(n, ci):
                    _copy_message(m, ch, out, topics, stats)
            try:
                for record in f.reader.iter_metadata():
                    if record.name != "rosbag2":
                        out.add_metadata(record.name, record.metadata)
            except DAMAGE as err:  # outside the chunks, so no CRC tells before reading it
                log.warning("%s: dropping the metadata records from a damaged one on (%s)",
                            src, err)  # fmt: skip
            info = md.bag_metadata(list(topics.values()), [stats])
            out.add_metadata("rosbag2", {"serialized_metadata": md.dump_metadata(info)})
            out.finish()
        chunk_losses = [loss for loss in f.losses.values() if loss.where != "summary"]
        report.corrupt_chunks = len(chunk_losses)
        report.lost_messages = sum(loss.messages or 0 for loss in chunk_losses)
    finally:
        f.stream.close()
    report.messages, report.end_ns = stats.count, stats.end_ns
    return report, topics, stats


def _rebuild(src: Path, dst: Path) -> tuple[FileReport, dict[str, md.TopicStats], md.FileStats]:
    """Copy what is readable of ``src`` into a new, indexed MCAP file ``dst``."""
    report = FileReport(src, rebuilt=True)
    topics: dict[str, md.TopicStats] = {}
    stats = md.FileStats(dst.name)
    ch = _Channels()
    good_end = 0
    with src.open("rb") as fin, dst.open("xb") as fout:
        out = McapWriter(fout, compression=CompressionType.ZSTD)
        out.start(profile="ros2", library=f"tipover recover; {LIBRARY_IDENTIFIER}")

        def take(record: object) -> None:
            if isinstance(record, Schema):
                ch.schemas[record.id] = record
            elif isinstance(record, Channel):
                ch.channels[record.id] = record
            elif isinstance(record, Message):
                _copy_message(record, ch, out, topics, stats)

        size = src.stat().st_size  # no record is longer than the file: a damaged length is
        records = StreamReader(fin, emit_chunks=True, record_size_limit=size).records
        while True:
            try:
                record = next(records)
            except StopIteration:
                break
            except DAMAGE:
                break  # an incomplete record: the end of what was written
            good_end = fin.tell()
            if isinstance(record, Chunk):
                try:
                    inner = breakup_chunk(record, validate_crc=True)
                except DAMAGE as err:
                    report.corrupt_chunks += 1
                    log.warning(
                        "%s: skipping a corrupt chunk ending at byte %d (%s)", src, good_end, err
                    )
                    continue
                for r in inner:
                    take(r)
            elif isinstance(record, Metadata) and record.name != "rosbag2":
                out.add_metadata(record.name, record.metadata)
            else:
                take(record)
        report.lost_bytes = max(0, src.stat().st_size - good_end)
        topic_list = list(topics.values())
        info = md.bag_metadata(topic_list, [stats])
        out.add_metadata("rosbag2", {"serialized_metadata": md.dump_metadata(info)})
        out.finish()
    report.messages, report.end_ns = stats.count, stats.end_ns
    return report, topics, stats


def _copy_message(
    m: Message,
    ch: _Channels,
    out: McapWriter,
    topics: dict[str, md.TopicStats],
    stats: md.FileStats,
) -> None:
    channel = ch.channels.get(m.channel_id)
    if channel is None:
        return  # a message of a channel whose record was lost cannot be interpreted
    if m.channel_id not in ch.new_channel:
        schema = ch.schemas.get(channel.schema_id)
        sid = 0
        if schema is not None:
            sid = ch.new_schema.get(schema.id) or out.register_schema(
                schema.name, schema.encoding, schema.data
            )
            ch.new_schema[schema.id] = sid
        ch.new_channel[m.channel_id] = out.register_channel(
            channel.topic, channel.message_encoding, sid, dict(channel.metadata)
        )
        topics[channel.topic] = md.TopicStats(
            channel.topic,
            schema.name if schema else "",
            channel.metadata.get("topic_type_hash", ""),
            md.parse_qos_yaml(channel.metadata.get("offered_qos_profiles", "")),
        )
    out.add_message(ch.new_channel[m.channel_id], m.log_time, m.data, m.publish_time, m.sequence)
    topics[channel.topic].count += 1
    stats.add(m.log_time)


def _scan_intact(path: Path) -> tuple[dict[str, md.TopicStats], md.FileStats]:
    """Topics and statistics of an intact file, from its summary."""
    with path.open("rb") as f:
        summary = SeekingReader(f).get_summary()
    assert summary is not None
    st = summary.statistics
    counts = st.channel_message_counts if st else {}
    topics: dict[str, md.TopicStats] = {}
    for cid, c in summary.channels.items():
        schema = summary.schemas.get(c.schema_id)
        t = topics.setdefault(
            c.topic,
            md.TopicStats(
                c.topic,
                schema.name if schema else "",
                c.metadata.get("topic_type_hash", ""),
                md.parse_qos_yaml(c.metadata.get("offered_qos_profiles", "")),
            ),
        )
        t.count += counts.get(cid, 0)
    stats = md.FileStats(path.name)
    if st and st.message_count:
        stats.start_ns, stats.end_ns, stats.count = (
            st.message_start_time,
            st.message_end_time,
            st.message_count,
        )
    return topics, stats


def recover(bag: str | Path) -> list[FileReport]:
    """Rebuild the damaged files of ``bag`` (a directory, or one of its .mcap files).

    Returns:
        One report per file, in recording order.

    Raises:
        BagError: not a bag, or a file holds no MCAP data at all.
    """
    path = Path(bag)
    if path.is_file() and path.suffix != ".mcap":
        raise BagError(path, "is neither a bag directory nor an .mcap file")
    bag_dir = path.parent if path.is_file() else path
    try:
        files = bag_files(bag_dir)
    except BagError as err:  # a metadata.yaml that is damaged too: rebuilt from the files
        files = sorted(bag_dir.glob("*.mcap"))
        if not files or err.path != bag_dir / "metadata.yaml":
            raise
        log.warning("%s; rebuilding it from the .mcap files", err)
    custom = _custom_data(bag_dir)
    reports: list[FileReport] = []
    all_topics: dict[str, md.TopicStats] = {}
    all_files: list[md.FileStats] = []
    for f in files:
        losses = _chunk_losses(f)
        if losses == []:
            topics, stats = _scan_intact(f)
            reports.append(FileReport(f, rebuilt=False, messages=stats.count, end_ns=stats.end_ns))
        else:
            with f.open("rb") as fin:
                if fin.read(len(MCAP0_MAGIC)) != MCAP0_MAGIC:
                    raise BagError(f, "is not an MCAP file (no MCAP magic at its start)")
            tmp = f.with_suffix(".mcap.recovering")
            tmp.unlink(missing_ok=True)
            try:
                report, topics, stats = (_rebuild(f, tmp) if losses is None
                                         else _rebuild_from_summary(f, tmp))  # fmt: skip
            except OSError as err:
                tmp.unlink(missing_ok=True)
                why = f"cannot write its recovered copy {tmp.name} ({err.strerror or err})"
                raise BagError(f, f"{why}; the file is unchanged") from None
            report.backup = _backup_path(f)
            f.replace(report.backup)
            tmp.replace(f)
            stats.path = f.name
            reports.append(report)
        for name, t in topics.items():
            known = all_topics.setdefault(
                name, md.TopicStats(name, t.msgtype, t.type_hash, t.offered_qos)
            )
            known.count += t.count
        all_files.append(stats)
    try:
        md.write_metadata(bag_dir, md.bag_metadata(list(all_topics.values()), all_files, custom))
    except OSError as err:
        raise BagError(bag_dir / "metadata.yaml", f"cannot be written ({err.strerror or err}); "
                       "run `tipover recover` again once it can") from None  # fmt: skip
    return reports
