"""Horizon rollouts and the monitor's cycle (issue 5): prints figures, asserts nothing.

    python bench/bench_rollout.py

One 3 s rollout (adaptive Dormand–Prince steps of at most 50 ms, hydraulics included); both
branches of a prediction, one after the other and in one parallel call
(``Predictor.rollouts``), and a batch of 64 such rollouts, with the ratios measured in the
same run; then the full monitor cycle (state estimation, current margins, both branches, one
hypothesis every third cycle) on the pick-and-place, with the CPU share that gives at 50 Hz,
and the offline evaluation of the same run with the cycles' rollouts batched as
``tipover evaluate`` does.
"""

from __future__ import annotations

import time
import timeit

import numpy as np

from tipover_core.estimate import estimate_hydraulics
from tipover_core.evaluate import monitor_simulation
from tipover_core.monitor import Monitor
from tipover_core.predict import Predictor, Rollout
from tipover_core.scenarios import load_scenario


def main() -> None:
    """Run the benchmark and print its figures."""
    scen = load_scenario("pick_and_place")
    model = scen.model()
    q = model.static_equilibrium(0.3, -1.0)
    qd = np.array([0.0, 0.0, 0.0, -0.1, 0.3])
    h = estimate_hydraulics(model.mp, model.hp, q, 1, None, (-0.4, 1.0), 1e6)
    pred = Predictor(model.hp)
    pred.predict(model.mp, q, qd, h, 1, (-0.4, 1.0))
    n = 50
    one = min(timeit.repeat(lambda: pred.branch(model.mp, q, qd, h, 1, (-0.4, 1.0)),
                            number=n, repeat=5)) / n  # fmt: skip
    both = min(timeit.repeat(lambda: pred.predict(model.mp, q, qd, h, 1, (-0.4, 1.0)),
                             number=n, repeat=5)) / n  # fmt: skip
    serial = min(timeit.repeat(lambda: (pred.branch(model.mp, q, qd, h, 1, (-0.4, 1.0)),
                                        pred.branch(model.mp, q, qd, h, 1, (0.0, 0.0))),
                               number=n, repeat=5)) / n  # fmt: skip
    jobs = [Rollout(model.mp, q, qd, h, 1, (-0.4 * k / 63, 1.0)) for k in range(64)]
    pred.rollouts(jobs)
    batch = min(timeit.repeat(lambda: pred.rollouts(jobs), number=2, repeat=5)) / 2
    steps = pred.branch(model.mp, q, qd, h, 1, (-0.4, 1.0)).steps
    print(f"one 3 s rollout ({steps:3d} DP5 steps)      {one * 1e3:6.2f} ms = "
          f"{3.0 / one:5.0f}x real time")  # fmt: skip
    print(f"both branches, one after the other   {serial * 1e3:6.2f} ms")
    print(f"both branches, one parallel call     {both * 1e3:6.2f} ms  "
          f"({serial / both:.2f}x faster)")  # fmt: skip
    print(f"64 rollouts in one call              {batch * 1e3:6.2f} ms = "
          f"{batch / 64 * 1e3:.2f} ms each ({one * 64 / batch:.2f}x the serial rate)")  # fmt: skip

    res = scen.run()
    monitor = Monitor(model)
    monitor.warm_up()
    t0, w0 = time.process_time(), time.perf_counter()
    timeline = monitor_simulation(monitor, res, scen.valves_at)
    cpu, wall = time.process_time() - t0, time.perf_counter() - w0
    cycles = np.array([o.cycle_time for o in timeline.outputs]) * 1e3
    print(f"monitor cycle over the scenario      median {np.median(cycles):.2f} ms, "
          f"p99 {np.percentile(cycles, 99):.2f} ms, max {cycles.max():.2f} ms")  # fmt: skip
    # process time counts every thread: the share of one core the monitor needs at 50 Hz
    share = cpu / timeline.t.size * 50 * 100
    print(f"CPU at 50 Hz                         {share:.1f} % of one core")
    print(f"cycle by cycle, offline              {res.t[-1] / wall:.1f}x real time "
          f"({timeline.t.size} cycles, {wall:.2f} s wall, {cpu:.2f} s CPU)")  # fmt: skip


if __name__ == "__main__":
    main()
