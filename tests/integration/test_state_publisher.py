"""The state publisher over DDS: robot_description for a late subscriber, frames of the machine.

The PyPI wheels carry no ``tf2_msgs``, so ``/tf`` itself cannot be received here: the frames are
checked on the transforms the node builds from the simulator's messages as received over DDS.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from tipover_core import description
from tipover_core.model import LogLoaderModel
from tipover_core.planar import body_positions
from tipover_core.scenarios import load_scenario

pytestmark = [pytest.mark.ros, pytest.mark.slow]

SCENARIO = "pick_and_place"
TIMEOUT_S = 180.0  # the simulator starts with numba compilation on a cold cache
TOL = 1e-9


def _matrix(transform) -> np.ndarray:
    """4×4 homogeneous matrix of a ``geometry_msgs/Transform``."""
    t, r = transform.translation, transform.rotation
    x, y, z, w = r.x, r.y, r.z, r.w
    m = np.eye(4)
    m[:3, :3] = [
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ]
    m[:3, 3] = [t.x, t.y, t.z]
    return m


def _pose_in_odom(stamped: list, frame: str) -> np.ndarray:
    """Compose the transforms from ``odom`` down to ``frame``."""
    by_child = {ts.child_frame_id: ts for ts in stamped}
    chain = []
    while frame != description.GROUND_FRAME:
        ts = by_child[frame]
        chain.append(_matrix(ts.transform))
        frame = ts.header.frame_id
    pose = np.eye(4)
    for m in reversed(chain):
        pose = pose @ m
    return pose


def test_robot_description_reaches_a_late_subscriber(launch, probe):
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from std_msgs.msg import String

    node = launch.start("state_publisher", "tipover_sim.state_publisher", scenario=SCENARIO)
    found = probe.spin_until(lambda: probe.node.count_publishers("/robot_description") > 0,
                             TIMEOUT_S)  # fmt: skip
    assert found, launch.logs()
    probe.spin_for(1.0)  # the node published right after creating the publisher: now it is old
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)  # fmt: skip
    received = probe.record(String, "/robot_description", latched)
    assert probe.spin_until(lambda: received, 10.0), launch.logs()
    model = load_scenario(SCENARIO).model()
    assert received[0][1].data == description.urdf(model)
    assert node.poll() is None, launch.logs()


def test_frames_put_the_grapple_where_the_model_does(launch, probe):
    from sensor_msgs.msg import JointState

    from tipover_msgs_sim.msg import BaseState
    from tipover_ros import qos
    from tipover_sim import transforms
    from tipover_sim.state_publisher import StatePublisherNode

    node = StatePublisherNode(context=probe.node.context)
    probe.executor.add_node(node)
    try:
        joints = probe.record(JointState, "/joint_states", qos.STATE)
        bases = probe.record(BaseState, "/base/state", qos.STATE)
        launch.start("simulator", "tipover_sim.simulator_node", scenario=SCENARIO)

        def pairs():
            by_stamp = {(m.header.stamp.sec, m.header.stamp.nanosec): m for _, m in joints}
            return [(by_stamp[k], b) for _, b in bases
                    if (k := (b.header.stamp.sec, b.header.stamp.nanosec)) in by_stamp]  # fmt: skip

        assert probe.spin_until(lambda: len(pairs()) >= 20, TIMEOUT_S), launch.logs()
        model = LogLoaderModel()
        static = transforms.fixed(description.joints(model), joints[0][1].header.stamp)
        for js, bs in pairs():
            assert bs.phase == 1, "the machine at rest pivots on its rear edge"
            stamped = node.moving_transforms(js, bs) + static
            assert all(ts.header.stamp == js.header.stamp for ts in stamped[: -len(static)])
            # the model's state, from the published fields by their documented meaning
            q = np.array([0.0, bs.rear_edge_height, -bs.pitch, *js.position])
            pos = np.empty((4, 2))
            body_positions(model.mp, q, 1, pos)
            grapple = _pose_in_odom(stamped, description.GRAPPLE_FRAME)[:3, 3]
            np.testing.assert_allclose(grapple, [pos[3, 0], 0.0, pos[3, 1]], rtol=0, atol=TOL)
            base = _pose_in_odom(stamped, description.BASE_FRAME)
            assert base[2, 3] == pytest.approx(bs.heave, abs=TOL)
            imu = _pose_in_odom(stamped, description.IMU_FRAME)[:3, 3]
            np.testing.assert_allclose(imu, [pos[0, 0], 0.0, pos[0, 1]], rtol=0, atol=TOL)
            # REP-103: pitch about +y, the x axis goes down by sin(pitch)
            assert base[2, 0] == pytest.approx(-math.sin(bs.pitch), abs=TOL)
    finally:
        probe.executor.remove_node(node)
        node.destroy_node()


def test_tf_over_dds_puts_the_grapple_where_the_model_does(launch, probe):
    """/tf and /tf_static themselves, where tf2_msgs is installed (a full ROS install)."""
    tf2_msgs = pytest.importorskip("tf2_msgs.msg", reason="tf2_msgs is not on PyPI")
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState

    from tipover_msgs_sim.msg import BaseState
    from tipover_ros import qos

    tf = probe.record(tf2_msgs.TFMessage, "/tf", QoSProfile(depth=100))
    joints = probe.record(JointState, "/joint_states", qos.STATE)
    bases = probe.record(BaseState, "/base/state", qos.STATE)
    launch.start("state_publisher", "tipover_sim.state_publisher", scenario=SCENARIO)
    launch.start("simulator", "tipover_sim.simulator_node", scenario=SCENARIO)
    assert probe.spin_until(lambda: len(tf) >= 20, TIMEOUT_S), launch.logs()
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)  # fmt: skip
    static = probe.record(tf2_msgs.TFMessage, "/tf_static", latched)  # late: latched
    assert probe.spin_until(lambda: static, 10.0), launch.logs()
    model = LogLoaderModel()
    by_stamp = {(m.header.stamp.sec, m.header.stamp.nanosec): m for _, m in joints}
    base_by_stamp = {(m.header.stamp.sec, m.header.stamp.nanosec): m for _, m in bases}
    checked = 0
    for _, msg in tf:
        stamp = msg.transforms[0].header.stamp
        key = (stamp.sec, stamp.nanosec)
        if key not in by_stamp or key not in base_by_stamp:
            continue
        js, bs = by_stamp[key], base_by_stamp[key]
        q = np.array([0.0, bs.rear_edge_height, -bs.pitch, *js.position])
        pos = np.empty((4, 2))
        body_positions(model.mp, q, 1, pos)
        grapple = _pose_in_odom(list(msg.transforms) + list(static[0][1].transforms),
                                description.GRAPPLE_FRAME)[:3, 3]  # fmt: skip
        np.testing.assert_allclose(grapple, [pos[3, 0], 0.0, pos[3, 1]], rtol=0, atol=TOL)
        checked += 1
    assert checked >= 10
