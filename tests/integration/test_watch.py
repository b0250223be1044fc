"""A killed or restarted predictor is STALE at the consumer (issue #17, item 3).

Simulator, predictor and a looping scenario player run as processes; a ``TipoverWatch`` runs
in the test. The predictor is SIGKILLed and restarted a few times: the watch must report
STALE after each kill, and STALE before the new predictor's first OK. The kill-to-STALE
latency is printed (``-s``); the issue asks for 0.5 s, the assertion allows 2 s for a noisy
machine.
"""

from __future__ import annotations

import time

import numpy as np
import pytest

pytestmark = [pytest.mark.ros, pytest.mark.slow]

KILLS = 3
READY_TIMEOUT_S = 60.0  # a predictor's first valid margin (numba compilation on a cold cache)
STALE_BOUND_S = 2.0  # generous: the figure is printed


def test_watch_reports_stale_on_kill_and_before_ok_on_restart(launch, probe):
    from tipover_msgs_sim.msg import TipoverAlert
    from tipover_predictor.watch import TipoverWatch

    stale = TipoverAlert.LEVEL_STALE
    changes: list[tuple[float, int, str]] = []  # (monotonic time [s], level, reason)
    watch = TipoverWatch(probe.node, lambda lv, why: changes.append((time.monotonic(), lv, why)))
    launch.start("simulator", "tipover_sim.simulator_node", scenario="safe_pick_and_place")
    launch.start("player", "tipover_sim.scenario_player", scenario="safe_pick_and_place", loop=True)
    latencies = []
    for i in range(KILLS + 1):
        predictor = launch.start(f"predictor{i}", "tipover_predictor.predictor_node")
        started = len(changes)
        assert probe.spin_until(lambda: watch.level != stale, READY_TIMEOUT_S), (
            changes,
            launch.logs(),
        )
        if i > 0:  # the restart: the new predictor's first level comes after a STALE
            assert changes[started - 1][1] == stale and changes[started][1] != stale, changes
        if i == KILLS:
            break
        probe.spin_for(1.0)  # some healthy margins
        predictor.kill()
        killed = time.monotonic()
        predictor.wait()
        assert probe.spin_until(lambda: watch.level == stale, 10.0), changes
        latency = changes[-1][0] - killed
        latencies.append(latency)
        print(f"\nkill {i + 1}: STALE after {latency * 1e3:.0f} ms ({changes[-1][2]})")
        probe.spin_for(0.5)  # let the lease run out too before the restart
    ms = np.array(latencies) * 1e3
    print(
        f"kill-to-STALE over {KILLS} kills: min {ms.min():.0f} ms, median {np.median(ms):.0f} ms,"
        f" max {ms.max():.0f} ms; level changes: {[(lv, why) for _, lv, why in changes]}"
    )
    assert max(latencies) < STALE_BOUND_S
    watch.destroy()
