"""The bag subcommands of ``tipover``: record, recover, play, evaluate, info, make-bags.

:func:`add_bag_commands` adds them to the ``tipover`` argparse sub-parsers; each sets
``args.func`` to the function that runs it (``args -> exit code``). Errors about a bag are
printed as one line naming the file (exit code 1), never as a traceback.
"""

from __future__ import annotations

import argparse
import glob
import logging
import sys
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

from tipover_core.errors import ModelError
from tipover_predictor.bags.errors import BagError, UnknownTypeError
from tipover_predictor.bags.outputs import bag_outputs, clear_output

if TYPE_CHECKING:
    from tipover_predictor.bags.evaluate import Settings


def _record(args: argparse.Namespace) -> int:
    from tipover_predictor.bags import recorder_node

    params = [f"output:={args.output}"] if args.output else []
    if args.all:
        params.append("topics:=*")
    elif args.topics:
        params.append(f"topics:={','.join(args.topics)}")
    if args.split_size:
        params.append(f"split_size_mb:={args.split_size}")
    if args.split_duration:
        params.append(f"split_duration_s:={args.split_duration}")
    params.append(f"flush_s:={args.flush}")
    if args.use_sim_time:
        params.append("use_sim_time:=true")
    argv = ["tipover record", "--ros-args"]
    for p in params:
        argv += ["-p", p]
    return recorder_node.main(argv)


def _recover(args: argparse.Namespace) -> int:
    from tipover_predictor.bags.recover import recover

    reports = recover(args.bag)
    for r in reports:
        if not r.rebuilt:
            print(f"{r.path}: intact, {r.messages} messages")
            continue
        what = f"{r.messages} messages up to {r.end_ns * 1e-9:.3f} s" if r.messages else "empty"
        extra = f", {r.corrupt_chunks} damaged chunks skipped" if r.corrupt_chunks else ""
        extra += f" ({r.lost_messages} messages lost)" if r.lost_messages else ""
        print(
            f"{r.path}: rebuilt, {what}{extra}; {r.lost_bytes} bytes at the end were "
            f"incomplete (original kept as {r.backup.name if r.backup else '?'})"
        )
    print(f"{Path(args.bag)}: metadata.yaml rebuilt")
    return 0


def _play(args: argparse.Namespace) -> int:
    from tipover_predictor.bags import player

    return player.run(args)


def _evaluate(args: argparse.Namespace) -> int:
    from tipover_predictor.bags.evaluate import Settings
    from tipover_predictor.bags.fleet import find_bags

    settings = (
        Settings.from_params_file(args.params, args.pitch_source)
        if args.params
        else Settings(pitch_source=args.pitch_source or "auto")
    )
    one = Path(args.bag[0])
    if len(args.bag) == 1 and not glob.has_magic(args.bag[0]):
        bags = find_bags(args.bag) if one.is_dir() else [one]
        if not bags or bags == [one]:  # the one bag named (or not a bag: the reader says why)
            return _evaluate_one(args, one, settings)
    else:
        bags = find_bags(args.bag)
    if not bags:
        raise BagError(one, "holds no bag")
    return _evaluate_many(args, bags, settings)


def _evaluate_many(args: argparse.Namespace, bags: list[Path], settings: Settings) -> int:
    """Many bags: in parallel, one table (CSV and terminal); exit code 1 if any failed."""
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeRemainingColumn

    from tipover_predictor.bags.fleet import evaluate_bags, print_table, write_csv

    for flag in ("output", "csv", "compare", "no_output"):
        if getattr(args, flag):
            raise BagError(Path(args.bag[0]), f"--{flag.replace('_', '-')} takes one bag; "
                           "with many, --table and --outputs")  # fmt: skip
    if args.inputs != "stamps":
        raise BagError(Path(args.bag[0]), "--inputs recorded takes one bag")
    table = Path(args.table)
    clear_output(table, "CSV", args.force)
    progress = sys.stderr.isatty() if args.progress is None else args.progress
    columns = ("bags", BarColumn(), MofNCompleteColumn(), TimeRemainingColumn())
    with Progress(*columns, console=Console(stderr=True), disable=not progress) as bar:
        task = bar.add_task("bags", total=len(bags))
        rows = evaluate_bags(bags, settings, workers=args.workers, scheduler=args.scheduler,
                             allow_gaps=args.allow_gaps, outputs=args.outputs,
                             on_row=lambda _: bar.advance(task))  # fmt: skip
    write_csv(table, rows)
    print_table(rows)
    failed = [r for r in rows if r.status == "error"]
    print(f"table: {table}" + (f"; {len(failed)} of {len(rows)} bag(s) failed" if failed else ""))
    return 1 if failed else 0


def _evaluate_one(args: argparse.Namespace, bag: Path, settings: Settings) -> int:
    from tipover_predictor.bags.evaluate import evaluate_bag
    from tipover_predictor.bags.reader import BagReader
    from tipover_predictor.bags.summary import format_summary

    with BagReader(bag):  # a bag at all, before outputs are named after it (reads no chunk)
        pass
    output = args.output
    if output is None and not args.no_output:
        output = bag_outputs(bag)
    csv_path = args.csv or (Path(output).with_name(Path(output).name + ".csv") if output else None)
    for path, kind in ((output, "output bag"), (csv_path, "CSV")):
        if path is not None:
            clear_output(Path(path), kind, args.force)
    progress = sys.stderr.isatty() if args.progress is None else args.progress
    ev = evaluate_bag(
        bag,
        settings=settings,
        output=output,
        csv_path=csv_path,
        progress=progress,
        inputs=args.inputs,
        allow_gaps=args.allow_gaps,
    )
    print(format_summary(ev.summary))
    if args.compare:
        from tipover_predictor.bags.compare import compare_with_recorded, format_comparison

        print(format_comparison(compare_with_recorded(bag, ev.cycles), ev.summary.t0))
    if output:
        print(f"margins and alerts: {output}" + (f", {csv_path}" if csv_path else ""))
    return 0


def _info(args: argparse.Namespace) -> int:
    from tipover_predictor.bags.info import describe

    print(describe(args.bag, summary=not args.no_summary))
    return 0


def _make_bags(args: argparse.Namespace) -> int:
    from tipover_predictor.bags import make_bags

    return make_bags.run(args)


def _guarded(
    name: str, func: Callable[[argparse.Namespace], int]
) -> Callable[[argparse.Namespace], int]:
    """``func`` with bag, settings and file-system errors printed as one line (exit code 1)."""

    def run(args: argparse.Namespace) -> int:
        logging.basicConfig(format="%(levelname)s: %(message)s", level=logging.WARNING)
        try:
            return func(args)
        except (BagError, ModelError, UnknownTypeError) as err:
            print(f"tipover {name}: {err}", file=sys.stderr)
        except OSError as err:  # a full disk, a folder without write permission, ...
            where = f"{err.filename}: " if err.filename else ""
            print(f"tipover {name}: {where}{err.strerror or err}", file=sys.stderr)
        return 1

    return run


def add_bag_commands(subparsers: argparse._SubParsersAction) -> None:
    """Add ``record``, ``recover``, ``play``, ``evaluate``, ``info`` and ``make-bags``.

    Each parser sets ``func``: call ``args.func(args)`` for the exit code.
    """
    from tipover_predictor.bags import make_bags, player

    p = subparsers.add_parser("record", help="record topics to a rosbag2 MCAP bag")
    p.add_argument("-o", "--output", help="bag directory to create (default: tipover_<time>)")
    which = p.add_mutually_exclusive_group()
    which.add_argument("topics", nargs="*", default=[], help="topics (default: the project's)")
    which.add_argument("-a", "--all", action="store_true", help="record every topic")
    p.add_argument("--split-size", type=float, metavar="MB", help="new file every MB")
    p.add_argument("--split-duration", type=float, metavar="S", help="new file every S seconds")
    p.add_argument(
        "--flush",
        type=float,
        default=1.0,
        metavar="S",
        help="flush a chunk at least every S seconds (default: 1; bounds crash loss)",
    )
    p.add_argument("--use-sim-time", action="store_true", help="log times from /clock")
    p.set_defaults(func=_guarded("record", _record))

    p = subparsers.add_parser("recover", help="rebuild a bag whose recorder was killed")
    p.add_argument("bag", help="bag directory")
    p.set_defaults(func=_guarded("recover", _recover))

    p = subparsers.add_parser("play", help="publish a bag's messages with their timing")
    player.add_arguments(p)
    p.set_defaults(func=_guarded("play", _play))

    p = subparsers.add_parser("evaluate", help="re-run the predictor over bags, offline")
    p.add_argument(
        "bag",
        nargs="+",
        help="bag directory (needs /joint_states and /base/imu or /base/state); several, a "
        "folder of bags or a glob: all of them, in parallel, into one table",
    )
    p.add_argument("-o", "--output", help="bag of margins and alerts (default: <bag>_evaluated)")
    p.add_argument("--no-output", action="store_true", help="write no bag (only the summary)")
    p.add_argument("--csv", help="CSV of every cycle (default: next to the output bag)")
    p.add_argument(
        "--force",
        action="store_true",
        help="replace an output bag or CSV that exists (never one reached through a symlink)",
    )
    p.add_argument("--params", help="predictor parameter file (config/predictor.yaml format)")
    p.add_argument(
        "--pitch-source",
        choices=("imu", "base_state", "auto"),
        help="base pitch from /base/imu or /base/state (default: auto, imu first)",
    )
    p.add_argument(
        "--inputs",
        choices=("stamps", "recorded"),
        default="stamps",
        help="inputs of each cycle: all logged before its joint state (stamps, default), or "
        "exactly those the live node had (recorded: from the bag's /tipover/margin)",
    )
    p.add_argument(
        "--compare",
        action="store_true",
        help="compare the margins with those recorded in the bag (exact, field by field)",
    )
    p.add_argument(
        "--progress",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="progress bar (default: when stderr is a terminal)",
    )
    p.add_argument(
        "--allow-gaps",
        action="store_true",
        help="evaluate even when over 5%% of a needed input, or a stretch over 10%% of the "
        "bag, was skipped (else an error)",
    )
    p.add_argument("--workers", type=int, default=2, help="many bags: worker processes (2)")
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="many bags: run them on the Dask scheduler at ADDRESS (tcp://host:8786)",
    )
    p.add_argument(
        "--table",
        default="tipover_evaluate.csv",
        help="many bags: the table's CSV (default: tipover_evaluate.csv)",
    )
    p.add_argument(
        "--outputs",
        action="store_true",
        help="many bags: also write each <bag>_evaluated and its CSV (replaced)",
    )
    p.set_defaults(func=_guarded("evaluate", _evaluate))

    p = subparsers.add_parser("info", help="topics, counts, rates of a bag and its alerts")
    p.add_argument("bag", help="bag directory or .mcap file")
    p.add_argument("--no-summary", action="store_true", help="skip the alert summary")
    p.set_defaults(func=_guarded("info", _info))

    p = subparsers.add_parser("make-bags", help="write the example bags (offline, deterministic)")
    make_bags.add_arguments(p)
    p.set_defaults(func=_guarded("make-bags", _make_bags))


def main(argv: list[str] | None = None) -> int:
    """The bag commands alone: ``python -m tipover_predictor.bags COMMAND ...``."""
    parser = argparse.ArgumentParser(prog="tipover", description="tipover bag tools")
    add_bag_commands(parser.add_subparsers(dest="command", required=True, metavar="COMMAND"))
    args = parser.parse_args(argv)
    return args.func(args)
