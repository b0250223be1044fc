"""Player node ``tipover_player``: a bag's messages republished with their recorded timing.

Each topic is published with the QoS its recorder saw offered (reliability, durability; a
latched topic stays latched) as raw CDR, at ``wall = start + (log time - first) / rate``.
Options: a rate factor, a start offset into the bag, looping, a topic filter (``topics``,
``exclude``, or ``inputs_only`` for what the predictor consumes, so a live predictor can run
against the recording as against the simulator), and ``/clock`` at ``clock_hz`` carrying the
bag's log time (for nodes on ``use_sim_time``). A looped bag replays the same stamps again;
a predictor sees them as going back in time and reports STALE until they advance.
"""

from __future__ import annotations

import argparse
import importlib
import signal
import sys
import threading
import time
from collections.abc import Iterator, Sequence
from typing import Any

import rclpy
from rclpy.context import Context
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rosgraph_msgs.msg import Clock

from tipover_predictor.arg_types import namespace
from tipover_predictor.bags.errors import BagError, UnknownTypeError
from tipover_predictor.bags.metadata import QosDict
from tipover_predictor.bags.reader import BagMessage, BagReader
from tipover_predictor.bags.topics import (
    BASE_TOPIC,
    IMU_TOPIC,
    JOINT_TOPIC,
    PROJECT_TOPICS,
    VALVE_TOPICS,
    node_topic,
)
from tipover_predictor.bags.types import known_message_type
from tipover_ros import convert, qos

INPUT_TOPICS = (JOINT_TOPIC, BASE_TOPIC, IMU_TOPIC, "/hydraulics/state", *VALVE_TOPICS)
"""What the predictor consumes (played by ``inputs_only``)."""

_NS = 1_000_000_000
_MAX_SLEEP_S = 0.05  # sleep in slices this long so a stop request is seen promptly
_DRAIN_S = 2.0  # wall time the last messages get to be acknowledged [s]
_WAIT_FOR_S = 60.0  # longest wait for the subscribers of --wait-for


def publisher_qos(offered: Sequence[QosDict]) -> QoSProfile:
    """The QoS to republish with: the first recorded offer's reliability and durability."""
    first = offered[0] if offered else {}
    depth = first.get("depth") or 10
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=max(1, int(depth)),
        reliability=(
            ReliabilityPolicy.BEST_EFFORT
            if first.get("reliability") == "best_effort"
            else ReliabilityPolicy.RELIABLE
        ),
        durability=(
            DurabilityPolicy.TRANSIENT_LOCAL
            if first.get("durability") == "transient_local"
            else DurabilityPolicy.VOLATILE
        ),
    )


def _message_class(msgtype: str) -> Any:
    """The rclpy class of a bag's type, of a known package only (never a module a bag names).

    Raises:
        UnknownTypeError: not a type of a known package (see :func:`types.known_message_type`).
        ImportError, AttributeError: the package or type is not installed.
    """
    package, name = known_message_type(msgtype)
    return getattr(importlib.import_module(f"{package}.msg"), name)


class PlayerNode(Node):
    """Publishes one bag's topics; :meth:`play` runs the replay.

    Args:
        reader: the open bag.
        topics: topics to play (None: all but those in ``exclude``).
        exclude: topics never to play.
        clock_hz: rate of ``/clock`` [Hz]; 0 for none (a recorded ``/clock`` is then played).
    """

    def __init__(
        self,
        reader: BagReader,
        topics: Sequence[str] | None = None,
        exclude: Sequence[str] = (),
        clock_hz: float = 0.0,
        **kwargs: Any,
    ) -> None:
        """Create a publisher per played topic."""
        super().__init__("tipover_player", **kwargs)
        self.reader = reader
        self.clock_hz = clock_hz
        self._clock = self.create_publisher(Clock, "/clock", qos.CLOCK) if clock_hz > 0 else None
        skip = set(exclude) | ({"/clock"} if clock_hz > 0 else set())
        self._pubs: dict[str, Any] = {}
        for name, t in reader.topics.items():
            if name in skip or (topics is not None and name not in topics):
                continue
            try:
                cls = _message_class(t.msgtype)
            except UnknownTypeError as err:
                self.get_logger().warning(f"not playing {name}: {err}")
                continue
            except (ImportError, AttributeError, ValueError):
                self.get_logger().warning(f"not playing {name}: type {t.msgtype} is not installed")
                continue
            # the project's topics go to this node's namespace, as their nodes would publish them
            ros_name = node_topic(name) if name in PROJECT_TOPICS else name
            self._pubs[name] = self.create_publisher(cls, ros_name, publisher_qos(t.offered_qos))
        self.published = 0

    @property
    def topics(self) -> list[str]:
        """The topics being played."""
        return list(self._pubs)

    def wait_for_delivery(self, timeout_s: float) -> None:
        """Before exiting: let reliable subscribers acknowledge the last messages.

        A publisher that is gone cannot resend what was lost on the way.
        """
        for pub in self._pubs.values():
            pub.wait_for_all_acked(Duration(seconds=timeout_s))

    def wait_for_subscribers(
        self, topics: Sequence[str], timeout: float, stop: threading.Event
    ) -> list[str]:
        """Wait until each of ``topics`` has a subscriber; the ones still without one."""
        deadline = time.monotonic() + timeout
        missing = [t for t in topics if t in self._pubs]
        while missing and time.monotonic() < deadline and not stop.is_set():
            missing = [t for t in missing if self._pubs[t].get_subscription_count() == 0]
            stop.wait(_MAX_SLEEP_S)
        return missing

    def _publish_clock(self, bag_ns: int) -> None:
        if self._clock is not None:
            self._clock.publish(Clock(clock=convert.ns_to_stamp(bag_ns)))

    def _wait_until(self, wall: float, bag_ns: int, rate: float, stop: threading.Event) -> None:
        """Sleep until ``wall`` (monotonic s), publishing /clock on the way."""
        period = 1.0 / self.clock_hz if self._clock is not None else _MAX_SLEEP_S
        while not stop.is_set():
            left = wall - time.monotonic()
            if left <= 0:
                return
            time.sleep(min(left, period, _MAX_SLEEP_S))
            if self._clock is not None:
                self._publish_clock(bag_ns - int(max(0.0, wall - time.monotonic()) * rate * _NS))

    def _messages(self, start_ns: int) -> Iterator[BagMessage]:
        for m in self.reader.messages(self._pubs):
            if m.log_ns >= start_ns:
                yield m

    def play(
        self,
        *,
        rate: float = 1.0,
        start_offset_s: float = 0.0,
        loop: bool = False,
        stop: threading.Event | None = None,
    ) -> int:
        """Replay the bag (again and again with ``loop``) until done or ``stop`` is set.

        Returns:
            The number of messages published.

        Raises:
            BagError: the bag is damaged (see :meth:`BagReader.messages`).
        """
        stop = stop or threading.Event()
        start_ns = self.reader.start_ns + int(start_offset_s * _NS)
        while not stop.is_set():
            wall0 = time.monotonic()
            for m in self._messages(start_ns):
                due = wall0 + (m.log_ns - start_ns) / _NS / rate
                self._wait_until(due, m.log_ns, rate, stop)
                if stop.is_set():
                    break
                self._publish_clock(m.log_ns)
                self._pubs[m.topic].publish(m.data)
                self.published += 1
            if not loop:
                break
        return self.published


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The ``tipover play`` options."""
    parser.add_argument("bag", help="bag directory (or .mcap file)")
    parser.add_argument("--rate", type=float, default=1.0, help="speed factor (default: 1)")
    parser.add_argument(
        "--start-offset",
        type=float,
        default=0.0,
        metavar="S",
        help="start this many seconds into the bag",
    )
    parser.add_argument("--loop", action="store_true", help="replay until Ctrl-C")
    which = parser.add_mutually_exclusive_group()
    which.add_argument("--topics", nargs="+", metavar="TOPIC", help="play only these topics")
    which.add_argument(
        "--inputs-only",
        action="store_true",
        help=f"play only the predictor's inputs ({', '.join(INPUT_TOPICS)})",
    )
    parser.add_argument(
        "--exclude", nargs="+", default=[], metavar="TOPIC", help="never play these topics"
    )
    parser.add_argument(
        "--clock",
        type=float,
        default=0.0,
        metavar="HZ",
        nargs="?",
        const=100.0,
        help="publish /clock from the bag's time at HZ (default 100 if given)",
    )
    parser.add_argument(
        "--delay",
        type=float,
        default=1.0,
        metavar="S",
        help="wait this long for discovery before playing (default: 1)",
    )
    parser.add_argument(
        "--namespace",
        type=namespace,
        default="/",
        help="play the project's topics in this namespace, e.g. /loader2 (default: %(default)s)",
    )
    parser.add_argument(
        "--wait-for",
        nargs="+",
        default=[],
        metavar="TOPIC",
        help=f"first wait (up to {_WAIT_FOR_S:.0f} s) until these played topics have a subscriber",
    )


def run(args: argparse.Namespace, context: Context | None = None) -> int:
    """``tipover play``: replay until the end (or Ctrl-C / SIGTERM); 1 on a bad bag."""
    if not (args.rate > 0.0 and args.start_offset >= 0.0 and args.clock >= 0.0):
        print("tipover play: --rate must be > 0, --start-offset and --clock >= 0", file=sys.stderr)
        return 2
    topics = list(INPUT_TOPICS) if args.inputs_only else args.topics
    stop = threading.Event()
    own = context is None
    if own:
        rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, lambda *_: stop.set())
    node = None
    try:
        with BagReader(args.bag) as reader:
            absent = [t for t in args.topics or () if t not in reader.topics]
            if absent:
                print(f"tipover play: {args.bag}: holds no {', '.join(absent)}", file=sys.stderr)
                return 1
            span = (reader.end_ns - reader.start_ns) * 1e-9
            if args.start_offset > span:
                print(f"tipover play: --start-offset {args.start_offset:g} s is past the end of "
                      f"{args.bag} ({span:.1f} s)", file=sys.stderr)  # fmt: skip
                return 2
            node = PlayerNode(
                reader, topics, args.exclude, args.clock, context=context, namespace=args.namespace
            )
            if not node.topics:
                print(f"tipover play: {args.bag}: nothing to play", file=sys.stderr)
                return 1
            unknown = [t for t in args.wait_for if t not in node.topics]
            if unknown:
                print(f"tipover play: --wait-for {' '.join(unknown)}: not played", file=sys.stderr)
                return 2
            missing = node.wait_for_subscribers(args.wait_for, _WAIT_FOR_S, stop)
            if missing:
                node.get_logger().warning(f"playing without subscribers on {', '.join(missing)}")
            stop.wait(args.delay)
            n = node.play(
                rate=args.rate, start_offset_s=args.start_offset, loop=args.loop, stop=stop
            )
            node.wait_for_delivery(_DRAIN_S)
            print(f"tipover play: {n} messages on {len(node.topics)} topics")
    except BagError as err:
        print(f"tipover play: {err}", file=sys.stderr)
        return 1
    finally:
        if node is not None:
            node.destroy_node()
        if own:
            rclpy.try_shutdown()
    return 0


def main(argv: list[str] | None = None) -> int:
    """``python -m tipover_predictor.bags.player BAG [options]``."""
    parser = argparse.ArgumentParser(prog="tipover play", description=__doc__.split("\n\n")[0])
    add_arguments(parser)
    return run(parser.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
