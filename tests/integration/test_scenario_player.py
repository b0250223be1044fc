"""The scenario player's start.

It waits for ``min_subscribers`` on both valve topics (so that a recorder hears every command
the predictor does), and after ``wait_s`` starts with one.
"""

from __future__ import annotations

import time

import pytest

pytestmark = pytest.mark.ros


def _spin(executor, seconds: float) -> None:
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        executor.spin_once(timeout_sec=0.01)


def _listen(node, got: list) -> None:
    from tipover_msgs_sim.msg import ValveCommand
    from tipover_sim import qos

    for topic in ("/valves/boom", "/valves/stick"):
        node.create_subscription(ValveCommand, topic, got.append, qos.VALVE)


@pytest.mark.parametrize("second_listener", [True, False], ids=["two", "one"])
def test_script_waits_for_the_second_subscriber(ros_context, second_listener):
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter

    from tipover_sim.scenario_player import ScenarioPlayer

    wait_s = 1.5
    player = ScenarioPlayer(
        context=ros_context,
        parameter_overrides=[
            Parameter("min_subscribers", value=2),
            Parameter("wait_s", value=wait_s),
        ],
    )
    probe = rclpy.create_node("player_probe", context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    for node in (player, probe):
        executor.add_node(node)
    got: list = []
    try:
        _listen(probe, got)
        _spin(executor, 0.5)
        assert not got, "the script started with one subscriber of two"
        started = time.monotonic()
        if second_listener:
            _listen(probe, [])
        while not got and time.monotonic() - started < wait_s + 2.0:
            executor.spin_once(timeout_sec=0.01)
        waited = time.monotonic() - started
        assert got, "the script never started"
        if second_listener:
            assert waited < 0.5 * wait_s  # at once when the second subscriber is there
        else:
            assert waited > 0.5 * wait_s  # only after wait_s with one subscriber (0.5 s spent)
    finally:
        executor.shutdown()
        player.destroy_node()
        probe.destroy_node()
