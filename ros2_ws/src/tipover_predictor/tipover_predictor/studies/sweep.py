"""Parameter sweeps: grids of cases run in parallel, cached, locally or on a Dask cluster.

:func:`run_cases` is the engine of both ``tipover sweep`` and ``tipover report``. It looks
every case up in the :class:`~tipover_predictor.studies.cache.ResultCache` first, evaluates
only the missing ones, stores each result as soon as it arrives (an interrupted sweep resumes
where it stopped) and shows a progress bar. Executors:

* ``"process"`` (default): a local process pool, one worker per core;
* ``"dask"``: a Dask cluster, the one at ``scheduler`` (``tcp://host:8786``) if given,
  else a local one with ``workers`` single-threaded worker processes. Workers must run the
  same tipover code: a sweep that receives results of another code version fails (they
  stay cached under the version that made them);
* ``"serial"``: in this process (debugging, profiling).

The numbers a case gives do not depend on the executor: each case is one deterministic
simulation.
"""

from __future__ import annotations

import itertools
import logging
import os
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from multiprocessing import get_context
from typing import Any

from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

from tipover_predictor.studies.cache import ResultCache, code_version
from tipover_predictor.studies.cases import DUMP_TASK, Case, evaluate_case
from tipover_predictor.studies.options import EXECUTORS


class SweepError(RuntimeError):
    """A case failed, or a worker runs different code."""


@dataclass(frozen=True)
class SweepOutcome:
    """Results of a sweep, in the order of its cases.

    Attributes:
        results: one ``evaluate_case`` result per case.
        computed: number of cases evaluated in this sweep.
        reused: number of cases taken from the cache.
        seconds: wall time of the sweep [s].
    """

    results: list[dict[str, Any]]
    computed: int
    reused: int
    seconds: float


def stability_grid(
    payloads: Sequence[float],
    reaches: Sequence[float],
    stiffnesses: Sequence[float],
    *,
    b: float = 1.5e5,
    monitor_hz: float = 10.0,
) -> list[Case]:
    """Dump-task cases over payload [kg] × reach [m] × stiffness of both edges [N/m]."""
    return [
        Case(
            label=f"k={k:.3g} m={m:.0f} R={r:.2f}",
            task=DUMP_TASK,
            drive="prescribed",
            k=k,
            b=b,
            payload=float(m),
            reach=float(r),
            monitor_hz=monitor_hz,
        )
        for k, m, r in itertools.product(stiffnesses, payloads, reaches)
    ]


def _version_error(stale: list[tuple[Case, str]], version: str) -> SweepError:
    names = ", ".join(repr(c.label) for c, _ in stale[:3])
    found = sorted({v for _, v in stale})
    return SweepError(
        f"{len(stale)} case(s) ({names}{', ...' if len(stale) > 3 else ''}) were computed with "
        f"tipover code {', '.join(found)}, this sweep expected {version}: the code changed during "
        "the sweep or the workers run other code (results are cached under the code that made "
        "them; run again)"
    )


def _result(case: Case, get: Callable[[], dict[str, Any]]) -> dict[str, Any]:
    """``get()``, with a failure reported against its case."""
    try:
        return get()
    except Exception as err:
        raise SweepError(f"case {case.label!r} failed: {err}") from err


def _local_pool(pending: list[Case], workers: int) -> Iterator[tuple[Case, dict[str, Any]]]:
    # spawn, not fork: the parent may hold threads (progress bar, numba) that fork would copy
    with ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn")) as pool:
        futures = {pool.submit(evaluate_case, case): case for case in pending}
        for future in as_completed(futures):
            yield futures[future], _result(futures[future], future.result)


def _dask(
    pending: list[Case], workers: int, scheduler: str | None
) -> Iterator[tuple[Case, dict[str, Any]]]:
    from dask.distributed import Client, LocalCluster
    from dask.distributed import as_completed as dask_completed

    if scheduler:
        cluster = None
        client = Client(scheduler)
    else:
        cluster = LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            dashboard_address=":0",  # a free port: 8787 may be taken
            silence_logs=logging.ERROR,
        )
        client = Client(cluster)
    try:
        futures = client.map(evaluate_case, pending, pure=False)
        index = {f.key: case for f, case in zip(futures, pending, strict=True)}
        for future in dask_completed(futures):
            yield index[future.key], _result(index[future.key], future.result)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def _serial(pending: list[Case]) -> Iterator[tuple[Case, dict[str, Any]]]:
    for case in pending:
        yield case, _result(case, lambda case=case: evaluate_case(case))


def _progress(enabled: bool) -> Progress:
    return Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeRemainingColumn(),
        disable=not enabled,
    )


def run_cases(
    cases: Iterable[Case],
    *,
    cache: ResultCache | None = None,
    executor: str = "process",
    workers: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
    on_result: Callable[[Case, dict[str, Any]], None] | None = None,
) -> SweepOutcome:
    """Evaluate ``cases``, reusing cached results.

    Args:
        cases: the cases; duplicates are evaluated once.
        cache: where results are looked up and stored; ``None`` computes everything.
        executor: ``"process"``, ``"dask"`` or ``"serial"`` (see the module docstring);
            a ``scheduler`` implies ``"dask"``.
        workers: local worker processes (default: the number of cores).
        scheduler: address of a running Dask scheduler.
        progress: show a progress bar.
        on_result: called with each newly computed case and result.

    Raises:
        SweepError: a case failed (the cause is chained), or a worker's code differs.
        ValueError: unknown executor.
    """
    if scheduler:
        executor = "dask"
    if executor not in EXECUTORS:
        raise ValueError(f"executor: expected one of {EXECUTORS}, got {executor!r}")
    cases = list(cases)
    workers = workers or os.cpu_count() or 1
    version = cache.version if cache is not None else code_version()
    start = time.perf_counter()
    done: dict[Case, dict[str, Any]] = {}
    if cache is not None:
        for case in dict.fromkeys(cases):
            hit = cache.get(case)
            if hit is not None:
                done[case] = hit
    reused = len(done)
    pending = [c for c in dict.fromkeys(cases) if c not in done]
    stale: list[tuple[Case, str]] = []
    if pending:
        if executor == "process" and workers > 1:
            stream = _local_pool(pending, min(workers, len(pending)))
        elif executor == "dask":
            stream = _dask(pending, workers, scheduler)
        else:
            stream = _serial(pending)
        with _progress(progress) as bar:
            task = bar.add_task(f"{len(pending)} cases ({reused} cached)", total=len(pending))
            for case, result in stream:
                if cache is not None:
                    cache.put(case, result)
                if result["code_version"] != version:
                    stale.append((case, result["code_version"]))
                done[case] = result
                if on_result is not None:
                    on_result(case, result)
                bar.advance(task)
        if stale:
            raise _version_error(stale, version)
    return SweepOutcome([done[c] for c in cases], len(pending), reused, time.perf_counter() - start)
