"""Beyond the paper: stability over payload × dump reach × suspension stiffness, and the load chart.

The dynamic map runs the dump task of :mod:`~tipover_predictor.studies.cases` (the paper's
pick-and-place to a dump pose of reach R) on a grid, and records per case the peak forward
rotation, whether the machine fell over, the rear edge's lift-off and the tip-over monitor's
first WARNING and its lead time before lift-off. The quasi-static load chart beside it gives,
per reach, the static tipping load (base on the springs of each stiffness, or level on rigid
ground) and the ISO 10567 rated load (75 % of the static tipping load).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from tipover_core.capacity import RATED_FRACTION, pose_at_reach, static_tipping_load
from tipover_core.scenarios import build_machine
from tipover_predictor.studies.cases import DUMP_HEIGHT, Case
from tipover_predictor.studies.sweep import stability_grid


@dataclass(frozen=True)
class MapGrid:
    """Axes of the stability map.

    Attributes:
        payloads: payload at the grapple [kg].
        reaches: dump reach from the boom foot [m].
        stiffnesses: stiffness of both edge springs [N/m], one panel each.
        monitor_hz: cycle rate of the tip-over monitor [Hz].
    """

    payloads: tuple[float, ...]
    reaches: tuple[float, ...]
    stiffnesses: tuple[float, ...]
    monitor_hz: float = 10.0

    def cases(self) -> list[Case]:
        """The grid's cases (stiffness, then payload, then reach varying fastest)."""
        return stability_grid(
            self.payloads, self.reaches, self.stiffnesses, monitor_hz=self.monitor_hz
        )


FULL_GRID = MapGrid(
    payloads=tuple(float(m) for m in range(1000, 10001, 1000)),
    reaches=(4.4, 4.8, 5.2, 5.6, 6.0, 6.4, 6.8),
    stiffnesses=(1.75e6, 3.5e6, 7e6),
)
"""The report's grid: 10 payloads × 7 reaches × 3 stiffnesses, monitor at 10 Hz (its lead
times are resolved to 0.1 s; 10 Hz keeps the 210 monitored cases to about a minute per core)."""

QUICK_GRID = MapGrid(
    payloads=(3000.0, 8000.0), reaches=(5.0, 6.6), stiffnesses=(3.5e6,), monitor_hz=10.0
)
"""A coarse grid for tests (``--quick``)."""


def map_table(results: Mapping[Case, dict[str, Any]], order: Sequence[Case]) -> dict[str, Any]:
    """One row per grid case."""
    rows = [results[c]["scalars"] for c in order]

    def col(name: str) -> list[float]:
        return [r[name] for r in rows]

    tip = col("tipping_load")
    return {
        "k_N_per_m": [c.k for c in order],
        "payload_kg": [c.payload for c in order],
        "reach_m": [c.reach for c in order],
        "q4_dump_rad": col("q4_dump"),
        "q5_dump_rad": col("q5_dump"),
        "peak_rotation_deg": col("peak_rotation_deg"),
        "fell": col("fell"),
        "liftoff_s": col("liftoff"),
        "first_warning_s": col("first_warning"),
        "warning_lead_s": col("warning_lead"),
        "static_tipping_load_kg": tip,
        "rated_load_kg": [RATED_FRACTION * m for m in tip],
    }


def load_chart_table(grid: MapGrid, n: int = 61) -> dict[str, Any]:
    """Static tipping and rated loads over reach, per stiffness and for rigid ground.

    Rows: ``n`` reaches from just below the grid's to 6.95 m, for each stiffness
    (``contact`` compliant) and once for rigid ground (``k_N_per_m`` nan).
    """
    reaches = np.linspace(min(grid.reaches) - 0.2, 6.95, n)
    table: dict[str, list[Any]] = {
        "contact": [],
        "k_N_per_m": [],
        "reach_m": [],
        "q4_rad": [],
        "q5_rad": [],
        "static_tipping_load_kg": [],
        "rated_load_kg": [],
    }
    variants = [("compliant", k) for k in grid.stiffnesses] + [("rigid", float("nan"))]
    for contact, k in variants:
        model = build_machine() if contact == "rigid" else build_machine(k_rear=k, k_front=k)
        for r in reaches:
            q4, q5 = pose_at_reach(model.params, float(r), DUMP_HEIGHT)
            m_tip = static_tipping_load(model, q4, q5, contact)  # type: ignore[arg-type]
            table["contact"].append(contact)
            table["k_N_per_m"].append(k)
            table["reach_m"].append(float(r))
            table["q4_rad"].append(q4)
            table["q5_rad"].append(q5)
            table["static_tipping_load_kg"].append(m_tip)
            table["rated_load_kg"].append(RATED_FRACTION * m_tip)
    return table
