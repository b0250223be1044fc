"""Alert levels from the predictor's summary of one horizon, with hysteresis.

Each cycle the caller hands :meth:`AlertStateMachine.update` the time stamp of the cycle's input
(seconds, from message stamps, never the wall clock) and a :class:`PredictionSummary`: the
predicted minimum static moment-margin fraction over the horizon (see
:mod:`tipover_core.stability`), the time to edge lift-off (0 when an edge is already lifted, ``inf``
when none is predicted), the time to the point of no return (mass centre beyond the pivot edge,
``inf`` when none) and whether the input is stale or invalid.

Levels (the numbers mirror the ROS message constants), with thresholds from
:class:`AlertThresholds` (defaults in brackets):

- ``DANGER`` (3): the point of no return is predicted within the horizon, or the base is
  predicted to rotate by ``danger_rotation`` [5°] or more, or the predicted minimum margin
  fraction is below ``danger_margin`` [0].
- ``WARNING`` (2): an edge is predicted to rise ``warning_lift`` [5 cm] or more above the
  springs' natural length within the horizon (or is that high now), or the predicted minimum
  margin fraction is below ``warning_margin`` [0.05]. A millimetre hop of an edge (a sudden
  stop rocks the machine) is no warning; a lift that rotates the base far is a DANGER.
- ``CAUTION`` (1): predicted minimum margin fraction below ``caution_margin`` [0.25].
- ``OK`` (0): none of the above.
- ``STALE`` (4): the input is stale or invalid (flagged by the caller, a non-finite or negative
  predicted quantity, or a stamp earlier than the previous one). It overrides every other level.
  It is also the level before the first valid input.

Hysteresis, so the level does not chatter:

- Raising a level is immediate.
- Lowering to a level L requires L's condition to have held continuously for ``release_s``
  [0.5 s], with the margin thresholds relaxed by ``margin_deadband`` [0.03] while releasing: for
  example WARNING caused by a margin below 0.05 is left only after the margin has stayed at or
  above 0.08 for 0.5 s. The machine drops straight to the lowest level that qualifies.
- Leaving STALE: fresh input showing WARNING or DANGER is reported at once (a known hazard
  outranks "unknown"); CAUTION or OK is reported only after valid input for ``release_s``.

Everything is a pure function of the sequence of ``(t, summary)`` pairs, so replaying a bag
reproduces the alerts exactly.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields
from enum import IntEnum

from tipover_core.errors import ModelError, StateError


class AlertLevel(IntEnum):
    """Alert level; the values mirror the ROS message constants."""

    OK = 0
    CAUTION = 1
    WARNING = 2
    DANGER = 3
    STALE = 4


_HAZARD_LEVELS = (AlertLevel.OK, AlertLevel.CAUTION, AlertLevel.WARNING, AlertLevel.DANGER)


@dataclass(frozen=True, slots=True)
class AlertThresholds:
    """Thresholds of the alert levels (see the module docstring for their meaning)."""

    caution_margin: float = 0.25  # CAUTION below this predicted min moment-margin fraction [-]
    warning_margin: float = 0.05  # WARNING below this fraction [-]
    danger_margin: float = 0.0  # DANGER below this fraction [-]
    danger_rotation: float = 0.0873  # DANGER when the base is predicted to pitch this far [rad]
    warning_lift: float = 0.05  # WARNING when an edge is predicted to lift this high [m]
    release_s: float = 0.5  # a lower level must hold this long before it is reported [s]
    margin_deadband: float = 0.03  # margin thresholds are raised by this while releasing [-]

    def __post_init__(self) -> None:
        """Check values are finite, non-negative where needed and the margins ordered."""
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise ModelError(f"{f.name}: expected a number, got {value!r}")
            if not math.isfinite(value):
                raise ModelError(f"{f.name}: expected a finite number, got {value!r}")
        for name in ("danger_rotation", "warning_lift", "release_s", "margin_deadband"):
            if getattr(self, name) < 0.0:
                raise ModelError(f"{name}: expected >= 0, got {getattr(self, name)!r}")
        if not self.danger_margin <= self.warning_margin <= self.caution_margin:
            raise ModelError(
                "margins: expected danger_margin <= warning_margin <= caution_margin, got "
                f"{self.danger_margin!r}, {self.warning_margin!r}, {self.caution_margin!r}"
            )

    @classmethod
    def from_dict(cls, values: Mapping[str, object]) -> AlertThresholds:
        """Build from a mapping (e.g. a YAML section); missing keys keep their defaults.

        Raises:
            ModelError: an unknown key or an invalid value.
        """
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(values) - known)
        if unknown:
            raise ModelError(
                f"alert thresholds: unknown keys {unknown}, expected some of {sorted(known)}"
            )
        return cls(**values)  # type: ignore[arg-type]  # values are checked in __post_init__


@dataclass(frozen=True, slots=True)
class PredictionSummary:
    """What the predictor found over one horizon."""

    min_margin_fraction: float  # predicted min static moment-margin fraction [-]
    time_to_liftoff: float  # to edge lift-off [s]; 0 if lifted now, inf if none predicted
    time_to_no_return: float  # to the point of no return [s]; inf if none predicted
    horizon: float  # prediction horizon [s]
    peak_rotation: float = 0.0  # largest predicted |pitch| of the base over the horizon [rad]
    max_lift: float = math.inf  # largest predicted edge lift above natural length [m]; inf:
    # unknown, so any predicted lift-off counts
    stale: bool = False  # the input is stale or invalid
    stale_reason: str = ""  # why, for the alert text

    @classmethod
    def invalid(cls, reason: str) -> PredictionSummary:
        """Summary for a cycle whose input is stale or invalid."""
        return cls(math.nan, math.nan, math.nan, math.nan, stale=True, stale_reason=reason)


@dataclass(frozen=True, slots=True)
class Alert:
    """Result of one :meth:`AlertStateMachine.update`."""

    level: AlertLevel  # reported level
    reason: str  # human-readable reason
    changed: bool  # the level differs from the previous update's
    stamp: float  # time of the input [s]


def _invalid_reason(s: PredictionSummary) -> str:
    """Why the summary cannot be used, or '' when it can."""
    if s.stale:
        return s.stale_reason or "input stale or invalid"
    if not math.isfinite(s.min_margin_fraction):
        return f"non-finite predicted margin {s.min_margin_fraction}"
    for name in ("time_to_liftoff", "time_to_no_return", "horizon", "peak_rotation", "max_lift"):
        value = getattr(s, name)
        if math.isnan(value) or value < 0.0:
            return f"invalid {name.replace('_', ' ')} {value}"
    if math.isinf(s.horizon):
        return "infinite horizon"
    return ""


def _classify(s: PredictionSummary, th: AlertThresholds, deadband: float) -> tuple[AlertLevel, str]:
    """Level whose condition holds, margin thresholds raised by ``deadband``, and why."""
    margin = s.min_margin_fraction
    # rounded down, so that a margin just under a threshold never reads as equal to it
    pct = f"{math.floor(100.0 * margin):.0f} %" if math.isfinite(margin) else f"{margin} %"
    danger = []
    if s.time_to_no_return <= s.horizon:
        danger.append(f"point of no return predicted in {s.time_to_no_return:.2f} s")
    if s.peak_rotation >= th.danger_rotation:
        danger.append(f"base predicted to pitch {math.degrees(s.peak_rotation):.1f}°")
    if margin < th.danger_margin + deadband:
        danger.append(f"predicted min margin {pct} < {100.0 * th.danger_margin:.0f} %")
    if danger:
        return AlertLevel.DANGER, "; ".join(danger)
    warning = []
    if s.time_to_liftoff <= s.horizon and s.max_lift >= th.warning_lift:
        lift = "" if math.isinf(s.max_lift) else f", {100.0 * s.max_lift:.0f} cm high"
        if s.time_to_liftoff == 0.0:
            warning.append(f"an edge is off the ground{lift}")
        else:
            warning.append(f"edge lift-off predicted in {s.time_to_liftoff:.2f} s{lift}")
    if margin < th.warning_margin + deadband:
        warning.append(f"predicted min margin {pct} < {100.0 * th.warning_margin:.0f} %")
    if warning:
        return AlertLevel.WARNING, "; ".join(warning)
    if margin < th.caution_margin + deadband:
        return AlertLevel.CAUTION, f"predicted min margin {pct} < {100.0 * th.caution_margin:.0f} %"
    return AlertLevel.OK, f"predicted min margin {pct}, no lift-off within {s.horizon:.1f} s"


class AlertStateMachine:
    """Turns a stream of prediction summaries into alert levels with hysteresis.

    >>> sm = AlertStateMachine()
    >>> sm.update(0.0, PredictionSummary(0.02, math.inf, math.inf, 3.0)).level.name
    'WARNING'
    """

    def __init__(self, thresholds: AlertThresholds | None = None) -> None:
        """Start in STALE (no input yet) with the given or default thresholds."""
        self.thresholds = thresholds if thresholds is not None else AlertThresholds()
        self._level = AlertLevel.STALE
        self._last_t: float | None = None
        # since[L]: start of the current run of cycles in which level L's (released)
        # condition held, i.e. the level with deadband was <= L; None when it does not hold.
        self._since: list[float | None] = [None] * len(_HAZARD_LEVELS)

    @property
    def level(self) -> AlertLevel:
        """The level reported by the last update (STALE before the first)."""
        return self._level

    def reset(self) -> None:
        """Forget all history, e.g. after a jump back in time of a replayed bag."""
        self._level = AlertLevel.STALE
        self._last_t = None
        self._since = [None] * len(_HAZARD_LEVELS)

    def update(self, t: float, summary: PredictionSummary) -> Alert:
        """Advance to time ``t`` with this cycle's summary.

        Args:
            t: stamp of the cycle's input [s], normally non-decreasing.
            summary: the predictor's findings over the horizon.

        Returns:
            The level to report and why.

        Raises:
            StateError: ``t`` is not finite.
        """
        if not math.isfinite(t):
            raise StateError("t", "a finite time [s]", t)
        previous = self._level
        invalid = _invalid_reason(summary)
        if not invalid and self._last_t is not None and t < self._last_t:
            invalid = f"stamp {t:.3f} s earlier than the previous {self._last_t:.3f} s"
        self._last_t = t
        if invalid:
            self._level = AlertLevel.STALE
            self._since = [None] * len(_HAZARD_LEVELS)
            return Alert(AlertLevel.STALE, invalid, previous != AlertLevel.STALE, t)

        th = self.thresholds
        raw, reason = _classify(summary, th, 0.0)
        hold, _ = _classify(summary, th, th.margin_deadband)
        for lvl in _HAZARD_LEVELS:
            if hold > lvl:
                self._since[lvl] = None
            elif self._since[lvl] is None:
                self._since[lvl] = t

        if raw > self._level or (self._level == AlertLevel.STALE and raw >= AlertLevel.WARNING):
            self._level = raw
        else:
            for lvl in _HAZARD_LEVELS[: self._level]:
                start = self._since[lvl]
                if start is not None and t - start >= th.release_s:
                    self._level = lvl
                    break
        if self._level != raw:
            reason = f"{reason}; {self._holding_text(t)}"
        return Alert(self._level, reason, self._level != previous, t)

    def _holding_text(self, t: float) -> str:
        """Explain why the reported level is above the raw one."""
        th = self.thresholds
        for lvl in _HAZARD_LEVELS[: self._level]:
            start = self._since[lvl]
            if start is not None:
                left = th.release_s - (t - start)
                if self._level == AlertLevel.STALE:
                    return f"STALE until the input has been valid for {left:.2f} s more"
                return f"holding {self._level.name} {left:.2f} s more before {lvl.name}"
        return (
            f"holding {self._level.name} until the margin clears the "
            f"{100.0 * th.margin_deadband:.0f} % release deadband"
        )
