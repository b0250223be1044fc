"""The player over DDS: a bag's messages come out as recorded, with their timing."""

from __future__ import annotations

import time

import pytest
from bag_helpers import assert_fields_equal

pytestmark = pytest.mark.ros


def _recorded(bag, topic):
    from tipover_predictor.bags.reader import BagReader

    with BagReader(bag) as r:
        return [(m.log_ns, r.decode(m)) for m in r.messages([topic])]


class Probe:
    def __init__(self, context):
        import rclpy

        self.node = rclpy.create_node("player_probe", context=context)
        self.executor = rclpy.executors.SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)

    def record(self, msg_type, topic, qos):
        from rclpy.qos import QoSProfile

        # a deep queue, so a stalled test process loses nothing
        qos = QoSProfile(depth=1000, reliability=qos.reliability, durability=qos.durability)
        got = []
        self.node.create_subscription(
            msg_type, topic, lambda m: got.append((time.monotonic(), m)), qos
        )
        return got

    def spin_while(self, proc, timeout):
        deadline = time.monotonic() + timeout
        while proc.poll() is None and time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.01)
        for _ in range(50):  # what is still in flight
            self.executor.spin_once(timeout_sec=0.01)

    def close(self):
        self.node.destroy_node()


@pytest.fixture
def probe(ros_context):
    p = Probe(ros_context)
    yield p
    p.close()


def test_plays_everything_in_order_with_timing_and_clock(short_bag, processes, probe):
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState

    from tipover_msgs_sim.msg import StabilityMargin
    from tipover_ros import qos

    joints = probe.record(JointState, "/joint_states", qos.STATE)
    margins = probe.record(StabilityMargin, "/tipover/margin", qos.MARGIN_ANY)
    clock = probe.record(Clock, "/clock", qos.CLOCK)
    proc = processes.start(
        "player",
        "tipover_predictor.bags",
        "play",
        str(short_bag),
        "--rate",
        "2",
        "--clock",
        "50",
        "--inputs-only",
        "--wait-for",
        "/joint_states",
    )
    probe.spin_while(proc, 60)
    assert proc.returncode == 0, processes.logs()
    expected = _recorded(short_bag, "/joint_states")
    assert len(joints) == len(expected)
    for (_, e), (_, a) in zip(expected, joints, strict=True):
        assert_fields_equal(a, e)
    assert margins == []  # not an input
    span = joints[-1][0] - joints[0][0]
    bag_span = (expected[-1][0] - expected[0][0]) * 1e-9
    assert span == pytest.approx(bag_span / 2, abs=0.15)
    times = [c.clock.sec + c.clock.nanosec * 1e-9 for _, c in clock]
    assert len(times) > 50 and times == sorted(times)
    assert times[-1] == pytest.approx(expected[-1][0] * 1e-9, abs=0.02)


def test_topic_filter_and_start_offset(short_bag, processes, probe):
    from sensor_msgs.msg import JointState

    from tipover_msgs_sim.msg import ValveCommand
    from tipover_ros import qos

    joints = probe.record(JointState, "/joint_states", qos.STATE)
    valves = probe.record(ValveCommand, "/valves/boom", qos.VALVE)
    proc = processes.start(
        "player",
        "tipover_predictor.bags",
        "play",
        str(short_bag),
        "--topics",
        "/valves/boom",
        "--start-offset",
        "2.0",
        "--wait-for",
        "/valves/boom",
    )
    probe.spin_while(proc, 60)
    assert proc.returncode == 0, processes.logs()
    expected = [
        (t, m)
        for t, m in _recorded(short_bag, "/valves/boom")
        if t >= expected_start(short_bag) + 2_000_000_000
    ]
    assert joints == []
    assert len(valves) == len(expected) > 10, (len(valves), len(expected), processes.logs())
    for (_, e), (_, a) in zip(expected, valves, strict=True):
        assert_fields_equal(a, e)


def test_a_namespace_moves_the_project_topics_but_not_diagnostics(short_bag, processes, probe):
    from diagnostic_msgs.msg import DiagnosticArray
    from sensor_msgs.msg import JointState

    from tipover_ros import qos

    ours = probe.record(JointState, "/loader2/joint_states", qos.STATE)
    root = probe.record(JointState, "/joint_states", qos.STATE)
    diagnostics = probe.record(DiagnosticArray, "/diagnostics", qos.DIAGNOSTICS)
    proc = processes.start(
        "player", "tipover_predictor.bags", "play", str(short_bag), "--namespace", "/loader2",
        "--topics", "/joint_states", "/diagnostics", "--wait-for", "/joint_states", "/diagnostics",
    )  # fmt: skip
    probe.spin_while(proc, 60)
    assert proc.returncode == 0, processes.logs()
    assert len(ours) == len(_recorded(short_bag, "/joint_states")) > 10
    assert root == []
    assert len(diagnostics) == len(_recorded(short_bag, "/diagnostics")) > 0


def test_a_looped_replay_restarts_the_predictor(short_bag, processes, probe):
    """``--loop --clock`` beside a predictor on sim time: each loop starts its stamps again.

    The predictor starts over with them, so every loop gets predictions. Before, the second
    loop's joint states were all out of order: the node published nothing more, its latched
    alert still at OK.
    """
    from tipover_msgs_sim.msg import StabilityMargin
    from tipover_ros import qos

    margins = probe.record(StabilityMargin, "/tipover/margin", qos.MARGIN_ANY)
    processes.start("predictor", "tipover_predictor.predictor_node", use_sim_time=True)
    player = processes.start(
        "player", "tipover_predictor.bags", "play", str(short_bag), "--rate", "2", "--clock",
        "50", "--inputs-only", "--loop", "--wait-for", "/joint_states",
    )  # fmt: skip
    deadline = time.monotonic() + 60
    loops: list[list] = [[]]
    while len(loops) < 4 and time.monotonic() < deadline:  # three whole loops, 1.5 s each
        probe.executor.spin_once(timeout_sec=0.01)
        while margins:
            m = margins.pop(0)[1]
            stamp = m.header.stamp.sec + m.header.stamp.nanosec * 1e-9
            if loops[-1] and stamp < loops[-1][-1][0] - 2.0:
                loops.append([])
            loops[-1].append((stamp, m.level))
    assert player.poll() is None, processes.logs()
    assert len(loops) >= 4, ([len(lp) for lp in loops], processes.logs())
    for lp in loops[1:-1]:
        valid = [t for t, level in lp if level != StabilityMargin.LEVEL_STALE]
        assert len(valid) > 50, ([len(x) for x in loops], processes.logs())


def expected_start(bag) -> int:
    from tipover_predictor.bags.reader import BagReader

    with BagReader(bag) as r:
        return r.start_ns
