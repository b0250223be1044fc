"""The project's topics: names, message types and the QoS their publishers offer.

The recorder subscribes to these by default, and the offline tools (bag generation,
evaluation) write them with these types and QoS, so their bags look like recorded ones.

Names here are the bag's names: the topics as they are in the root namespace. The nodes use
them relative (:func:`node_topic`: ``joint_states``, ``tipover/margin``), so that a namespace
(``--ros-args -r __ns:=/loader2``) moves a whole machine's topics, while ``/clock`` (one clock
per graph) and ``/diagnostics`` (aggregated system-wide) stay absolute, as ROS has them.
"""

from __future__ import annotations

from rclpy.qos import QoSProfile

from tipover_ros import qos

PROJECT_TOPICS: dict[str, tuple[str, QoSProfile]] = {
    "/valves/boom": ("tipover_msgs_sim/msg/ValveCommand", qos.VALVE),
    "/valves/stick": ("tipover_msgs_sim/msg/ValveCommand", qos.VALVE),
    "/joint_states": ("sensor_msgs/msg/JointState", qos.STATE),
    "/base/state": ("tipover_msgs_sim/msg/BaseState", qos.STATE),
    "/base/imu": ("sensor_msgs/msg/Imu", qos.STATE),
    "/hydraulics/state": ("tipover_msgs_sim/msg/HydraulicState", qos.STATE),
    "/tipover/margin": ("tipover_msgs_sim/msg/StabilityMargin", qos.MARGIN),
    "/tipover/alert": ("tipover_msgs_sim/msg/TipoverAlert", qos.ALERT),
    "/diagnostics": ("diagnostic_msgs/msg/DiagnosticArray", qos.DIAGNOSTICS),
    "/clock": ("rosgraph_msgs/msg/Clock", qos.CLOCK),
}
"""Topic name -> (message type, QoS of its publisher)."""

MARGIN_TOPIC = "/tipover/margin"
ALERT_TOPIC = "/tipover/alert"
JOINT_TOPIC = "/joint_states"
BASE_TOPIC = "/base/state"
IMU_TOPIC = "/base/imu"
VALVE_TOPICS = ("/valves/boom", "/valves/stick")
"""Valve topics in the order of the core's function index (0 boom, 1 stick)."""

GLOBAL_TOPICS = frozenset({"/clock", "/diagnostics"})
"""The project topics that stay absolute in a namespace."""


def node_topic(topic: str) -> str:
    """The name a node gives a project topic: relative, but for the :data:`GLOBAL_TOPICS`.

    >>> node_topic("/tipover/margin"), node_topic("/clock")
    ('tipover/margin', '/clock')
    """
    return topic if topic in GLOBAL_TOPICS else topic.lstrip("/")
