"""The project's topics: names, message types and the QoS their publishers offer.

The recorder subscribes to these by default, and the offline tools (bag generation,
evaluation) write them with these types and QoS, so their bags look like recorded ones.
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
