"""Reference Lagrange–Euler dynamics of a generic serial chain (the paper's equations 4–7).

This is the *reference* formulation: 4×4 homogeneous transforms, pseudo-inertia matrices and
the trace formulas of Fu, Gonzalez & Lee (the paper's reference [18]), written for any serial
chain of revolute and prismatic joints with Denavit–Hartenberg links. It is plain numpy and
slow (hundreds of µs); it exists to be obviously right. The compiled planar kernels in
:mod:`tipover_core.planar` are checked against it.

For a chain with frames ``T_p`` (link p to the base frame), pseudo-inertias ``J_p`` and the
differential operators ``Δ_i`` of equation (7) (expressed in the base frame):

* ``M_ij = tr(Δ_i S_max(i,j) Δ_jᵀ)`` with ``S_j = Σ_{p≥j} T_p J_p T_pᵀ``         (eq. 4)
* ``C_i = Σ_jk h_ijk q̇_j q̇_k``, ``h_ijk = tr(Δ_a Δ_b S_max(i,j,k) Δ_iᵀ)``,
  ``a = min(j, k)``, ``b = max(j, k)`` — the second derivative ``∂²T_p/∂q_a∂q_b = Δ_a Δ_b T_p``
  for ``a ≤ b`` (the source of the paper's eq. 5)
* ``G_i = -(gᵀ, 0) Δ_i Σ_{p≥i} T_p J_p e₄``                                       (eq. 6)
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

REVOLUTE = "R"
PRISMATIC = "P"


def dh_transform(theta: float, d: float, a: float, alpha: float) -> np.ndarray:
    """Standard DH transform ``Rz(θ)·Tz(d)·Tx(a)·Rx(α)`` (4×4), lengths [m], angles [rad]."""
    ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    return np.array(
        [
            [ct, -st * ca, st * sa, a * ct],
            [st, ct * ca, -ct * sa, a * st],
            [0.0, sa, ca, d],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def pseudo_inertia(
    mass: float, com: Sequence[float], second_moments: Sequence[float]
) -> np.ndarray:
    """Pseudo-inertia ``J = [[Σ + m r rᵀ, m r], [m rᵀ, m]]`` in the link frame (4×4).

    Args:
        mass: link mass [kg].
        com: mass centre r in the link frame, length 3 [m].
        second_moments: centroidal second moments ``(∫x², ∫y², ∫z²) dm`` [kg·m²] (not the
            inertia tensor: ``I_zz = ∫x² + ∫y²``).
    """
    r = np.asarray(com, dtype=float)
    J = np.zeros((4, 4))
    J[:3, :3] = np.diag(second_moments) + mass * np.outer(r, r)
    J[:3, 3] = J[3, :3] = mass * r
    J[3, 3] = mass
    return J


@dataclass(frozen=True)
class Link:
    """One joint and its link.

    Attributes:
        kind: :data:`REVOLUTE` (the variable adds to θ) or :data:`PRISMATIC` (adds to d).
        theta, d, a, alpha: DH parameters of the joint's row [rad, m, m, rad].
        fixed: further constant DH rows ``(θ, d, a, α)`` after the joint row; the link's frame
            (where ``J`` is given) is the one after them.
        J: pseudo-inertia in the link's frame (zeros for a virtual link).
    """

    kind: str
    theta: float = 0.0
    d: float = 0.0
    a: float = 0.0
    alpha: float = 0.0
    fixed: tuple[tuple[float, float, float, float], ...] = ()
    J: np.ndarray = field(default_factory=lambda: np.zeros((4, 4)))

    def transform(self, qi: float) -> np.ndarray:
        """Transform from the previous link's frame to this link's frame."""
        if self.kind == REVOLUTE:
            A = dh_transform(self.theta + qi, self.d, self.a, self.alpha)
        else:
            A = dh_transform(self.theta, self.d + qi, self.a, self.alpha)
        for row in self.fixed:
            A = A @ dh_transform(*row)
        return A


@dataclass(frozen=True)
class Chain:
    """A serial chain: links and the constant transform of frame 0 in the world frame.

    Attributes:
        links: the joints, base to tip.
        base: ``T_w0`` (4×4).
        gravity: gravity vector in the world frame [m/s²], length 3.
    """

    links: tuple[Link, ...]
    base: np.ndarray
    gravity: np.ndarray

    @property
    def n(self) -> int:
        """Number of joints."""
        return len(self.links)

    def frames(self, q: np.ndarray) -> list[np.ndarray]:
        """World transforms ``[T_0, T_1, ..., T_n]`` of the chain's frames."""
        T = [self.base]
        for link, qi in zip(self.links, q, strict=True):
            T.append(T[-1] @ link.transform(float(qi)))
        return T

    def _operators(self, T: list[np.ndarray]) -> list[np.ndarray]:
        """Differential operators Δ_i of eq. (7), in the world frame (4×4 each)."""
        deltas = []
        for i, link in enumerate(self.links):
            z, p = T[i][:3, 2], T[i][:3, 3]
            D = np.zeros((4, 4))
            if link.kind == REVOLUTE:
                D[:3, :3] = _skew(z)
                D[:3, 3] = _skew(p) @ z
            else:
                D[:3, 3] = z
            deltas.append(D)
        return deltas

    def dynamics(self, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return ``(M, C, G)`` at ``(q, q̇)``.

        ``M`` is the mass matrix (n×n), ``C`` the Coriolis and centripetal vector (n,) and
        ``G`` the gravity vector (n,), in SI units of the joint variables.
        """
        n = self.n
        T = self.frames(q)
        deltas = self._operators(T)
        W = [T[p + 1] @ self.links[p].J @ T[p + 1].T for p in range(n)]
        S = [np.zeros((4, 4)) for _ in range(n + 1)]
        for p in range(n - 1, -1, -1):
            S[p] = S[p + 1] + W[p]
        M = np.empty((n, n))
        for i in range(n):
            for j in range(i, n):
                M[i, j] = M[j, i] = np.trace(deltas[i] @ S[j] @ deltas[j].T)
        C = np.zeros(n)
        for i in range(n):
            for j in range(n):
                for k in range(n):
                    a, b = min(j, k), max(j, k)
                    m = max(i, j, k)
                    h = np.trace(deltas[a] @ deltas[b] @ S[m] @ deltas[i].T)
                    C[i] += h * qd[j] * qd[k]
        g_h = np.append(self.gravity, 0.0)
        G = np.empty(n)
        for i in range(n):
            G[i] = -g_h @ deltas[i] @ S[i][:, 3]
        return M, C, G


def _skew(u: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -u[2], u[1]], [u[2], 0.0, -u[0]], [-u[1], u[0], 0.0]])
