"""``geometry_msgs/TransformStamped`` of the machine's description joints (for /tf, /tf_static).

The joints, their frames and their positions come from :mod:`tipover_core.description`; this
module only puts them into messages: one transform per joint, parent frame in
``header.frame_id``, child in ``child_frame_id``, translation [m] and rotation (unit
quaternion) of the child frame in the parent.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from builtin_interfaces.msg import Time
from geometry_msgs.msg import Quaternion, Transform, TransformStamped, Vector3
from std_msgs.msg import Header

from tipover_core.description import Joint


def transform(joint: Joint, position: float, stamp: Time) -> TransformStamped:
    """The child frame of ``joint`` in its parent at ``position`` [m or rad], stamped."""
    t, q = joint.transform(position)
    return TransformStamped(
        header=Header(stamp=stamp, frame_id=joint.parent),
        child_frame_id=joint.child,
        transform=Transform(
            translation=Vector3(x=float(t[0]), y=float(t[1]), z=float(t[2])),
            rotation=Quaternion(x=float(q[0]), y=float(q[1]), z=float(q[2]), w=float(q[3])),
        ),
    )


def moving(
    joints: Sequence[Joint], positions: Mapping[str, float], stamp: Time
) -> list[TransformStamped]:
    """Transforms of the joints that move (for /tf), at ``positions`` (joint name -> value)."""
    return [transform(j, positions[j.name], stamp) for j in joints if j.kind != "fixed"]


def fixed(joints: Sequence[Joint], stamp: Time) -> list[TransformStamped]:
    """Transforms of the fixed joints (for /tf_static)."""
    return [transform(j, 0.0, stamp) for j in joints if j.kind == "fixed"]
