"""``tipover watch``: the predictor's level, one line per change (STALE if it dies or stalls).

The checks are :class:`tipover_predictor.watch.TipoverWatch`'s (``docs/consumer.md``); rclpy
is imported only when the command runs.
"""

from __future__ import annotations

import argparse
import time
from typing import Any

from tipover_core.alerts import AlertLevel
from tipover_predictor.arg_types import namespace

LEVEL_NAMES = tuple(level.name for level in AlertLevel)  # by value, as TipoverAlert.LEVEL_*


def _stale_after_ms(text: str) -> float:
    """``--stale-after-ms``: a watchdog no shorter than the predictor's offered deadline."""
    from tipover_ros.qos import MARGIN_DEADLINE_S

    least = MARGIN_DEADLINE_S * 1e3
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not value >= least:
        raise argparse.ArgumentTypeError(
            f"expected a number >= {least:g} (the margin's offered deadline) [ms], got {text!r}"
        )
    return value


def add_watch_command(commands: Any) -> None:
    """Register ``tipover watch`` on the ``tipover`` sub-command parser."""
    p = commands.add_parser("watch", help="print the predictor's level; STALE if it dies")
    p.add_argument(
        "--namespace", type=namespace, default="/", help="the machine's namespace (%(default)s)"
    )
    p.add_argument(
        "--stale-after-ms",
        type=_stale_after_ms,
        help="no margin for this long is STALE [ms] (default: 250, watch.STALE_AFTER_S)",
    )
    p.add_argument(
        "--fail-on",
        choices=LEVEL_NAMES,
        help="exit 1 once the level reaches this or a higher one (after the first margin)",
    )
    p.add_argument("--duration", type=float, help="exit 0 after this long [s] (default: never)")
    p.set_defaults(func=_watch)


def _watch(args: argparse.Namespace) -> int:
    """``tipover watch``: one line per level change; see :func:`add_watch_command`."""
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.node import Node

    from tipover_predictor.watch import STALE, STALE_AFTER_S, TipoverWatch

    rclpy.init()
    node = Node("tipover_watch", namespace=args.namespace, start_parameter_services=False)
    fail_on = None if args.fail_on is None else LEVEL_NAMES.index(args.fail_on)
    failed = False
    seen_margin = False

    def on_change(level: int, reason: str) -> None:
        nonlocal failed, seen_margin
        stamp = time.strftime("%H:%M:%S")
        print(f"{stamp} {LEVEL_NAMES[level]}: {reason}", flush=True)
        seen_margin = seen_margin or level != STALE
        failed = failed or (fail_on is not None and seen_margin and level >= fail_on)

    end = None if args.duration is None else time.monotonic() + args.duration
    try:
        stale_after_s = STALE_AFTER_S if args.stale_after_ms is None else args.stale_after_ms * 1e-3
        TipoverWatch(node, on_change, stale_after_s)
        print(f"{time.strftime('%H:%M:%S')} STALE: no margin yet", flush=True)
        while not failed and (end is None or time.monotonic() < end):
            rclpy.spin_once(node, timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 1 if failed else 0
