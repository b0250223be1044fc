"""The predictor node's parameters, declared from the one schema (``tipover_core.monitor_params``).

Each parameter gets a read-only ``ParameterDescriptor`` whose description gives its unit and
whose ``floating_point_range`` / ``integer_range`` gives its interval where it has one (open
ends and finiteness, which a ROS range cannot say, are left to the on-set rules); the on-set
callback vets every value by the schema's range or choices before it is taken.
"""

from __future__ import annotations

import math
from typing import Any

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.node import Node

from tipover_core.monitor_params import PARAMETERS, Param
from tipover_ros.node_support import Rule, require


def descriptor(p: Param) -> ParameterDescriptor:
    """The read-only descriptor of ``p``: description with unit, range where it has one."""
    d = ParameterDescriptor(description=p.described(), read_only=True)
    if p.range is not None:
        if isinstance(p.default, int):
            d.integer_range = [IntegerRange(from_value=int(p.range.low),
                                            to_value=int(p.range.high), step=0)]  # fmt: skip
        elif math.isfinite(p.range.low) or math.isfinite(p.range.high):
            interval = FloatingPointRange(from_value=p.range.low, to_value=p.range.high, step=0.0)
            d.floating_point_range = [interval]
    return d


def rules() -> dict[str, Rule]:
    """The on-set vetting rules: each ranged or constrained parameter's, from the schema."""
    return {p.key: (p.allows, p.requirement) for p in PARAMETERS if p.requirement}


def declare_all(node: Node) -> dict[str, Any]:
    """Vet and declare the predictor's parameters on ``node``; their values.

    The values come in the parameter-file structure (``thresholds`` as a nested map). Those
    another module declares (``Param.declared_by``: the start gate) are left to it.
    """
    node.add_on_set_parameters_callback(require(rules()))
    values: dict[str, Any] = {}
    for p in PARAMETERS:
        if p.declared_by:
            continue
        default = list(p.default) if isinstance(p.default, tuple) else p.default
        value = node.declare_parameter(p.key, default, descriptor(p)).value
        if p.group == "thresholds":
            values.setdefault("thresholds", {})[p.name] = value
        else:
            values[p.key] = value
    return values
