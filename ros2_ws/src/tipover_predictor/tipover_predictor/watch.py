"""A consumer's view of the predictor: its alert level, or STALE when it is dead or stalled.

:class:`TipoverWatch` implements the contract of ``docs/consumer.md`` on any rclpy node: it
subscribes ``tipover/margin`` and ``tipover/alert`` (relative: the node's namespace) with the
deadline and liveliness lease of ``tipover_ros.qos``, and reports STALE when

- no margin has arrived for ``stale_after_s`` (its own watchdog on the steady clock),
- the margin's or the alert's requested deadline is missed (a QoS event),
- the predictor's liveliness is lost (a QoS event: its lease ran out, e.g. after a SIGKILL),
- a new predictor instance appears (the margin's publication sequence number goes back, or
  the liveliness event counts a new writer), or
- the predictor itself says STALE.

After STALE the level comes back only with the second margin in a row that is on time: the
first margin after a gap may be the last one of a dying predictor or the first of a new one.
Otherwise the level is the newest margin's (OK, CAUTION, WARNING, DANGER).

``tipover watch`` (:mod:`tipover_predictor.watch_cli`) prints one line per level change.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.qos import QoSProfile

from tipover_core.alerts import AlertLevel
from tipover_msgs_sim.msg import StabilityMargin, TipoverAlert
from tipover_ros import qos

STALE = TipoverAlert.LEVEL_STALE

LEVEL_NAMES = tuple(level.name for level in AlertLevel)
"""Names of the alert levels, by value ("OK" ... "STALE")."""

STALE_AFTER_S = 0.25
"""Default watchdog: no margin for this long is STALE [s] (12.5 periods at 50 Hz)."""

_CHECK_PERIOD_S = 0.02  # watchdog timer period, steady clock [s]


def _requested(offered: QoSProfile, deadline_s: float) -> QoSProfile:
    """A subscription QoS requesting ``deadline_s`` (>= the offer) and the offered lease."""
    return QoSProfile(
        history=offered.history,
        depth=offered.depth,
        reliability=offered.reliability,
        durability=offered.durability,
        deadline=Duration(seconds=deadline_s),
        liveliness=offered.liveliness,
        liveliness_lease_duration=offered.liveliness_lease_duration,
    )


class TipoverWatch:
    """Tracks the predictor's level on ``node``; STALE when the predictor is dead or stalled.

    Args:
        node: the node to subscribe on (its executor must spin).
        on_change: called with ``(level, reason)`` on every change of level.
        stale_after_s: no margin for longer than this is STALE [s]; at least
            ``qos.MARGIN_DEADLINE_S`` (the deadline requested from the predictor).
    """

    def __init__(
        self,
        node: Node,
        on_change: Callable[[int, str], None] | None = None,
        stale_after_s: float = STALE_AFTER_S,
    ) -> None:
        """Subscribe the margin and the alert and start the watchdog."""
        if not stale_after_s >= qos.MARGIN_DEADLINE_S:
            raise ValueError(
                f"expected stale_after_s >= {qos.MARGIN_DEADLINE_S} (the offered deadline),"
                f" got {stale_after_s}"
            )
        self._node = node
        self._on_change = on_change
        self.stale_after_s = stale_after_s
        self.level = STALE
        self.reason = "no margin yet"
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._last_rx_s: float | None = None  # steady-clock time of the newest margin [s]
        self._last_seq: int | None = None  # its publication sequence number
        self._on_time = 0  # margins in a row received on time since the last STALE
        self._alert_reason = ""
        self._alert_level: int | None = None
        margin_events = SubscriptionEventCallbacks(
            deadline=lambda _: self._stale("margin deadline missed"),
            liveliness=self._on_liveliness,
        )
        alert_events = SubscriptionEventCallbacks(
            deadline=lambda _: self._stale("alert deadline missed")
        )
        self.subscriptions = [
            node.create_subscription(
                StabilityMargin,
                "tipover/margin",
                self._on_margin,
                _requested(qos.MARGIN, stale_after_s),
                event_callbacks=margin_events,
            ),
            node.create_subscription(
                TipoverAlert,
                "tipover/alert",
                self._on_alert,
                _requested(qos.ALERT, qos.ALERT_DEADLINE_S),
                event_callbacks=alert_events,
            ),
        ]
        self.timer = node.create_timer(_CHECK_PERIOD_S, self._check, clock=self._steady)

    @property
    def level_name(self) -> str:
        """Name of the current level ("OK" ... "STALE")."""
        return LEVEL_NAMES[self.level]

    def _now_s(self) -> float:
        return self._steady.now().nanoseconds * 1e-9

    def _set(self, level: int, reason: str) -> None:
        if level == self.level:
            return
        self.level, self.reason = level, reason
        if self._on_change is not None:
            self._on_change(level, reason)

    def _stale(self, reason: str) -> None:
        self._on_time = 0
        self._set(STALE, reason)

    def _on_margin(self, msg: StabilityMargin, info: dict[str, Any]) -> None:
        now = self._now_s()
        seq = info.get("publication_sequence_number")
        restarted = seq is not None and self._last_seq is not None and seq <= self._last_seq
        late = self._last_rx_s is None or now - self._last_rx_s > self.stale_after_s
        self._last_rx_s, self._last_seq = now, seq
        if restarted:
            self._stale("predictor restarted (margin sequence number went back)")
            self._on_time = 1  # this margin is the new instance's first
            return
        if late:
            self._stale("first margin after a gap")
            self._on_time = 1
            return
        self._on_time += 1
        if self.level == STALE and self._on_time < 2:
            return
        level = int(msg.level)
        reason = self._alert_reason if self._alert_level == level else LEVEL_NAMES[level]
        self._set(level, reason)

    def _on_alert(self, msg: TipoverAlert) -> None:
        self._alert_level, self._alert_reason = int(msg.level), msg.reason

    def _on_liveliness(self, status: Any) -> None:
        if status.not_alive_count_change > 0 or status.alive_count == 0:
            self._stale("predictor liveliness lost")
        elif status.alive_count_change > 0 and self._last_rx_s is not None:
            self._stale("new predictor instance")

    def _check(self) -> None:
        if self._last_rx_s is not None and self._now_s() - self._last_rx_s > self.stale_after_s:
            ms = (self._now_s() - self._last_rx_s) * 1e3
            if self.level != STALE:
                self._stale(f"no margin for {ms:.0f} ms")

    def destroy(self) -> None:
        """Remove the subscriptions and the timer from the node."""
        for sub in self.subscriptions:
            self._node.destroy_subscription(sub)
        self._node.destroy_timer(self.timer)
