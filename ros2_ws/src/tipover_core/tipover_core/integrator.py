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

from typing import NamedTuple

import numpy as np

from tipover_core._jit import njit, njit_inline
from tipover_core.hydraulics import NH, hydraulics_rhs
from tipover_core.params import MP
from tipover_core.phases import lock_coordinate, map_pivot, switch_phase
from tipover_core.planar import SOLVE_WORK, EdgeLoad, dynamics_terms, solve_spd, suspension
from tipover_core.schedules import linear, min_jerk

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


class Workspace(NamedTuple):
    """Work arrays of :func:`deriv`, :func:`deriv_hold` and :func:`rk4_step`, by name.

    One set per integrating thread (:func:`new_workspace`). Separate arrays, not views of
    one: numba reference-counts every view it makes, and slicing one scratch array ~20 times
    per derivative cost a third of its time. A named tuple compiles to the code of a plain
    one: its fields are resolved at compile time.
    """

    M: np.ndarray  # (5, 5) mass matrix [kg, kg·m, kg·m²]
    hv: np.ndarray  # (5,) C(q, q̇) + G(q) [N, N·m]
    tau_s: np.ndarray  # (5,) suspension generalized forces [N, N·m]
    edges: np.ndarray  # (4,) edge heights and forces, indexed by EdgeLoad [m, N]
    tau: np.ndarray  # (5,) actuator generalized forces [N, N·m]
    qdd: np.ndarray  # (5,) generalized accelerations [m/s², rad/s²]
    hdot: np.ndarray  # (NH,) hydraulic state rates (see tipover_core.hydraulics)
    arm_q: np.ndarray  # (2,) prescribed arm joint angles q4, q5 [rad]
    arm_qd: np.ndarray  # (2,) their rates [rad/s]
    arm_qdd: np.ndarray  # (2,) their accelerations [rad/s²]
    u: np.ndarray  # (2,) valve commands of the schedule [1]
    rhs: np.ndarray  # (5,) τ - C - G - τ_susp [N, N·m]
    r: np.ndarray  # (3,) reactions holding q1, q2, q3 [N, N, N·m]
    work: np.ndarray  # (SOLVE_WORK,) Cholesky factor of solve_spd
    k1: np.ndarray  # (NY,) RK4 stages
    k2: np.ndarray  # (NY,)
    k3: np.ndarray  # (NY,)
    k4: np.ndarray  # (NY,)
    yt: np.ndarray  # (NY,) RK4 stage state


@njit
def new_workspace():
    """A :class:`Workspace` for one integrating thread, zeroed."""
    return Workspace(np.zeros((5, 5)), np.zeros(5), np.zeros(5), np.zeros(4), np.zeros(5),
                     np.zeros(5), np.zeros(NH), np.zeros(2), np.zeros(2), np.zeros(2),
                     np.zeros(2), np.zeros(5), np.zeros(3), np.zeros(SOLVE_WORK), np.zeros(NY),
                     np.zeros(NY), np.zeros(NY), np.zeros(NY), np.zeros(NY))  # fmt: skip


# The steps of a derivative that deriv and deriv_hold share besides the mechanics
# (planar.dynamics_terms, planar.suspension) and the solve: each is written once, so that the
# general derivative and the rollouts' one cannot drift apart. They are inlined into both
# (njit_inline) and take the workspace's arrays, not the workspace: as calls, handing the whole
# tuple over, they made the rollouts' derivative twice as slow (bench/bench_names.py).


@njit_inline
def _valve_torques(hp, y, u, q, qd, tau, hdot):
    """Cylinder torques τ4, τ5 [N·m] into ``tau``, hydraulic state rates into ``hdot``.

    Under valve commands ``u`` (2,) [1], from the hydraulic state in ``y``.
    """
    tau[3], tau[4] = hydraulics_rhs(hp, y[2 * NQ :], u, q[3], q[4], qd[3], qd[4], hdot)


@njit_inline
def _free_rhs(tau, hv, tau_s, rhs):
    """Right-hand side ``τ - C - G - τ_susp`` of ``M q̈ = …`` into ``rhs``."""
    for i in range(NQ):
        rhs[i] = tau[i] - hv[i] - tau_s[i]


@njit_inline
def _pack(qd, qdd, hdot, dy):
    """``dy = (q̇, q̈, ḣ)``."""
    for i in range(NQ):
        dy[i] = qd[i]
        dy[NQ + i] = qdd[i]
    for i in range(NH):
        dy[2 * NQ + i] = hdot[i]


@njit
def deriv(mp, hp, drive, contact, t, y, phase, sched_t, sched_v, dy, aux, ws):
    """Time derivative ``dy`` of the machine state; fills ``aux`` (indexed by ``AUX_*``).

    ``ws`` (:func:`new_workspace`) is scratch space: the evaluation allocates nothing.
    """
    q = y[0:NQ]
    qd = y[NQ : 2 * NQ]
    M, hv, tau_s, edges, tau, qdd, hdot = ws.M, ws.hv, ws.tau_s, ws.edges, ws.tau, ws.qdd, ws.hdot
    rhs, r, work = ws.rhs, ws.r, ws.work
    for i in range(NQ):
        tau_s[i] = 0.0
        tau[i] = 0.0
        qdd[i] = 0.0
    for i in range(4):
        edges[i] = 0.0
    for i in range(NH):
        hdot[i] = 0.0
    if drive == DRIVE_PRESCRIBED:
        for j in range(2):
            ws.arm_q[j], ws.arm_qd[j], ws.arm_qdd[j] = min_jerk(sched_t, sched_v, t, j)
        # the arm is kinematically driven: the state's arm entries follow the trajectory
        q = q.copy()
        qd = qd.copy()
        q[3], q[4], qd[3], qd[4] = ws.arm_q[0], ws.arm_q[1], ws.arm_qd[0], ws.arm_qd[1]
    kin_phase = 1 if phase == 0 else phase
    compliant = contact == CONTACT_COMPLIANT
    dynamics_terms(mp, q, qd, kin_phase, M, hv)
    if compliant:
        suspension(mp, q, qd, phase, tau_s, edges)
        n0 = 1
    else:
        n0 = 3 if phase == 0 else 2
    if drive == DRIVE_VALVES:
        u = ws.u
        u[0] = linear(sched_t, sched_v, t, 0)
        u[1] = linear(sched_t, sched_v, t, 1)
        _valve_torques(hp, y, u, q, qd, tau, hdot)
    elif drive == DRIVE_TORQUE:
        tau[3] = linear(sched_t, sched_v, t, 0)
        tau[4] = linear(sched_t, sched_v, t, 1)
    _free_rhs(tau, hv, tau_s, rhs)
    if drive == DRIVE_PRESCRIBED:
        qdd[3], qdd[4] = ws.arm_qdd[0], ws.arm_qdd[1]
        for i in range(n0, 3):
            rhs[i] -= M[i, 3] * qdd[3] + M[i, 4] * qdd[4]
        if n0 < 3:
            solve_spd(M, rhs, n0, 3, qdd, work)
        # torques the actuators must deliver to follow the trajectory
        for i in range(3, NQ):
            s = hv[i] + tau_s[i]
            for k in range(NQ):
                s += M[i, k] * qdd[k]
            tau[i] = s
    else:
        solve_spd(M, rhs, n0, NQ, qdd, work)
    # reactions that hold the locked coordinates: r_i = (M q̈ + C + G + τ_susp - τ)_i
    for i in range(3):
        s = hv[i] + tau_s[i] - tau[i]
        for k in range(NQ):
            s += M[i, k] * qdd[k]
        r[i] = s
    aux[AUX_FRICTION] = r[0]
    aux[AUX_TAU4], aux[AUX_TAU5] = tau[3], tau[4]
    if compliant:
        aux[AUX_Y_REAR], aux[AUX_Y_FRONT] = edges[EdgeLoad.Y_REAR], edges[EdgeLoad.Y_FRONT]
        aux[AUX_F_REAR], aux[AUX_F_FRONT] = edges[EdgeLoad.F_REAR], edges[EdgeLoad.F_FRONT]
    else:
        l3 = mp[MP.ar] + mp[MP.af]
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
    _pack(qd, qdd, hdot, dy)


@njit
def deriv_hold(mp, hp, y, phase, u, dy, ws):
    """Time derivative ``dy`` of the machine state under held valve commands ``u`` (2,) [1].

    :func:`deriv` with the valve drive on the compliant base, made of the same steps (the
    same bits), for the horizon rollouts: without the schedule lookup, the reactions and the
    auxiliary outputs that a rollout does not read, which took a fifth of the derivative's
    time. ``ws`` as for :func:`deriv`.
    """
    q = y[0:NQ]
    qd = y[NQ : 2 * NQ]
    M, hv, tau_s, edges, tau, qdd, hdot = ws.M, ws.hv, ws.tau_s, ws.edges, ws.tau, ws.qdd, ws.hdot
    rhs, work = ws.rhs, ws.work
    dynamics_terms(mp, q, qd, phase, M, hv)
    suspension(mp, q, qd, phase, tau_s, edges)
    tau[0], tau[1], tau[2] = 0.0, 0.0, 0.0
    _valve_torques(hp, y, u, q, qd, tau, hdot)
    _free_rhs(tau, hv, tau_s, rhs)
    qdd[0] = 0.0
    solve_spd(M, rhs, 1, NQ, qdd, work)
    _pack(qd, qdd, hdot, dy)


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
    k1, k2, k3, k4, yt = ws.k1, ws.k2, ws.k3, ws.k4, ws.yt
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
    x0 = mp[MP.x0]
    if contact == CONTACT_COMPLIANT:
        l3 = mp[MP.ar] + mp[MP.af]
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
    dke = lock_coordinate(mp, q, qd, phase, 2, 2, mp[MP.e])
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
