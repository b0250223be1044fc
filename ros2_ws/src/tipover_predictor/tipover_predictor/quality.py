"""Prediction-quality benchmark of the monitor (issue 5).

Does the monitor warn early, rarely cry wolf, and keep doing so when its model is wrong?

    python -m tipover_predictor.quality                            # full table, printed
    python -m tipover_predictor.quality --output docs/quality.md   # ... and written (make quality)
    python -m tipover_predictor.quality --quick                    # nominal variant only

Every bundled scenario is simulated with the reference integrator (scipy, events) as ground
truth; the monitor then sees that run through its sensors, cycling at 50 Hz, with its own
model, which is deliberately wrong in the robustness variants:

* ``payload -20 %`` / ``+20 %``: the monitor assumes a payload 20 % lighter / heavier;
* ``suspension -30 %`` / ``+30 %``: it assumes stiffness and damping 30 % lower / higher;
* ``sensors``: noise on every sensor and 20 ms latency on the joint states and the IMU.

Figures: lift-off and point of no return from the ground truth; the first WARNING and DANGER
and their leads (event time minus alert time, positive = alert first); false alarms on the
safe runs as the number of separate WARNING / CAUTION episodes. Goals (issue 5): a WARNING
at least 1.5 s before lift-off on every tip-over scenario, in every variant; no DANGER and
at most one brief CAUTION on the safe runs.
"""

from __future__ import annotations

import argparse
import math
import sys
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tipover_core.evaluate import SensorModel, monitor_simulation, summarize
from tipover_core.monitor import Monitor, MonitorConfig
from tipover_core.scenarios import build_machine, bundled_scenarios, load_scenario
from tipover_predictor.arg_types import positive_int

SAFE = ("safe_pick_and_place",)
"""Scenarios in which nothing should be raised."""

NOISY = SensorModel(latency=0.02, joint_angle=1e-3, joint_rate=5e-3, effort=0.01, pitch=5e-4,
                    pitch_rate=2e-3, seed=1)  # fmt: skip


@dataclass(frozen=True)
class Variant:
    """How the monitor's view differs from the truth."""

    name: str
    payload_factor: float = 1.0
    suspension_factor: float = 1.0
    sensors: SensorModel | None = None


VARIANTS = (
    Variant("nominal"),
    Variant("payload -20 %", payload_factor=0.8),
    Variant("payload +20 %", payload_factor=1.2),
    Variant("suspension -30 %", suspension_factor=0.7),
    Variant("suspension +30 %", suspension_factor=1.3),
    Variant("sensors", sensors=NOISY),
)


def run_case(scenario_name: str, variant: Variant) -> dict[str, float | int | str]:
    """Ground truth and monitor for one scenario and variant; returns the summary row."""
    scen = load_scenario(scenario_name)
    truth_model = scen.model()
    truth = scen.run(truth_model, method="reference")
    p = truth_model.params
    s = p.suspension
    f = variant.suspension_factor
    believed = build_machine(
        scen, payload_mass=p.payload_mass * variant.payload_factor, k_rear=s.k_rear * f,
        k_front=s.k_front * f, b_rear=s.b_rear * f, b_front=s.b_front * f,
    )  # fmt: skip
    monitor = Monitor(believed, MonitorConfig())
    timeline = monitor_simulation(monitor, truth, scen.valves_at, sensors=variant.sensors)
    summary = summarize(truth, timeline, truth_model)
    cycle = np.array([o.cycle_time for o in timeline.outputs])
    row: dict[str, float | int | str] = {"scenario": scenario_name, "variant": variant.name}
    row.update({k: v for k, v in summary.as_dict().items() if k != "time_at_level"})
    row["caution_time"] = summary.time_at_level["CAUTION"]
    row["cycle_p99_ms"] = float(np.percentile(cycle, 99) * 1e3)
    return row


def _fmt(x: float | int | str, digits: int = 2) -> str:
    if isinstance(x, str):
        return x
    if isinstance(x, int):
        return str(x)
    if math.isnan(x):
        return "–"
    if math.isinf(x):
        return "never"
    return f"{x:.{digits}f}"


def table(rows: list[dict]) -> str:
    """Markdown table of the rows, one line per scenario and variant."""
    cols = [
        ("scenario", "scenario"), ("variant", "model/sensors"), ("liftoff", "lift-off [s]"),
        ("no_return", "no return [s]"), ("peak_pitch", "peak pitch [°]"),
        ("first_warning", "1st WARNING [s]"), ("warning_lead", "lead W→lift [s]"),
        ("first_danger", "1st DANGER [s]"), ("danger_lead", "lead D→lift [s]"),
        ("danger_lead_no_return", "lead D→no return [s]"),
        ("warning_episodes", "WARNING episodes"), ("caution_episodes", "CAUTION episodes"),
    ]  # fmt: skip
    lines = ["| " + " | ".join(h for _, h in cols) + " |", "|" + "---|" * len(cols)]
    for r in rows:
        cells = []
        for key, _ in cols:
            v = r[key]
            cells.append(_fmt(math.degrees(v) if key == "peak_pitch" else v))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def verdict(rows: list[dict]) -> list[str]:
    """The issue's goals, checked on the rows."""
    out = []
    tips = [r for r in rows if r["scenario"] not in SAFE]
    short = [r for r in tips if not (r["warning_lead"] >= 1.5)]
    out.append(
        f"WARNING >= 1.5 s before lift-off: {len(tips) - len(short)}/{len(tips)} tip-over cases"
        + ("" if not short else " — short: " + ", ".join(
            f"{r['scenario']} [{r['variant']}] {_fmt(r['warning_lead'])} s" for r in short))
    )  # fmt: skip
    missed = [r for r in tips if not math.isfinite(r["first_warning"]) or r["warning_lead"] < 0]
    out.append(f"missed (no WARNING before lift-off): {len(missed)}")
    safe = [r for r in rows if r["scenario"] in SAFE]
    bad = [r for r in safe if r["danger_episodes"] or r["warning_episodes"] or
           r["caution_episodes"] > 1]  # fmt: skip
    out.append(
        f"safe runs without DANGER/WARNING and with at most one CAUTION: "
        f"{len(safe) - len(bad)}/{len(safe)}"
        + ("" if not bad else " — failing: " + ", ".join(
            f"{r['scenario']} [{r['variant']}] W{r['warning_episodes']} "
            f"C{r['caution_episodes']} ({_fmt(r['caution_time'])} s)" for r in bad))
    )  # fmt: skip
    return out


EXPLANATION = """\
Ground truth comes from the reference integrator (scipy, events) on every bundled scenario
(`tipover_core/data/scenarios/`): the paper's tip-over pick-and-place, a safe pick-and-place, a
fast extension with a sudden stop (braking-induced lift-off), a slow creep over the
quasi-static limit (6 t), soft ground (k × 0.5), a heavier payload (7 t) and a backward rock
over the rear edge with an empty, raised arm (on a machine with a heavier counterweight: with
the paper's base the front edge does not lift). The monitor sees each run through its sensors
at 50 Hz with its own model, deliberately wrong in the variants.

The columns:

- **scenario**: the bundled scenario (ground truth).
- **model/sensors**: the monitor's view. `nominal`: its model is the truth's. `payload ±20 %`:
  its model's payload (the estimator's prior) is 20 % off, and the online estimate has to
  correct it. `suspension ±30 %`: edge stiffness and damping 30 % off. `sensors`: noise on
  every sensor and 20 ms latency on the joint states and the IMU.
- **lift-off [s]**: ground truth, the first time an edge leaves the ground (`never`: none does).
- **no return [s]**: ground truth, the mass centre beyond the pivot edge (or the machine fallen).
- **peak pitch [°]**: ground truth, the base pitch q3 of largest magnitude in the core's
  convention (positive nose up, so a forward tip is negative; the ROS messages give REP-103's,
  positive nose down); −57.30° is the 1 rad at which a run that fell over stops.
- **1st WARNING [s], 1st DANGER [s]**: the first cycle at that level or above (STALE skipped).
- **lead W→lift, lead D→lift, lead D→no return [s]**: the event's time minus the first alert at
  that level; positive means the alert came first, `–` that the event never happens.
- **WARNING episodes, CAUTION episodes**: separate stretches at that level or above (a STALE
  cycle ends one); on the safe runs, the false alarms.

Goals (issue 5): a WARNING at least 1.5 s before lift-off on every tip-over scenario in every
variant; no DANGER or WARNING and at most one brief CAUTION on the safe runs. The cycle times
are printed by the command, not written here: this file depends on the code only, so running
the command again on unchanged code gives the same file.
"""
"""What the written table's columns and variants mean (Markdown)."""


def document(rows: list[dict]) -> str:
    """The Markdown file ``--output`` writes: the table, the goals checked, what it all means."""
    scenarios = sorted({r["scenario"] for r in rows})
    variants = list(dict.fromkeys(r["variant"] for r in rows))
    parts = [
        "# Prediction quality",
        "",
        "Written by `tipover quality --output docs/quality.md` (`make quality`); do not edit. "
        f"{len(scenarios)} scenarios × {len(variants)} variants "
        f"({', '.join(f'`{v}`' for v in variants)}).",
        "",
        table(rows),
        "",
        *("- " + line for line in verdict(rows)),
        "",
        EXPLANATION,
    ]
    return "\n".join(parts)


def _options(ap: argparse.ArgumentParser) -> None:
    ap.add_argument("--quick", action="store_true", help="nominal variant only")
    ap.add_argument("--scenario", action="append", metavar="NAME",
                    help="only this scenario (repeat the option for more)")  # fmt: skip
    ap.add_argument("--workers", type=positive_int, default=2, help="processes (default 2)")
    ap.add_argument("--output", type=Path, metavar="MD",
                    help="also write the table, the goals and their explanation to this "
                    "Markdown file (make quality: docs/quality.md)")  # fmt: skip


def add_quality_command(commands: argparse._SubParsersAction) -> None:
    """Register ``quality`` on the ``tipover`` command."""
    p = commands.add_parser("quality", help="prediction-quality benchmark (table)")
    _options(p)
    p.set_defaults(func=run)


def main(argv: list[str] | None = None) -> int:
    """``python -m tipover_predictor.quality``."""
    from tipover_core.errors import TipoverError

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    _options(ap)
    try:
        return run(ap.parse_args(argv))
    except TipoverError as err:
        print(f"tipover quality: {err}", file=sys.stderr)
        return 1


def run(args: argparse.Namespace) -> int:
    """Run the benchmark, print the table and the goals, and write ``--output`` if given."""
    names = args.scenario or bundled_scenarios()
    for name in names:  # a typo is named at once, not from inside a worker
        load_scenario(name)
    variants = VARIANTS[:1] if args.quick else VARIANTS
    cases = [(n, v) for n in names for v in variants]
    with ProcessPoolExecutor(max_workers=args.workers) as pool:
        rows = list(pool.map(run_case, *zip(*cases, strict=True)))
    print(table(rows))
    print()
    for line in verdict(rows):
        print("- " + line)
    print(f"- predictor cycle p99 over all cases: {max(r['cycle_p99_ms'] for r in rows):.1f} ms")
    if args.output is not None:
        args.output.parent.mkdir(parents=True, exist_ok=True)
        args.output.write_text(document(rows), encoding="utf-8")
        print(f"wrote {args.output}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
