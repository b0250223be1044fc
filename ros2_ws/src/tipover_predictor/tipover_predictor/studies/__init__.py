"""Offline studies of the tip-over model: the paper's report and parameter sweeps at scale.

* ``tipover report`` (:mod:`~tipover_predictor.studies.report`) regenerates ``docs/report``:
  the paper's Figures 5–8 and the verdict on each of its claims, a stability map over payload
  × dump reach × suspension stiffness and the quasi-static load chart, each figure with the
  CSV it is drawn from;
* ``tipover sweep`` (:mod:`~tipover_predictor.studies.sweep`) runs a stability map of any
  grid, in parallel (local processes or a Dask cluster) and cached on disk.

The CLI wiring is :func:`add_study_commands`. Importing this package is cheap: the core,
matplotlib and dask are imported by the commands that need them.
"""

from __future__ import annotations

import argparse


def add_study_commands(subparsers: argparse._SubParsersAction) -> None:
    """Add ``report`` and ``sweep`` to a CLI's subparsers (each sets ``func``)."""
    from tipover_predictor.studies.cli import add_study_commands as add

    add(subparsers)


__all__ = ["add_study_commands"]
