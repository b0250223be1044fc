"""The predictor's parameters, each defined once: key, default, unit, allowed range, meaning.

:data:`PARAMETERS` is the one schema. Everything that names a parameter is derived from it:
:meth:`tipover_core.monitor_config.MonitorConfig.from_dict` (which keys it takes and the
ranges it enforces), the predictor node's declarations (descriptions with units,
``floating_point_range`` / ``integer_range``) and its on-set vetting rules, the offline
``evaluate --params`` reader, ``config/predictor.yaml`` (:func:`render_yaml`) and
``docs/parameters.md`` (:func:`render_markdown`); ``tests/unit/test_monitor_params.py`` fails
when one of them drifts from it.

Keys carry human units (``horizon_s``, ``rate_hz``: see ``docs/conventions.md``); the
monitor's configuration holds the same values under SI names (:attr:`Param.field`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from tipover_core.frames import JOINT_NAMES

Value = float | int | str | tuple[str, ...]
"""A parameter value: the types a ROS parameter of this schema can have."""


@dataclass(frozen=True)
class Range:
    """Allowed interval of a numeric parameter; an open end excludes its bound.

    ``inf`` as an open upper end means "finite". NaN is outside every range.
    """

    low: float = -math.inf
    high: float = math.inf
    low_open: bool = False
    high_open: bool = False

    def contains(self, value: float) -> bool:
        """Whether ``value`` lies in the interval (NaN never does)."""
        above = value > self.low if self.low_open else value >= self.low
        below = value < self.high if self.high_open else value <= self.high
        return above and below

    def __str__(self) -> str:
        """The interval in words, e.g. ``a finite number > 0`` or ``a number in [0, 1)``."""
        if self.low == -math.inf and self.high == math.inf:
            return "a finite number" if self.low_open and self.high_open else "a number"
        if self.high == math.inf and self.high_open:
            op = ">" if self.low_open else ">="
            return f"a finite number {op} {self.low:g}"
        left, right = "(" if self.low_open else "[", ")" if self.high_open else "]"
        return f"a number in {left}{self.low:g}, {self.high:g}{right}"


POSITIVE = Range(0.0, math.inf, low_open=True, high_open=True)
"""A finite number > 0."""

NON_NEGATIVE = Range(0.0, math.inf, high_open=True)
"""A finite number >= 0."""

FRACTION = Range(0.0, 1.0, high_open=True)
"""A fraction in [0, 1)."""

FINITE = Range(-math.inf, math.inf, low_open=True, high_open=True)
"""A finite number."""

AT_LEAST_ONE = Range(1, 2**31 - 1)
"""A count >= 1 (the upper end: what an int32 holds)."""


@dataclass(frozen=True)
class Param:
    """One parameter of the predictor.

    Attributes:
        key: ROS parameter name and YAML key (``thresholds.*``: in the ``thresholds`` map).
        default: default value; its type is the parameter's type.
        unit: unit in brackets as written in the docs (``s``, ``Hz``, ``kg``, ``rad``, ``m``,
            ``1`` for a ratio), empty for text and counts.
        description: what it is, in one line.
        range: allowed values of a number, ``None``: any.
        choices: allowed values of a text, empty: any.
        field: the :class:`~tipover_core.monitor_config.MonitorConfig` attribute (or, for
            ``thresholds.*``, the ``AlertThresholds`` one) it sets; empty for the node's own.
        declared_by: the module that declares it on the node, when not the predictor node
            itself (the start gate's parameters).
    """

    key: str
    default: Value
    unit: str
    description: str
    range: Range | None = None
    choices: tuple[str, ...] = ()
    field: str = ""
    declared_by: str = ""

    @property
    def group(self) -> str:
        """Its group: ``thresholds``, ``monitor`` (the monitor's other settings) or ``node``."""
        if self.key.startswith("thresholds."):
            return "thresholds"
        return "monitor" if self.field else "node"

    @property
    def name(self) -> str:
        """The key inside its YAML map (``caution_margin`` for ``thresholds.caution_margin``)."""
        return self.key.rsplit(".", 1)[-1]

    @property
    def requirement(self) -> str:
        """What a value must be, in words ('' when anything of its type goes)."""
        if self.range is not None:
            return str(self.range) if not isinstance(self.default, int) else (
                f"an integer >= {self.range.low:g}")  # fmt: skip
        if self.choices:
            return f"one of {list(self.choices)}"
        return ""

    def allows(self, value: Any) -> bool:
        """Whether ``value`` (of the parameter's type) meets the range or the choices."""
        if self.range is not None:
            return self.range.contains(value)
        if self.choices:
            return value in self.choices
        return True

    def described(self) -> str:
        """The description with its unit, as the node's ``ParameterDescriptor`` gives it."""
        return f"{self.description} [{self.unit}]" if self.unit else self.description


_HYPOTHESES = "the parameter hypotheses"
PARAMETERS: tuple[Param, ...] = (
    Param("machine_yaml", "", "", "machine YAML path; empty: the bundled paper machine"),
    Param(
        "payload_kg",
        -1.0,
        "kg",
        "payload mass if known; negative or NaN: estimated online",
        field="payload",
    ),
    Param(
        "horizon_s",
        3.0,
        "s",
        "prediction horizon: how far ahead each cycle rolls the machine forward",
        POSITIVE,
        field="horizon",
    ),
    Param(
        "rate_hz",
        50.0,
        "Hz",
        "prediction cycle rate (the /tipover/margin rate)",
        POSITIVE,
        field="rate",
    ),
    Param(
        "stale_s",
        0.2,
        "s",
        "a joint state or base pitch older than this gives STALE",
        POSITIVE,
        field="stale",
    ),
    Param(
        "deadman_s",
        0.2,
        "s",
        "a valve command older than this counts as neutral",
        POSITIVE,
        field="deadman",
    ),
    Param(
        "rollout_max_step_s",
        0.1,
        "s",
        "longest rollout integration step (adaptive, error-controlled below it)",
        POSITIVE,
        field="max_step",
    ),
    Param(
        "rollout_rtol",
        1e-6,
        "1",
        "relative error tolerance of the rollout integration",
        POSITIVE,
        field="rtol",
    ),
    Param(
        "band_every",
        3,
        "",
        f"cycles between two rollouts of {_HYPOTHESES}",
        AT_LEAST_ONE,
        field="band_every",
    ),
    Param(
        "payload_band",
        0.05,
        "1",
        "half-width of the payload hypotheses around a given payload, relative",
        FRACTION,
        field="payload_band",
    ),
    Param(
        "suspension_band",
        0.3,
        "1",
        "relative stiffness and damping drop of the soft-suspension hypothesis",
        FRACTION,
        field="suspension_band",
    ),
    Param(
        "joint_names",
        JOINT_NAMES,
        "",
        "names of the boom and stick joints in sensor_msgs/JointState",
        field="joint_names",
    ),
    Param(
        "pitch_source",
        "imu",
        "",
        "base pitch from /base/imu (imu) or /base/state (base_state)",
        choices=("imu", "base_state"),
    ),
    Param(
        "sensor_reliability",
        "best_effort",
        "",
        "QoS of the joint-state and pitch subscriptions: best_effort matches every driver "
        "(REP-2003); reliable loses no sample to a busy reader, which a bit-for-bit replay needs",
        choices=("best_effort", "reliable"),
    ),
    Param(
        "alert_heartbeat_s", 1.0, "s", "/tipover/alert is republished at least this often", POSITIVE
    ),
    Param(
        "min_subscribers",
        0,
        "",
        "subscribers of /tipover/margin to wait for before taking inputs (tipover run --record: 2)",
        declared_by="tipover_ros.subscriber_gate",
    ),
    Param(
        "wait_s",
        10.0,
        "s",
        "then take inputs with one subscriber",
        declared_by="tipover_ros.subscriber_gate",
    ),
    # the alert thresholds (tipover_core.alerts): the predicted quantities are those of the
    # worst rollout of the cycle, nominal or hypothesis
    Param(
        "thresholds.caution_margin",
        0.25,
        "1",
        "CAUTION when the predicted minimum static moment-margin fraction over the horizon "
        "is below this (danger_margin <= warning_margin <= caution_margin)",
        FINITE,
        field="caution_margin",
    ),
    Param(
        "thresholds.warning_margin",
        0.05,
        "1",
        "WARNING when the predicted minimum moment-margin fraction is below this",
        FINITE,
        field="warning_margin",
    ),
    Param(
        "thresholds.danger_margin",
        0.0,
        "1",
        "DANGER when the predicted minimum moment-margin fraction is below this",
        FINITE,
        field="danger_margin",
    ),
    Param(
        "thresholds.danger_rotation",
        0.0873,
        "rad",
        "DANGER when the base is predicted to pitch this far (0.0873 rad = 5 deg)",
        NON_NEGATIVE,
        field="danger_rotation",
    ),
    Param(
        "thresholds.warning_lift",
        0.05,
        "m",
        "WARNING when an edge is predicted to rise this far above the springs' natural length",
        NON_NEGATIVE,
        field="warning_lift",
    ),
    Param(
        "thresholds.release_s",
        0.5,
        "s",
        "a lower level is reported only after its condition held this long",
        NON_NEGATIVE,
        field="release_s",
    ),
    Param(
        "thresholds.margin_deadband",
        0.03,
        "1",
        "the margin thresholds are raised by this while a level is being released",
        NON_NEGATIVE,
        field="margin_deadband",
    ),
)
"""Every parameter of the predictor, in the order of ``config/predictor.yaml``."""

BY_KEY: Mapping[str, Param] = {p.key: p for p in PARAMETERS}
"""The parameters by key."""


def defaults() -> dict[str, Any]:
    """The defaults in the parameter-file structure (``thresholds`` as a nested map)."""
    out: dict[str, Any] = {}
    for p in PARAMETERS:
        if p.group == "thresholds":
            out.setdefault("thresholds", {})[p.name] = p.default
        else:
            out[p.key] = list(p.default) if isinstance(p.default, tuple) else p.default
    return out


def _yaml_value(value: Value) -> str:
    if isinstance(value, str):
        return f'"{value}"' if value == "" else value
    if isinstance(value, tuple):
        return "[" + ", ".join(value) + "]"
    if isinstance(value, float) and value != 0.0 and abs(value) < 1e-3:
        return f"{value:.1e}".replace("e-0", "e-")  # YAML 1.1 needs the dot: 1.0e-6
    return repr(value)


def render_yaml() -> str:
    """``config/predictor.yaml``: every parameter with its default, unit and meaning."""
    lines = [
        "# ROS parameters of the predictor node (tipover_predictor.predictor_node), with their "
        "defaults.",
        "# Generated from tipover_core.monitor_params (python -m tipover_core.monitor_params "
        "yaml);",
        "# tests/unit/test_monitor_params.py checks it. Every parameter is read once at start.",
        "# Use with `--ros-args --params-file predictor.yaml` or from launch/tipover_launch.py;",
        "# the key matches the node in any namespace (/**/).",
        "/**/tipover_predictor:",
        "  ros__parameters:",
    ]
    in_thresholds = False
    for p in PARAMETERS:
        indent = "    "
        if p.group == "thresholds":
            if not in_thresholds:
                lines.append("    thresholds:")
                in_thresholds = True
            indent = "      "
        entry = f"{indent}{p.name}: {_yaml_value(p.default)}"
        unit = f"[{p.unit}] " if p.unit else ""
        lines.append(f"{entry:<29} # {unit}{p.description}")
    return "\n".join(lines) + "\n"


def render_markdown() -> str:
    """``docs/parameters.md``: the table of every parameter."""
    rows = [
        "# Predictor parameters",
        "",
        "Generated from `tipover_core.monitor_params` (`python -m tipover_core.monitor_params "
        "markdown`); `tests/unit/test_monitor_params.py` checks that it is current. They are ROS "
        "parameters of the predictor node (read once at start), keys of "
        "`config/predictor.yaml` and of `tipover evaluate --params`. Alert levels and their "
        "hysteresis: `tipover_core/alerts.py`.",
        "",
        "| key | default | unit | allowed | description |",
        "|---|---|---|---|---|",
    ]
    for p in PARAMETERS:
        default = _yaml_value(p.default).strip('"') or "(empty)"
        allowed = p.requirement or "any"
        if p.declared_by:
            allowed += f" (declared by `{p.declared_by}`)"
        rows.append(f"| `{p.key}` | `{default}` | {p.unit or '-'} | {allowed} | "
                    f"{p.description} |")  # fmt: skip
    return "\n".join(rows) + "\n"


if __name__ == "__main__":
    import sys

    print({"yaml": render_yaml, "markdown": render_markdown}[sys.argv[1]](), end="")
