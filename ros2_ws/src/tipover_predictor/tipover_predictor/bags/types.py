"""Message types for the bag tools: a rosbags type store holding the ROS 2 Jazzy types and ours.

Our messages are registered from their ``.msg`` definitions (the installed share directory
``tipover_msgs_sim/msg``, or the source tree when running from a checkout), so the schemas
written into bags are full ``ros2msg`` texts and the type hashes are rosidl's ``RIHS01_…``.
Other types are looked up on the ament index (``$AMENT_PREFIX_PATH/share/<pkg>/msg``) when a
recorder first meets them.

A bag names its types itself, so a name read from a bag is untrusted: :func:`known_message_type`
admits only well-formed names of the project's package and of the packages the Jazzy type store
defines (``std_msgs``, ``sensor_msgs``, ...). Code that imports a message module for a bag's
type (the player) asks it first, so a crafted bag cannot make it import any other module.
"""

from __future__ import annotations

import functools
import os
import re
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.base import Nodetype
from rosbags.typesys.store import Typestore

from tipover_predictor.bags.errors import UnknownTypeError

PROJECT_PACKAGE = "tipover_msgs_sim"
"""Package of the project's own messages."""

_TYPE_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*/msg/[A-Za-z][A-Za-z0-9_]*")

_SOURCE_TREE = Path(__file__).resolve().parents[3]  # ros2_ws/src when run from a checkout

_DTYPES = {
    "bool": np.bool_,
    "byte": np.uint8,
    "char": np.uint8,
    "int8": np.int8,
    "uint8": np.uint8,
    "int16": np.int16,
    "uint16": np.uint16,
    "int32": np.int32,
    "uint32": np.uint32,
    "int64": np.int64,
    "uint64": np.uint64,
    "float32": np.float32,
    "float64": np.float64,
}


def _msg_dirs(package: str) -> Iterator[Path]:
    """Directories that may hold ``<package>``'s .msg files, most specific first."""
    for prefix in filter(None, os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep)):
        yield Path(prefix) / "share" / package / "msg"
    yield _SOURCE_TREE / package / "msg"


@functools.cache
def known_packages() -> frozenset[str]:
    """The message packages whose types are decoded: the project's and the Jazzy store's."""
    store = get_typestore(Stores.ROS2_JAZZY)
    return frozenset({name.split("/", 1)[0] for name in store.fielddefs} | {PROJECT_PACKAGE})


def known_message_type(msgtype: str) -> tuple[str, str]:
    """``(package, name)`` of ``msgtype`` (``pkg/msg/Name``) if it is of a known package.

    Raises:
        UnknownTypeError: not of the form ``pkg/msg/Name``, or a package not in
            :func:`known_packages`.
    """
    if not _TYPE_NAME.fullmatch(msgtype):
        raise UnknownTypeError(msgtype, "no such name: a message type is pkg/msg/Name")
    package, _, name = msgtype.partition("/msg/")
    if package not in known_packages():
        raise UnknownTypeError(msgtype, f"the known packages only, {PROJECT_PACKAGE} and ROS 2's")
    return package, name


def _find_msg(msgtype: str) -> Path:
    if not _TYPE_NAME.fullmatch(msgtype):  # a name that would leave the share directory
        raise UnknownTypeError(msgtype, "no such name: a message type is pkg/msg/Name")
    package, _, name = msgtype.partition("/msg/")
    for folder in _msg_dirs(package):
        path = folder / f"{name}.msg"
        if path.is_file():
            return path
    raise UnknownTypeError(msgtype, "AMENT_PREFIX_PATH share directories")


def _referenced(fielddefs: Any) -> Iterator[str]:
    """Names of the message types a type's fields refer to."""
    for _, (kind, detail) in fielddefs[1]:
        if kind in (Nodetype.ARRAY, Nodetype.SEQUENCE):
            kind, detail = detail[0]
        if kind == Nodetype.NAME:
            yield detail


def ensure_type(store: Typestore, msgtype: str) -> None:
    """Register ``msgtype`` (``pkg/msg/Name``) and what it uses, from .msg files, if missing.

    Raises:
        UnknownTypeError: no .msg file for it (or for a type it uses) was found.
    """
    pending = [msgtype]
    while pending:
        name = pending.pop()
        if name in store.fielddefs:
            continue
        types = get_types_from_msg(_find_msg(name).read_text(), name)
        store.register(types)
        for fielddefs in types.values():
            pending.extend(n for n in _referenced(fielddefs) if n not in store.fielddefs)


@functools.cache
def project_typestore() -> Typestore:
    """The ROS 2 Jazzy type store with the project's messages registered (shared instance).

    Raises:
        UnknownTypeError: the project's .msg files are neither installed nor in the source tree.
    """
    store = get_typestore(Stores.ROS2_JAZZY)
    for folder in _msg_dirs(PROJECT_PACKAGE):
        if folder.is_dir():
            for path in sorted(folder.glob("*.msg")):
                ensure_type(store, f"{PROJECT_PACKAGE}/msg/{path.stem}")
            return store
    raise UnknownTypeError(f"{PROJECT_PACKAGE}/msg/*", "AMENT_PREFIX_PATH and the source tree")


def message_definition(store: Typestore, msgtype: str) -> str:
    """The ``ros2msg`` schema text of ``msgtype``: its fields, then each dependency's."""
    return store.generate_msgdef(msgtype, ros_version=2)[0]


def _convert(value: Any, node: tuple[Any, Any], store: Typestore) -> Any:
    kind, detail = node
    if kind == Nodetype.BASE:
        if detail[0] == "string":
            return value
        if isinstance(value, bytes):  # rclpy gives `byte` fields as one-byte bytes
            value = int.from_bytes(value, "little")
        return _DTYPES[detail[0]](value).item()
    if kind == Nodetype.NAME:
        return from_ros(value, detail, store)
    (item_kind, item_detail), _ = detail
    if item_kind == Nodetype.BASE and item_detail[0] != "string":
        return np.asarray(value, dtype=_DTYPES[item_detail[0]])
    return [_convert(v, (item_kind, item_detail), store) for v in value]


def from_ros(msg: Any, msgtype: str, store: Typestore) -> Any:
    """The rosbags object of a message given as an rclpy message (or any object with its fields).

    Serializing it with ``store.serialize_cdr`` gives bytes every CDR reader accepts, unlike
    ``rclpy.serialization.serialize_message``, which may append padding that rosbags rejects.
    """
    cls = store.types[msgtype]
    fields = store.fielddefs[msgtype][1]
    return cls(**{name: _convert(getattr(msg, name), node, store) for name, node in fields})
