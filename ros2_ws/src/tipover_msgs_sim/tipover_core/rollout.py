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

The result is a flat array indexed by ``R_*``. Nothing here allocates per step: the work
arrays are made once per rollout.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from tipover_core._jit import njit, njit_parallel
from tipover_core.dopri import MIN_STEP, dp5_attempt, new_dp5_workspace, next_step
from tipover_core.integrator import (
    CONTACT_COMPLIANT,
    DRIVE_VALVES,
    NAUX,
    contact_events,
    deriv_hold,
    new_workspace,
)
from tipover_core.params import MP
from tipover_core.planar import body_positions, edge_points

(R_MIN_MARGIN, R_T_LIFTOFF, R_T_NO_RETURN, R_PEAK_PITCH, R_LIFT_EDGE, R_T_MIN_MARGIN, R_MAX_LIFT,
 R_STEPS) = range(8)  # fmt: skip
N_RESULT = 8
"""Rollout result layout: min margin fraction [1], time to lift-off [s] (inf if none), time to
the point of no return [s] (inf if none), peak pitch q3 [rad], lifted edge (0 none, 1 rear,
2 front), time of the minimum margin [s], largest height of an edge above the springs'
natural length [m] (0 if none lifts), number of integration steps taken."""

_M3, _M4, _M5, _MPAY, _X0 = MP.m3, MP.m4, MP.m5, MP.mpay, MP.x0


@njit
def moment_fractions(mp, q, phase, pos, edges):
    """Static moment-margin fractions ``(front, rear)`` at ``q`` (see stability.py).

    Also the total mass centre's x and the edges' x [m, W]. ``pos`` (4, 2) and ``edges``
    (2, 2) are the caller's work arrays, so that scoring a step allocates nothing.
    """
    body_positions(mp, q, phase, pos)
    edge_points(mp, q, phase, edges)
    xa, xb = edges[0, 0], edges[1, 0]
    m = (mp[_M3], mp[_M4], mp[_M5], mp[_MPAY])
    mom_f = 0.0
    res_f = 0.0
    mom_r = 0.0
    res_r = 0.0
    for b in range(4):
        x = pos[b, 0]
        mom_f += m[b] * (xb - x)
        mom_r += m[b] * (x - xa)
        if x < xb:
            res_f += m[b] * (xb - x)
        if x > xa:
            res_r += m[b] * (x - xa)
    ff = mom_f / res_f if res_f > 0.0 else (0.0 if mom_f == 0.0 else -math.inf)
    fr = mom_r / res_r if res_r > 0.0 else (0.0 if mom_r == 0.0 else -math.inf)
    return (
        ff,
        fr,
        (m[0] * pos[0, 0] + m[1] * pos[1, 0] + m[2] * pos[2, 0] + m[3] * pos[3, 0])
        / (m[0] + m[1] + m[2] + m[3]),
        xa,
        xb,
    )


@njit
def _crossing(t, h, g0, g1):
    """Time in the step ``[t, t + h]`` at which ``g`` (linear in between) rises through 0.

    The step's end if it did not (``g0 = -inf``: no previous step).
    """
    if g0 < 0.0 <= g1 and not math.isinf(g0):
        return t + h * g0 / (g0 - g1)
    return t + h


@njit
def rollout_kernel(mp, hp, y0, phase0, u, horizon, max_step, rtol, max_pitch, out):
    """Run the machine from ``y0`` (16,) in ``phase0`` for ``horizon`` [s], scoring it.

    The valve commands ``u`` (2,) are held, in adaptive Dormand–Prince steps of at most
    ``max_step`` [s] (relative tolerance ``rtol``, :mod:`tipover_core.dopri`), scoring every
    step into ``out`` (:data:`N_RESULT`,). Lift-off and no-return times are interpolated
    within the step in which they occur. ``y0`` is not modified.
    """
    y = y0.copy()
    yn = np.empty_like(y)
    phase = phase0
    # contact_events reads no schedule and fills no aux on the compliant base: placeholders
    sched_t, sched_v, aux = np.zeros(2), np.zeros((2, 2)), np.zeros(NAUX)
    pos = np.empty((4, 2))
    edges = np.empty((2, 2))
    ws = new_workspace()
    ks = new_dp5_workspace()
    x0 = mp[_X0]
    out[R_MIN_MARGIN] = math.inf
    out[R_T_LIFTOFF] = math.inf
    out[R_T_NO_RETURN] = math.inf
    out[R_PEAK_PITCH] = y[2]
    out[R_LIFT_EDGE] = 0.0
    out[R_T_MIN_MARGIN] = 0.0
    out[R_MAX_LIFT] = 0.0
    out[R_STEPS] = 0.0
    deriv_hold(mp, hp, y, phase, u, ks[0], ws)
    t = 0.0
    h = max_step
    t_prev = 0.0
    # the previous step's crossing functions: rear / front edge height above x0 [m], mass
    # centre beyond the front / rear edge [m], pitch beyond max_pitch [rad]
    g_rear = g_front = g_fwd = g_back = g_fell = -math.inf
    while True:
        ff, fr, xc, xa, xb = moment_fractions(mp, y[0:5], phase, pos, edges)
        if abs(y[2]) > abs(out[R_PEAK_PITCH]):
            out[R_PEAK_PITCH] = y[2]
        frac = ff if ff < fr else fr
        if frac < out[R_MIN_MARGIN]:
            out[R_MIN_MARGIN] = frac
            out[R_T_MIN_MARGIN] = t
        lift = max(edges[0, 1], edges[1, 1]) - x0
        if lift > out[R_MAX_LIFT]:
            out[R_MAX_LIFT] = lift
        dt = t - t_prev
        fell = abs(y[2]) > max_pitch
        front_up = phase == 1 and edges[1, 1] > x0
        t_lift = math.inf
        if phase == 2:
            t_lift = _crossing(t_prev, dt, g_rear, edges[0, 1] - x0)
        elif front_up:
            t_lift = _crossing(t_prev, dt, g_front, edges[1, 1] - x0)
        if math.isinf(out[R_T_LIFTOFF]) and not math.isinf(t_lift):
            out[R_T_LIFTOFF] = t_lift
            out[R_LIFT_EDGE] = 1.0 if phase == 2 else 2.0
        if math.isinf(out[R_T_NO_RETURN]):
            if fell:
                out[R_T_NO_RETURN] = _crossing(t_prev, dt, g_fell, abs(y[2]) - max_pitch)
            elif phase == 2 and xc > xb:
                out[R_T_NO_RETURN] = max(t_lift, _crossing(t_prev, dt, g_fwd, xc - xb))
            elif front_up and xc < xa:
                out[R_T_NO_RETURN] = max(t_lift, _crossing(t_prev, dt, g_back, xa - xc))
        if fell or t >= horizon:
            break
        g_rear, g_front = edges[0, 1] - x0, edges[1, 1] - x0
        g_fwd, g_back, g_fell = xc - xb, xa - xc, abs(y[2]) - max_pitch
        while True:
            h = min(h, horizon - t)
            err = dp5_attempt(mp, hp, y, phase, h, u, ws, ks, yn, rtol)
            if err <= 1.0 or h <= MIN_STEP:
                break
            h = next_step(h, err, False, max_step)
        t_prev = t
        # the last step lands on the horizon exactly, whatever the round-off of the others
        t = horizon if horizon - (t + h) < 1e-9 * horizon else t + h
        for i in range(y.shape[0]):
            y[i] = yn[i]
            ks[0][i] = ks[6][i]
        out[R_STEPS] += 1.0
        new_phase, _ = contact_events(mp, hp, DRIVE_VALVES, CONTACT_COMPLIANT, t, y, phase,
                                      sched_t, sched_v, aux, False)  # fmt: skip
        if new_phase != phase:
            # new coordinates: the carried-over derivative no longer applies
            phase = new_phase
            deriv_hold(mp, hp, y, phase, u, ks[0], ws)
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
