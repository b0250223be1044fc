"""Real-time stepping of the machine, for the simulator node (one object, no ROS).

:class:`MachineStepper` holds the machine state and advances it by whole fixed steps of the
compiled RK4 integrator with the valve commands held over each call. A caller (the simulator
node's timer) calls :meth:`MachineStepper.set_valves` whenever a command arrives and
:meth:`MachineStepper.advance` once per publishing period, then reads :meth:`snapshot`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np

from tipover_core.errors import StateError
from tipover_core.hydraulics import cylinder_state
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
    DRIVE_VALVES,
    NAUX,
    NY,
    deriv_once,
    run,
)
from tipover_core.model import LogLoaderModel
from tipover_core.simulate import initial_state


@dataclass(frozen=True)
class MachineSnapshot:
    """The simulated machine at one instant (core frame W, SI).

    Attributes:
        t: simulation time [s].
        q, qd, qdd: generalized coordinates, rates, accelerations (5,) (chain of ``phase``).
        phase: 1/2 compliant; 0/1/2 rigid (0 = base on both edges).
        edge_heights: (rear, front) above the ground [m].
        edge_forces: (rear, front) upward ground reactions [N].
        friction: horizontal force holding the pivot edge [N].
        joint_torques: (τ4, τ5) from the cylinders [N·m].
        spool: actual normalized spool positions (boom, stick) [1].
        cap_pressure, rod_pressure: chamber pressures (boom, stick) [Pa absolute].
        cylinder_length: (boom, stick) pin-to-pin [m].
        cylinder_force: (boom, stick), positive extends [N].
        base_com_acc: acceleration of the base's mass centre in W (2,) [m/s²].
        fell: the base has rotated past the model's validity (fallen over).
    """

    t: float
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    phase: int
    edge_heights: tuple[float, float]
    edge_forces: tuple[float, float]
    friction: float
    joint_torques: tuple[float, float]
    spool: tuple[float, float]
    cap_pressure: tuple[float, float]
    rod_pressure: tuple[float, float]
    cylinder_length: tuple[float, float]
    cylinder_force: tuple[float, float]
    base_com_acc: np.ndarray
    fell: bool


class MachineStepper:
    """The machine advanced in fixed steps under piecewise-constant valve commands.

    Args:
        model: the machine.
        q4, q5: initial arm pose [rad]; the base starts at rest, settled under it.
        contact: ``"compliant"`` (the paper) or ``"rigid"``.
        dt: internal integration step [s].
        max_pitch: pitch beyond which the machine counts as fallen and stops moving [rad].
    """

    def __init__(
        self,
        model: LogLoaderModel,
        q4: float = 0.9,
        q5: float = -2.2,
        *,
        contact: Literal["compliant", "rigid"] = "compliant",
        dt: float = 1e-3,
        max_pitch: float = 1.0,
    ) -> None:
        """Build the stepper; see the class docstring for the arguments."""
        if not (math.isfinite(dt) and 1e-5 <= dt <= 5e-3):
            raise StateError("dt", "a step in [1e-5, 5e-3] s", dt)
        if contact not in ("compliant", "rigid"):
            raise StateError("contact", "'compliant' or 'rigid'", contact)
        self.model = model
        self.dt = dt
        self.max_pitch = max_pitch
        self._contact = CONTACT_COMPLIANT if contact == "compliant" else CONTACT_RIGID
        self.y = initial_state(model, q4, q5, contact)
        self.phase = 1 if contact == "compliant" else 0
        self.t = 0.0
        self._steps = 0
        self._u = np.zeros(2)
        self._sched_t = np.array([0.0, 1.0])
        self._sched_v = np.zeros((2, 2))
        self._out_t = np.empty(2)
        self._out_y = np.empty((2, NY))
        self._out_phase = np.empty(2, dtype=np.int64)
        self._out_aux = np.empty((2, NAUX))
        self._aux = np.zeros(NAUX)
        self._dy = np.empty(NY)
        self.fell = False

    @property
    def valves(self) -> np.ndarray:
        """The valve commands currently applied (boom, stick) [1]."""
        return self._u.copy()

    def set_valves(self, u: Sequence[float]) -> None:
        """Apply valve commands (boom, stick), each in [-1, 1], from now on.

        Raises:
            StateError: wrong length, non-finite or out of range; nothing is applied then.
        """
        a = np.asarray(u, dtype=float)
        if a.shape != (2,) or not np.all(np.isfinite(a)) or np.any(np.abs(a) > 1.0):
            raise StateError("valve commands", "2 finite values in [-1, 1]", np.asarray(u).tolist())
        self._u[:] = a

    def advance(self, duration: float) -> None:
        """Advance by ``duration`` [s], rounded to whole internal steps (at least one).

        Time is kept as a step count, so many short calls do not accumulate round-off.
        """
        if self.fell:
            self._steps += max(1, round(duration / self.dt))
            self.t = self._steps * self.dt
            return
        n = max(1, round(duration / self.dt))
        self._sched_v[0] = self._u
        self._sched_v[1] = self._u
        self._sched_t[0], self._sched_t[1] = self.t, self.t + 1.0
        self.phase, _, _ = run(self.model.mp, self.model.hp, DRIVE_VALVES, self._contact, self.y,
                               self.phase, self.t, self.dt, n, n, self._sched_t, self._sched_v,
                               self._out_t, self._out_y, self._out_phase, self._out_aux,
                               self.max_pitch)  # fmt: skip
        self._steps += n
        self.t = self._steps * self.dt
        self.fell = bool(abs(self.y[2]) > self.max_pitch)

    def snapshot(self) -> MachineSnapshot:
        """The current state with its derived quantities."""
        mp, hp = self.model.mp, self.model.hp
        deriv_once(mp, hp, DRIVE_VALVES, self._contact, self.t, self.y, self.phase,
                   self._sched_t, self._sched_v, self._dy, self._aux)  # fmt: skip
        a, y = self._aux, self.y
        q, qd = y[:5].copy(), y[5:10].copy()
        qdd = self._dy[5:10].copy()
        lengths, forces = [], []
        for j, tau in enumerate((a[AUX_TAU4], a[AUX_TAU5])):
            length, arm = cylinder_state(hp, j, q[3 + j])
            lengths.append(float(length))
            forces.append(float(tau / arm))
        kin_phase = 1 if self.phase == 0 else self.phase
        _, acc, _ = self.model.bodies(q, qd, qdd, kin_phase)
        return MachineSnapshot(
            t=self.t,
            q=q,
            qd=qd,
            qdd=qdd,
            phase=int(self.phase),
            edge_heights=(float(a[AUX_Y_REAR]), float(a[AUX_Y_FRONT])),
            edge_forces=(float(a[AUX_F_REAR]), float(a[AUX_F_FRONT])),
            friction=float(a[AUX_FRICTION]),
            joint_torques=(float(a[AUX_TAU4]), float(a[AUX_TAU5])),
            spool=(float(y[10]), float(y[13])),
            cap_pressure=(float(y[11]), float(y[14])),
            rod_pressure=(float(y[12]), float(y[15])),
            cylinder_length=(lengths[0], lengths[1]),
            cylinder_force=(forces[0], forces[1]),
            base_com_acc=acc[0].copy(),
            fell=self.fell,
        )
