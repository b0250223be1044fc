"""``tipover echo TOPIC``: print a topic's messages as YAML, like ``ros2 topic echo``.

For machines without the ROS 2 CLI. The message type is discovered from the graph and imported
from its Python package; the subscription's reliability and durability follow the publishers'
(so a latched topic such as ``/tipover/alert`` delivers its last message at once).
"""

from __future__ import annotations

import array
import importlib
import sys
import time
from typing import Any

import numpy as np
import rclpy
import yaml
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy


def message_to_data(msg: Any) -> Any:
    """A message as plain Python data (dicts in field order, lists, numbers, strings)."""
    if hasattr(msg, "get_fields_and_field_types"):
        return {f: message_to_data(getattr(msg, f)) for f in msg.get_fields_and_field_types()}
    if isinstance(msg, list | tuple | array.array | np.ndarray):
        return [message_to_data(v) for v in msg]
    if isinstance(msg, bytes):  # ``byte``/``octet`` fields, e.g. DiagnosticStatus.level
        return msg[0] if len(msg) == 1 else list(msg)
    if isinstance(msg, np.generic):
        return msg.item()
    return msg


def message_to_yaml(msg: Any) -> str:
    """A message as block-style YAML, fields in definition order."""
    return yaml.safe_dump(
        message_to_data(msg), sort_keys=False, default_flow_style=False, allow_unicode=True
    )


def import_message_type(type_name: str) -> type:
    """The message class of a ``pkg/msg/Name`` type string.

    Raises:
        ImportError: the type's Python package is not installed (or not sourced).
    """
    package, kind, name = type_name.split("/")
    try:
        return getattr(importlib.import_module(f"{package}.{kind}"), name)
    except (ImportError, AttributeError) as err:
        raise ImportError(f"cannot import message type {type_name}: {err}") from None


def _qos_from_publishers(node: Node, topic: str) -> QoSProfile:
    """Reliable / transient-local only if every publisher offers it (as ``ros2 topic echo``)."""
    offered = [info.qos_profile for info in node.get_publishers_info_by_topic(topic)]
    reliable = bool(offered) and all(q.reliability == ReliabilityPolicy.RELIABLE for q in offered)
    latched = bool(offered) and all(
        q.durability == DurabilityPolicy.TRANSIENT_LOCAL for q in offered
    )
    return QoSProfile(
        depth=10,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
    )


def _wait_for_type(node: Node, topic: str) -> str:
    """Spin until ``topic`` has a publisher; return its type (a note on stderr while waiting)."""
    noted, start = False, time.monotonic()
    while True:
        types = dict(node.get_topic_names_and_types()).get(topic, [])
        if types and node.count_publishers(topic):
            if len(types) > 1:
                raise ImportError(f"{topic} carries several types: {', '.join(types)}")
            return types[0]
        if not noted and time.monotonic() - start > 2.0:
            print(f"waiting for a publisher on {topic} ...", file=sys.stderr)
            noted = True
        rclpy.spin_once(node, timeout_sec=0.1)


def echo(topic: str, count: int | None = None, namespace: str = "/") -> int:
    """Print messages of ``topic`` until ``count`` were printed (forever if None) or Ctrl-C.

    A relative ``topic`` (``tipover/margin``) is taken in ``namespace``, as the nodes' are.

    Returns:
        The exit code: 0, or 1 if the type cannot be imported.
    """
    rclpy.init()
    node = Node("tipover_echo", namespace=namespace, start_parameter_services=False)
    topic = node.resolve_topic_name(topic)
    printed = 0

    def on_message(msg: Any) -> None:
        nonlocal printed
        if count is None or printed < count:
            sys.stdout.write(message_to_yaml(msg) + "---\n")
            sys.stdout.flush()
            printed += 1

    try:
        msg_type = import_message_type(_wait_for_type(node, topic))
        node.create_subscription(msg_type, topic, on_message, _qos_from_publishers(node, topic))
        while count is None or printed < count:
            rclpy.spin_once(node, timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except ImportError as err:
        print(f"tipover echo: {err}", file=sys.stderr)
        return 1
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0
