"""One named QoS profile per tipover topic, shared by publishers and subscribers.

Streams (state, margin) are published reliable with a short keep-last queue: a late sample is
worth less than the next one, but none is dropped on a healthy link. The predictor subscribes
to its sensor inputs best effort (:data:`SENSOR_INPUT`), which matches a reliable publisher as
well as the best-effort one most sensor drivers use (REP-2003); a reliable subscription would
refuse the latter ("incompatible QoS") and never see its messages. Commands are reliable too, so a
command to neutral is not lost. The alert is latched: reliable + transient-local, depth 1, so
a subscriber that joins late still gets the current level at once.

The predictor's outputs also offer a deadline and AUTOMATIC liveliness with a lease, so that a
consumer can tell a dead or stalled predictor from a quiet one (``docs/consumer.md``): a
subscriber that requests them (``tipover_predictor.watch``) gets a deadline-missed or
liveliness-changed event. DDS matches a subscription only if its requested deadline and lease
are no shorter than the offered ones; a subscriber that requests neither (the default, as
``ros2 topic echo``, ``tipover echo`` and the recorder do) matches as before.
"""

from __future__ import annotations

from rclpy.duration import Duration
from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    LivelinessPolicy,
    QoSProfile,
    ReliabilityPolicy,
)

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
best effort, so reliable and best-effort drivers both match). With
``sensor_reliability:=reliable`` they use :data:`STATE` instead: no sample lost to a busy
reader, so a recorded run replays bit for bit; best-effort publishers are then refused."""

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

PREDICTOR_LEASE_S = 0.5
"""Liveliness lease of the predictor's outputs [s]: a killed predictor is declared not alive
this long after its last assertion (Fast DDS asserts AUTOMATIC liveliness every 2/3 lease)."""

MARGIN_DEADLINE_S = 0.2
"""Longest offered gap between two /tipover/margin messages [s]: 10 periods at 50 Hz."""

ALERT_DEADLINE_S = 2.0
"""Longest offered gap between two /tipover/alert messages [s]: twice the default
``alert_heartbeat_s`` (1 s), so a predictor with the default heartbeat never misses it."""

MARGIN = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=10,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
    deadline=Duration(seconds=MARGIN_DEADLINE_S),
    liveliness=LivelinessPolicy.AUTOMATIC,
    liveliness_lease_duration=Duration(seconds=PREDICTOR_LEASE_S),
)
"""/tipover/margin (StabilityMargin, 50 Hz), with deadline and liveliness lease."""

ALERT = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
    deadline=Duration(seconds=ALERT_DEADLINE_S),
    liveliness=LivelinessPolicy.AUTOMATIC,
    liveliness_lease_duration=Duration(seconds=PREDICTOR_LEASE_S),
)
"""/tipover/alert (TipoverAlert): latched, the latest alert only; deadline and lease."""

DIAGNOSTICS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=10,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
"""/diagnostics (DiagnosticArray, 1 Hz), as diagnostic_aggregator expects."""


def any_publisher(profile: QoSProfile) -> QoSProfile:
    """``profile`` requesting no deadline and no lease: matches every publisher of the topic.

    What a plain listener subscribes with (view, launcher, tests): a bag player or an older
    predictor offers no deadline, which a subscription requesting :data:`MARGIN`'s would
    refuse to match. A consumer that must detect a dead predictor uses ``TipoverWatch``.
    """
    return QoSProfile(
        history=profile.history,
        depth=profile.depth,
        reliability=profile.reliability,
        durability=profile.durability,
    )


MARGIN_ANY = any_publisher(MARGIN)
"""Subscription to /tipover/margin from any publisher (predictor or bag player)."""

ALERT_ANY = any_publisher(ALERT)
"""Subscription to /tipover/alert from any publisher (predictor or bag player)."""
