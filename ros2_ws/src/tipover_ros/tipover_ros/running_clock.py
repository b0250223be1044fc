"""A node clock that counts on in steady time while it stands still.

A node on ``use_sim_time`` reads the last ``/clock`` it got: when the simulator stops, or when
``use_sim_time`` is switched on while nothing publishes ``/clock``, that time stands still, and
so does every timer on it. A watchdog that runs on such a clock never fires: the predictor
would keep its last alert (say OK) for ever. :class:`RunningClock` reads the node clock and,
while the reading does not change, adds the steady time passed since it last changed, so that
inputs age as they would had the clock run on and the predictor goes STALE ``stale_s`` after
them. A clock that moves (forward or back) is taken as it reads. A clock that has never run
(simulated time before the first ``/clock``, or a node fed by hand) is not extrapolated:
:attr:`RunningClock.ran` stays False and it reads 0.
"""

from __future__ import annotations

from collections.abc import Callable


class RunningClock:
    """The time of ``clock``, extrapolated in ``steady`` time while it stands still.

    Args:
        clock: the node clock [s] (ROS time: system or simulated).
        steady: a monotonic clock [s] (e.g. ``time.monotonic``).
    """

    def __init__(self, clock: Callable[[], float], steady: Callable[[], float]) -> None:
        """Build it; see the class docstring for the arguments."""
        self._clock = clock
        self._steady = steady
        self._reading = clock()
        self._since = steady()  # steady time at which the reading last changed [s]
        self.ran = self._reading > 0.0
        """Whether the node clock has read a time other than 0 (it has run)."""

    def now(self) -> float:
        """The node clock [s], plus the steady seconds it has stood still for."""
        reading, steady = self._clock(), self._steady()
        if reading != self._reading:
            self._reading, self._since = reading, steady
        self.ran = self.ran or reading > 0.0
        if not self.ran:
            return reading
        return self._reading + self.stopped_for(steady)

    def stopped_for(self, steady: float | None = None) -> float:
        """Steady seconds since the node clock last changed (at ``steady``, default now)."""
        return (self._steady() if steady is None else steady) - self._since
