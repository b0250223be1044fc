"""State publisher node ``tipover_state_publisher``: the machine's URDF, frames and markers.

Publishes ``robot_description`` (std_msgs/String, latched: transient local, depth 1) once at
start, and, for every pair of ``joint_states`` and ``base/state`` with the same stamp, the
moving joints' transforms on ``/tf`` (``odom`` → ``base_link`` through the base's x, heave and
pitch joints, ``base_link`` → ``boom_link`` → ``stick_link``) and once the fixed ones on
``/tf_static`` (``imu_link``, ``tracks_link``, ``grapple_link``, ``payload_link``). Frames:
:mod:`tipover_core.description`. Relative names move with a namespace; ``/tf`` and
``/tf_static`` stay global, as tf2 listens there (to run two machines in one domain, remap them
or give each its own domain).

It also draws the predictor's ``tipover/margin`` as ``tipover/markers``
(``visualization_msgs/MarkerArray``, :mod:`tipover_sim.markers`) at most every
:data:`MARKER_PERIOD_S` of margin stamps, at the model state of the newest pair. Here rather
than in the predictor: this node already holds the machine and the base pose that the mass
centre and the ghost need, and the predictor's cycle is left as it was.

``tf2_msgs`` is not among the PyPI ROS wheels: ``scripts/setup.sh`` builds a stand-in with
its ``TFMessage`` (``ros2_ws/shims/tf2_msgs``) where no tf2_msgs is installed.

Parameters (read once at start), as the simulator's so both describe the same machine:
``machine_yaml`` (``""``: bundled), ``scenario`` (its machine sections and payload, through
``tipover_core.scenarios.build_machine`` as in the simulator), ``payload_kg``.

Run: ``python -m tipover_sim.state_publisher --ros-args -p scenario:=pick_and_place``.
"""

from __future__ import annotations

import sys

import numpy as np
from geometry_msgs.msg import TransformStamped
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from tf2_msgs.msg import TFMessage
from visualization_msgs.msg import MarkerArray

from tipover_core import description
from tipover_core.frames import JOINT_NAMES
from tipover_core.scenarios import build_machine, load_scenario
from tipover_msgs_sim.msg import BaseState, StabilityMargin
from tipover_ros import convert, qos
from tipover_ros.node_support import declare, run_node
from tipover_sim import transforms
from tipover_sim.markers import MarkerBuilder

MARKER_PERIOD_S = 0.1
"""[s] of margin stamps between two marker arrays (10 Hz of the predictor's 50 Hz)."""

LATCHED = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
"""robot_description and /tf_static: what robot_state_publisher and tf2 use."""

TF = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=100,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
"""/tf, as tf2's TransformBroadcaster and TransformListener."""


class StatePublisherNode(Node):
    """The machine's description and frames as a ROS node (parameters: module docstring)."""

    def __init__(self, **kwargs) -> None:
        """Build the description and wire the topics; ``kwargs`` go to ``Node``."""
        super().__init__("tipover_state_publisher", **kwargs)
        scenario_name = declare(self, "scenario", "", "scenario whose machine to describe")
        scenario = load_scenario(scenario_name) if scenario_name else None
        machine_yaml = declare(self, "machine_yaml", "", "machine YAML, empty: bundled")
        # the one builder, as the simulator: the scenario's machine sections and payload
        base = build_machine(scenario, machine_yaml)
        payload = declare(self, "payload_kg", base.params.payload_mass, "payload [kg]")
        self._model = build_machine(scenario, machine_yaml, payload_mass=payload)
        self._joints = description.joints(self._model)
        self._track = description.PivotTrack(self._model)
        self._joint_state: JointState | None = None
        self._base_state: BaseState | None = None
        self._state: tuple[np.ndarray, int] | None = None  # (q, phase) of the newest pair
        self._last_marker_ns: int | None = None
        urdf = description.urdf(self._model)
        self._markers = MarkerBuilder(self._model, urdf)
        self.create_publisher(String, "robot_description", LATCHED).publish(String(data=urdf))
        self._pub_markers = self.create_publisher(MarkerArray, "tipover/markers", qos.MARGIN)
        self._pub_tf = self.create_publisher(TFMessage, "/tf", TF)
        static = transforms.fixed(self._joints, self.get_clock().now().to_msg())
        self.create_publisher(TFMessage, "/tf_static", LATCHED).publish(
            TFMessage(transforms=static)
        )
        self.create_subscription(JointState, "joint_states", self._on_joints, qos.STATE)
        self.create_subscription(BaseState, "base/state", self._on_base, qos.STATE)
        self.create_subscription(StabilityMargin, "tipover/margin", self._on_margin, qos.MARGIN)

    def _on_joints(self, msg: JointState) -> None:
        self._joint_state = msg
        self._publish_pair()

    def _on_base(self, msg: BaseState) -> None:
        self._base_state = msg
        self._publish_pair()

    def _on_margin(self, msg: StabilityMargin) -> None:
        ns = convert.stamp_to_ns(msg.header.stamp)
        # a stamp that went back (a replay restarted) starts the period afresh
        due = self._last_marker_ns is None or not (
            0 <= ns - self._last_marker_ns < MARKER_PERIOD_S * 1e9
        )
        if self._state is None or not due:
            return
        self._last_marker_ns = ns
        self._pub_markers.publish(self._markers.build(msg, *self._state))

    def moving_transforms(self, joints: JointState, base: BaseState) -> list[TransformStamped]:
        """The /tf transforms (``geometry_msgs/TransformStamped``) of one pair of states."""
        names = list(joints.name)
        q4, q5 = (joints.position[names.index(name)] for name in JOINT_NAMES)
        q, phase = self._track.q(base.phase, base.pitch, base.rear_edge_height,
                                 base.front_edge_height, q4, q5)  # fmt: skip
        self._state = (q, phase)
        positions = description.joint_positions(self._model, q, phase)
        return transforms.moving(self._joints, positions, joints.header.stamp)

    def _publish_pair(self) -> None:
        joints, base = self._joint_state, self._base_state
        if joints is None or base is None or joints.header.stamp != base.header.stamp:
            return
        self._joint_state = self._base_state = None  # each pair once
        if not set(JOINT_NAMES) <= set(joints.name):
            self.get_logger().warning(
                f"/joint_states lacks {JOINT_NAMES}: {list(joints.name)}",
                throttle_duration_sec=5.0,
            )
            return
        self._pub_tf.publish(TFMessage(transforms=self.moving_transforms(joints, base)))


def main(args: list[str] | None = None) -> int:
    """Run the state publisher until Ctrl-C or shutdown; 1 on bad parameters."""
    return run_node(StatePublisherNode, args)


if __name__ == "__main__":
    sys.exit(main())
