"""The tip-over monitor: sensor inputs in, margins, predictions and alerts out (no ROS).

:class:`Monitor` is what the predictor node (and the offline bag evaluation) runs. Inputs
arrive as they come (``on_joint_state``, ``on_pitch``, ``on_valves``), each checked at the
door; :meth:`Monitor.step` runs one prediction cycle at time ``now``
(:meth:`Monitor.plan`, the rollouts in one parallel call, :meth:`Monitor.finish`):

1. inputs are checked for staleness (no joint state or pitch for ``stale_s``) and the last
   input error; either gives STALE with the reason — never a silent OK;
2. the full state is estimated (:mod:`tipover_core.estimate`);
3. the current margins are computed from that state and its accelerations
   (:mod:`tipover_core.stability`);
4. the model is rolled forward over the horizon with the valve commands held and with all
   spools at neutral (:mod:`tipover_core.predict`); the worse branch is reported;
5. parameter hypotheses — a heavier and a lighter payload (the estimate ± 2σ, or ± a band
   around a given payload) and a softer suspension — are rolled forward too, one per
   ``band_every`` cycles in turn, so their cost is spread over the cycles; the published
   spreads are taken over them and the alerts use the pessimistic side;
6. the alert level follows with hysteresis (:mod:`tipover_core.alerts`).

The rollouts of a cycle depend only on its plan, so an offline evaluation can plan many cycles
in order, run all their rollouts in one parallel call, and finish them in order: the outputs
are the same bits as cycle by cycle.

Unless a payload is given, it is estimated online from the joint efforts and the arm's
motion (:mod:`tipover_core.payload`) and the prediction uses the estimate.

Times are seconds from message stamps (or the caller's clock), never the wall clock, so a
replayed bag gives the same outputs. The caller may say when an input arrived (``received``,
its own clock); without it the clock is the newest input accepted (:attr:`Monitor.clock`).
An input stamped more than ``MAX_LEAD`` ahead of that clock is rejected, and a joint state
stamped ``CLOCK_RESTART`` or more before the previous one means that the clock started again
(a looped replay, a reset simulation): the monitor then starts over. A rejected input gives
STALE for ``stale_s`` of that clock, whatever its stamp.

The monitor is split by concern: input checks and stamp rules (:mod:`tipover_core.monitor_inputs`),
the payload and state estimates (:mod:`tipover_core.monitor_estimate`), the parameter
hypotheses (:mod:`tipover_core.hypotheses`), the outputs (:mod:`tipover_core.monitor_output`)
and the configuration (:mod:`tipover_core.monitor_config`, keys in
:mod:`tipover_core.monitor_params`); this module runs the cycle. What decides when a cycle runs
and when an alert goes out is :mod:`tipover_core.loop`.

Cycles are driven by the joint states: :meth:`cycle_due` says when a joint state's stamp has
crossed the next point of the ``1/rate`` grid, and the cycle then runs at that stamp
(``step(stamp)``); the base pitch used is the latest whose stamp is not after it. A live node
and an offline evaluation that see the same messages therefore compute the same cycles. Only
STALE is reported from a clock (``step(now)`` on a timer) when joint states stop. A valve
command older than ``deadman_s`` counts as neutral (the machine's own deadman does the same);
without any valve input the spool openings are inferred from the joint speeds.

What a live node's cycle sees still depends on which base-pitch samples and valve commands had
arrived when its joint state came, and on the first joint state it took (the payload estimate
remembers every one since). Each output therefore names those stamps (``MonitorOutput.inputs``;
the joint states' efforts enter the payload estimate at the cycle, not on arrival, so the
stamps are the whole of it): an offline run that hands over exactly those messages before each
cycle reproduces the node's outputs bit for bit.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence

from tipover_core.alerts import AlertStateMachine, PredictionSummary
from tipover_core.errors import StateError
from tipover_core.hydraulics import function_speeds
from tipover_core.hypotheses import BAND, Hypotheses, band_turn, hypothesis_parameters
from tipover_core.input_limits import STROKE_SLACK, effort_limits, joint_limits
from tipover_core.model import LogLoaderModel
from tipover_core.monitor_config import MonitorConfig
from tipover_core.monitor_estimate import estimate_state, payload_in_use, update_payload
from tipover_core.monitor_inputs import (
    CLOCK_RESTART,
    MAX_LEAD,
    PITCH_GUARD,
    RATE_LIMIT,
    VALVE_DELAY,
    InputStamps,
    MonitorInputs,
)
from tipover_core.monitor_output import CyclePlan, EstimatorHealth, MonitorOutput, stale_output
from tipover_core.payload import PayloadEstimator
from tipover_core.predict import (
    BRANCH_HOLD,
    BRANCH_STOP,
    BranchResult,
    Predictor,
    Rollout,
    combine,
    pessimistic,
)

__all__ = [
    "CLOCK_RESTART",
    "MAX_LEAD",
    "PITCH_GUARD",
    "RATE_LIMIT",
    "STROKE_SLACK",
    "VALVE_DELAY",
    "CyclePlan",
    "EstimatorHealth",
    "InputStamps",
    "Monitor",
    "MonitorConfig",
    "MonitorOutput",
]


class Monitor:
    """Live tip-over monitor of one machine.

    Args:
        model: the machine (the payload of ``config`` replaces its own if given).
        config: settings.
    """

    def __init__(self, model: LogLoaderModel, config: MonitorConfig | None = None) -> None:
        """Build the monitor; see the class docstring for the arguments."""
        self.config = config or MonitorConfig()
        self.model = model
        self.predictor = Predictor(
            model.hp, self.config.horizon, self.config.max_step, self.config.rtol
        )
        self._full_speed = function_speeds(model.hp, 0.3, -1.3)
        self._back = model.hydraulics.holding_back_pressure
        self._joint_limits = joint_limits(model)
        self._effort_limits = effort_limits(model)
        self.restarts = 0
        """How often a clock that started again made the monitor start over."""
        self.health = EstimatorHealth()
        """Estimator resets so far (:meth:`PayloadEstimator.heal`), kept over restarts."""
        self._start()

    def _start(self) -> None:
        """Forget every input and estimate: the state of a new monitor."""
        self.alerts = AlertStateMachine(self.config.thresholds)
        self.payload = PayloadEstimator(self.model, prior_mass=self.config.payload)
        self.inputs = MonitorInputs(
            self.config, self._joint_limits, self._effort_limits, self._full_speed
        )
        """The inputs accepted since the (re)start."""
        self._band = Hypotheses()

    def warm_up(self) -> None:
        """Compile (or load from the cache) every kernel with throw-away cycles on a copy.

        This makes the first real cycle as fast as the others.
        """
        twin = Monitor(self.model, self.config)
        q = self.model.static_equilibrium(0.5, -1.5)
        tau = self.model.gravity(q, 1)[3:]
        names = self.config.joint_names
        for k in range(len(BAND) * self.config.band_every + 1):
            t = k / self.config.rate
            twin.on_pitch(t, q[2], 0.0)
            twin.on_valves(t, 0, 0.0)
            twin.on_joint_state(t, names, q[3:], (0.0, 0.0), tau)
            twin.step(t)

    # ------------------------------------------------------------------ inputs
    @property
    def clock(self) -> float:
        """Newest stamp of an input accepted so far [s] (``-inf`` before the first).

        The clock inputs arrive by when their caller does not say (``received``).
        """
        return self.inputs.clock

    def reject_input(self, err: StateError, received: float | None = None) -> None:
        """Record an input that failed before it got here (e.g. its message's conversion).

        The monitor then reports STALE with ``err`` for ``stale_s`` from ``received`` [s]
        (default: :attr:`clock`), as for the inputs it rejects itself.
        """
        self.inputs.reject_input(err, received)

    def on_joint_state(
        self,
        stamp: float,
        names: Sequence[str],
        position: Sequence[float],
        velocity: Sequence[float],
        effort: Sequence[float] = (),
        received: float | None = None,
        queued: float = 0.0,
    ) -> None:
        """Take a joint state (boom and stick among ``names``; rad, rad/s, N·m).

        ``received`` is the caller's clock at its arrival [s], if it has one; ``queued`` how
        long it waited in the caller's queue [s] (see :meth:`MonitorInputs.on_joint_state`).

        Raises:
            StateError: see :meth:`MonitorInputs.on_joint_state`; the monitor then reports
                STALE with that reason until valid input returns. A stamp ``CLOCK_RESTART``
                before the previous one restarts the monitor first (and raises, this one joint
                state being lost).
        """
        previous = self.inputs.restarted_by(stamp)
        if previous is not None:
            self.restarts += 1
            self._start()
            raise StateError("joint state stamp",
                             f"later than the previous {previous:.6f} s (the clock started "
                             "again: the monitor starts over)", stamp)  # fmt: skip
        self.inputs.on_joint_state(stamp, names, position, velocity, effort, received, queued)

    def on_pitch(self, stamp: float, pitch: float, pitch_rate: float,
                 received: float | None = None) -> None:  # fmt: skip
        """Take the base pitch q3 [rad, nose up] and its rate [rad/s] (``received``: see above).

        Raises:
            StateError: see :meth:`MonitorInputs.on_pitch`.
        """
        self.inputs.on_pitch(stamp, pitch, pitch_rate, received)

    def on_valves(self, stamp: float, function: int, spool: float,
                  received: float | None = None) -> None:  # fmt: skip
        """Take a valve command (``function`` 0 boom, 1 stick; spool in [-1, 1]).

        Raises:
            StateError: see :meth:`MonitorInputs.on_valves`.
        """
        self.inputs.on_valves(stamp, function, spool, received)

    # ------------------------------------------------------------------ cycle
    def cycle_due(self, stamp: float) -> bool:
        """Whether the joint state stamped ``stamp`` [s] starts a cycle (grid of ``1/rate``).

        Call after :meth:`on_joint_state`; a ``True`` also advances the grid.
        """
        return self.inputs.cycle_due(stamp)

    @property
    def input_stamps(self) -> InputStamps:
        """Newest stamps of the pitch and valve inputs received so far."""
        return self.inputs.input_stamps

    @property
    def last_joint_stamp(self) -> float:
        """Stamp of the latest accepted joint state [s] (``-inf`` before the first)."""
        return self.inputs.last_joint_stamp

    def step(self, now: float) -> MonitorOutput:
        """Run one prediction cycle at time ``now`` [s] (same clock as the stamps)."""
        plan = self.plan(now)
        return self.finish(plan, self.predictor.rollouts(plan.rollouts))

    def plan(self, now: float) -> CyclePlan:
        """A cycle at ``now`` [s] up to its rollouts.

        That is estimation, current margins, and the rollouts to run (nominal hold and stop
        branches, and a hypothesis when its turn comes). Pass it with the rollouts' results to
        :meth:`finish`, plans in the order made.
        """
        t0 = time.perf_counter()
        inp = self.inputs
        stamps = inp.input_stamps
        update_payload(self.payload, inp)
        # a broken estimate heals at once (back to its prior: the monitor then uses the
        # nominal payload with its band of hypotheses, as before the estimate converged)
        healed = self.payload.heal()
        if healed:
            self.health = EstimatorHealth(self.health.resets + 1, healed)
        mass, std, half = payload_in_use(self.config, self.model, self.payload)
        reason = inp.stale_reason(now)
        if reason:
            return CyclePlan(
                now, t0, reason, stamps, mass=mass, health=self.health,
                stamp=inp.joint[0] if inp.joint is not None else math.nan,
                pitch=inp.pitch[1] if inp.pitch is not None else math.nan,
            )  # fmt: skip
        assert inp.joint is not None and inp.pitch is not None
        stamp, _, qda, _ = inp.joint
        _, pitch, pitch_rate = inp.pitch_at(stamp)
        mps = hypothesis_parameters(self.model.mp, mass, half, self.config.suspension_band)
        u = inp.hold_commands(now, qda)
        s = estimate_state(mps["nominal"], self.model, inp.joint, pitch, pitch_rate, u,
                           self._back)  # fmt: skip
        # with every spool at neutral, holding the commands is stopping: one rollout for both
        stop = Rollout(mps["nominal"], s.q, s.qd, s.h, s.phase, (0.0, 0.0))
        rollouts = [stop] if u == (0.0, 0.0) else [
            Rollout(mps["nominal"], s.q, s.qd, s.h, s.phase, u), stop]  # fmt: skip
        band = band_turn(now, self.config.rate, self.config.band_every)
        if band is not None:
            name, branch = band
            rollouts.append(Rollout(mps[name], s.q, s.qd, s.h, s.phase,
                                    u if branch == BRANCH_HOLD else (0.0, 0.0)))  # fmt: skip
        return CyclePlan(
            now=now, started=t0, stale="", inputs=stamps, rollouts=tuple(rollouts), band=band,
            stamp=stamp, pitch=pitch, mass=mass, std=std, margins=s.margins,
            edge_forces=s.edge_forces, edge_lift=s.edge_lift, health=self.health,
        )  # fmt: skip

    def finish(self, plan: CyclePlan, results: Sequence[BranchResult]) -> MonitorOutput:
        """Complete ``plan`` with the results of its rollouts (in order): the alert."""
        if plan.stale:
            alert = self.alerts.update(plan.now, PredictionSummary.invalid(plan.stale))
            return stale_output(plan, alert.level, alert.reason, alert.changed,
                                self.config.horizon)  # fmt: skip
        nominal_runs = len(plan.rollouts) - (plan.band is not None)
        hold, stop = results[0], results[nominal_runs - 1]
        pred = combine(hold, stop, self.config.horizon)
        if plan.band is not None:
            self._band.results[plan.band] = results[nominal_runs]
        both = pessimistic([pred.hold, pred.stop])
        worst = self._band.worst(pred.hold, pred.stop)
        summary = PredictionSummary(worst.min_margin, worst.time_to_liftoff,
                                    worst.time_to_no_return, pred.horizon,
                                    abs(worst.peak_pitch), worst.max_lift)  # fmt: skip
        alert = self.alerts.update(plan.now, summary)
        margin_spread, lift_spread = self._band.spreads({BRANCH_HOLD: pred.hold,
                                                         BRANCH_STOP: pred.stop})  # fmt: skip
        return MonitorOutput(
            stamp=plan.stamp, level=alert.level, reason=alert.reason, changed=alert.changed,
            margins=plan.margins, edge_forces=plan.edge_forces, edge_lift=plan.edge_lift,
            pitch=plan.pitch, horizon=pred.horizon, branch=pred.branch,
            predicted_min_margin=both.min_margin, predicted_min_margin_spread=margin_spread,
            predicted_peak_pitch=both.peak_pitch, time_to_liftoff=both.time_to_liftoff,
            time_to_liftoff_spread=lift_spread, time_to_no_return=both.time_to_no_return,
            time_to_tipover=worst.time_to_no_return, payload_mass=plan.mass,
            payload_mass_std=plan.std, cycle_time=time.perf_counter() - plan.started,
            inputs=plan.inputs, health=plan.health,
        )  # fmt: skip
