"""The nodes as citizens of a ROS 2 graph (issue #16): clock changes, sensor QoS, Ctrl-C, /clock.

Each node runs in its own process (``tests/node_processes.py``); the probe node of the test
plays the user's tools: a parameter client, a best-effort sensor driver, a terminal's Ctrl-C.
"""

from __future__ import annotations

import signal
import time

import pytest

from tipover_core.alerts import AlertLevel

pytestmark = [pytest.mark.ros, pytest.mark.slow]

READY_TIMEOUT_S = 60.0  # first message (includes numba compilation on a cold cache)
SCENARIO = "pick_and_place"


def _valid_alert(rec) -> bool:
    return bool(rec) and rec[-1][1].level != AlertLevel.STALE


def _alert_qos():
    from rclpy.qos import QoSProfile

    from tipover_ros import qos

    return QoSProfile(depth=50, reliability=qos.ALERT.reliability, durability=qos.ALERT.durability)


def test_switching_on_use_sim_time_without_a_clock_gives_stale_not_silence(launch, probe):
    from diagnostic_msgs.msg import DiagnosticArray
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParameters

    from tipover_msgs_sim.msg import StabilityMargin, TipoverAlert
    from tipover_ros import qos

    alerts = probe.record(TipoverAlert, "/tipover/alert", _alert_qos())
    margins = probe.record(StabilityMargin, "/tipover/margin", qos.MARGIN)
    diagnostics = probe.record(DiagnosticArray, "/diagnostics", qos.DIAGNOSTICS)
    launch.start("simulator", "tipover_sim.simulator_node", scenario=SCENARIO)
    launch.start("predictor", "tipover_predictor.predictor_node")
    assert probe.spin_until(lambda: _valid_alert(alerts), READY_TIMEOUT_S), launch.logs()
    # what `ros2 param set /tipover_predictor use_sim_time true` does
    client = probe.node.create_client(SetParameters, "/tipover_predictor/set_parameters")
    assert client.wait_for_service(timeout_sec=10.0)
    value = ParameterValue(type=ParameterType.PARAMETER_BOOL, bool_value=True)
    future = client.call_async(
        SetParameters.Request(parameters=[Parameter(name="use_sim_time", value=value)])
    )
    assert probe.spin_until(future.done, 10.0)
    assert future.result().results[0].successful
    launch.procs["simulator"].kill()  # and nothing publishes /clock
    n_alerts, n_margins, n_diagnostics = len(alerts), len(margins), len(diagnostics)
    assert probe.spin_until(
        lambda: any(a.level == AlertLevel.STALE for _, a in alerts[n_alerts:]), 10.0
    ), f"the alert stayed {alerts[-1][1].level_name}\n{launch.logs()}"
    probe.spin_until(lambda: len(diagnostics) > n_diagnostics + 1, 5.0)
    print(f"\nafter the switch: {next(a.reason for _, a in alerts[n_alerts:] if a.level == 4)}")
    assert any(m.level == AlertLevel.STALE for _, m in margins[n_margins:])
    assert len(diagnostics) > n_diagnostics + 1, "no /diagnostics after the switch"
    assert launch.procs["predictor"].poll() is None


def test_the_predictor_hears_best_effort_sensor_drivers(launch, probe):
    """A driver publishing joint states and IMU best effort (REP-2003) gives valid margins.

    The simulator runs in ``/driver``; the probe relays its joint states and IMU to the root
    namespace with a best-effort publisher, as a sensor driver would publish them. The
    predictor's /diagnostics then report the rates it hears, in diagnostic_updater's names.
    """
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import Imu, JointState

    from tipover_msgs_sim.msg import StabilityMargin
    from tipover_ros import qos

    best_effort = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)
    node = probe.node
    for msg_type, topic in ((JointState, "joint_states"), (Imu, "base/imu")):
        pub = node.create_publisher(msg_type, f"/{topic}", best_effort)
        node.create_subscription(msg_type, f"/driver/{topic}", pub.publish, qos.STATE)
    margins = probe.record(StabilityMargin, "/tipover/margin", qos.MARGIN)
    diagnostics = probe.record(DiagnosticArray, "/diagnostics", qos.DIAGNOSTICS)
    launch.start(
        "simulator", "tipover_sim.simulator_node", "--ros-args", "-r", "__ns:=/driver",
        "-p", f"scenario:={SCENARIO}",
    )  # fmt: skip
    launch.start("predictor", "tipover_predictor.predictor_node")
    assert probe.spin_until(
        lambda: any(m.level != AlertLevel.STALE for _, m in margins), READY_TIMEOUT_S
    ), launch.logs()
    assert "incompatible QoS" not in launch.log("predictor")
    n = len(diagnostics)
    assert probe.spin_until(lambda: len(diagnostics) > n + 5, 10.0)  # a full window
    statuses = {s.name: s for s in diagnostics[-1][1].status}
    assert {s.hardware_id for s in statuses.values()} == {"log_loader"}
    joints = statuses["tipover_predictor: /joint_states topic status"]
    values = {kv.key: kv.value for kv in joints.values}
    print(f"\n/joint_states heard at {values['Actual frequency (Hz)']} Hz: {joints.message}")
    assert joints.message == "Desired frequency met"
    assert "tipover_predictor: tip-over prediction" in statuses
    assert "tipover_predictor: /tipover/margin topic status" in statuses


def test_the_simulator_advertises_clock_only_when_it_publishes_it(launch, probe):
    from sensor_msgs.msg import JointState

    from tipover_ros import qos

    joints = probe.record(JointState, "/joint_states", qos.STATE)
    launch.start("simulator", "tipover_sim.simulator_node", scenario=SCENARIO)
    assert probe.spin_until(lambda: bool(joints), READY_TIMEOUT_S), launch.logs()
    assert probe.node.count_publishers("/clock") == 0


def _first_message(probe, msg_type, topic: str, qos_profile):
    rec = probe.record(msg_type, topic, qos_profile)
    return lambda: bool(rec)


def _node_ready(name: str, launch, probe):
    """Start node ``name`` and return a predicate: it is up and spinning."""
    from sensor_msgs.msg import JointState

    from tipover_msgs_sim.msg import StabilityMargin, ValveCommand
    from tipover_ros import qos

    if name == "simulator":
        ready = _first_message(probe, JointState, "/joint_states", qos.STATE)
        launch.start(name, "tipover_sim.simulator_node", scenario=SCENARIO)
    elif name == "predictor":
        ready = _first_message(probe, StabilityMargin, "/tipover/margin", qos.MARGIN)
        launch.start(name, "tipover_predictor.predictor_node")
    elif name == "player":
        # its subscribers are the probe's: the player then plays
        ready = _first_message(probe, ValveCommand, "/valves/boom", qos.VALVE)
        _first_message(probe, ValveCommand, "/valves/stick", qos.VALVE)
        launch.start(name, "tipover_sim.scenario_player", scenario=SCENARIO)
    elif name == "recorder":
        bag = launch.log_dir / "bag"
        launch.start(name, "tipover_predictor.bags.recorder_node", output=str(bag))
        ready = lambda: probe.node.count_subscribers("/tipover/alert") > 0  # noqa: E731
    else:  # the view serves once it prints its address
        launch.start(name, "tipover_predictor", "view", "--port", "0")
        ready = lambda: "tipover view: http" in launch.log(name)  # noqa: E731
    return ready


@pytest.mark.parametrize("name", ["simulator", "predictor", "player", "recorder", "view"])
def test_two_sigints_end_a_node_cleanly(launch, probe, name):
    """Ctrl-C in a terminal running ``ros2 launch``: SIGINT from the terminal and from launch."""
    ready = _node_ready(name, launch, probe)
    assert probe.spin_until(ready, READY_TIMEOUT_S), launch.logs()
    probe.spin_for(0.5)  # well inside spin
    proc = launch.procs[name]
    proc.send_signal(signal.SIGINT)
    time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    code = proc.wait(timeout=30.0)
    log = launch.log(name)
    assert code == 0, f"{name} exited with {code}\n{log}"
    assert "Traceback" not in log, log
