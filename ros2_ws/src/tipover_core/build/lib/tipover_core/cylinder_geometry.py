"""Cylinder-to-joint geometry: pin positions -> cylinder length and moment arm.

A cylinder joins a *base pin*, fixed in the link that carries the joint, to a *rod pin*, fixed in
the link that the joint turns. Both pins are given relative to the joint axis:

* the base pin in the carrying link's axes (boom cylinder: the base frame {x3 y3}, origin at the
  boom pivot; stick cylinder: the boom's axes {x4 y4}, origin at the boom–stick joint, i.e. the
  boom's tip frame, where Table II also gives the boom's mass centre);
* the rod pin in the turning link's axes, origin at the same joint (boom: along/perpendicular to
  the boom from its pivot; stick: along/perpendicular to the stick from the boom–stick joint, the
  rear extension at negative x).

At joint angle ``q = 0`` the two sets of axes coincide, so with ``ρ_b = |base pin|``,
``ρ_r = |rod pin|`` and ``θ(q) = q + θ0`` the angle at the joint from the base pin to the rod pin
(counter-clockwise, seen from +z as in :mod:`tipover_core.frames`), the law of cosines gives::

    L(q)² = ρ_b² + ρ_r² − 2 ρ_b ρ_r cos θ(q)
    dL/dq = ρ_b ρ_r sin θ(q) / L(q)

``dL/dq`` is the signed moment arm (the distance from the joint axis to the cylinder's line): by
virtual work a cylinder force ``F`` (positive pushing the pins apart) gives the joint torque
``τ = F · dL/dq``.
"""

from __future__ import annotations

import math

from tipover_core._jit import njit


def cosine_law_constants(
    base_pin: tuple[float, float], rod_pin: tuple[float, float]
) -> tuple[float, float, float]:
    """Constants of the law of cosines for one cylinder.

    Args:
        base_pin: base pin (x, y) relative to the joint, carrying link's axes [m].
        rod_pin: rod pin (x, y) relative to the joint, turning link's axes [m].

    Returns:
        ``(ρ_b² + ρ_r²  [m²], 2 ρ_b ρ_r  [m²], θ0  [rad])``.
    """
    rho_b = math.hypot(base_pin[0], base_pin[1])
    rho_r = math.hypot(rod_pin[0], rod_pin[1])
    theta0 = math.atan2(rod_pin[1], rod_pin[0]) - math.atan2(base_pin[1], base_pin[0])
    return rho_b * rho_b + rho_r * rho_r, 2.0 * rho_b * rho_r, theta0


@njit
def length_and_arm(sum_sq: float, two_prod: float, theta0: float, q: float) -> tuple[float, float]:
    """Pin-to-pin length and moment arm of a cylinder.

    Args:
        sum_sq: ``ρ_b² + ρ_r²`` [m²] (see :func:`cosine_law_constants`).
        two_prod: ``2 ρ_b ρ_r`` [m²].
        theta0: angle from the base pin to the rod pin at ``q = 0`` [rad].
        q: joint angle [rad].

    Returns:
        ``(L [m], dL/dq [m/rad])``.
    """
    theta = q + theta0
    length = math.sqrt(sum_sq - two_prod * math.cos(theta))
    return length, 0.5 * two_prod * math.sin(theta) / length
