"""Reading rosbag2 MCAP bags (ours or anyone's) with clear errors for damaged input.

:class:`BagReader` opens a bag directory (``metadata.yaml`` and its ``.mcap`` files), a
directory of ``.mcap`` files without metadata, or one ``.mcap`` file. It builds a type store
from the schemas stored in the files, so it needs no installed message packages. A topic whose
schema is missing, not ``ros2msg``/``ros2idl``, unparsable or inconsistent with its recorded
type hash is listed in :attr:`BagReader.undecodable` with the reason; its raw messages can
still be iterated. Damage (no MCAP magic, a truncated file without summary, a corrupt chunk)
raises :class:`BagError` naming the file and what is wrong.
"""

from __future__ import annotations

import heapq
import struct
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import Any, BinaryIO

import yaml
import zstandard
from mcap.data_stream import ReadDataStream
from mcap.exceptions import McapError
from mcap.reader import SeekingReader
from mcap.records import Channel, Chunk, Message, Schema
from mcap.stream_reader import breakup_chunk
from mcap.summary import Summary
from mcap.writer import MCAP0_MAGIC
from rosbags.serde import SerdeError
from rosbags.typesys import Stores, get_types_from_idl, get_types_from_msg, get_typestore
from rosbags.typesys.base import TypesysError

from tipover_core import yaml_io
from tipover_predictor.bags import metadata as md
from tipover_predictor.bags.errors import BagError

_DAMAGE = (McapError, zstandard.ZstdError, struct.error, ValueError, EOFError, OSError)
_IDL_SEPARATOR = "=" * 80 + "\n"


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
    try:
        storage = info.get("storage_identifier", "")
        names = list(info["relative_file_paths"])
    except (AttributeError, KeyError, TypeError):
        raise BagError(meta, "is not a rosbag2 metadata file (no relative_file_paths)") from None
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


def read_metadata(meta: Path) -> dict[str, Any]:
    """The ``rosbag2_bagfile_information`` mapping of a ``metadata.yaml``.

    Raises:
        BagError: unreadable, not UTF-8, not YAML, or without that mapping.
    """
    try:
        data = yaml_io.safe_load(meta.read_text(encoding="utf-8"))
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
    return info


class _File:
    def __init__(self, path: Path) -> None:
        self.path = path
        self.stream: BinaryIO = path.open("rb")
        try:
            if path.stat().st_size == 0:
                raise BagError(path, "is empty (0 bytes), not an MCAP file")
            if self.stream.read(len(MCAP0_MAGIC)) != MCAP0_MAGIC:
                raise BagError(path, "is not an MCAP file (no MCAP magic at its start)")
            self.stream.seek(0)
            self.reader = SeekingReader(self.stream, validate_crcs=True)
            summary = self.reader.get_summary()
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
        if summary is None:
            self.stream.close()
            raise BagError(
                path,
                "has no summary section (unfinished recording?); `tipover recover` rebuilds it",
            )
        self.summary: Summary = summary

    def messages(
        self, topics: list[str] | None
    ) -> Iterator[tuple[Schema | None, Channel, Message]]:
        """The file's messages of ``topics`` (all if None) in log-time order, ties in file order.

        The order of mcap's ``iter_messages(log_time_order=True)``, by the same merge: chunks
        are opened in the order of their first log time and their messages queued until no
        unopened chunk can precede them. The queue here orders plain tuples, which Python
        compares in C, where mcap's compares wrapper objects in Python: reading the inputs of
        the example pick-and-place bag went from 85 to 68 ms. A file without chunk indexes is
        read by mcap itself.

        Raises:
            the errors of mcap and zstandard for a damaged chunk (see ``_DAMAGE``).
        """
        s = self.summary
        if not s.chunk_indexes:
            yield from self.reader.iter_messages(topics=topics, log_time_order=True)
            return
        ids = None if topics is None else {c for c, ch in s.channels.items() if ch.topic in topics}
        chunks = sorted(
            (ci for ci in s.chunk_indexes
             if ids is None or not ci.message_index_offsets
             or not ids.isdisjoint(ci.message_index_offsets)),
            key=lambda ci: (ci.message_start_time, ci.chunk_start_offset),
        )  # fmt: skip
        # entries (log time, chunk offset, index in the chunk, message); a chunk's own key is
        # (first log time, offset, -1), so a message that ties it goes first if it is earlier
        # in the file
        queue: list[tuple[int, int, int, Message]] = []
        for ci in chunks:
            key = (ci.message_start_time, ci.chunk_start_offset, -1)
            while queue and queue[0] < key:
                yield self._with_channel(heapq.heappop(queue)[3])
            self.stream.seek(ci.chunk_start_offset + 1 + 8)  # past the opcode and length
            chunk = Chunk.read(ReadDataStream(self.stream))
            for i, record in enumerate(breakup_chunk(chunk, validate_crc=True)):
                if isinstance(record, Message) and (ids is None or record.channel_id in ids):
                    heapq.heappush(queue, (record.log_time, ci.chunk_start_offset, i, record))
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
        self._index()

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
                if (
                    reason is None
                    and t.type_hash
                    and self.store.hash_rihs01(msgtype) != t.type_hash
                ):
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
        except (TypesysError, UnicodeDecodeError, ValueError) as err:
            return f"schema cannot be used ({err})"
        done.add(key)
        return None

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

        Raises:
            BagError: a chunk is corrupt or cannot be read (named by file and byte offset).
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
