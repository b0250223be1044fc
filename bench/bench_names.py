"""Named workspaces and results against positional ones, in one run (issue 14): prints figures.

    python bench/bench_names.py [--base REV]

The compiled kernels address their workspaces, stages and results by name (named tuples,
``IntEnum`` indices) and share one definition of the derivative and of the moment margin
between the general and the fast paths. This measures the hot kernels of the current tree and
of ``REV`` (default: the branch point from ``main``), each in a subprocess that imports its own
``tipover_core`` (``REV``'s taken out of git by ``git archive``, compiled into its own numba
cache), alternately twice, and prints the best of each with the ratio:

* ``deriv``: the general derivative, valve drive, compliant base, inside ``integrator.run``
  (RK4, four derivatives a step);
* ``deriv_hold``: the rollouts' derivative in a compiled loop;
* ``moment_fractions``: the rollouts' scoring of a state in a compiled loop;
* one 3 s rollout (``rollout_kernel``, adaptive Dormand–Prince, held commands).

It also says whether both trees give the same bits (the derivatives and the rollout scores).
Asserts nothing.
"""

from __future__ import annotations

import argparse
import hashlib
import io
import json
import os
import subprocess
import sys
import tarfile
import tempfile
import timeit
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
CORE = Path("ros2_ws/src/tipover_core")

N_DERIV = 20_000
"""Derivative evaluations per timed call of the compiled loops."""


def _measure() -> dict[str, object]:
    """Time the kernels of the ``tipover_core`` on the path; figures in seconds per call."""
    import numba

    import tipover_core
    from tipover_core.estimate import estimate_hydraulics
    from tipover_core.integrator import (
        CONTACT_COMPLIANT,
        DRIVE_VALVES,
        NAUX,
        NY,
        deriv_hold,
        deriv_once,
        new_workspace,
        run,
    )
    from tipover_core.model import LogLoaderModel
    from tipover_core.rollout import N_RESULT, moment_fractions, rollout_kernel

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

    model = LogLoaderModel()
    mp, hp = model.mp, model.hp
    q = model.static_equilibrium(0.3, -1.0)
    qd = np.array([0.0, 0.0, 0.0, -0.1, 0.3])
    u = np.array([-0.4, 1.0])
    h = estimate_hydraulics(mp, hp, q, 1, None, (-0.4, 1.0), 1e6)
    y0 = np.concatenate([q, qd, h])
    sched_t, sched_v = np.array([0.0, 1e9]), np.array([u, u])
    phase = 1

    dy = np.empty(NY)
    general = np.empty(NY)
    deriv_once(mp, hp, DRIVE_VALVES, CONTACT_COMPLIANT, 0.0, y0, phase, sched_t, sched_v,
               general, np.zeros(NAUX))  # fmt: skip
    hold_loop(mp, hp, y0, phase, u, dy, 1)

    steps = N_DERIV // 4
    out_t, out_y = np.empty(2), np.empty((2, NY))
    out_phase, out_aux = np.empty(2, dtype=np.int64), np.empty((2, NAUX))

    def rk4_run() -> None:
        run(mp, hp, DRIVE_VALVES, CONTACT_COMPLIANT, y0.copy(), phase, 0.0, 1e-4, steps, steps,
            sched_t, sched_v, out_t, out_y, out_phase, out_aux, 1.0)  # fmt: skip

    rk4_run()
    fractions_loop(mp, q, phase, 1)
    res = np.empty(N_RESULT)

    def rollout() -> None:
        rollout_kernel(mp, hp, y0, phase, u, 3.0, 0.05, 1e-6, 1.0, res)

    rollout()

    def best(f, number: int) -> float:
        return min(timeit.repeat(f, number=number, repeat=5)) / number

    figures = {
        "deriv": best(rk4_run, 1) / N_DERIV,
        "deriv_hold": best(lambda: hold_loop(mp, hp, y0, phase, u, dy, N_DERIV), 1) / N_DERIV,
        "moment_fractions": best(lambda: fractions_loop(mp, q, phase, N_DERIV), 1) / N_DERIV,
        "rollout": best(rollout, 10),
    }
    digest = hashlib.sha256()
    for arr in (general, dy, out_y, res):
        digest.update(np.ascontiguousarray(arr).tobytes())
    return {"core": tipover_core.__file__, "figures": figures, "bits": digest.hexdigest()}


def _run_side(core_dir: Path) -> dict[str, object]:
    """One ``--measure`` subprocess with ``core_dir`` first on the path."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(core_dir), os.environ.get(
        "PYTHONPATH", "")]))  # fmt: skip
    done = subprocess.run([sys.executable, __file__, "--measure"], env=env, check=True,
                          capture_output=True, text=True)  # fmt: skip
    result: dict[str, object] = json.loads(done.stdout.splitlines()[-1])
    if not str(result["core"]).startswith(str(core_dir)):
        raise RuntimeError(f"measured {result['core']}, not the tree under {core_dir}")
    return result


def _checkout(rev: str) -> Path:
    """``rev``'s core package extracted from git, in a directory named after the commit.

    A fixed path with git's file times: numba's cache knows a kernel by its file's path and
    time, so a second run loads the base's kernels instead of compiling them again.
    """
    commit = subprocess.run(["git", "rev-parse", rev], cwd=ROOT, check=True,
                            capture_output=True, text=True).stdout.strip()  # fmt: skip
    root = Path(tempfile.gettempdir(), f"tipover-base-{commit[:12]}")
    if not (root / CORE / "tipover_core" / "__init__.py").is_file():
        archive = subprocess.run(["git", "archive", commit, str(CORE)], cwd=ROOT, check=True,
                                 capture_output=True).stdout  # fmt: skip
        with tarfile.open(fileobj=io.BytesIO(archive)) as tar:
            tar.extractall(root, filter="data")
    return (root / CORE).resolve()


def _base_rev() -> str:
    out = subprocess.run(["git", "merge-base", "HEAD", "main"], cwd=ROOT, check=True,
                         capture_output=True, text=True)  # fmt: skip
    return out.stdout.strip()


def main() -> None:
    """Measure both trees and print the figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--base", help="the commit to compare with (default: merge-base main)")
    parser.add_argument("--measure", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.measure:
        print(json.dumps(_measure()))
        return
    base = args.base or _base_rev()
    sides = {"before": _checkout(base), "after": (ROOT / CORE).resolve()}
    runs: dict[str, list[dict[str, object]]] = {"before": [], "after": []}
    for _ in range(2):  # alternately, so that the machine's load falls on both
        for name, core_dir in sides.items():
            runs[name].append(_run_side(core_dir))
    print(f"before: {base[:12]}   after: working tree of {ROOT}")
    print(f"{'kernel':18s} {'before':>12s} {'after':>12s} {'after/before':>13s}")
    for key in runs["before"][0]["figures"]:  # type: ignore[union-attr]
        b = min(r["figures"][key] for r in runs["before"])  # type: ignore[index]
        a = min(r["figures"][key] for r in runs["after"])  # type: ignore[index]
        unit, scale = ("ms", 1e3) if key == "rollout" else ("µs", 1e6)
        print(f"{key:18s} {b * scale:9.3f} {unit} {a * scale:9.3f} {unit} {a / b:13.3f}")
    same = {r["bits"] for r in runs["before"] + runs["after"]}
    print(f"same bits (derivatives, RK4 run, rollout scores): {'yes' if len(same) == 1 else 'NO'}")


if __name__ == "__main__":
    main()
