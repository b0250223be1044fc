"""One MCAP storage file of a bag, with every chunk checked as it is read.

:class:`McapFile` opens a file (magic, footer, the summary's CRC) and reads its chunks one by
one: each chunk record's opcode and length against the chunk index, its times, sizes and
compression against the index, a decompression capped at the stated size, its CRC, every record
inside it (opcode, length within the chunk, channel and log time of each message) and its
messages per channel against its message index. A chunk that fails becomes a :class:`Loss`
("chunk N at byte B: <why>; its K messages on … are lost"), logged once and kept in
:attr:`McapFile.losses`; the other chunks are read on. The bag as a whole (its metadata, its
type store, several files in order) is :class:`tipover_predictor.bags.reader.BagReader`;
``recover`` rebuilds a file from what this module can still read. It is one module of about
400 lines because its checks are one walk over one file's records: splitting the walk from the
checks would pass the file's layout between modules.
"""

from __future__ import annotations

import heapq
import logging
import struct
import zlib
from collections import Counter
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import BinaryIO

import zstandard
from mcap.exceptions import McapError
from mcap.opcode import Opcode
from mcap.reader import SeekingReader
from mcap.records import Channel, ChunkIndex, Message, Schema
from mcap.summary import Summary
from mcap.writer import MCAP0_MAGIC

from tipover_predictor.bags.errors import BagError

log = logging.getLogger(__name__)

DAMAGE = (McapError, zstandard.ZstdError, struct.error, ValueError, EOFError, OSError)
"""What mcap, zstandard and ``struct`` raise on damaged bytes."""


class ChunkError(Exception):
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


def brief(err: BaseException) -> str:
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
    raise ChunkError(f"unknown compression {compression!r}")


class McapFile:
    """One MCAP storage file of a bag, checked chunk by chunk as it is read.

    Opening checks the magic, the footer and the summary's CRC; each chunk is checked when
    read (see the module docstring); a damaged chunk is kept in :attr:`losses`.

    Raises:
        BagError: on opening, a file that is no MCAP file or has no usable summary.
    """

    def __init__(self, path: Path) -> None:
        """Open ``path`` and check its footer and summary (see the class docstring)."""
        self.path = path
        self.stream: BinaryIO = path.open("rb")
        try:
            self.summary: Summary = self._open()
        except BagError:
            self.stream.close()
            raise
        except DAMAGE:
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
            the errors of ``DAMAGE``: the end of the file is no MCAP footer.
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
            ChunkError: why the chunk cannot be trusted.
        """
        begin, length = ci.chunk_start_offset, ci.chunk_length
        head = _RECORD_HEAD.size + _CHUNK_HEAD.size + 8
        if length < head or not len(MCAP0_MAGIC) <= begin <= self.data_end - length:
            raise ChunkError(f"its index gives {length} bytes, which do not fit the data section")
        self.stream.seek(begin)
        raw = self.stream.read(length)
        opcode, size = _RECORD_HEAD.unpack_from(raw)
        if opcode != Opcode.CHUNK:
            raise ChunkError(f"there is no chunk record there (opcode 0x{opcode:02x})")
        if size != length - _RECORD_HEAD.size:
            raise ChunkError(f"its record is {size} bytes long where its index says {length - 9}")
        start, end, usize, crc, clen = _CHUNK_HEAD.unpack_from(raw, _RECORD_HEAD.size)
        pos = _RECORD_HEAD.size + _CHUNK_HEAD.size
        if pos + clen + 8 > length:
            raise ChunkError("its compression name runs past its end")
        compression = raw[pos : pos + clen].decode("utf-8", "replace")
        (rlen,) = struct.unpack_from("<Q", raw, pos + clen)
        pos += clen + 8
        if pos + rlen != length:
            raise ChunkError(f"its records are {rlen} bytes where {length - pos} remain")
        expected = (ci.message_start_time, ci.message_end_time, ci.uncompressed_size,
                    ci.compression, ci.compressed_size)  # fmt: skip
        if (start, end, usize, compression, rlen) != expected:
            raise ChunkError("its times, sizes or compression differ from its index")
        try:
            records = _decompress(compression, raw[pos:], usize)
        except (zstandard.ZstdError, RuntimeError, ValueError) as err:
            raise ChunkError(f"its {compression} data do not decompress ({err})") from None
        if len(records) != usize:
            raise ChunkError(f"it decompresses to {len(records)} bytes, not {usize}")
        if crc and zlib.crc32(records) != crc:
            raise ChunkError("its CRC does not match its records")
        return self._records(records, start, end, ci)

    def _records(self, records: bytes, start: int, end: int, ci: ChunkIndex) -> list[Message]:
        channels = self.summary.channels
        messages: list[Message] = []
        pos, n = 0, len(records)
        while pos < n:
            if n - pos < _RECORD_HEAD.size:
                raise ChunkError(f"a record is cut off at byte {pos} of its {n}")
            opcode, length = _RECORD_HEAD.unpack_from(records, pos)
            body, after = pos + _RECORD_HEAD.size, pos + _RECORD_HEAD.size + length
            if after > n:
                raise ChunkError(f"a record at byte {pos} of its {n} claims {length} bytes")
            if opcode == Opcode.MESSAGE:
                if length < _MESSAGE_HEAD.size:
                    raise ChunkError(f"a message record at byte {pos} is too short")
                cid, seq, log_ns, pub_ns = _MESSAGE_HEAD.unpack_from(records, body)
                indexed = cid in ci.message_index_offsets or not ci.message_index_offsets
                if cid not in channels or not indexed:
                    raise ChunkError(f"it holds a message of channel {cid}, not in its index")
                if not start <= log_ns <= end:
                    raise ChunkError(f"it holds a message logged at {log_ns} ns, outside its span")
                data = records[body + _MESSAGE_HEAD.size : after]
                messages.append(Message(cid, log_ns, data, pub_ns, seq))
            elif opcode not in _IN_CHUNK:
                raise ChunkError(f"it holds a record of opcode 0x{opcode:02x}, not of a chunk")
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
                raise ChunkError(
                    f"it holds {counts[wrong[0]]} messages of channel {wrong[0]} where its "
                    f"message index lists {index.get(wrong[0], 0)}"
                )
        except (ChunkError, struct.error) as err:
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
            the errors of ``DAMAGE`` for a damaged file without chunk indexes.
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
