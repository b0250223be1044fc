"""The log-loader model: the public API of the mechanics (the paper's equations 1–7).

>>> from tipover_core.model import LogLoaderModel
>>> model = LogLoaderModel()                 # the paper's machine, 5,000 kg payload, x0 = 0.5 m
>>> q = model.static_equilibrium(0.6, -1.8)  # base settled under the arm pose (q4, q5)
>>> model.mass_matrix(q, 1).shape
(5, 5)

``q`` and ``q̇`` are length-5 arrays in the paper's order (:mod:`tipover_core.frames`):
``q1`` horizontal virtual link [m], ``q2`` pivot-edge height [m], ``q3`` base pitch (nose up)
[rad], ``q4`` boom [rad], ``q5`` stick [rad]; ``phase`` is 1 (pivot on the rear edge A) or 2
(pivot on the front edge B). All results are SI.

Two formulations exist: the compiled planar one (:mod:`tipover_core.planar`, the default and
the hot path) and the generic Lagrange–Euler trace formulas on the Table I DH chain
(:mod:`tipover_core.lagrange_euler`), reachable with ``reference=True``. Tests hold them equal.
"""

from __future__ import annotations

from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
from scipy.optimize import fsolve

from tipover_core.errors import StateError
from tipover_core.frames import NQ, PHASES
from tipover_core.hydraulics import HydraulicParams
from tipover_core.lagrange_euler import Chain
from tipover_core.params import MachineParams, load_params
from tipover_core.planar import (
    body_inertias,
    body_masses,
    body_state,
    dynamics_terms,
    edge_points,
    forward_dynamics_checked,
    forward_dynamics_into,
    suspension,
)
from tipover_core.virtual_links import log_loader_chain


class LogLoaderModel:
    """The planar log-loader on a compliant (or rigid) base.

    Args:
        params: a :class:`MachineParams`, a path to a machine YAML file, or ``None`` for the
            bundled paper machine (Tables I–II, 5,000 kg payload, x0 = 0.5 m).
        **overrides: fields of :class:`MachineParams` or of its suspension to change, e.g.
            ``payload_mass=3000.0``, ``k_front=1.75e6``.
    """

    def __init__(self, params: MachineParams | str | Path | None = None, **overrides: Any):
        """Build the model; see the class docstring for the arguments."""
        if params is None or isinstance(params, (str, Path)):
            params = load_params(params)
        if overrides:
            params = params.replace(**overrides)
        else:
            params.validate()
        self.params: MachineParams = params
        self.mp: np.ndarray = params.to_array()
        """Packed mechanical parameters for the compiled kernels (layout ``params.MP``)."""
        self.hydraulics: HydraulicParams = (
            HydraulicParams.from_dict(params.hydraulics)
            if params.hydraulics
            else HydraulicParams.default()
        )
        self.hp: np.ndarray = self.hydraulics.to_array()
        """Packed hydraulic parameters for the compiled kernels."""
        self._M = np.empty((5, 5))
        self._h = np.empty(5)
        self._tau_s = np.empty(5)
        self._edges = np.empty(4)

    # ------------------------------------------------------------------ checks at the door
    @staticmethod
    def _vec(name: str, v: Any) -> np.ndarray:
        a = np.asarray(v, dtype=float)
        if a.shape != (NQ,):
            raise StateError(name, f"shape ({NQ},)", a.shape)
        if not np.all(np.isfinite(a)):
            raise StateError(name, "finite values", a.tolist())
        return a

    @staticmethod
    def _phase(phase: Any) -> int:
        if phase not in PHASES:
            raise StateError("phase", "1 (rear pivot) or 2 (front pivot)", phase)
        return int(phase)

    # ------------------------------------------------------------------ the paper's terms
    @cached_property
    def chains(self) -> dict[int, Chain]:
        """The Table I virtual-link chains of both phases (reference formulation)."""
        return {p: log_loader_chain(self.params, p) for p in PHASES}

    def _terms(self, q: Any, qd: Any, phase: Any, reference: bool) -> tuple[np.ndarray, ...]:
        q = self._vec("q", q)
        qd = self._vec("qd", qd)
        phase = self._phase(phase)
        if reference:
            M, C, G = self.chains[phase].dynamics(q, qd)
            return M, C, G
        M, h, h0 = np.empty((5, 5)), np.empty(5), np.empty(5)
        dynamics_terms(self.mp, q, qd, phase, M, h)
        dynamics_terms(self.mp, q, np.zeros(5), phase, np.empty((5, 5)), h0)
        return M, h - h0, h0

    def mass_matrix(self, q: Any, phase: int, *, reference: bool = False) -> np.ndarray:
        """Inertia matrix M(q) (5×5, symmetric positive definite) [kg, kg·m, kg·m²]."""
        return self._terms(q, np.zeros(5), phase, reference)[0]

    def coriolis(self, q: Any, qd: Any, phase: int, *, reference: bool = False) -> np.ndarray:
        """Centripetal and Coriolis vector C(q, q̇) (5,) [N or N·m]."""
        return self._terms(q, qd, phase, reference)[1]

    def gravity(self, q: Any, phase: int, *, reference: bool = False) -> np.ndarray:
        """Gravity vector G(q) = ∂V_g/∂q (5,) [N or N·m]."""
        return self._terms(q, np.zeros(5), phase, reference)[2]

    def suspension_forces(self, q: Any, qd: Any, phase: int) -> np.ndarray:
        """τ_susp of eq. (3) (5,): ``∂V_sp/∂q + ∂R/∂q̇`` of the unilateral edge springs."""
        q, qd, phase = self._vec("q", q), self._vec("qd", qd), self._phase(phase)
        tau_s, edges = np.empty(5), np.empty(4)
        suspension(self.mp, q, qd, phase, tau_s, edges)
        return tau_s

    def edge_heights(self, q: Any, phase: int) -> tuple[float, float]:
        """Heights ``(y_r, y_f)`` of the rear edge A and front edge B above the ground [m]."""
        q, phase = self._vec("q", q), self._phase(phase)
        tau_s, edges = np.empty(5), np.empty(4)
        suspension(self.mp, q, np.zeros(5), phase, tau_s, edges)
        return float(edges[0]), float(edges[1])

    def edge_forces(self, q: Any, qd: Any, phase: int) -> tuple[float, float]:
        """Upward spring forces ``(F_rear, F_front)`` at the two edges [N]."""
        q, qd, phase = self._vec("q", q), self._vec("qd", qd), self._phase(phase)
        tau_s, edges = np.empty(5), np.empty(4)
        suspension(self.mp, q, qd, phase, tau_s, edges)
        return float(edges[2]), float(edges[3])

    def forward_dynamics(
        self, q: Any, qd: Any, tau: Any, phase: int, *, reference: bool = False
    ) -> np.ndarray:
        """q̈ of eq. (3) with the pivot edge held horizontally (q̈1 = 0), length 5.

        Args:
            q: state, shape (5,) [m, m, rad, rad, rad] (:mod:`tipover_core.frames`).
            qd: state rates q̇, shape (5,) [m/s, m/s, rad/s, rad/s, rad/s].
            tau: generalized forces (5,); the actuators act on q4, q5 [N·m]; a force on q1
                is taken up by the pivot's friction.
            phase: 1 or 2.
            reference: use the Lagrange–Euler reference formulation instead of the kernel.
        """
        if phase != 1 and phase != 2:
            raise StateError("phase", "1 (rear pivot) or 2 (front pivot)", phase)
        if reference:
            q, qd, tau = self._vec("q", q), self._vec("qd", qd), self._vec("tau", tau)
            M, C, G = self.chains[phase].dynamics(q, qd)
            rhs = tau - C - G - self.suspension_forces(q, qd, phase)
            qdd = np.zeros(5)
            qdd[1:] = np.linalg.solve(M[1:, 1:], rhs[1:])
            return qdd
        # the hot path: float64 arrays go straight to the kernel, which checks them itself
        if not (type(q) is np.ndarray and type(qd) is np.ndarray and type(tau) is np.ndarray
                and q.dtype == qd.dtype == tau.dtype == np.float64):  # fmt: skip
            q, qd, tau = self._vec("q", q), self._vec("qd", qd), self._vec("tau", tau)
        status, qdd = forward_dynamics_checked(self.mp, q, qd, tau, phase)
        if status:
            for name, v in (("q", q), ("qd", qd), ("tau", tau)):
                self._vec(name, v)  # raises the precise StateError
        return qdd

    def pivot_friction(self, q: Any, qd: Any, tau: Any, phase: int) -> float:
        """Horizontal force [N, +x of W] that friction must supply to hold the pivot edge."""
        q, qd, tau = self._vec("q", q), self._vec("qd", qd), self._vec("tau", tau)
        qdd = np.zeros(5)
        return float(forward_dynamics_into(self.mp, q, qd, tau, self._phase(phase), self._M,
                                           self._h, self._tau_s, self._edges, qdd))  # fmt: skip

    # ------------------------------------------------------------------ energies, bodies
    def kinetic_energy(self, q: Any, qd: Any, phase: int) -> float:
        """½ q̇ᵀ M q̇ [J]."""
        qd = self._vec("qd", qd)
        return float(0.5 * qd @ self.mass_matrix(q, phase) @ qd)

    def potential_energy(self, q: Any, phase: int) -> float:
        """Gravity (zero at y = 0) plus spring energy of the compressed edges [J]."""
        q, phase = self._vec("q", q), self._phase(phase)
        pos, _, _ = self.bodies(q, np.zeros(5), np.zeros(5), phase)
        vg = self.params.gravity * float(body_masses(self.mp) @ pos[:, 1])
        yr, yf = self.edge_heights(q, phase)
        s, x0 = self.params.suspension, self.params.suspension.natural_length
        vs = 0.5 * s.k_rear * max(0.0, x0 - yr) ** 2 + 0.5 * s.k_front * max(0.0, x0 - yf) ** 2
        return vg + vs

    def energy(self, q: Any, qd: Any, phase: int) -> float:
        """Total mechanical energy: kinetic + gravity + springs [J]."""
        return self.kinetic_energy(q, qd, phase) + self.potential_energy(q, phase)

    def bodies(
        self, q: Any, qd: Any, qdd: Any, phase: int
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Mass centres of base, boom, stick, payload in W.

        Returns ``(pos (4,2) [m], acc (4,2) [m/s²], alpha (4,) [rad/s²])``.
        """
        q, qd, qdd = self._vec("q", q), self._vec("qd", qd), self._vec("qdd", qdd)
        pos, acc, alpha = np.empty((4, 2)), np.empty((4, 2)), np.empty(4)
        body_state(self.mp, q, qd, qdd, self._phase(phase), pos, acc, alpha)
        return pos, acc, alpha

    @property
    def masses(self) -> np.ndarray:
        """Masses of base, boom, stick, payload [kg]."""
        return body_masses(self.mp)

    @property
    def inertias(self) -> np.ndarray:
        """Centroidal moments of inertia of base, boom, stick, payload [kg·m²]."""
        return body_inertias(self.mp)

    def com(self, q: Any, phase: int) -> np.ndarray:
        """Total mass centre (x, y) in W [m]."""
        pos, _, _ = self.bodies(q, np.zeros(5), np.zeros(5), phase)
        m = self.masses
        return (m @ pos) / m.sum()

    def edges(self, q: Any, phase: int) -> np.ndarray:
        """Positions of the rear edge A (row 0) and front edge B (row 1) in W [m]."""
        out = np.empty((2, 2))
        edge_points(self.mp, self._vec("q", q), self._phase(phase), out)
        return out

    # ------------------------------------------------------------------ equilibrium
    def static_equilibrium(self, q4: float, q5: float, phase: int = 1) -> np.ndarray:
        """Base pose at rest under the arm pose ``(q4, q5)`` held by its actuators.

        Solves rows q2, q3 of ``G(q) + τ_susp(q, 0) = 0`` with ``q1 = 0``; returns q (5,).
        """
        phase = self._phase(phase)
        x0 = self.params.suspension.natural_length
        tau_s, edges = np.empty(5), np.empty(4)
        M, h = np.empty((5, 5)), np.empty(5)
        zero = np.zeros(5)

        def residual(z: np.ndarray) -> np.ndarray:
            q = np.array([0.0, z[0], z[1], q4, q5])
            dynamics_terms(self.mp, q, zero, phase, M, h)
            suspension(self.mp, q, zero, phase, tau_s, edges)
            return (h + tau_s)[1:3] / 1e5

        s = self.params.suspension
        z0 = np.array([x0 - self.params.total_mass * self.params.gravity / (s.k_rear + s.k_front),
                       0.0])  # fmt: skip
        z, _, ok, msg = fsolve(residual, z0, full_output=True, xtol=1e-13)
        if ok != 1 or np.max(np.abs(residual(z))) > 1e-6:
            raise StateError("static_equilibrium", "a converged rest pose", msg)
        return np.array([0.0, z[0], z[1], q4, q5])

    def point_of_no_return(self, q: Any, phase: int) -> bool:
        """True when the total mass centre is horizontally beyond the pivot edge.

        Phase 2: ahead of the front edge; phase 1 with the front lifted: behind the rear edge.
        """
        c = self.com(q, phase)
        e = self.edges(q, phase)
        if phase == 2:
            return bool(c[0] > e[1, 0])
        _, yf = self.edge_heights(q, phase)
        return bool(yf > self.params.suspension.natural_length and c[0] < e[0, 0])


__all__ = ["LogLoaderModel"]
