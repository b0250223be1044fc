"""One machine builder (``tipover_core.scenarios.build_machine``) behind every entry point.

Each entry point's machine is compared with ``Scenario.model()`` by its packed parameters
(``model.mp``, what the compiled kernels see) and hydraulics (``model.hp``).
"""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from tipover_core.model import LogLoaderModel
from tipover_core.scenarios import build_machine, bundled_scenarios, load_scenario

SCENARIOS = bundled_scenarios()


def _same(a: LogLoaderModel, b: LogLoaderModel) -> None:
    np.testing.assert_array_equal(a.mp, b.mp)
    np.testing.assert_array_equal(a.hp, b.hp)


@pytest.mark.parametrize("name", SCENARIOS)
def test_the_builder_gives_the_scenarios_machine(name):
    sc = load_scenario(name)
    _same(build_machine(name), sc.model())
    _same(build_machine(sc), sc.model())


def test_the_scenarios_with_machine_sections_differ_from_the_bundled_machine():
    # otherwise the tests below could not tell a dropped `machine:` section
    bundled = LogLoaderModel()
    for name in ("soft_ground", "backward_tip"):
        assert load_scenario(name).machine
        assert not np.array_equal(build_machine(name).mp, bundled.mp), name


def test_without_a_scenario_it_is_the_bundled_machine():
    _same(build_machine(), LogLoaderModel())
    _same(build_machine(None, ""), LogLoaderModel())


def test_explicit_overrides_win_over_the_scenario():
    m = build_machine("soft_ground", payload_mass=1000.0, k_front=2.0e6)
    assert m.params.payload_mass == 1000.0
    assert m.params.suspension.k_front == 2.0e6
    assert m.params.suspension.k_rear == 1.75e6  # soft_ground.yaml


@pytest.fixture
def machine_yaml(tmp_path):
    """The bundled machine YAML with x0 = 0.6 m and a 1,500 kg payload."""
    from importlib import resources

    data = yaml.safe_load(
        resources.files("tipover_core.data").joinpath("log_loader.yaml").read_text()
    )
    data["suspension"]["natural_length"] = 0.6
    data["payload"]["mass"] = 1500.0
    path = tmp_path / "machine.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_the_scenarios_sections_merge_onto_a_given_machine_yaml(machine_yaml):
    path = machine_yaml
    m = build_machine("soft_ground", path)
    s = m.params.suspension
    assert s.natural_length == 0.6  # from the YAML
    assert s.k_rear == s.k_front == 1.75e6  # from the scenario
    _same(build_machine(None, path), LogLoaderModel(path))


# ------------------------------------------------------------------ the ROS entry points
@pytest.mark.ros
@pytest.mark.parametrize("name", SCENARIOS)
def test_the_simulator_node_runs_the_scenarios_machine(ros_context, name):
    from rclpy.parameter import Parameter

    from tipover_sim.simulator_node import SimulatorNode

    node = SimulatorNode(
        context=ros_context, parameter_overrides=[Parameter("scenario", value=name)]
    )
    try:
        _same(node._model, load_scenario(name).model())
    finally:
        node.destroy_node()


@pytest.mark.ros
@pytest.mark.parametrize("name", SCENARIOS)
def test_the_state_publisher_describes_the_scenarios_machine(ros_context, name):
    """Its URDF and frames come from the machine the simulator runs (soft_ground's springs…)."""
    from rclpy.parameter import Parameter

    from tipover_sim.state_publisher import StatePublisherNode

    node = StatePublisherNode(
        context=ros_context, parameter_overrides=[Parameter("scenario", value=name)]
    )
    try:
        _same(node._model, load_scenario(name).model())
    finally:
        node.destroy_node()


@pytest.mark.ros
def test_simulator_parameters_override_the_scenarios_machine(ros_context):
    from rclpy.parameter import Parameter

    from tipover_sim.simulator_node import SimulatorNode

    overrides = [
        Parameter("scenario", value="soft_ground"),
        Parameter("payload_kg", value=1200.0),
        Parameter("k_rear", value=2.5e6),
    ]
    node = SimulatorNode(context=ros_context, parameter_overrides=overrides)
    try:
        _same(node._model, load_scenario("soft_ground").model(payload_mass=1200.0, k_rear=2.5e6))
    finally:
        node.destroy_node()


@pytest.mark.ros
def test_predictor_node_and_offline_evaluation_build_the_same_machine(ros_context, machine_yaml):
    from rclpy.parameter import Parameter

    from tipover_predictor.bags.evaluate import OfflinePredictor, Settings
    from tipover_predictor.predictor_node import PredictorNode

    path = machine_yaml
    expected = build_machine(machine_yaml=path)
    assert expected.params.payload_mass == 1500.0
    _same(
        OfflinePredictor(Settings(machine_yaml=str(path), pitch_source="imu")).monitor.model,
        expected,
    )
    node = PredictorNode(
        context=ros_context, parameter_overrides=[Parameter("machine_yaml", value=str(path))]
    )
    try:
        _same(node.monitor.model, expected)
    finally:
        node.destroy_node()
