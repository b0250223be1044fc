"""The monitor's estimates at a cycle: the payload in use, and the state with its margins now.

Unless a payload is given, it is estimated online from the joint efforts and the arm's motion
(:mod:`tipover_core.payload`); the joint states since the last cycle are fed to it at the cycle
(:func:`update_payload`), each with the base pitch at its stamp, so that its inputs are the
cycle's. The full state is estimated from the joint state and the base pitch
(:mod:`tipover_core.estimate`), and the current margins follow from that state and its
accelerations (:mod:`tipover_core.stability`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tipover_core.estimate import estimate_base, estimate_hydraulics, gravity_torques
from tipover_core.model import LogLoaderModel
from tipover_core.monitor_config import MonitorConfig
from tipover_core.monitor_inputs import MonitorInputs
from tipover_core.params import MP
from tipover_core.payload import PayloadEstimator
from tipover_core.planar import (
    body_inertias,
    body_masses,
    body_state,
    edge_points,
    forward_dynamics_checked,
    suspension,
)
from tipover_core.stability import N_MARGINS, Margins, margins_kernel


def update_payload(payload: PayloadEstimator, inputs: MonitorInputs) -> None:
    """Feed the joint states with efforts since the last cycle to the payload estimate.

    Each goes with the base pitch at its stamp (done at the cycle so that its inputs are the
    cycle's).
    """
    for stamp, q, qd, eff in inputs.take_efforts():
        if inputs.pitch is not None:
            _, pitch, rate = inputs.pitch_at(stamp)
            payload.update(stamp, q[0], q[1], qd[0], qd[1], eff[0], eff[1], pitch, rate)


def payload_in_use(config: MonitorConfig, model: LogLoaderModel,
                   payload: PayloadEstimator) -> tuple[float, float, float]:  # fmt: skip
    """Payload in use [kg], its std [kg] (0 when given), and the hypotheses' half-width [kg]."""
    if config.payload is not None:
        mass, std = config.payload, 0.0
        half = max(50.0, config.payload_band * mass)
    else:
        est = payload.estimate()
        std = est.std
        if est.converged:
            mass, half = est.mass, max(50.0, 0.02 * est.mass, 2.0 * std)
        else:
            # until the estimate has settled, the machine's nominal payload and the band of a
            # given payload (a wide 2σ would put every hypothesis far off)
            mass = model.params.payload_mass
            half = max(50.0, config.payload_band * mass)
    return mass, std, half


@dataclass(frozen=True)
class StateEstimate:
    """The machine's state at a cycle and its margins now.

    Attributes:
        q: coordinates, shape (5,) (see :mod:`tipover_core.frames`).
        qd: their rates, shape (5,).
        h: hydraulic state (``estimate_hydraulics``).
        phase: contact phase.
        margins: current margins.
        edge_forces: rear, front edge forces [N].
        edge_lift: rear, front edge lift above the springs' natural length [m].
    """

    q: np.ndarray
    qd: np.ndarray
    h: np.ndarray
    phase: int
    margins: Margins
    edge_forces: tuple[float, float]
    edge_lift: tuple[float, float]


def estimate_state(mp: np.ndarray, model: LogLoaderModel, joint: tuple, pitch: float,
                   pitch_rate: float, u: tuple[float, float],
                   back: float) -> StateEstimate:  # fmt: skip
    """The state from a joint state, the base pitch and the valve commands in force.

    Args:
        mp: packed parameters of the nominal model (payload in use).
        model: the machine (its hydraulic parameters).
        joint: stamp [s], q4 q5 [rad], their rates [rad/s], efforts [N·m] or ``None``.
        pitch: base pitch q3 [rad] at the joint state's stamp.
        pitch_rate: its rate q̇3 [rad/s].
        u: spool openings in force, boom and stick [1].
        back: holding back pressure [Pa].
    """
    _, qa, qda, effort = joint
    q, qd, phase = estimate_base(mp, qa[0], qa[1], qda[0], qda[1], pitch, pitch_rate)
    h = estimate_hydraulics(mp, model.hp, q, phase, effort, u, back)
    tau = np.zeros(5)
    tau[3:] = effort if effort is not None else gravity_torques(mp, q, phase)
    _, qdd = forward_dynamics_checked(mp, q, qd, tau, phase)
    cur, forces, heights = current_margins(mp, q, qd, qdd, phase)
    x0 = mp[MP.x0]
    lift = (max(0.0, heights[0] - x0), max(0.0, heights[1] - x0))
    return StateEstimate(q, qd, h, phase, cur, forces, lift)


def current_margins(mp: np.ndarray, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray,
                    phase: int) -> tuple[Margins, tuple[float, float],
                                         tuple[float, float]]:  # fmt: skip
    """Current margins, edge forces (rear, front) [N] and edge heights [m]."""
    pos, acc, alpha = np.empty((4, 2)), np.empty((4, 2)), np.empty(4)
    body_state(mp, q, qd, qdd, phase, pos, acc, alpha)
    edges = np.empty((2, 2))
    edge_points(mp, q, phase, edges)
    m = body_masses(mp)
    present = m > 0.0  # an empty grapple carries no payload body
    # the kernel without the public wrapper's checks: every input here was checked finite on
    # arrival, and these arrays come from the compiled kinematics
    buf = np.empty(N_MARGINS)
    margins_kernel(m[present], pos[present], acc[present], body_inertias(mp)[present],
                   alpha[present], edges[0], edges[1], float(mp[MP.g]), buf)  # fmt: skip
    cur = Margins.from_array(buf)
    tau_s, e = np.empty(5), np.empty(4)
    suspension(mp, q, qd, phase, tau_s, e)
    return cur, (float(e[2]), float(e[3])), (float(e[0]), float(e[1]))
