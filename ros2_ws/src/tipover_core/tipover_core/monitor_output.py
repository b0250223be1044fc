"""What a monitor cycle carries and reports: :class:`CyclePlan`, :class:`MonitorOutput`.

A cycle is planned (estimates, current margins, the rollouts to run), its rollouts run, and it
is finished into an output. A valid cycle reports the current margins, the worse of the nominal
hold and stop branches (:mod:`tipover_core.predict`), the spreads over the parameter
hypotheses (:mod:`tipover_core.hypotheses`) and the alert; a STALE cycle reports NaN for every
predicted quantity (:func:`stale_output`), never a silent OK.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import NamedTuple

from tipover_core.alerts import AlertLevel
from tipover_core.monitor_inputs import InputStamps
from tipover_core.predict import BRANCH_NONE, Rollout
from tipover_core.stability import Margins


class EstimatorHealth(NamedTuple):
    """How the monitor's estimators fared (cumulative since the monitor was built).

    Attributes:
        resets: how often an estimator was found with a non-finite or absurd state and reset.
        last: why the latest reset happened ('' if none yet).
    """

    resets: int = 0
    last: str = ""


@dataclass(frozen=True)
class CyclePlan:
    """A cycle up to its rollouts (``Monitor.plan``); ``Monitor.finish`` completes it.

    ``stale`` is the reason when the cycle reports STALE (no rollouts then). ``rollouts`` are
    the nominal hold and stop branches — one rollout for both when every spool is at neutral
    already — then the hypothesis ``band``, if any. ``health`` is as in :class:`MonitorOutput`.
    """

    now: float  # [s]
    started: float  # perf_counter at the start [s]
    stale: str
    inputs: InputStamps
    rollouts: tuple[Rollout, ...] = ()
    band: tuple[str, int] | None = None
    stamp: float = math.nan
    pitch: float = math.nan
    mass: float = math.nan
    std: float = math.nan
    margins: Margins | None = None
    edge_forces: tuple[float, float] = (math.nan, math.nan)
    edge_lift: tuple[float, float] = (math.nan, math.nan)
    health: EstimatorHealth = field(default_factory=EstimatorHealth)


@dataclass(frozen=True)
class MonitorOutput:
    """One prediction cycle's result (core conventions: pitch q3 nose up, SI).

    Attributes mirror the ``StabilityMargin`` and ``TipoverAlert`` messages; predicted
    quantities are NaN and ``margins`` is ``None`` when the level is STALE.
    """

    stamp: float  # time of the joint state this answers [s]
    level: AlertLevel
    reason: str
    changed: bool  # the level changed in this cycle
    margins: Margins | None
    edge_forces: tuple[float, float]  # rear, front [N]
    edge_lift: tuple[float, float]  # rear, front, above the springs' natural length [m]
    pitch: float  # q3 [rad]
    horizon: float  # [s]
    branch: int  # 0 none, 1 hold, 2 stop
    predicted_min_margin: float  # [1]
    predicted_min_margin_spread: float  # [1]
    predicted_peak_pitch: float  # q3 [rad]
    time_to_liftoff: float  # [s]
    time_to_liftoff_spread: float  # [s]
    time_to_no_return: float  # [s]
    time_to_tipover: float  # [s] = time to the point of no return
    payload_mass: float  # [kg]
    payload_mass_std: float  # [kg]
    cycle_time: float  # compute time of this cycle [s]
    inputs: InputStamps  # newest input stamps received when the cycle ran
    health: EstimatorHealth  # estimator resets so far

    @property
    def level_name(self) -> str:
        """``OK``, ``CAUTION``, ``WARNING``, ``DANGER`` or ``STALE``."""
        return self.level.name


def stale_output(plan: CyclePlan, level: AlertLevel, reason: str, changed: bool,
                 horizon: float) -> MonitorOutput:  # fmt: skip
    """The output of a STALE cycle: the alert, the payload in use, NaN for the rest.

    Args:
        plan: the cycle's plan.
        level: its alert level.
        reason: the alert's reason.
        changed: whether the level changed.
        horizon: prediction horizon [s].
    """
    nan = math.nan
    return MonitorOutput(
        stamp=plan.stamp, level=level, reason=reason, changed=changed, margins=None,
        edge_forces=(nan, nan), edge_lift=(nan, nan), pitch=plan.pitch,
        horizon=horizon, branch=BRANCH_NONE, predicted_min_margin=nan,
        predicted_min_margin_spread=nan, predicted_peak_pitch=nan, time_to_liftoff=nan,
        time_to_liftoff_spread=nan, time_to_no_return=nan, time_to_tipover=nan,
        payload_mass=plan.mass, payload_mass_std=nan,
        cycle_time=time.perf_counter() - plan.started, inputs=plan.inputs, health=plan.health,
    )  # fmt: skip
