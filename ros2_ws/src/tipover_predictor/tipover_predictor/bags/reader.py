"""Reading rosbag2 MCAP bags (ours or anyone's) with clear errors for damaged input.

:class:`BagReader` opens a bag directory (``metadata.yaml`` and its ``.mcap`` files), a
directory of ``.mcap`` files without metadata, or one ``.mcap`` file. It builds a type store
from the schemas stored in the files, so it needs no installed message packages. A topic whose
schema is missing, not ``ros2msg``/``ros2idl``, unparsable or inconsistent with its recorded
type hash is listed in :attr:`BagReader.undecodable` with the reason; its raw messages can
still be iterated. Damage to a file as a whole (no MCAP magic, a truncated file without
summary, a summary whose CRC is wrong) raises :class:`BagError` naming the file and what is
wrong. Each chunk is checked as it is read: its record's opcode and length against the chunk
index, its times, sizes and compression against the index, its CRC, every record inside it
(opcode, length within the chunk, channel and log time of each message) and its messages per
channel against its message index. A chunk that fails becomes a :class:`Loss` ("chunk N at
byte B: <why>; its K messages on … are lost"), logged once and kept in
:attr:`BagReader.losses`; the other chunks are read on.
"""

from __future__ import annotations

import heapq
import logging
import struct
import zlib
from collections import Counter
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import Any, BinaryIO

import yaml
import zstandard
from mcap.exceptions import McapError
from mcap.opcode import Opcode
from mcap.reader import SeekingReader
from mcap.records import Channel, ChunkIndex, Message, Schema
from mcap.summary import Summary
from mcap.writer import MCAP0_MAGIC
from rosbags.serde import SerdeError
from rosbags.typesys import Stores, get_types_from_idl, get_types_from_msg, get_typestore
from rosbags.typesys.base import TypesysError

from tipover_core import yaml_io
from tipover_predictor.bags import metadata as md
from tipover_predictor.bags.errors import BagError

log = logging.getLogger(__name__)

_DAMAGE = (McapError, zstandard.ZstdError, struct.error, ValueError, EOFError, OSError)
_IDL_SEPARATOR = "=" * 80 + "\n"
# what rosbags' parsers raise on a schema text that is damaged or crafted
_SCHEMA_ERRORS = (TypesysError, UnicodeDecodeError, ValueError, KeyError, IndexError,
                  TypeError, RecursionError)  # fmt: skip


@dataclass(frozen=True)
class BagMessage:
    """One recorded message: its topic and type, log and publish times [ns] and CDR bytes."""

    topic: str
    msgtype: str
    log_ns: int
    publish_ns: int
    data: bytes


def bag_files(path: Path) -> list[Path]:
    """The storage files of the bag at ``path``, in recording order.

    Raises:
        BagError: missing path, not a bag, a file listed in metadata.yaml is missing, or a
            storage other than MCAP.
    """
    if not path.exists():
        raise BagError(path, "does not exist")
    if path.is_file():
        return [path]
    meta = path / "metadata.yaml"
    if not meta.is_file():
        files = sorted(path.glob("*.mcap"))
        if not files:
            raise BagError(path, "is not a bag: no metadata.yaml and no .mcap file")
        return files
    info = read_metadata(meta)
    storage, names = info.get("storage_identifier", ""), info["relative_file_paths"]
    if storage != "mcap":
        raise BagError(path, f"storage {storage!r} is not supported (only mcap)")
    files = [path / Path(n).name for n in names]
    for f in files:
        if not f.is_file():
            raise BagError(path, f"metadata.yaml lists {f.name}, which is missing")
    return files


def _types_of(schema: Schema) -> dict[str, Any]:
    text = schema.data.decode()
    if schema.encoding == "ros2msg":
        return get_types_from_msg(text, schema.name)
    if schema.encoding == "ros2idl":
        types: dict[str, Any] = {}
        parts = text.split(_IDL_SEPARATOR)[1:] if text.startswith(_IDL_SEPARATOR) else [text]
        for part in parts:
            types.update(
                get_types_from_idl(part.split("\n", 1)[1] if part.startswith("IDL:") else part)
            )
        return types
    raise TypesysError(f"schema encoding {schema.encoding!r} is neither ros2msg nor ros2idl")


_METADATA_MAX_BYTES = 64 << 20  # far above any real bag's (a few kB per topic and file)


def _refuse_aliases(meta: Path, text: str) -> None:
    """Refuse YAML aliases: rosbag2 writes none, and a YAML bomb is made of them.

    Raises:
        BagError: an alias; ``yaml.YAMLError``: not YAML.
    """
    for event in yaml.parse(text, Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader)):
        if isinstance(event, yaml.AliasEvent):
            line = event.start_mark.line + 1
            raise BagError(meta, f"is not a rosbag2 metadata file (a YAML alias at line {line})")


def read_metadata(meta: Path) -> dict[str, Any]:
    """The ``rosbag2_bagfile_information`` mapping of a ``metadata.yaml``, its types checked.

    Raises:
        BagError: unreadable, not UTF-8, not YAML, holding YAML aliases, without that mapping,
            or a field of the wrong type (see :func:`metadata.check_info`).
    """
    try:
        if meta.stat().st_size > _METADATA_MAX_BYTES:
            raise BagError(meta, f"is not a rosbag2 metadata file (over {_METADATA_MAX_BYTES} "
                                 "bytes)")  # fmt: skip
        text = meta.read_text(encoding="utf-8")
        _refuse_aliases(meta, text)
        data = yaml_io.safe_load(text)
    except OSError as err:
        raise BagError(meta, f"cannot be read ({err.strerror})") from None
    except UnicodeDecodeError as err:
        raise BagError(meta, f"is not a rosbag2 metadata file (not UTF-8 text at byte "
                             f"{err.start})") from None  # fmt: skip
    except yaml.YAMLError as err:
        cause = f"is not a rosbag2 metadata file (not YAML: {yaml_io.describe(err)})"
        raise BagError(meta, cause) from None
    info = data.get("rosbag2_bagfile_information") if isinstance(data, dict) else None
    if not isinstance(info, dict):
        raise BagError(meta, "is not a rosbag2 metadata file (no rosbag2_bagfile_information)")
    why = md.check_info(info)
    if why is not None:
        raise BagError(meta, f"is not a rosbag2 metadata file ({why})")
    return info


class _ChunkError(Exception):
    """Why one chunk cannot be used (caught inside this module, turned into a :class:`Loss`)."""


@dataclass(frozen=True)
class Loss:
    """Messages a damaged bag file no longer gives: a damaged chunk, or counts that disagree.

    Attributes:
        file: the storage file.
        where: ``"chunk N at byte B"`` (N counts from 0 in file order), or ``"summary"``.
        reason: what is wrong, in words.
        counts: messages lost per topic; None when the number is unknown.
        topics: the topics concerned.
    """

    file: Path
    where: str
    reason: str
    counts: dict[str, int] | None
    topics: tuple[str, ...]

    @property
    def messages(self) -> int | None:
        """Number of messages lost (None: unknown)."""
        return None if self.counts is None else sum(self.counts.values())

    def __str__(self) -> str:
        """``"<file>: chunk N at byte B: <why>; its K messages on topics … are lost"``."""
        on = ", ".join(self.topics) or "no known topic"
        n = self.messages
        what = f"its {n} messages on {on}" if n is not None else f"its messages on {on}"
        what += " (number unknown)" if n is None else ""
        if self.where == "summary":
            return f"{self.file}: {self.reason}" + (f"; {n} are lost" if n else "")
        return f"{self.file}: {self.where}: {self.reason}; {what} are lost"


def _brief(err: BaseException) -> str:
    """A parser's error in one line of at most ~200 characters (rosbags quotes whole texts)."""
    text = " ".join(f"{type(err).__name__}: {err}".split())
    return text if len(text) <= 200 else text[:197] + "..."


_warned: set[str] = set()


def _warn(loss: Loss) -> None:
    """Log a loss once per process (``info`` and ``evaluate`` read a bag more than once)."""
    text = str(loss)
    if text not in _warned:
        _warned.add(text)
        log.warning("%s", text)


class _Bounded:
    """A file that refuses reads past its end.

    mcap's records read whatever length their fields give; a damaged length would ask for
    gigabytes (``MemoryError``) before finding the end of the file.
    """

    def __init__(self, stream: BinaryIO, size: int) -> None:
        self._stream = stream
        self._size = size

    def read(self, n: int = -1) -> bytes:
        left = self._size - self._stream.tell()
        if n > left:
            raise EOFError(f"a record asks for {n} bytes, {left} are left in the file")
        return self._stream.read(n)

    def seek(self, offset: int, whence: int = 0) -> int:
        return self._stream.seek(offset, whence)

    def tell(self) -> int:
        return self._stream.tell()

    def seekable(self) -> bool:
        return True


_FOOTER = struct.Struct("<BQQQI")  # opcode, length, summary start, summary offset start, CRC
_CHUNK_HEAD = struct.Struct("<QQQII")  # start, end, uncompressed size, CRC, compression length
_MESSAGE_HEAD = struct.Struct("<HIQQ")  # channel, sequence, log time, publish time
_RECORD_HEAD = struct.Struct("<BQ")  # opcode, length
_IN_CHUNK = (Opcode.SCHEMA, Opcode.CHANNEL)


def _decompress(compression: str, data: bytes, size: int) -> bytes:
    if compression == "":
        return data
    if compression == "zstd":
        return zstandard.ZstdDecompressor().decompress(data, max_output_size=size)
    if compression == "lz4":
        import lz4.frame  # optional, as in mcap

        return lz4.frame.decompress(data)
    raise _ChunkError(f"unknown compression {compression!r}")


class _File:
    def __init__(self, path: Path) -> None:
        self.path = path
        self.stream: BinaryIO = path.open("rb")
        try:
            self.summary: Summary = self._open()
        except BagError:
            self.stream.close()
            raise
        except _DAMAGE:
            self.stream.close()
            raise BagError(
                path,
                "is truncated or damaged: no valid MCAP footer and summary "
                "(recording interrupted?); `tipover recover` rebuilds it",
            ) from None
        self.losses: dict[object, Loss] = {}
        self._read: dict[int, Counter[int]] = {}  # messages per channel of each chunk read

    def _open(self) -> Summary:
        """Check the magic, the footer and the summary's CRC; the summary.

        Raises:
            BagError: no MCAP file, no summary, or a summary whose CRC is wrong.
            the errors of ``_DAMAGE``: the end of the file is no MCAP footer.
        """
        size = self.path.stat().st_size
        if size == 0:
            raise BagError(self.path, "is empty (0 bytes), not an MCAP file")
        if self.stream.read(len(MCAP0_MAGIC)) != MCAP0_MAGIC:
            raise BagError(self.path, "is not an MCAP file (no MCAP magic at its start)")
        tail = _FOOTER.size + len(MCAP0_MAGIC)
        if size < len(MCAP0_MAGIC) + tail:
            raise EOFError("shorter than a header and a footer")
        self.stream.seek(size - tail)
        opcode, length, start, _, crc = _FOOTER.unpack(self.stream.read(_FOOTER.size))
        if self.stream.read() != MCAP0_MAGIC or opcode != Opcode.FOOTER or length != 20:
            raise EOFError("no footer")
        if start == 0:
            raise BagError(
                self.path,
                "has no summary section (unfinished recording?); `tipover recover` rebuilds it",
            )
        if not len(MCAP0_MAGIC) <= start <= size - tail:
            raise EOFError("summary start outside the file")
        self.data_end = start  # chunks lie before the summary
        if crc:
            self.stream.seek(start)
            covered = self.stream.read(size - tail - start + _FOOTER.size - 4)
            if zlib.crc32(covered) != crc:
                raise BagError(
                    self.path,
                    f"its summary section (byte {start} on) is damaged (CRC mismatch); "
                    "`tipover recover` rebuilds it",
                )
        self.stream.seek(0)
        bounded = _Bounded(self.stream, size)
        reader = SeekingReader(bounded, validate_crcs=True, record_size_limit=size)  # type: ignore[arg-type]
        summary = reader.get_summary()
        if summary is None:
            raise EOFError("no summary")
        self.reader = reader
        return summary

    # ------------------------------------------------------------------ chunks
    def _topics_of(self, ci: ChunkIndex) -> tuple[str, ...]:
        chans = self.summary.channels
        return tuple(sorted({chans[c].topic for c in ci.message_index_offsets if c in chans}))

    def _index_counts(self, ci: ChunkIndex) -> dict[int, int] | None:
        """Messages per channel of a chunk by its message index records (None: unreadable)."""
        offsets = ci.message_index_offsets
        if not offsets:
            return None
        first = min(offsets.values())
        if first < ci.chunk_start_offset + ci.chunk_length or first + ci.message_index_length > (
            self.data_end
        ):
            return None
        self.stream.seek(first)
        raw = self.stream.read(ci.message_index_length)
        counts: dict[int, int] = {}
        pos = 0
        while pos + _RECORD_HEAD.size + 6 <= len(raw):
            opcode, length = _RECORD_HEAD.unpack_from(raw, pos)
            channel, size = struct.unpack_from("<HI", raw, pos + _RECORD_HEAD.size)
            if opcode != Opcode.MESSAGE_INDEX or size % 16 or size + 6 != length:
                return None
            counts[channel] = size // 16
            pos += _RECORD_HEAD.size + length
        return counts if pos == len(raw) and counts.keys() == offsets.keys() else None

    def _chunk_messages(self, ci: ChunkIndex) -> list[Message]:
        """The messages of one chunk, checked against its index, the summary and its CRC.

        Raises:
            _ChunkError: why the chunk cannot be trusted.
        """
        begin, length = ci.chunk_start_offset, ci.chunk_length
        head = _RECORD_HEAD.size + _CHUNK_HEAD.size + 8
        if length < head or not len(MCAP0_MAGIC) <= begin <= self.data_end - length:
            raise _ChunkError(f"its index gives {length} bytes, which do not fit the data section")
        self.stream.seek(begin)
        raw = self.stream.read(length)
        opcode, size = _RECORD_HEAD.unpack_from(raw)
        if opcode != Opcode.CHUNK:
            raise _ChunkError(f"there is no chunk record there (opcode 0x{opcode:02x})")
        if size != length - _RECORD_HEAD.size:
            raise _ChunkError(f"its record is {size} bytes long where its index says {length - 9}")
        start, end, usize, crc, clen = _CHUNK_HEAD.unpack_from(raw, _RECORD_HEAD.size)
        pos = _RECORD_HEAD.size + _CHUNK_HEAD.size
        if pos + clen + 8 > length:
            raise _ChunkError("its compression name runs past its end")
        compression = raw[pos : pos + clen].decode("utf-8", "replace")
        (rlen,) = struct.unpack_from("<Q", raw, pos + clen)
        pos += clen + 8
        if pos + rlen != length:
            raise _ChunkError(f"its records are {rlen} bytes where {length - pos} remain")
        expected = (ci.message_start_time, ci.message_end_time, ci.uncompressed_size,
                    ci.compression, ci.compressed_size)  # fmt: skip
        if (start, end, usize, compression, rlen) != expected:
            raise _ChunkError("its times, sizes or compression differ from its index")
        try:
            records = _decompress(compression, raw[pos:], usize)
        except (zstandard.ZstdError, RuntimeError, ValueError) as err:
            raise _ChunkError(f"its {compression} data do not decompress ({err})") from None
        if len(records) != usize:
            raise _ChunkError(f"it decompresses to {len(records)} bytes, not {usize}")
        if crc and zlib.crc32(records) != crc:
            raise _ChunkError("its CRC does not match its records")
        return self._records(records, start, end, ci)

    def _records(self, records: bytes, start: int, end: int, ci: ChunkIndex) -> list[Message]:
        channels = self.summary.channels
        messages: list[Message] = []
        pos, n = 0, len(records)
        while pos < n:
            if n - pos < _RECORD_HEAD.size:
                raise _ChunkError(f"a record is cut off at byte {pos} of its {n}")
            opcode, length = _RECORD_HEAD.unpack_from(records, pos)
            body, after = pos + _RECORD_HEAD.size, pos + _RECORD_HEAD.size + length
            if after > n:
                raise _ChunkError(f"a record at byte {pos} of its {n} claims {length} bytes")
            if opcode == Opcode.MESSAGE:
                if length < _MESSAGE_HEAD.size:
                    raise _ChunkError(f"a message record at byte {pos} is too short")
                cid, seq, log_ns, pub_ns = _MESSAGE_HEAD.unpack_from(records, body)
                indexed = cid in ci.message_index_offsets or not ci.message_index_offsets
                if cid not in channels or not indexed:
                    raise _ChunkError(f"it holds a message of channel {cid}, not in its index")
                if not start <= log_ns <= end:
                    raise _ChunkError(f"it holds a message logged at {log_ns} ns, outside its span")
                data = records[body + _MESSAGE_HEAD.size : after]
                messages.append(Message(cid, log_ns, data, pub_ns, seq))
            elif opcode not in _IN_CHUNK:
                raise _ChunkError(f"it holds a record of opcode 0x{opcode:02x}, not of a chunk")
            pos = after
        return messages

    def chunk(self, n: int, ci: ChunkIndex) -> list[Message]:
        """The messages of chunk ``n``; none for a damaged chunk, which becomes a :class:`Loss`."""
        try:
            messages = self._chunk_messages(ci)
            counts = Counter(m.channel_id for m in messages)
            index = self._index_counts(ci) or {}
            wrong = sorted(c for c in {*counts, *index} if index and index.get(c) != counts[c])
            if wrong:
                raise _ChunkError(
                    f"it holds {counts[wrong[0]]} messages of channel {wrong[0]} where its "
                    f"message index lists {index.get(wrong[0], 0)}"
                )
        except (_ChunkError, struct.error) as err:
            if ci.chunk_start_offset not in self.losses:
                index = self._index_counts(ci)
                chans = self.summary.channels
                counts_by_topic = None if index is None else dict(
                    Counter({chans[c].topic: k for c, k in index.items() if c in chans})
                )  # fmt: skip
                loss = Loss(self.path, f"chunk {n} at byte {ci.chunk_start_offset}",
                            str(err) or "it is cut off", counts_by_topic,
                            self._topics_of(ci))  # fmt: skip
                self.losses[ci.chunk_start_offset] = loss
                _warn(loss)
            self._read[n] = Counter()
            return []
        self._read[n] = counts
        return messages

    def reconcile(self) -> None:
        """Compare the messages read with the summary's counts, for channels fully read.

        A difference that no damaged chunk explains (a chunk left out of the index, a count
        that was changed) becomes a :class:`Loss` of the ``summary``.
        """
        s = self.summary
        if not s.statistics or not s.chunk_indexes:
            return
        got: Counter[int] = Counter()
        for counts in self._read.values():
            got.update(counts)
        lost: Counter[int] = Counter()
        for loss in self.losses.values():
            for topic, k in (loss.counts or {}).items():
                lost.update({c: k for c, ch in s.channels.items() if ch.topic == topic})
        for cid, expected in s.statistics.channel_message_counts.items():
            holders = [
                n
                for n, ci in enumerate(s.chunk_indexes)
                if not ci.message_index_offsets or cid in ci.message_index_offsets
            ]
            key = ("summary", cid)
            if key in self.losses or any(n not in self._read for n in holders):
                continue
            missing = expected - got[cid] - lost[cid]
            if missing and cid in s.channels:
                topic = s.channels[cid].topic
                why = (f"the summary counts {expected} messages on {topic}, its readable "
                       f"chunks hold {got[cid]}")  # fmt: skip
                if lost[cid]:
                    why += f" and its damaged ones {lost[cid]}"
                counts = {topic: missing} if missing > 0 else None
                loss = Loss(self.path, "summary", why, counts, (topic,))
                self.losses[key] = loss
                _warn(loss)

    def messages(
        self, topics: list[str] | None
    ) -> Iterator[tuple[Schema | None, Channel, Message]]:
        """The file's messages of ``topics`` (all if None) in log-time order, ties in file order.

        The order of mcap's ``iter_messages(log_time_order=True)``, by the same merge: chunks
        are opened in the order of their first log time and their messages queued until no
        unopened chunk can precede them. The queue here orders plain tuples, which Python
        compares in C, where mcap's compares wrapper objects in Python: reading the inputs of
        the example pick-and-place bag went from 85 to 68 ms. A file without chunk indexes is
        read by mcap itself. A damaged chunk gives no messages and becomes a :class:`Loss`.

        Raises:
            the errors of ``_DAMAGE`` for a damaged file without chunk indexes.
        """
        s = self.summary
        if not s.chunk_indexes:
            yield from self.reader.iter_messages(topics=topics, log_time_order=True)
            return
        ids = None if topics is None else {c for c, ch in s.channels.items() if ch.topic in topics}
        chunks = sorted(
            ((n, ci) for n, ci in enumerate(s.chunk_indexes)
             if ids is None or not ci.message_index_offsets
             or not ids.isdisjoint(ci.message_index_offsets)),
            key=lambda nc: (nc[1].message_start_time, nc[1].chunk_start_offset),
        )  # fmt: skip
        # entries (log time, chunk offset, index in the chunk, message); a chunk's own key is
        # (first log time, offset, -1), so a message that ties it goes first if it is earlier
        # in the file
        queue: list[tuple[int, int, int, Message]] = []
        for n, ci in chunks:
            key = (ci.message_start_time, ci.chunk_start_offset, -1)
            while queue and queue[0] < key:
                yield self._with_channel(heapq.heappop(queue)[3])
            for i, record in enumerate(self.chunk(n, ci)):
                if ids is None or record.channel_id in ids:
                    heapq.heappush(queue, (record.log_time, ci.chunk_start_offset, i, record))
        self.reconcile()
        while queue:
            yield self._with_channel(heapq.heappop(queue)[3])

    def _with_channel(self, m: Message) -> tuple[Schema | None, Channel, Message]:
        channel = self.summary.channels[m.channel_id]
        return self.summary.schemas.get(channel.schema_id), channel, m


class BagReader:
    """An open bag: its topics, time span, and messages in log-time order.

    Args:
        path: bag directory, directory of .mcap files, or one .mcap file.

    Raises:
        BagError: see :func:`bag_files`; a file is not MCAP or has no valid summary.
    """

    def __init__(self, path: str | Path) -> None:
        """Open every file of the bag and index its topics."""
        self.path = Path(path)
        self._files: list[_File] = []
        try:
            for f in bag_files(self.path):
                self._files.append(_File(f))
        except BagError:
            self.close()
            raise
        self.store = get_typestore(Stores.EMPTY)
        self.topics: dict[str, md.TopicStats] = {}
        self.undecodable: dict[str, str] = {}
        self.notes: list[str] = []
        self._index()
        self._compare_metadata()

    def _index(self) -> None:
        registered: set[int] = set()
        for f in self._files:
            s = f.summary
            counts = s.statistics.channel_message_counts if s.statistics else {}
            for cid, ch in s.channels.items():
                schema = s.schemas.get(ch.schema_id)
                msgtype = schema.name if schema is not None else "?"
                t = self.topics.get(ch.topic)
                if t is None:
                    t = md.TopicStats(
                        ch.topic,
                        msgtype,
                        ch.metadata.get("topic_type_hash", ""),
                        md.parse_qos_yaml(ch.metadata.get("offered_qos_profiles", "")),
                    )
                    self.topics[ch.topic] = t
                t.count += counts.get(cid, 0)
                reason = self._register(ch.message_encoding, schema, registered)
                if reason is None and t.type_hash:
                    try:
                        own = self.store.hash_rihs01(msgtype)
                    except _SCHEMA_ERRORS as err:  # the schema does not define its own name
                        reason = f"schema cannot be used ({_brief(err)})"
                    else:
                        if own != t.type_hash:
                            reason = f"type hash {t.type_hash} differs from its schema's"
                if reason is not None:
                    self.undecodable.setdefault(ch.topic, f"{msgtype}: {reason}")

    def _register(self, encoding: str, schema: Schema | None, done: set[int]) -> str | None:
        """Register a channel's schema; the reason it cannot be decoded, or None."""
        if encoding != "cdr":
            return f"message encoding {encoding!r} is not cdr"
        if schema is None or not schema.data:
            return "no schema (message definition) stored"
        key = hash((schema.name, schema.encoding, schema.data))
        if key in done:
            return None
        try:
            self.store.register(_types_of(schema))
        except _SCHEMA_ERRORS as err:
            return f"schema cannot be used ({_brief(err)})"
        done.add(key)
        return None

    def _compare_metadata(self) -> None:
        """Note where ``metadata.yaml``'s counts differ from the files' summaries."""
        meta = self.path / "metadata.yaml"
        if not meta.is_file():
            return
        info = read_metadata(meta)
        if info.get("message_count", self.message_count) != self.message_count:
            self.notes.append(
                f"{meta}: counts {info['message_count']} messages, the files' summaries "
                f"{self.message_count} (the files' counts are used)"
            )
        for entry in info.get("topics_with_message_count", ()):
            name = entry["topic_metadata"]["name"]
            count = entry.get("message_count", 0)
            known = self.topics.get(name)
            if known is not None and count != known.count:
                self.notes.append(
                    f"{meta}: counts {count} messages on {name}, the files' summaries {known.count}"
                )

    # ------------------------------------------------------------------ losses
    @property
    def losses(self) -> list[Loss]:
        """What damaged chunks (or counts that disagree) took away, as far as read so far.

        :meth:`messages` finds the damage in the chunks it reads; :meth:`check` reads them all.
        """
        return [loss for f in self._files for loss in f.losses.values()]

    @property
    def lost(self) -> Counter[str]:
        """Messages lost per topic, where the number is known (see :attr:`losses`)."""
        total: Counter[str] = Counter()
        for loss in self.losses:
            total.update(loss.counts or {})
        return total

    @property
    def lost_count(self) -> int | None:
        """Messages lost over all topics; None when some were lost but the number is unknown.

        After :meth:`check` the number is known unless a damaged chunk's channels are not
        counted in the summary's statistics: a chunk whose message index is damaged too is
        accounted for by the difference to those counts.
        """
        total = sum(self.lost.values())
        return None if self.losses and not total else total

    def check(self) -> list[Loss]:
        """Read and check every chunk of every file; the losses found (see :attr:`losses`).

        Raises:
            BagError: a file without chunk index is damaged.
        """
        for _ in self.messages():
            pass
        return self.losses

    # ------------------------------------------------------------------ summary
    @property
    def files(self) -> list[Path]:
        """The bag's storage files."""
        return [f.path for f in self._files]

    @property
    def message_count(self) -> int:
        """Number of messages in the bag."""
        return sum(t.count for t in self.topics.values())

    @property
    def start_ns(self) -> int:
        """Log time of the first message [ns] (0 for an empty bag)."""
        stats = [f.summary.statistics for f in self._files]
        return min((s.message_start_time for s in stats if s and s.message_count), default=0)

    @property
    def end_ns(self) -> int:
        """Log time of the last message [ns] (0 for an empty bag)."""
        stats = [f.summary.statistics for f in self._files]
        return max((s.message_end_time for s in stats if s and s.message_count), default=0)

    @property
    def chunk_count(self) -> int:
        """Number of MCAP chunks over all files."""
        return sum(len(f.summary.chunk_indexes) for f in self._files)

    # ------------------------------------------------------------------ messages
    def messages(self, topics: Iterable[str] | None = None) -> Iterator[BagMessage]:
        """Messages of ``topics`` (all if None) in log-time order (ties: file order).

        A damaged chunk is skipped: it is logged as a warning once and kept in :attr:`losses`
        with the messages it held.

        Raises:
            BagError: a file without chunk index is damaged (its records cannot be read).
        """
        wanted = None if topics is None else [t for t in topics if t in self.topics]
        if wanted == []:
            return
        for f in self._files:
            it = f.messages(wanted)
            while True:
                try:
                    schema, channel, m = next(it)
                except StopIteration:
                    break
                except _DAMAGE as err:
                    raise BagError(
                        f.path,
                        f"corrupt data ({type(err).__name__}: {err}); "
                        "`tipover recover` keeps the readable chunks",
                    ) from None
                msgtype = schema.name if schema is not None else "?"
                yield BagMessage(channel.topic, msgtype, m.log_time, m.publish_time, m.data)

    def decode(self, m: BagMessage) -> Any:
        """The rosbags object of a message (fields as in the .msg; arrays as numpy).

        Raises:
            BagError: the topic's type is undecodable or the bytes do not match it.
        """
        reason = self.undecodable.get(m.topic)
        if reason is not None:
            raise BagError(self.path, f"cannot decode {m.topic}: {reason}")
        try:
            return self.store.deserialize_cdr(m.data, m.msgtype)
        except (SerdeError, struct.error, ValueError, IndexError, UnicodeDecodeError) as err:
            raise BagError(
                self.path,
                f"message on {m.topic} at {m.log_ns} ns does not decode as {m.msgtype}: {err}",
            ) from None

    def close(self) -> None:
        """Close the files."""
        for f in self._files:
            f.stream.close()
        self._files = []

    def __enter__(self) -> BagReader:
        """Return the reader."""
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        """Close the files."""
        self.close()
