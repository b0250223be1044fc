"""Horizon rollouts: the machine run forward from an estimated state, scored as it goes.

:func:`rollout_kernel` integrates the full model (hydraulics included) in adaptive
Dormand–Prince steps (:mod:`tipover_core.dopri`) under constant valve commands and, after
every step, scores the predicted state:

* the static moment-margin fraction about each edge (:mod:`tipover_core.stability`: 1 = no
  overturning moment, 0 = mass centre over the edge), minimum over the horizon;
* the first time an edge leaves the ground (rear edge: phase 2; front edge: above x0 in
  phase 1), and which;
* the first time of the point of no return: the total mass centre horizontally beyond the
  pivot edge while the other edge is off the ground, or the base past ``max_pitch``;
* the pitch of largest magnitude (signed, q3, nose up positive);
* the largest height of an edge above the springs' natural length.

The result is a flat array indexed by :class:`RolloutIndex`. Nothing here allocates per step:
the work arrays are made once per rollout.
"""

from __future__ import annotations

import math
from enum import IntEnum
from typing import NamedTuple

import numba
import numpy as np

from tipover_core._jit import njit, njit_parallel
from tipover_core.dopri import MIN_STEP, dp5_attempt, dp5_dense, new_dp5_workspace, next_step
from tipover_core.integrator import deriv_hold, new_workspace
from tipover_core.params import MP
from tipover_core.phases import switch_phase
from tipover_core.planar import Edge, body_positions, edge_points
from tipover_core.stability import static_moment_margins


class RolloutIndex(IntEnum):
    """Position of each score in the result array written by :func:`rollout_kernel`."""

    MIN_MARGIN = 0  # min static moment-margin fraction over the horizon [1]
    T_LIFTOFF = 1  # time to lift-off [s], inf if none
    T_NO_RETURN = 2  # time to the point of no return [s], inf if none
    PEAK_PITCH = 3  # pitch q3 of largest magnitude [rad]
    LIFT_EDGE = 4  # lifted edge: 0 none, 1 rear, 2 front
    T_MIN_MARGIN = 5  # time of the minimum margin [s]
    MAX_LIFT = 6  # largest height of an edge above the springs' natural length [m], 0 if none
    STEPS = 7  # number of integration steps taken


N_RESULT = len(RolloutIndex)
"""Length of the result array of :func:`rollout_kernel`."""


@njit
def moment_fractions(mp, q, phase, pos, edges):
    """Static moment-margin fractions ``(front, rear)`` at ``q`` [1].

    Measure 1 of :mod:`tipover_core.stability`, by its own definition
    (:func:`tipover_core.stability.static_moment_margins`). Also the total mass centre's x and
    the edges' x [m, W]. ``pos`` (4, 2) and ``edges`` (2, 2) are the caller's work arrays, so
    that scoring a step allocates nothing.
    """
    body_positions(mp, q, phase, pos)
    edge_points(mp, q, phase, edges)
    xa, xb = edges[Edge.REAR, 0], edges[Edge.FRONT, 0]
    m = (mp[MP.m3], mp[MP.m4], mp[MP.m5], mp[MP.mpay])
    _, _, ff, fr = static_moment_margins(m, pos, xa, xb, 1.0)
    return (
        ff,
        fr,
        (m[0] * pos[0, 0] + m[1] * pos[1, 0] + m[2] * pos[2, 0] + m[3] * pos[3, 0])
        / (m[0] + m[1] + m[2] + m[3]),
        xa,
        xb,
    )


_G_REAR, _G_FRONT, _G_FWD, _G_BACK, _G_FELL = range(5)
"""Event functions: rear / front edge height above x0 [m], total mass centre beyond the front
edge / behind the rear edge [m], pitch magnitude beyond ``max_pitch`` [rad]."""


class _Crossings(NamedTuple):
    """The event functions scored after each step, each crossing zero upwards [m, m, m, rad]."""

    front: float  # front edge height above x0 (_G_FRONT)
    forward: float  # total mass centre beyond the front edge (_G_FWD)
    back: float  # total mass centre behind the rear edge (_G_BACK)
    fell: float  # pitch magnitude beyond max_pitch (_G_FELL)


class _Step(NamedTuple):
    """The last step, for timing an event within it."""

    t: float  # its end [s]
    t_prev: float  # its start [s]
    h: float  # the length attempted [s]
    theta_end: float  # the fraction of it taken (< 1: cut at a pivot switch) [1]
    phase: int  # the phase it ran in


_THETA_TOL = 1e-8
"""Events are located to this fraction of their step (well below 1 µs)."""


@njit
def _event_value(kind, mp, y, phase, pos, edges, x0, max_pitch):
    """The event function ``kind`` (``_G_*``) at state ``y`` in ``phase``."""
    if kind == _G_REAR:  # checked after every step: the edges alone, not the bodies
        edge_points(mp, y[0:5], phase, edges)
        return edges[Edge.REAR, 1] - x0
    _, _, xc, xa, xb = moment_fractions(mp, y[0:5], phase, pos, edges)
    if kind == _G_FRONT:
        return edges[Edge.FRONT, 1] - x0
    if kind == _G_FWD:
        return xc - xb
    if kind == _G_BACK:
        return xa - xc
    return abs(y[2]) - max_pitch


@njit
def _locate(kind, sign, mp, y, h, ks, theta_end, g0, g1, phase, yd, pos, edges, x0, max_pitch):
    """Fraction θ of the last step at which ``sign`` × event ``kind`` rises through zero.

    The step started at ``y`` with length ``h`` in ``phase``, its stages in ``ks``; the event
    is sought on its continuous extension (:func:`tipover_core.dopri.dp5_dense`) over
    ``[0, theta_end]``, where it goes from ``g0 < 0`` to ``g1 ≥ 0``, by the Illinois method.
    Returns the bracket's crossed end (the event function ≥ 0 there), never 0, so that a
    step cut at an event always advances.
    """
    a, fa, b, fb = 0.0, g0, theta_end, g1
    side = 0
    for _ in range(60):
        if b - a <= _THETA_TOL * theta_end or fb == fa:
            break
        c = (a * fb - b * fa) / (fb - fa)
        dp5_dense(y, h, ks, c, yd)
        fc = sign * _event_value(kind, mp, yd, phase, pos, edges, x0, max_pitch)
        if fc >= 0.0:
            b, fb = c, fc
            if side == -1:
                fa *= 0.5  # Illinois: the end that stayed weighs half
            side = -1
        else:
            a, fa = c, fc
            if side == 1:
                fb *= 0.5
            side = 1
    return max(b, _THETA_TOL * theta_end)


@njit
def _when(kind, g0, g1, step, mp, yp, ks, yd, pos, edges, x0, max_pitch):
    """Time [s] at which the last step took event ``kind`` from ``g0 < 0`` to ``g1 ≥ 0``.

    ``step`` (:class:`_Step`) is the step from ``yp``; its end ``step.t`` if it did not
    cross (``g0 = -inf``: no step yet, the state is the start).
    """
    if g0 < 0.0 <= g1 and not math.isinf(g0):
        theta = _locate(kind, 1.0, mp, yp, step.h, ks, step.theta_end, g0, g1, step.phase, yd,
                        pos, edges, x0, max_pitch)  # fmt: skip
        return step.t_prev + theta * step.h
    return step.t


@njit
def rollout_kernel(mp, hp, y0, phase0, u, horizon, max_step, rtol, max_pitch, out):
    """Run the machine from ``y0`` (16,) in ``phase0`` for ``horizon`` [s], scoring it.

    The valve commands ``u`` (2,) are held, in adaptive Dormand–Prince steps of at most
    ``max_step`` [s] (relative tolerance ``rtol``, :mod:`tipover_core.dopri`), scoring every
    step into ``out`` (:data:`N_RESULT`,). ``y0`` is not modified.

    Events are located on each step's continuous extension, so their timing does not depend
    on the step length: a step in which the rear edge crosses the springs' natural length is
    cut there and the pivot switched (phases 1 ↔ 2, :func:`tipover_core.phases.switch_phase`);
    front-edge lift-off, the point of no return and a fall are timed within their step.
    """
    y = y0.copy()
    yn = np.empty_like(y)
    yp = np.empty_like(y)  # the last step's start
    yd = np.empty_like(y)  # interpolated states
    phase = phase0
    pos = np.empty((4, 2))
    edges = np.empty((2, 2))
    ws = new_workspace()
    ks = new_dp5_workspace()
    x0 = mp[MP.x0]
    out[RolloutIndex.MIN_MARGIN] = math.inf
    out[RolloutIndex.T_LIFTOFF] = math.inf
    out[RolloutIndex.T_NO_RETURN] = math.inf
    out[RolloutIndex.PEAK_PITCH] = y[2]
    out[RolloutIndex.LIFT_EDGE] = 0.0
    out[RolloutIndex.T_MIN_MARGIN] = 0.0
    out[RolloutIndex.MAX_LIFT] = 0.0
    out[RolloutIndex.STEPS] = 0.0
    deriv_hold(mp, hp, y, phase, u, ks.k1, ws)
    t = 0.0
    h = max_step
    # the last step: start time, length attempted, fraction of it taken, phase it ran in
    t_prev, h_step, theta_end, step_phase = 0.0, 0.0, 1.0, phase
    # the event functions at the last step's start (-inf: no step yet)
    g_last = _Crossings(-math.inf, -math.inf, -math.inf, -math.inf)
    while True:
        ff, fr, xc, xa, xb = moment_fractions(mp, y[0:5], phase, pos, edges)
        if abs(y[2]) > abs(out[RolloutIndex.PEAK_PITCH]):
            out[RolloutIndex.PEAK_PITCH] = y[2]
        frac = ff if ff < fr else fr
        if frac < out[RolloutIndex.MIN_MARGIN]:
            out[RolloutIndex.MIN_MARGIN] = frac
            out[RolloutIndex.T_MIN_MARGIN] = t
        lift = max(edges[Edge.REAR, 1], edges[Edge.FRONT, 1]) - x0
        if lift > out[RolloutIndex.MAX_LIFT]:
            out[RolloutIndex.MAX_LIFT] = lift
        g = _Crossings(edges[Edge.FRONT, 1] - x0, xc - xb, xa - xc, abs(y[2]) - max_pitch)
        step = _Step(t, t_prev, h_step, theta_end, step_phase)
        fell = g.fell > 0.0
        front_up = phase == 1 and g.front > 0.0
        t_lift = math.inf
        if phase == 2:
            t_lift = t  # the rear edge is up: since this step's located switch, or from t = 0
        elif front_up:
            t_lift = _when(_G_FRONT, g_last.front, g.front, step, mp, yp, ks, yd, pos, edges, x0,
                           max_pitch)  # fmt: skip
        if math.isinf(out[RolloutIndex.T_LIFTOFF]) and not math.isinf(t_lift):
            out[RolloutIndex.T_LIFTOFF] = t_lift
            out[RolloutIndex.LIFT_EDGE] = 1.0 if phase == 2 else 2.0
        if math.isinf(out[RolloutIndex.T_NO_RETURN]):
            if fell:
                out[RolloutIndex.T_NO_RETURN] = _when(_G_FELL, g_last.fell, g.fell, step, mp, yp,
                                                      ks, yd, pos, edges, x0,
                                                      max_pitch)  # fmt: skip
            elif phase == 2 and g.forward > 0.0:
                beyond = _when(_G_FWD, g_last.forward, g.forward, step, mp, yp, ks, yd, pos,
                               edges, x0, max_pitch)  # fmt: skip
                out[RolloutIndex.T_NO_RETURN] = max(t_lift, beyond)
            elif front_up and g.back > 0.0:
                beyond = _when(_G_BACK, g_last.back, g.back, step, mp, yp, ks, yd, pos, edges, x0,
                               max_pitch)  # fmt: skip
                out[RolloutIndex.T_NO_RETURN] = max(t_lift, beyond)
        if fell or t >= horizon:
            break
        g_last = g
        if out[RolloutIndex.STEPS] > 0.0:
            if phase != step_phase:
                # new coordinates: the last step's final stage no longer applies
                deriv_hold(mp, hp, y, phase, u, ks.k1, ws)
            else:
                for i in range(y.shape[0]):
                    ks.k1[i] = ks.k7[i]  # first same as last
        while True:
            h = min(h, horizon - t)
            err = dp5_attempt(mp, hp, y, phase, h, u, ws, ks, yn, rtol)
            if err <= 1.0 or h <= MIN_STEP:
                break
            h = next_step(h, err, False, max_step)
        # the rear edge through the springs' natural length: the pivot switches there
        sign = 1.0 if phase == 1 else -1.0
        g1 = sign * _event_value(_G_REAR, mp, yn, phase, pos, edges, x0, max_pitch)
        theta = 1.0
        if g1 > 0.0:
            g0 = sign * _event_value(_G_REAR, mp, y, phase, pos, edges, x0, max_pitch)
            # (a start already across switches at the step's end, and so does the step after
            # a cut: an edge that grazes the springs' length again and again cannot make the
            # steps shorter than the floor twice in a row, and a rollout stays within
            # 2 horizon / MIN_STEP steps)
            if g0 < 0.0 and theta_end == 1.0:
                theta = _locate(_G_REAR, sign, mp, y, h, ks, 1.0, g0, g1, phase, yd, pos,
                                edges, x0, max_pitch)  # fmt: skip
                dp5_dense(y, h, ks, theta, yn)
        t_prev, h_step, theta_end, step_phase = t, h, theta, phase
        # the last step lands on the horizon exactly, whatever the round-off of the others
        if theta == 1.0 and horizon - (t + h) < 1e-9 * horizon:
            t = horizon
        else:
            t += theta * h
        for i in range(y.shape[0]):
            yp[i] = y[i]
            y[i] = yn[i]
        out[RolloutIndex.STEPS] += 1.0
        if g1 > 0.0:
            phase, _ = switch_phase(mp, y[0:5], y[5:10], phase)
        h = next_step(h, err, True, max_step)


@njit_parallel
def rollout_batch(mps, hp, y0s, phases, us, horizon, max_step, rtol, max_pitch, outs):
    """Independent rollouts ``j`` of :func:`rollout_kernel` spread over the cores.

    Rollout ``j`` has mechanical parameters ``mps[j]``, start ``y0s[j]`` in ``phases[j]``,
    commands ``us[j]``; results in ``outs[j]``. Each rollout's arithmetic is that of the
    serial kernel, so the results are the same bits whatever the number of threads.
    """
    for j in numba.prange(y0s.shape[0]):
        rollout_kernel(mps[j], hp, y0s[j], phases[j], us[j], horizon, max_step, rtol,
                       max_pitch, outs[j])  # fmt: skip
