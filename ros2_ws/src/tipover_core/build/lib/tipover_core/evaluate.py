"""Offline evaluation of the monitor on a simulated run (no ROS, no DDS, as fast as it goes).

:func:`monitor_simulation` plays the sensor stream a real machine would give (joint states
and base pitch at ``sensor_rate``, the valve commands) from a :class:`SimResult` into a
:class:`~tipover_core.monitor.Monitor` cycling at its own rate, and returns the timeline of
its outputs. :func:`summarize` turns that and the ground truth into the figures a safety
engineer asks for: first time of each level, lift-off and its warning lead time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tipover_core.alerts import AlertLevel
from tipover_core.model import LogLoaderModel
from tipover_core.monitor import Monitor, MonitorOutput
from tipover_core.simulate import SimResult


@dataclass(frozen=True)
class Timeline:
    """Monitor outputs at each cycle time ``t`` [s]."""

    t: np.ndarray
    outputs: list[MonitorOutput]

    @property
    def levels(self) -> np.ndarray:
        """Alert level per cycle (ints)."""
        return np.array([int(o.level) for o in self.outputs])

    def first_time(self, level: AlertLevel) -> float:
        """First cycle time at which the level was ``level`` or higher (STALE excluded) [s]."""
        lv = self.levels
        hits = np.nonzero((lv >= level) & (lv != AlertLevel.STALE))[0]
        return float(self.t[hits[0]]) if hits.size else math.inf


@dataclass(frozen=True)
class SensorModel:
    """Imperfect sensors: white noise (standard deviations, SI) and a transport delay.

    Attributes:
        latency: delay from measurement to arrival at the monitor [s].
        joint_angle, joint_rate: noise on q4, q5 [rad] and their rates [rad/s].
        effort: relative noise on the joint torques [1].
        pitch, pitch_rate: noise on the IMU's pitch [rad] and pitch rate [rad/s].
        seed: random seed (the same seed gives the same noise).
    """

    latency: float = 0.0
    joint_angle: float = 0.0
    joint_rate: float = 0.0
    effort: float = 0.0
    pitch: float = 0.0
    pitch_rate: float = 0.0
    seed: int = 0


def monitor_simulation(monitor: Monitor, result: SimResult, valves=None, *,
                       sensor_rate: float = 100.0, t_start: float = 0.0,
                       sensors: SensorModel | None = None) -> Timeline:  # fmt: skip
    """Feed a simulated run into ``monitor``; it cycles on the joint states it is due for.

    Args:
        monitor: a fresh monitor.
        result: the simulated run (its q4, q5, rates, efforts, pitch are the sensors).
        valves: callable ``t -> (boom, stick)`` giving the commands, or ``None`` for a machine
            without a valve topic.
        sensor_rate: rate of the joint-state and IMU stream [Hz].
        t_start: first cycle time [s].
        sensors: noise and latency of the sensors (default: perfect). With a latency the
            monitor cycles when a sample arrives, and the timeline's times are arrival times.
    """
    sensors = sensors or SensorModel()
    rng = np.random.default_rng(sensors.seed)
    t_sim = result.t
    t_end = float(t_sim[-1])
    n = math.floor((t_end - t_start) * sensor_rate + 1e-9) + 1
    ts, outs = [], []
    names = ("boom_joint", "stick_joint")
    for k in range(n):
        stamp = t_start + k / sensor_rate
        i = min(int(np.searchsorted(t_sim, stamp - 1e-9)), t_sim.size - 1)
        arrival = stamp + sensors.latency
        noise = rng.standard_normal(8)
        monitor.on_pitch(stamp, result.q[i, 2] + sensors.pitch * noise[0],
                         result.qd[i, 2] + sensors.pitch_rate * noise[1])  # fmt: skip
        if valves is not None:
            # commands are the operator's: known at once, without sensor delay
            u = valves(arrival)
            monitor.on_valves(arrival, 0, u[0])
            monitor.on_valves(arrival, 1, u[1])
        monitor.on_joint_state(
            stamp, names,
            result.q[i, 3:5] + sensors.joint_angle * noise[2:4],
            result.qd[i, 3:5] + sensors.joint_rate * noise[4:6],
            result.torques[i] * (1.0 + sensors.effort * noise[6:8]),
        )  # fmt: skip
        if monitor.cycle_due(stamp):
            outs.append(monitor.step(arrival))
            ts.append(arrival)
    return Timeline(np.array(ts), outs)


@dataclass(frozen=True)
class Summary:
    """Figures of one evaluated run.

    Times are in s, ``inf`` when the event did not happen; leads are ``nan`` when there is no
    event to lead.

    A lead is the event's time minus the first alert at that level or above: positive means
    the alert came first.
    """

    liftoff: float  # ground truth: first time an edge leaves the ground
    no_return: float  # ground truth: mass centre beyond the pivot edge (or fallen)
    peak_pitch: float  # ground truth: pitch of largest magnitude [rad]
    t_peak: float
    first_caution: float
    first_warning: float
    first_danger: float
    warning_lead: float  # to lift-off
    warning_lead_no_return: float
    danger_lead: float  # to lift-off
    danger_lead_no_return: float
    danger_lead_to_peak: float
    caution_episodes: int  # separate stretches at CAUTION or above
    warning_episodes: int  # separate stretches at WARNING or above
    danger_episodes: int
    time_at_level: dict[str, float]

    def as_dict(self) -> dict[str, float | int | dict[str, float]]:
        """Plain mapping (for tables and YAML)."""
        return dict(self.__dict__)


def no_return_time(model: LogLoaderModel, result: SimResult) -> float:
    """First time [s] past the point of no return; ``inf`` if never.

    That is the first time the total mass centre is beyond the pivot edge while the other
    edge is off the ground, or the run fell.
    """
    x0 = result.meta.get("x0", 0.0)
    for i in range(result.t.size):
        ph = int(result.phase[i])
        kin = 1 if ph == 0 else ph
        c = model.com(result.q[i], kin)
        e = model.edges(result.q[i], kin)
        if ph == 2 and c[0] > e[1, 0]:
            return float(result.t[i])
        if ph == 1 and result.edge_heights[i, 1] > x0 and result.pitch[i] > 0.0 and c[0] < e[0, 0]:
            return float(result.t[i])
    return float(result.t[-1]) if result.fell else math.inf


def _episodes(levels: np.ndarray, level: AlertLevel) -> int:
    above = (levels >= level) & (levels != AlertLevel.STALE)
    return int(np.sum(above[1:] & ~above[:-1]) + (1 if above.size and above[0] else 0))


def summarize(result: SimResult, timeline: Timeline, model: LogLoaderModel) -> Summary:
    """Ground truth of ``result`` (run by ``model``) against the monitor's ``timeline``."""
    lift = min(result.liftoff_time(), result.front_liftoff_time())
    nr = no_return_time(model, result)
    i = int(np.argmax(np.abs(result.pitch)))
    peak, t_peak = float(result.pitch[i]), float(result.t[i])
    fc = timeline.first_time(AlertLevel.CAUTION)
    fw = timeline.first_time(AlertLevel.WARNING)
    fd = timeline.first_time(AlertLevel.DANGER)

    def lead(event: float, alert: float) -> float:
        return event - alert if math.isfinite(event) else math.nan

    period = float(np.median(np.diff(timeline.t))) if timeline.t.size > 1 else 0.0
    lv = timeline.levels
    spent = {lvl.name: float(np.sum(lv == lvl) * period) for lvl in AlertLevel}
    return Summary(
        liftoff=lift, no_return=nr, peak_pitch=peak, t_peak=t_peak, first_caution=fc,
        first_warning=fw, first_danger=fd, warning_lead=lead(lift, fw),
        warning_lead_no_return=lead(nr, fw), danger_lead=lead(lift, fd),
        danger_lead_no_return=lead(nr, fd),
        danger_lead_to_peak=t_peak - fd if math.isfinite(fd) else math.nan,
        caution_episodes=_episodes(lv, AlertLevel.CAUTION),
        warning_episodes=_episodes(lv, AlertLevel.WARNING),
        danger_episodes=_episodes(lv, AlertLevel.DANGER), time_at_level=spent,
    )  # fmt: skip
