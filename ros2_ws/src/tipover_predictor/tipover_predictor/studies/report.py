"""``tipover report``: regenerate the study report (Markdown, PNG figures, CSV behind each).

One module, though over 400 lines: the Markdown's findings are written from the CSV files and
names (:data:`CSV`, :data:`PNG`) that the pipeline writes, so the text and the pipeline change
together.

Run from the repository root::

    python -m tipover_predictor.studies.report            # writes docs/report/
    python -m tipover_predictor.studies.report --quick    # coarse map (tests)

Order of work: every case is run (or taken from the cache), its numbers are written as CSV,
and figures, claims and the Markdown are then made from the CSV files read back — the report
shows exactly the data it ships. The report's text has no timings or counts, so regenerating
it with unchanged code gives the same files.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from tipover_core.capacity import RATED_FRACTION, reach_of_pose, static_tipping_load
from tipover_core.scenarios import build_machine, load_scenario
from tipover_predictor.studies import claims, figures, paper
from tipover_predictor.studies.cache import ResultCache, code_version
from tipover_predictor.studies.cases import DUMP_HEIGHT, DUMP_TIMES, Case
from tipover_predictor.studies.options import add_report_options, result_cache
from tipover_predictor.studies.stability_map import (
    FULL_GRID,
    QUICK_GRID,
    MapGrid,
    load_chart_table,
    map_table,
)
from tipover_predictor.studies.sweep import SweepOutcome, run_cases
from tipover_predictor.studies.tables import read_csv, write_csv

CSV = {
    "fig5": "fig5_link_motions.csv",
    "fig6": "fig6_base_motion.csv",
    "fig7": "fig7_stiffness.csv",
    "fig8": "fig8_damping.csv",
    "cases": "table_cases.csv",
    "claims": "claims.csv",
    "map": "stability_map.csv",
    "chart": "load_chart.csv",
}
"""CSV file of each table."""

CSV_CONTENT = {
    "fig5": "Figure 5: joint angles and the machine's points (edges, boom foot, boom tip, "
    "grapple) in W over time, nominal run",
    "fig6": "Figure 6: forward rotation, its static no-return limit, front and rear edge "
    "height above x0, phase",
    "fig7": "Figure 7: forward rotation over time per stiffness case, and the no-return limits",
    "fig8": "Figure 8: forward rotation over time per damping case, and the no-return limits",
    "cases": "the table of every paper case (also Figures 7c, 8c)",
    "claims": "the verdict on each claim of the paper, with its numbers",
    "map": "stability map: one row per payload × reach × stiffness case",
    "chart": "load chart: static tipping and rated loads over reach",
}
"""What each CSV holds."""

PNG = {
    "fig5": "fig5_link_motions.png",
    "fig6": "fig6_base_motion.png",
    "fig7": "fig7_stiffness.png",
    "fig8": "fig8_damping.png",
    "rotation_map": "map_peak_rotation.png",
    "lead_map": "map_warning_lead.png",
    "chart": "load_chart.png",
}
"""PNG file of each figure."""


@dataclass(frozen=True)
class ReportOutcome:
    """What :func:`build_report` did: the sweep's outcome and the files written."""

    sweep: SweepOutcome
    files: list[Path]


def _paper_dump_point() -> tuple[float, float]:
    """Reach [m] of the paper task's dump pose (its prescribed version) and its payload [kg]."""
    sc = load_scenario("pick_and_place")
    assert sc.prescribed is not None
    q4, q5 = sc.prescribed.v[2]
    params = build_machine(sc).params
    reach, _ = reach_of_pose(params, float(q4), float(q5))
    return reach, float(params.payload_mass)


def write_tables(out: Path, results: dict[Case, dict[str, Any]], grid: MapGrid) -> list[Path]:
    """Write every CSV of the report from the case results; returns the files."""
    nominal = results[paper.case()]
    x0 = build_machine().params.suspension.natural_length
    fig5 = paper.link_motion_table(nominal)
    fig5["spring_natural_length_m"] = [x0] * len(fig5["t_s"])

    def variants(param: str) -> list[Case]:
        chosen = []
        for drive in ("valves", "prescribed"):
            for f in paper.FACTORS:
                kw = {"k": f * paper.K_NOMINAL} if param == "k" else {"b": f * paper.B_NOMINAL}
                chosen.append(paper.case(drive=drive, **kw))
            chosen.append(paper.case(drive=drive, contact="rigid"))
        return chosen

    paper_cases = paper.cases()
    map_cases = grid.cases()
    case_table = paper.case_table(results, paper_cases)
    tables = {
        "fig5": fig5,
        "fig6": paper.base_motion_table(nominal, x0),
        "fig7": paper.variants_table(results, variants("k")),
        "fig8": paper.variants_table(results, variants("b")),
        "cases": case_table,
        "map": map_table(results, map_cases),
        "chart": load_chart_table(grid),
    }
    files = [write_csv(out / CSV[name], table) for name, table in tables.items()]
    # the verdicts rest on the shipped numbers, so they are judged from the CSV read back
    verdicts = claims.judge(read_csv(out / CSV["cases"]))
    return [*files, write_csv(out / CSV["claims"], claims.claims_table(verdicts))]


def draw_figures(out: Path) -> list[Path]:
    """Draw every figure from the CSV files in ``out``."""
    t = {name: read_csv(out / f) for name, f in CSV.items()}
    x0 = float(t["fig5"]["spring_natural_length_m"][0])
    made = {
        "fig5": figures.figure_link_motions(t["fig5"], paper.POSE_TIMES, x0),
        "fig6": figures.figure_base_motion(t["fig6"]),
        "fig7": figures.figure_stiffness(t["fig7"], t["cases"]),
        "fig8": figures.figure_damping(t["fig8"], t["cases"]),
        "rotation_map": figures.figure_rotation_map(t["map"], t["chart"]),
        "lead_map": figures.figure_lead_map(t["map"], t["chart"]),
        "chart": figures.figure_load_chart(t["chart"], t["map"], _paper_dump_point()),
    }
    return [figures.save(fig, out / PNG[name]) for name, fig in made.items()]


def build_report(
    out: str | Path = "docs/report",
    *,
    quick: bool = False,
    cache: ResultCache | None = None,
    executor: str = "process",
    workers: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
) -> ReportOutcome:
    """Run the study and write the report to ``out``.

    Args:
        out: output directory (created).
        quick: coarse stability map (:data:`QUICK_GRID`) instead of :data:`FULL_GRID`; the
            paper's cases are the same in both.
        cache: result cache, ``None`` to compute every case.
        executor: ``"process"``, ``"dask"`` or ``"serial"`` (:func:`sweep.run_cases`).
        workers: local worker processes (default: one per core).
        scheduler: address of a Dask scheduler to run on.
        progress: show a progress bar.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    grid = QUICK_GRID if quick else FULL_GRID
    cases = paper.cases() + grid.cases()
    sweep = run_cases(
        cases,
        cache=cache,
        executor=executor,
        workers=workers,
        scheduler=scheduler,
        progress=progress,
    )
    results = dict(zip(cases, sweep.results, strict=True))
    files = write_tables(out, results, grid)
    files += draw_figures(out)
    md = out / "report.md"
    md.write_text(markdown(out, grid, quick))
    return ReportOutcome(sweep, [*files, md])


# ---------------------------------------------------------------------------- Markdown
def _num(v: float, digits: int = 2) -> str:
    if isinstance(v, str):
        return v
    if math.isnan(v):
        return "—"
    if math.isinf(v):
        return "never"
    return f"{v:.{digits}f}"


def _md_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def _case_rows(t: dict[str, Any]) -> list[list[str]]:
    rows = []
    for i, name in enumerate(t["case"]):
        rows.append(
            [
                name,
                _num(t["peak_rotation_deg"][i]),
                _num(t["t_peak_s"][i]),
                _num(t["liftoff_s"][i]),
                _num(t["touchdown_s"][i]),
                _num(t["settling_s"][i]),
                _num(t["max_rear_lift_mm"][i], 0),
                "yes" if t["fell"][i] else "no",
            ]
        )
    return rows


def _beyond_no_return(out: Path) -> str:
    """When the nominal run's rotation exceeds its static no-return limit, from Figure 6's CSV."""
    f = read_csv(out / CSV["fig6"])
    excess = f["forward_rotation_deg"] - f["no_return_rotation_deg"]
    over = excess > 0.0
    if not over.any():
        return "never"
    t = f["t_s"][over]
    return (
        f"{t[0]:.2f}–{t[-1]:.2f} s, by up to {excess.max():.2f}° (the retraction brings "
        "the mass centre back behind B)"
    )


def _nominal(t: dict[str, Any]) -> dict[str, Any]:
    i = t["case"].index(paper.case().label)
    return {k: v[i] for k, v in t.items()}


def _map_findings(m: dict[str, Any]) -> str:
    """Per reach: static capacity, and per stiffness the lightest payload lifting / falling."""
    ks = sorted(set(m["k_N_per_m"]))
    reaches = sorted(set(m["reach_m"]))
    header = ["R [m]", "static tipping load, k = 3.5e6 [kg]", "rated load (75 %) [kg]"]
    header += [f"k = {paper.sci(k)}: lift-off / fell from [kg]" for k in ks]
    rows = []
    for r in reaches:
        at = [i for i in range(len(m["reach_m"])) if m["reach_m"][i] == r]
        nominal = [i for i in at if m["k_N_per_m"][i] == paper.K_NOMINAL] or at
        row = [
            f"{r:.1f}",
            f"{m['static_tipping_load_kg'][nominal[0]]:.0f}",
            f"{m['rated_load_kg'][nominal[0]]:.0f}",
        ]
        for k in ks:
            here = [i for i in at if m["k_N_per_m"][i] == k]
            lift = [m["payload_kg"][i] for i in here if math.isfinite(m["liftoff_s"][i])]
            fell = [m["payload_kg"][i] for i in here if m["fell"][i]]
            row.append(f"{_kg(lift)} / {_kg(fell)}")
        rows.append(row)
    return _md_table(header, rows)


def _phases() -> str:
    t = DUMP_TIMES
    return (
        f"extension {t[1]:.1f}–{t[2]:.1f} s, dwell to {t[3]:.1f} s, retraction "
        f"{t[3]:.1f}–{t[4]:.1f} s"
    )


def _liftoff_timing(m: dict[str, Any]) -> str:
    """When the rear edge lifts, in the cases that recover and in those that fall."""
    out = []
    for fell, what in ((0.0, "recovered"), (1.0, "fell over")):
        t = [
            m["liftoff_s"][i]
            for i in range(len(m["fell"]))
            if m["fell"][i] == fell and math.isfinite(m["liftoff_s"][i])
        ]
        if t:
            out.append(f"in {len(t)} cases that {what}, at {min(t):.1f}–{max(t):.1f} s")
    return f"The rear edge lifted off {' and '.join(out)} ({_phases()})." if out else ""


def _kg(values: list[float]) -> str:
    return f"{min(values):.0f}" if values else "none"


def _lead_findings(m: dict[str, Any]) -> str:
    n = len(m["liftoff_s"])
    lifted = [i for i in range(n) if math.isfinite(m["liftoff_s"][i])]
    if not lifted:
        return "No case of the grid lifted the rear edge."
    leads = [m["warning_lead_s"][i] for i in lifted]
    warned = sorted(v for v in leads if math.isfinite(v) and v > 0.0)
    missed = [
        i
        for i in lifted
        if not (math.isfinite(m["warning_lead_s"][i]) and m["warning_lead_s"][i] > 0.0)
    ]
    fell = [i for i in lifted if m["fell"][i]]
    fell_leads = sorted(
        m["warning_lead_s"][i] for i in fell if math.isfinite(m["warning_lead_s"][i])
    )
    safe = [i for i in range(n) if not math.isfinite(m["liftoff_s"][i])]
    false = [m["first_warning_s"][i] for i in safe if math.isfinite(m["first_warning_s"][i])]
    text = (
        f"Of {len(lifted)} cases that lifted the rear edge, the monitor warned ahead of "
        f"lift-off in {len(warned)} (lead {warned[0]:.1f}–{warned[-1]:.1f} s, median "
        f"{warned[len(warned) // 2]:.1f} s)"
        if warned
        else f"Of {len(lifted)} cases that lifted the rear edge, the monitor warned in none"
    )
    if fell_leads:
        text += (
            f"; in the {len(fell)} that fell over the lead was "
            f"{fell_leads[0]:.1f}–{fell_leads[-1]:.1f} s"
        )
    if missed:
        where = ", ".join(
            f"k = {paper.sci(m['k_N_per_m'][i])} N/m, {m['payload_kg'][i]:.0f} kg, "
            f"R = {m['reach_m'][i]:.1f} m"
            for i in missed
        )
        text += f". No WARNING before lift-off in {len(missed)}: {where}"
    text += (
        f". Of {len(safe)} cases that kept both edges down, {len(false)} raised a WARNING "
        "('W' cells)"
    )
    if false:
        text += (
            f", first at {min(false):.1f}–{max(false):.1f} s ({_phases()}): near the "
            "lift-off boundary a near miss, far below it a false alarm of the "
            "held-command prediction"
        )
    return text + "."


def _paper_point_finding(reach: float, payload: float) -> str:
    sc = load_scenario("pick_and_place")
    assert sc.prescribed is not None
    q4, q5 = (float(v) for v in sc.prescribed.v[2])
    tip = static_tipping_load(build_machine(), q4, q5, "compliant")
    rated = RATED_FRACTION * tip
    return (
        f"The paper's task, {payload:.0f} kg at its dump pose (R = {reach:.2f} m), is "
        f"{100 * payload / rated:.0f} % of the rated load and {100 * payload / tip:.0f} % "
        f"of the static tipping load there ({rated:.0f} kg and {tip:.0f} kg)."
    )


def markdown(out: Path, grid: MapGrid, quick: bool) -> str:
    """The report text, from the CSV files in ``out``."""
    t = read_csv(out / CSV["cases"])
    cl = read_csv(out / CSV["claims"])
    m = read_csv(out / CSV["map"])
    nom = _nominal(t)
    reach, payload = _paper_dump_point()
    header = [
        "case",
        "peak rotation [°]",
        "at [s]",
        "rear lift-off [s]",
        "rear back down [s]",
        "settled [s]",
        "max rear lift [mm]",
        "fell",
    ]
    claim_rows = [
        [c, v, e] for c, v, e in zip(cl["claim"], cl["verdict"], cl["evidence"], strict=True)
    ]
    nominal_rows = [
        ["peak forward rotation", f"{nom['peak_rotation_deg']:.2f}° at {nom['t_peak_s']:.2f} s"],
        [
            "rear-edge lift-off / back down",
            f"{nom['liftoff_s']:.2f} s / {nom['touchdown_s']:.2f} s",
        ],
        ["settling time (pitch within 0.1° of final)", f"{nom['settling_s']:.2f} s"],
        ["largest rear-edge lift", f"{nom['max_rear_lift_mm']:.0f} mm"],
        [
            "friction the locked pivot needs, max \\|F\\|/N_pivot (N_pivot > 5 % of weight)",
            f"μ = {nom['mu_pivot']:.2f}",
        ],
        [
            "same, shared by both edges: max \\|F\\|/(N_rear + N_front)",
            f"μ = {nom['mu_both_edges']:.2f}",
        ],
        [
            "monitor (50 Hz): first WARNING / first DANGER",
            f"{nom['first_warning_s']:.2f} s / {nom['first_danger_s']:.2f} s",
        ],
        ["monitor: WARNING lead before lift-off", f"{nom['warning_lead_s']:.2f} s"],
        ["beyond the static point of no return (Fig. 6a)", _beyond_no_return(out)],
    ]
    ks = ", ".join(paper.sci(k) for k in grid.stiffnesses)
    parts = [
        "# Tip-over of the log-loader on a compliant base: the paper's study, reproduced",
        "",
        "Generated by `python -m tipover_predictor.studies.report` (`tipover report`); do not "
        "edit. Every figure is drawn from the CSV file of the same name, next to it. "
        f"Code version `{code_version()}` (hash of `tipover_core` and the study's case code)."
        + (
            " **Quick configuration (coarse stability map) — not the full report.**"
            if quick
            else ""
        ),
        "",
        "Model: Abo-Shanab & Sepehri's log-loader (Tables I–II) on unilateral Kelvin–Voigt "
        "edge springs (x0 = 0.5 m), valve-driven hydraulics, fixed-step RK4 at 1 ms.",
        "",
        "Task: the bundled `pick_and_place` scenario, in its own words: "
        f"*{load_scenario('pick_and_place').description}* The same valve script runs in every "
        "case, so they differ only in the machine; its prescribed-motion version (the same "
        "task as minimum-jerk joint motion, without the hydraulics) shows which trends depend "
        "on the hydraulics.",
        "",
        "Forward rotation = −q3 (nose down over the front edge B). Red dotted lines: the "
        "tip-over threshold, where the mass centre is over B (static point of no return).",
        "",
        "## Figure 5 — link motions",
        "",
        f"![Figure 5]({PNG['fig5']})",
        "",
        "## Figure 6 — base rotation and edge movement",
        "",
        f"![Figure 6]({PNG['fig6']})",
        "",
        "Nominal run (k = 3.5e6 N/m, B = 1.5e5 N·s/m, valve-driven):",
        "",
        _md_table(["quantity", "value"], nominal_rows),
        "",
        "The friction demand at the pivot alone exceeds any real ground's: just before "
        "lift-off the rear edge (the phase-1 pivot) carries little load but, in the model, "
        "all of the horizontal force. Shared over both edges' load it is modest; the locked "
        "pivot is an idealisation, and sliding is not modelled.",
        "",
        "## Figures 7 and 8 — stiffness and damping against the rigid-contact model",
        "",
        f"![Figure 7]({PNG['fig7']})",
        "",
        f"![Figure 8]({PNG['fig8']})",
        "",
        "## Table — every case",
        "",
        "Settled: the first time after which the pitch stays within 0.1° of its final value. "
        "'never': the event did not happen; '—': undefined (fell over).",
        "",
        _md_table(header, _case_rows(t)),
        "",
        "## The paper's claims",
        "",
        "Verdicts are computed from the table (see `studies/claims.py`): REPRODUCED when the "
        "trend holds for the valve-driven task and its prescribed-motion version, PARTLY when "
        "for one of them.",
        "",
        _md_table(["claim", "verdict", "our numbers"], claim_rows),
        "",
        "## Beyond the paper: stability map and load chart",
        "",
        "**Dump reach.** The dump task goes from the paper's start pose (grapple 3.71 m ahead "
        f"of the boom foot) to a dump pose with the grapple {-DUMP_HEIGHT:.1f} m below the boom "
        "foot pin and R metres ahead of it (horizontally, base level; the front edge B is "
        f"1.0 m ahead of the boom foot), by minimum-jerk joint motion: {_phases()}, at rest "
        f"to {DUMP_TIMES[-1]:.0f} s (the timing of the paper task's prescribed version; "
        "prescribed motion does not impose the hydraulics' flow limits). "
        f"The paper's dump pose is at R = {reach:.2f} m. Grid: payload "
        f"{min(grid.payloads):.0f}–{max(grid.payloads):.0f} kg ({len(grid.payloads)} values) "
        f"× R = {min(grid.reaches):.1f}–{max(grid.reaches):.1f} m ({len(grid.reaches)}) × "
        f"k = {ks} N/m (both edges; B = 1.5e5 N·s/m). The tip-over monitor "
        f"(`tipover_core.monitor`, 3 s horizon) runs on each case at {grid.monitor_hz:.0f} Hz "
        "from the joint states and pitch, without valve commands (it infers the spools from "
        "the joint speeds).",
        "",
        f"![Peak rotation map]({PNG['rotation_map']})",
        "",
        f"![WARNING lead map]({PNG['lead_map']})",
        "",
        "**Load chart.** Static tipping load: the payload at the grapple that puts the mass "
        "centre over B at rest (`tipover_core.capacity.static_tipping_load`), on the springs "
        "(base pitched by the front spring carrying everything) or on rigid level ground. "
        "Rated load: 75 % of the static tipping load of the machine on its nominal springs "
        "(ISO 10567; rigid ground gives 1 % more).",
        "",
        f"![Load chart]({PNG['chart']})",
        "",
        "Lightest payload of the grid (steps of "
        f"{min(b - a for a, b in zip(grid.payloads, grid.payloads[1:], strict=False)):.0f} kg) "
        "that lifts the rear edge / that falls over, per reach and stiffness ('none': not in "
        f"the grid). {_liftoff_timing(m)}",
        "",
        _map_findings(m),
        "",
        _lead_findings(m),
        "",
        _paper_point_finding(reach, payload),
        "",
        "## Files",
        "",
        _md_table(["file", "content"], [[f"`{CSV[k]}`", v] for k, v in CSV_CONTENT.items()]),
        "",
    ]
    return "\n".join(parts)


def run_report(args: argparse.Namespace) -> int:
    """Handler of ``tipover report``."""
    out = build_report(
        args.out,
        quick=args.quick,
        cache=result_cache(args),
        executor=args.executor,
        workers=args.workers,
        scheduler=args.scheduler,
        progress=not args.no_progress,
    )
    s = out.sweep
    print(
        f"report: {len(s.results)} cases ({s.computed} computed, {s.reused} from the cache) "
        f"in {s.seconds:.1f} s; wrote {len(out.files)} files to {args.out}"
    )
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m tipover_predictor.studies.report``."""
    parser = argparse.ArgumentParser(
        prog="python -m tipover_predictor.studies.report", description=__doc__.splitlines()[0]
    )
    add_report_options(parser)
    return run_report(parser.parse_args(argv))


if __name__ == "__main__":
    raise SystemExit(main())
