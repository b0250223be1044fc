"""The state publisher over DDS: robot_description for a late subscriber, frames, markers.

``/tf`` and ``/tf_static`` are received as ``tf2_msgs/TFMessage`` (here: the stand-in that
``scripts/setup.sh`` builds from ``ros2_ws/shims/tf2_msgs``; on a full ROS install, its own).
"""

from __future__ import annotations

import itertools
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
    """/tf and /tf_static themselves, composed from odom down to the grapple and the IMU."""
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState
    from tf2_msgs import msg as tf2_msgs

    from tipover_msgs_sim.msg import BaseState
    from tipover_ros import qos

    tf = probe.record(tf2_msgs.TFMessage, "/tf", QoSProfile(depth=100))
    joints = probe.record(JointState, "/joint_states", qos.STATE)
    bases = probe.record(BaseState, "/base/state", qos.STATE)
    launch.start("state_publisher", "tipover_sim.state_publisher", scenario=SCENARIO)
    launch.start("simulator", "tipover_sim.simulator_node", scenario=SCENARIO)

    def key(stamp) -> tuple[int, int]:
        return stamp.sec, stamp.nanosec

    def matched() -> list:
        """The /tf messages whose joint and base states the probe heard too (discovery lags)."""
        joint_keys = {key(m.header.stamp) for _, m in joints}
        base_keys = {key(m.header.stamp) for _, m in bases}
        return [m for _, m in tf if key(m.transforms[0].header.stamp) in joint_keys & base_keys]

    assert probe.spin_until(lambda: len(matched()) >= 10, TIMEOUT_S), launch.logs()
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)  # fmt: skip
    static = probe.record(tf2_msgs.TFMessage, "/tf_static", latched)  # late: latched
    assert probe.spin_until(lambda: static, 10.0), launch.logs()
    model = LogLoaderModel()
    by_stamp = {key(m.header.stamp): m for _, m in joints}
    base_by_stamp = {key(m.header.stamp): m for _, m in bases}
    checked = 0
    for msg in matched():
        stamp = key(msg.transforms[0].header.stamp)
        js, bs = by_stamp[stamp], base_by_stamp[stamp]
        q = np.array([0.0, bs.rear_edge_height, -bs.pitch, *js.position])
        pos = np.empty((4, 2))
        body_positions(model.mp, q, 1, pos)
        stamped = list(msg.transforms) + list(static[0][1].transforms)
        grapple = _pose_in_odom(stamped, description.GRAPPLE_FRAME)[:3, 3]
        np.testing.assert_allclose(grapple, [pos[3, 0], 0.0, pos[3, 1]], rtol=0, atol=TOL)
        imu = _pose_in_odom(stamped, description.IMU_FRAME)
        np.testing.assert_allclose(imu[:3, 3], [pos[0, 0], 0.0, pos[0, 1]], rtol=0, atol=TOL)
        assert imu[2, 0] == pytest.approx(-math.sin(bs.pitch), abs=TOL)  # the base's axes
        checked += 1
    assert checked >= 10


def _margin(stamp, rear: float, front: float, zmp_x: float, peak_pitch: float):
    from tipover_msgs_sim.msg import StabilityMargin

    return StabilityMargin(
        header=stamp, moment_margin_rear_fraction=rear, moment_margin_front_fraction=front,
        zmp_x=zmp_x, branch=StabilityMargin.BRANCH_HOLD, predicted_peak_pitch=peak_pitch,
        predicted_min_margin=min(rear, front),
    )  # fmt: skip


def test_markers_arrive_in_frames_of_the_urdf_and_take_the_margin_colours(launch, probe):
    """Margins published here come back as markers in URDF/TF frames, coloured by their margin."""
    import xml.etree.ElementTree as ET

    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from std_msgs.msg import Header
    from tf2_msgs.msg import TFMessage
    from visualization_msgs.msg import Marker, MarkerArray

    from tipover_msgs_sim.msg import StabilityMargin
    from tipover_ros import convert, qos
    from tipover_sim.markers import IDS

    markers = probe.record(MarkerArray, "/tipover/markers", qos.MARGIN)
    tf = probe.record(TFMessage, "/tf", QoSProfile(depth=100))
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)  # fmt: skip
    static = probe.record(TFMessage, "/tf_static", latched)
    pub = probe.node.create_publisher(StabilityMargin, "/tipover/margin", qos.MARGIN)
    launch.start("state_publisher", "tipover_sim.state_publisher", scenario=SCENARIO)
    launch.start("simulator", "tipover_sim.simulator_node", scenario=SCENARIO)
    assert probe.spin_until(lambda: pub.get_subscription_count() > 0 and tf, TIMEOUT_S), (
        launch.logs())  # fmt: skip
    t = 0.0
    sent = []

    def send() -> bool:
        nonlocal t
        t += 0.02  # the predictor's 50 Hz in margin stamps
        msg = _margin(Header(stamp=convert.s_to_stamp(t), frame_id="base_link"),
                      rear=0.25, front=1.0, zmp_x=2.0, peak_pitch=0.05)  # fmt: skip
        pub.publish(msg)
        sent.append(msg)
        probe.spin_for(0.02)
        return len(markers) >= 3 and bool(static)

    assert probe.spin_until(send, 30.0), launch.logs()
    # at most one array per 0.1 s of margin stamps: 10 Hz of the 50 Hz sent
    stamps = [convert.stamp_to_s(m.markers[0].header.stamp) for _, m in markers]
    assert all(b - a >= 0.1 - 1e-9 for a, b in itertools.pairwise(stamps))
    assert len(markers) < len(sent)
    urdf_links = {link.get("name") for link in ET.fromstring(
        description.urdf(load_scenario(SCENARIO).model())).iter("link")}  # fmt: skip
    tf_frames = {f for _, m in tf + static for ts in m.transforms
                 for f in (ts.header.frame_id, ts.child_frame_id)}  # fmt: skip
    array = markers[-1][1]
    by_id = {m.id: m for m in array.markers}
    assert set(by_id) == set(IDS.values())
    for m in array.markers:
        assert m.header.frame_id in urdf_links and m.header.frame_id in tf_frames, m
        assert m.action == Marker.ADD
    rear, front = by_id[IDS["rear_edge"]].color, by_id[IDS["front_edge"]].color
    assert (rear.r, rear.g) == pytest.approx((0.75, 0.25))
    assert (front.r, front.g) == pytest.approx((0.0, 1.0))
    assert by_id[IDS["rear_edge"]].pose.position.x < 0 < by_id[IDS["front_edge"]].pose.position.x
    # the ZMP 2 m forward of the rear edge, which stands near odom's origin at rest
    assert by_id[IDS["zmp"]].pose.position.x == pytest.approx(2.0, abs=0.05)
    assert by_id[IDS["ghost"]].color.a < 1.0
