"""One named QoS profile per tipover topic, shared by publishers and subscribers.

Streams (state, margin) are published reliable with a short keep-last queue: a late sample is
worth less than the next one, but none is dropped on a healthy link. The predictor subscribes
to its sensor inputs best effort (:data:`SENSOR_INPUT`), which matches a reliable publisher as
well as the best-effort one most sensor drivers use (REP-2003); a reliable subscription would
refuse the latter ("incompatible QoS") and never see its messages. Commands are reliable too, so a
command to neutral is not lost. The alert is latched: reliable + transient-local, depth 1, so
a subscriber that joins late still gets the current level at once.
"""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

STATE = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=10,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
"""/joint_states, /base/state, /base/imu, /hydraulics/state as published (simulator, 100 Hz)."""

SENSOR_INPUT = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=10,
    reliability=ReliabilityPolicy.BEST_EFFORT,
    durability=DurabilityPolicy.VOLATILE,
)
"""The predictor's subscriptions to /joint_states and its pitch source (REP-2003 sensor data:
best effort, so reliable and best-effort drivers both match)."""

VALVE = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=10,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
"""/valves/boom, /valves/stick (ValveCommand)."""

CLOCK = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.BEST_EFFORT,
    durability=DurabilityPolicy.VOLATILE,
)
"""/clock: only the latest time matters (what rclpy's own time source subscribes with)."""

MARGIN = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=10,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
"""/tipover/margin (StabilityMargin, 50 Hz)."""

ALERT = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
"""/tipover/alert (TipoverAlert): latched, the latest alert only."""

DIAGNOSTICS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=10,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
"""/diagnostics (DiagnosticArray, 1 Hz), as diagnostic_aggregator expects."""
