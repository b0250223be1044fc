"""Benchmark of the predictor node over DDS (issue 3): prints figures, asserts nothing.

    source scripts/env.sh && python bench/bench_predictor_latency.py [--duration 24]

Starts the predictor node as its own process and feeds it from this process, over DDS on a
domain of its own (localhost discovery): the paper's pick-and-place is stepped here in real
time and published at 100 Hz as ``/joint_states`` and ``/base/imu``, each stamped just before
it is sent, with the valve commands at 50 Hz. Every ``/tipover/margin`` carries the stamp of
the joint state it answers, so its end-to-end latency is its arrival time minus that stamp
(one machine, one clock). A cycle starts when the joint state that crosses the next point of the
50 Hz grid arrives, so the latency is DDS transport both ways plus the cycle's compute time
(the margin's ``cycle_time``), which dominates it. The predictor process's CPU share (all its
threads, from ``/proc``) is taken over the scripted run. Figures vary with the machine's load.
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import time

import numpy as np


def _parse() -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--duration", type=float, default=24.0, help="run length [s] (24)")
    parser.add_argument("--scenario", default="pick_and_place", help="valve script")
    parser.add_argument("--rate-hz", type=float, default=50.0, help="predictor rate [Hz] (50)")
    parser.add_argument("--domain-id", type=int, default=1 + os.getpid() % 101)
    return parser.parse_args()


def _cpu_seconds(pid: int) -> float:
    """User plus system CPU time of a process, all threads [s] (Linux ``/proc``)."""
    fields = open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def main() -> None:
    """Run the predictor against the scripted machine and print the figures."""
    args = _parse()
    os.environ["ROS_DOMAIN_ID"] = str(args.domain_id)
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from sensor_msgs.msg import Imu, JointState

    from tipover_core.frames import FUNCTION_NAMES
    from tipover_core.scenarios import load_scenario
    from tipover_core.stepper import MachineStepper
    from tipover_msgs_sim.msg import StabilityMargin, TipoverAlert, ValveCommand
    from tipover_ros import convert, qos
    from tipover_sim import messages as sim_messages

    predictor = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "tipover_predictor.predictor_node",
            "--ros-args",
            "-p",
            f"rate_hz:={args.rate_hz}",
            "--log-level",
            "warn",
        ],
    )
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
    latencies: list[float] = []
    cycle_times: list[float] = []
    valid = [False]

    def now() -> float:
        return node.get_clock().now().nanoseconds * 1e-9

    def on_margin(msg: StabilityMargin) -> None:
        if msg.level != StabilityMargin.LEVEL_STALE:
            valid[0] = True
        if stepper.t > 0.0:  # the scenario is running: measure
            latencies.append(now() - convert.stamp_to_s(msg.header.stamp))
            cycle_times.append(msg.cycle_time)

    node.create_subscription(StabilityMargin, "/tipover/margin", on_margin, qos.MARGIN)
    node.create_subscription(TipoverAlert, "/tipover/alert", lambda _: None, qos.ALERT)
    running = [False]

    def on_tick() -> None:
        if running[0]:
            u = scenario.valves_at(stepper.t)
            stepper.set_valves(u)
            stepper.advance(0.01)
            if round(stepper.t * 100) % 2 == 0:
                for pub, spool in zip(pub_valves, u, strict=True):
                    pub.publish(sim_messages.valve_command(spool, now()))
        snap = stepper.snapshot()
        t = now()
        pub_joints.publish(convert.joint_state(snap, t))
        pub_imu.publish(convert.imu(snap, t, model.params.gravity))

    node.create_timer(0.01, on_tick)
    try:
        deadline = time.monotonic() + 120.0
        while not valid[0]:  # predictor up, compiled, and answering (machine at rest)
            if time.monotonic() > deadline or predictor.poll() is not None:
                sys.exit("the predictor gave no valid margin within 120 s")
            executor.spin_once(timeout_sec=0.05)
        running[0] = True
        cpu0, wall0 = _cpu_seconds(predictor.pid), time.monotonic()
        end = wall0 + args.duration
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        cpu = (_cpu_seconds(predictor.pid) - cpu0) / (time.monotonic() - wall0)
    finally:
        predictor.send_signal(signal.SIGINT)
        predictor.wait(timeout=10)
        node.destroy_node()
        rclpy.try_shutdown()

    lat = np.array(latencies) * 1e3
    cyc = np.array(cycle_times) * 1e3
    print(
        f"{args.scenario}, {args.duration:.0f} s, predictor at {args.rate_hz:.0f} Hz: "
        f"{len(lat)} margins ({len(lat) / args.duration:.1f} Hz)"
    )
    for name, ms, mid in (
        ("predictor cycle time", cyc, "median"),
        ("joint state -> margin", lat, "p50"),
    ):
        print(
            f"{name:22s} {mid} {np.median(ms):6.2f} ms   p99 {np.percentile(ms, 99):6.2f} ms"
            f"   max {ms.max():6.2f} ms"
        )
    print(f"predictor process CPU  {cpu * 100:.1f} % of one core (DDS, messages and monitor)")


if __name__ == "__main__":
    main()
