"""Core results to messages and back, REP-103 signs, stamps (no DDS needed).

The conversions live in three modules by the package that owns each message type:
``tipover_ros.convert`` (standard messages), ``tipover_sim.messages`` and
``tipover_predictor.messages``.
"""

from __future__ import annotations

import dataclasses
import math
import re
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from tipover_core.alerts import AlertLevel
from tipover_core.frames import FUNCTION_NAMES, JOINT_NAMES
from tipover_core.model import LogLoaderModel
from tipover_core.monitor import Monitor
from tipover_core.stepper import MachineStepper

pytestmark = pytest.mark.ros  # needs the built messages


@pytest.fixture(scope="module")
def cv():
    """The three conversion modules as one namespace, imported once the ros marker passed."""
    from tipover_predictor import messages
    from tipover_ros import convert
    from tipover_sim import messages as sim_messages

    return SimpleNamespace(**{**vars(convert), **vars(sim_messages), **vars(messages)})


@pytest.fixture(scope="module")
def model() -> LogLoaderModel:
    return LogLoaderModel()


@pytest.fixture(scope="module")
def at_rest(model):
    stepper = MachineStepper(model, 0.9, -2.2)
    stepper.advance(0.05)
    return stepper.snapshot()


@pytest.fixture(scope="module")
def moving(model):
    """Boom down, stick out for 1.5 s: the base pitches and heaves."""
    stepper = MachineStepper(model, 0.9, -2.2)
    stepper.set_valves([-0.4, 1.0])
    stepper.advance(1.5)
    return stepper


def _rotation(qx: float, qy: float, qz: float, qw: float) -> np.ndarray:
    """Rotation matrix of a unit quaternion (body to world)."""
    return np.array(
        [
            [1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - qz * qw), 2 * (qx * qz + qy * qw)],
            [2 * (qx * qy + qz * qw), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - qx * qw)],
            [2 * (qx * qz - qy * qw), 2 * (qy * qz + qx * qw), 1 - 2 * (qx * qx + qy * qy)],
        ]
    )


@pytest.mark.parametrize("t", [0.0, 0.5, 12.345678901, 1797242145.504939795, 3.9999999999])
def test_seconds_round_trip_through_stamps(cv, t):
    stamp = cv.s_to_stamp(t)
    assert 0 <= stamp.nanosec < 1_000_000_000
    assert cv.stamp_to_s(stamp) == pytest.approx(t, abs=1e-6)


def test_nanoseconds_round_trip_exactly(cv):
    ns = 1_797_242_145_504_939_795
    stamp = cv.ns_to_stamp(ns)
    assert (stamp.sec, stamp.nanosec) == (1_797_242_145, 504_939_795)
    assert cv.stamp_to_ns(stamp) == ns


def test_joint_state_carries_arm_and_cylinder_torques(cv, at_rest):
    msg = cv.joint_state(at_rest, 2.5)
    assert list(msg.name) == list(JOINT_NAMES)
    assert list(msg.position) == pytest.approx(at_rest.q[3:5])
    assert list(msg.velocity) == pytest.approx(at_rest.qd[3:5])
    assert list(msg.effort) == pytest.approx(at_rest.joint_torques)
    assert cv.stamp_to_s(msg.header.stamp) == pytest.approx(2.5)


def test_imu_at_rest_reads_gravity_up_and_the_pitch(cv, at_rest, model):
    g = model.params.gravity
    msg = cv.imu(at_rest, 1.0, g)
    q3 = at_rest.q[2]
    acc = msg.linear_acceleration
    assert msg.header.frame_id == "imu_link"  # fixed on base_link, same axes
    # Specific force at rest: +g along world up, seen from a base pitched by q3 (nose up).
    assert acc.z == pytest.approx(g * math.cos(q3), abs=1e-3)
    assert acc.x == pytest.approx(g * math.sin(q3), abs=1e-3)
    assert acc.y == 0.0
    o = msg.orientation
    world_up_in_body = _rotation(o.x, o.y, o.z, o.w).T @ np.array([0.0, 0.0, 1.0])
    assert world_up_in_body * g == pytest.approx([acc.x, acc.y, acc.z], abs=1e-3)


def test_imu_signs_follow_rep103(cv, at_rest, model):
    """Nose up by 0.2 rad (core q3 > 0) is a negative REP-103 pitch about +y."""
    snap = dataclasses.replace(
        at_rest,
        q=np.array([0.0, 0.45, 0.2, 0.9, -2.2]),
        qd=np.array([0.0, 0.0, 0.3, 0.0, 0.0]),
        base_com_acc=np.array([2.0, 0.0]),
    )
    msg = cv.imu(snap, 0.0, 9.81)
    R = _rotation(msg.orientation.x, msg.orientation.y, msg.orientation.z, msg.orientation.w)
    nose = R @ np.array([1.0, 0.0, 0.0])
    assert nose[2] == pytest.approx(math.sin(0.2))  # the nose points up
    assert msg.angular_velocity.y == pytest.approx(-0.3)  # nose going up: negative about +y
    # 2 m/s² forward, 9.81 up in W, rotated into the pitched body.
    assert msg.linear_acceleration.x == pytest.approx(2.0 * math.cos(0.2) + 9.81 * math.sin(0.2))
    assert msg.linear_acceleration.z == pytest.approx(-2.0 * math.sin(0.2) + 9.81 * math.cos(0.2))
    _, q3, q3_rate = cv.pitch_from_imu(msg)
    assert (q3, q3_rate) == pytest.approx((0.2, 0.3))


@pytest.mark.parametrize(("roll", "yaw"), [(0.0, 0.0), (0.3, 0.7), (-0.5, -2.5)])
def test_pitch_from_an_imu_rolled_and_yawed(cv, roll, yaw):
    """The pitch of the orientation R = Rz(yaw) Ry(pitch) Rx(roll), whatever the roll and yaw."""
    from sensor_msgs.msg import Imu

    pitch = -0.2  # REP-103: nose up, core q3 = +0.2
    h = [0.5 * a for a in (roll, pitch, yaw)]
    cr, sr, cp, sp, cy, sy = (f(a) for a in h for f in (math.cos, math.sin))
    msg = Imu()
    msg.header.frame_id = "imu_link"
    o = msg.orientation
    o.x = sr * cp * cy - cr * sp * sy
    o.y = cr * sp * cy + sr * cp * sy
    o.z = cr * cp * sy - sr * sp * cy
    o.w = cr * cp * cy + sr * sp * sy
    nose = _rotation(o.x, o.y, o.z, o.w) @ np.array([1.0, 0.0, 0.0])
    assert nose[2] == pytest.approx(math.sin(0.2))  # the quaternion is the one meant
    assert cv.pitch_from_imu(msg)[1] == pytest.approx(0.2, abs=1e-12)


@pytest.mark.parametrize(
    ("quaternion", "covariance0", "match"),
    [((0.0, 0.0, 0.0, 1.0), -1.0, "orientation_covariance"),  # REP-145: no orientation
     ((0.0, 0.0, 0.0, 0.0), 0.0, "a unit quaternion"),
     ((0.0, 0.2, 0.0, 2.0), 0.0, "a unit quaternion")],
)  # fmt: skip
def test_an_imu_without_a_usable_orientation_is_rejected(cv, quaternion, covariance0, match):
    """Read as pitch 0 or scaled before: a WARNING for a whole bag from a doubled quaternion."""
    from sensor_msgs.msg import Imu

    from tipover_core.errors import StateError

    msg = Imu()
    msg.header.frame_id = "imu_link"
    o = msg.orientation
    o.x, o.y, o.z, o.w = quaternion
    msg.orientation_covariance[0] = covariance0
    with pytest.raises(StateError, match=match):
        cv.pitch_from_imu(msg)
    o.x, o.y, o.z, o.w = (0.0, 0.1 / math.sqrt(1.01), 0.0, 1.0 / math.sqrt(1.01))
    msg.orientation_covariance[0] = 0.0
    assert cv.pitch_from_imu(msg)[1] == pytest.approx(-2.0 * math.atan(0.1))


@pytest.mark.parametrize(("pitch_deg", "roll_deg"), [(100.0, 0.0), (-100.0, 0.0), (0.0, 180.0),
                                                    (60.0, 120.0)])  # fmt: skip
def test_an_imu_of_a_base_beyond_90_degrees_is_rejected(cv, pitch_deg, roll_deg):
    """Asin alone read a 100° pitch as 80°: an over-pitched or upside-down base is refused."""
    from sensor_msgs.msg import Imu

    from tipover_core.errors import StateError

    msg = Imu()
    hp, hr = math.radians(pitch_deg) / 2, math.radians(roll_deg) / 2
    msg.header.frame_id = "imu_link"
    o = msg.orientation  # roll about x, then pitch about y (REP-103)
    o.x, o.y, o.z, o.w = (math.sin(hr) * math.cos(hp), math.cos(hr) * math.sin(hp),
                          -math.sin(hr) * math.sin(hp), math.cos(hr) * math.cos(hp))  # fmt: skip
    with pytest.raises(StateError, match="less than 90"):
        cv.pitch_from_imu(msg)
    hp = math.radians(80.0) / 2  # 80° is a valid (if alarming) reading
    o.x, o.y, o.z, o.w = 0.0, math.sin(hp), 0.0, math.cos(hp)
    assert cv.pitch_from_imu(msg)[1] == pytest.approx(-math.radians(80.0))


def test_the_simulated_imu_is_stamped_imu_link(cv, model, at_rest):
    """imu_link, which the URDF puts at the base's mass centre: where the IMU is computed."""
    from tipover_core import description

    msg = cv.imu(at_rest, 0.0, 9.81)
    assert msg.header.frame_id == description.IMU_FRAME == "imu_link"
    imu_joint = next(j for j in description.joints(model) if j.child == "imu_link")
    assert imu_joint.kind == "fixed" and imu_joint.parent == "base_link"


@pytest.mark.parametrize(("frame", "accepted"),
                         [("imu_link", True), ("base_link", True), ("", False), ("imu", False),
                          ("odom", False)])  # fmt: skip
def test_an_imu_in_a_frame_not_fixed_to_the_base_axes_is_rejected(cv, frame, accepted):
    """imu_link and base_link give the base's pitch; any other frame could be rotated."""
    from sensor_msgs.msg import Imu

    from tipover_core.errors import StateError

    msg = Imu()
    msg.header.frame_id = frame
    msg.orientation.y, msg.orientation.w = math.sin(0.05), math.cos(0.05)
    if accepted:
        assert cv.pitch_from_imu(msg)[1] == pytest.approx(-0.1)
    else:
        with pytest.raises(StateError, match="IMU frame_id"):
            cv.pitch_from_imu(msg)


def test_base_state_pitch_sign_and_heave_rate(cv, model, moving):
    """The heave rate from the kinematics matches the heave's change between two snapshots."""
    before = moving.snapshot()
    h = 2e-3
    moving.advance(h)
    now = moving.snapshot()
    moving.advance(h)
    after = moving.snapshot()
    msg = cv.base_state(now, now.t, model)
    heave = [0.5 * sum(s.edge_heights) for s in (before, after)]
    assert abs(msg.heave_rate) > 1e-4  # the base is moving: the check below means something
    assert msg.heave_rate == pytest.approx((heave[1] - heave[0]) / (2 * h), rel=0.05)
    assert msg.pitch == -now.q[2]
    assert msg.pitch_rate == -now.qd[2]
    assert msg.heave == pytest.approx(0.5 * sum(now.edge_heights))
    assert (msg.rear_edge_force, msg.front_edge_force) == now.edge_forces
    assert msg.phase == now.phase
    assert cv.pitch_from_base_state(msg)[1:] == pytest.approx((now.q[2], now.qd[2]))


def test_hydraulic_state_per_function(cv, at_rest):
    msg = cv.hydraulic_state(at_rest, 0.0)
    assert list(msg.name) == list(FUNCTION_NAMES)
    assert list(msg.cap_pressure) == pytest.approx(at_rest.cap_pressure)
    assert list(msg.rod_pressure) == pytest.approx(at_rest.rod_pressure)
    assert list(msg.cylinder_force) == pytest.approx(at_rest.cylinder_force)
    assert list(msg.spool) == pytest.approx(at_rest.spool)


def _monitor_output(model, snap, t: float):
    mon = Monitor(model)
    mon.on_joint_state(t, JOINT_NAMES, snap.q[3:5], snap.qd[3:5], snap.joint_torques)
    mon.on_pitch(t, snap.q[2], snap.qd[2])
    return mon.step(t)


def test_stability_margin_maps_the_monitor_output(cv, model, at_rest):
    out = _monitor_output(model, at_rest, 10.0)
    assert out.margins is not None  # a valid prediction (the level may still hold STALE)
    msg = cv.stability_margin(out, 10.01)
    assert cv.stamp_to_s(msg.header.stamp) == pytest.approx(10.0)  # the joint state answered
    assert msg.level == int(out.level)
    assert msg.pitch == -out.pitch
    assert msg.predicted_peak_pitch == -out.predicted_peak_pitch
    m = out.margins
    assert msg.zmp_x == m.zmp_s
    assert msg.zmp_distance_front == m.zmp_to_front
    assert msg.moment_margin_front_fraction == m.moment_fraction_front
    assert msg.force_angle_min == m.fa_min
    assert msg.energy_margin_rear == m.energy_rear
    assert (msg.rear_edge_force, msg.front_edge_force) == out.edge_forces
    assert msg.branch == out.branch


def test_stale_output_gives_nan_measures_and_the_cycle_stamp(cv, model):
    out = Monitor(model).step(3.0)  # no input at all
    assert out.level == AlertLevel.STALE
    msg = cv.stability_margin(out, 3.0)
    assert cv.stamp_to_s(msg.header.stamp) == pytest.approx(3.0)
    assert math.isnan(msg.moment_margin_front) and math.isnan(msg.predicted_min_margin)
    alert = cv.tipover_alert(out, 3.0)
    assert alert.level == alert.LEVEL_STALE and alert.level_name == "STALE"
    assert "joint state" in alert.reason


@pytest.mark.parametrize(
    ("level", "expected"),
    [
        ("OK", "OK"),
        ("CAUTION", "WARN"),
        ("WARNING", "WARN"),
        ("DANGER", "ERROR"),
        ("STALE", "STALE"),
    ],
)
def test_diagnostics_level_mapping(cv, model, at_rest, level, expected):
    from diagnostic_msgs.msg import DiagnosticStatus

    out = dataclasses.replace(_monitor_output(model, at_rest, 5.0), level=AlertLevel[level])
    status = cv.diagnostics(out, 5.0, "tipover_predictor", "log_loader").status[0]
    assert status.level == getattr(DiagnosticStatus, expected)
    assert status.message.startswith(level)
    values = {kv.key: kv.value for kv in status.values}
    assert float(values["predicted_min_margin"]) == pytest.approx(
        out.predicted_min_margin, rel=1e-5
    )


_MSG_DIR = Path(__file__).resolve().parents[2] / "ros2_ws/src/tipover_msgs_sim/msg"


def _field_comments(name: str) -> dict[str, str]:
    """``field: comment`` of the fields of ``<name>.msg`` (constants left out)."""
    found = (re.match(r"^\S+\s+(\w+)\s*#(.*)$", line) for line in
             (_MSG_DIR / f"{name}.msg").read_text().splitlines())  # fmt: skip
    return {m[1]: m[2] for m in found if m}


@pytest.mark.parametrize("name", ["StabilityMargin", "TipoverAlert"])
def test_the_msg_says_which_fields_are_nan_when_stale(cv, model, name):
    out = Monitor(model).step(3.0)  # no input at all: STALE
    build = cv.stability_margin if name == "StabilityMargin" else cv.tipover_alert
    msg = build(out, 3.0)
    nan = {f for f in msg.get_fields_and_field_types()
           if isinstance(getattr(msg, f), float) and math.isnan(getattr(msg, f))}  # fmt: skip
    said = {f for f, comment in _field_comments(name).items() if "NaN when STALE" in comment}
    # pitch and payload are the last known (NaN before the first pitch): not "when STALE"
    assert said == nan - {"pitch"}


def test_the_two_times_to_tip_over_say_how_they_differ_and_zmp_names_its_frame():
    margin, alert = _field_comments("StabilityMargin"), _field_comments("TipoverAlert")
    assert "nominal parameters" in margin["time_to_no_return"]
    assert "parameter hypotheses" in alert["time_to_tipover"]
    assert "StabilityMargin.time_to_no_return" in alert["time_to_tipover"]
    assert "frame `ground`" in margin["zmp_x"]
    conventions = (_MSG_DIR.parents[3] / "docs/conventions.md").read_text()
    assert "| `ground` |" in conventions
