"""The start gates of the scenario player and the simulator.

Each waits for ``min_subscribers`` on its topics (the valve commands; the joint states and the
IMU), so that a recorder hears every message the predictor does, and after ``wait_s`` starts
with one.
"""

from __future__ import annotations

import time

import pytest

pytestmark = pytest.mark.ros


def _spin(executor, seconds: float) -> None:
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        executor.spin_once(timeout_sec=0.01)


def _topics(kind: str) -> list[tuple[type, str, object]]:
    from sensor_msgs.msg import Imu, JointState

    from tipover_msgs_sim.msg import ValveCommand
    from tipover_sim import qos

    if kind == "player":
        return [(ValveCommand, t, qos.VALVE) for t in ("/valves/boom", "/valves/stick")]
    return [(JointState, "/joint_states", qos.STATE), (Imu, "/base/imu", qos.STATE)]


def _listen(node, kind: str, got: list) -> None:
    for msg_type, topic, profile in _topics(kind):
        node.create_subscription(msg_type, topic, got.append, profile)


def _node(kind: str, context, overrides):
    if kind == "player":
        from tipover_sim.scenario_player import ScenarioPlayer

        return ScenarioPlayer(context=context, parameter_overrides=overrides)
    from tipover_sim.simulator_node import SimulatorNode

    return SimulatorNode(context=context, parameter_overrides=overrides)


@pytest.mark.parametrize("kind", ["player", "simulator"])
@pytest.mark.parametrize("second_listener", [True, False], ids=["two", "one"])
def test_start_waits_for_the_second_subscriber(ros_context, kind, second_listener):
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter

    wait_s = 1.5
    gate = [Parameter("min_subscribers", value=2), Parameter("wait_s", value=wait_s)]
    node = _node(kind, ros_context, gate)
    probe = rclpy.create_node("gate_probe", context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    for n in (node, probe):
        executor.add_node(n)
    got: list = []
    try:
        _listen(probe, kind, got)
        _spin(executor, 0.5)
        assert not got, "started with one subscriber of two"
        started = time.monotonic()
        if second_listener:
            _listen(probe, kind, [])
        while not got and time.monotonic() - started < wait_s + 2.0:
            executor.spin_once(timeout_sec=0.01)
        waited = time.monotonic() - started
        assert got, "never started"
        if second_listener:
            assert waited < 0.5 * wait_s  # at once when the second subscriber is there
        else:
            assert waited > 0.5 * wait_s  # only after wait_s with one subscriber (0.5 s spent)
    finally:
        executor.shutdown()
        node.destroy_node()
        probe.destroy_node()


def test_simulator_starts_at_once_by_default(ros_context):
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    node = _node("simulator", ros_context, [])
    probe = rclpy.create_node("gate_probe", context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    for n in (node, probe):
        executor.add_node(n)
    got: list = []
    try:
        _spin(executor, 0.3)  # publishing already, to nobody
        _listen(probe, "simulator", got)
        started = time.monotonic()
        while not got and time.monotonic() - started < 2.0:
            executor.spin_once(timeout_sec=0.01)
        assert got, "the simulator did not publish"
        assert node._stepper.t > 0.25  # its time ran before anyone listened
    finally:
        executor.shutdown()
        node.destroy_node()
        probe.destroy_node()
