"""Predictor node ``tipover_predictor``: joint states and base pitch in, margins and alerts out.

Subscribes ``/joint_states``, the base pitch from ``/base/imu`` or ``/base/state``
(``pitch_source``: ``imu`` | ``base_state``) and ``/valves/boom``, ``/valves/stick``. Each
joint state whose stamp crosses the next point of a ``1/rate_hz`` grid runs one cycle of
``tipover_core.monitor.Monitor`` at that stamp (so an offline replay of a bag computes the same
cycles), and a timer on the node clock (simulated with ``use_sim_time``) runs STALE cycles
while joint states stop, or while the clock is behind them (it went back). The node clock is
also the monitor's arrival clock: an input stamped far ahead of it is rejected. It publishes
``/tipover/margin`` (StabilityMargin, stamped with the joint state it answers),
``/tipover/alert`` (TipoverAlert, latched: on every level change and every
``alert_heartbeat_s``) and, at 1 Hz, ``/diagnostics``. Alert levels are defined in
``tipover_core.alerts``. It takes inputs once ``/tipover/margin`` has ``min_subscribers``
subscribers (default 0: at once; see :mod:`tipover_ros.subscriber_gate`), so that a recorder
holds its answers from the first.

Run: ``python -m tipover_predictor.predictor_node --ros-args -p horizon_s:=3.0``.
"""

from __future__ import annotations

import dataclasses
import math
import sys
import time

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from sensor_msgs.msg import Imu, JointState

from tipover_core.alerts import AlertThresholds
from tipover_core.errors import StateError
from tipover_core.monitor import Monitor, MonitorConfig, MonitorOutput
from tipover_core.scenarios import build_machine
from tipover_msgs_sim.msg import BaseState, StabilityMargin, TipoverAlert, ValveCommand
from tipover_predictor import messages
from tipover_ros import convert, qos
from tipover_ros.node_support import POSITIVE, declare, require, run_node, subscribe_valves
from tipover_ros.subscriber_gate import SubscriberGate

_CONFIG = {  # MonitorConfig key: (default, description)
    "horizon_s": (3.0, "prediction horizon [s]"),
    "rate_hz": (50.0, "prediction cycle rate [Hz]"),
    "stale_s": (0.2, "input age that gives STALE [s]"),
    "deadman_s": (0.2, "valve command age that counts as neutral [s]"),
    "payload_kg": (-1.0, "payload [kg]; negative or NaN: estimated online"),
    "rollout_max_step_s": (0.1, "longest rollout integration step [s]"),
    "rollout_rtol": (1e-6, "relative error tolerance of the rollout integration [1]"),
    "band_every": (3, "cycles between two hypothesis rollouts"),
    "payload_band": (0.05, "half-width of the payload hypotheses around a given payload [1]"),
    "suspension_band": (0.3, "relative stiffness and damping drop of the soft hypothesis [1]"),
}
_FRACTION = (lambda v: 0.0 <= v < 1.0, "a fraction in [0, 1)")
_PITCH = {
    "imu": (Imu, "base/imu", convert.pitch_from_imu),
    "base_state": (BaseState, "base/state", convert.pitch_from_base_state),
}


class PredictorNode(Node):
    """The tip-over monitor as a ROS node (parameters: see ``config/predictor.yaml``)."""

    def __init__(self, **kwargs) -> None:
        """Build the monitor from the parameters and wire the topics; ``kwargs`` go to ``Node``."""
        super().__init__("tipover_predictor", **kwargs)
        self.add_on_set_parameters_callback(
            require(
                {
                    **{k: POSITIVE for k in _CONFIG if not k.endswith(("_kg", "_band"))},
                    **{k: _FRACTION for k in _CONFIG if k.endswith("_band")},
                    "alert_heartbeat_s": POSITIVE,
                    "pitch_source": (lambda v: v in _PITCH, f"one of {sorted(_PITCH)}"),
                }
            )
        )
        cfg = {k: declare(self, k, d, doc) for k, (d, doc) in _CONFIG.items()}
        cfg["thresholds"] = {
            f.name: declare(self, f"thresholds.{f.name}", f.default, "see tipover_core.alerts")
            for f in dataclasses.fields(AlertThresholds)
        }
        model = build_machine(
            machine_yaml=declare(self, "machine_yaml", "", "machine YAML, empty: bundled")
        )
        self.monitor = Monitor(model, MonitorConfig.from_dict(cfg))
        """The core monitor this node feeds (public for tests and composition)."""
        self.monitor.warm_up()  # compile or load the kernels before the first message
        self._heartbeat = declare(self, "alert_heartbeat_s", 1.0, "alert republish period [s]")
        self._pitch_type, self._pitch_topic, self._pitch_fields = _PITCH[
            declare(self, "pitch_source", "imu", "imu | base_state")
        ]
        self._pub_margin = self.create_publisher(StabilityMargin, "tipover/margin", qos.MARGIN)
        self._pub_alert = self.create_publisher(TipoverAlert, "tipover/alert", qos.ALERT)
        self._pub_diag = self.create_publisher(DiagnosticArray, "/diagnostics", qos.DIAGNOSTICS)
        # inputs once the answers have their audience: a recorder then holds every answer
        # from the first, and with it the inputs the payload estimate took (evaluate --inputs
        # recorded); the sources wait in turn for this node's subscriptions
        self._gate = SubscriberGate.declared(self, [self._pub_margin], 0, "of /tipover/margin")
        steady = Clock(clock_type=ClockType.STEADY_TIME)  # no /clock runs before the inputs
        self._gate_timer = self.create_timer(0.02, self._open_inputs, clock=steady)
        self._open_inputs()
        self._last: MonitorOutput | None = None
        self._last_alert = -math.inf  # node-clock time of the last alert [s]
        self.create_timer(1.0 / self.monitor.config.rate, self._on_cycle)
        self.create_timer(1.0, self._on_diagnostics)

    def _reject(self, err: StateError) -> None:
        self.get_logger().warning(f"bad input: {err}", throttle_duration_sec=1.0)

    def _received(self) -> float | None:
        """The node clock for the monitor's arrival checks; ``None`` before ``/clock`` runs."""
        now = self._now()
        return now if now > 0.0 else None

    def _on_joint_state(self, msg: JointState) -> None:
        fields = convert.joint_state_fields(msg)
        try:
            self.monitor.on_joint_state(*fields, received=self._received())
        except StateError as err:
            self._reject(err)
            return
        # cycles follow the joint-state stamps (a grid of 1/rate_hz), so an offline replay
        # of the same messages computes the same cycles
        if self.monitor.cycle_due(fields[0]):
            self._cycle(fields[0])

    def _on_pitch(self, msg: Imu | BaseState) -> None:
        received = self._received()
        try:
            fields = self._pitch_fields(msg)
        except StateError as err:  # an IMU without a usable orientation
            self.monitor.reject_input(err, received)
            self._reject(err)
            return
        try:
            self.monitor.on_pitch(*fields, received=received)
        except StateError as err:
            self._reject(err)

    def _open_inputs(self) -> None:
        """Subscribe to the inputs once the gate opens."""
        # None once opened: a timer call already under way when it was destroyed must not
        # subscribe a second time (every message would then arrive twice)
        if self._gate_timer is None or not self._gate.check(time.monotonic()):
            return
        self.destroy_timer(self._gate_timer)
        self._gate_timer = None
        self.create_subscription(JointState, "joint_states", self._on_joint_state, qos.STATE)
        self.create_subscription(self._pitch_type, self._pitch_topic, self._on_pitch, qos.STATE)
        subscribe_valves(self, ValveCommand, self._on_valve)

    def _on_valve(self, function: int, msg: ValveCommand) -> None:
        try:
            received = self._received()
            stamp = convert.stamp_or_arrival(msg.header.stamp, received)
            self.monitor.on_valves(stamp, function, msg.spool, received=received)
            deadman = self.monitor.config.deadman
            if received is not None and received - stamp > deadman:
                # the machine's deadman counts from arrival, this node's from the stamp
                self.get_logger().warning(
                    f"valve command stamped {received - stamp:.3f} s before it arrived "
                    f"(deadman {deadman:.3f} s): counted as neutral; is its clock behind?",
                    throttle_duration_sec=5.0,
                )
        except StateError as err:
            self._reject(err)

    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _on_cycle(self) -> None:
        """Timer: report STALE while no (valid) joint state comes, or the clock went back."""
        now = self._now()
        if abs(now - self.monitor.last_joint_stamp) > self.monitor.config.stale:
            self._cycle(now)

    def _cycle(self, now: float) -> None:
        out = self.monitor.step(now)
        self._pub_margin.publish(messages.stability_margin(out, now))
        if out.changed or now - self._last_alert >= self._heartbeat:
            self._pub_alert.publish(messages.tipover_alert(out, now))
            self._last_alert = now
        self._last = out

    def _on_diagnostics(self) -> None:
        if self._last is not None:
            self._pub_diag.publish(
                messages.diagnostics(self._last, self._now(), self.get_name(), "log_loader")
            )


def main(args: list[str] | None = None) -> int:
    """Run the predictor until Ctrl-C or shutdown; 1 on bad parameters."""
    return run_node(PredictorNode, args, params=("tipover_predictor", "predictor.yaml"))


if __name__ == "__main__":
    sys.exit(main())
