"""Helpers of the bag tests: message samples and field comparison.

For the node processes, see ``tests/node_processes.py``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np


def assert_fields_equal(expected: Any, actual: Any, where: str = "msg") -> None:
    """Every field of the rclpy message ``expected`` equals that of ``actual`` (any decoder).

    Numbers compare exactly (NaN equals NaN), arrays element-wise; never raw bytes.
    """
    for name in expected.get_fields_and_field_types():
        e, a = getattr(expected, name), getattr(actual, name)
        path = f"{where}.{name}"
        if hasattr(e, "get_fields_and_field_types"):
            assert_fields_equal(e, a, path)
        elif isinstance(e, str):
            assert a == e, path
        elif isinstance(e, bytes):  # a `byte` field: rclpy gives bytes, decoders an int
            assert int(a) == int.from_bytes(e, "little"), path
        elif isinstance(e, list | tuple) and e and hasattr(e[0], "get_fields_and_field_types"):
            assert len(a) == len(e), path
            for i, (ei, ai) in enumerate(zip(e, a, strict=True)):
                assert_fields_equal(ei, ai, f"{path}[{i}]")
        elif isinstance(e, list | tuple) and e and isinstance(e[0], str):
            assert list(a) == list(e), path
        elif isinstance(e, float | int | bool):
            assert (a == e) or (math.isnan(e) and math.isnan(a)), f"{path}: {a!r} != {e!r}"
        else:  # numeric sequences: array.array, numpy arrays, lists
            np.testing.assert_array_equal(
                np.asarray(a, dtype=float), np.asarray(e, dtype=float), err_msg=path
            )


def sample_messages(i: int) -> dict[str, Any]:
    """One rclpy message per project topic, with field values that depend on ``i``."""
    from builtin_interfaces.msg import Time
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
    from sensor_msgs.msg import Imu, JointState

    from tipover_msgs_sim.msg import (
        BaseState,
        HydraulicState,
        StabilityMargin,
        TipoverAlert,
        ValveCommand,
    )

    stamp = Time(sec=1000 + i, nanosec=(7919 * i) % 1_000_000_000)
    x = 0.001 * i + 0.123456789
    js = JointState(
        name=["boom_joint", "stick_joint"],
        position=[x, -2 * x],
        velocity=[0.5 * x, 1e-3],
        effort=[1e5 + i, -2.5e4],
    )
    js.header.stamp = stamp
    imu = Imu()
    imu.header.stamp, imu.header.frame_id = stamp, "base_link"
    imu.orientation.y, imu.orientation.w = math.sin(x / 2), math.cos(x / 2)
    imu.angular_velocity.y = -x
    imu.linear_acceleration.z = 9.81 + x
    imu.orientation_covariance[0] = x
    base = BaseState(
        pitch=x,
        pitch_rate=-x,
        heave=0.4,
        heave_rate=1e-4,
        phase=i % 3,
        rear_edge_height=0.5 + x,
        front_edge_height=0.45,
        rear_edge_force=1e5,
        front_edge_force=2e5,
        pivot_friction_force=-3.0,
    )
    base.header.stamp, base.header.frame_id = stamp, "base_link"
    hyd = HydraulicState(
        name=["boom", "stick"],
        spool=[x, -x],
        cap_pressure=[1e7, 2e7 + i],
        rod_pressure=[1e6, 3e6],
        cylinder_force=[4e5, -1e5],
        cylinder_length=[2.5, 3.1],
    )
    hyd.header.stamp = stamp
    margin = StabilityMargin(
        level=i % 5,
        moment_margin_front=1e5 * x,
        pitch=x,
        horizon=3.0,
        branch=1,
        predicted_min_margin=0.3,
        time_to_liftoff=math.inf,
        time_to_no_return=math.nan,
        payload_mass=5000.0,
    )
    margin.header.stamp = stamp
    alert = TipoverAlert(
        level=i % 4,
        level_name="WARNING",
        time_to_tipover=1.25 + x,
        reason=f"front-edge lift-off predicted in {x:.2f} s",
    )
    alert.header.stamp = stamp
    diag = DiagnosticArray(
        status=[
            DiagnosticStatus(
                level=DiagnosticStatus.WARN,
                name="tipover",
                message="m",
                hardware_id="log_loader",
                values=[KeyValue(key="k", value=str(i))],
            )
        ]
    )
    diag.header.stamp = stamp
    boom = ValveCommand(spool=0.5 * math.sin(i))
    boom.header.stamp = stamp
    stick = ValveCommand(spool=-0.25)
    stick.header.stamp = stamp
    return {
        "/joint_states": js,
        "/base/imu": imu,
        "/base/state": base,
        "/hydraulics/state": hyd,
        "/tipover/margin": margin,
        "/tipover/alert": alert,
        "/diagnostics": diag,
        "/valves/boom": boom,
        "/valves/stick": stick,
    }
