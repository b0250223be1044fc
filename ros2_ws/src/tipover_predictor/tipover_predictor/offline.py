"""``tipover simulate``: a scenario run offline through the model and the monitor (no DDS).

    tipover simulate [pick_and_place] [--rigid] [--plot out.png] [--csv out.csv]

Prints a summary (lift-off, peak forward rotation, settling, the friction the locked pivot
needs, the monitor's first WARNING and DANGER and their lead times) and writes a figure of the
base pitch, the front-edge movement and the rear-edge lift with the alert levels behind them.
"""

from __future__ import annotations

import argparse
import csv
import math
from pathlib import Path

import numpy as np

from tipover_core.alerts import AlertLevel
from tipover_core.evaluate import monitor_simulation, summarize
from tipover_core.monitor import Monitor
from tipover_core.scenarios import bundled_scenarios, load_scenario
from tipover_core.simulate import SimResult

LEVEL_COLOURS = {AlertLevel.CAUTION: "#fff3b0", AlertLevel.WARNING: "#ffc38a",
                 AlertLevel.DANGER: "#ff8a8a"}  # fmt: skip


def settling_time(res: SimResult, tol: float = math.radians(0.1)) -> float:
    """Last time the pitch is farther than ``tol`` [rad] from its final value [s]."""
    off = np.nonzero(np.abs(res.pitch - res.pitch[-1]) > tol)[0]
    return float(res.t[off[-1]]) if off.size else 0.0


def friction_demand(res: SimResult) -> float:
    """Largest ratio of the pivot's friction to its normal force [1].

    Taken over the samples whose normal force is at least 10 % of the machine's weight (the
    ratio is meaningless near 0).
    """
    pivot_force = np.where(res.phase == 2, res.edge_forces[:, 1], res.edge_forces[:, 0])
    pivot_force = np.where(res.phase == 0, res.edge_forces.sum(axis=1), pivot_force)
    weight = res.edge_forces[0].sum()
    ok = pivot_force > 0.1 * weight
    return float(np.max(np.abs(res.friction[ok]) / pivot_force[ok])) if ok.any() else math.nan


def plot(res: SimResult, rigid: SimResult | None, timeline, path: Path, title: str) -> None:
    """Pitch, front-edge movement and rear-edge lift over time, alert levels shaded."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 1, figsize=(9, 8), sharex=True, constrained_layout=True)
    lv = timeline.levels
    for ax in axes:
        for level, colour in LEVEL_COLOURS.items():
            on = lv == level
            edges = np.diff(np.concatenate([[0], on.astype(int), [0]]))
            for a, b in zip(np.nonzero(edges == 1)[0], np.nonzero(edges == -1)[0], strict=True):
                ax.axvspan(
                    timeline.t[a], timeline.t[min(b, lv.size - 1)], color=colour, lw=0, alpha=0.6
                )
        ax.grid(alpha=0.3)
    rotation = -np.degrees(res.pitch)
    axes[0].plot(res.t, rotation, color="C0", label="compliant base (this model)")
    if rigid is not None:
        axes[0].plot(rigid.t, -np.degrees(rigid.pitch), color="C3", ls="--",
                     label="rigid contact (reference [1])")  # fmt: skip
    axes[0].set_ylabel("forward rotation [°]")
    axes[0].set_title(title)
    front_drop = (res.edge_heights[0, 1] - res.edge_heights[:, 1]) * 100.0
    axes[1].plot(res.t, front_drop, color="C1")
    axes[1].set_ylabel("front edge B down [cm]")
    axes[2].plot(res.t, np.maximum(res.rear_lift, 0.0) * 100.0, color="C2")
    axes[2].set_ylabel("rear edge A lift [cm]")
    axes[2].set_xlabel("time [s]")
    handles = [plt.Rectangle((0, 0), 1, 1, color=c, alpha=0.6, label=f"alert {lvl.name}")
               for lvl, c in LEVEL_COLOURS.items()]  # fmt: skip
    axes[0].legend(handles=axes[0].get_legend_handles_labels()[0] + handles, loc="upper left",
                   fontsize=8)  # fmt: skip
    fig.savefig(path, dpi=120)
    plt.close(fig)


def run(args: argparse.Namespace) -> int:
    """The ``simulate`` command."""
    scen = load_scenario(args.scenario)
    model = scen.model()
    res = scen.run(model, contact="rigid" if args.rigid else "compliant")
    timeline = monitor_simulation(Monitor(model), res, scen.valves_at)
    s = summarize(res, timeline, model)
    rigid = None if args.rigid else scen.run(model, contact="rigid")
    peak = -float(res.pitch.min())

    def t(x: float) -> str:
        return "never" if not math.isfinite(x) else f"{x:.2f} s"

    print(f"scenario {scen.name} ({'rigid' if args.rigid else 'compliant'} contact), "
          f"{res.t[-1]:.0f} s, payload {model.params.payload_mass:.0f} kg")  # fmt: skip
    rows = [
        ("rear-edge lift-off", t(s.liftoff)),
        ("peak forward rotation", f"{math.degrees(peak):.2f}° at {s.t_peak:.2f} s"),
        ("fell over", "yes" if res.fell else "no"),
        ("settled (pitch within 0.1° of final) after", t(settling_time(res))),
        ("pivot friction needed, max |F|/N (N >= 10 % of weight)", f"{friction_demand(res):.2f}"),
        ("monitor: first WARNING", t(s.first_warning)),
        ("monitor: first DANGER", t(s.first_danger)),
        ("WARNING lead to lift-off", t(s.warning_lead)),
        ("DANGER lead to peak rotation", t(s.danger_lead_to_peak)),
    ]
    if rigid is not None:
        rows.append(("rigid contact: peak forward rotation",
                     f"{math.degrees(-float(rigid.pitch.min())):.2f}°"))  # fmt: skip
    width = max(len(r[0]) for r in rows)
    for name, value in rows:
        print(f"  {name:<{width}}  {value}")
    if args.plot:
        plot(res, rigid, timeline, Path(args.plot), f"{scen.name}: base rotation and edges")
        print(f"figure: {args.plot}")
    if args.csv:
        with Path(args.csv).open("w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["t_s", "phase", "q2_m", "q3_rad", "q4_rad", "q5_rad", "y_rear_m",
                        "y_front_m", "f_rear_n", "f_front_n", "friction_n"])  # fmt: skip
            for i in range(res.t.size):
                w.writerow([f"{res.t[i]:.3f}", int(res.phase[i]), *res.q[i, 1:],
                            *res.edge_heights[i], *res.edge_forces[i],
                            res.friction[i]])  # fmt: skip
        print(f"time series: {args.csv}")
    return 0


def add_offline_commands(commands: argparse._SubParsersAction) -> None:
    """Register ``simulate`` on the ``tipover`` command."""
    p = commands.add_parser("simulate", help="a scenario offline: summary and figure")
    p.add_argument("scenario", nargs="?", default="pick_and_place",
                   help=f"bundled ({', '.join(bundled_scenarios())}) or a YAML path")  # fmt: skip
    p.add_argument("--rigid", action="store_true", help="rigid ground contact instead")
    p.add_argument("--plot", metavar="PNG", help="write the figure here")
    p.add_argument("--csv", metavar="CSV", help="write the time series here")
    p.set_defaults(func=run)
