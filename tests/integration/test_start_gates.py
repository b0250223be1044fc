"""The start gates of the scenario player, the simulator and the predictor.

Each waits for ``min_subscribers`` on its topics (the valve commands; the joint states and the
IMU; the margins), so that a recorder hears every message the predictor does and every answer
it gives, and after ``wait_s`` starts with one.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from contextlib import contextmanager

import pytest

pytestmark = pytest.mark.ros


def _listen(probe, kind: str) -> list[list]:
    """Subscribe the probe to the node's topics; the lists fill with what arrives."""
    from sensor_msgs.msg import Imu, JointState

    from tipover_msgs_sim.msg import ValveCommand
    from tipover_ros import qos

    if kind == "player":
        topics = [(ValveCommand, t, qos.VALVE) for t in ("/valves/boom", "/valves/stick")]
    else:
        topics = [(JointState, "/joint_states", qos.STATE), (Imu, "/base/imu", qos.STATE)]
    return [probe.record(msg_type, topic, profile) for msg_type, topic, profile in topics]


@contextmanager
def _under_test(probe, kind: str, overrides) -> Iterator[object]:
    """The player or the simulator, spun by the probe's executor."""
    from tipover_sim.scenario_player import ScenarioPlayer
    from tipover_sim.simulator_node import SimulatorNode

    node_class = ScenarioPlayer if kind == "player" else SimulatorNode
    node = node_class(context=probe.node.context, parameter_overrides=overrides)
    probe.executor.add_node(node)
    try:
        yield node
    finally:
        probe.executor.remove_node(node)
        node.destroy_node()


@pytest.mark.parametrize("kind", ["player", "simulator"])
@pytest.mark.parametrize("second_listener", [True, False], ids=["two", "one"])
def test_start_waits_for_the_second_subscriber(probe, kind, second_listener):
    from rclpy.parameter import Parameter

    wait_s = 1.5
    gate = [Parameter("min_subscribers", value=2), Parameter("wait_s", value=wait_s)]
    with _under_test(probe, kind, gate):
        got = _listen(probe, kind)
        probe.spin_for(0.5)
        assert not any(got), "started with one subscriber of two"
        started = time.monotonic()
        if second_listener:
            _listen(probe, kind)
        assert probe.spin_until(lambda: any(got), wait_s + 2.0), "never started"
        waited = time.monotonic() - started
        if second_listener:
            assert waited < 0.5 * wait_s  # at once when the second subscriber is there
        else:
            assert waited > 0.5 * wait_s  # only after wait_s with one subscriber (0.5 s spent)


def test_simulator_starts_at_once_by_default(probe):
    with _under_test(probe, "simulator", []) as node:
        probe.spin_for(0.3)  # publishing already, to nobody
        got = _listen(probe, "simulator")
        assert probe.spin_until(lambda: any(got), 2.0), "the simulator did not publish"
        assert node._stepper.t > 0.25  # its time ran before anyone listened


@pytest.mark.parametrize("second_listener", [True, False], ids=["two", "one"])
def test_predictor_takes_inputs_once_its_margins_have_their_audience(probe, second_listener):
    from rclpy.parameter import Parameter

    from tipover_msgs_sim.msg import StabilityMargin
    from tipover_predictor.predictor_node import PredictorNode
    from tipover_ros import qos

    wait_s = 1.5
    gate = [Parameter("min_subscribers", value=2), Parameter("wait_s", value=wait_s)]
    node = PredictorNode(context=probe.node.context, parameter_overrides=gate)
    probe.executor.add_node(node)
    try:

        def subscribed() -> bool:
            return probe.node.count_subscribers("/joint_states") > 0

        probe.record(StabilityMargin, "/tipover/margin", qos.MARGIN_ANY)
        probe.spin_for(0.5)
        assert not subscribed(), "took inputs with one subscriber of its margins of two"
        started = time.monotonic()
        if second_listener:
            probe.record(StabilityMargin, "/tipover/margin", qos.MARGIN_ANY)
        assert probe.spin_until(subscribed, wait_s + 2.0), "never took inputs"
        waited = time.monotonic() - started
        if second_listener:
            assert waited < 0.5 * wait_s
        else:
            assert waited > 0.5 * wait_s
    finally:
        probe.executor.remove_node(node)
        node.destroy_node()
