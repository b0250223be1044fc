"""Options of the study commands (``tipover report``, ``tipover sweep``), argparse only.

Both the ``tipover`` CLI (:mod:`~tipover_predictor.studies.cli`) and
``python -m tipover_predictor.studies.report`` build their parsers from here, so this module
imports nothing heavy (the core, matplotlib and dask come with the command that runs).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from tipover_predictor.studies.cache import ResultCache

EXECUTORS = ("process", "dask", "serial")
"""Ways to run a sweep's cases (see :func:`tipover_predictor.studies.sweep.run_cases`)."""


def _floats(text: str) -> tuple[float, ...]:
    """``a,b,c`` (a list) or ``start:stop:count`` (evenly spaced, both ends included)."""
    import numpy as np

    try:
        if ":" in text:
            start, stop, count = text.split(":")
            return tuple(float(v) for v in np.linspace(float(start), float(stop), int(count)))
        return tuple(float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected 'a,b,c' or 'start:stop:count', got {text!r}"
        ) from None


def add_sweep_options(parser: argparse.ArgumentParser) -> None:
    """Options shared by every command that runs cases."""
    g = parser.add_argument_group("execution")
    g.add_argument(
        "--executor",
        choices=EXECUTORS,
        default="process",
        help="local process pool (default), Dask cluster, or in this process",
    )
    g.add_argument(
        "--workers", type=int, default=None, help="local worker processes (default: one per core)"
    )
    g.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        default=None,
        help="run on the Dask cluster at ADDRESS (tcp://host:8786); implies dask",
    )
    g.add_argument(
        "--cache-dir",
        type=Path,
        default=None,
        help="result cache (default: $TIPOVER_CACHE_DIR or ~/.cache/tipover/studies)",
    )
    g.add_argument("--no-cache", action="store_true", help="compute every case afresh")
    g.add_argument("--no-progress", action="store_true", help="no progress bar")


def add_report_options(parser: argparse.ArgumentParser) -> None:
    """Options of ``tipover report``."""
    parser.add_argument(
        "--out",
        type=Path,
        default=Path("docs/report"),
        help="output directory (default: docs/report)",
    )
    parser.add_argument(
        "--quick",
        action="store_true",
        help="coarse stability map for tests; every figure still made",
    )
    add_sweep_options(parser)


def add_sweep_command_options(parser: argparse.ArgumentParser) -> None:
    """Options of ``tipover sweep``."""
    parser.add_argument(
        "--payload",
        type=_floats,
        default=_floats("1000:10000:10"),
        help="payloads [kg] (default 1000:10000:10)",
    )
    parser.add_argument(
        "--reach",
        type=_floats,
        default=_floats("4.4:6.8:7"),
        help="dump reaches from the boom foot [m] (default 4.4:6.8:7)",
    )
    parser.add_argument(
        "--k", type=_floats, default=(3.5e6,), help="edge spring stiffnesses [N/m] (default 3.5e6)"
    )
    parser.add_argument(
        "--monitor-hz",
        type=float,
        default=10.0,
        help="tip-over monitor rate, 0 to skip it (default 10)",
    )
    parser.add_argument(
        "--out", type=Path, default=Path("sweep.csv"), help="CSV to write (default sweep.csv)"
    )
    add_sweep_options(parser)


def result_cache(args: argparse.Namespace) -> ResultCache | None:
    """The result cache that ``--cache-dir`` and ``--no-cache`` name (``None``: no cache)."""
    from tipover_predictor.studies.cache import ResultCache, default_cache_dir

    if args.no_cache:
        return None
    return ResultCache(args.cache_dir or default_cache_dir())
