"""rosbag2 metadata (version 9, as ROS 2 Jazzy reads it) and the QoS profiles it records.

A bag is a directory holding ``metadata.yaml`` and one or more ``.mcap`` files. Jazzy's
rosbag2 reads from ``metadata.yaml``: ``version`` (9), ``storage_identifier`` (``mcap``),
``duration``, ``starting_time``, ``message_count``, ``topics_with_message_count`` (each topic's
``name``, ``type``, ``serialization_format``, ``offered_qos_profiles`` as a YAML list, and
``type_description_hash``), ``compression_format``/``compression_mode`` (empty: the MCAP
chunks carry their own zstd compression), ``relative_file_paths``, ``files``, ``custom_data``
and ``ros_distro``. In the MCAP file each channel carries the same QoS list as a YAML string
(key ``offered_qos_profiles``) and the type hash (``topic_type_hash``).

QoS profiles are plain dicts in the version-9 form: policies as rmw's lower-case names
(``keep_last``, ``reliable``, ``transient_local``, ...), durations as ``{sec, nsec}``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from tipover_core import yaml_io

VERSION = 9
"""rosbag2 metadata version written (ROS 2 Jazzy)."""

ROS_DISTRO = "jazzy"

QosDict = dict[str, Any]


def _duration(ns: int) -> dict[str, int]:
    sec, nsec = divmod(int(ns), 1_000_000_000)
    return {"sec": sec, "nsec": nsec}


def qos_dict(profile: Any) -> QosDict:
    """Version-9 dict of an ``rclpy.qos.QoSProfile`` (or an object with the same attributes)."""
    return {
        "history": profile.history.name.lower(),
        "depth": int(profile.depth),
        "reliability": profile.reliability.name.lower(),
        "durability": profile.durability.name.lower(),
        "deadline": _duration(profile.deadline.nanoseconds),
        "lifespan": _duration(profile.lifespan.nanoseconds),
        "liveliness": profile.liveliness.name.lower(),
        "liveliness_lease_duration": _duration(profile.liveliness_lease_duration.nanoseconds),
        "avoid_ros_namespace_conventions": bool(profile.avoid_ros_namespace_conventions),
    }


def qos_yaml(profiles: Sequence[QosDict]) -> str:
    """The QoS list as the YAML string stored in an MCAP channel's metadata."""
    return yaml.safe_dump(list(profiles), sort_keys=False) if profiles else ""


def parse_qos_yaml(text: str) -> list[QosDict]:
    """Inverse of :func:`qos_yaml` (an empty or malformed string gives an empty list)."""
    try:
        data = yaml_io.safe_load(text) if text else None
    except yaml.YAMLError:
        return []
    return [d for d in data if isinstance(d, dict)] if isinstance(data, list) else []


@dataclass
class TopicStats:
    """One topic of a bag.

    Attributes:
        name: topic name.
        msgtype: ``pkg/msg/Name``.
        type_hash: rosidl type description hash, ``RIHS01_<hex>``.
        offered_qos: the publishers' QoS profiles (version-9 dicts).
        count: messages recorded.
    """

    name: str
    msgtype: str
    type_hash: str
    offered_qos: list[QosDict] = field(default_factory=list)
    count: int = 0


@dataclass
class FileStats:
    """One storage file of a bag: its name, first and last log time [ns] and message count."""

    path: str
    start_ns: int = 0
    end_ns: int = 0
    count: int = 0

    def add(self, log_ns: int) -> None:
        """Account for one message logged at ``log_ns``."""
        self.start_ns = log_ns if self.count == 0 else min(self.start_ns, log_ns)
        self.end_ns = max(self.end_ns, log_ns)
        self.count += 1


def bag_metadata(
    topics: Sequence[TopicStats],
    files: Sequence[FileStats],
    custom_data: Mapping[str, str] | None = None,
) -> dict[str, Any]:
    """The ``rosbag2_bagfile_information`` mapping of a bag."""
    used = [f for f in files if f.count]
    start = min((f.start_ns for f in used), default=0)
    end = max((f.end_ns for f in used), default=0)
    return {
        "version": VERSION,
        "storage_identifier": "mcap",
        "duration": {"nanoseconds": end - start},
        "starting_time": {"nanoseconds_since_epoch": start},
        "message_count": sum(f.count for f in files),
        "topics_with_message_count": [
            {
                "topic_metadata": {
                    "name": t.name,
                    "type": t.msgtype,
                    "serialization_format": "cdr",
                    "offered_qos_profiles": list(t.offered_qos),
                    "type_description_hash": t.type_hash,
                },
                "message_count": t.count,
            }
            for t in topics
        ],
        "compression_format": "",
        "compression_mode": "",
        "relative_file_paths": [f.path for f in files],
        "files": [
            {
                "path": f.path,
                "starting_time": {"nanoseconds_since_epoch": f.start_ns},
                "duration": {"nanoseconds": f.end_ns - f.start_ns},
                "message_count": f.count,
            }
            for f in files
        ],
        "custom_data": dict(custom_data or {}),
        "ros_distro": ROS_DISTRO,
    }


_COUNT_MAX = 2**63 - 1  # counts and times are int64 in rosbag2


def _int(value: Any) -> str | None:
    if isinstance(value, bool) or not isinstance(value, int):
        return f"must be an integer, got {_kind(value)}"
    return None if 0 <= value <= _COUNT_MAX else f"must be from 0 to 2**63-1, got {value}"


def _str(value: Any) -> str | None:
    return None if isinstance(value, str) else f"must be a string, got {_kind(value)}"


def _kind(value: Any) -> str:
    text = repr(value)
    return f"{type(value).__name__} {text[:40]}{'...' if len(text) > 40 else ''}"


def _join(where: str, why: str | None) -> str | None:
    """``why`` of a part at ``where`` (``.key`` or ``[i]``), as ``.key[i] must be ...``."""
    if why is None:
        return None
    return f"{where}{why}" if why[0] in ".[" else f"{where} {why}"


def _mapping(fields: Mapping[str, Any], required: Sequence[str] = ()) -> Any:
    """A check of a mapping: each of ``fields`` (a check) where present, ``required`` ones."""

    def check(value: Any) -> str | None:
        if not isinstance(value, dict):
            return f"must be a mapping, got {_kind(value)}"
        for key in required:
            if key not in value:
                return f"must have {key!r}"
        for key, inner in fields.items():
            if key in value:
                why = _join(f".{key}", inner(value[key]))
                if why is not None:
                    return why
        return None

    return check


def _list_of(inner: Any) -> Any:
    def check(value: Any) -> str | None:
        if not isinstance(value, list):
            return f"must be a list, got {_kind(value)}"
        for i, item in enumerate(value):
            why = _join(f"[{i}]", inner(item))
            if why is not None:
                return why
        return None

    return check


def _optional(inner: Any) -> Any:
    return lambda value: None if value is None else inner(value)


def _qos_list(value: Any) -> str | None:
    # version 9 writes a list; earlier versions a YAML string
    return None if isinstance(value, list | str) else f"must be a list, got {_kind(value)}"


def _custom(value: Any) -> str | None:
    if value is None:
        return None
    if not isinstance(value, dict) or not all(
        isinstance(k, str) and isinstance(v, str) for k, v in value.items()
    ):
        return f"must map strings to strings, got {_kind(value)}"
    return None


_TIME = _mapping({"nanoseconds_since_epoch": _int})
_DURATION = _mapping({"nanoseconds": _int})
_INFO = _mapping(
    {
        "version": _int,
        "storage_identifier": _str,
        "duration": _DURATION,
        "starting_time": _TIME,
        "message_count": _int,
        "topics_with_message_count": _list_of(
            _mapping(
                {
                    "topic_metadata": _mapping(
                        {
                            "name": _str,
                            "type": _str,
                            "serialization_format": _str,
                            "offered_qos_profiles": _qos_list,
                            "type_description_hash": _str,
                        },
                        required=("name",),
                    ),
                    "message_count": _int,
                },
                required=("topic_metadata",),
            )
        ),
        "compression_format": _optional(_str),
        "compression_mode": _optional(_str),
        "relative_file_paths": _list_of(_str),
        "files": _list_of(
            _mapping(
                {"path": _str, "starting_time": _TIME, "duration": _DURATION, "message_count": _int}
            )
        ),
        "custom_data": _custom,
        "ros_distro": _optional(_str),
    },
    required=("relative_file_paths",),
)


def check_info(info: Mapping[str, Any]) -> str | None:
    """What is wrong with a ``rosbag2_bagfile_information`` mapping's types, or None.

    Every field rosbag2 defines is checked where present (counts and times non-negative
    64-bit integers, names and paths strings, ...); ``relative_file_paths`` and each topic's
    name are required. The text reads like ``relative_file_paths[0] must be a string, got
    int 3``.
    """
    why = _INFO(dict(info))
    return None if why is None else why.removeprefix(".").removeprefix(" ")


def dump_metadata(info: Mapping[str, Any]) -> str:
    """YAML text of the ``rosbag2_bagfile_information`` mapping (also stored inside MCAP)."""
    return yaml.safe_dump(dict(info), sort_keys=False)


def write_metadata(bag: Path, info: Mapping[str, Any]) -> None:
    """Write ``bag/metadata.yaml`` atomically (a crash leaves the old file or the new one).

    Raises:
        OSError: it cannot be written (the old file is kept, no ``.tmp`` file is left).
    """
    tmp = bag / "metadata.yaml.tmp"
    try:
        tmp.write_text(yaml.safe_dump({"rosbag2_bagfile_information": dict(info)}, sort_keys=False))
    except OSError:
        tmp.unlink(missing_ok=True)  # a full disk leaves no partial file behind
        raise
    tmp.replace(bag / "metadata.yaml")
