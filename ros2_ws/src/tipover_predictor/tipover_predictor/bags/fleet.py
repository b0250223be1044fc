"""``tipover evaluate`` over many bags: found in folders and globs, run in parallel, one table.

"Which of last week's 200 shifts came close to tipping?": :func:`find_bags` turns the command
line's paths into bags (a folder that is a bag is one bag; a folder of bags is every bag below
it; a glob is expanded), :func:`evaluate_bags` evaluates them (each worker a whole bag: a
process pool by default, a Dask cluster given its scheduler's address), and :func:`write_csv`
and :func:`print_table` give one row per bag, the closest calls first. A bag that cannot be
evaluated is a row with its one-line error, never the end of the run.

Each worker runs :func:`~.evaluate.evaluate_bag` as the one-bag command does (the same outputs;
per-bag output bags only on request, ``outputs``), and reduces its cycles to a :class:`Row`.
"""

from __future__ import annotations

import csv
import glob
import math
import sys
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import astuple, dataclass, fields
from multiprocessing import get_context
from pathlib import Path
from typing import TYPE_CHECKING

from tipover_core.alerts import AlertLevel
from tipover_predictor.bags.evaluate import Cycle, Settings, evaluate_bag
from tipover_predictor.bags.summary import BagSummary

if TYPE_CHECKING:
    from rich.console import Console

EVALUATED_SUFFIX = "_evaluated"
"""Output bags of ``tipover evaluate`` (``<bag>_evaluated``) are not looked for as inputs."""


@dataclass(frozen=True)
class Row:
    """One bag's line of the table (times [s] after its first cycle; inf: never; NaN: unknown).

    Attributes:
        bag: the bag's path.
        status: ``ok`` or ``error``.
        error: the one-line reason of an error ('' when ok).
        duration: stamp span of the cycles [s].
        cycles: prediction cycles.
        min_predicted_margin: smallest predicted margin over the horizon [1].
        min_measured_margin: smallest present moment-margin fraction [1].
        max_edge_lift: largest lift of a base edge above the springs' natural length [m].
        first_warning: first time at WARNING or higher.
        first_danger: first time at DANGER.
        warning_episodes: times the level rose to WARNING or higher (STALE apart).
        danger_episodes: times it rose to DANGER.
        warning_lead: lift-off minus the start of the WARNING-or-higher episode in force at
            lift-off [s] (NaN: no lift-off or no ground truth; -inf: none in force).
        danger_lead: the same for DANGER.
        stale_s: time at STALE [s].
        skipped: input messages skipped as invalid.
        lost: messages in damaged chunks (-1: some, number unknown).
        wall_s: the worker's wall time for the bag [s].
    """

    bag: str
    status: str
    error: str = ""
    duration: float = math.nan
    cycles: int = 0
    min_predicted_margin: float = math.nan
    min_measured_margin: float = math.nan
    max_edge_lift: float = math.nan
    first_warning: float = math.nan
    first_danger: float = math.nan
    warning_episodes: int = 0
    danger_episodes: int = 0
    warning_lead: float = math.nan
    danger_lead: float = math.nan
    stale_s: float = math.nan
    skipped: int = 0
    lost: int = 0
    wall_s: float = math.nan


def _is_bag(path: Path) -> bool:
    """A bag folder (``metadata.yaml`` or ``.mcap`` files in it) or an ``.mcap`` file."""
    if path.is_file():
        return path.suffix == ".mcap"
    try:
        return path.is_dir() and ((path / "metadata.yaml").is_file() or any(path.glob("*.mcap")))
    except OSError:  # unreadable: not a bag to evaluate
        return False


def find_bags(paths: Iterable[str]) -> list[Path]:
    """The bags that ``paths`` name, in order, each once.

    A path that is a bag is that bag; a folder that is not is searched for bags below it
    (:data:`SEARCH_DEPTH` levels, not inside a bag, not through symlinks or hidden folders:
    a folder named by mistake, ``/`` say, is not walked whole); a path with ``*?[`` is a
    glob. ``*_evaluated`` outputs are taken only when named themselves.

    Raises:
        FileNotFoundError: a path (or glob) that names nothing.
    """
    found: dict[Path, None] = {}
    for arg in paths:
        matches = sorted(glob.glob(arg)) if glob.has_magic(arg) else [arg]
        if not matches or not Path(matches[0]).exists():
            raise FileNotFoundError(2, "no such bag or folder", arg)
        for match in map(Path, matches):
            if match.name.endswith(EVALUATED_SUFFIX) and str(match) != arg:
                continue
            for bag in _bags_in(match):
                found.setdefault(bag, None)
    return list(found)


SEARCH_DEPTH = 2
"""How deep a folder is searched for bags: ``shifts/bag`` and ``weeks/monday/bag``."""


def _bags_in(path: Path, depth: int = SEARCH_DEPTH) -> Iterator[Path]:
    if _is_bag(path):
        yield path
        return
    if depth <= 0 or not path.is_dir():
        return
    try:
        children = sorted(path.iterdir())
    except OSError:  # an unreadable folder holds no bag we can read
        return
    for child in children:
        if child.name.startswith(".") or child.name.endswith(EVALUATED_SUFFIX):
            continue
        if child.is_dir() and not child.is_symlink():
            yield from _bags_in(child, depth - 1)


def _episodes(levels: Sequence[int], level: AlertLevel) -> int:
    """Rises of the level to ``level`` or higher (STALE neither starts nor ends one)."""
    n, inside = 0, False
    for lv in levels:
        if lv == AlertLevel.STALE:
            continue
        if lv >= level and not inside:
            n += 1
        inside = lv >= level
    return n


def _lead_in_force(cycles: Sequence[Cycle], t0: float, liftoff: float, level: AlertLevel) -> float:
    """Lift-off minus the start of the episode at ``level`` or higher in force at lift-off."""
    if not math.isfinite(liftoff):
        return math.nan
    start = -math.inf
    for c in cycles:
        t = c.time - t0
        if t > liftoff:
            break
        if c.out.level == AlertLevel.STALE:
            continue
        if c.out.level >= level:
            start = t if not math.isfinite(start) else start
        else:
            start = -math.inf
    return liftoff - start


def _min(values: Iterable[float]) -> float:
    finite = [v for v in values if not math.isnan(v)]
    return min(finite, default=math.nan)


def row_of(bag: str | Path, cycles: Sequence[Cycle], summary: BagSummary,
           wall_s: float) -> Row:  # fmt: skip
    """The table row of an evaluated bag (``summary``: its :class:`~.summary.BagSummary`)."""
    outs = [c.out for c in cycles]
    levels = [int(o.level) for o in outs]
    lifts = [x for o in outs for x in o.edge_lift if not math.isnan(x)]
    return Row(
        bag=str(bag),
        status="ok",
        duration=summary.duration,
        cycles=summary.cycles,
        min_predicted_margin=_min(o.predicted_min_margin for o in outs),
        min_measured_margin=_min(
            o.margins.moment_fraction_min for o in outs if o.margins is not None
        ),
        max_edge_lift=float(max(lifts, default=math.nan)),
        first_warning=summary.first["WARNING"],
        first_danger=summary.first["DANGER"],
        warning_episodes=_episodes(levels, AlertLevel.WARNING),
        danger_episodes=_episodes(levels, AlertLevel.DANGER),
        warning_lead=_lead_in_force(cycles, summary.t0, summary.liftoff, AlertLevel.WARNING),
        danger_lead=_lead_in_force(cycles, summary.t0, summary.liftoff, AlertLevel.DANGER),
        stale_s=summary.time_at_level["STALE"],
        skipped=summary.skipped,
        lost=summary.lost,
        wall_s=wall_s,
    )


def evaluate_one(bag: Path, settings: Settings, allow_gaps: bool = False,
                 outputs: bool = False) -> Row:  # fmt: skip
    """Evaluate one bag into its row; any failure becomes the row's one-line error.

    Args:
        bag: the bag.
        settings: the predictor's settings.
        allow_gaps: see :func:`~.evaluate.evaluate_bag`.
        outputs: also write ``<bag>_evaluated`` and its CSV beside the bag (replaced).
    """
    start = time.perf_counter()
    try:
        out = csv_path = None
        if outputs:
            from tipover_predictor.bags.outputs import bag_outputs, clear_output

            out = bag_outputs(bag)
            csv_path = out.with_name(out.name + ".csv")
            clear_output(out, "output bag", True)
            clear_output(csv_path, "CSV", True)
        ev = evaluate_bag(bag, settings=settings, output=out, csv_path=csv_path,
                          allow_gaps=allow_gaps)  # fmt: skip
    except Exception as err:  # a bad bag is a row, never the end of the run
        text = " ".join(str(err).split()) or type(err).__name__
        return Row(str(bag), "error", text, wall_s=time.perf_counter() - start)
    return row_of(bag, ev.cycles, ev.summary, time.perf_counter() - start)


def _pool(bags: list[Path], args: tuple, workers: int) -> Iterator[Row]:
    # spawn, not fork: the parent may hold threads (progress bar, numba) that fork would copy
    with ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn")) as pool:
        futures = [pool.submit(evaluate_one, bag, *args) for bag in bags]
        for future in as_completed(futures):
            yield future.result()


def _dask(bags: list[Path], args: tuple, scheduler: str) -> Iterator[Row]:
    from dask.distributed import Client
    from dask.distributed import as_completed as dask_completed

    with Client(scheduler) as client:
        futures = [client.submit(evaluate_one, bag, *args, pure=False) for bag in bags]
        for future in dask_completed(futures):
            yield future.result()


def evaluate_bags(
    bags: Sequence[Path],
    settings: Settings,
    *,
    workers: int = 2,
    scheduler: str | None = None,
    allow_gaps: bool = False,
    outputs: bool = False,
    on_row: Callable[[Row], None] | None = None,
) -> list[Row]:
    """Evaluate ``bags`` in parallel; their rows, closest calls first (:func:`sort_rows`).

    Args:
        bags: the bags (:func:`find_bags`).
        settings: the predictor's settings, for every bag.
        workers: local worker processes (without ``scheduler``); 1 runs them here, in turn.
        scheduler: address of a Dask scheduler (``tcp://host:8786``) to run them on instead.
        allow_gaps: see :func:`~.evaluate.evaluate_bag`.
        outputs: write each bag's output bag and CSV too (:func:`evaluate_one`).
        on_row: called with each row as it comes (a progress bar).
    """
    args = (settings, allow_gaps, outputs)
    if scheduler:
        rows: Iterable[Row] = _dask(list(bags), args, scheduler)
    elif workers <= 1 or len(bags) <= 1:
        rows = (evaluate_one(bag, *args) for bag in bags)
    else:
        rows = _pool(list(bags), args, min(workers, len(bags)))
    done = []
    for row in rows:
        done.append(row)
        if on_row is not None:
            on_row(row)
    return sort_rows(done)


def sort_rows(rows: Iterable[Row]) -> list[Row]:
    """Errors first, then by the smallest predicted margin, then the measured one (NaN last)."""

    def key(r: Row) -> tuple:
        def value(x: float) -> float:
            return math.inf if math.isnan(x) else x

        return (r.status != "error", value(r.min_predicted_margin),
                value(r.min_measured_margin), r.bag)  # fmt: skip

    return sorted(rows, key=key)


COLUMNS = tuple(f.name for f in fields(Row))
"""The table's columns (CSV header), in :class:`Row` order."""


def write_csv(path: str | Path, rows: Iterable[Row]) -> None:
    """The table as CSV: floats exactly (repr), inf/nan as ``inf``/``nan``."""
    with Path(path).open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(COLUMNS)
        for r in rows:
            w.writerow([repr(v) if isinstance(v, float) else v for v in astuple(r)])


def _t(x: float) -> str:
    if math.isnan(x):
        return "-"
    return "never" if math.isinf(x) else f"{x:.2f}"


def _shown(bag: str) -> str:
    """A bag's path as printed: relative to the current folder when inside it."""
    path = Path(bag).resolve()
    return str(path.relative_to(Path.cwd())) if path.is_relative_to(Path.cwd()) else bag


def print_table(rows: Sequence[Row], console: Console | None = None) -> None:
    """The table on the terminal (rich), the columns a safety engineer reads first."""
    from rich.console import Console
    from rich.table import Table

    table = Table(title=f"tipover evaluate: {len(rows)} bag(s), closest calls first")
    for name in ("bag", "status", "min pred. margin", "min meas. margin", "max edge lift [m]",
                 "first WARNING [s]", "first DANGER [s]", "episodes W/D", "leads W/D [s]",
                 "STALE [s]", "skipped", "lost"):  # fmt: skip
        table.add_column(name, overflow="fold")
    for r in rows:
        name = _shown(r.bag)
        if r.status == "error":
            table.add_row(name, "[red]error[/red]", r.error, *[""] * 9)
            continue
        table.add_row(
            name, r.status, f"{r.min_predicted_margin:.3f}", f"{r.min_measured_margin:.3f}",
            f"{r.max_edge_lift:.3f}", _t(r.first_warning), _t(r.first_danger),
            f"{r.warning_episodes}/{r.danger_episodes}",
            f"{_t(r.warning_lead)}/{_t(r.danger_lead)}", f"{r.stale_s:.2f}", str(r.skipped),
            "?" if r.lost < 0 else str(r.lost),
        )  # fmt: skip
    if console is None:  # not a terminal: wide enough for the columns, not rich's 80
        console = Console() if sys.stdout.isatty() else Console(width=200)
    console.print(table)
