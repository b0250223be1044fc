"""The ROS 2 nodes over real DDS, each in its own process (simulator, predictor, player).

The scenario runs are real time (the scenarios last 20-24 s): on this 2-core machine a
predictor on a 1.5x simulated clock fell to 77 % of its rate while the machine tipped (its
rollouts cost more then), so faster than real time is tested separately, with the machine at
rest. Figures measured here
are printed (run with ``-s`` to see them).
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from tipover_core.alerts import AlertLevel
from tipover_core.model import LogLoaderModel
from tipover_core.scenarios import load_scenario

pytestmark = [pytest.mark.ros, pytest.mark.slow]

RATE_HZ = 50.0  # the predictor's default cycle rate
STALE_S = 0.2  # the predictor's default staleness limit
DEADMAN_S = 0.2  # the simulator's default valve timeout
READY_TIMEOUT_S = 60.0  # first valid margin (includes numba compilation on a cold cache)
SRC = Path(__file__).resolve().parents[2] / "ros2_ws/src"


def _stamp(msg) -> float:
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


def _alert_qos():
    from rclpy.qos import QoSProfile

    from tipover_ros import qos

    # Same durability and reliability as the publisher, a deeper queue so none is missed.
    return QoSProfile(depth=50, reliability=qos.ALERT.reliability, durability=qos.ALERT.durability)


def _valid(margins):
    """The margins from the first non-STALE one on."""
    first = next(i for i, (_, m) in enumerate(margins) if m.level != AlertLevel.STALE)
    return [m for _, m in margins[first:]]


def _start_loop(launch, probe, scenario: str, **sim_params):
    """Simulator and predictor up, with valid margins: return the recordings."""
    from tipover_msgs_sim.msg import BaseState, StabilityMargin, TipoverAlert
    from tipover_ros import qos

    rec = {
        "margin": probe.record(StabilityMargin, "/tipover/margin", qos.MARGIN_ANY),
        "alert": probe.record(TipoverAlert, "/tipover/alert", _alert_qos()),
        "base": probe.record(BaseState, "/base/state", qos.STATE),
    }
    launch.start("simulator", "tipover_sim.simulator_node", scenario=scenario, **sim_params)
    launch.start("predictor", "tipover_predictor.predictor_node")
    ready = probe.spin_until(
        lambda: any(m.level != AlertLevel.STALE for _, m in rec["margin"]), READY_TIMEOUT_S
    )
    assert ready, f"no valid margin within {READY_TIMEOUT_S} s\n{launch.logs()}"
    return rec


def _play(launch, probe, scenario: str):
    """Run the whole scenario through simulator, predictor and player; return recordings."""
    rec = _start_loop(launch, probe, scenario)
    player = launch.start("player", "tipover_sim.scenario_player", scenario=scenario)
    duration = load_scenario(scenario).duration
    assert probe.spin_until(lambda: player.poll() is not None, duration + 30.0), launch.logs()
    assert player.returncode == 0, launch.logs()
    probe.spin_for(0.3)
    for name in ("simulator", "predictor"):
        assert launch.procs[name].poll() is None, f"{name} died\n{launch.logs()}"
    valid = _valid(rec["margin"])
    stamps = np.array([_stamp(m) for m in valid])
    rate = (len(valid) - 1) / (stamps[-1] - stamps[0])
    print(
        f"\n{scenario}: margin rate {rate:.2f} Hz over {stamps[-1] - stamps[0]:.1f} s, "
        f"largest gap {np.diff(stamps).max() * 1e3:.0f} ms, "
        f"{sum(m.level == AlertLevel.STALE for m in valid)} STALE cycles"
    )
    assert stamps[-1] - stamps[0] > duration, "margins did not cover the scenario"
    assert rate >= 0.9 * RATE_HZ
    # A loaded machine can stall every process for 300 ms (measured here), which rightly gives
    # STALE and then the release time; more than that is a broken pipeline.
    n_stale = sum(m.level == AlertLevel.STALE for m in valid)
    reasons = {a.reason for _, a in rec["alert"] if a.level == AlertLevel.STALE}
    assert n_stale <= 0.1 * len(valid), f"STALE in {n_stale} cycles: {reasons}"
    return rec, valid


def test_pick_and_place_warns_before_liftoff_and_danger_before_peak(launch, probe):
    rec, margins = _play(launch, probe, "pick_and_place")
    x0 = LogLoaderModel().params.suspension.natural_length
    bases = [b for _, b in rec["base"]]
    lifted = [
        _stamp(b)
        for b in bases
        if b.phase == b.PHASE_FRONT or b.rear_edge_force == 0.0 or b.rear_edge_height > x0
    ]
    assert lifted, "the rear edge never lifted: the scenario did not tip"
    t_liftoff = lifted[0]
    peak = max(bases, key=lambda b: b.pitch)  # REP-103: nose down (tipping forward) positive
    t_peak = _stamp(peak)
    alerts = [a for _, a in rec["alert"]]
    t_warning = min(_stamp(a) for a in alerts if a.level in (AlertLevel.WARNING, AlertLevel.DANGER))
    t_danger = min(_stamp(a) for a in alerts if a.level == AlertLevel.DANGER)
    print(
        f"first WARNING {t_liftoff - t_warning:.2f} s before rear-edge lift-off; first DANGER "
        f"{t_peak - t_danger:.2f} s before the peak pitch {math.degrees(peak.pitch):.1f} deg"
    )
    assert t_warning < t_liftoff
    assert t_danger < t_peak
    # The margin stream tells the same story as the alerts.
    levels = {m.level for m in margins}
    assert {AlertLevel.WARNING, AlertLevel.DANGER} <= levels


def test_safe_pick_and_place_never_warns(launch, probe):
    rec, margins = _play(launch, probe, "safe_pick_and_place")
    levels = [m.level for m in margins if m.level != AlertLevel.STALE]
    alerts = [a.level for _, a in rec["alert"] if a.level != AlertLevel.STALE]
    at_rest = margins[0].predicted_min_margin
    lowest = min(m.predicted_min_margin for m in margins)
    print(
        f"safe_pick_and_place: highest level {AlertLevel(max(levels)).name}, predicted min "
        f"margin {at_rest:.2f} at rest, {lowest:.2f} lowest"
    )
    assert alerts, "no alert received"
    assert max(levels) < AlertLevel.WARNING
    assert max(alerts) < AlertLevel.WARNING
    assert lowest < at_rest - 0.1, "the scenario did not load the machine"


def test_killing_the_simulator_gives_stale_within_the_limit(launch, probe):
    rec = _start_loop(launch, probe, "pick_and_place")
    assert probe.spin_until(
        lambda: bool(rec["alert"]) and rec["alert"][-1][1].level != AlertLevel.STALE, 5.0
    )
    n_before = len(rec["alert"])
    launch.procs["simulator"].kill()
    t_kill, t_kill_wall = time.monotonic(), probe.now()
    assert probe.spin_until(
        lambda: any(a.level == AlertLevel.STALE for _, a in rec["alert"][n_before:]), 5.0
    ), launch.logs()
    t_recv, alert = next((t, a) for t, a in rec["alert"][n_before:] if a.level == AlertLevel.STALE)
    # The alert's stamp is the predictor's cycle time (system clock, like probe.now()): when it
    # decided, independent of how late this (possibly stalled) test process reads it.
    latency = _stamp(alert) - t_kill_wall
    print(
        f"\nSTALE decided {latency * 1e3:.0f} ms after the simulator was killed, received after "
        f"{(t_recv - t_kill) * 1e3:.0f} ms ({alert.reason})"
    )
    assert 0.0 < latency <= STALE_S + 2.0 / RATE_HZ + 0.1
    assert "old" in alert.reason
    assert math.isnan(alert.time_to_tipover)
    assert launch.procs["predictor"].poll() is None


def test_bad_valve_commands_are_rejected_and_the_deadman_returns_to_neutral(launch, probe):
    from tipover_msgs_sim.msg import HydraulicState, ValveCommand
    from tipover_ros import qos
    from tipover_sim import messages as sim_messages

    hydraulics = probe.record(HydraulicState, "/hydraulics/state", qos.STATE)
    pub = probe.node.create_publisher(ValveCommand, "/valves/boom", qos.VALVE)
    sim = launch.start("simulator", "tipover_sim.simulator_node", deadman_s=DEADMAN_S)
    assert probe.spin_until(lambda: pub.get_subscription_count() > 0 and hydraulics, 30.0)

    def boom_spools(t_from: float, t_to: float = math.inf) -> list[float]:
        return [m.spool[0] for _, m in hydraulics if t_from <= _stamp(m) <= t_to]

    bad = [math.nan, math.inf, -math.inf, 1.5, -1.01]
    t_bad = probe.now()
    for i in range(25):
        pub.publish(sim_messages.valve_command(bad[i % len(bad)], probe.now()))
        probe.spin_for(0.02)
    n = len(hydraulics)
    probe.spin_for(0.5)
    assert sim.poll() is None, launch.logs()
    assert len(hydraulics) - n >= 40, "the simulator stopped publishing"  # 100 Hz for 0.5 s
    assert max(abs(s) for s in boom_spools(t_bad)) < 1e-6
    warnings = launch.log("simulator").count("rejected /valves/boom")
    assert 1 <= warnings < 25, "warnings not given, or not throttled"

    for _ in range(50):  # 0.8 for 1 s at 50 Hz, then silence
        t_last = probe.now()
        pub.publish(sim_messages.valve_command(0.8, t_last))
        probe.spin_for(0.02)
    probe.spin_for(1.0)
    held = boom_spools(t_last - 0.3, t_last + DEADMAN_S - 0.05)
    t_drop = min(_stamp(m) for _, m in hydraulics if _stamp(m) > t_last and m.spool[0] < 0.4)
    after = boom_spools(t_last + DEADMAN_S + 0.3)
    print(
        f"\ndeadman: spool {min(held):.3f}..{max(held):.3f} while held, below 0.4 "
        f"{(t_drop - t_last) * 1e3:.0f} ms after the last command, then {max(after):.4f}"
    )
    assert min(held) > 0.7
    assert t_drop > t_last + DEADMAN_S - 0.02
    assert max(abs(s) for s in after) < 0.05


def test_simulated_clock_runs_faster_than_real_time(launch, probe):
    """The simulator drives /clock at 2x wall time and the predictor cycles on it.

    The predictor must then run 100 cycles per wall second; on a shared 2-core machine that is
    not always available, so its rate is checked against what a wall-clock timer would give
    (half the configured rate in simulated time), not against the 90 % of the real-time runs.
    """
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rosgraph_msgs.msg import Clock

    from tipover_msgs_sim.msg import StabilityMargin, TipoverAlert
    from tipover_ros import qos

    clock = probe.record(
        Clock, "/clock", QoSProfile(depth=100, reliability=ReliabilityPolicy.BEST_EFFORT)
    )
    margins = probe.record(StabilityMargin, "/tipover/margin", qos.MARGIN_ANY)
    alerts = probe.record(TipoverAlert, "/tipover/alert", _alert_qos())
    sim_params = {"scenario": "pick_and_place", "publish_clock": True, "time_scale": 2.0}
    launch.start("simulator", "tipover_sim.simulator_node", **sim_params)
    launch.start("predictor", "tipover_predictor.predictor_node", use_sim_time=True)
    assert probe.spin_until(
        lambda: any(m.level != AlertLevel.STALE for _, m in margins), READY_TIMEOUT_S
    ), launch.logs()
    n_clock, n_margin, n_alert = len(clock), len(margins), len(alerts)
    probe.spin_for(4.0)
    ticks = clock[n_clock:]
    sim_span = _clock_s(ticks[-1][1]) - _clock_s(ticks[0][1])
    scale = sim_span / (ticks[-1][0] - ticks[0][0])
    window = [m for _, m in margins[n_margin:]]
    rate = (len(window) - 1) / (_stamp(window[-1]) - _stamp(window[0]))
    print(f"\nsimulated clock at {scale:.2f}x wall; margins at {rate:.1f} Hz of simulated time")
    assert 1.8 <= scale <= 2.1
    # Alerts carry the predictor's cycle time: simulated seconds since the simulator started.
    heartbeats = [_stamp(a) for _, a in alerts[n_alert:]]
    assert len(heartbeats) >= 3
    assert all(0.0 < t <= _clock_s(ticks[-1][1]) + 0.1 for t in heartbeats)
    assert rate > 0.6 * RATE_HZ


def _clock_s(msg) -> float:
    return msg.clock.sec + msg.clock.nanosec * 1e-9


@pytest.mark.parametrize(
    ("node_class", "params_file"),
    [
        ("tipover_sim.simulator_node:SimulatorNode", "tipover_msgs_sim/config/simulator.yaml"),
        ("tipover_sim.scenario_player:ScenarioPlayer", "tipover_msgs_sim/config/simulator.yaml"),
        (
            "tipover_predictor.predictor_node:PredictorNode",
            "tipover_predictor/config/predictor.yaml",
        ),
    ],
)
def test_params_files_hold_the_node_defaults(ros_context, node_class, params_file):
    import importlib

    module, name = node_class.split(":")
    cls = getattr(importlib.import_module(module), name)
    path = SRC / params_file
    node = cls(context=ros_context)
    with_file = cls(context=ros_context, cli_args=["--ros-args", "--params-file", str(path)])
    try:
        values = yaml.safe_load(path.read_text())[f"/**/{node.get_name()}"]["ros__parameters"]
        flat = {}
        for key, value in values.items():
            if isinstance(value, dict):
                flat.update({f"{key}.{k}": v for k, v in value.items()})
            else:
                flat[key] = value
        assert flat
        for key, value in flat.items():
            assert with_file.get_parameter(key).value == value, key
            assert node.get_parameter(key).value == value, f"{key}: not the node's default"
    finally:
        node.destroy_node()
        with_file.destroy_node()


def test_predictor_defaults_are_the_monitor_defaults(ros_context):
    from tipover_core.monitor import MonitorConfig
    from tipover_predictor.predictor_node import PredictorNode

    node = PredictorNode(context=ros_context)
    try:
        assert node.monitor.config == MonitorConfig()
    finally:
        node.destroy_node()


def test_the_predictor_times_valve_commands_by_its_clock_where_their_stamps_fail(
    ros_context, capfd
):
    """An unset stamp counts from arrival; one older than the deadman is named in the log.

    The machine's deadman counts from arrival, the predictor's from the stamp: a sender whose
    clock lags 0.25 s had its commands counted as neutral without a word.
    """
    from tipover_msgs_sim.msg import ValveCommand
    from tipover_predictor.predictor_node import PredictorNode
    from tipover_ros import convert

    node = PredictorNode(context=ros_context)
    try:
        msg = ValveCommand()
        msg.spool = 0.5
        before = node._now()
        node._on_valve(0, msg)  # stamp 0: unset
        assert node.monitor.input_stamps.boom >= before
        assert "counted as neutral" not in capfd.readouterr().err
        msg.header.stamp = convert.s_to_stamp(node._now() - 0.25)
        node._on_valve(1, msg)
        assert "stamped 0.25" in capfd.readouterr().err
    finally:
        node.destroy_node()
