"""Predictor node ``tipover_predictor``: joint states and base pitch in, margins and alerts out.

Subscribes ``/joint_states``, the base pitch from ``/base/imu`` or ``/base/state``
(``pitch_source``: ``imu`` | ``base_state``, :mod:`tipover_predictor.pitch_sources`) and
``/valves/boom``, ``/valves/stick``, and hands them to a ``tipover_core.loop.PredictorLoop``,
which decides the cycles (the same loop the offline evaluation of a bag drives): each joint
state whose stamp crosses the next point of a ``1/rate_hz`` grid runs one cycle at that stamp,
and a timer on the node clock (simulated with ``use_sim_time``) runs STALE cycles while joint
states stop, or while the clock is behind them (it went back). The node clock is also the
monitor's arrival clock: an input stamped far ahead of it is rejected. It publishes
``/tipover/margin`` (StabilityMargin, stamped with the joint state it answers),
``/tipover/alert`` (TipoverAlert, latched: on every level change and every
``alert_heartbeat_s``) and, at 1 Hz, ``/diagnostics``. Alert levels are defined in
``tipover_core.alerts``. It takes inputs once ``/tipover/margin`` has ``min_subscribers``
subscribers (default 0: at once; see :mod:`tipover_ros.subscriber_gate`), so that a recorder
holds its answers from the first.

The publishers on ``/joint_states`` and the pitch topic are counted each timer cycle and handed
to the loop: more than one (two machines mixed on one topic) is STALE naming the topic and the
count. (rclpy Jazzy's message info carries no publisher GID, so the count comes from the
graph.) The node
measures how long each joint state waited in its queue (the message info's reception time
against the wall clock) and hands it to the loop: beyond ``stale_s`` the loop reports STALE.
Estimator resets and grid points that passed without a cycle are logged once each and put on
``/diagnostics`` (keys ``estimator_resets``, ``estimator_last_reset``, ``cycles_skipped``,
``input_lag_s``). ``TIPOVER_TEST_CYCLE_SLEEP_S`` (environment, tests only) sleeps that long
in every joint-state callback, to make the node fall behind on purpose.

Parameters: ``tipover_core.monitor_params`` (table: ``docs/parameters.md``).
Run: ``python -m tipover_predictor.predictor_node --ros-args -p horizon_s:=3.0``.
"""

from __future__ import annotations

import math
import os
import sys
import time
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray, KeyValue
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from sensor_msgs.msg import JointState

from tipover_core.errors import StateError
from tipover_core.loop import Cycle, PredictorLoop
from tipover_core.monitor import Monitor, MonitorConfig, MonitorOutput
from tipover_core.monitor_config import MONITOR_KEYS
from tipover_core.scenarios import build_machine
from tipover_msgs_sim.msg import StabilityMargin, TipoverAlert, ValveCommand
from tipover_predictor import messages, parameters
from tipover_predictor.bags.topics import node_topic
from tipover_predictor.pitch_sources import PITCH_SOURCES
from tipover_ros import convert, qos
from tipover_ros.node_support import run_node, subscribe_valves
from tipover_ros.subscriber_gate import SubscriberGate

SKIP_LOG_S = 5.0
"""Shortest wall time between two log lines about skipped cycles [s]."""


class PredictorNode(Node):
    """The tip-over monitor as a ROS node (parameters: see ``config/predictor.yaml``)."""

    def __init__(self, **kwargs) -> None:
        """Build the monitor from the parameters and wire the topics; ``kwargs`` go to ``Node``."""
        super().__init__("tipover_predictor", **kwargs)
        params = parameters.declare_all(self)
        model = build_machine(machine_yaml=params["machine_yaml"])
        monitor = Monitor(model, MonitorConfig.from_dict({k: params[k] for k in MONITOR_KEYS}))
        monitor.warm_up()  # compile or load the kernels before the first message
        self.loop = PredictorLoop(monitor, params["alert_heartbeat_s"], on_reject=self._reject)
        """The predictor loop this node feeds (public for tests and composition)."""
        self._pitch_topic, self._pitch_type, self._pitch_fields = PITCH_SOURCES[
            params["pitch_source"]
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
        self._logged = (0, 0)  # estimator resets and skipped cycles already logged
        # the inputs' full names (a namespace moves them), for the publisher counts
        self._input_topics = tuple(
            self.resolve_topic_name(t) for t in ("joint_states", node_topic(self._pitch_topic))
        )
        self._skip_log = -math.inf  # monotonic time of the last skipped-cycles line [s]
        self._test_sleep = float(os.environ.get("TIPOVER_TEST_CYCLE_SLEEP_S", "0"))
        self.create_timer(1.0 / monitor.config.rate, self._on_cycle)
        self.create_timer(1.0, self._on_diagnostics)

    @property
    def monitor(self) -> Monitor:
        """The core monitor the loop drives."""
        return self.loop.monitor

    def _reject(self, source: str, err: StateError) -> None:
        self.get_logger().warning(f"bad input: {err}", throttle_duration_sec=1.0)

    def _received(self) -> float | None:
        """The node clock for the monitor's arrival checks; ``None`` before ``/clock`` runs."""
        now = self._now()
        return now if now > 0.0 else None

    def _on_joint_state(self, msg: JointState, info: dict | None = None) -> None:
        # wall time it sat in the queue (the rmw stamps reception on the system clock)
        queued = 0.0 if info is None else (time.time_ns() - info["received_timestamp"]) * 1e-9
        if self._test_sleep > 0.0:
            time.sleep(self._test_sleep)
        fields = convert.joint_state_fields(msg)
        cycles = self.loop.on_joint_state(*fields, received=self._received(), queued=queued)
        self._publish(cycles)

    def _on_pitch(self, msg: Any) -> None:
        received = self._received()
        try:
            fields = self._pitch_fields(msg)
        except StateError as err:  # an IMU without a usable orientation
            self.loop.reject("pitch", err, received)
            return
        self.loop.on_pitch(*fields, received=received)

    def _open_inputs(self) -> None:
        """Subscribe to the inputs once the gate opens."""
        # None once opened: a timer call already under way when it was destroyed must not
        # subscribe a second time (every message would then arrive twice)
        if self._gate_timer is None or not self._gate.check(time.monotonic()):
            return
        self.destroy_timer(self._gate_timer)
        self._gate_timer = None
        self.create_subscription(JointState, "joint_states",
                                 lambda msg, info: self._on_joint_state(msg, info),
                                 qos.STATE)  # fmt: skip
        pitch_topic = node_topic(self._pitch_topic)
        self.create_subscription(self._pitch_type, pitch_topic, self._on_pitch, qos.STATE)
        subscribe_valves(self, ValveCommand, self._on_valve)

    def _on_valve(self, function: int, msg: ValveCommand) -> None:
        received = self._received()
        stamp = convert.stamp_or_arrival(msg.header.stamp, received)
        taken = self.loop.on_valves(stamp, function, msg.spool, received=received)
        deadman = self.monitor.config.deadman
        if taken and received is not None and received - stamp > deadman:
            # the machine's deadman counts from arrival, this node's from the stamp
            self.get_logger().warning(
                f"valve command stamped {received - stamp:.3f} s before it arrived "
                f"(deadman {deadman:.3f} s): counted as neutral; is its clock behind?",
                throttle_duration_sec=5.0,
            )

    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _on_cycle(self) -> None:
        """Timer: STALE while no (valid) joint state comes, or the clock went back.

        Also a rejected input for each input topic with more than one publisher.
        """
        if self._gate_timer is None:  # subscribed: a second publisher would be mixed in
            for topic in self._input_topics:
                self.loop.on_publishers(topic, self.count_publishers(topic))
        self._publish(self.loop.on_clock(self._now()))

    def _publish(self, cycles: list[Cycle]) -> None:
        for c in cycles:
            self._pub_margin.publish(messages.stability_margin(c.out, c.time))
            if c.alert:
                self._pub_alert.publish(messages.tipover_alert(c.out, c.time))
            self._last = c.out
        if cycles:
            self._log_health(cycles[-1].out)

    def _log_health(self, out: MonitorOutput) -> None:
        """Log each estimator reset once, and the cycles skipped since the last log line."""
        resets, skipped = out.health.resets, self.loop.skipped
        if resets > self._logged[0]:
            self.get_logger().warning(f"{out.health.last} (resets so far: {resets})")
        if skipped > self._logged[1] and time.monotonic() - self._skip_log >= SKIP_LOG_S:
            # one line per SKIP_LOG_S at most: a node behind its inputs must not log more
            self.get_logger().warning(f"{skipped - self._logged[1]} cycles unanswered: the node "
                                      f"fell behind its inputs (so far {skipped})")  # fmt: skip
            self._skip_log = time.monotonic()
            self._logged = (resets, skipped)
        self._logged = (resets, self._logged[1])

    def _on_diagnostics(self) -> None:
        if self._last is not None:
            diag = messages.diagnostics(self._last, self._now(), self.get_name(), "log_loader")
            health = {"estimator_resets": str(self._last.health.resets),
                      "estimator_last_reset": self._last.health.last,
                      "cycles_skipped": str(self.loop.skipped),
                      "input_lag_s": f"{self.monitor.inputs.lag:.6g}"}  # fmt: skip
            diag.status[0].values += [KeyValue(key=k, value=v) for k, v in health.items()]
            self._pub_diag.publish(diag)


def main(args: list[str] | None = None) -> int:
    """Run the predictor until Ctrl-C or shutdown; 1 on bad parameters."""
    return run_node(PredictorNode, args, params=("tipover_predictor", "predictor.yaml"))


if __name__ == "__main__":
    sys.exit(main())
