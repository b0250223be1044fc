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


def dump_metadata(info: Mapping[str, Any]) -> str:
    """YAML text of the ``rosbag2_bagfile_information`` mapping (also stored inside MCAP)."""
    return yaml.safe_dump(dict(info), sort_keys=False)


def write_metadata(bag: Path, info: Mapping[str, Any]) -> None:
    """Write ``bag/metadata.yaml`` atomically (a crash leaves the old file or the new one)."""
    tmp = bag / "metadata.yaml.tmp"
    tmp.write_text(yaml.safe_dump({"rosbag2_bagfile_information": dict(info)}, sort_keys=False))
    tmp.replace(bag / "metadata.yaml")
