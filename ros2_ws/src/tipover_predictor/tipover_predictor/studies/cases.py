"""One case of a study: which machine, which task, what to measure; and its evaluation.

A :class:`Case` is a small frozen record of plain values, so it hashes into a cache key, travels
to a worker process or a Dask worker, and prints in a table. :func:`evaluate_case` runs it
anywhere the core imports and returns plain data (floats, lists and numpy arrays).

Tasks:

* a bundled scenario by name (``"pick_and_place"``, the paper's task), valve-driven or as
  its prescribed joint motion;
* :data:`DUMP_TASK`, the pick-and-place to a dump pose of given reach (the stability map).
  Dump reach ``R`` is the horizontal distance of the grapple ahead of the boom foot pin with
  the base level (:mod:`tipover_core.capacity`); the dump height is :data:`DUMP_HEIGHT`, the
  height of the paper task's dump pose. The arm starts in the paper's pose close to the base
  (q4 = 0.9, q5 = -2.2 rad, R = 3.71 m), and follows minimum-jerk joint motion (prescribed:
  the hydraulics' flow limits are not imposed): at rest until 5 s, out to the dump pose in
  5.2 s, 2 s dwell, back in 2.5 s, at rest to 20 s — the timing of the paper task's
  prescribed version.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

import tipover_core
from tipover_core.capacity import link_points, pose_at_reach, static_tipping_load, tip_angle
from tipover_core.evaluate import monitor_simulation, summarize
from tipover_core.model import LogLoaderModel
from tipover_core.monitor import Monitor, MonitorConfig
from tipover_core.scenarios import build_machine, load_scenario
from tipover_core.simulate import Drive, SimResult, simulate
from tipover_predictor.studies import metrics

DUMP_TASK = "dump"
"""Task name of the reach family of the stability map."""

DUMP_HEIGHT = -0.6
"""Grapple height at the dump pose, relative to the boom foot pin [m] (the paper task's)."""

START_POSE = (0.9, -2.2)
"""Arm pose (q4, q5) at the start of every task [rad] (the paper task's)."""

T_MOTION = 5.0
"""The arm starts moving at this time [s] in every task."""

DUMP_TIMES = (0.0, T_MOTION, T_MOTION + 5.2, T_MOTION + 7.2, T_MOTION + 9.7, 20.0)
"""Knots of the dump task [s]: rest, extend, dwell, retract, rest."""

MONITOR_LEAD_WINDOW = 0.5
"""The monitor runs from 1 s before the arm moves until this long [s] after lift-off, or
after the arm comes to rest if the rear edge never lifts: its lead time ends at lift-off, and a
WARNING without lift-off can only come while the arm moves."""


@dataclass(frozen=True)
class Case:
    """One run of a study (SI units; ``label`` is for humans and is not part of its identity).

    Attributes:
        label: name in tables and legends.
        task: a bundled scenario name or :data:`DUMP_TASK`.
        drive: ``"valves"`` or ``"prescribed"`` (scenario tasks; the dump task is prescribed).
        contact: ``"compliant"`` or ``"rigid"``.
        k: stiffness of both edge springs [N/m].
        b: damping of both edge dampers [N·s/m].
        payload: payload at the grapple [kg], ``None`` for the task's own.
        reach: dump reach [m] (dump task only).
        series: keep the time series (for figures), not only the figures of merit.
        monitor_hz: run the tip-over monitor at this cycle rate [Hz]; 0 to skip it.
        dt: integration step [s].
    """

    label: str
    task: str = "pick_and_place"
    drive: str = "valves"
    contact: str = "compliant"
    k: float = 3.5e6
    b: float = 1.5e5
    payload: float | None = None
    reach: float | None = None
    series: bool = False
    monitor_hz: float = 0.0
    dt: float = 1e-3

    def identity(self) -> dict[str, Any]:
        """The fields that decide the result (everything but the label)."""
        d = dataclasses.asdict(self)
        d.pop("label")
        return d


def _model(case: Case, base_payload: float | None) -> LogLoaderModel:
    payload = case.payload if case.payload is not None else base_payload
    overrides: dict[str, Any] = {
        "k_rear": case.k,
        "k_front": case.k,
        "b_rear": case.b,
        "b_front": case.b,
    }
    if payload is not None:
        overrides["payload_mass"] = payload
    return build_machine(**overrides)


def dump_drive(reach: float, model: LogLoaderModel) -> Drive:
    """Prescribed joint motion of the dump task to ``reach`` [m] (see the module docstring)."""
    dump = pose_at_reach(model.params, reach, DUMP_HEIGHT)
    poses = [START_POSE, START_POSE, dump, dump, START_POSE, START_POSE]
    return Drive("prescribed", np.array(DUMP_TIMES), np.array(poses))


def _window(result: SimResult, t_end: float) -> SimResult:
    """The run cut at ``t_end`` [s]."""
    n = int(np.searchsorted(result.t, t_end, side="right"))
    cut = {
        f: getattr(result, f)[:n]
        for f in (
            "t",
            "q",
            "qd",
            "h",
            "phase",
            "edge_heights",
            "edge_forces",
            "friction",
            "torques",
        )
    }
    return dataclasses.replace(result, **cut)


def _motion_end(drive: Drive) -> float:
    """Time of the drive's last change of value [s]: the arm is at rest after it."""
    changed = np.nonzero(np.any(np.diff(drive.v, axis=0) != 0.0, axis=1))[0]
    return float(drive.t[changed[-1] + 1]) if changed.size else float(drive.t[0])


def _monitor(
    case: Case, model: LogLoaderModel, result: SimResult, valves, t_quiet: float
) -> dict[str, float]:
    """First WARNING/DANGER of the monitor and the WARNING's leads [s].

    Leads: before lift-off, and before the point of no return (mass centre beyond the pivot).
    """
    lift = result.liftoff_time()
    t_end = lift if math.isfinite(lift) else t_quiet
    t_end = min(t_end + MONITOR_LEAD_WINDOW, float(result.t[-1]))
    monitor = Monitor(model, MonitorConfig(rate=case.monitor_hz))
    timeline = monitor_simulation(monitor, _window(result, t_end), valves, t_start=T_MOTION - 1.0)
    s = summarize(result, timeline, model)
    return {
        "first_warning": s.first_warning,
        "first_danger": s.first_danger,
        "warning_lead": s.warning_lead,
        "no_return": s.no_return,
        "warning_lead_no_return": s.warning_lead_no_return,
    }


def _series(model: LogLoaderModel, result: SimResult) -> dict[str, np.ndarray]:
    out = {
        "t": result.t,
        "q": result.q,
        "qd": result.qd,
        "phase": result.phase.astype(float),
        "edge_heights": result.edge_heights,
        "edge_forces": result.edge_forces,
        "friction": result.friction,
    }
    if result.contact == "compliant":
        n = result.t.size
        points, tip = np.empty((n, 5, 2)), np.empty(n)
        for i in range(n):
            q, ph = result.q[i], int(result.phase[i])
            points[i] = link_points(model, q, ph)
            tip[i] = tip_angle(model, q, ph)
        out["points"] = points
        out["tip_angle"] = tip
    return out


_SOURCE_SUFFIXES = (".py", ".yaml", ".yml")


def _source_files() -> list[Path]:
    core = Path(tipover_core.__file__).parent
    files = [
        p for p in core.rglob("*") if p.suffix in _SOURCE_SUFFIXES and "__pycache__" not in p.parts
    ]
    files += [Path(__file__), Path(metrics.__file__)]
    return sorted(files)


@functools.cache
def code_version() -> str:
    """Hash of the code that computes a case's results (16 hex digits)."""
    h = hashlib.sha256()
    core = Path(tipover_core.__file__).parent
    for path in _source_files():
        name = path.relative_to(core) if path.is_relative_to(core) else path.name
        h.update(str(name).encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


def evaluate_case(case: Case) -> dict[str, Any]:
    """Run ``case`` and measure it.

    Returns:
        ``{"scalars": {name: float}, "series": {name: array}, "code_version": str}``; the
        scalars are those of :mod:`tipover_predictor.studies.metrics` (rotations in deg,
        times in s, masses in kg, friction ratios in 1), the series only if ``case.series``.
    """
    valves = None
    if case.task == DUMP_TASK:
        model = _model(case, None)
        drive = dump_drive(float(case.reach), model)
        result = simulate(model, drive, DUMP_TIMES[-1], contact=case.contact, dt=case.dt)
    else:
        scenario = load_scenario(case.task)
        model = _model(case, scenario.payload_mass)
        drive = scenario.prescribed if case.drive == "prescribed" else scenario.valves
        if drive is None:
            raise ValueError(f"scenario {case.task!r} has no {case.drive} drive")
        # simulate, not Scenario.run: that would put the scenario's payload back
        result = simulate(
            model,
            drive,
            scenario.duration,
            q4=scenario.q4,
            q5=scenario.q5,
            contact=case.contact,
            dt=case.dt,
        )
        if case.drive == "valves":
            valves = scenario.valves_at
    peak, t_peak = metrics.peak_forward_rotation(result)
    weight = model.params.total_mass * model.params.gravity
    mu_pivot, mu_both = metrics.friction_ratios(result, weight)
    swing, rate_before, rate_after = metrics.coupled_pitch(result, T_MOTION)
    scalars = {
        "peak_rotation_deg": peak,
        "t_peak": t_peak,
        "liftoff": result.liftoff_time(),
        "touchdown": metrics.touchdown_time(result),
        "settling": metrics.settling_time(result),
        "fell": float(result.fell),
        "max_rear_lift": float(np.max(result.rear_lift)),
        "mu_pivot": mu_pivot if case.contact == "compliant" else math.nan,
        "mu_both": mu_both if case.contact == "compliant" else math.nan,
        "swing_at_motion_deg": swing,
        "pitch_rate_before_motion": rate_before,
        "pitch_rate_after_motion": rate_after,
        "payload": model.params.payload_mass,
    }
    if case.task == DUMP_TASK:
        q4, q5 = (float(v) for v in drive.v[2])
        scalars.update(
            q4_dump=q4,
            q5_dump=q5,
            tipping_load=static_tipping_load(model, q4, q5, "compliant"),
            tipping_load_rigid=static_tipping_load(model, q4, q5, "rigid"),
        )
    if case.monitor_hz > 0.0:
        scalars.update(_monitor(case, model, result, valves, _motion_end(drive)))
    return {
        "scalars": scalars,
        "series": _series(model, result) if case.series else {},
        "code_version": code_version(),
    }
