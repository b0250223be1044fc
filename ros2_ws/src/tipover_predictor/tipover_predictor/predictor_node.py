"""Predictor node ``tipover_predictor``: joint states and base pitch in, margins and alerts out.

Subscribes ``/joint_states``, the base pitch from ``/base/imu`` or ``/base/state``
(``pitch_source``: ``imu`` | ``base_state``, :mod:`tipover_predictor.pitch_sources`) and
``/valves/boom``, ``/valves/stick``, and hands them to a ``tipover_core.loop.PredictorLoop``,
which decides the cycles (the same loop the offline evaluation of a bag drives): each joint
state whose stamp crosses the next point of a ``1/rate_hz`` grid runs one cycle at that stamp,
and a steady timer runs STALE cycles while joint states stop by the node clock (simulated with
``use_sim_time``), or while that clock is behind them (it went back). The timers are steady so
that a clock that stands still (the simulator stopped, or ``use_sim_time`` switched on with no
``/clock``) cannot silence them, and that clock counts on in steady time while it stands
(:mod:`tipover_ros.running_clock`): the inputs then go STALE as they would on a running clock.
That running clock is also the monitor's arrival clock: an input stamped far ahead of it is
rejected. It publishes
``/tipover/margin`` (StabilityMargin, stamped with the joint state it answers),
``/tipover/alert`` (TipoverAlert, latched: on every level change and every
``alert_heartbeat_s``) and, at 1 Hz, ``/diagnostics`` in diagnostic_updater's conventions
(:mod:`tipover_ros.diagnostics`, hardware id ``log_loader``): ``tipover_predictor: tip-over
prediction`` (the latest cycle) and a frequency status per input topic (at least ``rate_hz``
for joint states and pitch, ``1/deadman_s`` for each valve) and for ``/tipover/margin``
(``rate_hz`` within 10 %). Alert levels are defined in
``tipover_core.alerts``. It takes inputs once ``/tipover/margin`` has ``min_subscribers``
subscribers (default 0: at once; see :mod:`tipover_ros.subscriber_gate`), so that a recorder
holds its answers from the first.

Parameters: ``tipover_core.monitor_params`` (table: ``docs/parameters.md``).
Run: ``python -m tipover_predictor.predictor_node --ros-args -p horizon_s:=3.0``.
"""

from __future__ import annotations

import math
import os
import sys
import time
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from sensor_msgs.msg import JointState

from tipover_core.errors import StateError
from tipover_core.frames import FUNCTION_NAMES
from tipover_core.loop import Cycle, PredictorLoop
from tipover_core.monitor import Monitor, MonitorConfig, MonitorOutput
from tipover_core.monitor_config import MONITOR_KEYS
from tipover_core.scenarios import build_machine
from tipover_msgs_sim.msg import StabilityMargin, TipoverAlert, ValveCommand
from tipover_predictor import messages, parameters
from tipover_predictor.bags.topics import node_topic
from tipover_predictor.pitch_sources import PITCH_SOURCES
from tipover_ros import convert, qos
from tipover_ros.diagnostics import FrequencyStatus, Updater
from tipover_ros.node_support import run_node, subscribe_valves
from tipover_ros.running_clock import RunningClock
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
        # reliable inputs are the publishers' own profile (qos.STATE)
        self._sensor_qos = (qos.STATE if params["sensor_reliability"] == "reliable"
                            else qos.SENSOR_INPUT)  # fmt: skip
        self._time = RunningClock(self._now, time.monotonic)
        self._last: MonitorOutput | None = None
        self._pub_margin = self.create_publisher(StabilityMargin, "tipover/margin", qos.MARGIN)
        self._pub_alert = self.create_publisher(TipoverAlert, "tipover/alert", qos.ALERT)
        self._pub_diag = self.create_publisher(DiagnosticArray, "/diagnostics", qos.DIAGNOSTICS)
        self._diagnostics, self._rates = self._diagnostic_tasks(monitor.config)
        # inputs once the answers have their audience: a recorder then holds every answer
        # from the first, and with it the inputs the payload estimate took (evaluate --inputs
        # recorded); the sources wait in turn for this node's subscriptions
        self._gate = SubscriberGate.declared(self, [self._pub_margin], 0, "of /tipover/margin")
        steady = Clock(clock_type=ClockType.STEADY_TIME)  # no /clock runs before the inputs
        self._gate_timer = self.create_timer(0.02, self._open_inputs, clock=steady)
        self._open_inputs()
        self._logged = (0, 0)  # estimator resets and skipped cycles already logged
        # the inputs' full names (a namespace moves them), for the publisher counts
        self._input_topics = tuple(
            self.resolve_topic_name(t) for t in ("joint_states", node_topic(self._pitch_topic))
        )
        self._skip_log = -math.inf  # monotonic time of the last skipped-cycles line [s]
        self._test_sleep = float(os.environ.get("TIPOVER_TEST_CYCLE_SLEEP_S", "0"))
        self.create_timer(1.0 / monitor.config.rate, self._on_cycle, clock=steady)
        self.create_timer(1.0, self._on_diagnostics, clock=steady)

    def _diagnostic_tasks(
        self, config: MonitorConfig
    ) -> tuple[Updater, dict[str, FrequencyStatus]]:
        """The /diagnostics tasks and the frequency status of each topic, by topic name."""
        updater = Updater(self.get_name(), "log_loader")
        updater.add("tip-over prediction", self._prediction_status)
        start = self._time.now()
        expected = {
            "joint_states": config.rate,
            node_topic(self._pitch_topic): config.rate,
            "valves/boom": 1.0 / config.deadman,
            "valves/stick": 1.0 / config.deadman,
        }
        rates = {t: FrequencyStatus(f, start=start) for t, f in expected.items()}
        rates["tipover/margin"] = FrequencyStatus(config.rate, config.rate, start=start)
        for topic, rate in rates.items():
            updater.add(f"{self.resolve_topic_name(topic)} topic status", rate)
        return updater, rates

    def _prediction_status(self, now: float) -> DiagnosticStatus:
        if self._last is None:
            return DiagnosticStatus(level=DiagnosticStatus.STALE, message="no cycle yet")
        status = messages.prediction_status(self._last)
        health = {"estimator_resets": str(self._last.health.resets),
                  "estimator_last_reset": self._last.health.last,
                  "cycles_skipped": str(self.loop.skipped),
                  "input_lag_s": f"{self.monitor.inputs.lag:.6g}"}  # fmt: skip
        status.values += [KeyValue(key=k, value=v) for k, v in health.items()]
        return status

    @property
    def monitor(self) -> Monitor:
        """The core monitor the loop drives."""
        return self.loop.monitor

    def _reject(self, source: str, err: StateError) -> None:
        self.get_logger().warning(f"bad input: {err}", throttle_duration_sec=1.0)

    def _received(self) -> float | None:
        """The node clock for the monitor's arrival checks; ``None`` before it has run at all.

        It counts on while it stands (:mod:`tipover_ros.running_clock`): inputs stamped on a
        clock the node no longer follows (``use_sim_time`` switched on with no ``/clock``) are
        then far ahead of it, and rejected.
        """
        now = self._time.now()
        return now if now > 0.0 else None

    def _on_joint_state(self, msg: JointState, info: dict | None = None) -> None:
        self._rates["joint_states"].tick()
        # wall time it sat in the queue (the rmw stamps reception on the system clock)
        queued = 0.0 if info is None else (time.time_ns() - info["received_timestamp"]) * 1e-9
        if self._test_sleep > 0.0:
            time.sleep(self._test_sleep)
        fields = convert.joint_state_fields(msg)
        cycles = self.loop.on_joint_state(*fields, received=self._received(), queued=queued)
        self._publish(cycles)

    def _on_pitch(self, msg: Any) -> None:
        self._rates[node_topic(self._pitch_topic)].tick()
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
                                 self._sensor_qos)  # fmt: skip
        pitch_topic = node_topic(self._pitch_topic)
        self.create_subscription(self._pitch_type, pitch_topic, self._on_pitch, self._sensor_qos)
        subscribe_valves(self, ValveCommand, self._on_valve)

    def _on_valve(self, function: int, msg: ValveCommand) -> None:
        self._rates[f"valves/{FUNCTION_NAMES[function]}"].tick()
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
        """Timer: report STALE while no (valid) joint state comes, or the clock went back.

        Also a rejected input for each input topic with more than one publisher.
        """
        if self._gate_timer is None:  # subscribed: a second publisher would be mixed in
            for topic in self._input_topics:
                self.loop.on_publishers(topic, self.count_publishers(topic))
        now = self._time.now()
        if not self._time.ran:
            return  # a clock that never ran (no /clock yet): no cycle time to report at
        if self._time.stopped_for() > self.monitor.config.stale:
            self.get_logger().warning(
                f"the node clock has stood at {self._now():.3f} s for "
                f"{self._time.stopped_for():.1f} s (use_sim_time and no /clock?)",
                throttle_duration_sec=5.0,
            )
        self._publish(self.loop.on_clock(now))

    def _publish(self, cycles: list[Cycle]) -> None:
        for c in cycles:
            self._pub_margin.publish(messages.stability_margin(c.out, c.time))
            self._rates["tipover/margin"].tick()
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
        self._pub_diag.publish(self._diagnostics.array(self._time.now(), self._now()))


def main(args: list[str] | None = None) -> int:
    """Run the predictor until Ctrl-C or shutdown; 1 on bad parameters."""
    return run_node(PredictorNode, args, params=("tipover_predictor", "predictor.yaml"))


if __name__ == "__main__":
    sys.exit(main())
