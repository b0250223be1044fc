"""The recorder counts what it loses (issue #17, item 5).

A numbered publisher (std_msgs/UInt64, the count in ``data``) sends a burst faster than the
recorder can take it, into a deliberately short subscription history (``history_depth:=1``):
messages are lost in DDS, and the loss the recorder reports (its log line and the bag's
``custom_data``) must equal the numbers missing from the bag. Before the fix it printed
"0 dropped" whatever it lost.
"""

from __future__ import annotations

import json
import signal
import time

import pytest
import yaml

pytestmark = pytest.mark.ros

N = 3000
DISCOVERY_TIMEOUT_S = 20.0


def test_reported_loss_equals_the_gaps_in_the_bag(tmp_path, processes, ros_context):
    import rclpy
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rosbags.highlevel import AnyReader
    from std_msgs.msg import UInt64

    bag = tmp_path / "bag"
    node = rclpy.create_node("numbered_publisher", context=ros_context)
    try:
        pub = node.create_publisher(
            UInt64, "/numbered", QoSProfile(depth=N, reliability=ReliabilityPolicy.RELIABLE)
        )
        rec = processes.start(
            "recorder", "tipover_predictor.bags.recorder_node",
            output=str(bag), topics="/numbered", history_depth=1,
        )  # fmt: skip
        deadline = time.monotonic() + DISCOVERY_TIMEOUT_S
        while pub.get_subscription_count() == 0:
            assert time.monotonic() < deadline, processes.logs()
            time.sleep(0.02)
        time.sleep(0.5)
        pub.publish(UInt64(data=0))  # alone: the numbers before a first message are not seen
        time.sleep(0.5)
        for i in range(1, N):  # as fast as Python publishes: faster than the recorder takes them
            pub.publish(UInt64(data=i))
        time.sleep(1.0)
        pub.publish(UInt64(data=N))  # after a pause: a loss at the end of the burst shows too
        time.sleep(1.5)
        rec.send_signal(signal.SIGINT)
        assert rec.wait(timeout=15) == 0, processes.logs()
    finally:
        node.destroy_node()
    with AnyReader([bag]) as reader:
        got = [reader.deserialize(raw, c.msgtype).data for c, _, raw in reader.messages()]
    assert got == sorted(got) and got[0] == 0 and got[-1] == N
    missing = N + 1 - len(got)
    custom = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"][
        "custom_data"
    ]
    by_topic = json.loads(custom["dropped_by_topic"])
    log = processes.log("recorder")
    print(f"\n{missing} of {N + 1} missing from the bag; recorder reported {by_topic}")
    assert missing > 0, "the burst lost nothing: the test did not exercise the count"
    assert int(custom["dropped"]) == missing
    assert by_topic["/numbered"]["sequence_gaps"] == missing
    assert f"{missing} dropped" in log
