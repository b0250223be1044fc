"""Running the machine: scenarios through the fast fixed-step or the reference integrator.

:func:`simulate` is the entry point. It takes a :class:`Drive` (valve commands, a prescribed
arm trajectory, or joint torques) and returns a :class:`SimResult` of time series.

* ``method="rk4"`` — the compiled fixed-step RK4 of :mod:`tipover_core.integrator`
  (real-time use, rollouts);
* ``method="reference"`` — scipy ``solve_ivp`` (DOP853, tight tolerances) on the same
  right-hand side, stopping at every schedule knot and contact event (phase switch, an edge
  reaching the springs' natural length) and restarting after the switch map, so no step
  straddles a discontinuity.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from scipy.integrate import solve_ivp

from tipover_core.errors import RolloutError, StateError
from tipover_core.hydraulics import NH, holding_pressures
from tipover_core.integrator import (
    AUX_F_FRONT,
    AUX_F_REAR,
    AUX_FRICTION,
    AUX_TAU4,
    AUX_TAU5,
    AUX_Y_FRONT,
    AUX_Y_REAR,
    CONTACT_COMPLIANT,
    CONTACT_RIGID,
    DRIVE_PRESCRIBED,
    DRIVE_TORQUE,
    DRIVE_VALVES,
    NAUX,
    NY,
    contact_events,
    deriv_once,
    run,
)
from tipover_core.model import LogLoaderModel
from tipover_core.params import MP

Contact = Literal["compliant", "rigid"]


@dataclass(frozen=True)
class Drive:
    """How the arm is driven: a schedule of knots ``t`` (n,) [s] and values ``v`` (n, 2).

    Attributes:
        kind: ``"valves"`` (spool commands [1], linear between knots), ``"prescribed"``
            (joint angles q4, q5 [rad], minimum-jerk between knots, at rest at each knot) or
            ``"torque"`` (τ4, τ5 [N·m], linear between knots).
        t: knot times, strictly increasing.
        v: values at the knots.
    """

    kind: Literal["valves", "prescribed", "torque"]
    t: np.ndarray
    v: np.ndarray

    def __post_init__(self) -> None:
        """Check the knots and values and store them as contiguous float arrays."""
        t = np.ascontiguousarray(self.t, dtype=float)
        v = np.ascontiguousarray(self.v, dtype=float).reshape(-1, 2)
        if t.ndim != 1 or t.size < 2 or v.shape[0] != t.size:
            raise StateError("drive", "t (n >= 2,) and v (n, 2)", (t.shape, v.shape))
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(v)) and np.all(np.diff(t) > 0)):
            raise StateError("drive", "finite values and strictly increasing times", t.tolist())
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "v", v)

    @property
    def code(self) -> int:
        """Drive code of the compiled integrator."""
        return {"valves": DRIVE_VALVES, "prescribed": DRIVE_PRESCRIBED, "torque": DRIVE_TORQUE}[
            self.kind
        ]


@dataclass
class SimResult:
    """Time series of one run (rows are samples).

    Attributes:
        t: time (n,) [s].
        q, qd: generalized coordinates and rates (n, 5), in the chain of ``phase`` at each row.
        h: hydraulic state (n, 6) (see :mod:`tipover_core.hydraulics`).
        phase: (n,) 1/2 compliant; 0/1/2 rigid (0 = base on both edges).
        edge_heights: (n, 2) rear, front [m]; edge_forces: (n, 2) rear, front [N].
        friction: (n,) horizontal force holding the pivot edge [N].
        torques: (n, 2) arm joint torques τ4, τ5 [N·m].
        energy_removed: kinetic energy removed by phase switches and impacts [J] (≤ 0).
        contact: ``"compliant"`` or ``"rigid"``.
        fell: the run stopped because ``|q3|`` exceeded ``max_pitch`` (the machine fell).
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    h: np.ndarray
    phase: np.ndarray
    edge_heights: np.ndarray
    edge_forces: np.ndarray
    friction: np.ndarray
    torques: np.ndarray
    energy_removed: float
    contact: str
    fell: bool = False
    meta: dict[str, float] = field(default_factory=dict)

    @property
    def pitch(self) -> np.ndarray:
        """Base pitch q3 (n,) [rad], positive nose up."""
        return self.q[:, 2]

    @property
    def rear_lift(self) -> np.ndarray:
        """Rear edge height above the springs' natural length (n,) [m]; > 0 is lifted."""
        return self.edge_heights[:, 0] - self.meta.get("x0", 0.0)

    def liftoff_time(self) -> float:
        """First time the rear edge leaves the ground [s], ``inf`` if it never does."""
        lifted = self.phase == 2
        return float(self.t[np.argmax(lifted)]) if lifted.any() else float("inf")

    def front_liftoff_time(self) -> float:
        """First time the front edge leaves the ground (backward rocking) [s], or ``inf``."""
        if self.contact == "rigid":
            lifted = (self.phase == 1) & (self.pitch > 0.0)
        else:
            lifted = (self.phase == 1) & (self.edge_heights[:, 1] > self.meta["x0"])
        return float(self.t[np.argmax(lifted)]) if lifted.any() else float("inf")


def initial_state(model: LogLoaderModel, q4: float, q5: float, contact: Contact) -> np.ndarray:
    """Machine at rest: base settled under the arm pose, cylinders holding it (y, (16,))."""
    y = np.zeros(NY)
    if contact == "compliant":
        q = model.static_equilibrium(q4, q5)
    else:
        q = np.array([0.0, 0.0, 0.0, q4, q5])
    y[:5] = q
    kin_q = q.copy()
    tau = model.gravity(kin_q, 1)
    y[10:] = holding_pressures(model.hp, q4, q5, tau[3], tau[4])
    return y


def simulate(
    model: LogLoaderModel,
    drive: Drive,
    t_end: float,
    *,
    q4: float | None = None,
    q5: float | None = None,
    y0: np.ndarray | None = None,
    phase0: int | None = None,
    contact: Contact = "compliant",
    method: Literal["rk4", "reference"] = "rk4",
    dt: float = 1e-3,
    record_dt: float = 0.01,
    strict: bool = False,
    max_pitch: float = 1.0,
) -> SimResult:
    """Run the machine from rest (or from ``y0``) to ``t_end``.

    Args:
        model: the machine.
        drive: the arm input.
        t_end: end time [s] (the run starts at 0).
        q4: initial boom angle [rad] when ``y0`` is not given (default: the first knot of a
            prescribed drive, else the scenario's start pose).
        q5: initial stick angle [rad], likewise.
        y0: explicit initial state (16,).
        phase0: phase of ``y0``.
        contact: ``"compliant"`` (the paper) or ``"rigid"`` (its reference [1]).
        method: ``"rk4"`` (fixed step ``dt``) or ``"reference"`` (adaptive, events).
        dt: RK4 step [s].
        record_dt: sampling interval of the result [s] (a multiple of ``dt`` for RK4).
        strict: raise :class:`RolloutError` if the reference integrator fails.
        max_pitch: stop once the base has rotated this far [rad] (it has fallen over).
    """
    if contact not in ("compliant", "rigid"):
        raise StateError("contact", "'compliant' or 'rigid'", contact)
    if y0 is None:
        if q4 is None or q5 is None:
            if drive.kind != "prescribed":
                raise StateError("q4/q5", "an initial arm pose", (q4, q5))
            q4, q5 = float(drive.v[0, 0]), float(drive.v[0, 1])
        y = initial_state(model, q4, q5, contact)
        phase = 1 if contact == "compliant" else 0
    else:
        y = np.array(y0, dtype=float)
        if y.shape != (NY,) or not np.all(np.isfinite(y)):
            raise StateError("y0", f"finite shape ({NY},)", y.shape)
        phase = int(phase0 if phase0 is not None else 1)
    cc = CONTACT_COMPLIANT if contact == "compliant" else CONTACT_RIGID
    if method == "rk4":
        return _run_rk4(model, drive, t_end, y, phase, cc, contact, dt, record_dt, max_pitch)
    if method == "reference":
        return _run_reference(
            model, drive, t_end, y, phase, cc, contact, record_dt, strict, max_pitch
        )
    raise StateError("method", "'rk4' or 'reference'", method)


def _result(model, t, ys, phases, aux, dke, contact, max_pitch) -> SimResult:
    return SimResult(
        t=t,
        q=ys[:, :5],
        qd=ys[:, 5:10],
        h=ys[:, 10:],
        phase=phases,
        edge_heights=aux[:, [AUX_Y_REAR, AUX_Y_FRONT]],
        edge_forces=aux[:, [AUX_F_REAR, AUX_F_FRONT]],
        friction=aux[:, AUX_FRICTION],
        torques=aux[:, [AUX_TAU4, AUX_TAU5]],
        energy_removed=float(dke),
        contact=contact,
        fell=bool(np.abs(ys[-1, 2]) > max_pitch),
        meta={"x0": model.params.suspension.natural_length if contact == "compliant" else 0.0},
    )


def _run_rk4(model, drive, t_end, y, phase, cc, contact, dt, record_dt, max_pitch) -> SimResult:
    nsteps = round(t_end / dt)
    every = max(1, round(record_dt / dt))
    rows = nsteps // every + 1
    out_t = np.empty(rows)
    out_y = np.empty((rows, NY))
    out_phase = np.empty(rows, dtype=np.int64)
    out_aux = np.empty((rows, NAUX))
    phase, n, dke = run(model.mp, model.hp, drive.code, cc, y, phase, 0.0, dt, nsteps, every,
                        drive.t, drive.v, out_t, out_y, out_phase, out_aux, max_pitch)  # fmt: skip
    return _result(model, out_t[:n], out_y[:n], out_phase[:n], out_aux[:n], dke, contact,
                   max_pitch)  # fmt: skip


def _run_reference(model, drive, t_end, y, phase, cc, contact, record_dt, strict, max_pitch):
    mp, hp = model.mp, model.hp
    x0 = mp[MP.x0]
    l3 = mp[MP.ar] + mp[MP.af]
    aux = np.zeros(NAUX)
    dy = np.empty(NY)
    code = drive.code

    def f(t, yy, ph):
        deriv_once(mp, hp, code, cc, t, yy, ph, drive.t, drive.v, dy, aux)
        return dy.copy()

    def make_events(ph):
        # Only true switches end a segment; each fires in one direction, so a state that was
        # just switched onto the surface does not trigger again. The kinks of the unilateral
        # springs (an edge reaching x0) are left to the step-size control.
        def rear(t, yy, ph=ph):
            return (yy[1] if ph == 1 else yy[1] - l3 * np.sin(yy[2])) - x0

        def pitch(t, yy, ph=ph):
            return yy[2]

        def reaction(t, yy, ph=ph):
            deriv_once(mp, hp, code, cc, t, yy, ph, drive.t, drive.v, dy, aux)
            return min(aux[AUX_F_REAR], aux[AUX_F_FRONT])

        def fallen(t, yy, ph=ph):
            return max_pitch - abs(yy[2])

        fallen.terminal = True
        if cc == CONTACT_COMPLIANT:
            ev, direction = rear, (1.0 if ph == 1 else -1.0)
        elif ph == 0:
            ev, direction = reaction, -1.0
        else:
            ev, direction = pitch, (1.0 if ph == 2 else -1.0)
        ev.terminal = True
        ev.direction = direction
        return [ev, fallen]

    knots = [t for t in drive.t if 0.0 < t < t_end] + [t_end]
    t_grid = np.arange(0.0, t_end + 0.5 * record_dt, record_dt)
    ts, ys, phs = [np.array([0.0])], [y[None, :].copy()], [np.array([phase])]
    t, dke_total = 0.0, 0.0
    atol = np.concatenate([np.full(10, 1e-10), np.full(NH, 1e-10)])
    atol[10:] = [1e-10, 1.0, 1.0, 1e-10, 1.0, 1.0]
    guard = 0
    while t < t_end - 1e-12:
        t_stop = next(k for k in knots if k > t + 1e-12)
        evs = make_events(phase)
        # a freshly switched state sits exactly on its event surface: start just past it
        sol = solve_ivp(f, (t, t_stop), y, method="DOP853", args=(phase,), rtol=1e-9,
                        atol=atol, events=evs, dense_output=True)  # fmt: skip
        if sol.status < 0:
            if strict:
                raise RolloutError(f"reference integration failed at t={t:.4f}s: {sol.message}")
            break
        t_new = float(sol.t[-1])
        mask = (t_grid > t + 1e-12) & (t_grid <= t_new + 1e-12)
        if mask.any():
            ts.append(t_grid[mask])
            ys.append(sol.sol(t_grid[mask]).T)
            phs.append(np.full(mask.sum(), phase))
        y = sol.y[:, -1].copy()
        if abs(y[2]) >= max_pitch - 1e-9:
            ts.append(np.array([t_new]))
            ys.append(y[None, :])
            phs.append(np.array([phase]))
            break
        if sol.status == 1:  # an event ended the segment: apply the contact logic there
            phase_new, dke = contact_events(mp, hp, code, cc, t_new, y, phase, drive.t,
                                            drive.v, aux, True)  # fmt: skip
            dke_total += dke
            guard += 1
            if guard > 100000:
                raise RolloutError("reference integration: too many contact events")
            phase = phase_new
        t = t_new if t_new > t + 1e-12 else t + 1e-9
    t_all = np.concatenate(ts)
    y_all = np.vstack(ys)
    ph_all = np.concatenate(phs).astype(np.int64)
    aux_all = np.empty((t_all.size, NAUX))
    for i in range(t_all.size):
        yy = y_all[i].copy()
        if code == DRIVE_PRESCRIBED:
            from tipover_core.schedules import min_jerk

            yy[3], _, _ = min_jerk(drive.t, drive.v, t_all[i], 0)
            yy[4], _, _ = min_jerk(drive.t, drive.v, t_all[i], 1)
            y_all[i, 3], y_all[i, 4] = yy[3], yy[4]
        deriv_once(mp, hp, code, cc, t_all[i], yy, ph_all[i], drive.t, drive.v, dy, aux)
        aux_all[i] = aux
    return _result(model, t_all, y_all, ph_all, aux_all, dke_total, contact, max_pitch)
