"""Where the predictor takes the base pitch from: ``pitch_source`` -> topic, type, conversion.

The one table the predictor node (its subscription) and the offline evaluation (the bag topic
it reads) share; its keys are the choices of ``pitch_source`` in
:mod:`tipover_core.monitor_params` (a test checks both).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, NamedTuple

from sensor_msgs.msg import Imu

from tipover_msgs_sim.msg import BaseState
from tipover_predictor.bags.topics import BASE_TOPIC, IMU_TOPIC
from tipover_ros import convert


class PitchSource(NamedTuple):
    """A source of the base pitch.

    Attributes:
        topic: the topic (as recorded in bags, and the node's default name).
        msg_type: its message class.
        fields: message -> (stamp [s], q3 [rad, nose up], q̇3 [rad/s]); raises ``StateError``
            when the message holds no usable pitch.
    """

    topic: str
    msg_type: type
    fields: Callable[[Any], tuple[float, float, float]]


PITCH_SOURCES: dict[str, PitchSource] = {
    "imu": PitchSource(IMU_TOPIC, Imu, convert.pitch_from_imu),
    "base_state": PitchSource(BASE_TOPIC, BaseState, convert.pitch_from_base_state),
}
"""``pitch_source`` -> where the pitch comes from."""
