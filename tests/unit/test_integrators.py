"""The fixed-step RK4 and the reference integrator: energy, agreement, contact logic."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from tipover_core.integrator import NY
from tipover_core.model import LogLoaderModel
from tipover_core.scenarios import load_scenario
from tipover_core.simulate import Drive, simulate


def _held_arm(model, q4=-0.6, q5=-1.0, dz=-0.002, dpitch=0.001):
    """Base displaced from rest, arm held by constant torques (a conservative force)."""
    q = model.static_equilibrium(q4, q5)
    tau = model.gravity(q, 1)[3:]
    y0 = np.zeros(NY)
    y0[:5] = q
    y0[1] += dz
    y0[2] += dpitch
    drive = Drive("torque", np.array([0.0, 1e3]), np.array([tau, tau]))
    return y0, drive, tau


def _energy(model, res, tau):
    return np.array([
        model.energy(res.q[i], res.qd[i], res.phase[i]) - tau @ res.q[i, 3:]
        for i in range(res.t.size)
    ])  # fmt: skip


def test_energy_conserved_without_damping():
    model = LogLoaderModel(b_rear=0.0, b_front=0.0)
    y0, drive, tau = _held_arm(model)
    res = simulate(model, drive, 10.0, y0=y0, phase0=1, dt=1e-3)
    assert set(res.phase.tolist()) == {1}  # a small oscillation: both edges stay down
    E = _energy(model, res, tau)
    assert np.ptp(E) <= 1e-9 * abs(E[0])
    assert np.ptp(res.pitch) > 1e-3  # it did oscillate


def test_energy_never_increases_with_damping():
    model = LogLoaderModel()
    y0, drive, tau = _held_arm(model, dz=-0.01, dpitch=0.003)
    res = simulate(model, drive, 10.0, y0=y0, phase0=1, dt=1e-3)
    E = _energy(model, res, tau)
    assert np.all(np.diff(E) <= 1e-6 * abs(E[0]))
    assert E[-1] < E[0] - 100.0  # and it does dissipate


def test_energy_never_increases_across_phase_switches():
    """A free rocking that lifts the rear edge: switches and unilateral contact lose energy."""
    model = LogLoaderModel(b_rear=0.0, b_front=0.0)
    y0, drive, tau = _held_arm(model, q4=-0.3, q5=-0.5, dz=-0.02, dpitch=-0.02)
    res = simulate(model, drive, 6.0, y0=y0, phase0=1, dt=2e-4, record_dt=2e-4)
    assert 2 in set(res.phase.tolist())
    E = _energy(model, res, tau)
    assert E[-1] <= E[0] + 1e-6 * abs(E[0])
    assert res.energy_removed <= 0.0
    jumps = np.diff(E)[np.diff(res.phase) != 0]
    assert np.all(jumps <= 1e-6 * abs(E[0]))


def test_rk4_agrees_with_reference_on_free_oscillation():
    model = LogLoaderModel()
    y0, drive, _ = _held_arm(model, dz=-0.01, dpitch=0.003)
    a = simulate(model, drive, 5.0, y0=y0, phase0=1, dt=1e-3)
    b = simulate(model, drive, 5.0, y0=y0, phase0=1, method="reference")
    assert a.t.shape == b.t.shape
    assert np.abs(a.q - b.q).max() < 1e-7


def _pick_and_place(start=(0.9, -2.2), dump=(0.2, -0.8), t_move=2.0):
    return Drive("prescribed", np.array([0.0, 5.0, 5.0 + t_move, 30.0]),
                 np.array([start, start, dump, dump]))  # fmt: skip


def test_forward_tip_lifts_the_rear_edge_and_rotates_nose_down():
    model = LogLoaderModel()
    res = simulate(model, _pick_and_place(), 12.0)
    t_lift = res.liftoff_time()
    assert 5.0 < t_lift < 8.0
    lifted = res.phase == 2
    assert np.all(res.pitch[lifted] < 0.0)  # over the front edge: nose down, q3 < 0
    assert res.rear_lift[lifted].max() > 0.1
    assert res.fell


def test_prescribed_motion_rk4_agrees_with_reference_through_liftoff():
    model = LogLoaderModel()
    drive = _pick_and_place()
    a = simulate(model, drive, 7.0)
    b = simulate(model, drive, 7.0, method="reference")
    assert (a.phase == 2).any()
    assert a.liftoff_time() == pytest.approx(b.liftoff_time(), abs=0.011)
    assert np.abs(a.pitch - b.pitch).max() < 2e-4


def test_rk4_is_fourth_order_under_a_time_varying_drive():
    """Halving the step divides the error by 16 while the prescribed arm moves.

    Richardson's estimate (the difference of runs at dt and dt/2) from the boom and stick's
    motion (5–7 s) up to 6 s, both edges down: a stage evaluated at the wrong time makes the
    time-varying part first order, which the comparisons with the reference, both within
    their tolerances at 1 ms, do not see.
    """
    model = LogLoaderModel()
    runs = [simulate(model, _pick_and_place(), 6.0, dt=dt, record_dt=0.02)
            for dt in (4e-3, 2e-3, 1e-3)]  # fmt: skip
    assert set(runs[-1].phase.tolist()) == {1}
    d = [np.abs(a.pitch - b.pitch).max() for a, b in itertools.pairwise(runs)]
    assert d[1] > 1e-13  # above round-off
    assert 12.0 < d[0] / d[1] < 20.0, d


def test_rigid_contact_base_stays_put_until_an_edge_unloads():
    model = LogLoaderModel()
    res = simulate(model, _pick_and_place(t_move=4.0, dump=(0.9, -2.2)), 10.0, contact="rigid")
    assert set(res.phase.tolist()) == {0}
    assert np.all(res.q[:, 2] == 0.0)
    assert np.all(res.edge_forces > 0.0)
    weight = model.params.total_mass * model.params.gravity
    assert res.edge_forces[0].sum() == pytest.approx(weight, rel=1e-9)


def test_rigid_contact_tips_over_the_front_edge_and_lands():
    """The valve-driven pick-and-place on rigid ground: it tips, then lands back where it was.

    Landing maps the coordinates back from the front edge to the rear one: the base is at
    rest in its original place again (q1, q2, q3 of phase 0 are all zero).
    """
    model = LogLoaderModel()
    sc = load_scenario("pick_and_place")
    rigid = sc.run(model, contact="rigid")
    assert np.all(rigid.pitch[rigid.phase == 2] <= 1e-12)
    phases = rigid.phase.tolist()
    lands = [i for i in range(1, len(phases)) if phases[i - 1] == 2 and phases[i] == 0]
    assert phases.index(2) < lands[0]  # it tipped, and landed
    assert np.abs(rigid.q[rigid.phase == 0, :3]).max() < 1e-9


def test_rigid_contact_rk4_agrees_with_reference_through_liftoff():
    model = LogLoaderModel()
    a = simulate(model, _pick_and_place(), 7.0, contact="rigid")
    b = simulate(model, _pick_and_place(), 7.0, contact="rigid", method="reference")
    assert np.isfinite(b.liftoff_time())
    assert a.liftoff_time() == pytest.approx(b.liftoff_time(), abs=0.011)
    assert np.abs(a.pitch - b.pitch).max() < 2e-4


def test_external_forces_equal_the_momentum_rate():
    """Newton on the whole machine: Σ m a = the pivot's friction (x) and F_A + F_B - W (y).

    The only horizontal external force is the friction that holds the pivot edge; the vertical
    ones are the two edge springs and the weight.
    """
    model = LogLoaderModel()
    res = simulate(model, _pick_and_place(), 9.0, record_dt=0.05)
    weight = model.params.total_mass * model.params.gravity
    rates = []
    for i in range(20, res.t.size - 1, 7):
        if res.phase[i] != res.phase[i + 1]:
            continue
        q, qd = res.q[i], res.qd[i]
        tau = np.zeros(5)
        tau[3:] = res.torques[i]
        qdd = model.forward_dynamics(q, qd, tau, res.phase[i])
        _, acc, _ = model.bodies(q, qd, qdd, res.phase[i])
        rates.append(model.masses @ acc)
        assert res.friction[i] == pytest.approx(rates[-1][0], rel=1e-6, abs=1e-3)
        assert res.edge_forces[i].sum() - weight == pytest.approx(rates[-1][1], rel=1e-6, abs=1e-3)
    assert np.all(np.abs(rates).max(axis=0) > 1e3)  # neither check is vacuous


def test_stepper_rejects_bad_valve_commands_and_keeps_the_last():
    from tipover_core.errors import StateError
    from tipover_core.stepper import MachineStepper

    stepper = MachineStepper(LogLoaderModel(), 0.9, -2.2)
    stepper.set_valves([0.5, -0.2])
    for bad in ([1.5, 0.0], [0.0, np.nan], [0.1]):
        with pytest.raises(StateError, match="valve commands"):
            stepper.set_valves(bad)
    assert stepper.valves.tolist() == [0.5, -0.2]
