"""Compiled fixed-step integrator for the machine (RK4), with contact and phase logic.

One kernel, :func:`run`, advances the whole machine state

``y = [q (5), q̇ (5), h (6)]`` — generalized coordinates and rates (see
:mod:`tipover_core.frames`) and the hydraulic state (see :mod:`tipover_core.hydraulics`)

by ``nsteps`` classical Runge–Kutta steps of ``dt`` and checks contact events at the end of
each step. How the arm is driven (``drive``):

* :data:`DRIVE_VALVES` — valve commands (piecewise linear schedule) through the hydraulics;
* :data:`DRIVE_PRESCRIBED` — the arm follows a minimum-jerk joint trajectory exactly and the
  base responds to its motion (arm torques are outputs);
* :data:`DRIVE_TORQUE` — joint torques τ4, τ5 (piecewise linear schedule), no hydraulics.

Contact (``contact``): :data:`CONTACT_COMPLIANT` is the paper's model (phases 1 and 2,
unilateral Kelvin–Voigt edges). :data:`CONTACT_RIGID` is the earlier rigid model: phase 0 =
base fixed on both edges (phase-1 coordinates with q2 = q3 = 0), phase 1 / 2 = rotating about
the rear / front edge with that edge fixed at ground level (y = 0), landing with restitution.

Each step's auxiliary outputs (``AUX_*`` indices) are recorded with the state.
"""

from __future__ import annotations

import numpy as np

from tipover_core._jit import njit
from tipover_core.hydraulics import NH, hydraulics_rhs
from tipover_core.params import MP
from tipover_core.phases import lock_coordinate, map_pivot, switch_phase
from tipover_core.planar import dynamics_terms, solve_spd, suspension
from tipover_core.schedules import linear, min_jerk

_AF = MP.af
_AR = MP.ar
_E = MP.e
_X0 = MP.x0

NQ = 5
NY = 2 * NQ + NH
"""Length of the machine state vector."""

DRIVE_VALVES, DRIVE_PRESCRIBED, DRIVE_TORQUE = 0, 1, 2
CONTACT_COMPLIANT, CONTACT_RIGID = 0, 1

AUX_Y_REAR, AUX_Y_FRONT, AUX_F_REAR, AUX_F_FRONT, AUX_FRICTION, AUX_TAU4, AUX_TAU5 = range(7)
NAUX = 7
"""Auxiliary outputs: edge heights [m], edge forces [N], pivot friction [N], arm torques [N·m]."""

_RIGID_LAND_RATE = 1e-3
"""Pitch rate [rad/s] below which a bouncing rigid base is taken as landed."""


@njit
def new_workspace():
    """Work arrays for :func:`rk4_step` and :func:`deriv`: one set per integrating thread.

    A tuple of separate arrays, not views of one: numba reference-counts every view it makes,
    and slicing one scratch array ~20 times per derivative cost a third of its time.
    """
    return (np.zeros((5, 5)), np.zeros(5), np.zeros(5), np.zeros(4), np.zeros(5), np.zeros(5),
            np.zeros(NH), np.zeros(2), np.zeros(2), np.zeros(2), np.zeros(2), np.zeros(5),
            np.zeros(3), np.zeros(30), np.zeros(NY), np.zeros(NY), np.zeros(NY), np.zeros(NY),
            np.zeros(NY))  # fmt: skip


@njit
def deriv(mp, hp, drive, contact, t, y, phase, sched_t, sched_v, dy, aux, ws):
    """Time derivative ``dy`` of the machine state; fills ``aux``.

    ``ws`` (:func:`new_workspace`) is scratch space: the evaluation allocates nothing.
    """
    q = y[0:5]
    qd = y[5:10]
    M, hv, tau_s, edges, tau, qdd, hdot = ws[0], ws[1], ws[2], ws[3], ws[4], ws[5], ws[6]
    arm_q, arm_qd, arm_qdd, u, rhs, r, work = ws[7], ws[8], ws[9], ws[10], ws[11], ws[12], ws[13]
    for i in range(5):
        tau_s[i] = 0.0
        tau[i] = 0.0
        qdd[i] = 0.0
    for i in range(4):
        edges[i] = 0.0
    for i in range(NH):
        hdot[i] = 0.0
    if drive == DRIVE_PRESCRIBED:
        for j in range(2):
            arm_q[j], arm_qd[j], arm_qdd[j] = min_jerk(sched_t, sched_v, t, j)
        # the arm is kinematically driven: the state's arm entries follow the trajectory
        q = q.copy()
        qd = qd.copy()
        q[3], q[4], qd[3], qd[4] = arm_q[0], arm_q[1], arm_qd[0], arm_qd[1]
    kin_phase = 1 if phase == 0 else phase
    dynamics_terms(mp, q, qd, kin_phase, M, hv)
    if contact == CONTACT_COMPLIANT:
        suspension(mp, q, qd, phase, tau_s, edges)
        n0 = 1
    else:
        n0 = 3 if phase == 0 else 2
    if drive == DRIVE_VALVES:
        u[0] = linear(sched_t, sched_v, t, 0)
        u[1] = linear(sched_t, sched_v, t, 1)
        tau[3], tau[4] = hydraulics_rhs(hp, y[10:16], u, q[3], q[4], qd[3], qd[4], hdot)
    elif drive == DRIVE_TORQUE:
        tau[3] = linear(sched_t, sched_v, t, 0)
        tau[4] = linear(sched_t, sched_v, t, 1)
    for i in range(5):
        rhs[i] = tau[i] - hv[i] - tau_s[i]
    if drive == DRIVE_PRESCRIBED:
        qdd[3], qdd[4] = arm_qdd[0], arm_qdd[1]
        for i in range(n0, 3):
            rhs[i] -= M[i, 3] * qdd[3] + M[i, 4] * qdd[4]
        if n0 < 3:
            solve_spd(M, rhs, n0, 3, qdd, work)
        # torques the actuators must deliver to follow the trajectory
        for i in range(3, 5):
            s = hv[i] + tau_s[i]
            for k in range(5):
                s += M[i, k] * qdd[k]
            tau[i] = s
    else:
        solve_spd(M, rhs, n0, 5, qdd, work)
    # reactions that hold the locked coordinates: r_i = (M q̈ + C + G + τ_susp - τ)_i
    for i in range(3):
        s = hv[i] + tau_s[i] - tau[i]
        for k in range(5):
            s += M[i, k] * qdd[k]
        r[i] = s
    aux[AUX_FRICTION] = r[0]
    aux[AUX_TAU4], aux[AUX_TAU5] = tau[3], tau[4]
    if contact == CONTACT_COMPLIANT:
        aux[AUX_Y_REAR], aux[AUX_Y_FRONT] = edges[0], edges[1]
        aux[AUX_F_REAR], aux[AUX_F_FRONT] = edges[2], edges[3]
    else:
        l3 = mp[_AR] + mp[_AF]
        s3 = np.sin(q[2])
        if phase == 0:
            # vertical reaction r1 = F_A + F_B; moment about A: r2 = l3 F_B
            aux[AUX_F_FRONT] = r[2] / l3
            aux[AUX_F_REAR] = r[1] - r[2] / l3
            aux[AUX_Y_REAR], aux[AUX_Y_FRONT] = 0.0, 0.0
        elif phase == 1:
            aux[AUX_F_REAR], aux[AUX_F_FRONT] = r[1], 0.0
            aux[AUX_Y_REAR], aux[AUX_Y_FRONT] = 0.0, l3 * s3
        else:
            aux[AUX_F_REAR], aux[AUX_F_FRONT] = 0.0, r[1]
            aux[AUX_Y_REAR], aux[AUX_Y_FRONT] = -l3 * s3, 0.0
    for i in range(5):
        dy[i] = qd[i]
        dy[5 + i] = qdd[i]
    for i in range(NH):
        dy[10 + i] = hdot[i]


@njit
def deriv_hold(mp, hp, y, phase, u, dy, ws):
    """Time derivative ``dy`` of the machine state under held valve commands ``u`` (2,) [1].

    :func:`deriv` with the valve drive on the compliant base, the same arithmetic (the same
    bits), for the horizon rollouts: without the schedule lookup, the reactions and the
    auxiliary outputs that a rollout does not read, which took a fifth of the derivative's
    time. ``ws`` as for :func:`deriv`.
    """
    q = y[0:5]
    qd = y[5:10]
    M, hv, tau_s, edges, tau, qdd, hdot = ws[0], ws[1], ws[2], ws[3], ws[4], ws[5], ws[6]
    rhs, work = ws[11], ws[13]
    dynamics_terms(mp, q, qd, phase, M, hv)
    suspension(mp, q, qd, phase, tau_s, edges)
    tau[0], tau[1], tau[2] = 0.0, 0.0, 0.0
    tau[3], tau[4] = hydraulics_rhs(hp, y[10:16], u, q[3], q[4], qd[3], qd[4], hdot)
    for i in range(5):
        rhs[i] = tau[i] - hv[i] - tau_s[i]
    qdd[0] = 0.0
    solve_spd(M, rhs, 1, 5, qdd, work)
    for i in range(5):
        dy[i] = qd[i]
        dy[5 + i] = qdd[i]
    for i in range(NH):
        dy[10 + i] = hdot[i]


@njit
def deriv_once(mp, hp, drive, contact, t, y, phase, sched_t, sched_v, dy, aux):
    """:func:`deriv` for a call from Python (a scipy right-hand side, a snapshot).

    It makes its own work arrays, since handing the workspace tuple over from Python would
    unbox its 19 arrays on every call.
    """
    deriv(mp, hp, drive, contact, t, y, phase, sched_t, sched_v, dy, aux, new_workspace())


@njit
def rk4_step(mp, hp, drive, contact, t, y, phase, dt, sched_t, sched_v, aux, ws):
    """One classical RK4 step in place; ``ws`` from :func:`new_workspace`."""
    n = y.shape[0]
    k1, k2, k3, k4, yt = ws[14], ws[15], ws[16], ws[17], ws[18]
    deriv(mp, hp, drive, contact, t, y, phase, sched_t, sched_v, k1, aux, ws)
    for i in range(n):
        yt[i] = y[i] + 0.5 * dt * k1[i]
    deriv(mp, hp, drive, contact, t + 0.5 * dt, yt, phase, sched_t, sched_v, k2, aux, ws)
    for i in range(n):
        yt[i] = y[i] + 0.5 * dt * k2[i]
    deriv(mp, hp, drive, contact, t + 0.5 * dt, yt, phase, sched_t, sched_v, k3, aux, ws)
    for i in range(n):
        yt[i] = y[i] + dt * k3[i]
    deriv(mp, hp, drive, contact, t + dt, yt, phase, sched_t, sched_v, k4, aux, ws)
    for i in range(n):
        y[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@njit
def contact_events(mp, hp, drive, contact, t, y, phase, sched_t, sched_v, aux, located):
    """Apply phase switches / lift-off / landing at the end of a step; returns ``(phase, ΔKE)``.

    Compliant: phase 1 → 2 when the rear edge rises above x0, 2 → 1 when it comes back.
    Rigid: the base leaves the ground when an edge reaction turns negative and lands when the
    pitch returns through zero, with restitution ``e``. ``located`` says that the caller has
    already placed ``y`` on the event surface (root finding): the transition is then applied
    although round-off may leave the state a hair short of it.
    """
    q = y[0:5]
    qd = y[5:10]
    x0 = mp[_X0]
    if contact == CONTACT_COMPLIANT:
        l3 = mp[_AR] + mp[_AF]
        y_rear = q[1] if phase == 1 else q[1] - l3 * np.sin(q[2])
        if located or (phase == 1 and y_rear > x0) or (phase == 2 and y_rear < x0):
            return switch_phase(mp, q, qd, phase)
        return phase, 0.0
    dy = np.empty(y.shape[0])
    if phase == 0:
        deriv(mp, hp, drive, contact, t, y, phase, sched_t, sched_v, dy, aux, new_workspace())
        fr, ff = aux[AUX_F_REAR], aux[AUX_F_FRONT]
        if fr < 0.0 or (located and fr <= ff):
            return map_pivot(mp, q, qd, 1), 0.0  # base at rest: nothing to remove
        if ff < 0.0 or located:
            return 1, 0.0
        return phase, 0.0
    landed = located or (phase == 2 and q[2] >= 0.0) or (phase == 1 and q[2] <= 0.0)
    if not landed:
        return phase, 0.0
    q[2] = 0.0
    dke = lock_coordinate(mp, q, qd, phase, 2, 2, mp[_E])
    if abs(qd[2]) > _RIGID_LAND_RATE:
        return phase, dke  # bounced
    qd[2] = 0.0
    if phase == 2:
        map_pivot(mp, q, qd, 2)
    q[1] = 0.0
    qd[0] = 0.0
    qd[1] = 0.0
    return 0, dke


@njit
def run(mp, hp, drive, contact, y, phase, t0, dt, nsteps, every, sched_t, sched_v,
        out_t, out_y, out_phase, out_aux, max_pitch):  # fmt: skip
    """Advance ``y`` in place by ``nsteps`` steps; record every ``every``-th step.

    Row 0 of the outputs is the initial state; row ``k`` the state after ``k·every`` steps.
    The run stops early once ``|q3| > max_pitch`` [rad]: the machine has fallen over and the
    model (no collision of the body with the ground) no longer describes it; that last state
    is recorded.
    Returns ``(phase, number of rows written, energy removed by switches/impacts [J])``.
    """
    aux = np.zeros(NAUX)
    dy = np.empty(y.shape[0])
    ws = new_workspace()
    deriv(mp, hp, drive, contact, t0, y, phase, sched_t, sched_v, dy, aux, ws)
    rows = 0
    out_t[0] = t0
    out_y[0, :] = y
    out_phase[0] = phase
    out_aux[0, :] = aux
    rows = 1
    dke_total = 0.0
    t = t0
    for k in range(1, nsteps + 1):
        rk4_step(mp, hp, drive, contact, t, y, phase, dt, sched_t, sched_v, aux, ws)
        t = t0 + k * dt
        phase, dke = contact_events(mp, hp, drive, contact, t, y, phase, sched_t, sched_v, aux,
                                    False)  # fmt: skip
        dke_total += dke
        if drive == DRIVE_PRESCRIBED:
            y[3], y[4], y[8], y[9] = _arm_state(sched_t, sched_v, t)
        fallen = abs(y[2]) > max_pitch
        if (k % every == 0 or fallen) and rows < out_t.shape[0]:
            deriv(mp, hp, drive, contact, t, y, phase, sched_t, sched_v, dy, aux, ws)
            out_t[rows] = t
            out_y[rows, :] = y
            out_phase[rows] = phase
            out_aux[rows, :] = aux
            rows += 1
        if fallen:
            break
    return phase, rows, dke_total


@njit
def _arm_state(sched_t, sched_v, t):
    p4, v4, _ = min_jerk(sched_t, sched_v, t, 0)
    p5, v5, _ = min_jerk(sched_t, sched_v, t, 1)
    return p4, p5, v4, v5
