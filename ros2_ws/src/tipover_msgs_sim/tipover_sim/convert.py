"""Conversions between tipover_core results and ROS messages: the only module importing both.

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

import numpy as np
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import Header

from tipover_core.errors import StateError
from tipover_core.frames import FUNCTION_NAMES, JOINT_NAMES, PHASE_REAR
from tipover_core.model import LogLoaderModel
from tipover_core.monitor import MonitorOutput
from tipover_core.stepper import MachineSnapshot
from tipover_msgs_sim.msg import (
    BaseState,
    HydraulicState,
    StabilityMargin,
    TipoverAlert,
    ValveCommand,
)

BASE_FRAME = "base_link"
"""Frame of the base's messages (REP-103)."""

_NS_PER_S = 1_000_000_000
_RATE_STEP = 1e-4  # [s] step of the central difference that gives the heave rate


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


def _header(t: float, frame_id: str = "") -> Header:
    return Header(stamp=s_to_stamp(t), frame_id=frame_id)


# ---------------------------------------------------------------------------- simulator out
def joint_state(snap: MachineSnapshot, t: float) -> JointState:
    """Boom and stick position [rad], velocity [rad/s] and effort = cylinder joint torque [N·m]."""
    return JointState(
        header=_header(t),
        name=list(JOINT_NAMES),
        position=[float(snap.q[3]), float(snap.q[4])],
        velocity=[float(snap.qd[3]), float(snap.qd[4])],
        effort=[float(snap.joint_torques[0]), float(snap.joint_torques[1])],
    )


def _heave(model: LogLoaderModel, q: np.ndarray, phase: int) -> float:
    rear, front = model.edge_heights(q, phase)
    return 0.5 * (rear + front)


def base_state(snap: MachineSnapshot, t: float, model: LogLoaderModel) -> BaseState:
    """The base on its supports (REP-103 pitch), with the heave rate from the model.

    The heave rate is the model's edge kinematics differentiated along ``q̇`` (central
    difference, exact to O(1e-8) m/s), since the snapshot holds heights, not their rates.
    """
    kin_phase = snap.phase if snap.phase else PHASE_REAR  # rigid phase 0 moves like phase 1
    h = _RATE_STEP * snap.qd
    heave_rate = (_heave(model, snap.q + h, kin_phase) - _heave(model, snap.q - h, kin_phase)) / (
        2 * _RATE_STEP
    )
    rear_height, front_height = snap.edge_heights
    return BaseState(
        header=_header(t, BASE_FRAME),
        pitch=-float(snap.q[2]),
        pitch_rate=-float(snap.qd[2]),
        heave=0.5 * (rear_height + front_height),
        heave_rate=float(heave_rate),
        phase=int(snap.phase),
        rear_edge_height=float(rear_height),
        front_edge_height=float(front_height),
        rear_edge_force=float(snap.edge_forces[0]),
        front_edge_force=float(snap.edge_forces[1]),
        pivot_friction_force=float(snap.friction),
    )


def imu(snap: MachineSnapshot, t: float, gravity: float) -> Imu:
    """What an IMU at the base's mass centre reads, in ``base_link`` (REP-103).

    Orientation: pitch ``-q3`` about ``+y`` (roll and yaw 0). Angular velocity: ``y = -q̇3``.
    Linear acceleration: the specific force ``a - g`` of the base mass centre rotated into
    ``base_link`` (at rest ``z = +g``).

    Args:
        snap: simulator state.
        t: stamp [s].
        gravity: gravitational acceleration [m/s²].
    """
    msg = Imu(header=_header(t, BASE_FRAME))
    q3 = float(snap.q[2])
    msg.orientation.y = math.sin(-q3 / 2)
    msg.orientation.w = math.cos(-q3 / 2)
    msg.angular_velocity.y = -float(snap.qd[2])
    fx, fy = float(snap.base_com_acc[0]), float(snap.base_com_acc[1]) + gravity  # in W
    c, s = math.cos(q3), math.sin(q3)
    msg.linear_acceleration.x = c * fx + s * fy
    msg.linear_acceleration.z = -s * fx + c * fy
    return msg


def hydraulic_state(snap: MachineSnapshot, t: float) -> HydraulicState:
    """Spools [1], chamber pressures [Pa], cylinder forces [N] and lengths [m] per function."""
    return HydraulicState(
        header=_header(t),
        name=list(FUNCTION_NAMES),
        spool=list(snap.spool),
        cap_pressure=list(snap.cap_pressure),
        rod_pressure=list(snap.rod_pressure),
        cylinder_force=list(snap.cylinder_force),
        cylinder_length=list(snap.cylinder_length),
    )


def valve_command(spool: float, t: float) -> ValveCommand:
    """Valve command of a normalized spool position [1] stamped ``t`` [s]."""
    return ValveCommand(header=_header(t), spool=float(spool))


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

    Raises:
        StateError: the IMU gives no orientation (``orientation_covariance[0] == -1``,
            REP-145) or one that is not a unit quaternion (within 1 %).
    """
    o = msg.orientation
    if msg.orientation_covariance[0] == -1.0:
        raise StateError("IMU orientation", "one (orientation_covariance[0] is -1: none, REP-145)",
                         list(msg.orientation_covariance[:1]))  # fmt: skip
    norm = math.sqrt(o.x * o.x + o.y * o.y + o.z * o.z + o.w * o.w)
    if not abs(norm - 1.0) <= 0.01:  # also NaN
        raise StateError("IMU orientation", "a unit quaternion", round(norm, 6))
    sin_pitch = max(-1.0, min(1.0, 2.0 * (o.w * o.y - o.z * o.x)))
    return stamp_to_s(msg.header.stamp), -math.asin(sin_pitch), -msg.angular_velocity.y


def pitch_from_base_state(msg: BaseState) -> tuple[float, float, float]:
    """``(stamp [s], q3 [rad], q̇3 [rad/s])`` in the core's nose-up convention."""
    return stamp_to_s(msg.header.stamp), -msg.pitch, -msg.pitch_rate


# ---------------------------------------------------------------------------- predictor out
_CURRENT_MEASURES = {
    "moment_margin_front": "moment_front",
    "moment_margin_rear": "moment_rear",
    "moment_margin_front_fraction": "moment_fraction_front",
    "moment_margin_rear_fraction": "moment_fraction_rear",
    "force_angle_front": "fa_front",
    "force_angle_rear": "fa_rear",
    "force_angle_min": "fa_min",
    # The message's zmp_x is measured along the ground from the rear edge A: the core's s.
    "zmp_x": "zmp_s",
    "zmp_distance_front": "zmp_to_front",
    "zmp_distance_rear": "zmp_to_rear",
    "energy_margin_front": "energy_front",
    "energy_margin_rear": "energy_rear",
}
"""StabilityMargin field -> ``tipover_core.stability.Margins`` attribute."""


def stability_margin(out: MonitorOutput, t: float) -> StabilityMargin:
    """The margin message of one prediction cycle (current measures NaN when stale).

    Stamped with the joint state it answers, or with the cycle time ``t`` [s] before the first.
    """
    msg = StabilityMargin(
        header=_header(out.stamp if math.isfinite(out.stamp) else t, BASE_FRAME),
        level=int(out.level),
        rear_edge_force=float(out.edge_forces[0]),
        front_edge_force=float(out.edge_forces[1]),
        rear_edge_lift=float(out.edge_lift[0]),
        front_edge_lift=float(out.edge_lift[1]),
        pitch=-float(out.pitch),
        horizon=float(out.horizon),
        branch=int(out.branch),
        predicted_min_margin=float(out.predicted_min_margin),
        predicted_min_margin_spread=float(out.predicted_min_margin_spread),
        predicted_peak_pitch=-float(out.predicted_peak_pitch),
        time_to_liftoff=float(out.time_to_liftoff),
        time_to_liftoff_spread=float(out.time_to_liftoff_spread),
        time_to_no_return=float(out.time_to_no_return),
        payload_mass=float(out.payload_mass),
        payload_mass_std=float(out.payload_mass_std),
        cycle_time=float(out.cycle_time),
        input_pitch_stamp=_input_stamp(out.inputs.pitch),
        input_boom_valve_stamp=_input_stamp(out.inputs.boom),
        input_stick_valve_stamp=_input_stamp(out.inputs.stick),
        input_first_joint_stamp=_input_stamp(out.inputs.first_joint),
    )
    m = out.margins
    for field, attr in _CURRENT_MEASURES.items():
        setattr(msg, field, math.nan if m is None else float(getattr(m, attr)))
    return msg


def _input_stamp(t: float) -> Time:
    """Stamp of an input time [s]; zero for none (``-inf``)."""
    return s_to_stamp(t) if math.isfinite(t) and t >= 0.0 else Time()


def tipover_alert(out: MonitorOutput, t: float) -> TipoverAlert:
    """The alert of one prediction cycle, stamped ``t`` [s] (the cycle's input time)."""
    return TipoverAlert(
        header=_header(t, BASE_FRAME),
        level=int(out.level),
        level_name=out.level_name,
        time_to_tipover=float(out.time_to_tipover),
        reason=out.reason,
    )


_DIAGNOSTIC_LEVEL = (
    DiagnosticStatus.OK,  # OK
    DiagnosticStatus.WARN,  # CAUTION
    DiagnosticStatus.WARN,  # WARNING
    DiagnosticStatus.ERROR,  # DANGER
    DiagnosticStatus.STALE,  # STALE
)
"""Diagnostic level per alert level (index = AlertLevel value)."""


def diagnostics(out: MonitorOutput, t: float, name: str, hardware_id: str) -> DiagnosticArray:
    """A one-status DiagnosticArray summarising the latest cycle, stamped ``t`` [s].

    Levels: OK -> OK, CAUTION and WARNING -> WARN, DANGER -> ERROR, STALE -> STALE.
    """
    m = out.margins
    figures = {
        "alert_level": out.level_name,
        "predicted_min_margin": out.predicted_min_margin,
        "time_to_liftoff_s": out.time_to_liftoff,
        "time_to_no_return_s": out.time_to_no_return,
        "moment_margin_front_fraction": math.nan if m is None else m.moment_fraction_front,
        "moment_margin_rear_fraction": math.nan if m is None else m.moment_fraction_rear,
        "pitch_rad": -out.pitch,
        "payload_mass_kg": out.payload_mass,
        "cycle_time_ms": out.cycle_time * 1e3,
    }
    status = DiagnosticStatus(
        level=_DIAGNOSTIC_LEVEL[int(out.level)],
        name=name,
        message=f"{out.level_name}: {out.reason}" if out.reason else out.level_name,
        hardware_id=hardware_id,
        values=[
            KeyValue(key=k, value=v if isinstance(v, str) else f"{v:.6g}")
            for k, v in figures.items()
        ],
    )
    return DiagnosticArray(header=_header(t), status=[status])
