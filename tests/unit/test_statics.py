"""Static equilibrium and the quasi-static tipping load against hand force balances."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from tipover_core.errors import StateError
from tipover_core.model import LogLoaderModel


def hand_com(pitch: float, q4: float, q5: float, payload: float, y_rear: float):
    """Mass centre and front-edge x by hand from Tables I–II (docs/conventions.md).

    The rear edge A is at (0, y_rear) and the base pitched by ``pitch`` (nose up positive).
    """

    def rot(a, v):
        return np.array(
            [math.cos(a) * v[0] - math.sin(a) * v[1], math.sin(a) * v[0] + math.cos(a) * v[1]]
        )

    A = np.array([0.0, y_rear])
    pivot = A + rot(pitch, (4.0, 1.5))
    base = pivot + rot(pitch, (-2.0, -0.6))
    t4 = pitch + q4
    tip4 = pivot + rot(t4, (5.2, 0.0))
    boom = tip4 + rot(t4, (-2.9, 0.2))
    t5 = t4 + q5
    tip5 = tip4 + rot(t5, (1.8, 0.0))
    stick = tip5 + rot(t5, (-0.9, 0.1))
    masses = np.array([12000.0, 1830.0, 688.0, payload])
    pts = np.array([base, boom, stick, tip5])
    com = masses @ pts / masses.sum()
    front_x = A[0] + 5.0 * math.cos(pitch)
    return com, front_x, masses.sum()


@pytest.mark.parametrize(
    "q4,q5", [(0.9, -2.2), (0.6, -1.8), (0.3, -1.0), (0.0, -0.6), (-0.4, -0.5)]
)
def test_static_equilibrium_matches_hand_balance(q4, q5):
    model = LogLoaderModel()
    s = model.params.suspension
    g = model.params.gravity
    q = model.static_equilibrium(q4, q5)
    yr, yf = model.edge_heights(q, 1)
    fr, ff = model.edge_forces(q, np.zeros(5), 1)
    # hand balance: weight on the two vertical springs, moments about the rear edge
    com, front_x, mass = hand_com(q[2], q4, q5, 5000.0, yr)
    weight = mass * g
    ff_hand = weight * (com[0] - 0.0) / (front_x - 0.0)
    fr_hand = weight - ff_hand
    assert ff == pytest.approx(ff_hand, rel=1e-3)
    assert fr == pytest.approx(fr_hand, rel=1e-3)
    # deflections from Hooke's law, to 0.1 %
    assert s.natural_length - yf == pytest.approx(ff_hand / s.k_front, rel=1e-3)
    assert s.natural_length - yr == pytest.approx(fr_hand / s.k_rear, rel=1e-3)
    # and the pitch is what the two deflections make
    assert math.sin(q[2]) == pytest.approx((yf - yr) / 5.0, rel=1e-9)


def test_static_deflection_is_about_four_centimetres():
    """The paper chose k for 'a static deflection of approximately 4 cm'."""
    model = LogLoaderModel()
    q = model.static_equilibrium(0.6, -1.8)
    yr, yf = model.edge_heights(q, 1)
    mean_deflection = model.params.suspension.natural_length - 0.5 * (yr + yf)
    assert 0.02 < mean_deflection < 0.05


def test_quasi_static_tipping_load_matches_hand_moment_balance():
    """The payload at which the rear edge unloads equals the hand moment balance about B."""
    q4, q5 = 0.1, -0.4
    x0 = 0.5
    k2 = 3.5e6
    g = 9.81

    def rear_force(payload):
        model = LogLoaderModel(payload_mass=payload)
        try:
            q = model.static_equilibrium(q4, q5)
        except StateError:
            return -1.0  # no rest pose with the rear edge down
        return model.edge_forces(q, np.zeros(5), 1)[0]

    lo, hi = 3000.0, 12000.0  # the rear edge carries load at lo and cannot at hi
    assert rear_force(lo) > 0.0 > rear_force(hi)
    while hi - lo > 1e-3:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if rear_force(mid) > 0.0 else (lo, mid)
    m_model = 0.5 * (lo + hi)

    def hand_residual(payload):
        # at the limit all weight is on the front spring and the rear edge sits at x0
        mass = 12000.0 + 1830.0 + 688.0 + payload
        y_front = x0 - mass * g / k2
        pitch = math.asin((y_front - x0) / 5.0)
        com, front_x, _ = hand_com(pitch, q4, q5, payload, x0)
        return com[0] - front_x  # mass centre over the front edge

    m_hand = brentq(hand_residual, 3000.0, 12000.0, xtol=1e-3)
    assert m_model == pytest.approx(m_hand, rel=1e-4)
    # beyond it the rear edge would have to pull: no rest pose on both edges exists
    assert rear_force(m_hand * 0.98) > 0.0
