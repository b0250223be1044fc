"""tipover_ros.running_clock: a node clock that counts on in steady time while it stands."""

from __future__ import annotations

import pytest

from tipover_ros.running_clock import RunningClock


class _Clocks:
    """A node clock and a steady clock the test sets by hand [s]."""

    def __init__(self, node: float, steady: float) -> None:
        self.node, self.steady = node, steady

    def running(self) -> RunningClock:
        return RunningClock(lambda: self.node, lambda: self.steady)


def test_a_moving_clock_reads_as_it_is():
    c = _Clocks(100.0, 5.0)
    clock = c.running()
    c.node, c.steady = 100.5, 5.5
    assert clock.now() == 100.5
    c.node, c.steady = 100.7, 6.0  # simulated time at another pace: still taken as it reads
    assert clock.now() == 100.7
    assert clock.stopped_for() == 0.0


def test_a_clock_that_stands_counts_on_in_steady_time():
    c = _Clocks(100.0, 5.0)
    clock = c.running()
    c.steady = 5.3  # the simulator stopped: /clock stands at 100 s
    assert clock.now() == pytest.approx(100.3)
    assert clock.stopped_for() == pytest.approx(0.3)
    c.node, c.steady = 100.02, 5.4  # it runs again, from where it stood
    assert clock.now() == 100.02


def test_a_clock_switched_to_an_absent_sim_time_counts_from_zero():
    c = _Clocks(1.7e9, 5.0)  # system time
    clock = c.running()
    c.node, c.steady = 0.0, 5.1  # use_sim_time switched on, no /clock
    assert clock.now() == 0.0
    c.steady = 7.1
    assert clock.now() == pytest.approx(2.0)


def test_a_clock_that_never_ran_is_not_extrapolated():
    c = _Clocks(0.0, 5.0)  # use_sim_time before the first /clock, or a node fed by hand
    clock = c.running()
    c.steady = 9.0
    assert (clock.now(), clock.ran) == (0.0, False)
    c.node = 0.01
    assert (clock.now(), clock.ran) == (0.01, True)
