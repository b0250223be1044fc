"""Horizon rollouts.

The adaptive rollout agrees with a fine fixed-step run of the machine, the batched parallel
call is the serial kernel, bit for bit, and the monitor's shortcuts (one rollout for both
branches at neutral spools) change no result.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from tipover_core import dopri
from tipover_core.dopri import ATOL, MIN_STEP, dp5_attempt, dp5_dense, new_dp5_workspace
from tipover_core.errors import ModelError
from tipover_core.estimate import estimate_hydraulics
from tipover_core.hypotheses import hypothesis_parameters
from tipover_core.integrator import (
    CONTACT_COMPLIANT,
    DRIVE_VALVES,
    NAUX,
    NY,
    deriv_hold,
    deriv_once,
    new_workspace,
)
from tipover_core.monitor import Monitor, MonitorConfig
from tipover_core.monitor_estimate import payload_in_use
from tipover_core.params import MP
from tipover_core.planar import body_masses, body_positions, body_state
from tipover_core.predict import (
    BRANCH_HOLD,
    BRANCH_STOP,
    BranchResult,
    Predictor,
    Rollout,
    combine,
    pessimistic,
    spread,
)
from tipover_core.rollout import N_RESULT, RolloutIndex, moment_fractions
from tipover_core.scenarios import load_scenario
from tipover_core.simulate import Drive, simulate
from tipover_core.stability import N_MARGINS, MarginIndex, margins, margins_kernel

LIFT_TOL = 1e-3
"""Agreement [m] of the largest edge lift with the fine run. The rollout scores the end of each
step, so a lift that peaks between two reads up to 0.4 mm low (the alerts read it in cm)."""


@pytest.fixture(scope="module")
def run():
    scen = load_scenario("pick_and_place")
    model = scen.model()
    return scen, model, scen.run(model)


def _jobs(scen, model, res) -> list[Rollout]:
    """Rollouts from states along the run (both phases), with varied commands and payloads."""
    jobs = []
    rng = np.random.default_rng(3)
    for i in range(0, res.t.size, 150):
        mp = model.mp.copy()
        mp[MP.mpay] *= rng.uniform(0.7, 1.3)
        u = tuple(float(x) for x in rng.uniform(-1.0, 1.0, 2))
        jobs.append(Rollout(mp, res.q[i], res.qd[i], res.h[i], int(res.phase[i]), u))
    return jobs


def _fine_run_scores(model, q, qd, h, phase, u, horizon):
    """Scores of a fine fixed-step run.

    Min margin, rear and front lift-off times, peak pitch and the largest edge height above
    the springs' natural length [m] (0 if none lifts). The machine is run forward by the
    fixed-step RK4 integrator at 0.25 ms, scored every 0.25 ms.
    """
    drive = Drive("valves", np.array([0.0, horizon + 1.0]), np.array([u, u], dtype=float))
    y0 = np.concatenate([q, qd, h])
    res = simulate(model, drive, horizon, y0=y0, phase0=phase, dt=2.5e-4, record_dt=2.5e-4)
    work = (np.empty((4, 2)), np.empty((2, 2)))
    margin = min(min(moment_fractions(model.mp, res.q[k], int(res.phase[k]), *work)[:2])
                 for k in range(res.t.size))  # fmt: skip
    peak = res.pitch[np.argmax(np.abs(res.pitch))]
    lift = max(0.0, res.edge_heights.max() - model.params.suspension.natural_length)
    return margin, res.liftoff_time(), res.front_liftoff_time(), peak, lift


def _scenario_states(name: str, every_s: float):
    scen = load_scenario(name)
    model = scen.model()
    res = scen.run(model)
    step = round(every_s / (res.t[1] - res.t[0]))
    for i in range(step // 2, res.t.size, step):
        yield model, res.q[i], res.qd[i], res.h[i], int(res.phase[i]), scen.valves_at(res.t[i])


def test_the_rollout_derivative_is_the_simulators_bit_for_bit(run):
    """``deriv_hold`` (held commands, no aux) gives the bits of the general ``deriv``.

    Random poses, rates, spools, chamber pressures and commands (beyond ±1: clipped), both
    phases; and the scoring's positions-only kinematics equal ``body_state``'s positions.
    """
    model = run[1]
    rng = np.random.default_rng(7)
    ws = new_workspace()
    for _ in range(200):
        phase = int(rng.integers(1, 3))
        y = np.concatenate([
            model.static_equilibrium(rng.uniform(-0.4, 1.3), rng.uniform(-2.8, -0.4)),
            rng.normal(0.0, 0.3, 5),
            rng.uniform(-1.0, 1.0, 1), rng.uniform(1e5, 3e7, 2),
            rng.uniform(-1.0, 1.0, 1), rng.uniform(1e5, 3e7, 2),
        ])  # fmt: skip
        y[1] += rng.uniform(-0.02, 0.02)
        u = rng.uniform(-1.2, 1.2, 2)
        general, held = np.empty(NY), np.empty(NY)
        t = rng.uniform(0.0, 5.0)
        deriv_once(model.mp, model.hp, DRIVE_VALVES, CONTACT_COMPLIANT, t, y, phase,
                   np.array([0.0, 1e9]), np.array([u, u]), general, np.zeros(NAUX))  # fmt: skip
        deriv_hold(model.mp, model.hp, y, phase, u, held, ws)
        assert held.tobytes() == general.tobytes()
        pos, full = np.empty((4, 2)), np.empty((4, 2))
        body_positions(model.mp, y[:5], phase, pos)
        body_state(model.mp, y[:5], y[5:10], general[5:10], phase, full, np.empty((4, 2)),
                   np.empty(4))  # fmt: skip
        assert pos.tobytes() == full.tobytes()


def test_the_rollout_scoring_is_the_stability_modules_moment_margin(run):
    """``moment_fractions`` against ``stability.margins`` (separate code) on the same bodies.

    Random arm poses and base pitches in both phases, payloads from none to 8 t: the front and
    rear fractions and the total mass centre, every body's mass included.
    """
    model = run[1]
    rng = np.random.default_rng(5)
    work = (np.empty((4, 2)), np.empty((4, 2)), np.empty(4))
    for _ in range(100):
        mp = model.mp.copy()
        mp[MP.mpay] = rng.uniform(0.0, 8000.0)
        phase = int(rng.integers(1, 3))
        q = np.array([rng.uniform(-0.5, 0.5), rng.uniform(0.40, 0.47), rng.uniform(-0.3, 0.3),
                      rng.uniform(-0.9, 1.1), rng.uniform(-2.6, -0.35)])  # fmt: skip
        ff, fr, xc, xa, xb = moment_fractions(mp, q, phase, np.empty((4, 2)), np.empty((2, 2)))
        body_state(mp, q, np.zeros(5), np.zeros(5), phase, *work)
        edges = model.edges(q, phase)
        ref = margins(body_masses(mp), work[0], np.zeros((4, 2)), np.zeros(4), np.zeros(4),
                      edges[0], edges[1], mp[MP.g])  # fmt: skip
        assert ff == pytest.approx(ref.moment_fraction_front, rel=1e-12, abs=1e-12)
        assert fr == pytest.approx(ref.moment_fraction_rear, rel=1e-12, abs=1e-12)
        assert xc == pytest.approx(ref.com_x, abs=1e-12)
        assert (xa, xb) == (edges[0, 0], edges[1, 0])


def test_the_rollout_scoring_is_the_stability_modules_moment_margin_bit_for_bit(run):
    """With unit weight per mass, the scoring and ``margins_kernel`` give the same bits.

    Both take measure 1 from ``stability.static_moment_margins``; the rollouts pass g = 1, so
    the stability module's fractions at g = 1 are theirs exactly (at 9.81 they differ by
    round-off, see above). Random poses in both phases, payloads from none to 8 t.
    """
    model = run[1]
    rng = np.random.default_rng(11)
    pos, edges, buf = np.empty((4, 2)), np.empty((2, 2)), np.empty(N_MARGINS)
    for _ in range(100):
        mp = model.mp.copy()
        mp[MP.mpay] = 0.0 if rng.random() < 0.2 else rng.uniform(0.0, 8000.0)
        phase = int(rng.integers(1, 3))
        q = np.array([rng.uniform(-0.5, 0.5), rng.uniform(0.40, 0.47), rng.uniform(-0.6, 0.6),
                      rng.uniform(-0.9, 1.3), rng.uniform(-2.8, -0.2)])  # fmt: skip
        ff, fr, xc, _, _ = moment_fractions(mp, q, phase, pos, edges)
        zeros = np.zeros((4, 2))
        margins_kernel(body_masses(mp), pos, zeros, np.zeros(4), np.zeros(4), edges[0],
                       edges[1], 1.0, buf)  # fmt: skip
        got = (ff, fr, xc)
        want = (buf[MarginIndex.MOMENT_FRACTION_FRONT], buf[MarginIndex.MOMENT_FRACTION_REAR],
                buf[MarginIndex.COM_X])  # fmt: skip
        assert np.array(got).tobytes() == np.array(want).tobytes()


def test_the_result_layout_names_every_score():
    """``RolloutIndex`` covers the result array once, and ``BranchResult`` reads it by name."""
    assert sorted(int(k) for k in RolloutIndex) == list(range(N_RESULT))
    r = np.arange(N_RESULT, dtype=float) + 10.0
    got = BranchResult.from_array(r)
    assert got.min_margin == r[RolloutIndex.MIN_MARGIN]
    assert got.time_to_liftoff == r[RolloutIndex.T_LIFTOFF]
    assert got.time_to_no_return == r[RolloutIndex.T_NO_RETURN]
    assert got.peak_pitch == r[RolloutIndex.PEAK_PITCH]
    assert got.lifted_edge == r[RolloutIndex.LIFT_EDGE]
    assert got.max_lift == r[RolloutIndex.MAX_LIFT]
    assert got.steps == r[RolloutIndex.STEPS]


def test_the_dormand_prince_tableau_is_scipys():
    """The step's coefficients against scipy's RK45 (an independent transcription)."""
    from scipy.integrate._ivp.rk import RK45

    A = np.array([[dopri._A21, 0, 0, 0, 0], [dopri._A31, dopri._A32, 0, 0, 0],
                  [dopri._A41, dopri._A42, dopri._A43, 0, 0],
                  [dopri._A51, dopri._A52, dopri._A53, dopri._A54, 0],
                  [dopri._A61, dopri._A62, dopri._A63, dopri._A64, dopri._A65]])  # fmt: skip
    np.testing.assert_allclose(A, RK45.A[1:, :5], rtol=1e-15, atol=0)
    np.testing.assert_allclose([dopri._C2, dopri._C3, dopri._C4, dopri._C5, 1.0], RK45.C[1:],
                               rtol=1e-15)  # fmt: skip
    b = [dopri._B1, 0.0, dopri._B3, dopri._B4, dopri._B5, dopri._B6]
    np.testing.assert_allclose(b, RK45.B, rtol=1e-15, atol=0)
    # scipy's E is the fourth- minus the fifth-order weights: ours with the opposite sign
    e = [dopri._E1, 0.0, dopri._E3, dopri._E4, dopri._E5, dopri._E6, dopri._E7]
    np.testing.assert_allclose(e, -RK45.E, rtol=1e-15, atol=0)


def test_dense_output_is_scipys_extension_and_fourth_order_accurate(run):
    """The continuous extension of a rollout step, against scipy's RK45 and a fine run.

    Our coefficients against scipy's (an independent transcription of Dormand–Prince's), on
    the stages of a real step of the moving machine; at θ = 1 the step's result; inside the
    step within the error tolerance of a 0.1 ms RK4 run to the same instant.
    """
    from scipy.integrate._ivp.rk import RK45

    scen, model, res = run
    i = int(np.searchsorted(res.t, 9.5))  # boom and stick moving, chambers loaded
    y = np.concatenate([res.q[i], res.qd[i], res.h[i]])
    phase, u = int(res.phase[i]), np.array(scen.valves_at(res.t[i]))
    ws, ks = new_workspace(), new_dp5_workspace()
    deriv_hold(model.mp, model.hp, y, phase, u, ks.k1, ws)
    h = 0.03
    yn = np.empty(NY)
    assert dp5_attempt(model.mp, model.hp, y, phase, h, u, ws, ks, yn, 1e-6) <= 1.0
    K = np.array([ks.k1, ks.k2, ks.k3, ks.k4, ks.k5, ks.k6, ks.k7])
    out = np.empty(NY)
    for theta in (0.0, 0.13, 0.5, 0.87, 1.0):
        dp5_dense(y, h, ks, theta, out)
        scipy = y + h * K.T @ (RK45.P @ theta ** np.arange(1, 5))
        assert np.all(np.abs(out - scipy) <= 1e-12 * np.abs(scipy) + 1e-9 * ATOL), theta
        drive = Drive("valves", np.array([0.0, 1.0]), np.array([u, u]))
        fine = simulate(model, drive, theta * h, y0=y, phase0=phase, dt=1e-4, record_dt=1e-4)
        y_fine = np.concatenate([fine.q[-1], fine.qd[-1], fine.h[-1]])
        assert fine.t[-1] == pytest.approx(theta * h, abs=1e-12)
        assert np.abs(out - y_fine).max() > 0.0 or theta == 0.0
        assert np.all(np.abs(out - y_fine) <= ATOL + 1e-6 * np.abs(y_fine)), theta
    dp5_dense(y, h, ks, 1.0, out)
    assert np.all(np.abs(out - yn) <= 1e-13 * np.abs(yn) + 1e-12 * ATOL)


def test_adaptive_rollout_agrees_with_a_fine_fixed_step_run():
    """The adaptive rollout's scores match a 0.25 ms RK4 run of the same machine.

    Along the tip-over, braking, backward-tip (the stiffest chambers) and creep scenarios,
    both branches, scored by separate code, while the machine has not fallen.
    """
    compared = lifted = high = 0
    for name in ("pick_and_place", "braking_stop", "backward_tip", "creep_to_limit"):
        for model, q, qd, h, phase, u in _scenario_states(name, 1.5):
            pred = Predictor(model.hp)
            for uu in (u, (0.0, 0.0)):
                r = pred.branch(model.mp, q, qd, h, phase, uu)
                margin, t_rear, t_front, peak, lift = _fine_run_scores(model, q, qd, h, phase,
                                                                       uu, 3.0)  # fmt: skip
                if abs(peak) > 0.5 or abs(r.peak_pitch) > 0.5:
                    continue  # falling: the scores past the point of no return are moot
                compared += 1
                assert r.min_margin == pytest.approx(margin, abs=2e-3), (name, uu)
                assert r.peak_pitch == pytest.approx(peak, abs=1e-3), (name, uu)
                assert r.max_lift == pytest.approx(lift, abs=LIFT_TOL), (name, uu)
                t_lift = min(t_rear, t_front)
                # events are located within the step: to the 0.25 ms grid of the reference
                assert r.time_to_liftoff == pytest.approx(t_lift, abs=1.5e-3), (name, uu)
                if np.isfinite(t_lift):
                    lifted += 1
                    assert r.lifted_edge == (1 if t_rear <= t_front else 2)
                    high += lift > 0.05  # lifts the alerts read (AlertThresholds.warning_lift)
    assert compared >= 40 and lifted >= 5 and high >= 3, (compared, lifted, high)


def test_adaptive_rollout_agrees_on_random_poses_rates_and_commands(run):
    """The adaptive rollout against the 0.25 ms RK4 run on random starts.

    Random arm poses (settled base), joint rates and spool commands, end stops included.
    """
    model = run[1]
    rng = np.random.default_rng(11)
    pred = Predictor(model.hp)
    compared = 0
    for _ in range(30):
        q = model.static_equilibrium(rng.uniform(-0.2, 1.2), rng.uniform(-2.6, -0.6))
        qd = np.zeros(5)
        qd[3:] = rng.uniform(-0.3, 0.3), rng.uniform(-0.5, 0.5)
        u = (float(rng.uniform(-1.0, 1.0)), float(rng.uniform(-1.0, 1.0)))
        h = estimate_hydraulics(model.mp, model.hp, q, 1, None, u, 1e6)
        r = pred.branch(model.mp, q, qd, h, 1, u)
        margin, t_rear, t_front, peak, lift = _fine_run_scores(model, q, qd, h, 1, u, 3.0)
        if abs(peak) > 0.5 or abs(r.peak_pitch) > 0.5:
            continue
        compared += 1
        assert r.min_margin == pytest.approx(margin, abs=1e-3), u
        assert r.peak_pitch == pytest.approx(peak, abs=1e-3), u
        assert r.max_lift == pytest.approx(lift, abs=LIFT_TOL), u
        assert r.time_to_liftoff == pytest.approx(min(t_rear, t_front), abs=1.5e-3), u
    assert compared >= 25


def test_a_rollout_from_a_non_finite_state_ends_within_its_step_budget(run):
    """The step floor bounds a rollout's cost and ends it even when the state is NaN.

    Without the floor the error norm is NaN, every step is rejected and the rollout never ends.
    """
    _, model, res = run
    pred = Predictor(model.hp)
    qd = res.qd[400].copy()
    qd[3] = np.nan
    r = pred.branch(model.mp, res.q[400], qd, res.h[400], int(res.phase[400]), (0.5, 0.5))
    assert r.steps == round(pred.horizon / MIN_STEP)  # every step at the floor
    assert not r.min_margin > 0.0  # and it never reads as safe


def test_batched_rollouts_equal_the_serial_kernel_bit_for_bit(run):
    scen, model, res = run
    jobs = _jobs(scen, model, res)
    assert {j.phase for j in jobs} == {1, 2}
    pred = Predictor(model.hp)
    serial = [pred.branch(j.mp, j.q, j.qd, j.h, j.phase, j.u) for j in jobs]
    assert pred.rollouts(jobs) == serial
    assert pred.rollouts(jobs[:3]) == serial[:3]  # a smaller call on the grown buffers
    assert pred.rollouts([]) == []


def test_neutral_spools_one_rollout_gives_what_two_give(run):
    """At neutral spools the monitor rolls out once for both branches.

    The prediction is the one of two separate rollouts.
    """
    model = run[1]
    mon = Monitor(model)
    q = model.static_equilibrium(0.9, -2.2)
    tau = model.gravity(q, 1)[3:]
    names = mon.config.joint_names
    for k in range(3):
        t = k / mon.config.rate
        mon.on_pitch(t, q[2], 0.0)
        mon.on_valves(t, 0, 0.0)
        mon.on_valves(t, 1, 0.0)
        mon.on_joint_state(t, names, q[3:], (0.0, 0.0), tau)
    plan = mon.plan(0.05)
    assert len(plan.rollouts) == 1 + (plan.band is not None)
    out = mon.finish(plan, mon.predictor.rollouts(plan.rollouts))
    job = plan.rollouts[0]
    both = Predictor(model.hp).predict(job.mp, job.q, job.qd, job.h, job.phase, (0.0, 0.0))
    assert out.predicted_min_margin == min(both.hold.min_margin, both.stop.min_margin)
    assert out.time_to_liftoff == both.worst.time_to_liftoff
    assert out.branch == both.branch


def test_moving_spools_roll_out_both_branches(run):
    _, model, res = run
    pred = Predictor(model.hp)
    i = int(np.searchsorted(res.t, 8.0))
    h = estimate_hydraulics(model.mp, model.hp, res.q[i], 1, None, (-0.4, 1.0), 1e6)
    p = pred.predict(model.mp, res.q[i], res.qd[i], h, 1, (-0.4, 1.0))
    assert p.hold != p.stop  # the extension held goes further than the stop
    assert p.hold.min_margin < p.stop.min_margin


def test_monitor_config_reads_the_rollout_settings_and_names_the_old_key():
    cfg = MonitorConfig.from_dict({"rollout_max_step_s": 0.02, "rollout_rtol": 1e-5})
    assert (cfg.max_step, cfg.rtol) == (0.02, 1e-5)
    with pytest.raises(ModelError, match="rollout_max_step_s"):
        MonitorConfig.from_dict({"rollout_dt_s": 0.005})
    with pytest.raises(ModelError, match="rtol"):
        MonitorConfig.from_dict({"rollout_rtol": 0.0})


def test_the_hypotheses_bracket_the_nominal_machine_on_the_pessimistic_side(run):
    """The band's hypotheses: a heavier and a lighter payload, a softer suspension.

    Their parameters, and what they predict from a state of the tip-over run (arm moving,
    both edges down): the heavier load and the softer springs pitch the base further and
    leave less margin, the lighter load less and more.
    """
    scen, model, res = run
    cfg = MonitorConfig(payload=model.params.payload_mass)
    mass, std, half = payload_in_use(cfg, model, Monitor(model, cfg).payload)
    mps = hypothesis_parameters(model.mp, mass, half, cfg.suspension_band)
    nom, heavy, light, soft = mps["nominal"], mps["heavy"], mps["light"], mps["soft"]
    assert (std, nom[MP.mpay]) == (0.0, mass)
    assert light[MP.mpay] < mass < heavy[MP.mpay]
    for k in (MP.k1, MP.k2, MP.b1, MP.b2):
        assert soft[k] == pytest.approx((1.0 - cfg.suspension_band) * nom[k], rel=1e-15)
    others = np.ones(nom.size, bool)
    others[[MP.mpay, MP.k1, MP.k2, MP.b1, MP.b2]] = False
    for mp in (heavy, light, soft):
        assert np.array_equal(mp[others], nom[others])
    i = int(np.searchsorted(res.t, 9.0))
    assert res.phase[i] == 1
    u = scen.valves_at(res.t[i])
    pred = Predictor(model.hp)
    r = {name: pred.branch(mp, res.q[i], res.qd[i], res.h[i], 1, u) for name, mp in mps.items()}
    for worse in ("heavy", "soft"):
        assert abs(r[worse].peak_pitch) > abs(r["nominal"].peak_pitch), worse
        assert r[worse].min_margin < r["nominal"].min_margin, worse
    assert abs(r["light"].peak_pitch) < abs(r["nominal"].peak_pitch)
    assert r["light"].min_margin > r["nominal"].min_margin


def _result(**kw) -> BranchResult:
    base = dict(min_margin=0.5, time_to_liftoff=np.inf, time_to_no_return=np.inf,
                peak_pitch=0.01, lifted_edge=0, max_lift=0.0, steps=10)  # fmt: skip
    return BranchResult(**{**base, **kw})


def test_the_worse_branch_decides_and_a_tie_goes_to_holding():
    """Worse is sooner past the point of no return, then larger pitch, lift, less margin."""
    hold, stop = _result(), _result()
    assert combine(hold, stop, 3.0).branch == BRANCH_HOLD
    order = [_result(peak_pitch=-0.02), _result(max_lift=0.1), _result(min_margin=0.4)]
    for worse in order:
        assert combine(_result(), worse, 3.0).branch == BRANCH_STOP
        assert combine(worse, _result(), 3.0).branch == BRANCH_HOLD
    # the point of no return outweighs pitch, pitch outweighs lift, lift outweighs margin
    ranked = [_result(time_to_no_return=2.0), _result(peak_pitch=0.3),
              _result(max_lift=0.2, peak_pitch=0.01), _result(min_margin=-1.0)]  # fmt: skip
    for a, b in itertools.pairwise(ranked):
        assert combine(b, a, 3.0).worst is a


def test_the_pessimistic_side_takes_each_worst_score():
    results = [_result(peak_pitch=0.05, min_margin=0.3),
               _result(peak_pitch=-0.08, time_to_liftoff=1.5, max_lift=0.06, lifted_edge=1),
               _result(time_to_no_return=2.5, lifted_edge=2, steps=5)]  # fmt: skip
    p = pessimistic(results)
    assert p.peak_pitch == -0.08  # by magnitude, sign kept
    assert (p.min_margin, p.time_to_liftoff, p.time_to_no_return) == (0.3, 1.5, 2.5)
    assert (p.max_lift, p.steps) == (0.06, 25)
    assert p.lifted_edge == 2  # the edge of the worst rollout


def test_the_spread_of_hypotheses_is_infinite_when_one_is():
    assert spread([0.2, 0.5, 0.3]) == pytest.approx(0.3)
    assert spread([1.0, np.inf]) == np.inf
