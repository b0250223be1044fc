"""The tf2_msgs stand-in (ros2_ws/shims/tf2_msgs): the standard interface, apart from the build.

Its ``TFMessage`` must be the real one on the wire: the same fields and the same RIHS01 type
hash, or a full ROS install's tools (tf2, RViz, Foxglove through rosbag2) would refuse its
``/tf``. Two references, both independent of this build: rosbags' (its ``ROS2_JAZZY`` type
store carries tf2_msgs from the ROS release and computes RIHS01 as rosidl does) and the value
that public Jazzy graphs show for ``/tf`` (e.g. in the DDS and zenoh discovery keys
``tf2_msgs::msg::dds_::TFMessage_/RIHS01_e369…`` of several public ROS 2 projects).
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
SHIMS = REPO / "ros2_ws/shims"
TYPE = "tf2_msgs/msg/TFMessage"
JAZZY_HASH = "RIHS01_e369d0f05a23ae52508854b66f6aa0437f3449d652e8cbf22d5abe85d020f087"
"""RIHS01 of tf2_msgs/msg/TFMessage on ROS 2 Jazzy, as public Jazzy graphs advertise it."""


def test_the_shim_is_the_one_line_interface_and_hidden_from_the_main_build():
    assert (SHIMS / "tf2_msgs/msg/TFMessage.msg").read_text() == (
        "geometry_msgs/TransformStamped[] transforms\n"
    )
    assert (SHIMS / "COLCON_IGNORE").is_file()  # colcon (base path ros2_ws) skips ros2_ws/shims


def test_rosbags_jazzy_has_the_same_definition():
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    ours = get_types_from_msg((SHIMS / "tf2_msgs/msg/TFMessage.msg").read_text(), TYPE)
    assert ours[TYPE] == store.fielddefs[TYPE]


@pytest.mark.ros
def test_the_built_type_hash_is_the_real_one():
    """The rosidl hash of the installed tf2_msgs (the shim, or a ROS install's) equals rosbags'."""
    from ament_index_python.packages import get_package_share_directory
    from rosbags.typesys import Stores, get_typestore

    described = json.loads(
        (Path(get_package_share_directory("tf2_msgs")) / "msg/TFMessage.json").read_text()
    )
    hashes = {h["type_name"]: h["hash_string"] for h in described["type_hashes"]}
    reference = get_typestore(Stores.ROS2_JAZZY).hash_rihs01(TYPE)
    assert hashes[TYPE] == reference == JAZZY_HASH


@pytest.mark.ros
def test_tf_messages_round_trip_through_cdr():
    from geometry_msgs.msg import TransformStamped
    from rclpy.serialization import deserialize_message, serialize_message
    from tf2_msgs.msg import TFMessage

    msg = TFMessage(transforms=[TransformStamped(child_frame_id="base_link")])
    msg.transforms[0].header.frame_id = "odom"
    msg.transforms[0].transform.rotation.w = 1.0
    back = deserialize_message(serialize_message(msg), TFMessage)
    assert back == msg
