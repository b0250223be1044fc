"""Alert state machine: levels, hysteresis, STALE (tipover_core.alerts)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tipover_core.alerts import (
    AlertLevel,
    AlertStateMachine,
    AlertThresholds,
    PredictionSummary,
)
from tipover_core.errors import ModelError, StateError

INF = math.inf
DT = 1.0 / 64.0  # binary-exact cycle so release times land exactly on a sample
OK, CAUTION, WARNING, DANGER, STALE = (
    AlertLevel.OK,
    AlertLevel.CAUTION,
    AlertLevel.WARNING,
    AlertLevel.DANGER,
    AlertLevel.STALE,
)


def summary(margin=0.6, liftoff=INF, no_return=INF, horizon=3.0, rotation=0.0):
    return PredictionSummary(margin, liftoff, no_return, horizon, rotation)


def settled():
    """A machine that has left the initial STALE and reports OK at t = 1 s."""
    sm = AlertStateMachine()
    for k in range(65):
        alert = sm.update(k * DT, summary())
    assert alert.level == OK
    return sm


def test_level_numbers_mirror_message_constants():
    assert [lvl.value for lvl in (OK, CAUTION, WARNING, DANGER, STALE)] == [0, 1, 2, 3, 4]


def test_starts_stale_and_reports_ok_after_release_time_of_valid_input():
    sm = AlertStateMachine()
    assert sm.level == STALE
    levels = [sm.update(k * DT, summary()).level for k in range(40)]
    # release_s = 0.5 s = 32 cycles after the first valid input at t = 0.
    assert levels[:32] == [STALE] * 32
    assert levels[32:] == [OK] * 8


@pytest.mark.parametrize(
    ("s", "expected"),
    [
        (summary(margin=0.2), CAUTION),
        (summary(margin=0.04), WARNING),
        (summary(liftoff=2.9), WARNING),
        (summary(liftoff=0.4), WARNING),  # a hop of an edge
        (summary(liftoff=0.0), WARNING),
        (summary(liftoff=0.4, rotation=0.09), DANGER),
        (summary(rotation=0.08), OK),
        (summary(no_return=2.5), DANGER),
        (summary(margin=-0.01), DANGER),
        (summary(liftoff=3.5), OK),  # beyond the horizon
        (summary(margin=0.26), OK),
    ],
)
def test_escalation_is_immediate(s, expected):
    sm = settled()
    alert = sm.update(1.0 + DT, s)
    assert alert.level == expected
    assert alert.changed == (expected != OK)
    assert alert.reason


def test_deescalation_only_after_release_time():
    sm = settled()
    t0 = 2.0
    assert sm.update(t0, summary(margin=0.03)).level == WARNING
    levels = [sm.update(t0 + k * DT, summary()).level for k in range(1, 40)]
    # Good input from t0 + DT; the condition must hold for 0.5 s = 32 cycles: OK at k = 33.
    assert levels[:32] == [WARNING] * 32
    assert levels[32:] == [OK] * 7


def test_release_goes_to_lowest_level_held_and_restarts_after_a_relapse():
    sm = settled()
    assert sm.update(2.0, summary(no_return=1.0)).level == DANGER
    t = 2.0
    seq = []
    for k in range(1, 80):
        t = 2.0 + k * DT
        # k = 10: a relapse to DANGER resets the timers; otherwise only CAUTION's condition holds.
        s = summary(no_return=1.0) if k == 10 else summary(margin=0.1)
        seq.append(sm.update(t, s).level)
    first_caution = seq.index(CAUTION) + 1
    assert first_caution == 11 + 32  # 0.5 s after the first good cycle following the relapse
    assert set(seq[: first_caution - 1]) == {DANGER}
    assert set(seq[first_caution - 1 :]) == {CAUTION}


def test_no_chatter_on_margin_oscillating_within_deadband():
    sm = settled()
    alerts = []
    for k in range(320):  # 5 s alternating 0.04 and 0.07 (0.07 < 0.05 + 0.03 deadband)
        alerts.append(sm.update(2.0 + k * DT, summary(margin=0.04 if k % 2 == 0 else 0.07)))
    assert {a.level for a in alerts} == {WARNING}
    assert sum(a.changed for a in alerts) == 1
    # Once clearly above the deadband for release_s, it drops to CAUTION, once.
    after = [sm.update(7.0 + k * DT, summary(margin=0.09)) for k in range(40)]
    assert [a.level for a in after].count(CAUTION) == 40 - 32
    assert sum(a.changed for a in after) == 1


def test_margin_hovering_on_caution_threshold_does_not_chatter():
    sm = settled()
    margins = 0.25 + 0.02 * np.sin(np.arange(400) * 0.7)  # crosses 0.25 often, never 0.28
    alerts = [sm.update(2.0 + k * DT, summary(margin=m)) for k, m in enumerate(margins)]
    assert sum(a.changed for a in alerts) == 1
    assert alerts[-1].level == CAUTION


def test_stale_overrides_everything_and_danger_is_reported_at_once_after_it():
    sm = settled()
    assert sm.update(2.0, summary(no_return=0.5)).level == DANGER
    stale = sm.update(2.0 + DT, PredictionSummary.invalid("no joint state for 0.25 s"))
    assert stale.level == STALE and stale.changed
    assert "joint state" in stale.reason
    assert sm.update(2.0 + 2 * DT, summary(no_return=0.5)).level == DANGER


def test_leaving_stale_to_ok_waits_release_time():
    sm = settled()
    sm.update(2.0, PredictionSummary.invalid("stale"))
    levels = [sm.update(2.0 + k * DT, summary()).level for k in range(1, 40)]
    assert levels[:32] == [STALE] * 32
    assert levels[32] == OK


def test_leaving_stale_to_caution_waits_release_time():
    """Only WARNING and DANGER are reported at once after STALE; CAUTION waits like OK."""
    sm = settled()
    sm.update(2.0, PredictionSummary.invalid("stale"))
    levels = [sm.update(2.0 + k * DT, summary(margin=0.2)).level for k in range(1, 40)]
    assert levels[:32] == [STALE] * 32
    assert levels[32:] == [CAUTION] * 7


def test_each_threshold_counts_at_its_value():
    """A prediction exactly at a threshold raises its level: "5° or more", "5 cm or more"."""
    th = AlertThresholds()
    at_rotation = summary(rotation=th.danger_rotation)
    assert settled().update(1.0 + DT, at_rotation).level == DANGER
    below = summary(rotation=np.nextafter(th.danger_rotation, 0.0))
    assert settled().update(1.0 + DT, below).level == OK
    lift = PredictionSummary(0.6, 1.0, INF, 3.0, 0.0, max_lift=th.warning_lift)
    assert settled().update(1.0 + DT, lift).level == WARNING
    low = PredictionSummary(0.6, 1.0, INF, 3.0, 0.0, max_lift=np.nextafter(th.warning_lift, 0.0))
    assert settled().update(1.0 + DT, low).level == OK


@pytest.mark.parametrize(
    "s",
    [
        summary(margin=math.nan),
        summary(liftoff=math.nan),
        summary(no_return=-1.0),
        summary(horizon=INF),
    ],
)
def test_invalid_summary_gives_stale(s):
    sm = settled()
    assert sm.update(2.0, s).level == STALE


def test_out_of_order_stamp_gives_stale_and_recovers():
    sm = settled()
    alert = sm.update(0.5, summary())
    assert alert.level == STALE and "earlier" in alert.reason
    levels = [sm.update(0.5 + k * DT, summary()).level for k in range(1, 34)]
    assert levels == [STALE] * 32 + [OK]


def test_non_finite_time_raises():
    with pytest.raises(StateError, match="t"):
        AlertStateMachine().update(math.nan, summary())


def test_deterministic_for_the_same_input_sequence():
    rng = np.random.default_rng(3)
    regimes = [
        lambda: summary(margin=rng.uniform(0.3, 0.8)),
        lambda: summary(margin=rng.uniform(0.1, 0.3)),
        lambda: summary(margin=rng.uniform(0.0, 0.1), liftoff=rng.uniform(0.6, 3.0)),
        lambda: summary(margin=rng.uniform(-0.1, 0.1), no_return=rng.uniform(0.0, 3.0)),
        lambda: PredictionSummary.invalid("gap"),
    ]
    seq = []
    while len(seq) < 3000:
        regime = regimes[int(rng.integers(len(regimes)))]
        seq.extend((len(seq) * 0.02, regime()) for _ in range(int(rng.integers(5, 80))))
    runs = []
    for _ in range(2):
        sm = AlertStateMachine()
        runs.append([(a.level, a.reason, a.changed) for a in (sm.update(t, s) for t, s in seq)])
    assert runs[0] == runs[1]
    assert {lvl for lvl, _, _ in runs[0]} == set(AlertLevel)  # every level was exercised


def test_custom_thresholds_change_the_levels():
    sm = AlertStateMachine(AlertThresholds(danger_rotation=0.05))
    assert sm.update(0.0, summary(liftoff=0.8, rotation=0.06)).level == DANGER
    assert AlertStateMachine().update(0.0, summary(liftoff=0.8, rotation=0.06)).level == WARNING


def test_thresholds_from_dict():
    th = AlertThresholds.from_dict({"caution_margin": 0.3, "release_s": 1.0})
    assert (th.caution_margin, th.release_s, th.warning_margin) == (0.3, 1.0, 0.05)
    with pytest.raises(ModelError, match="unknown"):
        AlertThresholds.from_dict({"caution": 0.3})
    with pytest.raises(ModelError, match="warning_margin"):
        AlertThresholds.from_dict({"warning_margin": 0.4})
    with pytest.raises(ModelError, match="release_s"):
        AlertThresholds.from_dict({"release_s": -1.0})
    with pytest.raises(ModelError, match="number"):
        AlertThresholds.from_dict({"release_s": "0.5"})
