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

import logging
import struct
from collections import Counter
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import Any

import yaml
from mcap.records import Schema
from rosbags.serde import SerdeError
from rosbags.typesys import Stores, get_types_from_idl, get_types_from_msg, get_typestore
from rosbags.typesys.base import TypesysError

from tipover_core import yaml_io
from tipover_predictor.bags import metadata as md
from tipover_predictor.bags.errors import BagError
from tipover_predictor.bags.mcap_file import DAMAGE, Loss, McapFile, brief

log = logging.getLogger(__name__)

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
        self._files: list[McapFile] = []
        try:
            for f in bag_files(self.path):
                self._files.append(McapFile(f))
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
                        reason = f"schema cannot be used ({brief(err)})"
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
            return f"schema cannot be used ({brief(err)})"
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
                except DAMAGE as err:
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
