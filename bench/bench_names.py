"""Named workspaces and results against positional ones, in one run (issue 14): prints figures.

    python bench/bench_names.py [--base REV]

The compiled kernels address their workspaces, stages and results by name (named tuples,
``IntEnum`` indices) and share one definition of the derivative and of the moment margin
between the general and the fast paths. This times the hot kernels of the current tree and of
``REV`` (default: the branch point from ``main``) in one process: ``REV``'s core package is
taken out of git (``git archive``) and imported beside the current one as
``tipover_core_base``. The two sides are timed in turn, nine rounds of CPU time, and the best
of each is printed with the ratio:

* ``deriv``: the general derivative, valve drive, compliant base, inside ``integrator.run``
  (RK4, four derivatives a step);
* ``deriv_hold``: the rollouts' derivative in a compiled loop;
* ``moment_fractions``: the rollouts' scoring of a state in a compiled loop;
* ``rollout``: one 3 s rollout (``rollout_kernel``, adaptive Dormand–Prince, held commands).

It also says whether both sides give the same bits (the derivatives, the RK4 run and the
rollout scores). Asserts nothing.
"""

from __future__ import annotations

import argparse
import importlib
import io
import math
import re
import subprocess
import sys
import tarfile
import tempfile
import time
import timeit
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
CORE = Path("ros2_ws/src/tipover_core")

BASE_PACKAGE = "tipover_core_base"
"""The name the base's core package is imported under."""

ROUNDS = 9
"""Timed calls of each kernel per side, the two sides in turn; the best counts. The time is
the process's CPU time, not the wall clock: on a shared machine a wall-clock figure mostly
measures the other processes (the kernels timed are single-threaded)."""

N_DERIV = 20_000
"""Derivative evaluations in one timed call of the compiled loops."""

PER_CALL = {"deriv": N_DERIV, "deriv_hold": N_DERIV, "moment_fractions": N_DERIV, "rollout": 1}
"""Evaluations in one timed call of each kernel."""


def _kernels(package: str) -> dict[str, Callable[[], Any]]:
    """The timed calls of ``package`` (the current core or the base's copy), warmed up."""
    import numba

    def mod(name: str) -> Any:
        return importlib.import_module(f"{package}.{name}")

    integ, roll = mod("integrator"), mod("rollout")
    deriv_hold, new_workspace = integ.deriv_hold, integ.new_workspace
    moment_fractions = roll.moment_fractions

    @numba.njit
    def hold_loop(mp, hp, y, phase, u, dy, n):
        ws = new_workspace()
        s = 0.0
        for _ in range(n):
            deriv_hold(mp, hp, y, phase, u, dy, ws)
            s += dy[7]
        return s

    @numba.njit
    def fractions_loop(mp, q, phase, n):
        pos = np.empty((4, 2))
        edges = np.empty((2, 2))
        s = 0.0
        for _ in range(n):
            ff, fr, xc, _, _ = moment_fractions(mp, q, phase, pos, edges)
            s += ff + fr + xc
        return s

    model = mod("model").LogLoaderModel()
    mp, hp = model.mp, model.hp
    q = model.static_equilibrium(0.3, -1.0)
    qd = np.array([0.0, 0.0, 0.0, -0.1, 0.3])
    u = np.array([-0.4, 1.0])
    h = mod("estimate").estimate_hydraulics(mp, hp, q, 1, None, (-0.4, 1.0), 1e6)
    y0 = np.concatenate([q, qd, h])
    sched_t, sched_v = np.array([0.0, 1e9]), np.array([u, u])
    valves, compliant = integ.DRIVE_VALVES, integ.CONTACT_COMPLIANT
    ny, naux = integ.NY, integ.NAUX
    steps = N_DERIV // 4
    dy, out_y, res = np.empty(ny), np.empty((2, ny)), np.empty(roll.N_RESULT)
    out_t, out_phase, out_aux = np.empty(2), np.empty(2, dtype=np.int64), np.empty((2, naux))

    def rk4_run() -> None:
        integ.run(mp, hp, valves, compliant, y0.copy(), 1, 0.0, 1e-4, steps, steps, sched_t,
                  sched_v, out_t, out_y, out_phase, out_aux, 1.0)  # fmt: skip

    calls: dict[str, Callable[[], Any]] = {
        "deriv": rk4_run,
        "deriv_hold": lambda: hold_loop(mp, hp, y0, 1, u, dy, N_DERIV),
        "moment_fractions": lambda: fractions_loop(mp, q, 1, N_DERIV),
        "rollout": lambda: roll.rollout_kernel(mp, hp, y0, 1, u, 3.0, 0.05, 1e-6, 1.0, res),
    }
    for call in calls.values():
        call()
    general = np.empty(ny)
    integ.deriv_once(mp, hp, valves, compliant, 0.0, y0, 1, sched_t, sched_v, general,
                     np.zeros(naux))  # fmt: skip
    calls["bits"] = lambda: b"".join(a.tobytes() for a in (general, dy, out_y, res))
    return calls


def _checkout(rev: str) -> Path:
    """``rev``'s core package out of git as :data:`BASE_PACKAGE`; returns its parent directory.

    Renamed, so that it imports beside the current one in the same process. A fixed path named
    after the commit: numba's cache knows a kernel by its file's path and time, so a second
    run loads the base's kernels instead of compiling them again.
    """
    commit = subprocess.run(["git", "rev-parse", rev], cwd=ROOT, check=True,
                            capture_output=True, text=True).stdout.strip()  # fmt: skip
    root = Path(tempfile.gettempdir(), f"tipover-base-{commit[:12]}")
    package = root / BASE_PACKAGE
    if not (package / "__init__.py").is_file():
        archive = subprocess.run(["git", "archive", commit, f"{CORE}/tipover_core"], cwd=ROOT,
                                 check=True, capture_output=True).stdout  # fmt: skip
        with tarfile.open(fileobj=io.BytesIO(archive)) as tar:
            tar.extractall(root, filter="data")
        (root / CORE / "tipover_core").rename(package)
        for path in package.glob("*.py"):
            path.write_text(re.sub(r"\btipover_core\b", BASE_PACKAGE, path.read_text()))
    return root


def _base_rev() -> str:
    out = subprocess.run(["git", "merge-base", "HEAD", "main"], cwd=ROOT, check=True,
                         capture_output=True, text=True)  # fmt: skip
    return out.stdout.strip()


def main() -> None:
    """Time both sides and print the figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--base", help="the commit to compare with (default: merge-base main)")
    args = parser.parse_args()
    base = args.base or _base_rev()
    # the working tree's core, not a copy that colcon installed before the last edit
    sys.path[:0] = [str(ROOT / CORE), str(_checkout(base))]
    sides = {"before": _kernels(BASE_PACKAGE), "after": _kernels("tipover_core")}
    best = {side: dict.fromkeys(PER_CALL, math.inf) for side in sides}
    for _ in range(ROUNDS):  # the two sides in turn, so that the machine's load falls on both
        for side, calls in sides.items():
            for key, n in PER_CALL.items():
                number = 10 if key == "rollout" else 1
                timer = timeit.Timer(calls[key], timer=time.process_time)
                t = timer.timeit(number) / number / n
                best[side][key] = min(best[side][key], t)
    print(f"before: {base[:12]} (as {BASE_PACKAGE})   after: the working tree of {ROOT}")
    print(f"{'kernel':18s} {'before':>12s} {'after':>12s} {'after/before':>13s}")
    for key in PER_CALL:
        b, a = best["before"][key], best["after"][key]
        unit, scale = ("ms", 1e3) if key == "rollout" else ("µs", 1e6)
        print(f"{key:18s} {b * scale:9.3f} {unit} {a * scale:9.3f} {unit} {a / b:13.3f}")
    same = sides["before"]["bits"]() == sides["after"]["bits"]()
    print(f"same bits (derivatives, RK4 run, rollout scores): {'yes' if same else 'NO'}")


if __name__ == "__main__":
    main()
