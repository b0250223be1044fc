"""The predictor loop: when cycles run, when alerts go out, batching, rejected inputs.

The machine stands still at a held pose; joint states and pitch samples come every 10 ms.
"""

from __future__ import annotations

import dataclasses
import itertools
import math

import pytest

from tipover_core.alerts import AlertLevel
from tipover_core.errors import StateError
from tipover_core.loop import Cycle, PredictorLoop
from tipover_core.model import LogLoaderModel
from tipover_core.monitor import Monitor, MonitorConfig

DT = 0.01  # input period [s]


@pytest.fixture(scope="module")
def model() -> LogLoaderModel:
    return LogLoaderModel()


def _feed(loop: PredictorLoop, model: LogLoaderModel, start: float, until: float,
          tags: bool = False) -> list[Cycle]:  # fmt: skip
    """Joint states and pitch samples every ``DT`` from ``start`` to ``until`` [s]."""
    q = model.static_equilibrium(0.9, -2.2)
    tau = model.gravity(q, 1)[3:]
    names = loop.monitor.config.joint_names
    cycles = []
    for k in range(round(start / DT), round(until / DT) + 1):
        t = k * DT
        loop.on_pitch(t, q[2], 0.0)
        cycles += loop.on_joint_state(t, names, q[3:], (0.0, 0.0), tau, tag=k if tags else None)
    return cycles


def _same(a: list[Cycle], b: list[Cycle]) -> bool:
    """Equal but for the compute time."""
    strip = [dataclasses.replace(c, out=dataclasses.replace(c.out, cycle_time=0.0)) for c in a]
    other = [dataclasses.replace(c, out=dataclasses.replace(c.out, cycle_time=0.0)) for c in b]
    return strip == other


def test_cycles_follow_the_joint_state_stamp_grid(model):
    loop = PredictorLoop(Monitor(model), alert_heartbeat=1.0)
    cycles = _feed(loop, model, 0.0, 0.5)
    period = 1.0 / loop.monitor.config.rate
    assert [round(c.time / period) for c in cycles] == list(range(26))
    assert all(c.out.stamp == c.time for c in cycles)


def test_alerts_go_out_on_a_change_and_every_heartbeat(model):
    loop = PredictorLoop(Monitor(model), alert_heartbeat=0.25)
    cycles = _feed(loop, model, 0.0, 1.5)
    alerts = [c for c in cycles if c.alert]
    assert alerts[0] is cycles[0]
    assert any(c.out.changed for c in alerts) and any(not c.out.changed for c in alerts)
    assert all(c.alert for c in cycles if c.out.changed)
    for before, c in itertools.pairwise(alerts):
        if not c.out.changed:
            assert c.time - before.time >= 0.25 - 1e-9
    # and no longer gap than the heartbeat plus a cycle
    gaps = [b.time - a.time for a, b in itertools.pairwise(alerts)]
    assert max(gaps) <= 0.25 + 1.0 / loop.monitor.config.rate + 1e-9


def test_a_clock_runs_stale_cycles_while_joint_states_stop_or_lag(model):
    loop = PredictorLoop(Monitor(model), alert_heartbeat=1.0)
    _feed(loop, model, 0.0, 0.5)
    stale = loop.monitor.config.stale
    assert loop.on_clock(0.5 + stale) == []  # not yet stale
    (c,) = loop.on_clock(0.5 + stale + 0.01)
    assert c.out.level == AlertLevel.STALE and "joint state is" in c.out.reason
    (c,) = loop.on_clock(0.5 - stale - 0.01)  # the clock went back
    assert c.out.level == AlertLevel.STALE and "behind" in c.out.reason


def test_without_a_timer_the_monitor_clock_ticks_once_a_period(model):
    """Offline there is no timer: the newest input stamp stands for the node clock."""
    loop = PredictorLoop(Monitor(model), alert_heartbeat=1.0)
    q = model.static_equilibrium(0.9, -2.2)
    _feed(loop, model, 0.0, 0.2)
    ticks = []
    for k in range(1, 60):  # pitch samples keep coming every 5 ms after the joint states stop
        loop.on_pitch(0.2 + 0.005 * k, q[2], 0.0)
        ticks += loop.on_input_clock(tag=k)
    period = 1.0 / loop.monitor.config.rate
    assert ticks and all(c.out.level == AlertLevel.STALE for c in ticks)
    assert ticks[0].time > 0.2 + loop.monitor.config.stale
    assert all(b.time - a.time >= period - 1e-9 for a, b in itertools.pairwise(ticks))
    assert [c.tag for c in ticks] == sorted(c.tag for c in ticks)


@pytest.mark.parametrize("batch", [2, 7])
def test_batching_changes_no_output(model, batch):
    config = MonitorConfig(payload=model.params.payload_mass)
    one = PredictorLoop(Monitor(model, config), alert_heartbeat=0.3)
    many = PredictorLoop(Monitor(model, config), alert_heartbeat=0.3, batch=batch)
    a = _feed(one, model, 0.0, 0.6, tags=True) + one.flush()
    b = _feed(many, model, 0.0, 0.6, tags=True)
    assert len(b) < len(a)  # held back until the batch is full
    b += many.flush()
    assert _same(a, b)


def test_it_runs_the_cycles_the_monitor_runs_by_hand(model):
    """The loop adds no rule of its own to the monitor's: cycle_due, then step at the stamp."""
    loop = PredictorLoop(Monitor(model), alert_heartbeat=1.0)
    mon = Monitor(model)
    q = model.static_equilibrium(0.9, -2.2)
    tau = model.gravity(q, 1)[3:]
    by_hand = []
    for k in range(31):
        t = k * DT
        mon.on_pitch(t, q[2], 0.0)
        mon.on_joint_state(t, mon.config.joint_names, q[3:], (0.0, 0.0), tau)
        if mon.cycle_due(t):
            by_hand.append(mon.step(t))
    cycles = _feed(loop, model, 0.0, 0.3)
    assert [dataclasses.replace(c.out, cycle_time=0.0) for c in cycles] == [
        dataclasses.replace(o, cycle_time=0.0) for o in by_hand
    ]


def test_rejected_inputs_are_handed_over_by_source_and_give_stale(model):
    seen: list[tuple[str, StateError]] = []
    loop = PredictorLoop(Monitor(model), 1.0, on_reject=lambda s, e: seen.append((s, e)))
    _feed(loop, model, 0.0, 0.1)
    names = loop.monitor.config.joint_names
    assert loop.on_pitch(0.11, math.nan, 0.0) is False
    assert loop.on_valves(0.11, 1, 2.0) is False
    assert loop.on_valves(0.11, 0, 0.5) is True
    # a rejected joint state that crosses the grid is answered at once, STALE
    (bad,) = loop.on_joint_state(0.12, names[:1], [0.0], [0.0])
    assert bad.time == 0.12 and bad.out.level == AlertLevel.STALE
    assert "bad input" in bad.out.reason
    loop.reject("pitch", StateError("imu", "an orientation", "none"))
    assert [s for s, _ in seen] == ["pitch", "stick", "joint_state", "pitch"]
    (c,) = loop.on_clock(0.5)
    assert c.out.level == AlertLevel.STALE
