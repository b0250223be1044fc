"""Figures of one bag: ground truth from ``/base/state`` against a stream of alert levels.

The ground truth is what the machine did, as recorded in ``/base/state`` (REP-103: pitch
positive nose down): the peak pitch and its time, and lift-off, the first state in which the
base pivots on its front edge with the rear edge off the ground (``phase == PHASE_FRONT``, as
``tipover_core``'s simulation defines it). The levels are those of ``/tipover/margin``, recorded
live or computed offline. Times are seconds after ``t0``, the stamp of the first level.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field

import numpy as np

from tipover_core.alerts import AlertLevel

PHASE_FRONT = 2  # BaseState.PHASE_FRONT: rear edge off the ground


@dataclass
class GroundTruth:
    """The recorded base states, accumulated one message at a time."""

    stamps: list[float] = field(default_factory=list)  # [s]
    pitch: list[float] = field(default_factory=list)  # REP-103 [rad], positive nose down
    phase: list[int] = field(default_factory=list)
    rear_height: list[float] = field(default_factory=list)  # [m]

    def add(self, msg: object) -> None:
        """Take one BaseState (rosbags or rclpy message)."""
        stamp = msg.header.stamp  # type: ignore[attr-defined]
        self.stamps.append(stamp.sec + stamp.nanosec * 1e-9)
        self.pitch.append(float(msg.pitch))  # type: ignore[attr-defined]
        self.phase.append(int(msg.phase))  # type: ignore[attr-defined]
        self.rear_height.append(float(msg.rear_edge_height))  # type: ignore[attr-defined]


@dataclass(frozen=True)
class BagSummary:
    """What a safety engineer asks of one run (times [s] after ``t0``; inf: never; NaN: unknown).

    Attributes:
        t0: stamp of the first cycle [s, ROS time].
        duration: stamp span of the cycles [s].
        cycles: prediction cycles (margin messages).
        peak_pitch: largest |pitch| with its sign, REP-103 (positive nose down) [rad].
        t_peak: time of ``peak_pitch``.
        liftoff: first time the rear edge is off the ground.
        max_rear_lift: largest rise of the rear edge above its first recorded height [m].
        first: first time of each level (CAUTION, WARNING, DANGER) or higher, STALE excluded.
        warning_lead: ``liftoff - first["WARNING"]`` (positive: warned before lift-off).
        danger_lead: ``liftoff - first["DANGER"]``.
        time_at_level: time spent at each level (each cycle's level holds until the next).
        skipped: input messages skipped as invalid.
        lost: messages of the bag in damaged chunks, never read (see ``BagReader.losses``);
            -1 when some were lost but their number is unknown.
    """

    t0: float
    duration: float
    cycles: int
    peak_pitch: float
    t_peak: float
    liftoff: float
    max_rear_lift: float
    first: dict[str, float]
    warning_lead: float
    danger_lead: float
    time_at_level: dict[str, float]
    skipped: int = 0
    lost: int = 0

    def as_dict(self) -> dict[str, object]:
        """Plain mapping (YAML, JSON); floats as Python floats."""
        return asdict(self)


def summarize(
    stamps: Sequence[float], levels: Sequence[int], truth: GroundTruth, skipped: int = 0
) -> BagSummary:
    """The summary of cycles at ``stamps`` [s] with ``levels`` against the ground truth.

    Args:
        stamps: stamps of the cycles, increasing [s].
        levels: alert level of each cycle (``AlertLevel`` values).
        truth: the recorded base states (may be empty: ground-truth figures are NaN).
        skipped: input messages skipped as invalid (reported as is).
    """
    t = np.asarray(stamps, dtype=float)
    lv = np.asarray(levels, dtype=int)
    t0 = float(t[0]) if t.size else (truth.stamps[0] if truth.stamps else 0.0)
    first = {}
    for level in (AlertLevel.CAUTION, AlertLevel.WARNING, AlertLevel.DANGER):
        hits = np.nonzero((lv >= level) & (lv != AlertLevel.STALE))[0]
        first[level.name] = float(t[hits[0]] - t0) if hits.size else math.inf
    spent = {level.name: 0.0 for level in AlertLevel}
    if t.size:
        dt = np.diff(t)
        hold = np.append(dt, np.median(dt) if dt.size else 0.0)
        for level in AlertLevel:
            spent[level.name] = float(np.sum(hold[lv == level]))
    nan = math.nan
    peak = t_peak = liftoff = max_lift = nan
    if truth.stamps:
        ts = np.asarray(truth.stamps) - t0
        pitch = np.asarray(truth.pitch)
        i = int(np.argmax(np.abs(pitch)))
        peak, t_peak = float(pitch[i]), float(ts[i])
        lifted = np.nonzero(np.asarray(truth.phase) == PHASE_FRONT)[0]
        liftoff = float(ts[lifted[0]]) if lifted.size else math.inf
        rear = np.asarray(truth.rear_height)
        max_lift = float(np.max(rear) - rear[0])

    def lead(t_alert: float) -> float:
        return liftoff - t_alert if math.isfinite(liftoff) else nan

    return BagSummary(
        t0=t0,
        duration=float(t[-1] - t[0]) if t.size else 0.0,
        cycles=int(t.size),
        peak_pitch=peak,
        t_peak=t_peak,
        liftoff=liftoff,
        max_rear_lift=max_lift,
        first=first,
        warning_lead=lead(first["WARNING"]),
        danger_lead=lead(first["DANGER"]),
        time_at_level=spent,
        skipped=skipped,
    )


def _s(x: float) -> str:
    if math.isnan(x):
        return "unknown"
    return "never" if math.isinf(x) else f"{x:.2f} s"


def _lead(lead: float, liftoff: float) -> str:
    if math.isnan(liftoff):
        return "unknown (no /base/state)"
    if math.isinf(liftoff):
        return "- (no lift-off)"
    if math.isinf(lead):
        return "none: no such alert before lift-off"
    return f"{lead:.2f} s " + ("before lift-off" if lead >= 0 else "after lift-off")


def format_summary(s: BagSummary) -> str:
    """Human-readable lines of a summary."""
    lines = [
        f"cycles          {s.cycles} over {s.duration:.2f} s (t0 = {s.t0:.3f} s)",
        f"peak pitch      {math.degrees(s.peak_pitch):+.2f} deg at {_s(s.t_peak)} "
        "(REP-103, + nose down)"
        if math.isfinite(s.peak_pitch)
        else "peak pitch      unknown (no /base/state)",
        f"lift-off        {_s(s.liftoff)}"
        + (f" (rear edge rose {s.max_rear_lift:.3f} m)" if math.isfinite(s.max_rear_lift) else ""),
    ]
    for name, t in s.first.items():
        lines.append(f"first {name:<9} {_s(t)}")
    for name, lead in (("warning", s.warning_lead), ("danger", s.danger_lead)):
        lines.append(f"{name + ' lead':<15} {_lead(lead, s.liftoff)}")
    lines.append(
        "time at level   " + ", ".join(f"{k} {v:.2f} s" for k, v in s.time_at_level.items())
    )
    if s.skipped:
        lines.append(f"skipped inputs  {s.skipped} (invalid; see the warnings)")
    if s.lost:
        n = "an unknown number of" if s.lost < 0 else str(s.lost)
        lines.append(f"lost messages   {n} in damaged chunks (see the warnings)")
    return "\n".join(lines)
