"""The predictor loop: inputs in, the cycles to publish out (no ROS).

:class:`PredictorLoop` is the one place that decides when the monitor runs a cycle and when an
alert goes out; the predictor node (subscriptions -> loop -> publishers) and the offline
evaluation of a bag (messages in log order -> loop) both drive it, so they compute the same
cycles from the same messages:

- a joint state whose stamp crosses the next point of the ``1/rate_hz`` grid
  (:meth:`Monitor.cycle_due`) runs a cycle at that stamp;
- a rejected joint state whose stamp is a plausible time (finite, after the latest accepted
  one, at most ``MAX_LEAD`` ahead of the clock) and crosses the grid runs a STALE cycle at
  that stamp, so joint states that turn bad give STALE at the next cycle, not ``stale_s``
  later;
- a clock (the node's timer, :meth:`PredictorLoop.on_clock`; offline, the monitor's own clock
  after each input, :meth:`PredictorLoop.on_input_clock`) runs a STALE cycle while the joint
  states have stopped for ``stale_s``, while the clock is more than that behind them, or when
  an input was rejected since the last cycle, or while an input topic has more than one
  publisher (:meth:`PredictorLoop.on_publishers`: two machines mixed on one topic);
- every cycle gives a margin; an alert goes with it when its level changed or
  ``alert_heartbeat_s`` passed since the last alert (times: the cycles' own).

Cycles may be batched (``batch``): planned in order, their rollouts run in one parallel call in
a background thread (the compiled kernels release the GIL) while the next batch is planned,
and finished in order. A cycle's rollouts depend only on its plan, so batching changes no bit
of the outputs; it only delays them (:meth:`PredictorLoop.flush` returns the rest).

Grid points that passed without any cycle (the caller fell behind and its joint states were
dropped, or came too late) are counted (:attr:`PredictorLoop.skipped`).

Rejected inputs raise nothing here: the loop hands them to ``on_reject(source, error)``
(``source``: ``joint_state``, ``pitch``, ``boom`` or ``stick``) and carries on, so one bad
message never stops the caller.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass
from typing import Any

from tipover_core.errors import StateError
from tipover_core.frames import FUNCTION_NAMES
from tipover_core.monitor import MAX_LEAD, CyclePlan, Monitor, MonitorOutput
from tipover_core.predict import BranchResult, Rollout

Reject = Callable[[str, StateError], None]
"""``on_reject(source, error)``: an input the monitor refused (source as in the docstring)."""


@dataclass(frozen=True)
class Cycle:
    """One cycle to publish: its margin always, its alert if ``alert``.

    Attributes:
        time: the cycle's time [s]: the joint state's stamp, or the clock's for STALE cycles.
        out: the monitor's output.
        alert: whether an alert goes out with it (level change or heartbeat).
        tag: what the caller passed with the input that started it (the evaluation's log time).
    """

    time: float
    out: MonitorOutput
    alert: bool
    tag: Any = None


_Planned = tuple[Any, float, CyclePlan]
"""A cycle waiting for its rollouts: tag, cycle time [s], plan."""


def _jobs(batch: list[_Planned]) -> list[Rollout]:
    """The rollouts of a batch of planned cycles, in order."""
    return [r for _, _, plan in batch for r in plan.rollouts]


def _ignore(source: str, err: StateError) -> None:
    """Default ``on_reject``: the monitor already reports STALE with the reason."""


class PredictorLoop:
    """Drives one :class:`~tipover_core.monitor.Monitor` from its inputs.

    Args:
        monitor: the monitor it owns from now on.
        alert_heartbeat: longest time between two alerts [s] (``alert_heartbeat_s``).
        on_reject: called with each refused input (see the module docstring).
        batch: cycles planned before their rollouts run (1: each cycle at once).
        before_cycle: called with ``(stamp, tag)`` when a joint state made a cycle due, before
            the cycle runs (the evaluation then hands over the inputs a live node had).
    """

    def __init__(self, monitor: Monitor, alert_heartbeat: float, on_reject: Reject = _ignore,
                 batch: int = 1,
                 before_cycle: Callable[[float, Any], None] | None = None) -> None:  # fmt: skip
        """Take over ``monitor``; see the class docstring for the arguments."""
        self.monitor = monitor
        self.alert_heartbeat = alert_heartbeat
        self._on_reject = on_reject
        self._batch = max(1, batch)
        self._before_cycle = before_cycle
        self._period = 1.0 / monitor.config.rate
        self._next_tick = -math.inf  # the monitor's clock at which on_input_clock may tick [s]
        self._last_alert = -math.inf  # time of the last alert [s]
        self._last_grid = -math.inf  # index of the grid point of the last cycle
        self._unanswered = False  # an input was rejected since the last cycle
        self.skipped = 0
        """Points of the ``1/rate_hz`` grid that passed without a cycle (see the module)."""
        self._pending: list[_Planned] = []
        # the batch whose rollouts run in the background, and the thread that runs them
        self._running: tuple[list[_Planned], Future] | None = None
        self._pool: ThreadPoolExecutor | None = None

    # ------------------------------------------------------------------ inputs
    def on_joint_state(self, stamp: float, names: Sequence[str], position: Sequence[float],
                       velocity: Sequence[float], effort: Sequence[float] = (),
                       received: float | None = None, tag: Any = None,
                       queued: float = 0.0) -> list[Cycle]:  # fmt: skip
        """Take a joint state (see :meth:`Monitor.on_joint_state`); runs a cycle when due.

        Args:
            stamp: its stamp [s].
            names: joint names.
            position: joint angles [rad], in the order of ``names``.
            velocity: joint rates [rad/s], or empty.
            effort: joint torques [N·m], or empty.
            received: the caller's clock at its arrival [s], if it has one.
            tag: carried to the cycle it starts.
            queued: how long it waited in the caller's queue [s] (a node's wall clock).

        Returns:
            the cycles finished now (with ``batch`` 1: the one it started, if any).
        """
        last = self.monitor.last_joint_stamp
        try:
            self.monitor.on_joint_state(stamp, names, position, velocity, effort, received,
                                        queued)  # fmt: skip
        except StateError as err:
            self._on_reject("joint_state", err)
            self._unanswered = True
            clock = received if received is not None else self.monitor.clock
            plausible = math.isfinite(stamp) and stamp > last and stamp <= clock + MAX_LEAD
            if plausible and self.monitor.cycle_due(stamp):
                return self._cycle(stamp, tag)  # STALE: the monitor holds the fault
            return []
        if not self.monitor.cycle_due(stamp):
            return []
        if self._before_cycle is not None:
            self._before_cycle(stamp, tag)
        return self._cycle(stamp, tag)

    def on_pitch(self, stamp: float, pitch: float, pitch_rate: float,
                 received: float | None = None) -> bool:  # fmt: skip
        """Take the base pitch q3 [rad, nose up] and its rate [rad/s]; whether it was accepted."""
        try:
            self.monitor.on_pitch(stamp, pitch, pitch_rate, received)
        except StateError as err:
            self._on_reject("pitch", err)
            self._unanswered = True
            return False
        return True

    def on_valves(self, stamp: float, function: int, spool: float,
                  received: float | None = None) -> bool:  # fmt: skip
        """Take a valve command (``function`` 0 boom, 1 stick; spool in [-1, 1]); accepted?"""
        try:
            self.monitor.on_valves(stamp, function, spool, received)
        except StateError as err:
            self._on_reject(FUNCTION_NAMES[function] if function in (0, 1) else "valve", err)
            self._unanswered = True
            return False
        return True

    def on_publishers(self, topic: str, count: int) -> None:
        """How many publishers the caller sees on input ``topic`` (more than one: STALE)."""
        self.monitor.inputs.publishers[topic] = count

    def reject(self, source: str, err: StateError, received: float | None = None) -> None:
        """An input that failed before it got here (its message's conversion): STALE for it."""
        self.monitor.reject_input(err, received)
        self._on_reject(source, err)
        self._unanswered = True

    # ------------------------------------------------------------------ clock
    def stale_due(self, now: float) -> bool:
        """Whether a clock reading ``now`` [s] calls for a STALE cycle.

        That is when an input was rejected since the last cycle, the joint states stopped
        ``stale_s`` before it, or it is that far behind them (it went back).
        """
        if not math.isfinite(now):  # no clock yet (no input accepted)
            return False
        stopped = abs(now - self.monitor.last_joint_stamp) > self.monitor.config.stale
        return self._unanswered or stopped or self.monitor.inputs.mixed() != ""

    def on_clock(self, now: float, tag: Any = None) -> list[Cycle]:
        """A timer's tick at ``now`` [s] (the node's, every ``1/rate_hz``): STALE if due."""
        return self._cycle(now, tag) if self.stale_due(now) else []

    def on_input_clock(self, tag: Any = None) -> list[Cycle]:
        """Without a timer: the tick a ``1/rate_hz`` timer on the monitor's clock would give.

        The clock is :attr:`Monitor.clock`, the newest input stamp accepted; at most one
        STALE cycle per period of it. Call it after each input that gives no cycle itself.
        """
        now = self.monitor.clock
        if now >= self._next_tick and self.stale_due(now):
            self._next_tick = now + self._period
            return self._cycle(now, tag)
        return []

    # ------------------------------------------------------------------ cycles
    def _cycle(self, now: float, tag: Any) -> list[Cycle]:
        k = math.floor(now / self._period + 1e-6)  # the grid point this cycle answers
        if math.isfinite(self._last_grid):
            self.skipped += max(0, k - self._last_grid - 1)
        self._last_grid = max(self._last_grid, k)
        self._unanswered = False
        self._pending.append((tag, now, self.monitor.plan(now)))
        if len(self._pending) < self._batch:
            return []
        if self._batch == 1:
            return self.flush()
        done = self._collect()
        if self._pool is None:
            self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="rollouts")
        batch, self._pending = self._pending, []
        self._running = (batch, self._pool.submit(self.monitor.predictor.rollouts, _jobs(batch)))
        return done

    def _collect(self) -> list[Cycle]:
        """The batch running in the background, finished (waits for its rollouts)."""
        if self._running is None:
            return []
        batch, future = self._running
        self._running = None
        return self._finish(batch, future.result())

    def flush(self) -> list[Cycle]:
        """Run the rollouts of every planned cycle and return those cycles, in order."""
        cycles = self._collect()
        if self._pool is not None:
            self._pool.shutdown()
            self._pool = None
        batch, self._pending = self._pending, []
        if not batch:
            return cycles
        return cycles + self._finish(batch, self.monitor.predictor.rollouts(_jobs(batch)))

    def _finish(self, batch: list[_Planned], results: list[BranchResult]) -> list[Cycle]:
        cycles, k = [], 0
        for tag, t, plan in batch:
            n = len(plan.rollouts)
            out = self.monitor.finish(plan, results[k : k + n])
            k += n
            alert = out.changed or t - self._last_alert >= self.alert_heartbeat
            if alert:
                self._last_alert = t
            cycles.append(Cycle(t, out, alert, tag))
        return cycles
