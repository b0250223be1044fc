"""Time schedules evaluated inside compiled loops: piecewise-linear inputs, minimum-jerk motion.

A schedule is two arrays: knot times ``ts`` (n,) [s], strictly increasing, and values
``vs`` (n, 2) (valve commands [1], joint torques [N·m] or joint angles [rad], by use).
Before the first knot the first value holds, after the last knot the last value.
"""

from __future__ import annotations

from tipover_core._jit import njit


@njit
def _segment(ts, t):
    """Index k with ts[k] <= t < ts[k+1], clamped to [0, n-2] (n >= 2), or -1 / n-1 outside."""
    n = ts.shape[0]
    if t <= ts[0]:
        return -1
    if t >= ts[n - 1]:
        return n - 1
    lo, hi = 0, n - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if ts[mid] <= t:
            lo = mid
        else:
            hi = mid
    return lo


@njit
def linear(ts, vs, t, j):
    """Piecewise-linear value of column ``j`` at time ``t``."""
    k = _segment(ts, t)
    if k < 0:
        return vs[0, j]
    if k >= ts.shape[0] - 1:
        return vs[ts.shape[0] - 1, j]
    s = (t - ts[k]) / (ts[k + 1] - ts[k])
    return vs[k, j] + s * (vs[k + 1, j] - vs[k, j])


@njit
def min_jerk(ts, vs, t, j):
    """Minimum-jerk motion through the knots, at rest at every knot.

    Returns ``(position, velocity, acceleration)`` of column ``j`` at ``t`` (units of ``vs``
    per s⁰, s⁻¹, s⁻²).
    """
    k = _segment(ts, t)
    if k < 0:
        return vs[0, j], 0.0, 0.0
    if k >= ts.shape[0] - 1:
        return vs[ts.shape[0] - 1, j], 0.0, 0.0
    T = ts[k + 1] - ts[k]
    s = (t - ts[k]) / T
    d = vs[k + 1, j] - vs[k, j]
    s2 = s * s
    s3 = s2 * s
    pos = vs[k, j] + d * (10.0 * s3 - 15.0 * s3 * s + 6.0 * s3 * s2)
    vel = d * (30.0 * s2 - 60.0 * s3 + 30.0 * s2 * s2) / T
    acc = d * (60.0 * s - 180.0 * s2 + 120.0 * s3) / (T * T)
    return pos, vel, acc
