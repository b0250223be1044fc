"""Load chart of the planar machine: reach, arm poses, static tipping load and rated load.

Geometry (frames and signs: :mod:`tipover_core.frames`). The *grapple* is the stick tip, where
the payload hangs (origin of frame 5). Its **reach** and **height** are measured from the boom
foot pin (the origin of the base frame {x3 y3}, see docs/conventions.md) along the base's x
and y axes, i.e. horizontally and vertically when the base is level. The front edge B lies
``a_f`` (1.0 m) ahead of the boom foot, so a grapple at reach ``R`` overhangs the tipping edge
by ``R - a_f``.

Quasi-static tipping (no inertia): the machine tips forward over B when the total mass centre
passes vertically over B. The **static tipping load** of an arm pose is the payload at the
grapple that puts it there:

* ``contact="rigid"``: the base stands level on rigid ground (a crane's load chart);
* ``contact="compliant"``: the base sits on the edge springs as at the limit of phase 1: the
  rear edge A carries nothing (its spring at natural length x0) and the front spring carries
  the whole weight, so the base is pitched nose down by ``asin(W / (k_f l3))``. The springs
  move the load forward and lower the tipping load slightly.

The **rated load** follows ISO 10567 (earth-moving machinery, lift capacity of hydraulic
excavators): 75 % of the static tipping load.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from scipy.optimize import brentq

from tipover_core.errors import StateError
from tipover_core.model import LogLoaderModel
from tipover_core.params import MachineParams

RATED_FRACTION = 0.75
"""Rated lift capacity as a fraction of the static tipping load (ISO 10567)."""

_PAYLOAD = 3  # index of the payload in LogLoaderModel.bodies / masses


def pose_at_reach(params: MachineParams, reach: float, height: float) -> tuple[float, float]:
    """Arm angles that put the grapple at ``(reach, height)`` from the boom foot.

    Inverse kinematics of the two-link arm with the stick folded down (``q5 <= 0``), the
    posture of the paper's task.

    Args:
        params: the machine (boom and stick lengths).
        reach: horizontal distance of the grapple ahead of the boom foot, base level [m].
        height: height of the grapple above the boom foot, base level [m].

    Returns:
        ``(q4, q5)`` [rad].

    Raises:
        StateError: the point is outside the arm's workspace.
    """
    a4, a5 = params.kinematics.boom_length, params.kinematics.stick_length
    r2 = reach * reach + height * height
    c5 = (r2 - a4 * a4 - a5 * a5) / (2.0 * a4 * a5)
    if not (math.isfinite(c5) and -1.0 <= c5 <= 1.0):
        raise StateError(
            "grapple position",
            f"a distance from the boom foot in [{abs(a4 - a5):.3f}, {a4 + a5:.3f}] m",
            math.sqrt(r2),
        )
    q5 = -math.acos(c5)
    q4 = math.atan2(height, reach) - math.atan2(a5 * math.sin(q5), a4 + a5 * math.cos(q5))
    return q4, q5


def reach_of_pose(params: MachineParams, q4: float, q5: float) -> tuple[float, float]:
    """Grapple ``(reach, height)`` from the boom foot for the arm pose ``(q4, q5)`` [m]."""
    a4, a5 = params.kinematics.boom_length, params.kinematics.stick_length
    return (
        a4 * math.cos(q4) + a5 * math.cos(q4 + q5),
        a4 * math.sin(q4) + a5 * math.sin(q4 + q5),
    )


def link_points(model: LogLoaderModel, q: np.ndarray, phase: int) -> np.ndarray:
    """Points of the machine in W for drawing it [m], shape (5, 2).

    Rows: rear edge A, front edge B, boom foot pin, boom tip (stick pin), grapple.
    """
    kin = model.params.kinematics
    edges = model.edges(q, phase)
    c3, s3 = math.cos(q[2]), math.sin(q[2])
    foot = edges[0] + np.array(
        [c3 * kin.rear_offset - s3 * kin.pivot_height, s3 * kin.rear_offset + c3 * kin.pivot_height]
    )
    t4, t5 = q[2] + q[3], q[2] + q[3] + q[4]
    boom_tip = foot + kin.boom_length * np.array([math.cos(t4), math.sin(t4)])
    grapple = boom_tip + kin.stick_length * np.array([math.cos(t5), math.sin(t5)])
    return np.vstack([edges, foot, boom_tip, grapple])


def tip_angle(model: LogLoaderModel, q: np.ndarray, phase: int) -> float:
    """Further forward rotation about the front edge B that puts the mass centre over B [rad].

    The arm is held in its pose and the base turns rigidly about B; positive when stable, zero
    at the static point of no return, negative beyond it.
    """
    c = model.com(q, phase)
    b = model.edges(q, phase)[1]
    return -math.atan2(c[0] - b[0], c[1] - b[1])


def _limit_state(
    model: LogLoaderModel, q4: float, q5: float, payload: float, contact: str
) -> np.ndarray:
    """Q (phase-1 chain) of the base on the verge of tipping with ``payload`` at the grapple."""
    s = model.params.suspension
    if contact == "rigid":
        return np.array([0.0, s.natural_length, 0.0, q4, q5])
    weight = (model.params.total_mass - model.params.payload_mass + payload) * model.params.gravity
    sin_pitch = -weight / (s.k_front * model.params.kinematics.edge_distance)
    if sin_pitch < -1.0:
        raise StateError("front spring", "a static deflection shorter than the base", weight)
    return np.array([0.0, s.natural_length, math.asin(sin_pitch), q4, q5])


def _moment_about_front(
    model: LogLoaderModel, q4: float, q5: float, payload: float, contact: str
) -> float:
    """Weight moment about B that tips the machine forward, at the limit state [N·m]."""
    q = _limit_state(model, q4, q5, payload, contact)
    pos = model.bodies(q, np.zeros(5), np.zeros(5), 1)[0]
    masses = model.masses.copy()
    masses[_PAYLOAD] = payload
    x_b = model.edges(q, 1)[1, 0]
    return float(model.params.gravity * masses @ (pos[:, 0] - x_b))


def static_tipping_load(
    model: LogLoaderModel,
    q4: float,
    q5: float,
    contact: Literal["compliant", "rigid"] = "compliant",
) -> float:
    """Payload at the grapple that tips the machine over the front edge at rest [kg].

    Args:
        model: the machine (its own payload is ignored).
        q4: boom angle [rad].
        q5: stick angle [rad].
        contact: ``"compliant"`` (base on the springs) or ``"rigid"`` (level base).

    Returns:
        The tipping load; ``inf`` if the grapple is not ahead of B (a payload never tips the
        machine forward), 0 if the empty machine already tips in this pose.

    Raises:
        StateError: unknown ``contact``, or no limit state (the front spring would deflect
            more than the base is long).
    """
    if contact not in ("compliant", "rigid"):
        raise StateError("contact", "'compliant' or 'rigid'", contact)

    def moment(payload: float) -> float:
        return _moment_about_front(model, q4, q5, payload, contact)

    if moment(0.0) >= 0.0:
        return 0.0
    q = _limit_state(model, q4, q5, 0.0, contact)
    if link_points(model, q, 1)[4, 0] <= model.edges(q, 1)[1, 0]:
        return math.inf
    hi = 1000.0
    while moment(hi) < 0.0:
        hi *= 2.0
    return float(brentq(moment, 0.0, hi, xtol=1e-6, rtol=1e-12))


def rated_load(
    model: LogLoaderModel,
    q4: float,
    q5: float,
    contact: Literal["compliant", "rigid"] = "compliant",
) -> float:
    """ISO 10567 rated lift capacity: 75 % of :func:`static_tipping_load` [kg]."""
    return RATED_FRACTION * static_tipping_load(model, q4, q5, contact)


__all__ = [
    "RATED_FRACTION",
    "link_points",
    "pose_at_reach",
    "rated_load",
    "reach_of_pose",
    "static_tipping_load",
    "tip_angle",
]
