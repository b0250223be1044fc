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
from tipover_core.monitor import Monitor, MonitorConfig


@pytest.fixture(scope="module")
def model() -> LogLoaderModel:
    return LogLoaderModel()


def _fed(model: LogLoaderModel, until: float, pitch_until: float | None = None,
         velocity: tuple[float, float] = (0.0, 0.0),
         config: MonitorConfig | None = None) -> Monitor:  # fmt: skip
    """A monitor fed a joint state and a pitch sample every 10 ms from 0 to ``until`` [s].

    The pitch samples stop after ``pitch_until`` if given.
    """
    mon = Monitor(model, config)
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
    mon = _fed(model, 0.8, pitch_until=0.5)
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
    [(0.01, math.nan, "finite pitch and rate"), (2.0, 0.0, r"\|pitch\| <= pi/2")],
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
    # (a long stale_s: the cycles look back over the inputs fed)
    mon = _fed(model, 1.2, config=MonitorConfig(stale=2.0))
    bands = [mon.plan(k * 0.02).band for k in range(60)]
    turns = [b for b in bands if b is not None]
    assert [k for k, b in enumerate(bands) if b is not None] == list(range(0, 60, 3))
    order = [("heavy", 1), ("heavy", 2), ("soft", 1), ("light", 1)]
    assert turns == order * 5


def _continue(mon: Monitor, model: LogLoaderModel, start: float, until: float) -> None:
    """Feed the held pose on, every 10 ms from ``start`` to ``until`` [s] (as ``_fed``)."""
    q = model.static_equilibrium(0.9, -2.2)
    tau = model.gravity(q, 1)[3:]
    for k in range(round(start / 0.01), round(until / 0.01) + 1):
        t = k * 0.01
        mon.on_pitch(t, q[2], 0.0)
        mon.on_joint_state(t, mon.config.joint_names, q[3:], (0.0, 0.0), tau)


@pytest.mark.parametrize(
    ("velocity", "match"),
    [((1e6, 0.0), r"joint 'boom_joint': expected a rate within ±6\.28 rad/s"),
     ((0.0, -7.0), r"joint 'stick_joint': expected a rate within")],
)  # fmt: skip
def test_an_impossible_joint_rate_is_rejected_and_never_reaches_the_payload_estimate(
    model, velocity, match
):
    """One absurd rate sample: STALE for ``stale_s``, and the payload estimate as without it."""
    mon, ref = _fed(model, 0.5), _fed(model, 0.5)
    q = model.static_equilibrium(0.9, -2.2)
    with pytest.raises(StateError, match=match):
        mon.on_joint_state(0.505, mon.config.joint_names, q[3:], velocity,
                           model.gravity(q, 1)[3:])  # fmt: skip
    assert mon.plan(0.51).stale.startswith("bad input: joint")
    ref.plan(0.51)  # the same updates of the estimate, in the same batches
    for m in (mon, ref):
        _continue(m, model, 0.51, 1.0)
        m.step(1.0)
    assert not mon.plan(1.0).stale
    assert mon.payload.estimate() == ref.payload.estimate()


def test_an_impossible_pitch_rate_is_rejected(model):
    mon = _fed(model, 0.1)
    with pytest.raises(StateError, match=r"base pitch rate: expected within ±6\.28 rad/s"):
        mon.on_pitch(0.105, 0.0, -1e6)
    assert mon.plan(0.11).stale.startswith("bad input: base pitch rate")


def test_joint_angles_are_checked_against_the_end_stops(model):
    """Accepted up to 50 mm of piston travel beyond an end stop, rejected past it.

    The backward tip drives the boom to 1.15 rad and the stick to -2.69 rad (its stops lie
    about 20 mm beyond the joint ranges (-0.9, 1.1) and (-2.6, -0.35)); 10 rad can wrap the
    cylinder's law of cosines to a length within the stroke, and is rejected all the same.
    """
    mon = _fed(model, 0.1)
    (lo4, hi4), (lo5, hi5) = mon._joint_limits
    assert 1.15 < hi4 < 1.4 and -1.2 < lo4 < -0.9
    assert -3.2 < lo5 < -2.69 and -0.35 < hi5 < -0.1
    names = mon.config.joint_names
    mon.on_joint_state(0.11, names, (1.15, -2.69), (0.0, 0.0))
    for t, q in ((0.12, (hi4 + 1e-3, -2.0)), (0.13, (0.5, lo5 - 1e-3)), (0.14, (10.0, -2.0))):
        with pytest.raises(StateError, match=r"expected an angle in \["):
            mon.on_joint_state(t, names, q, (0.0, 0.0))


def test_a_joint_named_twice_is_rejected(model):
    mon = _fed(model, 0.1)
    names = ("boom_joint", "stick_joint", "boom_joint")
    with pytest.raises(StateError, match="joint 'boom_joint' once"):
        mon.on_joint_state(0.11, names, (0.9, -2.2, 2.5), (0.0, 0.0, 0.0))


@pytest.mark.parametrize("received", [None, 0.1])
def test_an_input_stamped_far_ahead_is_rejected_and_the_stream_goes_on(model, received):
    """1000 s ahead of the clock (the caller's, else the newest input): rejected.

    Taking it would have rejected every later input as out of order; the fault is timed by
    the clock, not by the bad stamp, so it clears after ``stale_s`` of good input.
    """
    mon = _fed(model, 0.1)
    q = model.static_equilibrium(0.9, -2.2)
    names = mon.config.joint_names
    ahead = r"at most 1\.0 s ahead of the clock \(0\.100000 s\)"
    with pytest.raises(StateError, match=f"joint state stamp: expected {ahead}"):
        mon.on_joint_state(1000.1, names, q[3:], (0.0, 0.0), received=received)
    with pytest.raises(StateError, match=f"base pitch stamp: expected {ahead}"):
        mon.on_pitch(1000.1, q[2], 0.0, received=received)
    with pytest.raises(StateError, match=f"valve command stamp: expected {ahead}"):
        mon.on_valves(1000.1, 0, 0.5, received=received)
    assert mon.plan(0.1).stale.startswith("bad input")
    mon.on_joint_state(1.05, names, q[3:], (0.0, 0.0), received=1.0)  # within the lead
    _continue(mon, model, 1.06, 1.4)
    assert mon.plan(1.4).stale == ""
    assert mon.last_joint_stamp == pytest.approx(1.4)


def test_a_bad_input_stamped_zero_still_gives_stale(model):
    """A NaN command stamped 0 (unset) well after the start: STALE from the clock's now."""
    mon = _fed(model, 1.0)
    with pytest.raises(StateError, match="a finite spool"):
        mon.on_valves(0.0, 0, math.nan)
    assert mon.plan(1.0).stale.startswith("bad input: valve command")
    assert mon.plan(1.0 + mon.config.stale + 0.01).stale.startswith("joint state is")


def test_valve_commands_out_of_order_are_rejected(model):
    mon = _fed(model, 0.3)
    mon.on_valves(0.25, 0, 1.0)
    with pytest.raises(StateError, match=r"valve command stamp: expected not before 0\.250000"):
        mon.on_valves(0.05, 0, 0.0)
    mon.on_valves(0.05, 1, 0.3)  # the other function keeps its own order
    assert mon.inputs.valves[0][-1] == (0.25, 1.0)


def test_a_clock_that_starts_again_restarts_the_monitor(model):
    """A joint state stamped 2 s or more before the previous one: the monitor starts over.

    A looped replay or a reset simulation; smaller steps back are rejected as out of order.
    """
    mon = _fed(model, 5.0)
    mon.step(5.0)
    q = model.static_equilibrium(0.9, -2.2)
    names = mon.config.joint_names
    with pytest.raises(StateError, match=r"later than the previous 5\.000000 s, got 3\.5$"):
        mon.on_joint_state(3.5, names, q[3:], (0.0, 0.0))  # 1.5 s back: out of order
    assert mon.restarts == 0
    with pytest.raises(StateError, match="the clock started again: the monitor starts over"):
        mon.on_joint_state(0.0, names, q[3:], (0.0, 0.0))
    assert mon.restarts == 1
    assert mon.last_joint_stamp == -math.inf and mon.clock == -math.inf
    assert mon.plan(0.0).stale == "no joint state received yet"
    for k in range(0, 120, 2):  # cycles at 50 Hz; STALE clears after 0.5 s of valid input
        _continue(mon, model, k * 0.01, (k + 1) * 0.01)
        out = mon.step((k + 1) * 0.01)
    assert out.level != AlertLevel.STALE, out.reason


def test_a_clock_behind_the_joint_states_gives_stale(model):
    """The node's timer at a clock that went back: STALE, not a prediction of the old state."""
    mon = _fed(model, 5.0)
    assert mon.plan(4.9).stale == ""
    assert mon.plan(4.7).stale == "the clock is 0.300 s behind the last joint state"


def test_an_input_rejected_before_the_monitor_gives_stale(model):
    """``reject_input``: an IMU message without orientation, say; timed by ``received``."""
    mon = _fed(model, 1.0)
    mon.reject_input(StateError("IMU orientation", "a unit quaternion", 0.0), received=1.0)
    assert mon.plan(1.0).stale == "bad input: IMU orientation: expected a unit quaternion, got 0.0"
    _continue(mon, model, 1.01, 1.3)
    assert mon.plan(1.3).stale == ""
