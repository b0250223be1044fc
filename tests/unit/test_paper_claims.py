"""The paper's qualitative claims, checked on our numbers (the pick-and-place scenario).

Measured with the bundled scenario (valve-driven, RK4 at 1 ms): peak forward rotation
k = 1.75e6 / 3.5e6 / 7e6 / 14e6 N/m: 39.6° / 9.3° / 6.1° / 4.8°; B = 0.75e5 / 1.5e5 / 3e5 /
6e5 N·s/m: 9.40° / 9.32° / 9.21° / 8.91°; rigid contact: 3.3°. With the prescribed joint
motion instead of valves the damping trend reverses slightly (10.29° / 10.38° / 10.44° for
B = 0.75e5 / 1.5e5 / 3e5), so that claim is asserted for the valve-driven task only.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from tipover_core.scenarios import load_scenario


@pytest.fixture(scope="module")
def scenario():
    return load_scenario("pick_and_place")


def peak_rotation(result) -> float:
    """Largest forward rotation of the base [rad] (forward tipping is q3 < 0)."""
    return float(-result.pitch.min())


def test_the_machine_tips_forward_and_recovers(scenario):
    res = scenario.run()
    assert 5.0 < res.liftoff_time() < res.t[np.argmin(res.pitch)]
    assert np.radians(8.0) < peak_rotation(res) < np.radians(12.0)
    assert not res.fell
    assert res.phase[-1] == 1  # back on both edges
    assert abs(res.pitch[-1]) < np.radians(1.0)


def test_softer_suspension_is_less_stable(scenario):
    ks = (1.75e6, 3.5e6, 7e6, 14e6)
    peaks = [peak_rotation(scenario.run(scenario.model(k_rear=k, k_front=k))) for k in ks]
    assert all(a > b for a, b in itertools.pairwise(peaks)), np.degrees(peaks)


def test_less_damping_is_less_stable(scenario):
    bs = (0.75e5, 1.5e5, 3e5, 6e5)
    peaks = [peak_rotation(scenario.run(scenario.model(b_rear=b, b_front=b))) for b in bs]
    assert all(a > b for a, b in itertools.pairwise(peaks)), np.degrees(peaks)


def test_stiffness_matters_more_than_damping(scenario):
    """Halving and doubling each around the paper's values."""
    s = scenario.model().params.suspension

    def peak(**kw):
        return peak_rotation(scenario.run(scenario.model(**kw)))

    k_effect = peak(k_rear=s.k_rear / 2, k_front=s.k_front / 2) - peak(
        k_rear=s.k_rear * 2, k_front=s.k_front * 2
    )
    b_effect = peak(b_rear=s.b_rear / 2, b_front=s.b_front / 2) - peak(
        b_rear=s.b_rear * 2, b_front=s.b_front * 2
    )
    assert k_effect > 10.0 * abs(b_effect)


def test_rigid_contact_overestimates_stability(scenario):
    compliant = scenario.run()
    rigid = scenario.run(contact="rigid")
    assert peak_rotation(rigid) < 0.5 * peak_rotation(compliant)
    # the rigid base does not move at all until an edge unloads
    grounded = rigid.phase == 0
    assert np.all(rigid.pitch[grounded] == 0.0)


def test_slight_pitch_when_the_implement_starts_moving(scenario):
    """The base pitches slightly when the implement starts moving.

    'At t ≈ 5 s, at which the implement starts moving, the base experiences a slight pitch
    motion ... due to the coupled dynamics.'
    """
    res = scenario.run()
    before = (res.t > 4.0) & (res.t < 5.0)
    after = (res.t > 5.0) & (res.t < 6.0)
    rate_before = np.abs(res.qd[before, 2]).max()
    rate_after = np.abs(res.qd[after, 2]).max()
    assert rate_before < 1e-6  # settled
    assert rate_after > 1e-3  # the base rocks as the arm accelerates...
    assert np.ptp(res.pitch[after]) < np.radians(1.0)  # ...slightly, before any lift-off
    assert np.all(res.phase[after] == 1)
