"""The predictor's messages (``tipover_msgs_sim``, ``diagnostic_msgs``) from a monitor cycle.

Pitch signs as in :mod:`tipover_ros.convert` (REP-103: nose down positive).
"""

from __future__ import annotations

import math

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

from tipover_core.monitor import MonitorOutput
from tipover_msgs_sim.msg import StabilityMargin, TipoverAlert
from tipover_ros.convert import BASE_FRAME, header, s_to_stamp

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
        header=header(out.stamp if math.isfinite(out.stamp) else t, BASE_FRAME),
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
        header=header(t, BASE_FRAME),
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


def prediction_status(out: MonitorOutput) -> DiagnosticStatus:
    """The status of the latest cycle (name and hardware id left to the caller).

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
    return DiagnosticStatus(
        level=_DIAGNOSTIC_LEVEL[int(out.level)],
        message=f"{out.level_name}: {out.reason}" if out.reason else out.level_name,
        values=[
            KeyValue(key=k, value=v if isinstance(v, str) else f"{v:.6g}")
            for k, v in figures.items()
        ],
    )


def diagnostics(out: MonitorOutput, t: float, name: str, hardware_id: str) -> DiagnosticArray:
    """A DiagnosticArray of :func:`prediction_status` alone, named ``name``, stamped ``t`` [s].

    What the offline bags hold; the node adds its frequency statuses
    (:mod:`tipover_ros.diagnostics`).
    """
    status = prediction_status(out)
    status.name, status.hardware_id = name, hardware_id
    return DiagnosticArray(header=header(t), status=[status])
