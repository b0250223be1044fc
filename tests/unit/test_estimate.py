"""The machine state from what a real machine measures (tipover_core.estimate).

The estimate takes the heave and the contact phase from the springs' static balance; along
simulated runs it is checked against the simulator's own state, which has the full dynamics.
"""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest

from tipover_core.estimate import estimate_base, estimate_hydraulics, gravity_torques
from tipover_core.hydraulics import joint_torques
from tipover_core.scenarios import load_scenario


@cache
def _along(name: str) -> tuple[np.ndarray, ...]:
    """Estimated against simulated base states along a scenario, until a fall (|q3| > 0.3).

    Rows of ``(estimated phase, simulated phase, estimated q2 - simulated q2 [m], estimated
    q̇2, simulated q̇2 [m/s], rear and front edge height above x0 [m])``.
    """
    sc = load_scenario(name)
    model = sc.model()
    res = sc.run(model)
    x0 = model.params.suspension.natural_length
    rows = []
    for i in range(res.t.size):
        if abs(res.q[i, 2]) > 0.3:
            break
        q, qd, phase = estimate_base(model.mp, *res.q[i, 3:], *res.qd[i, 3:], res.q[i, 2],
                                     res.qd[i, 2])  # fmt: skip
        rows.append((phase, res.phase[i], q[1] - res.q[i, 1], qd[1], res.qd[i, 1],
                     *(res.edge_heights[i] - x0)))  # fmt: skip
    return tuple(np.array(rows).T)


@pytest.mark.parametrize("name", ["pick_and_place", "backward_tip", "safe_pick_and_place"])
def test_base_estimate_follows_the_simulated_base(name):
    """Phase and heave within the static balance's accuracy.

    The forward tip lifts the rear edge (phase 2), the backward tip the front edge; the quasi-
    static heave misses the spring dynamics (a landing's bounce), so q2 is within 2 cm, 1.5 cm
    at the 99th percentile, and the heave rate has the right sign while both edges are down
    (its size is off by 30–60 % in the median: it is not used beyond the rollout's start,
    which the stiff, damped heave mode forgets within a few tens of milliseconds).
    """
    est_phase, sim_phase, dq2, est_qd2, sim_qd2, rear, front = _along(name)
    assert np.mean(est_phase == sim_phase) >= 0.995
    same = est_phase == sim_phase
    assert np.abs(dq2[same]).max() <= 0.025
    assert np.percentile(np.abs(dq2[same]), 99) <= 0.015
    down = (np.maximum(rear, front) < 0.0) & (np.abs(sim_qd2) > 0.01)
    assert down.sum() >= 100
    assert np.mean(np.sign(est_qd2[down]) == np.sign(sim_qd2[down])) >= 0.9


def test_front_edge_up_the_rear_spring_carries_the_weight():
    """Tipping backward over the rear edge: the heave is the rear spring's alone."""
    est_phase, _, dq2, _, _, _, front = _along("backward_tip")
    up = front > 0.1
    assert up.sum() >= 50
    assert np.all(est_phase[up] == 1)
    assert np.abs(dq2[up]).max() <= 0.005


def test_hydraulic_estimate_delivers_the_measured_efforts():
    """The chambers are set to give the efforts; without them, the torques that hold the arm."""
    sc = load_scenario("pick_and_place")
    model = sc.model()
    q = model.static_equilibrium(0.3, -1.2)
    g = gravity_torques(model.mp, q, 1)
    np.testing.assert_allclose(g, model.gravity(q, 1)[3:], rtol=1e-12)
    for effort in (None, (1.3 * g[0], 0.7 * g[1])):
        h = estimate_hydraulics(model.mp, model.hp, q, 1, effort, (0.2, -0.3), 1e6)
        assert (h[0], h[3]) == (0.2, -0.3)
        want = g if effort is None else effort
        np.testing.assert_allclose(joint_torques(model.hp, h, q[3], q[4], 0.0, 0.0), want,
                                   rtol=1e-9)  # fmt: skip
