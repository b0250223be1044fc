"""``tipover run`` starts the state publisher in the run's namespace (unless told not to).

While a short run plays, a probe in the test hears the machine's ``robot_description`` (latched)
and ``tipover/markers`` under the run's namespace, and ``/tf``.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = [pytest.mark.ros, pytest.mark.slow]

_SCENARIO = """\
name: short_hold
description: the arm held still
initial_pose: {boom: 0.9, stick: -2.2}
duration_s: 6.0
payload_kg: 5000.0
valves:
  - [0.0, 0.0, 0.0]
  - [6.0, 0.0, 0.0]
"""
NAMESPACE = "/loader7"
TIMEOUT_S = 180.0


def test_the_state_publisher_option():
    from tipover_predictor.launcher import add_arguments

    parser = argparse.ArgumentParser()
    add_arguments(parser)
    assert parser.parse_args([]).state_publisher is False
    assert parser.parse_args(["--state-publisher"]).state_publisher is True


def test_a_run_publishes_the_machine_and_its_markers_in_its_namespace(
    tmp_path: Path, ros_domain_id: int, probe
):
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from std_msgs.msg import String
    from tf2_msgs.msg import TFMessage
    from visualization_msgs.msg import MarkerArray

    from tipover_ros import qos

    scenario = tmp_path / "short_hold.yaml"
    scenario.write_text(_SCENARIO)
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)  # fmt: skip
    description = probe.record(String, f"{NAMESPACE}/robot_description", latched)
    markers = probe.record(MarkerArray, f"{NAMESPACE}/tipover/markers", qos.MARGIN)
    tf = probe.record(TFMessage, "/tf", QoSProfile(depth=100))
    run = subprocess.Popen(
        [sys.executable, "-m", "tipover_predictor", "run", "--scenario", str(scenario),
         "--domain-id", str(ros_domain_id), "--namespace", NAMESPACE, "--state-publisher"],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
    )  # fmt: skip
    try:
        heard = probe.spin_until(
            lambda: bool(description and markers and tf) or run.poll() is not None, TIMEOUT_S
        )
        output = run.communicate(timeout=TIMEOUT_S)[0]
    finally:
        if run.poll() is None:
            run.kill()
            run.wait()
    assert heard and description and markers and tf, output
    assert run.returncode == 0, output
    assert "<robot" in description[0][1].data
    assert {m.header.frame_id for m in markers[-1][1].markers} == {"base_link", "odom"}
