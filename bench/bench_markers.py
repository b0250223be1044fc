"""Cost of the stability markers in the state publisher: prints figures, asserts nothing.

    python bench/bench_markers.py

Times, in CPU time, best of seven rounds: ``build`` (one ``MarkerBuilder.build``: mass centre,
edges, ghost pose, five markers) and ``serialize`` (its MarkerArray to CDR, what rclpy does on
publish). The state publisher does this at most 10 times per second of margin stamps, in its
own process: the predictor's cycle does not change (its node is not touched).
"""

from __future__ import annotations

import time
import timeit

import numpy as np
from rclpy.serialization import serialize_message

from tipover_core import description
from tipover_core.model import LogLoaderModel
from tipover_msgs_sim.msg import StabilityMargin
from tipover_sim.markers import MarkerBuilder


def main() -> None:
    """Time and print."""
    model = LogLoaderModel()
    builder = MarkerBuilder(model, description.urdf(model))
    margin = StabilityMargin(moment_margin_rear_fraction=0.8, moment_margin_front_fraction=0.3,
                             zmp_x=1.5, branch=StabilityMargin.BRANCH_HOLD,
                             predicted_peak_pitch=0.02, predicted_min_margin=0.2)  # fmt: skip
    q = np.array([0.0, 0.45, 0.01, 0.9, -2.2])
    array = builder.build(margin, q, 1)
    for name, fn in (("build", lambda: builder.build(margin, q, 1)),
                     ("serialize", lambda: serialize_message(array))):  # fmt: skip
        timer = timeit.Timer(fn, timer=time.process_time)
        n, _ = timer.autorange()
        best = min(timer.repeat(7, n)) / n
        print(f"{name:10s} {best * 1e6:8.1f} µs per array ({n} calls a round)")


if __name__ == "__main__":
    main()
