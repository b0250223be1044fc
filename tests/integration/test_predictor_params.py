"""The predictor node's parameters against the one schema (``tipover_core.monitor_params``).

Every schema parameter is declared with its default, a description that gives its unit, and
its range where a ROS range can say it; the node declares nothing the schema lacks; a value
outside a range is refused at start.
"""

from __future__ import annotations

import math

import pytest

from tipover_core.monitor_params import BY_KEY, PARAMETERS

pytestmark = pytest.mark.ros

_ROS_OWN = {"use_sim_time", "start_type_description_service"}
"""Parameters rclpy declares on every node."""


@pytest.fixture
def node(ros_context):
    from tipover_predictor.predictor_node import PredictorNode

    n = PredictorNode(context=ros_context)
    yield n
    n.destroy_node()


def test_the_node_declares_exactly_the_schema(node):
    declared = set(node._parameters) - _ROS_OWN
    assert declared == {p.key for p in PARAMETERS}


def test_each_declaration_is_the_schemas(node):
    for p in PARAMETERS:
        value = node.get_parameter(p.key).value
        want = list(p.default) if isinstance(p.default, tuple) else p.default
        assert value == want, p.key
        if p.declared_by:  # the start gate's own descriptor
            continue
        d = node.describe_parameter(p.key)
        assert d.read_only, p.key
        assert d.description == p.described(), p.key
        if p.unit:
            assert f"[{p.unit}]" in d.description, p.key
        r = p.range
        if r is not None and isinstance(p.default, int):
            (ir,) = d.integer_range
            assert (ir.from_value, ir.to_value) == (r.low, r.high), p.key
        elif r is not None and (math.isfinite(r.low) or math.isfinite(r.high)):
            (fr,) = d.floating_point_range
            assert (fr.from_value, fr.to_value) == (r.low, r.high), p.key
        else:
            assert not d.floating_point_range and not d.integer_range, p.key


def test_the_pitch_sources_are_the_schemas_choices():
    from tipover_predictor.pitch_sources import PITCH_SOURCES

    assert tuple(PITCH_SOURCES) == BY_KEY["pitch_source"].choices


@pytest.mark.parametrize(
    ("key", "value", "says"),
    [
        ("horizon_s", 0.0, "horizon_s=0.0: expected a finite number > 0"),
        ("rate_hz", math.inf, "rate_hz=inf: expected a finite number > 0"),
        ("payload_band", 1.0, "payload_band=1.0: expected a number in [0, 1)"),
        ("pitch_source", "gps", "pitch_source='gps': expected one of ['imu', 'base_state']"),
        ("thresholds.release_s", -0.1, "out of range"),
        ("band_every", 0, "out of range"),
    ],
)
def test_a_value_outside_the_schema_is_refused_at_start(ros_context, key, value, says):
    from rclpy.exceptions import ParameterException

    from tipover_predictor.predictor_node import PredictorNode

    arg = f"{key}:={value}"
    with pytest.raises(ParameterException) as exc:
        PredictorNode(context=ros_context, cli_args=["--ros-args", "-p", arg]).destroy_node()
    assert says in str(exc.value)


def test_the_node_drives_the_core_loop(node):
    """One predictor loop: the node feeds the same class the offline evaluation does."""
    from tipover_core.loop import PredictorLoop
    from tipover_predictor.bags.evaluate import OfflinePredictor, Settings

    assert isinstance(node.loop, PredictorLoop)
    assert isinstance(OfflinePredictor(Settings(pitch_source="imu")).loop, PredictorLoop)
    assert node.loop.alert_heartbeat == BY_KEY["alert_heartbeat_s"].default
