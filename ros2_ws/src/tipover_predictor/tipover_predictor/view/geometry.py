"""The operator view's side view of the machine: points to draw, from the model's kinematics.

All points are in the core frame ``W`` (:mod:`tipover_core.frames`): x forward along the
ground, y up, metres, origin below the rear edge A (the ground line is y = 0). Pitch arguments
are REP-103 (positive nose down) as the messages carry them; the core's ``q3`` is ``-pitch``.

The current machine is placed with the rear edge A at ``x = 0`` on its spring of length
``rear_edge_height``. The *ghost* is the base at the predicted peak pitch, rotated about the
edge it would tip over (the front edge B for a nose-down peak, the rear edge A otherwise) with
the arm held in its pose: where the machine is predicted to go, not a second machine.
"""

from __future__ import annotations

import math

import numpy as np

from tipover_core.capacity import link_points
from tipover_core.frames import PHASE_FRONT, PHASE_REAR
from tipover_core.model import LogLoaderModel


def _drawing(model: LogLoaderModel, q: np.ndarray, phase: int) -> dict[str, list[list[float]]]:
    """Base outline and arm polyline of the pose ``(q, phase)`` [m, W]."""
    points = link_points(model, q, phase)  # rear edge A, front edge B, boom foot, boom tip, grapple
    d3 = model.params.kinematics.pivot_height
    up = d3 * np.array([-math.sin(q[2]), math.cos(q[2])])  # the base's y axis, pin height long
    rear, front = points[0], points[1]
    return {
        "base": [rear.tolist(), front.tolist(), (front + up).tolist(), (rear + up).tolist()],
        "arm": points[2:].tolist(),
    }


def side_view(
    model: LogLoaderModel,
    pitch: float,
    rear_edge_height: float,
    q4: float,
    q5: float,
    peak_pitch: float | None = None,
) -> dict[str, object]:
    """What the side view draws for one state.

    Args:
        model: the machine (link lengths, edge offsets).
        pitch: base pitch, REP-103 (positive nose down) [rad].
        rear_edge_height: height of the rear edge A above the ground [m].
        q4: boom angle relative to the base [rad].
        q5: stick angle relative to the boom [rad].
        peak_pitch: predicted peak pitch, REP-103 [rad]; ``None`` (or not finite): no ghost.

    Returns:
        ``{"base": 4 corners, "arm": [boom foot, boom tip, grapple], "grapple": [x, y],
        "ghost": {"base", "arm"} or None}``, every point ``[x, y]`` [m, W].
    """
    q = np.array([0.0, rear_edge_height, -pitch, q4, q5])
    now = _drawing(model, q, PHASE_REAR)
    ghost = None
    if peak_pitch is not None and math.isfinite(peak_pitch):
        # Pivot on the edge the peak tips over; that edge stays where it is now.
        phase = PHASE_FRONT if peak_pitch > 0.0 else PHASE_REAR
        pivot = now["base"][1] if phase == PHASE_FRONT else now["base"][0]
        ghost = _drawing(model, np.array([pivot[0], pivot[1], -peak_pitch, q4, q5]), phase)
    return {**now, "grapple": now["arm"][-1], "ghost": ghost}


def machine_description(model: LogLoaderModel) -> dict[str, float]:
    """The model's lengths the page scales its drawing by [m] (Table I, spring length)."""
    kin = model.params.kinematics
    return {
        "rear_offset": kin.rear_offset,
        "front_offset": kin.front_offset,
        "pivot_height": kin.pivot_height,
        "boom_length": kin.boom_length,
        "stick_length": kin.stick_length,
        "natural_length": model.params.suspension.natural_length,
    }
