"""Benchmark of the recorder's loss with a numbered publisher (issue #17, item 5).

A publisher process sends std_msgs/UInt64 (the count in ``data``, 0, 1, 2, ...) on
``/numbered`` at a fixed rate for a duration, reliable with a deep history; the recorder node
records the topic with its defaults. For each rate it prints the messages sent, the numbers
missing from the bag, the loss the recorder reported (``custom_data``: sequence gaps,
message-lost events, queue-full drops) and the recorder's CPU use. Asserts nothing.

Run: ``python bench/bench_recorder.py [--duration S] [--rates HZ ...]`` in the environment
(``source scripts/env.sh``); it uses a private DDS domain and temporary directories.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[1]
SOURCES = [
    REPO / "ros2_ws/src" / pkg
    for pkg in ("tipover_core", "tipover_ros", "tipover_msgs_sim", "tipover_predictor")
]

# Waits for a subscriber, sends 0 alone, then 1.. at the rate for the duration, then one more
# after a pause (so that a loss at the end shows as a gap); prints the last number sent.
_PUBLISHER = r"""
import sys, time
import rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_msgs.msg import UInt64
rate, duration = float(sys.argv[1]), float(sys.argv[2])
rclpy.init()
node = rclpy.create_node("numbered_publisher")
pub = node.create_publisher(UInt64, "/numbered", QoSProfile(depth=10000,
                            reliability=ReliabilityPolicy.RELIABLE))
while pub.get_subscription_count() == 0:
    time.sleep(0.02)
time.sleep(0.5)
pub.publish(UInt64(data=0))
time.sleep(0.5)
n, start = 1, time.monotonic()
while (t := time.monotonic() - start) < duration:
    while n <= t * rate:
        pub.publish(UInt64(data=n))
        n += 1
    time.sleep(0.0005)
time.sleep(1.0)
pub.publish(UInt64(data=n))
time.sleep(1.0)
print(n, flush=True)
node.destroy_node()
rclpy.shutdown()
"""


def _env(domain: int) -> dict[str, str]:
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    env["PYTHONPATH"] = os.pathsep.join([*map(str, SOURCES), env.get("PYTHONPATH", "")])
    return env


def _cpu_s(pid: int) -> float:
    """User + system CPU time of process ``pid`` so far [s]."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def bench(rates: list[float], duration: float) -> None:
    """Print the loss per rate (see the module docstring)."""
    from rosbags.highlevel import AnyReader

    domain = 1 + (os.getpid() + 70) % 101
    print(f"numbered publisher, {duration:g} s per rate, recorder defaults (history_depth 1000)")
    print("rate [msg/s]  sent  missing  reported  (gaps, lost, queue)  recorder CPU [% core]")
    for rate in rates:
        with tempfile.TemporaryDirectory() as tmp:
            bag = Path(tmp) / "bag"
            env = _env(domain)
            rec = subprocess.Popen(
                [sys.executable, "-m", "tipover_predictor.bags.recorder_node", "--ros-args",
                 "-p", f"output:={bag}", "-p", "topics:=/numbered"],
                env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            )  # fmt: skip
            pub = subprocess.run(
                [sys.executable, "-c", _PUBLISHER, str(rate), str(duration)],
                env=env, capture_output=True, text=True, check=True,
            )  # fmt: skip
            cpu = _cpu_s(rec.pid)
            rec.send_signal(signal.SIGINT)
            rec.wait(timeout=60)
            last = int(pub.stdout.split()[-1])
            with AnyReader([bag]) as reader:
                got = sum(1 for _ in reader.messages())
            custom = yaml.safe_load((bag / "metadata.yaml").read_text())[
                "rosbag2_bagfile_information"
            ]["custom_data"]
            loss = json.loads(custom["dropped_by_topic"]).get("/numbered", {})
            counts = tuple(loss.get(k, 0) for k in ("sequence_gaps", "message_lost", "queue_full"))
            print(
                f"{rate:12.0f}  {last + 1:5d}  {last + 1 - got:7d}  {custom['dropped']:>8}"
                f"  {counts!s:20}  {100 * cpu / (duration + 4.0):5.0f} (incl. start-up)"
            )
        domain = 1 + domain % 101


def main() -> None:
    """Parse the options and run."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--duration", type=float, default=5.0, help="seconds per rate")
    parser.add_argument(
        "--rates", type=float, nargs="+", default=[2000, 5000, 8800, 12000], help="msg/s"
    )
    args = parser.parse_args()
    bench(args.rates, args.duration)


if __name__ == "__main__":
    main()
