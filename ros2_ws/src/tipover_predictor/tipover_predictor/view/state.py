"""The operator view's latest state: what arrived, when, and whether it is still worth showing.

Written by the ROS callbacks (messages as plain data: :func:`tipover_predictor.echo.
message_to_data`), read by the HTTP threads; one lock guards it. Arrival times are on a
monotonic clock of this process, so a predictor that stops (or a clock that jumps) turns the
view STALE however the messages are stamped.

STALE (the server's side of the rule; the page applies it again on its own clock):
no margin yet, the latest margin older than :data:`STALE_AFTER_S`, or its level is STALE.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from typing import Any

from tipover_core.alerts import AlertLevel
from tipover_core.model import LogLoaderModel
from tipover_predictor.view.geometry import side_view

STALE_AFTER_S = 0.5
"""A margin older than this [s] (arrival clock) shows STALE; the predictor publishes at 50 Hz."""


def _finite_or_none(data: Any) -> Any:
    """``data`` with every non-finite float as ``None`` (JSON has no ``inf``; +inf means none)."""
    if isinstance(data, dict):
        return {k: _finite_or_none(v) for k, v in data.items()}
    if isinstance(data, list):
        return [_finite_or_none(v) for v in data]
    if isinstance(data, float) and not math.isfinite(data):
        return None
    return data


def _stamp_ns(header: dict[str, Any]) -> str:
    """A header's stamp as integer nanoseconds, in a string (a JS number holds only 53 bits)."""
    return str(header["stamp"]["sec"] * 1_000_000_000 + header["stamp"]["nanosec"])


class ViewState:
    """Latest margin, alert, joint angles and base state, with their arrival times.

    Args:
        model: the machine the side view is drawn from.
        clock: monotonic time source [s] (tests pass their own).
    """

    def __init__(self, model: LogLoaderModel, clock: Callable[[], float] = time.monotonic):
        """Empty state: nothing received yet."""
        self.model = model
        self._clock = clock
        self._lock = threading.Lock()
        self._margin: dict[str, Any] | None = None
        self._margin_at = -math.inf
        self._margin_seq = 0
        self._alert: dict[str, Any] | None = None
        self._joints: tuple[float, float] | None = None  # (q4, q5) [rad]
        self._base: dict[str, Any] | None = None

    def set_margin(self, margin: dict[str, Any]) -> None:
        """A StabilityMargin (as data) arrived now."""
        with self._lock:
            self._margin, self._margin_at = margin, self._clock()
            self._margin_seq += 1

    def set_alert(self, alert: dict[str, Any]) -> None:
        """A TipoverAlert (as data) arrived."""
        with self._lock:
            self._alert = alert

    def set_joints(self, q4: float, q5: float) -> None:
        """Boom and stick angles [rad] from the latest joint state."""
        with self._lock:
            self._joints = (q4, q5)

    def set_base(self, base: dict[str, Any]) -> None:
        """A BaseState (as data) arrived."""
        with self._lock:
            self._base = base

    def stale_reasons(self) -> list[str]:
        """Why the view must show STALE now (empty: the latest margin is fresh and valid)."""
        with self._lock:
            return self._stale_reasons(self._clock())

    def _stale_reasons(self, now: float) -> list[str]:
        margin, alert = self._margin, self._alert
        if margin is None:
            return ["no margin received yet on tipover/margin"]
        reasons = []
        age = now - self._margin_at
        if age > STALE_AFTER_S:
            reasons.append(f"no margin for {age:.1f} s (server clock)")
        if margin["level"] == AlertLevel.STALE:
            why = alert["reason"] if alert and alert["level"] == AlertLevel.STALE else ""
            reasons.append(f"predictor reports STALE{': ' + why if why else ''}")
        return reasons

    def _side_view(self) -> dict[str, object] | None:
        margin, base = self._margin, self._base
        if self._joints is None or (base is None and margin is None):
            return None
        if base is not None:  # the simulator's base state
            pitch, rear_height = base["pitch"], base["rear_edge_height"]
        else:  # a real machine: the predictor's pitch and rear-edge lift
            natural_length = self.model.params.suspension.natural_length
            pitch, rear_height = margin["pitch"], natural_length + margin["rear_edge_lift"]
        valid = margin is not None and margin["level"] != AlertLevel.STALE
        peak = margin["predicted_peak_pitch"] if valid else None
        return side_view(self.model, pitch, rear_height, *self._joints, peak_pitch=peak)

    def snapshot(self) -> dict[str, Any]:
        """Everything the page shows, JSON-ready (non-finite numbers as ``None``).

        ``margin_seq`` counts the margins received, so the page can tell a new margin from the
        same one sent again; ``margin_age_s`` is its age on the server's clock [s].
        """
        with self._lock:
            now = self._clock()
            margin = self._margin
            if margin is not None:
                margin = {**margin, "stamp_ns": _stamp_ns(margin["header"])}
            snap = {
                "margin": margin,
                "margin_seq": self._margin_seq,
                "margin_age_s": now - self._margin_at if margin is not None else None,
                "alert": self._alert,
                "stale": self._stale_reasons(now),
                "side_view": self._side_view(),
            }
        return _finite_or_none(snap)
