"""Issue #17 items 1, 4, 8, 11 in the core.

Input ranges, estimators that heal, two sources, STALE at the next cycle after a rejected
input, and a loop that says when it falls behind.
"""

from __future__ import annotations

import math
from functools import cache

import numpy as np
import pytest

from tipover_core.alerts import AlertLevel
from tipover_core.errors import StateError
from tipover_core.hydraulics import cylinder_state
from tipover_core.input_limits import EFFORT_MARGIN, STROKE_SLACK, effort_limits, joint_limits
from tipover_core.loop import Cycle, PredictorLoop
from tipover_core.model import LogLoaderModel
from tipover_core.monitor import Monitor
from tipover_core.payload import PayloadEstimator
from tipover_core.scenarios import load_scenario

DT = 0.01  # sensor period [s]
PERIOD = 0.02  # the monitor's default cycle period [s]


@pytest.fixture(scope="module")
def model() -> LogLoaderModel:
    return LogLoaderModel()


@cache
def heavy():
    sc = load_scenario("heavy_payload")
    return sc, sc.run()


def _run_heavy(bad: dict[float, tuple[float, float]] | None = None) -> list[Cycle]:
    """The heavy-payload scenario through one loop, offline (as ``tipover evaluate``).

    ``bad`` maps a sample's stamp to the efforts [N·m] that replace its own.
    """
    sc, r = heavy()
    loop = PredictorLoop(Monitor(sc.model()), alert_heartbeat=1.0)
    names = loop.monitor.config.joint_names
    cycles: list[Cycle] = []
    for k in range(math.floor(r.t[-1] / DT + 1e-9) + 1):
        t = k * DT
        i = min(int(np.searchsorted(r.t, t - 1e-9)), r.t.size - 1)
        loop.on_pitch(t, r.q[i, 2], r.qd[i, 2])
        u = sc.valves_at(t)
        loop.on_valves(t, 0, u[0])
        loop.on_valves(t, 1, u[1])
        eff = (bad or {}).get(round(t, 6), tuple(r.torques[i]))
        done = loop.on_joint_state(t, names, r.q[i, 3:5], r.qd[i, 3:5], eff)
        cycles += done or loop.on_input_clock()
    return cycles + loop.flush()


def _first_warning(cycles: list[Cycle]) -> float:
    return next(c.time for c in cycles if c.out.level in (AlertLevel.WARNING, AlertLevel.DANGER))


# ------------------------------------------------------------------ item 1: ranges, healing
def test_effort_limits_are_the_reliefs_and_the_end_stops_through_the_largest_arm(model):
    """The relief-limited force and the end-stop cushion at the slack, through every arm."""
    limits = effort_limits(model)
    for j, (fn, (lo, hi)) in enumerate(
        zip((model.hydraulics.boom, model.hydraulics.stick), joint_limits(model), strict=True)
    ):
        force = fn.relief_pressure * max(fn.cap_area, fn.rod_area) * EFFORT_MARGIN
        force += fn.cylinders * fn.end_stiffness * STROKE_SLACK
        arms = [abs(cylinder_state(model.hp, j, q)[1]) for q in np.linspace(lo, hi, 97)]
        assert force * max(arms) <= limits[j] <= 1.01 * force * max(arms)
        assert limits[j] < 1e12  # the absurd efforts below stay absurd


def test_the_scenarios_efforts_are_within_the_limits():
    """The limits reject no effort the machine itself produced (the heavy payload's here)."""
    sc, r = heavy()
    limits = effort_limits(sc.model())
    peak = np.abs(r.torques).max(axis=0)
    print(f"\nheavy_payload: peak efforts {peak} N·m, limits {limits} N·m")
    assert (peak < np.array(limits) / EFFORT_MARGIN).all()


@pytest.mark.parametrize("effort", [1e300, 1e12])
def test_one_absurd_effort_leaves_the_warning_time_and_the_payload_std(effort):
    """Issue #17 item 1: one effort of 1e300 or 1e12 at 3 s is rejected at the door.

    On the code before, 1e300 made the estimate NaN for good (WARNING after lift-off).
    """
    _, r = heavy()
    clean = _run_heavy()
    i = int(np.searchsorted(r.t, 3.0 - 1e-9))
    hit = _run_heavy({3.0: (effort, float(r.torques[i, 1]))})
    t_clean, t_hit = _first_warning(clean), _first_warning(hit)
    print(f"\neffort {effort:g} at 3 s: first WARNING {t_hit:.2f} s (clean {t_clean:.2f} s)")
    assert abs(t_hit - t_clean) <= 2 * PERIOD
    valid = [c for c in hit if c.out.level != AlertLevel.STALE]
    assert not any(math.isnan(c.out.payload_mass_std) for c in valid)
    stale = [c for c in hit if c.out.level == AlertLevel.STALE and c.time >= 3.0]
    assert stale and "effort" in stale[0].out.reason and stale[0].time <= 3.0 + PERIOD


def test_a_broken_payload_estimate_resets_itself_and_says_so(model):
    """An estimator whose sums went non-finite (inputs past the door) heals at the cycle."""
    mon = Monitor(model)
    q = model.static_equilibrium(0.9, -2.2)
    tau = model.gravity(q, 1)[3:]
    names = mon.config.joint_names
    for k in range(40):
        t = k * DT
        mon.on_pitch(t, q[2], 0.0)
        mon.on_joint_state(t, names, q[3:], (0.0, 0.0), tau)
    mon.step(0.39)
    # straight into the estimator: what a 1e300 effort did before the door checked it
    for k in range(3):
        mon.payload.update(0.5 + k * DT, q[3], q[4], 0.0, 0.0, 1e300, 1e300, q[2], 0.0)
    mon.on_pitch(0.6, q[2], 0.0)
    mon.on_joint_state(0.6, names, q[3:], (0.0, 0.0), tau)
    out = mon.step(0.6)
    assert out.health.resets >= 1 and "payload estimate reset" in out.health.last
    assert math.isfinite(mon.payload.estimate().std)
    assert math.isfinite(out.payload_mass) and math.isfinite(out.payload_mass_std)


def test_heal_leaves_a_sound_estimate_alone(model):
    est = PayloadEstimator(model)
    q = model.static_equilibrium(0.9, -2.2)
    tau = model.gravity(q, 1)[3:]
    for k in range(100):
        est.update(k * DT, q[3], q[4], 0.0, 0.0, tau[0], tau[1], q[2], 0.0)
    before = est.estimate()
    assert est.heal() == "" and est.resets == 0 and est.estimate() == before


# ------------------------------------------------------------------ item 8: next cycle
def _steady(loop: PredictorLoop, model: LogLoaderModel, until: float) -> None:
    q = model.static_equilibrium(0.9, -2.2)
    tau = model.gravity(q, 1)[3:]
    for k in range(round(until / DT) + 1):
        loop.on_pitch(k * DT, q[2], 0.0)
        loop.on_joint_state(k * DT, loop.monitor.config.joint_names, q[3:], (0.0, 0.0), tau)


@pytest.mark.parametrize("with_pitch", [True, False])
@pytest.mark.parametrize("bad", ["nan", "effort", "missing"])
def test_joint_states_that_turn_bad_give_stale_at_the_next_cycle(model, bad, with_pitch):
    """Issue #17 item 8: the first STALE cycle within one period of the first bad stamp.

    Before, the loop stayed silent for ``stale_s`` (0.2 s) then reported the age.
    """
    loop = PredictorLoop(Monitor(model), alert_heartbeat=1.0)
    _steady(loop, model, 0.5)
    q = model.static_equilibrium(0.9, -2.2)
    tau = model.gravity(q, 1)[3:]
    names = loop.monitor.config.joint_names
    cycles: list[Cycle] = []
    for k in range(51, 80):
        t = k * DT
        if with_pitch:
            loop.on_pitch(t, q[2], 0.0)
        if bad == "nan":
            args = (names, [math.nan, q[4]], (0.0, 0.0), tau)
        elif bad == "effort":
            args = (names, q[3:], (0.0, 0.0), (1e12, tau[1]))
        else:
            args = (names[:1], q[3:4], (0.0,), tau[:1])
        cycles += loop.on_joint_state(t, *args) or loop.on_input_clock()
    first = cycles[0]
    assert first.out.level == AlertLevel.STALE and "bad input" in first.out.reason
    assert first.time - 0.51 <= PERIOD + 1e-9
    assert all(c.out.level == AlertLevel.STALE for c in cycles)


def test_a_rejected_pitch_is_answered_by_the_next_clock_tick(model):
    loop = PredictorLoop(Monitor(model), alert_heartbeat=1.0)
    _steady(loop, model, 0.5)
    assert loop.on_pitch(0.505, math.inf, 0.0) is False
    (c,) = loop.on_clock(0.505)
    assert c.out.level == AlertLevel.STALE and "base pitch" in c.out.reason


# ------------------------------------------------------------------ item 4: two sources
def test_two_pitch_values_at_one_stamp_are_two_sources(model):
    """Two IMUs on one topic sampled at the same instants give two values per stamp."""
    seen: list[StateError] = []
    loop = PredictorLoop(Monitor(model), 1.0, on_reject=lambda s, e: seen.append(e))
    _steady(loop, model, 0.5)
    q = model.static_equilibrium(0.9, -2.2)
    assert loop.on_pitch(0.5, q[2], 0.0) is True  # the same sample again: one source
    assert loop.on_pitch(0.5, q[2] + 0.05, 0.0) is False
    assert "two sources" in str(seen[0])


def test_two_publishers_on_an_input_topic_give_stale_naming_it(model):
    """The node's publisher count: more than one is STALE, at the next tick, until it is one."""
    loop = PredictorLoop(Monitor(model), alert_heartbeat=1.0)
    _steady(loop, model, 0.5)
    loop.on_publishers("/joint_states", 2)
    (c,) = loop.on_clock(0.505)
    assert c.out.level == AlertLevel.STALE
    assert c.out.reason.startswith("two sources mixed: 2 publishers on /joint_states")
    loop.on_publishers("/joint_states", 1)
    assert loop.on_clock(0.51) == []


# ------------------------------------------------------------------ item 11: falling behind
def test_a_loop_fed_late_reports_stale_with_the_lag(model):
    """Joint states arriving more than stale_s after their stamps: STALE, the lag named."""
    loop = PredictorLoop(Monitor(model), alert_heartbeat=1.0)
    q = model.static_equilibrium(0.9, -2.2)
    tau = model.gravity(q, 1)[3:]
    names = loop.monitor.config.joint_names
    levels = []
    for k in range(90):
        t = k * DT
        late = 0.35 if k >= 70 else 0.0
        loop.on_pitch(t, q[2], 0.0, received=t + late)
        for c in loop.on_joint_state(t, names, q[3:], (0.0, 0.0), tau, received=t + late):
            levels.append((t, c.out.level, c.out.reason))
    # (the alerts hold STALE for the first 0.5 s of valid input)
    assert all(lv != AlertLevel.STALE for t, lv, _ in levels if 0.5 <= t < 0.7)
    late = [(lv, r) for t, lv, r in levels if t >= 0.7]
    assert late and all(lv == AlertLevel.STALE and "runs behind" in r for lv, r in late)


def test_grid_points_without_a_cycle_are_counted(model):
    """Joint states dropped (a full queue) leave grid points unanswered: counted."""
    loop = PredictorLoop(Monitor(model), alert_heartbeat=1.0)
    q = model.static_equilibrium(0.9, -2.2)
    tau = model.gravity(q, 1)[3:]
    names = loop.monitor.config.joint_names
    for k in [*range(0, 30), *range(40, 50)]:  # 30..39 dropped: grid points 0.30 to 0.38 unanswered
        loop.on_pitch(k * DT, q[2], 0.0)
        loop.on_joint_state(k * DT, names, q[3:], (0.0, 0.0), tau)
    assert loop.skipped == 5
