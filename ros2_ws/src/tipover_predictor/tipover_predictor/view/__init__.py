"""``tipover view``: the operator view in a browser, live from the predictor's topics.

:mod:`~tipover_predictor.view.node` subscribes the topics into a
:class:`~tipover_predictor.view.state.ViewState`; :mod:`~tipover_predictor.view.server`
serves the page (``static/``: HTML, JS, CSS; no build step, nothing fetched from elsewhere)
and a Server-Sent-Events stream of the state; :mod:`~tipover_predictor.view.geometry` draws
the machine from the model. The page shows STALE when no margin arrived for 0.5 s (on the
server's clock and on its own), when the predictor says STALE, or when the stream is lost.
"""

from __future__ import annotations

import argparse


def _port(text: str) -> int:
    """A TCP port, 0 for any free one."""
    if not text.isdigit() or int(text) > 65535:
        raise argparse.ArgumentTypeError(f"expected a port in 0..65535, got {text!r}")
    return int(text)


def _run(args: argparse.Namespace) -> int:
    from tipover_predictor.view.node import main

    return main(args.host, args.port, args.namespace)


def add_view_command(commands: argparse._SubParsersAction) -> None:
    """Register ``view`` on the ``tipover`` command (rclpy is imported only when it runs)."""
    p = commands.add_parser("view", help="operator view in a browser (serves a page)")
    p.add_argument("--port", type=_port, default=8080, help="TCP port, 0: any free (8080)")
    p.add_argument(
        "--host", default="127.0.0.1", help="address to listen on (127.0.0.1: this machine only)"
    )
    p.add_argument("--namespace", default="/", help="ROS namespace of the topics (/)")
    p.set_defaults(func=_run)


__all__ = ["add_view_command"]
