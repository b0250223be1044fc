"""The whole loop over DDS, recorded: the offline evaluation gives the live node's margins.

Simulator, predictor, scenario player and recorder run as processes (real time), once for
this module. The bag's ``/tipover/margin`` was published by the live predictor node;
re-running the predictor offline with the inputs the node had (``inputs="recorded"``) must
give, for every stamp the node answered, the same message bit for bit (``cycle_time``, wall
time, aside). With the inputs chosen from the bag by stamp alone (the default) the present
measures and the alert levels must still agree nearly everywhere.

The payload is given (``payload_kg``), so the monitor's memory is short (alert hysteresis,
pitch history): the node and the bag may start with different first messages (DDS discovery
can take the recorder seconds longer), which the online payload estimate would remember for
the whole run. Cycles before the bag's first joint state and of the ``WARMUP_S`` after it are
not compared.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import pytest
from node_processes import Processes

pytestmark = [pytest.mark.ros, pytest.mark.slow]

READY_TIMEOUT_S = 90.0  # first valid margin, numba compilation on a cold cache included
RUN_S = 12.0  # of the script, through the first warnings of pick_and_place
WARMUP_S = 1.0  # the monitor's memory: hypotheses refreshed, alert hysteresis
PAYLOAD_KG = 5000.0  # the scenario's
CURRENT = ("moment_margin_front", "moment_margin_rear", "moment_margin_front_fraction",
           "moment_margin_rear_fraction", "force_angle_front", "force_angle_rear",
           "force_angle_min", "zmp_x", "zmp_distance_front", "zmp_distance_rear",
           "energy_margin_front", "energy_margin_rear", "rear_edge_force", "front_edge_force",
           "rear_edge_lift", "front_edge_lift", "pitch", "horizon", "payload_mass")  # fmt: skip
"""Fields measured from the present state (no valve command enters them)."""


def _ns(msg) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def _close(a, b) -> bool:
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return a == b or math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-9)


@dataclass
class Run:
    """The live margins the comparison covers and the offline ones by stamp."""

    answered: list
    offline: dict
    replayed: dict
    joints_missing: float | None
    logs: str


@pytest.fixture(scope="module")
def run(tmp_path_factory, ros_domain_id) -> Run:
    import rclpy
    from rclpy.context import Context

    from tipover_core.alerts import AlertLevel
    from tipover_core.monitor import MonitorConfig
    from tipover_msgs_sim.msg import StabilityMargin
    from tipover_predictor import messages
    from tipover_predictor.bags.evaluate import Settings, evaluate_bag
    from tipover_predictor.bags.reader import BagReader
    from tipover_ros import qos

    tmp = tmp_path_factory.mktemp("live")
    processes = Processes(tmp)
    context = Context()
    rclpy.init(context=context, domain_id=ros_domain_id)
    try:
        bag = tmp / "live"
        processes.start("recorder", "tipover_predictor.bags.recorder_node", output=str(bag))
        processes.start("simulator", "tipover_sim.simulator_node", scenario="pick_and_place")
        # reliable inputs: a best-effort reader of a busy node can lose joint states that the
        # recorder keeps, and the replay would then remember samples the node never had
        processes.start("predictor", "tipover_predictor.predictor_node", payload_kg=PAYLOAD_KG,
                        sensor_reliability="reliable")  # fmt: skip
        node = rclpy.create_node("live_probe", context=context)
        valid = []
        node.create_subscription(StabilityMargin, "/tipover/margin",
                                 lambda m: valid.append(m.level != AlertLevel.STALE),
                                 qos.MARGIN_ANY)  # fmt: skip
        executor = rclpy.executors.SingleThreadedExecutor(context=context)
        executor.add_node(node)
        deadline = time.monotonic() + READY_TIMEOUT_S
        while not any(valid):
            assert time.monotonic() < deadline, processes.logs()
            executor.spin_once(timeout_sec=0.05)
        processes.start("player", "tipover_sim.scenario_player", scenario="pick_and_place")
        end = time.monotonic() + RUN_S
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        node.destroy_node()
    finally:
        processes.stop_all()
        context.try_shutdown()
    assert processes.procs["recorder"].returncode == 0, processes.logs()
    with BagReader(bag) as r:
        live = [r.decode(m) for m in r.messages(["/tipover/margin"])]
        first_joint = _ns(r.decode(next(r.messages(["/joint_states"]))))
    settings = Settings(monitor=MonitorConfig(payload=PAYLOAD_KG))
    offline, replayed = {}, {}
    for inputs, into in (("stamps", offline), ("recorded", replayed)):
        ev = evaluate_bag(bag, settings=settings, inputs=inputs)
        for c in ev.cycles:
            m = messages.stability_margin(c.out, c.time)
            into.setdefault(_ns(m), m)
    # the bag holds the node's inputs from the first joint state, and from the last cycle whose
    # inputs it lacks (DDS discovery can give the recorder a publisher seconds after the node)
    first = max(first_joint, next(_ns(m) for m in live if m.level != AlertLevel.STALE),
                round(ev.incomplete[-1] * 1e9) if ev.incomplete else 0)  # fmt: skip
    start = first + WARMUP_S * 1e9
    answered = [m for m in live if m.level != AlertLevel.STALE and _ns(m) > start]
    assert len(answered) > 0.5 * RUN_S * 50, f"too few live cycles: {len(answered)}"
    print(
        f"live cycles compared: {len(answered)}; recorded-input cycles the bag lacked: "
        f"{len(ev.incomplete)}"
    )
    # every cycle the node answered was replayed with its recorded inputs, not the bag's view
    assert ev.replayed >= len(answered), (ev.replayed, len(answered))
    return Run(answered, offline, replayed, ev.joints_missing, processes.logs())


def test_offline_cycles_and_present_measures_equal_live(run):
    """Same stamps, and the same present measures wherever the same base pitch was used.

    The monitor takes the latest pitch sample stamped at least 1 ms before the joint state
    (``MonitorInputs.pitch_at``); under load the node's executor can still run a joint state's
    callback before that of an IMU sample received earlier, and the cycle then uses an older
    sample than the recorded order gives. The margin message carries the pitch it used, so
    such cycles are recognised (the pitch differs); they must stay rare.
    """
    missing = [m for m in run.answered if _ns(m) not in run.offline]
    assert not missing, f"{len(missing)} of {len(run.answered)} live stamps have no offline cycle"
    other_pitch = 0
    for m in run.answered:
        o = run.offline[_ns(m)]
        if o.pitch != m.pitch:  # bitwise: the base-pitch sample differed
            other_pitch += 1
            continue
        bad = [f for f in CURRENT if not _close(getattr(o, f), getattr(m, f))]
        assert not bad, f"at {_ns(m)}: {bad}"
    assert other_pitch <= 0.05 * len(run.answered), f"{other_pitch} cycles used another pitch"


def test_offline_alert_levels_equal_live(run):
    """With inputs chosen by stamp, the alert levels agree in nearly every cycle.

    Valve commands are chosen by stamp (``MonitorInputs.hold_commands``) and hypotheses take turns
    by the stamp grid, but a valve command stamped by the player's clock can reach the node
    after a joint state it precedes in the recorded order (and under load the node's executor
    reorders callbacks), so some predictions differ; the hysteresis keeps the levels from
    following such a one-cycle difference. (Cycles that used another IMU sample, the race of
    the test above, are left out.)
    """
    levels = [_ns(m) for m in run.answered
              if (o := run.offline.get(_ns(m))) is None
              or (o.pitch == m.pitch and o.level != m.level)]  # fmt: skip
    assert len(levels) <= 0.10 * len(run.answered), f"{len(levels)} of {len(run.answered)}"


def test_offline_with_recorded_inputs_equals_live_bit_for_bit(run):
    """Given the inputs the node had at each cycle, the offline run is the node, exactly.

    The recorder can match the simulator later than the node does; the bag then starts after
    the node's first joint state (reported as ``joints_missing``), which only the payload
    estimate would remember — it is given here — and ``input_first_joint_stamp`` differs.
    """
    from tipover_predictor.bags.compare import fields_equal

    ignored = ["cycle_time", "__msgtype__"]
    if run.joints_missing is not None:
        ignored.append("input_first_joint_stamp")
    fields = [f for f in run.answered[0].__dataclass_fields__ if f not in ignored]
    differ = []
    for m in run.answered:
        o = run.replayed.get(_ns(m))
        bad = [f for f in fields if o is None or not fields_equal(getattr(m, f), getattr(o, f))]
        if bad:
            differ.append((_ns(m), bad))
    assert not differ, f"{len(differ)} of {len(run.answered)} cycles differ; first: {differ[:3]}"
