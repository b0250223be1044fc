"""Tip-over stability measures of the planar machine about its rear edge A and front edge B.

All quantities live in the plane frame ``W`` of :mod:`tipover_core.frames` (``x`` forward, ``y``
up, ``z = x × y``; moments are the ``z`` component, counter-clockwise positive). The input is a
snapshot of the bodies (mass-centre positions and accelerations, centroidal inertias and angular
accelerations) and the ground contact points of the two edges, independent of how they were
computed. Gravity is ``g_vec = (0, -g)``. Every measure is **positive when stable** and zero at
the tipping limit about that edge.

Notation: body ``i`` has mass ``m_i``, mass centre ``p_i``, acceleration ``a_i``, centroidal
inertia ``I_i`` and angular acceleration ``α_i``; ``M = Σ m_i`` and ``p_c = Σ m_i p_i / M`` is the
total mass centre; ``r × f = r_x f_y - r_y f_x``. The *gravito-inertial* force system is
gravity plus d'Alembert forces and couples, everything acting on the machine except the ground:

    F = Σ m_i (g_vec - a_i),        N_O = Σ p_i × m_i (g_vec - a_i) - Σ I_i α_i,

and its moment about a point ``E`` is ``N_E = N_O - E × F``.

Measures:

1. **Static moment margin** (a crane load-moment indicator; weight only, no inertia).
   About the front edge B: ``M_front = g Σ m_i (x_B - x_i)`` [N·m] (restoring minus
   overturning weight moment) and ``fraction_front = M_front / R_front`` with the restoring part
   ``R_front = g Σ_{x_i < x_B} m_i (x_B - x_i)``: 1 with no overturning moment, 0 at the tipping
   limit, negative beyond it. About the rear edge A mirrored: ``M_rear = g Σ m_i (x_i - x_A)``,
   ``R_rear = g Σ_{x_i > x_A} m_i (x_i - x_A)``. When nothing restores (``R = 0``) the fraction is
   0 if ``M = 0`` and ``-inf`` otherwise.

2. **Zero moment point** (Vukobratović; Sugano & Huang for mobile manipulators) on the ground line
   through A and B: the point ``Z = A + s û``, ``û = (B - A)/|B - A|``, about which the
   gravito-inertial moment vanishes: ``s = N_A / (F · n̂)`` with ``n̂ = (-û_y, û_x)`` the line's
   upward normal. Reported: ``s`` [m] along the line from A, ``Z`` in W, and the distances
   inside the support ``zmp_to_rear = s`` and ``zmp_to_front = |B - A| - s`` [m]. At rest it is
   the vertical projection of ``p_c`` onto the line; a horizontal acceleration ``a_x`` of a mass
   at height ``h`` moves it by ``-h a_x / g``. When ``F · n̂ >= 0`` the force system does not
   press the machine onto the ground and the ZMP is undefined: these fields are NaN.

3. **Force-Angle measure** (Papadopoulos & Rey, ICRA 1996; Vehicle System Dynamics 33, 2000),
   specialised to the plane, where each tip-over axis is the normal to the plane through an edge
   point ``E``. The net force is ``f_r = F`` and the net moment at ``p_c`` is
   ``n_r = N_O - p_c × F = -Σ I_i α_i - Σ (p_i - p_c) × m_i a_i`` (gravity has no moment about
   ``p_c``). With the axis normal ``l = E - p_c`` (from the mass centre to the axis, as in P&R),
   ``n_r`` is replaced by the force couple ``f_n = l̂ × n_r / |l| = n_r (l_y, -l_x) / |l|²``, so
   ``f* = f_r + f_n`` applied at ``p_c`` has the same moment about ``E`` as the whole system:
   ``(p_c - E) × f* = N_E``. Then ``θ = arccos(f̂* · l̂)`` [rad],
   ``d = -l + (l · f̂*) f̂*`` (the minimum vector from the axis to the line of ``f*``) and
   ``β = σ θ |d| |f*|`` [N·m], where ``|d| |f*| = |N_E|`` and ``σ = +1`` when ``f*`` passes inside
   the support, i.e. its moment about the edge is restoring (``N_B > 0`` about B,
   ``N_A < 0`` about A), else ``-1``. The signed angle ``σ θ`` is reported too. Degenerate
   ``|l| = 0`` or ``|f*| = 0`` give ``β = 0`` and angle 0.

4. **Energy stability margin** (Messuri & Klein, IEEE J. Robotics and Automation RA-1(3), 1985):
   the potential energy needed to rotate the machine rigidly about the edge until ``p_c`` is
   vertically above it, ``E = M g (|λ| - λ_y)`` [J] with ``λ = p_c - E`` (from the edge to the
   mass centre), negated (same magnitude) when ``p_c`` is already beyond the edge. Weight only.

The hot path is :func:`margins_kernel`, a numba kernel over flat arrays that writes the fields
into a buffer indexed by :class:`MarginIndex`; :func:`margins` is the validated wrapper that
returns a :class:`Margins`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tipover_core._jit import njit
from tipover_core.errors import StateError

G = 9.81
"""Default gravitational acceleration [m/s²]."""


class MarginIndex(IntEnum):
    """Position of each measure in the flat buffer written by :func:`margins_kernel`."""

    MOMENT_FRONT = 0
    MOMENT_REAR = 1
    MOMENT_FRACTION_FRONT = 2
    MOMENT_FRACTION_REAR = 3
    MOMENT_FRACTION_MIN = 4
    ZMP_S = 5
    ZMP_X = 6
    ZMP_Y = 7
    ZMP_TO_REAR = 8
    ZMP_TO_FRONT = 9
    FA_FRONT = 10
    FA_REAR = 11
    FA_MIN = 12
    FA_ANGLE_FRONT = 13
    FA_ANGLE_REAR = 14
    ENERGY_FRONT = 15
    ENERGY_REAR = 16
    ENERGY_MIN = 17
    COM_X = 18
    COM_Y = 19


N_MARGINS = len(MarginIndex)
"""Length of the buffer written by :func:`margins_kernel`."""


@dataclass(frozen=True, slots=True)
class Margins:
    """Stability measures of one snapshot, all positive when stable (see the module docstring)."""

    moment_front: float  # static weight moment about front edge B [N·m]
    moment_rear: float  # static weight moment about rear edge A [N·m]
    moment_fraction_front: float  # moment_front / restoring moment about B [-]
    moment_fraction_rear: float  # moment_rear / restoring moment about A [-]
    moment_fraction_min: float  # min of the two fractions [-]
    zmp_s: float  # ZMP along the ground line, from A towards B [m]; NaN if undefined
    zmp_x: float  # ZMP x in W [m]
    zmp_y: float  # ZMP y in W [m]
    zmp_to_rear: float  # ZMP distance inside the support from A [m]
    zmp_to_front: float  # ZMP distance inside the support from B [m]
    fa_front: float  # Force-Angle measure β about B [N·m]
    fa_rear: float  # Force-Angle measure β about A [N·m]
    fa_min: float  # min of the two β [N·m]
    fa_angle_front: float  # signed Force-Angle angle σθ about B [rad]
    fa_angle_rear: float  # signed Force-Angle angle σθ about A [rad]
    energy_front: float  # energy stability margin about B [J]
    energy_rear: float  # energy stability margin about A [J]
    energy_min: float  # min of the two energies [J]
    com_x: float  # total mass centre x in W [m]
    com_y: float  # total mass centre y in W [m]

    @classmethod
    def from_array(cls, buf: NDArray[np.float64]) -> Margins:
        """Build from a buffer written by :func:`margins_kernel`, shape (N_MARGINS,).

        The fields are declared in :class:`MarginIndex` order (``tests/unit/test_stability.py``
        checks it), so the buffer maps onto them by position.
        """
        return cls(*buf.tolist())


@njit
def _fraction(moment: float, restoring: float) -> float:
    """Moment margin as a fraction of the restoring moment [-]."""
    if restoring > 0.0:
        return moment / restoring
    return 0.0 if moment >= 0.0 else -np.inf


@njit
def static_moment_margins(
    m: NDArray[np.float64] | tuple[float, ...],
    p: NDArray[np.float64],
    xa: float,
    xb: float,
    g: float,
) -> tuple[float, float, float, float]:
    """Static moment margins about the front edge B and the rear edge A (measure 1).

    The one definition of measure 1: :func:`margins_kernel` and the rollouts' scoring
    (:func:`tipover_core.rollout.moment_fractions`) both call it.

    Args:
        m: body masses, shape (n,) [kg], non-negative (an array or a tuple).
        p: mass-centre positions in W, shape (n, 2) [m].
        xa: x of the rear edge A in W [m].
        xb: x of the front edge B in W [m].
        g: weight per unit mass [m/s²]. The fractions do not depend on it; the rollouts pass
            1 (moments in kg·m), which leaves their bits as they were before this was shared.

    Returns:
        ``(M_front, M_rear, fraction_front, fraction_rear)`` [N·m, N·m, 1, 1].
    """
    m_front = 0.0
    r_front = 0.0
    m_rear = 0.0
    r_rear = 0.0
    for i in range(len(m)):
        wf = g * m[i] * (xb - p[i, 0])
        m_front += wf
        if wf > 0.0:
            r_front += wf
        wr = g * m[i] * (p[i, 0] - xa)
        m_rear += wr
        if wr > 0.0:
            r_rear += wr
    return m_front, m_rear, _fraction(m_front, r_front), _fraction(m_rear, r_rear)


@njit
def _force_angle(
    ex: float,
    ey: float,
    xc: float,
    yc: float,
    fx: float,
    fy: float,
    nr: float,
    ne: float,
    restoring_sign: float,
) -> tuple[float, float]:
    """Planar Force-Angle measure about edge point E; returns (β [N·m], σθ [rad])."""
    lx = ex - xc
    ly = ey - yc
    l2 = lx * lx + ly * ly
    if l2 == 0.0:
        return 0.0, 0.0
    # Equivalent force couple of the moment n_r (P&R): f_n = n_r (l_y, -l_x) / |l|².
    sx = fx + nr * ly / l2
    sy = fy - nr * lx / l2
    fnorm = math.sqrt(sx * sx + sy * sy)
    if fnorm == 0.0:
        return 0.0, 0.0
    c = (sx * lx + sy * ly) / (fnorm * math.sqrt(l2))
    theta = math.acos(min(1.0, max(-1.0, c)))
    sigma = 1.0 if restoring_sign * ne >= 0.0 else -1.0
    return sigma * theta * abs(ne), sigma * theta


@njit
def _energy(ex: float, ey: float, xc: float, yc: float, weight: float, beyond: bool) -> float:
    """Energy stability margin about edge point E [J] (Messuri & Klein)."""
    lx = xc - ex
    ly = yc - ey
    e = weight * (math.sqrt(lx * lx + ly * ly) - ly)
    return -e if beyond else e


@njit
def margins_kernel(
    m: NDArray[np.float64],
    p: NDArray[np.float64],
    a: NDArray[np.float64],
    inertia: NDArray[np.float64],
    alpha: NDArray[np.float64],
    edge_rear: NDArray[np.float64],
    edge_front: NDArray[np.float64],
    g: float,
    out: NDArray[np.float64],
) -> None:
    """Write every measure into ``out`` (the hot path; inputs are not validated).

    Args:
        m: body masses, shape (n,) [kg], positive.
        p: mass-centre positions in W, shape (n, 2) [m].
        a: mass-centre accelerations in W, shape (n, 2) [m/s²].
        inertia: centroidal moments of inertia about z, shape (n,) [kg·m²].
        alpha: angular accelerations about z, shape (n,) [rad/s²].
        edge_rear: ground contact point of rear edge A in W, shape (2,) [m].
        edge_front: ground contact point of front edge B in W, shape (2,) [m], distinct from A.
        g: gravitational acceleration [m/s²], positive.
        out: buffer of shape (N_MARGINS,), filled in :class:`MarginIndex` order.
    """
    xa, ya = edge_rear[0], edge_rear[1]
    xb, yb = edge_front[0], edge_front[1]
    mass = 0.0
    sx = 0.0
    sy = 0.0
    fx = 0.0
    fy = 0.0
    n_o = 0.0
    for i in range(m.shape[0]):
        mi = m[i]
        xi = p[i, 0]
        yi = p[i, 1]
        mass += mi
        sx += mi * xi
        sy += mi * yi
        fxi = -mi * a[i, 0]
        fyi = -mi * (g + a[i, 1])
        fx += fxi
        fy += fyi
        n_o += xi * fyi - yi * fxi - inertia[i] * alpha[i]
    xc = sx / mass
    yc = sy / mass
    weight = mass * g

    m_front, m_rear, frac_front, frac_rear = static_moment_margins(m, p, xa, xb, g)
    out[MarginIndex.MOMENT_FRONT] = m_front
    out[MarginIndex.MOMENT_REAR] = m_rear
    out[MarginIndex.MOMENT_FRACTION_FRONT] = frac_front
    out[MarginIndex.MOMENT_FRACTION_REAR] = frac_rear
    out[MarginIndex.MOMENT_FRACTION_MIN] = min(frac_front, frac_rear)

    # Moments of the gravito-inertial system about each edge and about the mass centre.
    n_a = n_o - (xa * fy - ya * fx)
    n_b = n_o - (xb * fy - yb * fx)
    n_r = n_o - (xc * fy - yc * fx)

    length = math.hypot(xb - xa, yb - ya)
    ux = (xb - xa) / length
    uy = (yb - ya) / length
    f_normal = -uy * fx + ux * fy
    if f_normal < 0.0:
        s = n_a / f_normal
        out[MarginIndex.ZMP_S] = s
        out[MarginIndex.ZMP_X] = xa + s * ux
        out[MarginIndex.ZMP_Y] = ya + s * uy
        out[MarginIndex.ZMP_TO_REAR] = s
        out[MarginIndex.ZMP_TO_FRONT] = length - s
    else:
        out[MarginIndex.ZMP_S] = np.nan
        out[MarginIndex.ZMP_X] = np.nan
        out[MarginIndex.ZMP_Y] = np.nan
        out[MarginIndex.ZMP_TO_REAR] = np.nan
        out[MarginIndex.ZMP_TO_FRONT] = np.nan

    beta_f, angle_f = _force_angle(xb, yb, xc, yc, fx, fy, n_r, n_b, 1.0)
    beta_r, angle_r = _force_angle(xa, ya, xc, yc, fx, fy, n_r, n_a, -1.0)
    out[MarginIndex.FA_FRONT] = beta_f
    out[MarginIndex.FA_REAR] = beta_r
    out[MarginIndex.FA_MIN] = min(beta_f, beta_r)
    out[MarginIndex.FA_ANGLE_FRONT] = angle_f
    out[MarginIndex.FA_ANGLE_REAR] = angle_r

    e_front = _energy(xb, yb, xc, yc, weight, xc > xb)
    e_rear = _energy(xa, ya, xc, yc, weight, xc < xa)
    out[MarginIndex.ENERGY_FRONT] = e_front
    out[MarginIndex.ENERGY_REAR] = e_rear
    out[MarginIndex.ENERGY_MIN] = min(e_front, e_rear)
    out[MarginIndex.COM_X] = xc
    out[MarginIndex.COM_Y] = yc


def _as_array(name: str, value: ArrayLike, shape: tuple[int, ...]) -> NDArray[np.float64]:
    """Convert to a contiguous float64 array of the given shape, finite, or raise StateError."""
    arr = np.ascontiguousarray(value, dtype=np.float64)
    if arr.shape != shape:
        raise StateError(name, f"shape {shape}", arr.shape)
    if not np.all(np.isfinite(arr)):
        raise StateError(name, "finite values", arr)
    return arr


def _bodies(m: ArrayLike, p: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Validate masses (n,) > 0 and positions (n, 2)."""
    m_arr = np.ascontiguousarray(m, dtype=np.float64)
    if m_arr.ndim != 1 or m_arr.size == 0:
        raise StateError("m", "shape (n,) with n >= 1", m_arr.shape)
    m_arr = _as_array("m", m_arr, m_arr.shape)
    if not np.all(m_arr > 0.0):
        raise StateError("m", "positive masses", m_arr)
    return m_arr, _as_array("p", p, (m_arr.size, 2))


def total_com(m: ArrayLike, p: ArrayLike) -> NDArray[np.float64]:
    """Total mass centre ``Σ m_i p_i / Σ m_i`` in W.

    Args:
        m: body masses, shape (n,) [kg], positive.
        p: mass-centre positions in W, shape (n, 2) [m].

    Returns:
        The total mass centre, shape (2,) [m].

    Raises:
        StateError: wrong shape, non-finite values or a non-positive mass.

    >>> total_com([1.0, 3.0], [[0.0, 0.0], [4.0, 2.0]]).tolist()
    [3.0, 1.5]
    """
    m_arr, p_arr = _bodies(m, p)
    com: NDArray[np.float64] = m_arr @ p_arr / m_arr.sum()
    return com


def margins(
    m: ArrayLike,
    p: ArrayLike,
    a: ArrayLike,
    inertia: ArrayLike,
    alpha: ArrayLike,
    edge_rear: ArrayLike,
    edge_front: ArrayLike,
    g: float = G,
) -> Margins:
    """Validated stability measures of one snapshot (see the module docstring for formulas).

    Args:
        m: body masses, shape (n,) [kg], positive.
        p: mass-centre positions in W, shape (n, 2) [m].
        a: mass-centre accelerations in W, shape (n, 2) [m/s²].
        inertia: centroidal moments of inertia about z, shape (n,) [kg·m²].
        alpha: angular accelerations about z, shape (n,) [rad/s²].
        edge_rear: ground contact point of rear edge A in W, shape (2,) [m].
        edge_front: ground contact point of front edge B in W, shape (2,) [m].
        g: gravitational acceleration [m/s²], positive.

    Returns:
        The measures, each positive when stable.

    Raises:
        StateError: wrong shape, non-finite values, a non-positive mass or ``g``, or A == B.

    >>> r = margins([1000.0], [[1.0, 1.0]], [[0.0, 0.0]], [0.0], [0.0], [0.0, 0.0], [2.0, 0.0])
    >>> round(r.moment_fraction_front, 6), round(r.zmp_s, 6)
    (1.0, 1.0)
    """
    m_arr, p_arr = _bodies(m, p)
    n = m_arr.size
    a_arr = _as_array("a", a, (n, 2))
    inertia_arr = _as_array("inertia", inertia, (n,))
    alpha_arr = _as_array("alpha", alpha, (n,))
    rear = _as_array("edge_rear", edge_rear, (2,))
    front = _as_array("edge_front", edge_front, (2,))
    if np.array_equal(rear, front):
        raise StateError("edge_front", "a point distinct from edge_rear", front)
    if not (math.isfinite(g) and g > 0.0):
        raise StateError("g", "a positive finite value", g)
    out = np.empty(N_MARGINS)
    margins_kernel(m_arr, p_arr, a_arr, inertia_arr, alpha_arr, rear, front, float(g), out)
    return Margins.from_array(out)
