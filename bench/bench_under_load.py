"""The predictor node with both cores loaded (issue #17 item 11): prints figures, asserts nothing.

    source scripts/env.sh && python bench/bench_under_load.py [--duration 24] [--load 2]

Starts the predictor node as its own process and ``--load`` busy-loop processes (one per core
by default), then feeds the predictor from this process over DDS on a domain of its own
(localhost discovery), as ``bench/bench_predictor_latency.py`` does: the scenario stepped in
real time, ``/joint_states`` and ``/base/imu`` at 100 Hz, the valve commands at 50 Hz. Every
message sent is kept; afterwards the same messages go, in the order sent, through an offline
``PredictorLoop`` (what ``tipover evaluate`` runs), the unloaded reference. Printed:

- cycles answered: reference cycles whose joint-state stamp has a live margin; unanswered: the
  others;
- STALE: live margins at STALE after the start, and the time they cover (cycles × period);
- alerts lost: reference cycles at WARNING or above whose live answer is missing or lower and
  not STALE (STALE is an honest answer: the operator is told the monitor cannot judge);
- the first WARNING, live and reference; the node's own count of skipped cycles and its input
  lag (from ``/diagnostics``).
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import time

BUSY = "while True: pass"


def _parse() -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--duration", type=float, default=24.0, help="run length [s] (24)")
    parser.add_argument("--scenario", default="pick_and_place", help="valve script")
    parser.add_argument("--load", type=int, default=os.cpu_count() or 2,
                        help="busy-loop processes (default: one per core)")  # fmt: skip
    parser.add_argument("--domain-id", type=int, default=1 + os.getpid() % 101)
    return parser.parse_args()


def _reference(sent: list, rate_hz: float) -> dict[float, object]:
    """The offline loop's outputs for the messages sent, by joint-state stamp [s]."""
    from tipover_core.loop import PredictorLoop
    from tipover_core.model import LogLoaderModel
    from tipover_core.monitor import Monitor, MonitorConfig
    from tipover_predictor.pitch_sources import PITCH_SOURCES
    from tipover_ros import convert

    loop = PredictorLoop(Monitor(LogLoaderModel(), MonitorConfig(rate=rate_hz)), 1.0)
    pitch_fields = PITCH_SOURCES["imu"][2]
    out = {}
    for kind, msg in sent:
        if kind == "joint":
            cycles = loop.on_joint_state(*convert.joint_state_fields(msg))
            for c in cycles or loop.on_input_clock():
                out[c.out.stamp] = c.out
        elif kind == "imu":
            loop.on_pitch(*pitch_fields(msg))
        else:
            loop.on_valves(convert.stamp_to_s(msg.header.stamp), kind, msg.spool)
    return out


def main() -> None:
    """Run the loaded predictor against the scripted machine and print the figures."""
    args = _parse()
    os.environ["ROS_DOMAIN_ID"] = str(args.domain_id)
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.executors import SingleThreadedExecutor
    from sensor_msgs.msg import Imu, JointState

    from tipover_core.alerts import AlertLevel
    from tipover_core.frames import FUNCTION_NAMES
    from tipover_core.scenarios import load_scenario
    from tipover_core.stepper import MachineStepper
    from tipover_msgs_sim.msg import StabilityMargin, ValveCommand
    from tipover_ros import convert, qos
    from tipover_sim import messages as sim_messages

    rate_hz = 50.0
    predictor = subprocess.Popen([sys.executable, "-m", "tipover_predictor.predictor_node",
                                  "--ros-args", "--log-level", "warn"])  # fmt: skip
    rclpy.init(domain_id=args.domain_id)
    node = rclpy.create_node("tipover_bench")
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    scenario = load_scenario(args.scenario)
    model = scenario.model()
    stepper = MachineStepper(model, scenario.q4, scenario.q5)
    pub_joints = node.create_publisher(JointState, "/joint_states", qos.STATE)
    pub_imu = node.create_publisher(Imu, "/base/imu", qos.STATE)
    pub_valves = [
        node.create_publisher(ValveCommand, f"/valves/{f}", qos.VALVE) for f in FUNCTION_NAMES
    ]
    live: list = []
    diags: list = []
    sent: list = []
    valid = [False]
    running = [False]

    def now() -> float:
        return node.get_clock().now().nanoseconds * 1e-9

    def on_margin(msg: StabilityMargin) -> None:
        valid[0] = valid[0] or msg.level != StabilityMargin.LEVEL_STALE
        if running[0]:
            live.append(msg)

    def on_tick() -> None:
        if running[0]:
            u = scenario.valves_at(stepper.t)
            stepper.set_valves(u)
            stepper.advance(0.01)
            if round(stepper.t * 100) % 2 == 0:
                for f, (pub, spool) in enumerate(zip(pub_valves, u, strict=True)):
                    msg = sim_messages.valve_command(spool, now())
                    pub.publish(msg)
                    sent.append((f, msg))
        snap = stepper.snapshot()
        t = now()
        for kind, pub, msg in (("imu", pub_imu, convert.imu(snap, t, model.params.gravity)),
                               ("joint", pub_joints, convert.joint_state(snap, t))):  # fmt: skip
            pub.publish(msg)
            if running[0]:
                sent.append((kind, msg))

    node.create_subscription(StabilityMargin, "/tipover/margin", on_margin, qos.MARGIN)
    node.create_subscription(DiagnosticArray, "/diagnostics", diags.append, qos.DIAGNOSTICS)
    node.create_timer(0.01, on_tick)
    load: list[subprocess.Popen] = []
    try:
        deadline = time.monotonic() + 120.0
        while not valid[0]:  # predictor up, compiled, and answering (machine at rest)
            if time.monotonic() > deadline or predictor.poll() is not None:
                sys.exit("the predictor gave no valid margin within 120 s")
            executor.spin_once(timeout_sec=0.05)
        load = [subprocess.Popen([sys.executable, "-c", BUSY]) for _ in range(args.load)]
        running[0] = True
        end = time.monotonic() + args.duration
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        running[0] = False
        for p in load:
            p.kill()
        executor.spin_once(timeout_sec=0.5)  # the last answers
    finally:
        for p in load:
            p.kill()
            p.wait()
        predictor.send_signal(signal.SIGINT)
        predictor.wait(timeout=10)
        node.destroy_node()
        rclpy.try_shutdown()

    ref = _reference(sent, rate_hz)
    by_stamp: dict[float, StabilityMargin] = {}
    for m in live:  # a STALE margin carries the last joint stamp: a real answer wins
        s = convert.stamp_to_s(m.header.stamp)
        if s not in by_stamp or by_stamp[s].level == StabilityMargin.LEVEL_STALE:
            by_stamp[s] = m
    answered = [s for s in ref if s in by_stamp]
    stale = [m for m in live if m.level == StabilityMargin.LEVEL_STALE]
    warn = int(AlertLevel.WARNING)
    lost = [s for s, o in ref.items() if int(o.level) >= warn and int(o.level) != AlertLevel.STALE
            and (s not in by_stamp or by_stamp[s].level < warn)]  # fmt: skip
    t0 = min(ref) if ref else 0.0
    first_ref = min((s for s, o in ref.items() if warn <= int(o.level) < AlertLevel.STALE),
                    default=float("nan"))  # fmt: skip
    first_live = min((convert.stamp_to_s(m.header.stamp) for m in live
                      if warn <= m.level < StabilityMargin.LEVEL_STALE),
                     default=float("nan"))  # fmt: skip
    status = {kv.key: kv.value for kv in diags[-1].status[0].values} if diags else {}
    print(f"{args.scenario}, {args.duration:.0f} s, {args.load} busy-loop processes on "
          f"{os.cpu_count()} cores, predictor at {rate_hz:.0f} Hz")  # fmt: skip
    print(f"reference cycles {len(ref)}: answered {len(answered)}, "
          f"unanswered {len(ref) - len(answered)}")  # fmt: skip
    print(f"live margins {len(live)}, STALE {len(stale)} ({len(stale) / rate_hz:.2f} s)")
    print(f"alerts lost (reference >= WARNING, live lower and not STALE): {len(lost)}")
    print(f"first WARNING: live {first_live - t0:.2f} s, reference {first_ref - t0:.2f} s "
          "(from the first reference cycle)")  # fmt: skip
    print(f"node's own count: cycles_skipped {status.get('cycles_skipped', '?')}, "
          f"last input_lag_s {status.get('input_lag_s', '?')}")  # fmt: skip


if __name__ == "__main__":
    main()
