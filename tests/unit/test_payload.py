"""Online payload estimation: convergence on the scenarios, robustness, bookkeeping."""

from __future__ import annotations

import math
from functools import cache

import numpy as np
import pytest

from tipover_core.errors import ModelError
from tipover_core.estimate import estimate_base
from tipover_core.model import LogLoaderModel
from tipover_core.payload import PayloadEstimator, _regressors, pressure_torques
from tipover_core.scenarios import load_scenario
from tipover_core.simulate import SimResult, simulate

GOAL = 0.10  # relative error within 2 s of the arm starting to move (issue 5)


@cache
def run(name: str, mass: float) -> SimResult:
    """The scenario's valve script with the payload ``mass`` [kg], 100 Hz samples.

    ``Scenario.run`` would put the scenario's own payload back, so simulate directly.
    """
    sc = load_scenario(name)
    return simulate(sc.model(payload_mass=mass), sc.valves, sc.duration, q4=sc.q4, q5=sc.q5)


def move_start(r: SimResult) -> float:
    """First time [s] the arm moves faster than 1 mrad/s."""
    return float(r.t[np.argmax(np.abs(r.qd[:, 3:]).sum(axis=1) > 1e-3)])


def sensors(r: SimResult, *, pressure: bool = False, noise: bool = False, delay: float = 0.0,
            seed: int = 0) -> np.ndarray:  # fmt: skip
    """Sample rows ``(stamp, q4, q5, qd4, qd5, tau4, tau5, pitch, pitch_rate)``.

    ``pressure``: efforts from the cylinder pressures (no seal friction, no end cushion);
    ``noise``: 1 % torque noise and 0.005 rad/s on every rate; ``delay``: the joint states
    lag the IMU by this much [s] (whole samples).
    """
    n = r.t.size
    tau = r.torques.copy()
    if pressure:
        model = LogLoaderModel(payload_mass=0.0)
        tau = np.array([pressure_torques(model, *r.q[i, 3:], r.h[i]) for i in range(n)])
    qd = r.qd.copy()
    if noise:
        rng = np.random.default_rng(seed)
        qd[:, 2:] += rng.normal(0.0, 0.005, (n, 3))
        tau *= 1.0 + rng.normal(0.0, 0.01, (n, 2))
    k = np.maximum(np.arange(n) - round(delay / (r.t[1] - r.t[0])), 0)
    return np.column_stack([r.t, r.q[k, 3], r.q[k, 4], qd[k, 3], qd[k, 4], tau[k, 0],
                            tau[k, 1], r.q[:, 2], qd[:, 2]])  # fmt: skip


def feed(est: PayloadEstimator, rows: np.ndarray) -> np.ndarray:
    """Feed every row; return ``(stamp, mass, std, converged)`` after each."""
    out = np.empty((rows.shape[0], 4))
    for i, row in enumerate(rows):
        assert est.update(*row)
        out[i] = (row[0], *est.estimate())
    return out


def settle_time(out: np.ndarray, mass: float, tol: float = GOAL) -> float:
    """Time [s] from which the estimate stays within ``tol`` of ``mass`` to the end."""
    bad = np.flatnonzero(np.abs(out[:, 1] - mass) > tol * mass)
    if bad.size == 0:
        return float(out[0, 0])
    return float(out[bad[-1] + 1, 0]) if bad[-1] + 1 < out.shape[0] else math.inf


CASES = [("pick_and_place", 2000.0), ("pick_and_place", 5000.0), ("pick_and_place", 8000.0),
         ("safe_pick_and_place", 5000.0)]  # fmt: skip


@pytest.mark.parametrize("name,mass", CASES)
def test_converges_at_rest_and_stays_through_the_motion(name, mass):
    r = run(name, mass)
    est = PayloadEstimator(LogLoaderModel(), prior_mass=0.0)
    out = feed(est, sensors(r))
    t_move = move_start(r)
    rest = out[:, 0] < t_move
    # at rest gravity alone gives the mass, as soon as the filters have settled
    assert settle_time(out[rest], mass, 0.01) <= 6.0 / est.bandwidth + 0.011
    assert out[rest][-1, 3] == 1.0
    # and the motion (tipping and landing included) does not throw it off
    assert np.max(np.abs(out[~rest, 1] - mass)) < 0.03 * mass


@pytest.mark.parametrize("name,mass", CASES)
def test_converges_within_two_seconds_of_switching_on_while_moving(name, mass):
    r = run(name, mass)
    rows = sensors(r)
    t_on = move_start(r) + 0.5  # the arm is well under way
    est = PayloadEstimator(LogLoaderModel(), prior_mass=0.0)
    out = feed(est, rows[rows[:, 0] >= t_on])
    assert settle_time(out, mass) - t_on <= 2.0
    assert out[-1, 3] == 1.0


@pytest.mark.parametrize("name,mass", CASES)
def test_robust_to_noise_latency_and_unmeasured_friction(name, mass):
    r = run(name, mass)
    rows = sensors(r, pressure=True, noise=True, delay=0.02, seed=int(mass))
    t_on = move_start(r)
    est = PayloadEstimator(LogLoaderModel(), prior_mass=0.0)
    out = feed(est, rows[rows[:, 0] >= t_on])
    assert settle_time(out, mass) - t_on <= 2.0
    late = out[:, 0] >= t_on + 2.0
    assert np.max(np.abs(out[late, 1] - mass)) < 0.06 * mass
    # the spread is a fair measure of the error, not a decoration
    assert np.max(np.abs(out[late, 1] - mass) / out[late, 2]) < 4.0


def test_std_starts_at_the_prior_and_shrinks_with_data():
    r = run("pick_and_place", 5000.0)
    est = PayloadEstimator(LogLoaderModel(), prior_std=8000.0)
    assert est.estimate().std == pytest.approx(8000.0)
    assert not est.estimate().converged
    out = feed(est, sensors(r, noise=True)[:300])  # at rest, 3 s
    std = out[[20, 50, 100, 299], 2]
    assert np.all(np.diff(std) < 0.0)
    assert std[-1] < 0.02 * 8000.0
    # not converged before the filters settled and a correlation length of data came in
    first = out[np.argmax(out[:, 3] == 1.0), 0]
    assert 6.0 / est.bandwidth + 0.1 - 1e-9 <= first <= 0.5
    assert np.all(out[out[:, 0] >= first, 3] == 1.0)
    # and what it claims holds: within 3 std everywhere once converged
    conv = out[:, 3] == 1.0
    assert np.all(np.abs(out[conv, 1] - 5000.0) < 3.0 * out[conv, 2])


def test_new_load_picked_up_within_memory_times_ln10():
    # at rest the efforts are the gravity torques: 0 kg for 3 s, then a 5 t log
    heavy = LogLoaderModel(payload_mass=5000.0)
    empty = LogLoaderModel(payload_mass=0.0)
    q = heavy.static_equilibrium(0.6, -1.8)
    est = PayloadEstimator(empty, memory=1.0)
    out = []
    for k in range(1000):
        t = 0.01 * k
        tau = (heavy if t >= 3.0 else empty).gravity(q, 1)[3:]
        est.update(t, q[3], q[4], 0.0, 0.0, tau[0], tau[1], q[2], 0.0)
        out.append((t, *est.estimate()))
    out = np.array(out)
    assert abs(out[out[:, 0] < 3.0, 1]).max() < 1.0
    t_in = settle_time(out, 5000.0)
    # the 2nd-order filter and the forgetting: ~ln(10) memories plus the filter delay
    assert 3.0 + math.log(10.0) - 0.3 < t_in < 3.0 + math.log(10.0) + 0.3


def test_bad_samples_are_skipped_and_change_nothing():
    model = LogLoaderModel()
    q = model.static_equilibrium(0.9, -2.2)
    tau = model.gravity(q, 1)[3:]
    est = PayloadEstimator(model, prior_mass=1000.0)
    for k in range(50):
        assert est.update(0.01 * k, q[3], q[4], 0.0, 0.0, tau[0], tau[1], q[2], 0.0)
    before = est.estimate()
    good = [0.5, q[3], q[4], 0.0, 0.0, tau[0], tau[1], q[2], 0.0]
    for i in range(9):
        for bad in (math.nan, math.inf, -math.inf):
            row = list(good)
            row[i] = bad
            assert est.update(*row) is False
    assert est.update(0.49, *good[1:]) is False  # stamp not after the previous one
    assert est.update(0.40, *good[1:]) is False
    assert est.rejected == 9 * 3 + 2
    assert est.estimate() == before
    assert est.update(*good)


def test_estimate_is_bounded():
    model = LogLoaderModel()
    q = model.static_equilibrium(0.9, -2.2)
    g = model.gravity(q, 1)[3:]
    for scale, expected in ((-3.0, 0.0), (30.0, 15000.0)):
        est = PayloadEstimator(model, max_mass=15000.0)
        for k in range(100):
            est.update(0.01 * k, q[3], q[4], 0.0, 0.0, scale * g[0], scale * g[1], q[2], 0.0)
        assert est.estimate().mass == expected


def test_regression_is_rows_four_and_five_of_the_model():
    """A filter state by hand: the regression equals the model's M q̈ + C + G for any m.

    Base pitches with both edges down, the rear edge up (phase 2), the front edge up, and in
    the band where only the payload's weight keeps the rear edge down; the heave as
    ``estimate_base`` gives it.
    """
    rng = np.random.default_rng(3)
    mass = 3700.0
    model = LogLoaderModel(payload_mass=mass)
    est = PayloadEstimator(model)
    s = model.params.suspension
    l3 = model.params.kinematics.edge_distance
    kappa = s.k_front / (s.k_rear + s.k_front)
    g = model.params.gravity
    # the rear edge lifts below this pitch [rad] with the payload, above it only without
    lift = np.arcsin(-model.params.total_mass * g / (s.k_front * l3))
    lift_empty = np.arcsin(-(model.params.total_mass - mass) * g / (s.k_front * l3))
    pitches = np.concatenate(
        [
            rng.uniform(-0.005, 0.02, 10),
            rng.uniform(lift, lift_empty, 5),
            rng.uniform(-0.05, lift, 5),
            rng.uniform(0.05, 0.08, 5),
        ]
    )
    phases = []
    for q3 in pitches:
        q4, q5 = rng.uniform(-0.9, 1.1), rng.uniform(-2.6, -0.35)
        v, a = rng.normal(0, 0.3, 3), rng.normal(0, 1.0, 3)
        qq, qd, phase = estimate_base(model.mp, q4, q5, v[1], v[2], q3, v[0])
        both_down = abs(qd[1]) > 0.0
        phases.append(2 if phase == 2 else (1 if both_down else 0))
        qdd = np.array([0.0, 0.0, *a])
        if both_down:
            qdd[1] = -kappa * l3 * (math.cos(q3) * a[0] - math.sin(q3) * v[0] ** 2)
        tau = (model.mass_matrix(qq, phase) @ qdd + model.coriolis(qq, qd, phase)
               + model.gravity(qq, phase))[3:]  # fmt: skip
        X = np.array([[q3, 0.0], [q4, 0.0], [q5, 0.0], [v[0], a[0]], [v[1], a[1]],
                      [v[2], a[2]], [tau[0], 0.0], [tau[1], 0.0]])  # fmt: skip
        y, phi = np.empty(2), np.empty(2)
        _regressors(est._mp0, est._mp1, X, mass, y, phi)
        np.testing.assert_allclose(phi * mass, y, rtol=1e-9, atol=1e-6)
    # both edges down (1), rear edge up (2), front edge up (0), each several times
    assert phases.count(1) >= 10 and phases.count(2) >= 5 and phases.count(0) >= 5, phases


@pytest.mark.parametrize("kw", [{"max_mass": 0.0}, {"memory": -1.0}, {"bandwidth": math.nan},
                                {"torque_std": (0.0, 1.0)}, {"prior_mass": 20000.0},
                                {"end_margin": -0.01}])  # fmt: skip
def test_invalid_settings_raise(kw):
    with pytest.raises(ModelError):
        PayloadEstimator(LogLoaderModel(), **kw)
