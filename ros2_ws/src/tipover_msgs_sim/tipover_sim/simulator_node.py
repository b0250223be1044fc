"""Simulator node ``tipover_simulator``: the log-loader driven by valve commands.

Subscribes ``valves/boom`` and ``valves/stick`` (ValveCommand); publishes at ``rate_hz``
(simulated time) ``joint_states``, ``base/state``, ``base/imu``, ``hydraulics/state`` and,
with ``publish_clock``, ``/clock``. Topic names are relative: in a namespace
(``--ros-args -r __ns:=/loader2``) they move with it, except the one ``/clock`` of the graph.
The machine is the scenario's (:func:`tipover_core.scenarios.build_machine`: ``machine_yaml``,
then the scenario's ``machine`` sections and payload); ``payload_kg`` and the suspension
parameters override it. Simulated time follows the steady wall clock, scaled by
``time_scale`` (which needs ``publish_clock``: other nodes then run on ``use_sim_time``). It
starts once ``joint_states`` and ``base/imu`` have ``min_subscribers`` subscribers each
(default 0: at once; see :mod:`tipover_ros.subscriber_gate`).
A function whose last valid command is older than ``deadman_s`` (simulated time) returns to 0.

Run: ``python -m tipover_sim.simulator_node --ros-args -p scenario:=pick_and_place``.
"""

from __future__ import annotations

import math
import sys

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import Imu, JointState

from tipover_core.errors import ModelError, TipoverError
from tipover_core.frames import FUNCTION_NAMES
from tipover_core.scenarios import build_machine, load_scenario
from tipover_core.stepper import MachineStepper
from tipover_msgs_sim.msg import BaseState, HydraulicState, ValveCommand
from tipover_ros import convert, qos
from tipover_ros.node_support import POSITIVE, declare, require, run_node, subscribe_valves
from tipover_ros.subscriber_gate import SubscriberGate
from tipover_sim import messages

_SUSPENSION = ("k_rear", "k_front", "b_rear", "b_front", "natural_length")


class SimulatorNode(Node):
    """The simulated machine as a ROS node (parameters: see ``config/simulator.yaml``)."""

    def __init__(self, **kwargs) -> None:
        """Build the machine from the parameters and wire the topics; ``kwargs`` go to ``Node``."""
        super().__init__("tipover_simulator", **kwargs)
        self.add_on_set_parameters_callback(
            require(
                {
                    "rate_hz": POSITIVE,
                    "time_scale": POSITIVE,
                    "deadman_s": POSITIVE,
                    "dt": (lambda v: 1e-5 <= v <= 5e-3, "a step in [1e-5, 5e-3] s"),
                    "payload_kg": (lambda v: v >= 0.0, "a mass >= 0 kg"),
                    "contact": (lambda v: v in ("compliant", "rigid"), "'compliant' or 'rigid'"),
                    **{name: POSITIVE for name in _SUSPENSION},
                }
            )
        )
        self._publish_clock = declare(self, "publish_clock", False, "publish /clock")
        self._scale = declare(self, "time_scale", 1.0, "simulated s per wall s (publish_clock)")
        if self._scale != 1.0 and not self._publish_clock:
            raise ModelError(f"time_scale={self._scale} needs publish_clock:=true")
        scenario_name = declare(self, "scenario", "", "scenario: machine, payload, initial pose")
        scenario = load_scenario(scenario_name) if scenario_name else None
        machine_yaml = declare(self, "machine_yaml", "", "machine YAML, empty: bundled")
        # the scenario's machine gives the defaults that explicit parameters override
        p = build_machine(scenario, machine_yaml).params
        overrides = {"payload_mass": declare(self, "payload_kg", p.payload_mass, "payload [kg]")}
        for name in _SUSPENSION:
            overrides[name] = declare(self, name, getattr(p.suspension, name), "suspension, SI")
        q4 = declare(self, "initial_boom", scenario.q4 if scenario else 0.9, "q4 at start [rad]")
        q5 = declare(self, "initial_stick", scenario.q5 if scenario else -2.2, "q5 [rad]")
        self._model = build_machine(scenario, machine_yaml, **overrides)
        contact = declare(self, "contact", "compliant", "compliant | rigid")
        dt = declare(self, "dt", 1e-3, "internal integration step [s]")
        # A throw-away step and snapshot compile the integrator and the derived quantities
        # (seconds with a cold numba cache) now, before simulated time starts, instead of on
        # the first tick.
        warm = MachineStepper(self._model, q4, q5, contact=contact, dt=dt)
        warm.advance(dt)
        warm.snapshot()
        self._stepper = MachineStepper(self._model, q4, q5, contact=contact, dt=dt)
        self._period = 1.0 / declare(self, "rate_hz", 100.0, "publishing rate, sim. time [Hz]")
        self._deadman = declare(self, "deadman_s", 0.2, "valve command timeout [s]")
        self._last_command = [-math.inf, -math.inf]  # simulated time of each valid command [s]
        self._pub_joints = self.create_publisher(JointState, "joint_states", qos.STATE)
        self._pub_base = self.create_publisher(BaseState, "base/state", qos.STATE)
        self._pub_imu = self.create_publisher(Imu, "base/imu", qos.STATE)
        self._pub_hydraulics = self.create_publisher(HydraulicState, "hydraulics/state", qos.STATE)
        # advertised only when published: a /clock publisher in the graph says "run on me"
        self._pub_clock = (
            self.create_publisher(ClockMsg, "/clock", qos.CLOCK) if self._publish_clock else None
        )
        # simulated time starts once the predictor's inputs have their audience
        self._gate = SubscriberGate.declared(
            self, [self._pub_joints, self._pub_imu], 0, "of joint states and IMU"
        )
        subscribe_valves(self, ValveCommand, self._on_valve)
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._start: tuple[float, float] | None = None  # (steady s, stamp of t = 0 [s])
        self._published_t = -math.inf  # simulation time of the last published state [s]
        self.create_timer(self._period / self._scale, self._on_timer, clock=self._steady)

    def _on_valve(self, function: int, msg: ValveCommand) -> None:
        u = self._stepper.valves
        u[function] = msg.spool
        try:
            self._stepper.set_valves(u)
        except TipoverError as err:
            topic = self.resolve_topic_name(f"valves/{FUNCTION_NAMES[function]}")
            self.get_logger().warning(f"rejected {topic}: {err}", throttle_duration_sec=1.0)
            return
        self._last_command[function] = self._stepper.t

    def _apply_deadman(self) -> None:
        """Return to neutral the spools whose last valid command is older than ``deadman_s``."""
        u = self._stepper.valves
        expired = [self._stepper.t - t > self._deadman for t in self._last_command]
        if any(e and v != 0.0 for e, v in zip(expired, u, strict=True)):
            self._stepper.set_valves([0.0 if e else v for e, v in zip(expired, u, strict=True)])

    def _on_timer(self) -> None:
        steady = self._steady.now().nanoseconds * 1e-9
        if self._start is None:
            if not self._gate.check(steady):
                return
            t0 = 0.0 if self._publish_clock else self.get_clock().now().nanoseconds * 1e-9
            self._start = (steady, t0)
        stepper = self._stepper
        target = (steady - self._start[0]) * self._scale
        # Catch up in periods, so that after a stall the deadman still acts on time.
        while target - stepper.t >= 0.5 * stepper.dt:
            self._apply_deadman()
            stepper.advance(min(target - stepper.t, self._period))
        if stepper.t <= self._published_t:
            return  # the timer fired early: nothing new, and a repeated stamp is no news
        self._published_t = stepper.t
        snap = stepper.snapshot()
        t = self._start[1] + snap.t
        if self._pub_clock is not None:
            self._pub_clock.publish(ClockMsg(clock=convert.s_to_stamp(t)))
        self._pub_joints.publish(convert.joint_state(snap, t))
        self._pub_base.publish(messages.base_state(snap, t, self._model))
        self._pub_imu.publish(convert.imu(snap, t, self._model.params.gravity))
        self._pub_hydraulics.publish(messages.hydraulic_state(snap, t))
        if snap.fell:
            self.get_logger().error("the machine has fallen over", throttle_duration_sec=5.0)


def main(args: list[str] | None = None) -> int:
    """Run the simulator until Ctrl-C or shutdown; 1 on bad parameters."""
    return run_node(SimulatorNode, args, params=("tipover_msgs_sim", "simulator.yaml"))


if __name__ == "__main__":
    sys.exit(main())
