"""Recorder node ``tipover_recorder``: topics as raw CDR into a rosbag2 MCAP bag.

Subscribes with ``raw=True`` (no deserialization) to the project's topics, a given list, or
every topic (``topics``: ``""`` | ``"/a,/b"`` | ``"*"``). The project's topics are subscribed
by their relative names (:func:`~tipover_predictor.bags.topics.node_topic`), so that a recorder
in a namespace records that namespace's machine, and are written under their root names
(``/joint_states``), so that its bag reads as any other; other topics keep their names. The
project's topics are subscribed at once with the QoS of their publishers (``tipover_ros.qos``),
so a recorder started with the nodes misses none of their first messages; other topics once a
publisher has been discovered, with a QoS adapted to the publishers' (reliable and
transient-local only if all of them offer it). The publishers' offered profiles go into the
bag. A writer thread takes the messages off a bounded queue (``queue_size``; beyond it messages
are dropped and counted, so memory stays bounded) and writes zstd chunks flushed every
``flush_s``. The log time of a message is its DDS reception time (the node clock with
``use_sim_time``).

Losses are counted per topic, not only reported: DDS message-lost events, gaps in the
publication sequence numbers (counted while the topic has a single publisher, whose numbers
run 1, 2, 3, ...; a number that goes back is a new publisher) and messages dropped on a full
writer queue. A topic's loss in DDS is the larger of its message-lost count and its sequence
gaps (one lost message can show as both). The closing log line and ``metadata.yaml``'s
``custom_data`` (``dropped``: the total; ``dropped_by_topic``: JSON per topic) carry them.
The subscription history (``history_depth``, default 1000: 0.5 s at 2 kHz) is sized to ride
out executor stalls.

SIGINT and SIGTERM stop it cleanly: subscriptions end, the queue is drained and the bag is
closed with its index and ``metadata.yaml``. After a SIGKILL, ``tipover recover`` rebuilds
the bag up to the last flushed chunk.

Run: ``python -m tipover_predictor.bags.recorder_node --ros-args -p output:=my_bag``.
"""

from __future__ import annotations

import functools
import importlib
import json
import queue
import signal
import sys
import threading
import time
from collections.abc import Iterable
from dataclasses import asdict, dataclass
from typing import Any

import rclpy
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions

from tipover_predictor.bags.errors import BagError
from tipover_predictor.bags.metadata import qos_dict
from tipover_predictor.bags.topics import PROJECT_TOPICS, node_topic
from tipover_predictor.bags.writer import BagWriter

_DISCOVERY_PERIOD_S = 0.1  # how often new publishers are looked for [s]
_MIN_DEPTH = 1000  # default history_depth: 0.5 s at 2 kHz (100 lost 1.2 % at 2 kHz under load)


def _declare(node: Node, name: str, default: Any, description: str) -> Any:
    """Declare a read-only parameter; its value (the override, if one was given)."""
    descriptor = ParameterDescriptor(description=description, read_only=True)
    return node.declare_parameter(name, default, descriptor).value


def default_bag_name() -> str:
    """``tipover_YYYY_MM_DD-HH_MM_SS`` in local time, as rosbag2 names its bags."""
    return time.strftime("tipover_%Y_%m_%d-%H_%M_%S")


def _message_class(msgtype: str) -> Any:
    package, _, name = msgtype.partition("/msg/")
    return getattr(importlib.import_module(f"{package}.msg"), name)


@dataclass
class TopicLoss:
    """Messages of one topic that did not reach the bag, by where they were lost."""

    message_lost: int = 0  # DDS message-lost events (total_count_change summed)
    sequence_gaps: int = 0  # publication sequence numbers skipped (single publisher)
    queue_full: int = 0  # dropped because the writer queue was full

    @property
    def dropped(self) -> int:
        """Messages lost: in DDS (the larger of the two counts of it) plus on the queue."""
        return max(self.message_lost, self.sequence_gaps) + self.queue_full


def adapted_qos(offers: Iterable[QoSProfile], min_depth: int = _MIN_DEPTH) -> QoSProfile:
    """A subscription QoS that matches every offered profile and misses none of their data."""
    offers = list(offers)
    reliable = all(o.reliability == ReliabilityPolicy.RELIABLE for o in offers)
    latched = all(o.durability == DurabilityPolicy.TRANSIENT_LOCAL for o in offers)
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=max([min_depth, *(o.depth for o in offers)]),
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
    )


def _compatible(requested: QoSProfile, offers: Iterable[QoSProfile]) -> bool:
    """Whether a subscription with ``requested`` QoS receives from every offer."""
    for o in offers:
        if requested.reliability == ReliabilityPolicy.RELIABLE and (
            o.reliability != ReliabilityPolicy.RELIABLE
        ):
            return False
        if requested.durability == DurabilityPolicy.TRANSIENT_LOCAL and (
            o.durability != DurabilityPolicy.TRANSIENT_LOCAL
        ):
            return False
    return True


class RecorderNode(Node):
    """Records topics into a bag (parameters: see the module docstring and ``declare`` calls).

    Call :meth:`close` when done: it drains the queue and finishes the bag.
    """

    def __init__(self, **kwargs: Any) -> None:
        """Declare the parameters, create the bag and start the writer thread."""
        super().__init__("tipover_recorder", **kwargs)
        output = _declare(self, "output", "", "bag directory to create; empty: tipover_<time>")
        topics = _declare(self, "topics", "", "'' project topics, '/a,/b' those, '*' all")
        flush_s = _declare(self, "flush_s", 1.0, "chunk flush period [s]")
        split_mb = _declare(self, "split_size_mb", 0.0, "split size, 0 never [MB]")
        split_s = _declare(self, "split_duration_s", 0.0, "split duration, 0 never [s]")
        queue_size = _declare(self, "queue_size", 10000, "messages buffered for the writer")
        self._depth = _declare(self, "history_depth", _MIN_DEPTH, "subscription history, least")
        if not (flush_s > 0.0 and split_mb >= 0.0 and split_s >= 0.0 and queue_size > 0) or not (
            self._depth > 0
        ):
            raise ValueError(
                "expected flush_s > 0, split_size_mb >= 0, split_duration_s >= 0, queue_size > 0,"
                f" history_depth > 0; got {flush_s}, {split_mb}, {split_s}, {queue_size},"
                f" {self._depth}"
            )
        self._writer = BagWriter(
            output or default_bag_name(),
            flush_s=flush_s,
            split_bytes=int(split_mb * 1e6),
            split_s=split_s,
            custom_data={"recorder": "tipover_recorder"},
        )
        self._all = topics.strip() == "*"
        self._wanted = (
            set(PROJECT_TOPICS)
            if not topics.strip()
            else {t.strip() for t in topics.split(",") if t.strip()}
        )
        self._queue: queue.Queue[tuple[str, bytes, int, int] | None] = queue.Queue(queue_size)
        self._lock = threading.Lock()  # guards the writer between this thread and the writer's
        self._subs: dict[str, Any] = {}  # by bag name
        # graph name (resolved in this node's namespace) -> bag name, for the project's topics
        self._bag_names = {self.resolve_topic_name(node_topic(t)): t for t in PROJECT_TOPICS}
        self._graph_names = {bag: graph for graph, bag in self._bag_names.items()}
        self._types: dict[str, str] = {}
        self._skipped: set[str] = set()
        self.losses: dict[str, TopicLoss] = {}  # by bag name
        self._last_seq: dict[str, int | None] = {}  # newest publication sequence number
        self._writer_counts: dict[str, int] = {}  # publishers seen by discovery, by bag name
        self.error: BaseException | None = None
        self._sim_time = self.get_parameter("use_sim_time").value
        self._thread = threading.Thread(target=self._write_loop, name="bag writer", daemon=True)
        self._thread.start()
        self._subscribe_known()
        self.create_timer(_DISCOVERY_PERIOD_S, self._discover)
        self.get_logger().info(f"recording to {self._writer.path}")

    @property
    def bag(self) -> BagWriter:
        """The bag being written."""
        return self._writer

    # ------------------------------------------------------------------ subscriptions
    def _subscribe_known(self) -> None:
        """Subscribe at once to the wanted project topics (their types and QoS are known).

        A topic's offered QoS is looked up when its first message arrives (the project's
        profile if the graph does not list the publisher yet).
        """
        for topic, (msgtype, profile) in PROJECT_TOPICS.items():
            if self._all or topic in self._wanted:
                self._subscribe(topic, msgtype, [profile], known=True)

    def _discover(self) -> None:
        for graph_name, types in self.get_topic_names_and_types():
            topic = self._bag_names.get(graph_name, graph_name)
            if graph_name not in self._bag_names and graph_name in PROJECT_TOPICS:
                continue  # another namespace's machine, e.g. the root's, seen from /loader2
            if topic in self._skipped or not (self._all or topic in self._wanted):
                continue
            offers = [i.qos_profile for i in self.get_publishers_info_by_topic(graph_name)]
            if not offers:
                continue
            self._writer_counts[topic] = len(offers)
            if topic not in self._subs:
                self._subscribe(topic, types[0], offers)
            elif not _compatible(self._subs[topic].qos_profile, offers):
                # e.g. a best-effort IMU driver on a topic subscribed up front as reliable
                self.get_logger().warning(f"{topic}: re-subscribing to match its publishers' QoS")
                self.destroy_subscription(self._subs.pop(topic))
                self._subscribe(topic, self._types[topic], offers, known=True)

    def _subscribe(
        self, topic: str, msgtype: str, offers: list[QoSProfile], known: bool = False
    ) -> None:
        try:
            cls = _message_class(msgtype)
            if not known:
                self._add_topic(topic, msgtype, offers)
        except (ImportError, AttributeError, BagError) as err:
            self.get_logger().warning(f"not recording {topic} ({msgtype}): {err}")
            self._skipped.add(topic)
            return
        self._types[topic] = msgtype
        self.losses.setdefault(topic, TopicLoss())
        self._subs[topic] = self.create_subscription(
            cls,
            self._graph_names.get(topic, topic),
            functools.partial(self._on_message, topic),
            adapted_qos(offers, self._depth),
            raw=True,
            event_callbacks=SubscriptionEventCallbacks(
                message_lost=functools.partial(self._on_lost, topic)
            ),
        )

    def _add_topic(self, topic: str, msgtype: str, offers: list[QoSProfile]) -> None:
        with self._lock:
            self._writer.add_topic(topic, msgtype, [qos_dict(o) for o in offers])

    # ------------------------------------------------------------------ messages
    @property
    def dropped(self) -> int:
        """Messages lost on every topic so far (:class:`TopicLoss`)."""
        return sum(loss.dropped for loss in self.losses.values())

    def _on_lost(self, topic: str, status: Any) -> None:
        self.losses[topic].message_lost += status.total_count_change
        self.get_logger().warning(
            f"{topic}: DDS lost {status.total_count} messages", throttle_duration_sec=1.0
        )

    def _count_gap(self, topic: str, seq: int | None) -> None:
        """Count the sequence numbers skipped before ``seq`` (while one publisher sends)."""
        if self._writer_counts.get(topic, 1) != 1:
            self._last_seq[topic] = None  # several writers interleave their numbers
            return
        last = self._last_seq.get(topic)
        if seq is not None and last is not None and seq > last + 1:
            self.losses[topic].sequence_gaps += seq - last - 1
        self._last_seq[topic] = seq

    def _on_message(self, topic: str, data: bytes, info: dict[str, int]) -> None:
        self._count_gap(topic, info.get("publication_sequence_number"))
        if topic not in self._writer.topics:  # first message of a topic subscribed up front
            graph_name = self._graph_names.get(topic, topic)
            offers = [i.qos_profile for i in self.get_publishers_info_by_topic(graph_name)]
            self._add_topic(topic, self._types[topic], offers or [PROJECT_TOPICS[topic][1]])
        if self._sim_time:
            log_ns = self.get_clock().now().nanoseconds
        else:
            log_ns = info.get("received_timestamp") or time.time_ns()
        try:
            self._queue.put_nowait((topic, data, log_ns, info.get("source_timestamp") or log_ns))
        except queue.Full:
            self.losses[topic].queue_full += 1
            self.get_logger().warning(
                f"writer queue full: {self.dropped} messages dropped", throttle_duration_sec=1.0
            )

    def _write_loop(self) -> None:
        period = max(0.05, self._writer.flush_s)
        try:
            while True:
                try:
                    item = self._queue.get(timeout=period)
                except queue.Empty:
                    with self._lock:
                        self._writer.flush()  # idle: what has arrived reaches the file
                    continue
                if item is None:
                    return
                with self._lock:
                    self._writer.write(*item)
        except (BagError, OSError) as err:
            self.error = err

    def close(self) -> None:
        """Stop recording: end the subscriptions, write what is queued, finish the bag."""
        for sub in self._subs.values():
            self.destroy_subscription(sub)
        self._subs.clear()
        self._queue.put(None)
        self._thread.join()
        lost = {t: loss for t, loss in self.losses.items() if loss.dropped}
        self._writer.custom_data["dropped"] = str(self.dropped)
        self._writer.custom_data["dropped_by_topic"] = json.dumps(
            {t: asdict(loss) for t, loss in sorted(lost.items())}
        )
        with self._lock:
            self._writer.close()
        total = sum(t.count for t in self._writer.topics.values())
        self.get_logger().info(
            f"{self._writer.path}: {total} messages on "
            f"{len(self._writer.topics)} topics, {self.dropped} dropped"
            + "".join(f"; {t}: {asdict(loss)}" for t, loss in sorted(lost.items()))
        )


def main(args: list[str] | None = None) -> int:
    """Record until SIGINT or SIGTERM; 1 if the bag could not be written."""
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    node = None
    code = 0
    try:
        node = RecorderNode()
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        while not stop.is_set() and node.error is None:
            executor.spin_once(timeout_sec=0.1)
    except (BagError, ValueError) as err:
        rclpy.logging.get_logger("tipover_recorder").fatal(str(err))
        code = 1
    finally:
        if node is not None:
            try:
                node.close()
            except (BagError, OSError) as err:
                node.error = node.error or err
            if node.error is not None:
                node.get_logger().fatal(f"writing failed: {node.error}")
                code = 1
            node.destroy_node()
        rclpy.try_shutdown()
    return code


if __name__ == "__main__":
    sys.exit(main())
