"""Benchmark of ``tipover evaluate`` on one bag and on many: speed, start-up, throughput.

Prints, in one run:
* one bag (``bags/pick_and_place``): the start-up of a fresh process (imports, the model,
  the compiled kernels loaded from numba's cache) and the evaluation itself, as a multiple of
  the bag's real time;
* many bags (``--copies`` copies of the example bags): bag-seconds evaluated per wall second
  with 1 local worker (in this process, warm), 2 local workers (process pool, their start-up
  included) and a Dask ``LocalCluster`` of 2 workers (its start-up printed separately), and
  the ratios to 1 worker.

Run: ``python bench/bench_fleet.py [--copies N] [--workers N]`` in the environment
(``source scripts/env.sh``). Timings are printed, never asserted; the machine is shared.
"""

from __future__ import annotations

import argparse
import logging
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
BAGS = REPO / "bags"
EXAMPLES = ("pick_and_place", "pick_and_place_rigid", "safe_pick_and_place")

_ONE_BAG = r"""
import sys, time
t = time.perf_counter()
from tipover_predictor.bags.evaluate import evaluate_bag, OfflinePredictor, Settings
OfflinePredictor(Settings(pitch_source="imu")).monitor.step(0.0)  # model built, kernels loaded
start = time.perf_counter() - t
t = time.perf_counter()
ev = evaluate_bag(sys.argv[1])
print(start, time.perf_counter() - t, ev.summary.duration)
"""


def _one_bag(bag: Path) -> None:
    out = subprocess.run([sys.executable, "-c", _ONE_BAG, str(bag)], check=True,
                         capture_output=True, text=True).stdout.split()  # fmt: skip
    start, run, duration = map(float, out[-3:])
    print(f"one bag ({bag.name}, {duration:.1f} s): start-up {start:.2f} s, evaluation "
          f"{run:.2f} s = {duration / run:.1f}x real time "
          f"({duration / (start + run):.1f}x with start-up)")  # fmt: skip


def _fleet(root: Path, copies: int) -> list[Path]:
    for k in range(copies):
        for name in EXAMPLES:
            shutil.copytree(BAGS / name, root / f"{name}_{k}")
    from tipover_predictor.bags.fleet import find_bags

    return find_bags([str(root)])


def _throughput(label: str, bags: list[Path], **kw: object) -> float:
    from tipover_predictor.bags.evaluate import Settings
    from tipover_predictor.bags.fleet import evaluate_bags

    t = time.perf_counter()
    rows = evaluate_bags(bags, Settings(), **kw)  # type: ignore[arg-type]
    wall = time.perf_counter() - t
    bag_s = sum(r.duration for r in rows if r.status == "ok")
    failed = sum(r.status != "ok" for r in rows)
    print(f"{label:<28} {len(rows)} bags, {bag_s:.0f} bag-s in {wall:.1f} s = "
          f"{bag_s / wall:.1f} bag-s/s" + (f" ({failed} failed)" if failed else ""))  # fmt: skip
    return bag_s / wall


def main() -> None:
    """Run the benchmark once and print the figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--copies", type=int, default=2, help="copies of the example bags")
    parser.add_argument("--workers", type=int, default=2, help="workers of the parallel runs")
    args = parser.parse_args()

    _one_bag(BAGS / "pick_and_place")
    with tempfile.TemporaryDirectory() as tmp:
        bags = _fleet(Path(tmp), args.copies)
        from tipover_predictor.bags.evaluate import evaluate_bag

        evaluate_bag(bags[0])  # this process warm, as a pool worker is after its first bag
        one = _throughput("1 local worker (warm)", bags, workers=1)
        pool = _throughput(f"{args.workers} local workers (pool)", bags, workers=args.workers)
        from dask.distributed import Client, LocalCluster

        t = time.perf_counter()
        cluster = LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True,
                               dashboard_address=":0", silence_logs=logging.ERROR)  # fmt: skip
        with Client(cluster) as client:
            client.run(lambda: __import__("tipover_predictor.bags.evaluate"))
            print(f"LocalCluster start-up         {time.perf_counter() - t:.1f} s")
            dask = _throughput(f"LocalCluster, {args.workers} workers", bags,
                               scheduler=cluster.scheduler_address)  # fmt: skip
        cluster.close()
    print(f"ratios to 1 worker: pool {pool / one:.2f}, LocalCluster {dask / one:.2f}")


if __name__ == "__main__":
    main()
