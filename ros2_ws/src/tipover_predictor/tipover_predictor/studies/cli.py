"""Command line of the studies: ``tipover report`` and ``tipover sweep``.

The ``tipover`` CLI adds both with :func:`add_study_commands`; each parser stores its handler
as ``func`` (call ``args.func(args)``, which returns the exit status). Heavy modules (the
core, matplotlib, dask) are imported only when a command runs.
"""

from __future__ import annotations

import argparse

from tipover_predictor.studies.options import (
    add_report_options,
    add_sweep_command_options,
    result_cache,
)


def run_sweep(args: argparse.Namespace) -> int:
    """Handler of ``tipover sweep``: a stability map over the given axes, as CSV."""
    from tipover_predictor.studies.stability_map import MapGrid, map_table
    from tipover_predictor.studies.sweep import run_cases
    from tipover_predictor.studies.tables import write_csv

    grid = MapGrid(args.payload, args.reach, args.k, monitor_hz=args.monitor_hz)
    cases = grid.cases()
    out = run_cases(
        cases,
        cache=result_cache(args),
        executor=args.executor,
        workers=args.workers,
        scheduler=args.scheduler,
        progress=not args.no_progress,
    )
    write_csv(args.out, map_table(dict(zip(cases, out.results, strict=True)), cases))
    print(
        f"sweep: {len(cases)} cases ({out.computed} computed, {out.reused} from the cache) "
        f"in {out.seconds:.1f} s -> {args.out}"
    )
    return 0


def _run_report(args: argparse.Namespace) -> int:
    """Handler of ``tipover report`` (:func:`tipover_predictor.studies.report.run_report`)."""
    from tipover_predictor.studies.report import run_report

    return run_report(args)


def add_study_commands(subparsers: argparse._SubParsersAction) -> None:
    """Add ``report`` and ``sweep`` to a CLI's subparsers (each sets ``func``)."""
    report = subparsers.add_parser(
        "report", help="regenerate the study report (paper Figs. 5-8, stability map, load chart)"
    )
    add_report_options(report)
    report.set_defaults(func=_run_report)
    sweep = subparsers.add_parser(
        "sweep", help="stability map of the dump task over payload x reach x stiffness (CSV)"
    )
    add_sweep_command_options(sweep)
    sweep.set_defaults(func=run_sweep)
