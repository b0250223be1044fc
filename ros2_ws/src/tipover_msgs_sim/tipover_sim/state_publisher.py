"""State publisher node ``tipover_state_publisher``: the machine's URDF and its frames.

Publishes ``robot_description`` (std_msgs/String, latched: transient local, depth 1; a relative
name, so a namespace moves it) once at start, and, for every pair of ``/joint_states`` and
``/base/state`` with the same stamp, the moving joints' transforms on ``/tf`` (``odom`` →
``base_link`` through the base's x, heave and pitch joints, ``base_link`` → ``boom_link`` →
``stick_link``) and once the fixed ones on ``/tf_static`` (``imu_link``, ``tracks_link``,
``grapple_link``, ``payload_link``). Frames: :mod:`tipover_core.description`.

``/tf`` and ``/tf_static`` need ``tf2_msgs``, which the PyPI ROS wheels do not carry: without
it the node says so once and publishes ``robot_description`` alone.

Parameters (read once at start), as the simulator's so both describe the same machine:
``machine_yaml`` (``""``: bundled), ``scenario`` (its payload), ``payload_kg``.

Run: ``python -m tipover_sim.state_publisher --ros-args -p scenario:=pick_and_place``.
"""

from __future__ import annotations

import sys

from geometry_msgs.msg import TransformStamped
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from tipover_core import description
from tipover_core.frames import JOINT_NAMES
from tipover_core.model import LogLoaderModel
from tipover_core.scenarios import load_scenario
from tipover_msgs_sim.msg import BaseState
from tipover_ros import qos
from tipover_ros.node_support import declare, run_node
from tipover_sim import transforms

try:
    from tf2_msgs.msg import TFMessage
except ImportError:  # the PyPI wheels (ros-jazzy-common-interfaces) have no tf2_msgs
    TFMessage = None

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
        scenario_name = declare(self, "scenario", "", "scenario whose payload to describe")
        scenario = load_scenario(scenario_name) if scenario_name else None
        base = LogLoaderModel(declare(self, "machine_yaml", "", "machine YAML, empty: bundled")
                              or None)  # fmt: skip
        payload = base.params.payload_mass
        if scenario is not None and scenario.payload_mass is not None:
            payload = scenario.payload_mass
        self._model = LogLoaderModel(
            base.params, payload_mass=declare(self, "payload_kg", payload, "payload [kg]")
        )
        self._joints = description.joints(self._model)
        self._track = description.PivotTrack(self._model)
        self._joint_state: JointState | None = None
        self._base_state: BaseState | None = None
        self.create_publisher(String, "robot_description", LATCHED).publish(
            String(data=description.urdf(self._model))
        )
        if TFMessage is None:
            self.get_logger().warning("tf2_msgs is not installed: no /tf and /tf_static")
            return
        self._pub_tf = self.create_publisher(TFMessage, "/tf", TF)
        static = transforms.fixed(self._joints, self.get_clock().now().to_msg())
        self.create_publisher(TFMessage, "/tf_static", LATCHED).publish(
            TFMessage(transforms=static)
        )
        self.create_subscription(JointState, "/joint_states", self._on_joints, qos.STATE)
        self.create_subscription(BaseState, "/base/state", self._on_base, qos.STATE)

    def _on_joints(self, msg: JointState) -> None:
        self._joint_state = msg
        self._publish_pair()

    def _on_base(self, msg: BaseState) -> None:
        self._base_state = msg
        self._publish_pair()

    def moving_transforms(self, joints: JointState, base: BaseState) -> list[TransformStamped]:
        """The /tf transforms (``geometry_msgs/TransformStamped``) of one pair of states."""
        names = list(joints.name)
        q4, q5 = (joints.position[names.index(name)] for name in JOINT_NAMES)
        q, phase = self._track.q(base.phase, base.pitch, base.rear_edge_height,
                                 base.front_edge_height, q4, q5)  # fmt: skip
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
