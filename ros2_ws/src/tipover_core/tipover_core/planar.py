"""Compiled planar dynamics of the log-loader in absolute coordinates (the fast path).

An independent formulation of the same mechanics as :mod:`tipover_core.lagrange_euler`:
every mass centre is written as ``p = s + Σ R(θ_k) r_k`` in the plane frame W, with the pivot
edge ``s = (q1, q2)`` and absolute angles ``θ3 = q3``, ``θ4 = q3 + q4``, ``θ5 = θ4 + q5``. Then

* ``M = Σ m Jᵀ J + I JθᵀJθ`` with the planar Jacobian column ``∂p/∂q_j = S (p - o_j)``
  (``S`` the +90° rotation, ``o_j`` the joint's point);
* ``C = Σ m Jᵀ (J̇ q̇)`` with ``J̇ q̇ = -Σ θ̇_k² R(θ_k) r_k`` (angular Jacobians are constant);
* ``G = g Σ m ∂y/∂q``.

Kernels take the packed parameter array of :func:`tipover_core.params.MachineParams.to_array`
(layout :data:`tipover_core.params.MP`) and write into caller-owned output arrays, so a hot
loop creates no objects. Indices in code are 0-based: ``q[0]`` is the paper's ``q1``.
"""

from __future__ import annotations

import math
from enum import IntEnum

import numpy as np

from tipover_core._jit import njit
from tipover_core.params import MP


class EdgeLoad(IntEnum):
    """Position of each value in the (4,) edge array written by :func:`suspension`."""

    Y_REAR = 0  # height of the rear edge A above the ground [m]
    Y_FRONT = 1  # height of the front edge B above the ground [m]
    F_REAR = 2  # upward spring force at A [N]
    F_FRONT = 3  # upward spring force at B [N]


class Edge(IntEnum):
    """Row of each edge in the (2, 2) points of :func:`edge_points` (columns x, y)."""

    REAR = 0  # rear edge A
    FRONT = 1  # front edge B


@njit
def _add_point(M, h, m, inertia, level, l2x, l2y, l3x, l3y, l4x, l4y, bx, by, g):
    """Add one body's contribution to M and h = C + G.

    ``level`` 3, 4 or 5 says which joints move the body (base, boom, stick); ``l*`` are the
    lever vectors from the joint points to the mass centre, ``b`` its bias acceleration.
    """
    lx = (l2x, l3x, l4x)
    ly = (l2y, l3y, l4y)
    n = level - 2  # number of revolute joints that move this body
    M[0, 0] += m
    M[1, 1] += m
    h[0] += m * bx
    h[1] += m * (by + g)
    for a in range(n):
        i = 2 + a
        M[0, i] += -m * ly[a]
        M[1, i] += m * lx[a]
        h[i] += m * (-ly[a] * bx + lx[a] * (by + g))
        for c in range(a, n):
            M[i, 2 + c] += m * (lx[a] * lx[c] + ly[a] * ly[c]) + inertia


@njit
def _link_vectors(mp, q, phase):
    """The planar segment vectors in W [m], shared by the dynamics and the body kinematics.

    Returns pivot → boom pivot ``v3``, pivot → base mass centre ``r3``, boom pivot → boom tip
    ``v4`` and → boom mass centre ``w4``, boom tip → stick tip ``v5`` and → stick mass
    centre ``w5``, each as (x, y).
    """
    bxb = mp[MP.ar] if phase == 1 else -mp[MP.af]
    byb = mp[MP.d3]
    c3, s3 = math.cos(q[2]), math.sin(q[2])
    t4 = q[2] + q[3]
    c4, s4 = math.cos(t4), math.sin(t4)
    t5 = t4 + q[4]
    c5, s5 = math.cos(t5), math.sin(t5)
    v3x, v3y = c3 * bxb - s3 * byb, s3 * bxb + c3 * byb
    bcx, bcy = bxb + mp[MP.c3x], byb + mp[MP.c3y]
    r3x, r3y = c3 * bcx - s3 * bcy, s3 * bcx + c3 * bcy
    v4x, v4y = mp[MP.a4] * c4, mp[MP.a4] * s4
    w4x = v4x + c4 * mp[MP.c4x] - s4 * mp[MP.c4y]
    w4y = v4y + s4 * mp[MP.c4x] + c4 * mp[MP.c4y]
    v5x, v5y = mp[MP.a5] * c5, mp[MP.a5] * s5
    w5x = v5x + c5 * mp[MP.c5x] - s5 * mp[MP.c5y]
    w5y = v5y + s5 * mp[MP.c5x] + c5 * mp[MP.c5y]
    return v3x, v3y, r3x, r3y, v4x, v4y, w4x, w4y, v5x, v5y, w5x, w5y


@njit
def dynamics_terms(mp, q, qd, phase, M, h):
    """Fill ``M`` (5×5 mass matrix) and ``h`` (5,) = C(q, q̇) + G(q), SI, for ``phase``."""
    om3 = qd[2]
    om4 = om3 + qd[3]
    om5 = om4 + qd[4]
    o3, o4, o5 = om3 * om3, om4 * om4, om5 * om5
    v3x, v3y, r3x, r3y, v4x, v4y, w4x, w4y, v5x, v5y, w5x, w5y = _link_vectors(mp, q, phase)
    g = mp[MP.g]
    for i in range(5):
        h[i] = 0.0
        for j in range(5):
            M[i, j] = 0.0
    _add_point(M, h, mp[MP.m3], mp[MP.i3], 3, r3x, r3y, 0.0, 0.0, 0.0, 0.0,
               -o3 * r3x, -o3 * r3y, g)  # fmt: skip
    _add_point(M, h, mp[MP.m4], mp[MP.i4], 4, v3x + w4x, v3y + w4y, w4x, w4y, 0.0, 0.0,
               -o3 * v3x - o4 * w4x, -o3 * v3y - o4 * w4y, g)  # fmt: skip
    _add_point(M, h, mp[MP.m5], mp[MP.i5], 5,
               v3x + v4x + w5x, v3y + v4y + w5y, v4x + w5x, v4y + w5y, w5x, w5y,
               -o3 * v3x - o4 * v4x - o5 * w5x, -o3 * v3y - o4 * v4y - o5 * w5y, g)  # fmt: skip
    _add_point(M, h, mp[MP.mpay], 0.0, 5,
               v3x + v4x + v5x, v3y + v4y + v5y, v4x + v5x, v4y + v5y, v5x, v5y,
               -o3 * v3x - o4 * v4x - o5 * v5x, -o3 * v3y - o4 * v4y - o5 * v5y, g)  # fmt: skip
    for i in range(5):
        for j in range(i):
            M[i, j] = M[j, i]


@njit
def edge_force(y, yd, k, b, x0):
    """Upward force of a unilateral Kelvin–Voigt spring [N] at edge height ``y`` [m].

    Zero when the edge is above the natural length ``x0``; never negative (a spring and its
    damper can push the base up but never pull it down).
    """
    if y >= x0:
        return 0.0
    f = k * (x0 - y) - b * yd
    return f if f > 0.0 else 0.0


@njit
def suspension(mp, q, qd, phase, tau_s, edges):
    """Suspension generalized forces of eq. (3) with exact edge heights.

    Writes ``tau_s`` (5,) = ∂V/∂q + ∂R/∂q̇ restricted to the unilateral springs, i.e.
    ``-Σ F_e ∂y_e/∂q``, and ``edges`` (4,), indexed by :class:`EdgeLoad` [m, m, N, N].
    """
    l3 = mp[MP.ar] + mp[MP.af]
    c3, s3 = math.cos(q[2]), math.sin(q[2])
    x0 = mp[MP.x0]
    if phase == 1:
        yr, ydr = q[1], qd[1]
        yf, ydf = q[1] + l3 * s3, qd[1] + l3 * c3 * qd[2]
    else:
        yf, ydf = q[1], qd[1]
        yr, ydr = q[1] - l3 * s3, qd[1] - l3 * c3 * qd[2]
    fr = edge_force(yr, ydr, mp[MP.k1], mp[MP.b1], x0)
    ff = edge_force(yf, ydf, mp[MP.k2], mp[MP.b2], x0)
    tau_s[0] = 0.0
    tau_s[1] = -(fr + ff)
    tau_s[2] = -ff * l3 * c3 if phase == 1 else fr * l3 * c3
    tau_s[3] = 0.0
    tau_s[4] = 0.0
    edges[EdgeLoad.Y_REAR], edges[EdgeLoad.Y_FRONT] = yr, yf
    edges[EdgeLoad.F_REAR], edges[EdgeLoad.F_FRONT] = fr, ff


SOLVE_WORK = 30
"""Length of the work array :func:`solve_spd` needs."""


@njit
def solve_spd(A, b, n0, n, x, work):
    """Solve ``A[n0:n, n0:n] x[n0:n] = b[n0:n]`` by Cholesky (``A`` and ``b`` are kept).

    Small dense SPD systems (here 1 to 5 unknowns); ``x`` entries outside ``n0:n`` are left.
    ``work`` (:data:`SOLVE_WORK`,) holds the factor, so a hot loop allocates nothing.
    """
    L = work[0:25].reshape((5, 5))
    y = work[25:30]
    for i in range(n0, n):
        for j in range(n0, i + 1):
            s = A[i, j]
            for k in range(n0, j):
                s -= L[i, k] * L[j, k]
            if i == j:
                L[i, i] = math.sqrt(s)
            else:
                L[i, j] = s / L[j, j]
    for i in range(n0, n):
        s = b[i]
        for k in range(n0, i):
            s -= L[i, k] * y[k]
        y[i] = s / L[i, i]
    for i in range(n - 1, n0 - 1, -1):
        s = y[i]
        for k in range(i + 1, n):
            s -= L[k, i] * x[k]
        x[i] = s / L[i, i]


@njit
def forward_dynamics_into(mp, q, qd, tau, phase, M, h, tau_s, edges, qdd):
    """q̈ of eq. (3) with the pivot edge held horizontally (q̈1 = 0); returns the friction.

    Solves ``M[1:,1:] q̈[1:] = (τ - C - G - τ_susp)[1:]`` and returns the horizontal force on
    the pivot edge that holds it [N, +x of W], i.e. row 0 of ``M q̈ + C + G + τ_susp``.
    ``M``, ``h``, ``tau_s``, ``edges`` are work arrays that keep the evaluated terms.
    """
    dynamics_terms(mp, q, qd, phase, M, h)
    suspension(mp, q, qd, phase, tau_s, edges)
    rhs = np.empty(5)
    for i in range(5):
        rhs[i] = tau[i] - h[i] - tau_s[i]
    qdd[0] = 0.0
    solve_spd(M, rhs, 1, 5, qdd, np.empty(SOLVE_WORK))
    f = h[0] + tau_s[0]
    for j in range(1, 5):
        f += M[0, j] * qdd[j]
    return f


@njit
def _segments(mp, q, phase):
    """Segment vectors from the pivot to each body's mass centre, by rotation [m, W].

    For base, boom, stick and payload: ``(x3, y3, x4, y4, x5, y5)``, the parts that rotate
    with θ3, θ4 and θ5. A tuple, not an array: the kinematics run after every rollout step
    and allocate nothing.
    """
    v3x, v3y, r3x, r3y, v4x, v4y, w4x, w4y, v5x, v5y, w5x, w5y = _link_vectors(mp, q, phase)
    return (
        (r3x, r3y, 0.0, 0.0, 0.0, 0.0),
        (v3x, v3y, w4x, w4y, 0.0, 0.0),
        (v3x, v3y, v4x, v4y, w5x, w5y),
        (v3x, v3y, v4x, v4y, v5x, v5y),
    )


@njit
def body_positions(mp, q, phase, pos):
    """Mass-centre positions ``pos`` (4,2) [m, W] of base, boom, stick and payload.

    The positions of :func:`body_state` (the same bits), without the accelerations.
    """
    seg = _segments(mp, q, phase)
    for b in range(4):
        px, py = q[0], q[1]
        for k in range(3):
            px += seg[b][2 * k]
            py += seg[b][2 * k + 1]
        pos[b, 0], pos[b, 1] = px, py


@njit
def body_state(mp, q, qd, qdd, phase, pos, acc, alpha):
    """Mass-centre states of base, boom, stick and payload.

    Fills the mass-centre positions ``pos`` (4,2) [m, W], accelerations ``acc`` (4,2) [m/s²]
    and angular accelerations ``alpha`` (4,) [rad/s²].
    """
    om3, om4 = qd[2], qd[2] + qd[3]
    om5 = om4 + qd[4]
    al3, al4 = qdd[2], qdd[2] + qdd[3]
    al5 = al4 + qdd[4]
    seg = _segments(mp, q, phase)
    om = (om3, om4, om5)
    al = (al3, al4, al5)
    for b in range(4):
        px, py = q[0], q[1]
        ax, ay = qdd[0], qdd[1]
        for k in range(3):
            sx, sy = seg[b][2 * k], seg[b][2 * k + 1]
            px += sx
            py += sy
            # a = α × r - ω² r for each rotating segment (planar)
            ax += -al[k] * sy - om[k] * om[k] * sx
            ay += al[k] * sx - om[k] * om[k] * sy
        pos[b, 0], pos[b, 1] = px, py
        acc[b, 0], acc[b, 1] = ax, ay
    alpha[0], alpha[1], alpha[2], alpha[3] = al3, al4, al5, al5


@njit
def edge_points(mp, q, phase, out):
    """World positions of the rear edge A and front edge B on the base: ``out`` (2,2) [m].

    Rows by :class:`Edge`, columns x, y in W.
    """
    l3 = mp[MP.ar] + mp[MP.af]
    c3, s3 = math.cos(q[2]), math.sin(q[2])
    a, b = Edge.REAR, Edge.FRONT
    if phase == 1:
        out[a, 0], out[a, 1] = q[0], q[1]
        out[b, 0], out[b, 1] = q[0] + l3 * c3, q[1] + l3 * s3
    else:
        out[b, 0], out[b, 1] = q[0], q[1]
        out[a, 0], out[a, 1] = q[0] - l3 * c3, q[1] - l3 * s3


def body_masses(mp: np.ndarray) -> np.ndarray:
    """Masses of base, boom, stick and payload [kg] in the order of :func:`body_state`."""
    return np.array([mp[MP.m3], mp[MP.m4], mp[MP.m5], mp[MP.mpay]])


def body_inertias(mp: np.ndarray) -> np.ndarray:
    """Centroidal moments of inertia [kg·m²] in the order of :func:`body_state`."""
    return np.array([mp[MP.i3], mp[MP.i4], mp[MP.i5], 0.0])


@njit
def forward_dynamics_checked(mp, q, qd, tau, phase):
    """:func:`forward_dynamics_into` behind the door checks, for the public API.

    Returns ``(status, q̈)``: status 0 ok, 1 a vector is not of length 5, 2 a value is not
    finite (q̈ is then zeros). Checking inside the kernel keeps the Python call cheap.
    """
    qdd = np.zeros(5)
    if q.shape[0] != 5 or qd.shape[0] != 5 or tau.shape[0] != 5:
        return 1, qdd
    for i in range(5):
        if not (np.isfinite(q[i]) and np.isfinite(qd[i]) and np.isfinite(tau[i])):
            return 2, qdd
    M = np.empty((5, 5))
    h = np.empty(5)
    tau_s = np.empty(5)
    edges = np.empty(4)
    forward_dynamics_into(mp, q, qd, tau, phase, M, h, tau_s, edges, qdd)
    return 0, qdd
