"""Physical ranges of the monitor's inputs, derived once from the machine (no ROS).

Every field the monitor takes has a range outside which a sample is a sensor or transport
fault, not a state of this machine; :class:`~tipover_core.monitor_inputs.MonitorInputs`
rejects such a sample at the door (STALE with the reason), so it never reaches an estimator:

========================  ==========================================  ==========================
field                     range                                       reason
========================  ==========================================  ==========================
boom, stick angle q4 q5   piston within ``STROKE_SLACK`` of its stops  the cushion gives < 1 mm
boom, stick rate          ``±RATE_LIMIT``                              a turn a second
boom, stick effort τ4 τ5  ``±effort_limits(model)``                    reliefs × areas × arms
base pitch q3             ``±π/2``                                     the base on its side
base pitch rate           ``±RATE_LIMIT``                              as the joint rates
valve spool               ``[-1, 1]``                                  the command's full range
========================  ==========================================  ==========================

(The angle, rate and spool limits are in :mod:`tipover_core.monitor_inputs`; the IMU's
orientation and a ``BaseState`` are reduced to the pitch and its rate before they get here.)

**Efforts.** A joint effort is the cylinder force times its moment arm, ``τ = F · dL/dq``
(:mod:`tipover_core.cylinder_geometry`). A chamber cannot hold more than its port relief's
cracking pressure for long, so ``|F| <= p_relief · max(A_cap, A_rod)`` (the other chamber at
no less than zero absolute, which only lowers it), and ``|dL/dq|`` is at most its largest value
over the angles a joint can have (the stroke's, with the slack). ``EFFORT_MARGIN`` on top
covers the relief override (its pressure rises with the flow through it) and pressure spikes
of a stopped load; an effort beyond that is not one this linkage can produce.
"""

from __future__ import annotations

import numpy as np

from tipover_core.hydraulics import cylinder_state, stroke_limits
from tipover_core.model import LogLoaderModel

EFFORT_MARGIN = 2.0
"""Factor over the relief-limited effort [1]: the relief override at full pump flow and the
pressure peaks of a load stopped hard stay well under twice the cracking pressure."""

STROKE_SLACK = 0.05
"""A joint angle that puts its piston this far [m] beyond an end stop is impossible: the
cushion gives 0.6 mm under the cylinder's stall force."""

_ARM_SAMPLES = 401  # angles at which the moment arm is evaluated over a joint's range


def joint_limits(model: LogLoaderModel) -> tuple[tuple[float, float], ...]:
    """Possible angles [rad] of the boom and stick: their pistons within ``STROKE_SLACK``."""
    return tuple(
        stroke_limits(model.hp, j, c.joint_range, STROKE_SLACK)
        for j, c in enumerate((model.hydraulics.boom, model.hydraulics.stick))
    )


def effort_limits(model: LogLoaderModel) -> tuple[float, float]:
    """Largest possible ``|τ4|``, ``|τ5|`` [N·m] of the boom and stick (module docstring).

    ``(EFFORT_MARGIN × p_relief × max(A_cap, A_rod) + n_cyl × k_end × STROKE_SLACK) ×
    max |dL/dq|`` over :func:`joint_limits`: the hydraulic force, and the end-stop cushion's at
    the deepest penetration those angles allow (a generated heavy task leaned on the boom's stop
    with 1.29e6 N·m, above the hydraulic 1.28e6).
    """
    out = []
    for j, (fn, (lo, hi)) in enumerate(
        zip((model.hydraulics.boom, model.hydraulics.stick), joint_limits(model), strict=True)
    ):
        arm = max(abs(cylinder_state(model.hp, j, float(q))[1])
                  for q in np.linspace(lo, hi, _ARM_SAMPLES))  # fmt: skip
        hydraulic = EFFORT_MARGIN * fn.relief_pressure * max(fn.cap_area, fn.rod_area)
        # a cylinder against its end stop carries the load mechanically, through the cushion,
        # beyond what the reliefs allow: up to its force at the deepest possible penetration
        cushion = fn.cylinders * fn.end_stiffness * STROKE_SLACK
        out.append((hydraulic + cushion) * arm)
    return out[0], out[1]


__all__ = ["EFFORT_MARGIN", "STROKE_SLACK", "effort_limits", "joint_limits"]
