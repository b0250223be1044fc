"""Frames, axes, signs and state layout: the single reference for the whole core.

The machine moves in a vertical plane. The core frame ``W`` is the paper's plane:
``x`` forward (towards the implement), ``y`` up, ``z = x × y`` (the machine's right side).
Positive angles are counter-clockwise seen from ``+z``: with the machine's front to the right
of the picture, positive base pitch ``q3`` is **nose up**, and tipping forward over the front
edge B means ``q3 < 0``.

ROS messages follow REP-103 (``base_link``: x forward, y left, z up). Their pitch, a rotation
about ``+y`` (left), is ``-q3``: positive when the nose goes down. Only ``tipover_ros.convert``
crosses between the two.

Generalized coordinates ``q`` (length :data:`NQ`, the paper's order):

==== ====== ================================================================= ====
idx  symbol meaning                                                           unit
==== ====== ================================================================= ====
0    q1     horizontal virtual link: x of the pivot edge in W                  m
1    q2     vertical virtual link: height of the pivot edge = its spring length m
2    q3     base pitch, positive nose up                                      rad
3    q4     boom angle relative to the base's x axis                          rad
4    q5     stick angle relative to the boom                                  rad
==== ====== ================================================================= ====

``phase`` 1 pivots on the rear edge A (``a3 = +a_r``), phase 2 on the front edge B
(``a3 = -a_f``). Friction holds the pivot edge horizontally, so ``q1`` is constant.

Every stability margin is positive when stable and zero at the tipping limit.
"""

from __future__ import annotations

NQ = 5
"""Number of generalized coordinates."""

Q1, Q2, Q3, Q4, Q5 = range(NQ)
"""Indices of the generalized coordinates in ``q``."""

PHASE_REAR = 1
"""Phase 1: the base rests on both edges or rotates over the rear edge A."""

PHASE_FRONT = 2
"""Phase 2: the base rotates over the front edge B (the rear edge is off the ground)."""

PHASES = (PHASE_REAR, PHASE_FRONT)

JOINT_NAMES = ("boom_joint", "stick_joint")
"""Names of the actuated joints (q4, q5) as published in ``sensor_msgs/JointState``."""

FUNCTION_NAMES = ("boom", "stick")
"""Names of the hydraulic functions, in the order of the valve command vector ``u``."""
