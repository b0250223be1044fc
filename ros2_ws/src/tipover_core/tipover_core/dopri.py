"""Adaptive Dormand–Prince 5(4) steps for the machine, for the horizon rollouts.

The rollouts integrate the full model (hydraulics included) for seconds ahead. A fixed step
must be as short as the stiffest moment of the run allows: a chamber whose pressure mode has a
real eigenvalue near -900 1/s (a cylinder at a stop, a spool closing on a moving load) needs
steps of a few milliseconds, while most of a run has nothing faster than about -100 1/s. With
the embedded error estimate the step follows the dynamics: short where a chamber is stiff or
the motion changes fast, up to the caller's ``max_step`` elsewhere. Accuracy, not stiffness,
sets most steps: implicit methods at the same tolerances take about as many
(``bench/bench_integrators.py``).

:func:`dp5_attempt` tries one step and returns its error norm, :func:`dp5_dense` interpolates
within it (for events) and :func:`next_step` is the usual controller. Errors are measured per
component against :data:`ATOL` plus ``rtol`` times the component's size, in the
root-mean-square norm (Hairer, Nørsett & Wanner, *Solving Ordinary
Differential Equations I*, II.4).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from tipover_core._jit import njit
from tipover_core.integrator import NY, deriv_hold

ATOL = np.array([1e-6] * 5 + [1e-5] * 5 + [1e-4, 1e3, 1e3, 1e-4, 1e3, 1e3])
"""Absolute error tolerance per state component: coordinates [m, rad] 1 µm / 1 µrad, rates
[m/s, rad/s] 1e-5, spool positions [1] 1e-4, chamber pressures [Pa] 1 kPa (0.01 bar)."""

_C2, _C3, _C4, _C5 = 1 / 5, 3 / 10, 4 / 5, 8 / 9
_A21 = 1 / 5
_A31, _A32 = 3 / 40, 9 / 40
_A41, _A42, _A43 = 44 / 45, -56 / 15, 32 / 9
_A51, _A52, _A53, _A54 = 19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729
_A61, _A62, _A63, _A64, _A65 = 9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656
_B1, _B3, _B4, _B5, _B6 = 35 / 384, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84
# fifth- minus fourth-order weights: the error estimate
_E1, _E3, _E4, _E5, _E6, _E7 = (71 / 57600, -71 / 16695, 71 / 1920, -17253 / 339200, 22 / 525,
                                -1 / 40)  # fmt: skip

_SAFETY, _MIN_FACTOR, _MAX_FACTOR = 0.9, 0.2, 5.0

# the continuous extension of order 4 (Hairer, Nørsett & Wanner, II.6; as scipy's RK45):
# y(t + θh) = y + h Σ_i k_i (P_i1 θ + P_i2 θ² + P_i3 θ³ + P_i4 θ⁴), stage 2 has no weight
_P12, _P13, _P14 = -8048581381 / 2820520608, 8663915743 / 2820520608, -12715105075 / 11282082432
_P32, _P33, _P34 = 131558114200 / 32700410799, -68118460800 / 10900136933, 87487479700 / 32700410799
_P42, _P43, _P44 = -1754552775 / 470086768, 14199869525 / 1410260304, -10690763975 / 1880347072
_P52, _P53, _P54 = (127303824393 / 49829197408, -318862633887 / 49829197408,
                    701980252875 / 199316789632)  # fmt: skip
_P62, _P63, _P64 = -282668133 / 205662961, 2019193451 / 616988883, -1453857185 / 822651844
_P72, _P73, _P74 = 40617522 / 29380423, -110615467 / 29380423, 69997945 / 29380423


MIN_STEP = 2e-3
"""Shortest step [s]; a step this short is accepted whatever its error estimate. It bounds a
rollout's cost for a real-time cycle (at most ``horizon / MIN_STEP`` steps, twice that with
the steps that the rollout cuts at a pivot switch, :mod:`tipover_core.rollout`), and the loop's
termination even on a state that has gone non-finite. Dormand–Prince is stable at 2 ms down
to real eigenvalues of about -1,650 1/s, beyond the stiffest chamber mode of the scenarios
(near -910 1/s); where the error control alone would go shorter, the rollouts still agree
with a fine fixed-step run (``tests/unit/test_predict.py``)."""


class Stages(NamedTuple):
    """Stage derivatives ``k1 … k7`` of a Dormand–Prince step and a stage state, each (NY,).

    Separate arrays, see :class:`tipover_core.integrator.Workspace`.
    """

    k1: np.ndarray
    k2: np.ndarray
    k3: np.ndarray
    k4: np.ndarray
    k5: np.ndarray
    k6: np.ndarray
    k7: np.ndarray  # the derivative at the step's end: the next step's k1 (first same as last)
    yt: np.ndarray  # the state at which a stage is evaluated


@njit
def new_dp5_workspace():
    """Zeroed :class:`Stages` for :func:`dp5_attempt`."""
    return Stages(np.zeros(NY), np.zeros(NY), np.zeros(NY), np.zeros(NY), np.zeros(NY),
                  np.zeros(NY), np.zeros(NY), np.zeros(NY))  # fmt: skip


@njit
def dp5_attempt(mp, hp, y, phase, h, u, ws, ks, yn, rtol):
    """Try one step of ``h`` [s] from ``y`` under held valve commands ``u`` (compliant base).

    The result goes to ``yn`` and the error norm is returned (accept when ≤ 1). With the
    commands held the system is autonomous, so no time is passed.

    ``ks.k1`` must hold the derivative at ``y``; on return ``ks.k7`` holds the derivative at
    ``yn``, the next step's first stage (first same as last). ``ws`` is the derivative's
    workspace (:func:`tipover_core.integrator.new_workspace`), ``ks`` from
    :func:`new_dp5_workspace`.
    """
    k1, k2, k3, k4, k5, k6, k7 = ks.k1, ks.k2, ks.k3, ks.k4, ks.k5, ks.k6, ks.k7
    yt = ks.yt
    n = y.shape[0]
    for i in range(n):
        yt[i] = y[i] + h * _A21 * k1[i]
    deriv_hold(mp, hp, yt, phase, u, k2, ws)
    for i in range(n):
        yt[i] = y[i] + h * (_A31 * k1[i] + _A32 * k2[i])
    deriv_hold(mp, hp, yt, phase, u, k3, ws)
    for i in range(n):
        yt[i] = y[i] + h * (_A41 * k1[i] + _A42 * k2[i] + _A43 * k3[i])
    deriv_hold(mp, hp, yt, phase, u, k4, ws)
    for i in range(n):
        yt[i] = y[i] + h * (_A51 * k1[i] + _A52 * k2[i] + _A53 * k3[i] + _A54 * k4[i])
    deriv_hold(mp, hp, yt, phase, u, k5, ws)
    for i in range(n):
        yt[i] = y[i] + h * (_A61 * k1[i] + _A62 * k2[i] + _A63 * k3[i] + _A64 * k4[i]
                            + _A65 * k5[i])  # fmt: skip
    deriv_hold(mp, hp, yt, phase, u, k6, ws)
    for i in range(n):
        yn[i] = y[i] + h * (_B1 * k1[i] + _B3 * k3[i] + _B4 * k4[i] + _B5 * k5[i] + _B6 * k6[i])
    deriv_hold(mp, hp, yn, phase, u, k7, ws)
    s = 0.0
    for i in range(n):
        e = h * (_E1 * k1[i] + _E3 * k3[i] + _E4 * k4[i] + _E5 * k5[i] + _E6 * k6[i]
                 + _E7 * k7[i])  # fmt: skip
        scale = ATOL[i] + rtol * max(abs(y[i]), abs(yn[i]))
        s += (e / scale) ** 2
    return math.sqrt(s / n)


@njit
def dp5_dense(y, h, ks, theta, out):
    """The state at ``θ h`` into the last attempted step from ``y`` of ``h`` [s], into ``out``.

    Dormand–Prince's continuous extension (fourth order, exact at θ = 0 and, up to
    round-off, the step's result at θ = 1) from the stages in ``ks`` that
    :func:`dp5_attempt` left, ``0 ≤ θ ≤ 1``. Events are located on it within a step.
    """
    k1, k3, k4, k5, k6, k7 = ks.k1, ks.k3, ks.k4, ks.k5, ks.k6, ks.k7
    t2 = theta * theta
    t3 = t2 * theta
    t4 = t3 * theta
    b1 = theta + _P12 * t2 + _P13 * t3 + _P14 * t4
    b3 = _P32 * t2 + _P33 * t3 + _P34 * t4
    b4 = _P42 * t2 + _P43 * t3 + _P44 * t4
    b5 = _P52 * t2 + _P53 * t3 + _P54 * t4
    b6 = _P62 * t2 + _P63 * t3 + _P64 * t4
    b7 = _P72 * t2 + _P73 * t3 + _P74 * t4
    for i in range(y.shape[0]):
        out[i] = y[i] + h * (b1 * k1[i] + b3 * k3[i] + b4 * k4[i] + b5 * k5[i] + b6 * k6[i]
                             + b7 * k7[i])  # fmt: skip


@njit
def next_step(h, err, accepted, max_step):
    """The step [s] to try after a step of ``h`` with error norm ``err``.

    The fifth-root law with a safety factor: growth at most 5× (none after a rejection),
    shrinking at most 5× (fully for a non-finite error), kept within
    ``[min(MIN_STEP, max_step), max_step]``.
    """
    if err == 0.0:
        factor = _MAX_FACTOR
    elif err < math.inf:
        factor = min(_MAX_FACTOR, max(_MIN_FACTOR, _SAFETY * err**-0.2))
    else:
        factor = _MIN_FACTOR  # NaN or inf
    if not accepted:
        factor = min(1.0, factor)
    return min(max_step, max(MIN_STEP, h * factor))
