"""Machine state from what a real machine measures: arm joints and a base IMU.

Sensors give the arm (q4, q5, q̇4, q̇5, joint efforts) and the base pitch and pitch rate. The
heave (the pivot edge's spring length q2) is not measured; it is taken from the vertical force
balance of the springs, which holds to the order of the heave acceleration (small: the heave
mode is stiff and damped). That balance also decides which edges are down: if carrying the
weight with both edges down would need the rear spring to pull, the rear edge is off the
ground and the base rotates over the front edge (phase 2); if it would need the front spring
to pull, the front edge is off the ground (a backward tip, still phase 1) and the rear spring
alone carries the weight.

The functions take the packed parameter array (``LogLoaderModel.mp`` or a variant of it with
another payload or suspension), so the monitor can evaluate parameter hypotheses cheaply.
"""

from __future__ import annotations

import math

import numpy as np

from tipover_core._jit import njit
from tipover_core.errors import StateError
from tipover_core.hydraulics import holding_pressures
from tipover_core.params import MP
from tipover_core.planar import dynamics_terms

EDGES_DOWN, REAR_UP, FRONT_UP = 0, 1, 2
"""What the springs' static balance says of the edges (:func:`lifted_edge`)."""

_K1, _K2, _AR, _AF = MP.k1, MP.k2, MP.ar, MP.af


@njit
def lifted_edge(mp, sin_pitch, weight):
    """Which edge the springs' static balance lifts: ``EDGES_DOWN``, ``REAR_UP`` or ``FRONT_UP``.

    An edge is up when carrying ``weight`` [N] with both edges down would need its spring to
    pull at a base pitch of ``asin(sin_pitch)`` (nose up): the other spring then carries it
    alone. The payload estimate (:mod:`tipover_core.payload`) applies the same rule with its
    estimated payload.
    """
    l3 = mp[_AR] + mp[_AF]
    if -mp[_K2] * l3 * sin_pitch > weight:
        return REAR_UP
    if mp[_K1] * l3 * sin_pitch > weight:
        return FRONT_UP
    return EDGES_DOWN


def estimate_base(
    mp: np.ndarray, q4: float, q5: float, qd4: float, qd5: float, pitch: float,
    pitch_rate: float,
) -> tuple[np.ndarray, np.ndarray, int]:  # fmt: skip
    """Full ``(q, q̇, phase)`` from the arm joints and the base pitch (q3, nose up) [SI].

    ``q1`` is set to 0 (the pivot's horizontal position does not enter the dynamics).
    """
    k1, k2, x0 = mp[MP.k1], mp[MP.k2], mp[MP.x0]
    l3 = mp[MP.ar] + mp[MP.af]
    weight = (mp[MP.m3] + mp[MP.m4] + mp[MP.m5] + mp[MP.mpay]) * mp[MP.g]
    s3, c3 = math.sin(pitch), math.cos(pitch)
    lifted = lifted_edge(mp, s3, weight)
    if lifted != EDGES_DOWN:
        # the other edge's spring alone carries the weight; the rear edge up is phase 2
        k = k2 if lifted == REAR_UP else k1
        q = np.array([0.0, x0 - weight / k, pitch, q4, q5])
        qd = np.array([0.0, 0.0, pitch_rate, qd4, qd5])
        return q, qd, 2 if lifted == REAR_UP else 1
    # both edges down: k1 (x0 - q2) + k2 (x0 - q2 - l3 sin q3) = W
    q2 = (k1 * x0 + k2 * (x0 - l3 * s3) - weight) / (k1 + k2)
    qd2 = -k2 / (k1 + k2) * l3 * c3 * pitch_rate
    q = np.array([0.0, q2, pitch, q4, q5])
    qd = np.array([0.0, qd2, pitch_rate, qd4, qd5])
    return q, qd, 1


def gravity_torques(mp: np.ndarray, q: np.ndarray, phase: int) -> np.ndarray:
    """Joint torques (τ4, τ5) that hold the arm still against gravity at ``q`` [N·m]."""
    M, h = np.empty((5, 5)), np.empty(5)
    dynamics_terms(mp, q, np.zeros(5), phase, M, h)
    return h[3:].copy()


def estimate_hydraulics(
    mp: np.ndarray, hp: np.ndarray, q: np.ndarray, phase: int,
    effort: tuple[float, float] | None, spool: tuple[float, float], back_pressure: float,
) -> np.ndarray:  # fmt: skip
    """Hydraulic state (NH,) that delivers the measured joint efforts [N·m].

    Without the efforts, it delivers the torques that hold the arm against gravity; in both
    cases the spools are at ``spool``.

    The chambers are set as for holding still; while the arm moves the real pressures differ
    by the metering losses, which the rollout settles within a few steps. An effort beyond
    the reliefs (a transient, an end stop, a bad sensor) cannot be held statically: then the
    gravity torques are used, and at an end stop, where even those are not held by oil
    alone, both chambers sit at ``back_pressure`` [Pa] and the cushion carries the load.
    """
    g = gravity_torques(mp, q, phase)
    measured = effort is not None and all(math.isfinite(e) for e in effort)
    h = np.array([0.0, back_pressure, back_pressure, 0.0, back_pressure, back_pressure])
    candidates = ([np.asarray(effort, dtype=float)] if measured else []) + [g, np.zeros(2)]
    for tau in candidates:
        try:
            h = holding_pressures(hp, q[3], q[4], tau[0], tau[1])
            break
        except StateError:
            continue
    h[0], h[3] = spool
    return h
