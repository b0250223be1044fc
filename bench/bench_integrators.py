"""What limits a rollout's steps: explicit against implicit integration (prints, asserts nothing).

    python bench/bench_integrators.py

A 3 s rollout under held valve commands from states every second along each scenario, by
the rollout kernel's adaptive Dormand–Prince 5(4) and by scipy's ``solve_ivp`` with the same
per-component tolerances (``tipover_core.dopri.ATOL``, ``rtol`` 1e-6) and step cap: the same
method (RK45), an eighth-order explicit one (DOP853) and the implicit Radau IIA and BDF. If the
chamber pressures' stiffness limited the explicit steps, the implicit methods would take far
fewer; where they take as many, the steps are set by the accuracy asked for. scipy integrates
in the starting phase's coordinates throughout (the kernel switches the pivot at lift-off):
both are the same physics, the unilateral springs carry no tension in either chart.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from tipover_core.dopri import ATOL
from tipover_core.integrator import CONTACT_COMPLIANT, DRIVE_VALVES, NAUX, NY, deriv_once
from tipover_core.predict import Predictor
from tipover_core.scenarios import bundled_scenarios, load_scenario

HORIZON, MAX_STEP, RTOL = 3.0, 0.1, 1e-6
METHODS = ("RK45", "DOP853", "Radau", "BDF")


def _starts(name: str):
    """Model, state, phase and held commands every second along scenario ``name``."""
    scen = load_scenario(name)
    model = scen.model()
    res = scen.run(model)
    for t in np.arange(0.5, res.t[-1] - 0.5, 1.0):
        i = int(np.searchsorted(res.t, t))
        y = np.concatenate([res.q[i], res.qd[i], res.h[i]])
        yield model, y, int(res.phase[i]), scen.valves_at(res.t[i])


def main() -> None:
    """Run the comparison and print steps and derivative evaluations per rollout."""
    print(f"3 s rollouts, tolerances of tipover_core.dopri, steps of at most "
          f"{MAX_STEP * 1e3:.0f} ms; per rollout: mean accepted steps / derivative "
          "evaluations")  # fmt: skip
    head = "".join(f"{m:>16s}" for m in ("kernel DP5", *METHODS))
    print(f"{'scenario':22s}{'n':>4s}{head}")
    total = {m: [0, 0] for m in ("kernel DP5", *METHODS)}
    count = 0
    for name in bundled_scenarios():
        rows = {m: [0, 0] for m in ("kernel DP5", *METHODS)}
        n = 0
        for model, y0, phase, u in _starts(name):
            pred = Predictor(model.hp, horizon=HORIZON, max_step=MAX_STEP, rtol=RTOL)
            r = pred.branch(model.mp, y0[:5], y0[5:10], y0[10:], phase, u)
            if abs(r.peak_pitch) > 0.5:
                continue  # a fall: the state leaves the model's range
            n += 1
            rows["kernel DP5"][0] += r.steps
            rows["kernel DP5"][1] += 6 * r.steps + 1  # first same as last; rejections not counted
            sched_t, sched_v = np.array([0.0, 1e9]), np.array([u, u], dtype=float)
            aux = np.zeros(NAUX)

            def f(t, y, phase=phase, sched_t=sched_t, sched_v=sched_v, aux=aux, mp=model.mp,
                  hp=model.hp):  # fmt: skip
                dy = np.empty(NY)
                deriv_once(mp, hp, DRIVE_VALVES, CONTACT_COMPLIANT, t, y, phase, sched_t,
                           sched_v, dy, aux)  # fmt: skip
                return dy

            for m in METHODS:
                sol = solve_ivp(f, (0.0, HORIZON), y0, method=m, rtol=RTOL, atol=ATOL,
                                max_step=MAX_STEP)  # fmt: skip
                # an implicit method's Jacobian is by finite differences: NY evaluations each
                evals = sol.nfev + NY * sol.njev
                rows[m][0] += sol.t.size - 1
                rows[m][1] += evals
        count += n
        cells = "".join(f"{rows[m][0] / n:8.0f} /{rows[m][1] / n:6.0f}" for m in rows)
        print(f"{name:22s}{n:4d}{cells}")
        for m in rows:
            total[m][0] += rows[m][0]
            total[m][1] += rows[m][1]
    cells = "".join(f"{total[m][0] / count:8.0f} /{total[m][1] / count:6.0f}" for m in total)
    print(f"{'all':22s}{count:4d}{cells}")
    print("(Radau and BDF: derivative evaluations include 16 per finite-difference Jacobian; "
          "they also factor the 16x16 iteration matrix on every step-size change)")  # fmt: skip


if __name__ == "__main__":
    main()
