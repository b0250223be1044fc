"""M, C, G of the log-loader: properties, and the two formulations against each other."""

from __future__ import annotations

import numpy as np
import pytest

from tipover_core.model import LogLoaderModel

PHASES = (1, 2)


@pytest.fixture(scope="module")
def model() -> LogLoaderModel:
    return LogLoaderModel()


def random_states(n: int, seed: int) -> list[tuple[np.ndarray, np.ndarray]]:
    rng = np.random.default_rng(seed)
    lo = np.array([-1.0, 0.3, -0.4, -0.9, -2.6])
    hi = np.array([1.0, 0.6, 0.4, 1.1, -0.35])
    return [(rng.uniform(lo, hi), rng.normal(0.0, 0.5, 5)) for _ in range(n)]


@pytest.mark.parametrize("phase", PHASES)
def test_mass_matrix_symmetric_positive_definite(model, phase):
    for q, _ in random_states(50, 1):
        M = model.mass_matrix(q, phase)
        assert np.allclose(M, M.T, rtol=0, atol=1e-9 * np.abs(M).max())
        eig = np.linalg.eigvalsh(M)
        assert eig.min() > 0.0, eig


@pytest.mark.parametrize("phase", PHASES)
def test_planar_kernel_equals_lagrange_euler_reference(model, phase):
    """Two independent formulations: absolute-coordinate planar kernel vs Table I DH chain."""
    for q, qd in random_states(20, 2):
        for fast, ref in zip(
            (model.mass_matrix(q, phase), model.coriolis(q, qd, phase), model.gravity(q, phase)),
            (
                model.mass_matrix(q, phase, reference=True),
                model.coriolis(q, qd, phase, reference=True),
                model.gravity(q, phase, reference=True),
            ),
            strict=True,
        ):
            scale = max(1.0, np.abs(ref).max())
            assert np.abs(fast - ref).max() <= 1e-9 * scale


@pytest.mark.parametrize("phase", PHASES)
def test_forward_dynamics_fast_equals_reference(model, phase):
    rng = np.random.default_rng(3)
    for q, qd in random_states(10, 3):
        tau = np.array([0.0, 0.0, 0.0, *rng.normal(0.0, 2e5, 2)])
        fast = model.forward_dynamics(q, qd, tau, phase)
        ref = model.forward_dynamics(q, qd, tau, phase, reference=True)
        assert fast[0] == 0.0
        assert np.abs(fast - ref).max() <= 1e-9 * max(1.0, np.abs(ref).max())


@pytest.mark.parametrize("phase", PHASES)
def test_coriolis_consistent_with_mass_matrix(model, phase):
    """C(q, q̇) = Ṁ q̇ − ½ ∂(q̇ᵀ M q̇)/∂q, with M differentiated numerically."""
    eps = 1e-6
    for q, qd in random_states(10, 4):
        Mdot = (model.mass_matrix(q + eps * qd, phase) - model.mass_matrix(q - eps * qd, phase)) / (
            2 * eps
        )
        grad = np.empty(5)
        for i in range(5):
            dq = np.zeros(5)
            dq[i] = eps
            grad[i] = (
                qd @ model.mass_matrix(q + dq, phase) @ qd
                - qd @ model.mass_matrix(q - dq, phase) @ qd
            ) / (2 * eps)
        expected = Mdot @ qd - 0.5 * grad
        C = model.coriolis(q, qd, phase)
        assert np.allclose(C, expected, rtol=1e-6, atol=1e-5 * np.abs(expected).max())
        # the skew-symmetry of Ṁ − 2C seen through the power balance: q̇ᵀ(½Ṁq̇ − C) = 0
        assert abs(qd @ (0.5 * Mdot @ qd - C)) <= 1e-6 * np.abs(Mdot @ qd).max()


@pytest.mark.parametrize("phase", PHASES)
def test_gravity_is_gradient_of_potential(model, phase):
    eps = 1e-6
    g = model.params.gravity
    for q, _ in random_states(10, 5):

        def vg(qq):
            pos, _, _ = model.bodies(qq, np.zeros(5), np.zeros(5), phase)
            return g * model.masses @ pos[:, 1]

        grad = np.array(
            [
                (vg(q + eps * np.eye(5)[i]) - vg(q - eps * np.eye(5)[i])) / (2 * eps)
                for i in range(5)
            ]
        )
        assert np.allclose(model.gravity(q, phase), grad, rtol=1e-7, atol=1e-3)


@pytest.mark.parametrize("phase", PHASES)
def test_suspension_forces_from_spring_potential_and_rayleigh(phase):
    """τ_susp = ∂V_sp/∂q + ∂R/∂q̇ with exact edge heights, both edges compressed.

    Rear and front differ in stiffness and damping, so that each edge's pair is its own.
    """
    model = LogLoaderModel(k_rear=3e6, k_front=4e6, b_rear=1e5, b_front=2e5)
    s = model.params.suspension
    eps = 1e-7
    rng = np.random.default_rng(6)
    for _ in range(10):
        q = np.array([0.0, rng.uniform(0.44, 0.47), rng.uniform(-0.004, 0.004), 0.3, -1.0])
        qd = np.array([0.0, *rng.normal(0, 0.01, 2), 0.1, -0.1])

        def v_sp(qq):
            yr, yf = model.edge_heights(qq, phase)
            return (
                0.5 * s.k_rear * (yr - s.natural_length) ** 2
                + 0.5 * s.k_front * (yf - s.natural_length) ** 2
            )

        def rayleigh(qqd, q=q):
            # edge vertical speeds by differentiating the exact heights along q̇
            yr1, yf1 = model.edge_heights(q + eps * qqd, phase)
            yr0, yf0 = model.edge_heights(q - eps * qqd, phase)
            return (
                0.5 * s.b_rear * ((yr1 - yr0) / (2 * eps)) ** 2
                + 0.5 * s.b_front * ((yf1 - yf0) / (2 * eps)) ** 2
            )

        h = 1e-6
        dv = np.array([(v_sp(q + h * e) - v_sp(q - h * e)) / (2 * h) for e in np.eye(5)])
        dr = np.array([(rayleigh(qd + h * e) - rayleigh(qd - h * e)) / (2 * h) for e in np.eye(5)])
        assert np.allclose(model.suspension_forces(q, qd, phase), dv + dr, rtol=1e-4, atol=1.0)


def test_unilateral_springs_never_pull(model):
    s = model.params.suspension
    # both edges above x0: no force at all, whatever the velocity
    q = np.array([0.0, s.natural_length + 0.01, 0.0, 0.3, -1.0])
    assert np.all(model.suspension_forces(q, np.array([0, -1.0, 0, 0, 0]), 1) == 0.0)
    # compressed edge moving up fast: the damper would pull, the force is clipped at zero
    q = np.array([0.0, s.natural_length - 0.001, 0.0, 0.3, -1.0])
    fr, ff = model.edge_forces(q, np.array([0.0, 1.0, 0.0, 0.0, 0.0]), 1)
    assert fr == 0.0 and ff == 0.0
    fr, _ = model.edge_forces(q, np.zeros(5), 1)
    assert fr == pytest.approx(s.k_rear * 0.001)


def test_reading_of_the_tables(model):
    """docs/conventions.md: A is 4 m behind and 1.5 m below the boom pivot, B 1 m ahead."""
    q = np.array([0.0, 0.5, 0.0, 0.0, 0.0])
    pos, _, _ = model.bodies(q, np.zeros(5), np.zeros(5), 1)
    edges = model.edges(q, 1)
    pivot = np.array([4.0, 0.5 + 1.5])  # boom pivot above the edge line
    assert np.allclose(edges[0], pivot + np.array([-4.0, -1.5]))
    assert np.allclose(edges[1], pivot + np.array([1.0, -1.5]))
    assert np.allclose(pos[0], pivot + np.array([-2.0, -0.6]))  # base mass centre
    # boom: (-2.9, 0.2) in the tip frame
    assert np.allclose(pos[1], pivot + np.array([5.2 - 2.9, 0.2]))
    assert np.allclose(pos[3], pivot + np.array([7.0, 0.0]))  # payload at the stick tip
    # phase 2 describes the same machine from the front edge
    q2 = np.array([5.0, 0.5, 0.0, 0.0, 0.0])
    assert np.allclose(model.bodies(q2, np.zeros(5), np.zeros(5), 2)[0], pos)
    # positive pitch is nose up: the front edge rises
    yr, yf = model.edge_heights(np.array([0.0, 0.5, 0.05, 0.0, 0.0]), 1)
    assert yf > yr


def test_the_packed_parameters_are_read_by_name():
    """``MP`` names every slot of ``MachineParams.to_array`` once, with the field it holds."""
    from tipover_core.params import MP, load_params

    params = load_params()
    mp = params.to_array()
    assert sorted(int(k) for k in MP) == list(range(mp.size))
    kin, s = params.kinematics, params.suspension
    assert (mp[MP.m3], mp[MP.i3], mp[MP.c3x], mp[MP.c3y]) == (
        params.base.mass,
        params.base.inertia,
        *params.base.com,
    )
    assert (mp[MP.m4], mp[MP.i4], mp[MP.c4x], mp[MP.c4y]) == (
        params.boom.mass,
        params.boom.inertia,
        *params.boom.com,
    )
    assert (mp[MP.m5], mp[MP.i5], mp[MP.c5x], mp[MP.c5y]) == (
        params.stick.mass,
        params.stick.inertia,
        *params.stick.com,
    )
    assert (mp[MP.ar], mp[MP.af], mp[MP.d3], mp[MP.a4], mp[MP.a5]) == (
        kin.rear_offset,
        kin.front_offset,
        kin.pivot_height,
        kin.boom_length,
        kin.stick_length,
    )
    assert (mp[MP.k1], mp[MP.k2], mp[MP.b1], mp[MP.b2], mp[MP.x0]) == (
        s.k_rear,
        s.k_front,
        s.b_rear,
        s.b_front,
        s.natural_length,
    )
    assert (mp[MP.mpay], mp[MP.g], mp[MP.e]) == (
        params.payload_mass,
        params.gravity,
        params.restitution,
    )


def test_bad_input_raises_clear_errors(model):
    from tipover_core.errors import StateError

    with pytest.raises(StateError, match="shape"):
        model.mass_matrix(np.zeros(4), 1)
    with pytest.raises(StateError, match="finite"):
        model.gravity(np.array([0, np.nan, 0, 0, 0]), 1)
    with pytest.raises(StateError, match="phase"):
        model.gravity(np.zeros(5), 3)
