"""Tip-over prediction over a horizon in two branches: commands held, or all spools stopped.

A sudden stop can itself tip the machine (the load's deceleration), so the predictor runs the
same model forward twice from the estimated state — once with the current valve commands held,
once with every spool returned to neutral — and reports the worse branch.

Rollouts are independent of each other, so :meth:`Predictor.rollouts` runs any number of them
(branches, parameter hypotheses, the cycles of a whole bag) in one call spread over the cores.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from tipover_core.integrator import NY
from tipover_core.rollout import N_RESULT, RolloutIndex, rollout_batch, rollout_kernel

BRANCH_NONE, BRANCH_HOLD, BRANCH_STOP = 0, 1, 2
"""Branch codes (mirror the ROS message constants)."""


@dataclass(frozen=True)
class BranchResult:
    """Scores of one rollout (see :mod:`tipover_core.rollout`)."""

    min_margin: float  # min static moment-margin fraction over the horizon [1]
    time_to_liftoff: float  # [s], inf if no edge leaves the ground
    time_to_no_return: float  # [s], inf if none
    peak_pitch: float  # q3 of largest magnitude [rad]
    lifted_edge: int  # 0 none, 1 rear, 2 front
    max_lift: float  # largest edge height above the springs' natural length [m]
    steps: int = 0  # integration steps the rollout took (all rollouts, for a combination)

    @classmethod
    def from_array(cls, r: np.ndarray) -> BranchResult:
        """From the kernel's result array."""
        return cls(
            min_margin=float(r[RolloutIndex.MIN_MARGIN]),
            time_to_liftoff=float(r[RolloutIndex.T_LIFTOFF]),
            time_to_no_return=float(r[RolloutIndex.T_NO_RETURN]),
            peak_pitch=float(r[RolloutIndex.PEAK_PITCH]),
            lifted_edge=int(r[RolloutIndex.LIFT_EDGE]),
            max_lift=float(r[RolloutIndex.MAX_LIFT]),
            steps=int(r[RolloutIndex.STEPS]),
        )

    def badness(self) -> tuple[float, float, float, float]:
        """Sort key: earlier no-return, larger rotation, higher lift, lower margin is worse."""
        return (-self.time_to_no_return, abs(self.peak_pitch), self.max_lift, -self.min_margin)


@dataclass(frozen=True)
class Rollout:
    """One rollout to run: from ``(q, q̇, h)`` in ``phase`` with valve commands ``u`` held.

    Attributes:
        mp: packed mechanical parameters (``LogLoaderModel.mp``, or a hypothesis).
        q, qd: generalized coordinates (5,) and rates (5,) [m, rad, m/s, rad/s].
        h: hydraulic state (6,) (see :mod:`tipover_core.hydraulics`).
        phase: 1 rotating about the rear edge, 2 about the front edge.
        u: boom and stick spool commands in [-1, 1].
    """

    mp: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    h: np.ndarray
    phase: int
    u: tuple[float, float]


@dataclass(frozen=True)
class Prediction:
    """The worse of the two branches, and both for inspection."""

    branch: int  # BRANCH_HOLD or BRANCH_STOP
    worst: BranchResult
    hold: BranchResult
    stop: BranchResult
    horizon: float  # [s]


class Predictor:
    """Runs the horizon rollouts of one machine.

    Args:
        hp: packed hydraulic parameters (``LogLoaderModel.hp``).
        horizon: prediction horizon [s].
        max_step: longest rollout step [s]; the steps adapt to the error tolerance below it
            (:mod:`tipover_core.dopri`), and the scores come at least this often.
        rtol: relative error tolerance of the rollout steps [1].
        max_pitch: the base counts as fallen beyond this pitch [rad].

    The mechanical parameters come with each call (``mp``), so one predictor evaluates
    payload or suspension hypotheses without rebuilding anything.
    """

    def __init__(self, hp: np.ndarray, horizon: float = 3.0, max_step: float = 0.1,
                 rtol: float = 1e-6, max_pitch: float = 1.0) -> None:  # fmt: skip
        """Build the predictor; see the class docstring for the arguments."""
        self.hp = hp
        self.horizon = horizon
        self.max_step = max_step
        self.rtol = rtol
        self.max_pitch = max_pitch
        self._y = np.empty(NY)
        self._out = np.empty(N_RESULT)
        self._u = np.empty(2)
        self._batch: tuple[np.ndarray, ...] = ()

    def branch(self, mp: np.ndarray, q: np.ndarray, qd: np.ndarray, h: np.ndarray, phase: int,
               u: tuple[float, float]) -> BranchResult:  # fmt: skip
        """One rollout from ``(q, q̇, h)`` in ``phase`` with valve commands ``u`` held."""
        self._y[:5], self._y[5:10], self._y[10:] = q, qd, h
        self._u[0], self._u[1] = u
        rollout_kernel(mp, self.hp, self._y, phase, self._u, self.horizon, self.max_step,
                       self.rtol, self.max_pitch, self._out)  # fmt: skip
        return BranchResult.from_array(self._out)

    def rollouts(self, jobs: Sequence[Rollout]) -> list[BranchResult]:
        """Run ``jobs`` in one parallel call; results in the same order.

        Each result is bit for bit what :meth:`branch` gives for the same job.
        """
        n = len(jobs)
        if not n:
            return []
        if not self._batch or self._batch[0].shape[0] < n:
            size = max(n, 2 * self._batch[0].shape[0] if self._batch else 4)
            self._batch = (np.empty((size, jobs[0].mp.size)), np.empty((size, NY)),
                           np.empty(size, dtype=np.int64), np.empty((size, 2)),
                           np.empty((size, N_RESULT)))  # fmt: skip
        mps, ys, phases, us, outs = (a[:n] for a in self._batch)
        for j, job in enumerate(jobs):
            mps[j] = job.mp
            ys[j, :5], ys[j, 5:10], ys[j, 10:] = job.q, job.qd, job.h
            phases[j] = job.phase
            us[j] = job.u
        rollout_batch(mps, self.hp, ys, phases, us, self.horizon, self.max_step, self.rtol,
                      self.max_pitch, outs)  # fmt: skip
        return [BranchResult.from_array(outs[j]) for j in range(n)]

    def predict(self, mp: np.ndarray, q: np.ndarray, qd: np.ndarray, h: np.ndarray,
                phase: int, u_hold: tuple[float, float]) -> Prediction:  # fmt: skip
        """Both branches from the same state (in parallel); the worse one decides."""
        hold, stop = self.rollouts([Rollout(mp, q, qd, h, phase, u_hold),
                                    Rollout(mp, q, qd, h, phase, (0.0, 0.0))])  # fmt: skip
        return combine(hold, stop, self.horizon)


def combine(hold: BranchResult, stop: BranchResult, horizon: float) -> Prediction:
    """The prediction of the two branches: the worse one decides."""
    if stop.badness() > hold.badness():
        return Prediction(BRANCH_STOP, stop, hold, stop, horizon)
    return Prediction(BRANCH_HOLD, hold, hold, stop, horizon)


def pessimistic(results: list[BranchResult]) -> BranchResult:
    """The worst of each score over several rollouts (the alerts' pessimistic side)."""
    peak = max((r.peak_pitch for r in results), key=abs)
    worst = max(results, key=lambda r: r.badness())
    return BranchResult(
        min_margin=min(r.min_margin for r in results),
        time_to_liftoff=min(r.time_to_liftoff for r in results),
        time_to_no_return=min(r.time_to_no_return for r in results),
        peak_pitch=peak,
        lifted_edge=worst.lifted_edge,
        max_lift=max(r.max_lift for r in results),
        steps=sum(r.steps for r in results),
    )


def spread(values: list[float]) -> float:
    """Max minus min (``inf`` when some values are infinite and others not, 0 if all are)."""
    finite = [v for v in values if math.isfinite(v)]
    if len(finite) == len(values):
        return max(values) - min(values)
    return math.inf if finite else 0.0


def spool_from_velocity(full_speed: np.ndarray, qd4: float, qd5: float) -> tuple[float, float]:
    """The spool openings that would give the measured joint speeds.

    Used when no valve topic is available: ``u = q̇ / q̇(u = ±1)``, clipped to [-1, 1].

    Args:
        full_speed: (2, 2) joint speeds at full spool [rad/s], rows boom/stick, columns u=+1/-1
            (``tipover_core.hydraulics.function_speeds``).
        qd4: measured boom joint rate [rad/s].
        qd5: measured stick joint rate [rad/s].
    """
    out = []
    for j, v in enumerate((qd4, qd5)):
        ref = full_speed[j, 0] if v >= 0.0 else -full_speed[j, 1]
        u = v / ref if ref > 0.0 and math.isfinite(v) else 0.0
        out.append(min(1.0, max(-1.0, u)))
    return out[0], out[1]
