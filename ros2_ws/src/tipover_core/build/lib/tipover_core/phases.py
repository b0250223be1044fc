"""Switching the pivot edge: the phase maps of the compliant base and the rigid landing.

Compliant base (the paper's phases): when the rear edge rises above the springs' natural length
``x0`` the model switches from phase 1 (pivot A) to phase 2 (pivot B), and back when it
returns. Positions map exactly (the same physical configuration in the other chain). The new
pivot edge is then held horizontally by friction; its horizontal velocity is removed by an
impulse along ``q1`` alone. That impulse is the M-orthogonal projection onto ``q̇1 = 0``:
the other generalized momenta are unchanged and kinetic energy can only drop, by
``½ q̇1² / (M⁻¹)₁₁``.

Rigid contact (the authors' earlier model): a landing base edge receives a vertical impulse
that sets the base's pitch rate to ``-e`` times its value (restitution ``e``).
"""

from __future__ import annotations

import math

import numpy as np

from tipover_core._jit import njit
from tipover_core.params import MP
from tipover_core.planar import SOLVE_WORK, dynamics_terms, solve_spd

_AF = MP.af
_AR = MP.ar


@njit
def map_pivot(mp, q, qd, phase_from):
    """Rewrite ``(q, q̇)`` in place from ``phase_from``'s chain to the other phase's chain.

    Positions and the physical velocity field are unchanged; afterwards ``q̇[0]`` holds the
    new pivot's horizontal velocity (not yet removed). Returns the new phase.
    """
    l3 = mp[_AR] + mp[_AF]
    c3, s3 = math.cos(q[2]), math.sin(q[2])
    sign = 1.0 if phase_from == 1 else -1.0
    q[0] += sign * l3 * c3
    q[1] += sign * l3 * s3
    qd[0] += -sign * l3 * s3 * qd[2]
    qd[1] += sign * l3 * c3 * qd[2]
    return 2 if phase_from == 1 else 1


@njit
def lock_coordinate(mp, q, qd, phase, j, n0, restitution):
    """Apply the impulse along coordinate ``j`` that makes ``q̇[j] = -e q̇[j]`` (plastic e=0).

    Only coordinates ``n0..4`` are free (``n0 = 0`` for the compliant base so that the impulse
    acts along q1 alone; the rigid model passes its own free set). Returns the kinetic energy
    change [J] (≤ 0).
    """
    M = np.empty((5, 5))
    h = np.empty(5)
    dynamics_terms(mp, q, qd, phase, M, h)
    e = np.zeros(5)
    e[j] = 1.0
    x = np.zeros(5)
    solve_spd(M, e, n0, 5, x, np.empty(SOLVE_WORK))
    ke0 = 0.0
    for a in range(n0, 5):
        for b in range(n0, 5):
            ke0 += 0.5 * M[a, b] * qd[a] * qd[b]
    scale = (1.0 + restitution) * qd[j] / x[j]
    for a in range(n0, 5):
        qd[a] -= x[a] * scale
    ke1 = 0.0
    for a in range(n0, 5):
        for b in range(n0, 5):
            ke1 += 0.5 * M[a, b] * qd[a] * qd[b]
    return ke1 - ke0


@njit
def switch_phase(mp, q, qd, phase_from):
    """Switch the pivot edge in place; returns ``(new_phase, ΔKE [J])``."""
    phase = map_pivot(mp, q, qd, phase_from)
    dke = lock_coordinate(mp, q, qd, phase, 0, 0, 0.0)
    qd[0] = 0.0  # exact zero instead of round-off
    return phase, dke


def rear_edge_height(mp: np.ndarray, q: np.ndarray, phase: int) -> float:
    """Height of the rear edge A above the ground [m]."""
    if phase == 1:
        return float(q[1])
    return float(q[1] - (mp[_AR] + mp[_AF]) * math.sin(q[2]))
