"""Benchmark of the bag tools: recording throughput and offline evaluation speed.

Prints
* the bag writer alone: messages/s appended from CDR bytes (no DDS);
* the recorder node over DDS with the full project topic set (joint states, base state, IMU,
  hydraulics at the base rate; margin and both valves at half of it; alert and diagnostics at
  1 Hz): for base rates from 100 Hz up, the messages/s sent and recorded, the loss, and the
  recorder's CPU use; the highest rate recorded without loss is the sustained maximum;
* the offline evaluation of a pick-and-place bag: joint-state messages/s and the multiple of
  real time.

Run: ``python bench/bench_bags.py [--duration S] [--rates HZ ...]`` in the environment
(``source scripts/env.sh``); it uses a private DDS domain and temporary directories.
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SOURCES = [REPO / "ros2_ws/src/tipover_msgs_sim", REPO / "ros2_ws/src/tipover_predictor"]

# Publishes the project topics at a base rate for a duration; prints the count sent.
_PUBLISHER = r"""
import sys, time
import rclpy
from tipover_core.model import LogLoaderModel
from tipover_core.scenarios import load_scenario
from tipover_core.stepper import MachineStepper
from tipover_core.monitor import Monitor
from tipover_predictor.bags.topics import PROJECT_TOPICS
from tipover_ros import convert
from tipover_predictor import messages
from tipover_sim import messages as sim_messages

rate, duration = float(sys.argv[1]), float(sys.argv[2])
rclpy.init()
node = rclpy.create_node("bench_publisher")
model = load_scenario("pick_and_place").model()
snap = MachineStepper(model).snapshot()
out = Monitor(model).step(0.0)
msgs = {
    "/joint_states": convert.joint_state(snap, 1.0),
    "/base/state": sim_messages.base_state(snap, 1.0, model),
    "/base/imu": convert.imu(snap, 1.0, 9.81),
    "/hydraulics/state": sim_messages.hydraulic_state(snap, 1.0),
    "/tipover/margin": messages.stability_margin(out, 1.0),
    "/valves/boom": sim_messages.valve_command(0.1, 1.0),
    "/valves/stick": sim_messages.valve_command(0.2, 1.0),
    "/tipover/alert": messages.tipover_alert(out, 1.0),
    "/diagnostics": messages.diagnostics(out, 1.0, "bench", "bench"),
}
every = {"/tipover/margin": 2, "/valves/boom": 2, "/valves/stick": 2,
         "/tipover/alert": int(rate), "/diagnostics": int(rate)}
pubs = {t: node.create_publisher(type(m), t, PROJECT_TOPICS[t][1]) for t, m in msgs.items()}
deadline = time.monotonic() + 30
while any(p.get_subscription_count() == 0 for p in pubs.values()):
    assert time.monotonic() < deadline, "recorder never subscribed"
    time.sleep(0.05)
time.sleep(0.5)
print("start", flush=True)
sent, k, t0 = 0, 0, time.monotonic()
while (now := time.monotonic()) - t0 < duration:
    for topic, msg in msgs.items():
        if k % every.get(topic, 1) == 0:
            pubs[topic].publish(msg)
            sent += 1
    k += 1
    time.sleep(max(0.0, t0 + k / rate - time.monotonic()))
elapsed = time.monotonic() - t0
time.sleep(1.0)
print(sent, elapsed, flush=True)
node.destroy_node()
rclpy.try_shutdown()
"""


def _env(domain: int) -> dict[str, str]:
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    env["PYTHONPATH"] = os.pathsep.join([*map(str, SOURCES), env.get("PYTHONPATH", "")])
    return env


def _cpu_s(pid: int) -> float:
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def bench_writer(n: int = 100_000) -> None:
    """Appending pre-serialized messages with BagWriter (no DDS)."""
    from tipover_predictor.bags.metadata import qos_dict
    from tipover_predictor.bags.topics import PROJECT_TOPICS
    from tipover_predictor.bags.types import project_typestore
    from tipover_predictor.bags.writer import BagWriter

    store = project_typestore()
    msgtype, profile = PROJECT_TOPICS["/joint_states"]
    cls = store.types[msgtype]
    import numpy as np

    header = store.types["std_msgs/msg/Header"](
        stamp=store.types["builtin_interfaces/msg/Time"](sec=1, nanosec=0), frame_id=""
    )
    data = bytes(
        store.serialize_cdr(
            cls(
                header=header,
                name=["boom_joint", "stick_joint"],
                position=np.ones(2),
                velocity=np.ones(2),
                effort=np.ones(2),
            ),
            msgtype,
        )
    )
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        with BagWriter(Path(tmp) / "bag") as w:
            w.add_topic("/joint_states", msgtype, [qos_dict(profile)])
            for i in range(n):
                w.write("/joint_states", data, i * 1_000_000)
        dt = time.perf_counter() - t0
    print(f"writer alone: {n / dt:,.0f} msg/s ({len(data)} B JointState, zstd chunks)")


def bench_recorder(rates: list[float], duration: float) -> None:
    """The recorder node against a publisher process, over DDS."""
    from tipover_predictor.bags.reader import BagReader

    print(f"recorder over DDS, full topic set, {duration:.0f} s per rate:")
    print("  base rate   sent msg/s   recorded msg/s   lost   recorder CPU")
    domain = 1 + (os.getpid() + 50) % 101
    for rate in rates:
        with tempfile.TemporaryDirectory() as tmp:
            bag = Path(tmp) / "bag"
            env = _env(domain)
            rec = subprocess.Popen(
                [
                    sys.executable,
                    "-m",
                    "tipover_predictor.bags.recorder_node",
                    "--ros-args",
                    "--log-level",
                    "warn",
                    "-p",
                    f"output:={bag}",
                ],
                env=env,
            )
            pub = subprocess.Popen(
                [sys.executable, "-c", _PUBLISHER, str(rate), str(duration)],
                env=env,
                stdout=subprocess.PIPE,
                text=True,
            )
            started = pub.stdout.readline().strip() == "start"
            cpu0 = _cpu_s(rec.pid)
            result = pub.stdout.read().split()
            pub.wait(timeout=duration + 90)
            cpu = _cpu_s(rec.pid) - cpu0
            rec.send_signal(signal.SIGINT)
            rec.wait(timeout=60)
            if not started or pub.returncode != 0 or len(result) != 2:
                print(f"  {rate:6.0f} Hz   publisher failed (exit {pub.returncode})")
                return
            sent, elapsed = int(result[0]), float(result[1])
            with BagReader(bag) as r:
                recorded = r.message_count
            print(
                f"  {rate:6.0f} Hz   {sent / elapsed:10,.0f}   {recorded / elapsed:14,.0f}"
                f"   {sent - recorded:4d}   {cpu / (elapsed + 1.0):6.0%} of a core"
            )


def bench_evaluate() -> None:
    """Offline evaluation of the committed pick-and-place bag (or a freshly made one)."""
    from tipover_predictor.bags.evaluate import evaluate_bag
    from tipover_predictor.bags.make_bags import make_bag
    from tipover_predictor.bags.reader import BagReader

    with tempfile.TemporaryDirectory() as tmp:
        bag = REPO / "bags/pick_and_place"
        if not bag.is_dir():
            bag = make_bag(Path(tmp) / "pick_and_place")
        with BagReader(bag) as r:
            joints = r.topics["/joint_states"].count
            span = (r.end_ns - r.start_ns) * 1e-9
        evaluate_bag(bag, output=None)  # warm the compiled kernels' cache
        t0 = time.perf_counter()
        ev = evaluate_bag(bag, output=Path(tmp) / "out", csv_path=Path(tmp) / "out.csv")
        dt = time.perf_counter() - t0
    print(
        f"offline evaluation of {bag.name} ({span:.1f} s, {joints} joint states, "
        f"{len(ev.cycles)} cycles): {dt:.2f} s = {joints / dt:,.0f} joint states/s = "
        f"{span / dt:.2f}x real time ({dt / len(ev.cycles) * 1e3:.2f} ms per cycle)"
    )


def main() -> None:
    """Run the three benchmarks."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--duration", type=float, default=5.0, help="seconds per rate")
    parser.add_argument(
        "--rates",
        type=float,
        nargs="+",
        default=[100, 200, 400, 800, 1600],
        help="base rates to record at [Hz] (default: 100 200 400 800 1600)",
    )
    args = parser.parse_args()
    bench_writer()
    bench_recorder(args.rates, args.duration)
    bench_evaluate()


if __name__ == "__main__":
    main()
