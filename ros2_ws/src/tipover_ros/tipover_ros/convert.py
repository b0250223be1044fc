"""Conversions between tipover_core values and standard ROS messages (time, joints, IMU).

The one layer between the ROS-free core and ``builtin_interfaces``, ``std_msgs`` and
``sensor_msgs``: both nodes and the bag tools cross it. The project's own messages
(``tipover_msgs_sim``) are built beside their publishers (``tipover_sim.messages``,
``tipover_predictor.messages``), since this package sits below the one that defines them.

Sign conventions (see ``tipover_core.frames``): the core's base pitch ``q3`` is nose UP
positive about ``+z`` of the plane frame ``W`` (the machine's right side); REP-103 messages
(``base_link``: x forward, y left, z up) carry the rotation about ``+y``, i.e. ``-q3``, positive
nose DOWN. Every pitch, pitch rate and angular velocity crosses here with its sign flipped.

Time: the core uses float seconds, messages ``builtin_interfaces/Time`` (integer s + ns). A float
holding seconds since the epoch resolves about 0.24 µs, so a round trip through seconds may move
a stamp by a fraction of a microsecond; compare stamps with a tolerance, never exactly.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from builtin_interfaces.msg import Time
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import Header

from tipover_core import description
from tipover_core.errors import StateError
from tipover_core.frames import JOINT_NAMES
from tipover_core.stepper import MachineSnapshot

BASE_FRAME = description.BASE_FRAME
"""Frame of the base's messages (REP-103)."""

IMU_FRAME = description.IMU_FRAME
"""Frame of the simulated IMU: fixed on ``base_link`` at the base's mass centre, same axes."""

IMU_FRAMES = (IMU_FRAME, BASE_FRAME)
"""Frames an IMU message may be stamped in: both are fixed to the base with its axes."""

_NS_PER_S = 1_000_000_000


# ---------------------------------------------------------------------------- time
def stamp_to_ns(stamp: Time) -> int:
    """Integer nanoseconds of a message stamp."""
    return stamp.sec * _NS_PER_S + stamp.nanosec


def ns_to_stamp(ns: int) -> Time:
    """Message stamp of integer nanoseconds (>= 0)."""
    sec, nanosec = divmod(int(ns), _NS_PER_S)
    return Time(sec=sec, nanosec=nanosec)


def stamp_to_s(stamp: Time) -> float:
    """Seconds [s] of a message stamp."""
    return stamp.sec + stamp.nanosec * 1e-9


def stamp_or_arrival(stamp: Time, arrival: float | None) -> float:
    """Seconds [s] of a message stamp; an unset (zero) one counts as ``arrival`` if known."""
    t = stamp_to_s(stamp)
    return arrival if t == 0.0 and arrival is not None else t


def s_to_stamp(t: float) -> Time:
    """Message stamp of ``t`` seconds (finite, >= 0)."""
    sec = math.floor(t)
    nanosec = round((t - sec) * 1e9)
    if nanosec == _NS_PER_S:  # (t - sec) rounded up to a whole second
        sec, nanosec = sec + 1, 0
    return Time(sec=int(sec), nanosec=int(nanosec))


def header(t: float, frame_id: str = "") -> Header:
    """A message header stamped ``t`` [s] in ``frame_id``."""
    return Header(stamp=s_to_stamp(t), frame_id=frame_id)


# ---------------------------------------------------------------------------- simulator out
def joint_state(snap: MachineSnapshot, t: float) -> JointState:
    """Boom and stick position [rad], velocity [rad/s] and effort = cylinder joint torque [N·m]."""
    return JointState(
        header=header(t),
        name=list(JOINT_NAMES),
        position=[float(snap.q[3]), float(snap.q[4])],
        velocity=[float(snap.qd[3]), float(snap.qd[4])],
        effort=[float(snap.joint_torques[0]), float(snap.joint_torques[1])],
    )


def imu(snap: MachineSnapshot, t: float, gravity: float) -> Imu:
    """What an IMU at the base's mass centre reads, stamped ``imu_link`` (REP-103 axes).

    ``imu_link`` is the URDF's frame at that point (:mod:`tipover_core.description`): fixed on
    ``base_link`` without rotation, so every vector below is also in ``base_link``'s axes.

    Orientation: pitch ``-q3`` about ``+y`` (roll and yaw 0). Angular velocity: ``y = -q̇3``.
    Linear acceleration: the specific force ``a - g`` of the base mass centre rotated into
    ``base_link`` (at rest ``z = +g``).

    Args:
        snap: simulator state.
        t: stamp [s].
        gravity: gravitational acceleration [m/s²].
    """
    msg = Imu(header=header(t, IMU_FRAME))
    q3 = float(snap.q[2])
    msg.orientation.y = math.sin(-q3 / 2)
    msg.orientation.w = math.cos(-q3 / 2)
    msg.angular_velocity.y = -float(snap.qd[2])
    fx, fy = float(snap.base_com_acc[0]), float(snap.base_com_acc[1]) + gravity  # in W
    c, s = math.cos(q3), math.sin(q3)
    msg.linear_acceleration.x = c * fx + s * fy
    msg.linear_acceleration.z = -s * fx + c * fy
    return msg


# ---------------------------------------------------------------------------- predictor in
def joint_state_fields(
    msg: JointState,
) -> tuple[float, Sequence[str], Sequence[float], Sequence[float], Sequence[float]]:
    """``(stamp [s], names, position, velocity, effort)`` of a JointState, unchecked."""
    return stamp_to_s(msg.header.stamp), msg.name, msg.position, msg.velocity, msg.effort


def pitch_from_imu(msg: Imu) -> tuple[float, float, float]:
    """``(stamp [s], q3 [rad], q̇3 [rad/s])`` in the core's nose-up convention from an IMU.

    The REP-103 pitch is taken from the orientation quaternion (asin of the rotated x axis'
    vertical component), so it is right for any roll and yaw.

    Frame: the message must be stamped in one of :data:`IMU_FRAMES`, ``imu_link`` (where the
    simulated IMU sits) or ``base_link``. Both are fixed to the base without rotation, so the
    sensor's pitch and pitch rate are the base's, whatever the lever arm between them. Any
    other frame is rejected rather than assumed: without a transform lookup the IMU could be
    mounted rotated on the base, and its reading would then be a wrong pitch, silently.

    Raises:
        StateError: the message's frame is not one of :data:`IMU_FRAMES`; the IMU gives no
            orientation (``orientation_covariance[0] == -1``, REP-145), one that is not a unit
            quaternion (within 1 %), or a base pitched or rolled beyond 90° (its z axis
            pointing down: over-pitched or upside down).
    """
    if msg.header.frame_id not in IMU_FRAMES:
        raise StateError("IMU frame_id", f"one of {list(IMU_FRAMES)}", msg.header.frame_id)
    o = msg.orientation
    if msg.orientation_covariance[0] == -1.0:
        raise StateError("IMU orientation", "one (orientation_covariance[0] is -1: none, REP-145)",
                         list(msg.orientation_covariance[:1]))  # fmt: skip
    norm = math.sqrt(o.x * o.x + o.y * o.y + o.z * o.z + o.w * o.w)
    if not abs(norm - 1.0) <= 0.01:  # also NaN
        raise StateError("IMU orientation", "a unit quaternion", round(norm, 6))
    # The base's z axis in the world: its vertical component is below 0 when the base is
    # pitched or rolled beyond 90° (or upside down). asin alone folds such a pitch back into
    # ±90° (100° would read as 80°), so the full orientation decides.
    up = 1.0 - 2.0 * (o.x * o.x + o.y * o.y)
    if up < 0.0:
        raise StateError("IMU orientation", "a base pitched and rolled less than 90° "
                         "(its z axis pointing up)", round(up, 6))  # fmt: skip
    sin_pitch = max(-1.0, min(1.0, 2.0 * (o.w * o.y - o.z * o.x)))
    return stamp_to_s(msg.header.stamp), -math.asin(sin_pitch), -msg.angular_velocity.y


def pitch_from_base_state(msg: Any) -> tuple[float, float, float]:
    """``(stamp [s], q3 [rad], q̇3 [rad/s])`` in the core's nose-up convention.

    ``msg`` is a ``tipover_msgs_sim/BaseState`` (read by its fields: this layer sits below the
    package that defines it).
    """
    return stamp_to_s(msg.header.stamp), -msg.pitch, -msg.pitch_rate
