"""The log-loader as a serial chain by the method of virtual links (Table I).

Two massless, zero-length prismatic links (``q1`` horizontal, ``q2`` vertical) connect the
ground under the pivot edge to the base; then the base (``q3``), boom (``q4``) and stick
(``q5``) are revolute. Phase 1 pivots on the rear edge (``a3 = +a_r``), phase 2 on the front
edge (``a3 = -a_f``). The DH rows are Table I's, verbatim.

Frame 0 is fixed on the ground below the pivot edge's horizontal position at ``q1 = 0`` and is
oriented so that Table I's rows produce the plane frame W of :mod:`tipover_core.frames`:
``x0`` = W up, ``y0`` = W z, ``z0`` = W forward.
"""

from __future__ import annotations

import numpy as np

from tipover_core.frames import PHASE_FRONT, PHASE_REAR
from tipover_core.lagrange_euler import PRISMATIC, REVOLUTE, Chain, Link, pseudo_inertia
from tipover_core.params import Body, MachineParams

HALF_PI = 0.5 * np.pi

T_W0 = np.array(
    [
        [0.0, 0.0, 1.0, 0.0],
        [1.0, 0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, 1.0],
    ]
)
"""Frame 0 in W: its columns are ``x0 = (0,1,0)``, ``y0 = (0,0,1)``, ``z0 = (1,0,0)``."""


def _planar_pseudo_inertia(body: Body, extra_point_mass: float = 0.0) -> np.ndarray:
    # Planar motion only sees I_zz = ∫x² + ∫y²; splitting it evenly between the two in-plane
    # second moments is one valid choice (the out-of-plane ones never enter).
    half = 0.5 * body.inertia
    J = pseudo_inertia(body.mass, (body.com[0], body.com[1], 0.0), (half, half, 0.0))
    J[3, 3] += extra_point_mass  # payload: a point mass at the link frame's origin
    return J


def log_loader_chain(params: MachineParams, phase: int) -> Chain:
    """Build the 5-link virtual-link chain of Table I for ``phase`` (1 rear pivot, 2 front).

    Raises:
        ValueError: ``phase`` is not 1 or 2.
    """
    kin = params.kinematics
    if phase == PHASE_REAR:
        a3 = kin.rear_offset
    elif phase == PHASE_FRONT:
        a3 = -kin.front_offset
    else:
        raise ValueError(f"phase must be 1 or 2, got {phase!r}")
    links = (
        Link(PRISMATIC, theta=HALF_PI, alpha=HALF_PI),
        Link(PRISMATIC, theta=HALF_PI, alpha=HALF_PI),
        Link(
            REVOLUTE,
            a=a3,
            alpha=-HALF_PI,
            fixed=((0.0, kin.pivot_height, 0.0, HALF_PI),),
            J=_planar_pseudo_inertia(params.base),
        ),
        Link(REVOLUTE, a=kin.boom_length, J=_planar_pseudo_inertia(params.boom)),
        Link(
            REVOLUTE,
            a=kin.stick_length,
            J=_planar_pseudo_inertia(params.stick, params.payload_mass),
        ),
    )
    return Chain(links=links, base=T_W0, gravity=np.array([0.0, -params.gravity, 0.0]))
