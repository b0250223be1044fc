"""A start gate on subscribers: hold a node's first message until its audience is there.

A DDS publisher's first messages reach only the subscriptions already matched with it. The
scenario player and the simulator therefore hold their start until each of their topics has
``min_subscribers`` subscribers (``tipover run`` counts the predictor, the simulator for the
valve commands, and with ``--record`` the recorder, so that the bag holds every input the
predictor had), and the predictor holds its inputs until its margins have theirs (with
``--record``: the recorder and the launcher's status line). If that takes longer than
``wait_s``, they start anyway with at least one subscriber (a warning says so); with
``min_subscribers`` 0 they start at once.
"""

from __future__ import annotations

from collections.abc import Sequence

from rclpy.node import Node
from rclpy.publisher import Publisher

from tipover_ros.node_support import declare


class SubscriberGate:
    """Opens once every publisher has ``min_subscribers`` subscribers, or after ``wait_s``.

    Args:
        node: the node that owns the publishers (for its log).
        publishers: the topics that must be heard.
        min_subscribers: subscribers per topic to wait for (0: open at once).
        wait_s: wall or node-clock seconds after the first subscriber at which one suffices.
    """

    def __init__(self, node: Node, publishers: Sequence[Publisher], min_subscribers: int,
                 wait_s: float) -> None:  # fmt: skip
        """Build the gate; see the class docstring for the arguments."""
        self._node = node
        self._publishers = list(publishers)
        self._min = min_subscribers
        self._wait_s = wait_s
        self._waiting_since: float | None = None
        self.is_open = min_subscribers <= 0

    @classmethod
    def declared(cls, node: Node, publishers: Sequence[Publisher], default: int,
                 audience: str) -> SubscriberGate:  # fmt: skip
        """The gate with its node parameters declared.

        They are ``min_subscribers`` (default ``default``; ``audience`` says what it counts)
        and ``wait_s`` (10 s).
        """
        return cls(
            node,
            publishers,
            declare(node, "min_subscribers", default, f"subscribers {audience} to wait for"),
            declare(node, "wait_s", 10.0, "then start with one subscriber [s]"),
        )

    def check(self, now: float) -> bool:
        """Whether the gate is open at ``now`` [s] (it stays open once opened)."""
        if self.is_open:
            return True
        have = min(pub.get_subscription_count() for pub in self._publishers)
        if have == 0:
            return False
        if self._waiting_since is None:
            self._waiting_since = now
        if have < self._min:
            if now - self._waiting_since < self._wait_s:
                return False
            self._node.get_logger().warning(
                f"{have} of {self._min} subscribers after {self._wait_s} s: starting anyway"
            )
        self.is_open = True
        return True
