"""The monitor's handling of its inputs: staleness, which sample a cycle uses, rejection.

The machine stands still at a held pose; the tests feed inputs by hand and read the plan of a
cycle (:meth:`Monitor.plan`: the rollouts' commands, the STALE reason) or its output.
"""

from __future__ import annotations

import math

import pytest

from tipover_core.alerts import AlertLevel
from tipover_core.errors import StateError
from tipover_core.model import LogLoaderModel
from tipover_core.monitor import Monitor


@pytest.fixture(scope="module")
def model() -> LogLoaderModel:
    return LogLoaderModel()


def _fed(model: LogLoaderModel, until: float, pitch_until: float | None = None,
         velocity: tuple[float, float] = (0.0, 0.0)) -> Monitor:  # fmt: skip
    """A monitor fed a joint state and a pitch sample every 10 ms from 0 to ``until`` [s].

    The pitch samples stop after ``pitch_until`` if given.
    """
    mon = Monitor(model)
    q = model.static_equilibrium(0.9, -2.2)
    tau = model.gravity(q, 1)[3:]
    for k in range(round(until / 0.01) + 1):
        t = k * 0.01
        if pitch_until is None or t <= pitch_until + 1e-12:
            mon.on_pitch(t, q[2], 0.0)
        mon.on_joint_state(t, mon.config.joint_names, q[3:], velocity, tau)
    return mon


def _hold(mon: Monitor, now: float) -> tuple[float, float]:
    """The commands the cycle at ``now`` holds (those of its first rollout)."""
    plan = mon.plan(now)
    assert not plan.stale, plan.stale
    return plan.rollouts[0].u


def test_a_silent_imu_makes_the_cycles_stale(model):
    """Joint states keep coming, the pitch stops: STALE once it is ``stale_s`` old, never OK."""
    mon = _fed(model, 1.0, pitch_until=0.5)
    assert mon.plan(0.7).stale == ""
    out = mon.step(0.8)
    assert out.level == AlertLevel.STALE
    assert out.reason.startswith("base pitch is 0.300 s old"), out.reason


def test_a_valve_command_counts_until_the_deadman(model):
    """A command holds for ``deadman_s`` (0.2 s) after its stamp, then counts as neutral."""
    mon = _fed(model, 0.3)
    mon.on_valves(0.0, 0, 0.5)
    assert _hold(mon, 0.1) == (0.5, 0.0)
    assert _hold(mon, 0.2) == (0.5, 0.0)
    assert _hold(mon, 0.25) == (0.0, 0.0)


def test_a_cycle_takes_the_command_stamped_valve_delay_before_it(model):
    """The latest command stamped at least 10 ms before the cycle, not one stamped within."""
    mon = _fed(model, 0.1)
    mon.on_valves(0.08, 0, 0.5)
    mon.on_valves(0.095, 0, -0.2)
    mon.on_valves(0.10, 0, -0.5)
    assert _hold(mon, 0.10)[0] == 0.5
    assert _hold(mon, 0.105)[0] == -0.2


def test_one_valve_topic_leaves_the_other_function_neutral(model):
    """With commands for the boom only, the stick is at neutral, not inferred from its speed."""
    mon = _fed(model, 0.1, velocity=(0.05, -0.2))
    assert _hold(mon, 0.1) != (0.0, 0.0)  # without any command: inferred from the speeds
    mon.on_valves(0.05, 0, 0.6)
    assert _hold(mon, 0.1) == (0.6, 0.0)


def test_a_late_pitch_sample_is_rejected_and_the_cycle_keeps_the_newer(model):
    mon = _fed(model, 0.1, pitch_until=0.08)
    with pytest.raises(StateError, match=r"not before 0\.080000"):
        mon.on_pitch(0.05, 0.1, 0.0)
    plan = mon.plan(0.09)
    assert plan.stale.startswith("bad input: base pitch stamp")
    assert plan.pitch == model.static_equilibrium(0.9, -2.2)[2]


@pytest.mark.parametrize(
    ("pitch", "rate", "match"),
    [(0.01, math.nan, "finite stamp, pitch and rate"), (2.0, 0.0, r"\|pitch\| <= pi/2")],
)
def test_bad_pitch_samples_are_rejected_and_reported(model, pitch, rate, match):
    mon = _fed(model, 0.1)
    with pytest.raises(StateError, match=match):
        mon.on_pitch(0.105, pitch, rate)
    out = mon.step(0.11)
    assert out.level == AlertLevel.STALE
    assert out.reason.startswith("bad input: base pitch"), out.reason


def test_a_repeated_joint_stamp_is_rejected(model):
    mon = _fed(model, 0.1)
    q = model.static_equilibrium(0.9, -2.2)
    with pytest.raises(StateError, match="later than the previous"):
        mon.on_joint_state(0.1, mon.config.joint_names, q[3:], (0.0, 0.0))


def test_cycles_fall_on_the_rate_grid_whatever_the_stamps_round_off():
    """Joint states every 10 ms at 50 Hz: every second one starts a cycle, from the first.

    Stamps ``k * 0.01`` carry round-off either side of the grid's points.
    """
    mon = Monitor(LogLoaderModel())
    due = [k for k in range(1000) if mon.cycle_due(k * 0.01)]
    assert due == list(range(0, 1000, 2))


def test_the_hypotheses_take_turns_on_the_stamp_grid(model):
    """A hypothesis rollout every ``band_every`` (3) cycles, the four in turn."""
    mon = _fed(model, 1.2)
    bands = [mon.plan(k * 0.02).band for k in range(60)]
    turns = [b for b in bands if b is not None]
    assert [k for k, b in enumerate(bands) if b is not None] == list(range(0, 60, 3))
    order = [("heavy", 1), ("heavy", 2), ("soft", 1), ("light", 1)]
    assert turns == order * 5
