"""Benchmark of the model's hot path (issue 2): prints figures, asserts nothing.

    python bench/bench_dynamics.py

Per-call times of the compiled kernels and of the public API, the reference Lagrange–Euler
path for comparison, and the 24 s pick-and-place scenario with each integrator (wall time and
multiple of real time). Compilation is done (or loaded from numba's cache) before timing and
reported separately. Figures vary with the machine's load: compare ratios within one run.
"""

from __future__ import annotations

import time
import timeit

import numpy as np

t0 = time.perf_counter()
from tipover_core.hydraulics import hydraulics_rhs  # noqa: E402
from tipover_core.integrator import (  # noqa: E402
    CONTACT_COMPLIANT,
    DRIVE_VALVES,
    NAUX,
    NY,
    deriv_once,
)
from tipover_core.model import LogLoaderModel  # noqa: E402
from tipover_core.planar import dynamics_terms, forward_dynamics_into, suspension  # noqa: E402
from tipover_core.scenarios import load_scenario  # noqa: E402

t_import = time.perf_counter() - t0


def per_call_us(fn, n: int = 20000) -> float:
    """Best of 5 repeats, µs per call."""
    return min(timeit.repeat(fn, number=n, repeat=5)) / n * 1e6


def main() -> None:
    """Run the benchmark and print its figures."""
    model = LogLoaderModel()
    mp, hp = model.mp, model.hp
    q = model.static_equilibrium(0.5, -1.5)
    qd = np.array([0.0, 0.01, -0.02, 0.1, 0.3])
    tau = np.array([0.0, 0.0, 0.0, 3e5, -5e4])
    M, h, ts, edges, qdd = np.empty((5, 5)), np.empty(5), np.empty(5), np.empty(4), np.empty(5)
    hy = np.array([0.3, 2.0e7, 5e6, 0.5, 8e6, 4e6])
    u = np.array([0.3, 0.5])
    hdot = np.empty(6)
    y = np.concatenate([q, qd, hy])
    dy, aux = np.empty(NY), np.empty(NAUX)
    sched_t, sched_v = np.array([0.0, 1e9]), np.zeros((2, 2))

    t0 = time.perf_counter()
    dynamics_terms(mp, q, qd, 1, M, h)
    suspension(mp, q, qd, 1, ts, edges)
    forward_dynamics_into(mp, q, qd, tau, 1, M, h, ts, edges, qdd)
    hydraulics_rhs(hp, hy, u, q[3], q[4], qd[3], qd[4], hdot)
    deriv_once(mp, hp, DRIVE_VALVES, CONTACT_COMPLIANT, 0.0, y, 1, sched_t, sched_v, dy, aux)
    scen = load_scenario()
    scen.run(dt=1e-3)
    t_first = time.perf_counter() - t0

    def fd_kernel():
        forward_dynamics_into(mp, q, qd, tau, 1, M, h, ts, edges, qdd)

    def full_deriv():
        deriv_once(mp, hp, DRIVE_VALVES, CONTACT_COMPLIANT, 0.0, y, 1, sched_t, sched_v, dy, aux)

    rows = [
        ("M, C+G kernel (dynamics_terms)", per_call_us(lambda: dynamics_terms(mp, q, qd, 1, M, h))),
        ("suspension kernel", per_call_us(lambda: suspension(mp, q, qd, 1, ts, edges))),
        ("hydraulics_rhs kernel",
         per_call_us(lambda: hydraulics_rhs(hp, hy, u, q[3], q[4], qd[3], qd[4], hdot))),
        ("forward dynamics kernel", per_call_us(fd_kernel)),
        ("full state derivative (mech + hydraulics)", per_call_us(full_deriv)),
        ("LogLoaderModel.forward_dynamics (API)",
         per_call_us(lambda: model.forward_dynamics(q, qd, tau, 1))),
        ("forward_dynamics(reference=True) (LE)",
         per_call_us(lambda: model.forward_dynamics(q, qd, tau, 1, reference=True), n=200)),
    ]  # fmt: skip
    print(f"import {t_import:.2f} s; first calls (compile or load cache) {t_first:.2f} s\n")
    print(f"{'evaluation':45s} {'µs/call':>10s}")
    for name, us in rows:
        print(f"{name:45s} {us:10.2f}")
    api, ref = rows[5][1], rows[6][1]
    print(f"\nreference / fast forward dynamics: {ref / api:.0f}x")

    print(f"\n{'24 s pick-and-place':45s} {'wall s':>8s} {'x real time':>12s}")
    for label, kw in (
        ("RK4 dt = 1 ms", {"dt": 1e-3}),
        ("RK4 dt = 5 ms", {"dt": 5e-3}),
        ("reference (solve_ivp DOP853, events)", {"method": "reference"}),
    ):
        t0 = time.perf_counter()
        res = scen.run(**kw)
        wall = time.perf_counter() - t0
        print(f"{label:45s} {wall:8.3f} {res.t[-1] / wall:12.0f}")


if __name__ == "__main__":
    main()
