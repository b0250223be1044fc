"""Scenario player node ``tipover_scenario_player``: a scripted operator on the valves.

Publishes the scenario's valve commands (``tipover_core.scenarios``) at ``rate_hz`` on
``valves/boom`` and ``valves/stick`` (ValveCommand; relative names, which a namespace
moves). The script's time starts at the first
tick at which both topics have ``min_subscribers`` subscribers (``tipover run``: the simulator,
the predictor and a recorder that must see every command the predictor sees; after ``wait_s``
one is enough), and runs on the node's clock
(simulated time with ``use_sim_time``). At the end it sends neutral and exits, unless ``loop``
restarts the script.

Run: ``python -m tipover_sim.scenario_player --ros-args -p scenario:=pick_and_place``.
"""

from __future__ import annotations

import sys

from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.task import Future

from tipover_core.frames import FUNCTION_NAMES
from tipover_core.scenarios import load_scenario
from tipover_msgs_sim.msg import ValveCommand
from tipover_ros import qos
from tipover_ros.node_support import POSITIVE, declare, require, run_node
from tipover_ros.subscriber_gate import SubscriberGate
from tipover_sim import messages


class ScenarioPlayer(Node):
    """Plays one scenario's valve script; ``finished`` completes when it has ended."""

    def __init__(self, **kwargs) -> None:
        """Load the scenario named by the parameters; ``kwargs`` go to ``Node``."""
        super().__init__("tipover_scenario_player", **kwargs)
        self.add_on_set_parameters_callback(require({"rate_hz": POSITIVE}))
        name = declare(self, "scenario", "pick_and_place", "bundled scenario name or YAML path")
        self._scenario = load_scenario(name)
        self._loop = declare(self, "loop", False, "restart the script when it ends")
        rate_hz = declare(self, "rate_hz", 50.0, "command rate [Hz]")
        self._pubs = [
            self.create_publisher(ValveCommand, f"valves/{f}", qos.VALVE) for f in FUNCTION_NAMES
        ]
        self._gate = SubscriberGate.declared(self, self._pubs, 1, "per valve topic")
        self._start: float | None = None  # node-clock time of script time 0 [s]
        self.finished = Future()
        self.create_timer(1.0 / rate_hz, self._on_timer)

    def _on_timer(self) -> None:
        now = self.get_clock().now().nanoseconds * 1e-9
        if self._start is None:
            if not self._gate.check(now):
                return
            self._start = now
            self.get_logger().info(f"playing {self._scenario.name} ({self._scenario.duration} s)")
        t = now - self._start
        if t > self._scenario.duration and self._loop:
            self._start += self._scenario.duration
            t -= self._scenario.duration
        ended = t > self._scenario.duration
        valves = (0.0, 0.0) if ended else self._scenario.valves_at(t)
        for pub, spool in zip(self._pubs, valves, strict=True):
            pub.publish(messages.valve_command(spool, now))
        if ended and not self.finished.done():
            self.get_logger().info(f"{self._scenario.name} finished")
            self.finished.set_result(True)


def spin_until_finished(node: ScenarioPlayer) -> None:
    """Spin ``node`` until its script has ended (never, with ``loop``) or rclpy shuts down.

    Not ``rclpy.spin_until_future_complete``: its executor adds a done-callback to the future
    on every wake-up, and with ``loop`` the future never completes, so they pile up (~0.8
    MB/min at 50 Hz).
    """
    executor = SingleThreadedExecutor(context=node.context)
    executor.add_node(node)
    try:
        while node.context.ok() and not node.finished.done():
            executor.spin_once()
    finally:
        executor.shutdown()


def main(args: list[str] | None = None) -> int:
    """Play the scenario until it ends (or Ctrl-C); 1 on a bad scenario or parameter."""
    return run_node(ScenarioPlayer, args, spin_until_finished)


if __name__ == "__main__":
    sys.exit(main())
