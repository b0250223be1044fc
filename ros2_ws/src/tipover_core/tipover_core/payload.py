"""Online payload estimation from the arm's joint efforts and motion (no ROS).

**Regression.** The payload is a point mass ``m`` at the stick tip, and the mass matrix,
Coriolis and gravity terms are affine in it (:mod:`tipover_core.planar` adds it as one more
body). Rows q4, q5 of the equations of motion are therefore linear in ``m``::

    τ = (M q̈ + C + G)[q4, q5] = Y0(q, q̇, q̈) + m · Y1(q, q̇, q̈)        [N·m]

with ``Y0`` the terms at 0 kg and ``Y1`` the terms at 1 kg minus ``Y0`` [N·m/kg] (two kernel
evaluations, exact because the terms are affine). The suspension does not act on q4, q5. The
base moves, so ``q`` includes the measured pitch q3, and the heave follows the pitch as in
:func:`tipover_core.estimate.estimate_base` (the springs' static balance): on both edges
``q̇2 = -κ l3 cos q3 q̇3`` and ``q̈2 = -κ l3 (cos q3 q̈3 - sin q3 q̇3²)`` with
``κ = k_front / (k_rear + k_front)``; with an edge off the ground (same rule as there, with
the estimated payload) the base turns about the other edge and ``q̇2 = q̈2 = 0`` (the rear edge
up: phase 2, about the front edge). ``q1`` and ``q2`` themselves do not enter rows q4, q5.

**Accelerations and delay.** No accelerations are measured. Every input channel (q3, q4, q5,
q̇3, q̇4, q̇5, τ4, τ5) passes through the same causal, critically damped second-order low-pass
``F(s) = ω² / (s + ω)²``, discretized exactly for each sample interval (the new sample held
over it). A velocity channel's filter state carries the exact derivative of the filtered
velocity: that is the acceleration estimate. Both sides of the regression see the same
filter and stay aligned; the estimate lags the measurements by the filter's low-frequency
group delay ``2/ω`` (:attr:`PayloadEstimator.delay`: 50 ms at the default ω = 40 rad/s).

**End stops.** A cylinder in its end-of-stroke cushion is partly held by the stop, which no
pressure sees; that joint's row is left out while its cylinder is within ``end_margin`` of an
end of its stroke and for ``6/ω`` after (until the filter has forgotten the impact). The boom
row stays valid while the stick is at a stop: the stop's force is internal to boom + stick.

**Estimator.** Weighted least squares with exponential forgetting in time,
``λ = exp(-Δt / memory)`` per sample, on top of a prior ``m ~ N(m_prior, σ_prior²)`` that is
not forgotten (information form, scalar)::

    a ← λ a + Σ_r w_r φ_r²,   b ← λ b + Σ_r w_r φ_r y_r,
    m̂ = (b + m_prior / σ_prior²) / (a + 1 / σ_prior²)

with ``y = τ_filtered - Y0`` and ``φ = Y1`` per row ``r`` (q4, q5) and ``w_r = 1/σ_r²`` the
assumed per-sample torque noise. A sample where every row is left out changes nothing (no
forgetting without new data). The reported mass is ``m̂`` clipped to ``[0, max_mass]``.

**What is identifiable at rest.** With ``q̇ = q̈ = 0`` only gravity remains,
``τ = G0(q) + m G1(q)``: both joints give ``m`` directly when the pose and the pitch are known
and the model is right, so the estimate converges as soon as the filters settle, before the
arm moves. What gravity cannot separate from ``m`` at one pose is anything else constant in
the torques (stiction, a sensor offset, a wrong link mass); motion would (velocity-dependent
friction, acceleration-dependent inertia), but friction parameters were tried and not kept:
on the scenarios with 0.005 rad/s velocity noise they made the payload error exceed 50 %
(the friction regressors are noise near zero velocity), while the simulated seal friction
moves an estimate without them by about 1 %.

**Spread.** ``std = 1 / sqrt(a / (s² n_c) + 1/σ_prior²)`` with ``s²`` the forgetting-weighted
mean of the normalized squared residuals of the updated estimate (the exact mean while the
window fills; floored at 1: the assumed sensor noise is the least there is) and
``n_c = 4 / (ω Δt)`` samples, the correlation length of white noise behind ``F`` (filtered
samples are not independent). Model errors correlated over longer times bias the estimate
without showing in ``std``.

>>> from tipover_core.model import LogLoaderModel
>>> est = PayloadEstimator(LogLoaderModel())
>>> est.update(0.0, 0.9, -2.2, 0.0, 0.0, float("nan"), 0.0, 0.0, 0.0)
False
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from tipover_core._jit import njit
from tipover_core.errors import ModelError
from tipover_core.estimate import EDGES_DOWN, REAR_UP, lifted_edge
from tipover_core.hydraulics import cylinder_state
from tipover_core.model import LogLoaderModel
from tipover_core.params import MP
from tipover_core.planar import dynamics_terms

NCH = 8
"""Filtered channels: q3, q4, q5 [rad], q̇3, q̇4, q̇5 [rad/s], τ4, τ5 [N·m]."""

_AR, _AF, _K1, _K2, _X0, _G = MP.ar, MP.af, MP.k1, MP.k2, MP.x0, MP.g
_M3, _M4, _M5 = MP.m3, MP.m4, MP.m5

# Layout of the estimator's scalar state (one array, so a single compiled call updates all).
_S_A, _S_B, _S_MASS, _S_RES, _S_N, _S_LAST, _S_SETTLED, _S_MASK4, _S_MASK5, _S_DT = range(10)
_NS = 10


class PayloadEstimate(NamedTuple):
    """The current payload estimate.

    Attributes:
        mass: payload mass [kg], within ``[0, max_mass]``.
        std: its statistical spread, one standard deviation [kg].
        converged: the filters have settled, at least ``n_c`` samples (see the module
            docstring) went into the regression, and ``std`` is within the convergence
            bound.
    """

    mass: float
    std: float
    converged: bool


@njit
def _filter_step(X, u, h, w):
    """Advance every channel's low-pass ``ω²/(s+ω)²`` by ``h`` [s] with input ``u`` held.

    ``X`` (NCH, 2) holds each channel's filtered value and its time derivative.
    """
    e = math.exp(-w * h)
    p11, p12 = e * (1.0 + w * h), e * h
    p21, p22 = -e * w * w * h, e * (1.0 - w * h)
    g1, g2 = 1.0 - p11, e * w * w * h
    for i in range(X.shape[0]):
        x, xd = X[i, 0], X[i, 1]
        X[i, 0] = p11 * x + p12 * xd + g1 * u[i]
        X[i, 1] = p21 * x + p22 * xd + g2 * u[i]


@njit
def _regressors(mp0, mp1, X, mass, y, phi):
    """Rows q4, q5 at the filtered state ``X``: ``y = τ - Y0`` [N·m], ``phi = Y1`` [N·m/kg].

    ``mass`` [kg] decides the contact phase (the weight the front spring must carry).
    """
    q = np.zeros(5)
    qd = np.zeros(5)
    qdd = np.zeros(5)
    q3, v3, a3 = X[0, 0], X[3, 0], X[3, 1]
    q[1], q[2], q[3], q[4] = mp0[_X0], q3, X[1, 0], X[2, 0]
    qd[2], qd[3], qd[4] = v3, X[4, 0], X[5, 0]
    qdd[2], qdd[3], qdd[4] = a3, X[4, 1], X[5, 1]
    l3 = mp0[_AR] + mp0[_AF]
    s3, c3 = math.sin(q3), math.cos(q3)
    # estimate_base's rule; one spring alone holds the pivot edge still
    lifted = lifted_edge(mp0, s3, (mp0[_M3] + mp0[_M4] + mp0[_M5] + mass) * mp0[_G])
    phase = 2 if lifted == REAR_UP else 1
    if lifted == EDGES_DOWN:
        kappa = mp0[_K2] / (mp0[_K1] + mp0[_K2])
        qd[1] = -kappa * l3 * c3 * v3
        qdd[1] = -kappa * l3 * (c3 * a3 - s3 * v3 * v3)
    M0, M1 = np.empty((5, 5)), np.empty((5, 5))
    h0, h1 = np.empty(5), np.empty(5)
    dynamics_terms(mp0, q, qd, phase, M0, h0)
    dynamics_terms(mp1, q, qd, phase, M1, h1)
    for r in range(2):
        i = 3 + r
        t0, t1 = h0[i], h1[i]
        for k in range(1, 5):
            t0 += M0[i, k] * qdd[k]
            t1 += M1[i, k] * qdd[k]
        y[r] = X[6 + r, 0] - t0
        phi[r] = t1 - t0


@njit
def _update(
    S, X, u, stamp, mp0, mp1, hp, stops, wt, w, memory, max_gap, max_mass, prior_mass, prior_info
):
    """One sample ``u`` (NCH,) at ``stamp`` [s] into the filters ``X`` and the state ``S``."""
    h = stamp - S[_S_LAST]
    S[_S_LAST] = stamp
    settle = 6.0 / w
    # a cylinder within the margin of a stroke end: its row waits until the filter forgot it
    for j in range(2):
        length, _ = cylinder_state(hp, j, u[1 + j])
        if length < stops[j, 0] or length > stops[j, 1]:
            S[_S_MASK4 + j] = stamp + settle
    if not h <= max_gap:  # first sample, or a gap: restart the filters from this sample
        for i in range(X.shape[0]):
            X[i, 0], X[i, 1] = u[i], 0.0
        S[_S_SETTLED] = stamp + settle
        return
    _filter_step(X, u, h, w)
    S[_S_DT] = h
    if stamp < S[_S_SETTLED]:
        return
    y, phi = np.empty(2), np.empty(2)
    _regressors(mp0, mp1, X, min(max(S[_S_MASS], 0.0), max_mass), y, phi)
    a, b, used = 0.0, 0.0, 0
    for r in range(2):
        if stamp >= S[_S_MASK4 + r]:
            a += wt[r] * phi[r] * phi[r]
            b += wt[r] * phi[r] * y[r]
            used += 1
    if used == 0:
        return
    lam = math.exp(-h / memory)
    S[_S_A] = lam * S[_S_A] + a
    S[_S_B] = lam * S[_S_B] + b
    S[_S_MASS] = (S[_S_B] + prior_info * prior_mass) / (S[_S_A] + prior_info)
    # the residuals (of the updated estimate: the prior's own misfit is no sensor noise),
    # weighted over the same window, the exact mean while it fills
    res = 0.0
    for r in range(2):
        if stamp >= S[_S_MASK4 + r]:
            e = y[r] - phi[r] * S[_S_MASS]
            res += wt[r] * e * e
    S[_S_N] = lam * S[_S_N] + 1.0
    S[_S_RES] += (res / used - S[_S_RES]) / S[_S_N]


class PayloadEstimator:
    """Recursive least-squares payload estimator on the arm's inverse dynamics.

    Feed it every joint-state sample (designed for 100 Hz) with the base pitch of the same
    instant; read :meth:`estimate` whenever needed.

    Args:
        model: the machine; its payload is the prior mean unless ``prior_mass`` is given.
        max_mass: upper bound of the estimate [kg]; comfortably above the loads the machine
            is made for (the scenarios carry 2–8 t).
        prior_mass: prior mean [kg]; default: the model's payload.
        prior_std: prior spread [kg]; default: ``max_mass`` (next to uninformative).
        memory: forgetting time constant [s]: data this old weigh ``1/e``; sets how fast a
            new load is picked up.
        bandwidth: ω of the filters [rad/s]; the estimate lags by ``2/ω``.
        torque_std: assumed per-sample noise of τ4, τ5 [N·m] (the rows' weights).
        end_margin: a row is left out while its cylinder is within this of a stroke end [m].
        converged_std: ``converged`` needs ``std <= max(converged_std, converged_rel · mass)``
            [kg].
        converged_rel: relative part of that bound [1].
        max_gap: a gap between samples longer than this [s] restarts the filters.

    Raises:
        ModelError: a setting is non-finite or out of range.
    """

    def __init__(
        self,
        model: LogLoaderModel,
        *,
        max_mass: float = 15000.0,
        prior_mass: float | None = None,
        prior_std: float | None = None,
        memory: float = 1.0,
        bandwidth: float = 40.0,
        torque_std: tuple[float, float] = (3.0e3, 1.0e3),
        end_margin: float = 0.01,
        converged_std: float = 100.0,
        converged_rel: float = 0.05,
        max_gap: float = 0.2,
    ) -> None:
        """Set up the estimator at its prior (see the class docstring for the arguments)."""
        prior_mass = model.params.payload_mass if prior_mass is None else float(prior_mass)
        prior_std = max_mass if prior_std is None else float(prior_std)
        positive = {"max_mass": max_mass, "prior_std": prior_std, "memory": memory,
                    "bandwidth": bandwidth, "torque_std[0]": torque_std[0],
                    "torque_std[1]": torque_std[1], "converged_std": converged_std,
                    "converged_rel": converged_rel, "max_gap": max_gap}  # fmt: skip
        for name, v in positive.items():
            if not (math.isfinite(v) and v > 0.0):
                raise ModelError(f"payload estimator: {name} must be finite and > 0, got {v!r}")
        if not (math.isfinite(end_margin) and end_margin >= 0.0):
            raise ModelError(f"payload estimator: end_margin must be >= 0, got {end_margin!r}")
        if not (math.isfinite(prior_mass) and 0.0 <= prior_mass <= max_mass):
            raise ModelError(f"payload estimator: prior_mass must be in [0, {max_mass}] kg, "
                             f"got {prior_mass!r}")  # fmt: skip
        self.model = model
        self.max_mass = float(max_mass)
        self.prior_mass = prior_mass
        self.prior_std = prior_std
        self.memory = float(memory)
        self.bandwidth = float(bandwidth)
        self.converged_std = float(converged_std)
        self.converged_rel = float(converged_rel)
        self.max_gap = float(max_gap)
        self._mp0 = LogLoaderModel(model.params, payload_mass=0.0).mp
        self._mp1 = LogLoaderModel(model.params, payload_mass=1.0).mp
        self._hp = model.hp
        cyl = (model.hydraulics.boom, model.hydraulics.stick)
        lo = [c.retracted_length + end_margin for c in cyl]
        hi = [c.retracted_length + c.stroke - end_margin for c in cyl]
        self._stops = np.column_stack([lo, hi])
        self._wt = 1.0 / np.asarray(torque_std, dtype=float) ** 2
        self._X = np.zeros((NCH, 2))
        self._u = np.empty(NCH)
        self._S = np.empty(_NS)
        self._resets = 0
        self.reset()

    @property
    def delay(self) -> float:
        """Low-frequency group delay of the filters, ``2/ω`` [s]."""
        return 2.0 / self.bandwidth

    @property
    def rejected(self) -> int:
        """Number of samples skipped as bad since the last :meth:`reset`."""
        return self._rejected

    @property
    def resets(self) -> int:
        """How often :meth:`heal` found the state broken and reset it (since construction)."""
        return self._resets

    def heal(self) -> str:
        """Reset the estimator if its state is non-finite or absurd; why, or '' if sound.

        Sound means: finite filters and sums, a non-negative information ``a``, a finite
        spread, and a raw estimate ``m̂`` within ``[-max_mass, 2 max_mass]`` (the reported mass
        is clipped to ``[0, max_mass]``; a raw value that far outside comes from inputs no
        payload explains, and the sums that made it would take minutes to forget). Inputs
        are range-checked at the monitor's door, so this is the second line: a reset costs
        the estimate (back to the prior, not converged) rather than leaving it broken.
        """
        S = self._S
        core = S[[_S_A, _S_B, _S_MASS, _S_RES, _S_N, _S_DT]]
        if not (np.isfinite(self._X).all() and np.isfinite(core).all()):
            reason = "non-finite state"
        elif S[_S_A] < 0.0:
            reason = f"negative information {S[_S_A]!r}"
        elif not -self.max_mass <= S[_S_MASS] <= 2.0 * self.max_mass:
            reason = (f"raw estimate {S[_S_MASS]:.4g} kg outside "
                      f"[{-self.max_mass:.0f}, {2.0 * self.max_mass:.0f}] kg")  # fmt: skip
        elif not math.isfinite(self.estimate().std):
            reason = "non-finite spread"
        else:
            return ""
        self._resets += 1
        self.reset()
        return f"payload estimate reset ({reason})"

    def reset(self) -> None:
        """Forget all data (back to the prior) and empty the filters."""
        self._S[:] = 0.0
        self._S[_S_LAST] = -math.inf
        self._S[_S_SETTLED] = math.inf
        self._S[_S_DT] = 0.01
        self._S[_S_MASS] = self.prior_mass
        self._X[:] = 0.0
        self._rejected = 0

    def update(self, stamp: float, q4: float, q5: float, qd4: float, qd5: float,
               tau4: float, tau5: float, pitch: float, pitch_rate: float) -> bool:  # fmt: skip
        """Take one sample; return ``False`` if it was skipped as bad.

        Args:
            stamp: sample time [s], increasing.
            q4: boom angle [rad].
            q5: stick angle [rad].
            qd4: boom rate [rad/s].
            qd5: stick rate [rad/s].
            tau4: boom joint effort from the cylinder pressures [N·m].
            tau5: stick joint effort likewise [N·m].
            pitch: base pitch q3 [rad, nose up].
            pitch_rate: its rate [rad/s].

        A sample with a non-finite value or a stamp not after the previous one is skipped and
        changes nothing. After the first sample or a gap longer than ``max_gap`` the filters
        restart from the sample and the regression waits ``6/ω`` for them to settle.
        """
        x = self._u
        x[0], x[1], x[2], x[3], x[4], x[5], x[6], x[7] = (pitch, q4, q5, pitch_rate, qd4,
                                                          qd5, tau4, tau5)  # fmt: skip
        if not (math.isfinite(stamp) and stamp > self._S[_S_LAST] and np.isfinite(x).all()):
            self._rejected += 1
            return False
        _update(self._S, self._X, x, stamp, self._mp0, self._mp1, self._hp, self._stops,
                self._wt, self.bandwidth, self.memory, self.max_gap, self.max_mass,
                self.prior_mass, self.prior_std**-2)  # fmt: skip
        return True

    def estimate(self) -> PayloadEstimate:
        """The payload now: mass [kg] in ``[0, max_mass]``, its spread [kg], converged."""
        S = self._S
        mass = min(max(float(S[_S_MASS]), 0.0), self.max_mass)
        n_c = max(1.0, 4.0 / (self.bandwidth * S[_S_DT]))
        std = 1.0 / math.sqrt(S[_S_A] / (max(S[_S_RES], 1.0) * n_c) + self.prior_std**-2)
        bound = max(self.converged_std, self.converged_rel * mass)
        # converged also needs one correlation length of data: fewer say nothing of s²
        ok = S[_S_LAST] >= S[_S_SETTLED] and S[_S_N] >= n_c and std <= bound
        return PayloadEstimate(mass, std, bool(ok))


def pressure_torques(model: LogLoaderModel, q4: float, q5: float,
                     h: np.ndarray) -> tuple[float, float]:  # fmt: skip
    """Joint efforts as pressure sensors give them: ``(p_A A_A - p_B A_B) · L'(q)`` [N·m].

    Unlike the simulator's cylinder torques these leave out the seal friction and the
    end-of-stroke cushion, which no pressure sees.

    Args:
        model: the machine (its hydraulics).
        q4: boom angle [rad].
        q5: stick angle [rad].
        h: hydraulic state (6,) (:mod:`tipover_core.hydraulics`), pressures [Pa].

    Returns:
        ``(tau4, tau5)`` [N·m].
    """
    out = []
    for j, fn in enumerate((model.hydraulics.boom, model.hydraulics.stick)):
        _, arm = cylinder_state(model.hp, j, q4 if j == 0 else q5)
        out.append((h[3 * j + 1] * fn.cap_area - h[3 * j + 2] * fn.rod_area) * arm)
    return out[0], out[1]


__all__ = ["PayloadEstimate", "PayloadEstimator", "pressure_torques"]
