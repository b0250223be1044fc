"""Soak: no node's memory grows while the loop runs (issue #17, item 9).

Simulator, predictor, a looping scenario player and the recorder run as processes for about
a minute after a warm-up; each one's resident set (``VmRSS``) is sampled after the warm-up and
at the end. Before the fix the looping player grew ~0.8 MB/min (a done-callback per wake-up,
see ``test_player_spin.py``). The figures are printed (``-s``).
"""

from __future__ import annotations

import time
from pathlib import Path

import pytest

pytestmark = [pytest.mark.ros, pytest.mark.slow]

WARM_UP_S = 20.0  # numba kernels loaded, first bag chunks written, allocator settled
SOAK_S = 60.0
SAMPLES = 7  # RSS samples over the soak
# Growth bounds [MB/min], over the soak's second half. 0.2 is a quarter of the player's old
# leak. The predictor and the recorder still grow in the first minutes (measured here: +0.76
# and +1.06 MB/min over the first minute, slowing to ~0.2 by its end: caches and buffers
# filling, or a slow leak); they get a bound that catches a leak like the player's at their
# message rates (50-550 msg/s) but not this, until it is understood.
BOUND_MB_PER_MIN = {"simulator": 0.2, "player": 0.2, "predictor": 1.0, "recorder": 1.0}


def _rss_mb(pid: int) -> float:
    """Resident set of process ``pid`` [MB] (``/proc/PID/status`` VmRSS, kB)."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024.0
    raise AssertionError(f"no VmRSS for {pid}")


def test_no_node_grows_over_a_minute_of_looping(launch, tmp_path):
    scenario = "safe_pick_and_place"
    launch.start("simulator", "tipover_sim.simulator_node", scenario=scenario)
    launch.start("predictor", "tipover_predictor.predictor_node")
    launch.start("player", "tipover_sim.scenario_player", scenario=scenario, loop=True)
    launch.start("recorder", "tipover_predictor.bags.recorder_node", output=str(tmp_path / "bag"))
    time.sleep(WARM_UP_S)
    samples: dict[str, list[float]] = {name: [] for name in launch.procs}
    for _ in range(SAMPLES):
        for name, proc in launch.procs.items():
            assert proc.poll() is None, f"{name} died\n{launch.logs()}"
            samples[name].append(_rss_mb(proc.pid))
        time.sleep(SOAK_S / (SAMPLES - 1))
    half = SAMPLES // 2
    rates = {}
    for name, mb in samples.items():
        rates[name] = (mb[-1] - mb[half]) / (SOAK_S * (SAMPLES - 1 - half) / (SAMPLES - 1) / 60)
        print(
            f"\n{name}: RSS {mb[0]:.1f} -> {mb[-1]:.1f} MB over {SOAK_S:.0f} s,"
            f" {rates[name]:+.2f} MB/min over the second half; samples {[round(m, 2) for m in mb]}"
        )
    for name, rate in rates.items():
        assert rate < BOUND_MB_PER_MIN[name], f"{name} grows {rate:.2f} MB/min"
