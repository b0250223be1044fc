"""View node ``tipover_view``: the predictor's outputs and the machine's pose, into a ViewState.

Subscribes, relative to its namespace: ``tipover/margin`` (StabilityMargin), ``tipover/alert``
(TipoverAlert, latched), ``joint_states`` (boom and stick angles) and ``base/state``
(BaseState, for the side view; without it the margin's pitch is drawn). The HTTP side is
:mod:`tipover_predictor.view.server`; ``tipover view`` runs both (:func:`main`).
"""

from __future__ import annotations

import sys
from typing import Any

import rclpy
from rclpy.node import Node
from sensor_msgs.msg import JointState

from tipover_core.frames import JOINT_NAMES
from tipover_core.model import LogLoaderModel
from tipover_msgs_sim.msg import BaseState, StabilityMargin, TipoverAlert
from tipover_predictor.echo import message_to_data
from tipover_predictor.view.server import ViewServer
from tipover_predictor.view.state import ViewState
from tipover_ros import qos
from tipover_ros.node_support import run_node


class ViewNode(Node):
    """Feeds ``state`` from the topics; ``kwargs`` go to ``Node`` (e.g. ``namespace``)."""

    def __init__(self, state: ViewState, **kwargs: Any) -> None:
        """Subscribe the four topics."""
        super().__init__("tipover_view", start_parameter_services=False, **kwargs)
        self.state = state
        self.create_subscription(
            StabilityMargin, "tipover/margin", lambda m: state.set_margin(message_to_data(m)),
            qos.MARGIN_ANY,
        )  # fmt: skip
        self.create_subscription(
            TipoverAlert, "tipover/alert", lambda m: state.set_alert(message_to_data(m)),
            qos.ALERT_ANY,
        )  # fmt: skip
        self.create_subscription(
            BaseState, "base/state", lambda m: state.set_base(message_to_data(m)), qos.STATE
        )
        self.create_subscription(JointState, "joint_states", self._on_joint_state, qos.STATE)

    def _on_joint_state(self, msg: JointState) -> None:
        names = list(msg.name)
        if all(n in names for n in JOINT_NAMES) and len(msg.position) == len(names):
            q4, q5 = (float(msg.position[names.index(n)]) for n in JOINT_NAMES)
            self.state.set_joints(q4, q5)


def main(host: str = "127.0.0.1", port: int = 8080, namespace: str = "/") -> int:
    """Serve the view at ``http://host:port/`` until Ctrl-C; prints the address when bound.

    Raises:
        OSError: the address cannot be bound (e.g. the port is taken).
    """
    state = ViewState(LogLoaderModel())

    def serve(node: Node) -> None:
        server = ViewServer(state, host, port, node.get_namespace())
        server.start()
        print(f"tipover view: {server.url} (namespace {node.get_namespace()})", flush=True)
        try:
            rclpy.spin(node)
        finally:
            server.stop()

    return run_node(lambda: ViewNode(state, namespace=namespace), ["tipover view"], serve)


if __name__ == "__main__":
    sys.exit(main())
