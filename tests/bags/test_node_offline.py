"""The predictor node and the offline evaluation are one loop: same messages, same answers.

The node is fed a bag's messages straight into its callbacks, in log order (no DDS, so no
race of deliveries), on a simulated clock that never runs: like the evaluation, it then has no
arrival clock and no timer ticks. Every margin and alert it publishes must be the
evaluation's, bit for bit (``cycle_time``, wall time, aside).
"""

from __future__ import annotations

from types import SimpleNamespace

import pytest

pytestmark = pytest.mark.ros


def test_the_node_fed_a_bag_publishes_the_offline_cycles(ros_context, short_bag):
    from rclpy.parameter import Parameter

    from tipover_predictor import messages
    from tipover_predictor.bags.compare import fields_equal
    from tipover_predictor.bags.evaluate import Settings, evaluate_bag
    from tipover_predictor.bags.reader import BagReader
    from tipover_predictor.bags.topics import IMU_TOPIC, JOINT_TOPIC, VALVE_TOPICS
    from tipover_predictor.bags.types import from_ros, project_typestore
    from tipover_predictor.predictor_node import PredictorNode

    node = PredictorNode(context=ros_context,
                         parameter_overrides=[Parameter("use_sim_time", value=True)])  # fmt: skip
    margins, alerts = [], []
    node._pub_margin = SimpleNamespace(publish=margins.append)
    node._pub_alert = SimpleNamespace(publish=alerts.append)
    try:
        with BagReader(short_bag) as r:
            for m in r.messages([JOINT_TOPIC, IMU_TOPIC, *VALVE_TOPICS]):
                msg = r.decode(m)
                if m.topic == JOINT_TOPIC:
                    node._on_joint_state(msg)
                elif m.topic == IMU_TOPIC:
                    node._on_pitch(msg)
                else:
                    node._on_valve(VALVE_TOPICS.index(m.topic), msg)
    finally:
        node.destroy_node()
    ev = evaluate_bag(short_bag, settings=Settings(pitch_source="imu"))
    store = project_typestore()

    def rosbags(msg, msgtype):
        return from_ros(msg, msgtype, store)

    offline = [messages.stability_margin(c.out, c.time) for c in ev.cycles]
    offline_alerts = [messages.tipover_alert(c.out, c.time) for c in ev.cycles if c.alert]
    assert len(margins) == len(offline) > 100
    margin_type, alert_type = (
        "tipover_msgs_sim/msg/StabilityMargin",
        "tipover_msgs_sim/msg/TipoverAlert",
    )
    for a, b in zip(offline, margins, strict=True):
        assert fields_equal(rosbags(a, margin_type), b)
    assert len(alerts) == len(offline_alerts) > 1
    for a, b in zip(offline_alerts, alerts, strict=True):
        assert fields_equal(rosbags(a, alert_type), b)
