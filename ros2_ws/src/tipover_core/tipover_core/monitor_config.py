"""The monitor's configuration (:class:`MonitorConfig`), read by the one parameter schema.

The keys, their ranges and their defaults are those of :mod:`tipover_core.monitor_params`;
this module maps them to the SI fields the monitor uses.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from tipover_core.alerts import AlertThresholds
from tipover_core.errors import ModelError
from tipover_core.monitor_params import PARAMETERS, Param

MONITOR_PARAMS: tuple[Param, ...] = tuple(p for p in PARAMETERS if p.group == "monitor")
"""The schema's parameters that set a :class:`MonitorConfig` field (thresholds aside)."""

MONITOR_KEYS: tuple[str, ...] = (*(p.key for p in MONITOR_PARAMS), "thresholds")
"""The keys :meth:`MonitorConfig.from_dict` takes."""


def _default(key: str) -> Any:
    return next(p.default for p in MONITOR_PARAMS if p.key == key)


@dataclass(frozen=True)
class MonitorConfig:
    """Settings of the monitor (human units in the YAML keys, SI here).

    The defaults are the schema's (:mod:`tipover_core.monitor_params`), except ``payload``:
    the schema's negative default means ``None``.

    Attributes:
        horizon: prediction horizon [s] (``horizon_s``).
        rate: prediction cycle rate [Hz] (``rate_hz``); the stamp grid of the cycles.
        stale: input age beyond which the monitor reports STALE [s] (``stale_s``).
        deadman: valve command age beyond which it counts as neutral [s] (``deadman_s``).
        payload: payload mass to assume [kg] (``payload_kg``), ``None`` to estimate it.
        max_step: longest rollout integration step [s] (``rollout_max_step_s``).
        rtol: relative error tolerance of the rollout integration [1] (``rollout_rtol``).
        band_every: cycles between two hypothesis rollouts (``band_every``).
        payload_band: half-width of the payload hypotheses around a given payload [1].
        suspension_band: relative stiffness and damping drop of the soft hypothesis [1].
        thresholds: alert thresholds (``thresholds``).
        joint_names: names of the boom and stick joints in ``JointState``.
    """

    horizon: float = _default("horizon_s")
    rate: float = _default("rate_hz")
    stale: float = _default("stale_s")
    deadman: float = _default("deadman_s")
    payload: float | None = None
    max_step: float = _default("rollout_max_step_s")
    rtol: float = _default("rollout_rtol")
    band_every: int = _default("band_every")
    payload_band: float = _default("payload_band")
    suspension_band: float = _default("suspension_band")
    thresholds: AlertThresholds = field(default_factory=AlertThresholds)
    joint_names: tuple[str, ...] = _default("joint_names")

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> MonitorConfig:
        """From the YAML/ROS-parameter structure; missing (or null) keys keep their defaults.

        Raises:
            ModelError: unknown key, or a value of the wrong type or outside its range.
        """
        unknown = set(d) - set(MONITOR_KEYS)
        if unknown:
            hint = (" (rollout_dt_s was the fixed rollout step; the steps now adapt below"
                    " rollout_max_step_s)" if "rollout_dt_s" in unknown else "")  # fmt: skip
            raise ModelError(f"monitor config: unknown keys {sorted(unknown)}{hint}")
        kw: dict[str, Any] = {}
        for p in MONITOR_PARAMS:
            value = d.get(p.key)
            if value is None:
                continue
            if isinstance(p.default, tuple):
                kw[p.field] = tuple(str(v) for v in value)
                continue
            number = int if isinstance(p.default, int) else float
            try:
                value = number(value)
            except (TypeError, ValueError):
                raise ModelError(f"monitor config: {p.key} must be a number, "
                                 f"got {value!r}") from None  # fmt: skip
            if p.key == "payload_kg" and not (math.isfinite(value) and value >= 0.0):
                continue  # negative or NaN: "not given"
            if not p.allows(value):
                raise ModelError(f"monitor config: {p.key} = {value!r}: expected "
                                 f"{p.requirement}")  # fmt: skip
            kw[p.field] = value
        if "thresholds" in d:
            kw["thresholds"] = AlertThresholds.from_dict(d["thresholds"] or {})
        return cls(**kw)
