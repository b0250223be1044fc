"""The simulator's own messages (``tipover_msgs_sim``) from a machine snapshot.

Pitch signs as in :mod:`tipover_ros.convert` (REP-103: nose down positive).
"""

from __future__ import annotations

import numpy as np

from tipover_core.frames import FUNCTION_NAMES, PHASE_REAR
from tipover_core.model import LogLoaderModel
from tipover_core.stepper import MachineSnapshot
from tipover_msgs_sim.msg import BaseState, HydraulicState, ValveCommand
from tipover_ros.convert import BASE_FRAME, header

_RATE_STEP = 1e-4  # [s] step of the central difference that gives the heave rate


def _heave(model: LogLoaderModel, q: np.ndarray, phase: int) -> float:
    rear, front = model.edge_heights(q, phase)
    return 0.5 * (rear + front)


def base_state(snap: MachineSnapshot, t: float, model: LogLoaderModel) -> BaseState:
    """The base on its supports (REP-103 pitch), with the heave rate from the model.

    The heave rate is the model's edge kinematics differentiated along ``q̇`` (central
    difference, exact to O(1e-8) m/s), since the snapshot holds heights, not their rates.
    """
    kin_phase = snap.phase if snap.phase else PHASE_REAR  # rigid phase 0 moves like phase 1
    h = _RATE_STEP * snap.qd
    heave_rate = (_heave(model, snap.q + h, kin_phase) - _heave(model, snap.q - h, kin_phase)) / (
        2 * _RATE_STEP
    )
    rear_height, front_height = snap.edge_heights
    return BaseState(
        header=header(t, BASE_FRAME),
        pitch=-float(snap.q[2]),
        pitch_rate=-float(snap.qd[2]),
        heave=0.5 * (rear_height + front_height),
        heave_rate=float(heave_rate),
        phase=int(snap.phase),
        rear_edge_height=float(rear_height),
        front_edge_height=float(front_height),
        rear_edge_force=float(snap.edge_forces[0]),
        front_edge_force=float(snap.edge_forces[1]),
        pivot_friction_force=float(snap.friction),
    )


def hydraulic_state(snap: MachineSnapshot, t: float) -> HydraulicState:
    """Spools [1], chamber pressures [Pa], cylinder forces [N] and lengths [m] per function."""
    return HydraulicState(
        header=header(t),
        name=list(FUNCTION_NAMES),
        spool=list(snap.spool),
        cap_pressure=list(snap.cap_pressure),
        rod_pressure=list(snap.rod_pressure),
        cylinder_force=list(snap.cylinder_force),
        cylinder_length=list(snap.cylinder_length),
    )


def valve_command(spool: float, t: float) -> ValveCommand:
    """Valve command of a normalized spool position [1] stamped ``t`` [s]."""
    return ValveCommand(header=header(t), spool=float(spool))
