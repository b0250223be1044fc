"""The tip-over monitor: sensor inputs in, margins, predictions and alerts out (no ROS).

:class:`Monitor` is what the predictor node (and the offline bag evaluation) runs. Inputs
arrive as they come (``on_joint_state``, ``on_pitch``, ``on_valves``), each checked at the
door; :meth:`Monitor.step` runs one prediction cycle at time ``now``
(:meth:`Monitor.plan`, the rollouts in one parallel call, :meth:`Monitor.finish`):

1. inputs are checked for staleness (no joint state or pitch for ``stale_s``) and the last
   input error; either gives STALE with the reason — never a silent OK;
2. the full state is estimated (:mod:`tipover_core.estimate`);
3. the current margins are computed from that state and its accelerations
   (:mod:`tipover_core.stability`);
4. the model is rolled forward over the horizon with the valve commands held and with all
   spools at neutral (:mod:`tipover_core.predict`); the worse branch is reported;
5. parameter hypotheses — a heavier and a lighter payload (the estimate ± 2σ, or ± a band
   around a given payload) and a softer suspension — are rolled forward too, one per
   ``band_every`` cycles in turn, so their cost is spread over the cycles; the published
   spreads are taken over them and the alerts use the pessimistic side;
6. the alert level follows with hysteresis (:mod:`tipover_core.alerts`).

The rollouts of a cycle depend only on its plan, so an offline evaluation can plan many cycles
in order, run all their rollouts in one parallel call, and finish them in order: the outputs
are the same bits as cycle by cycle.

Unless a payload is given, it is estimated online from the joint efforts and the arm's
motion (:mod:`tipover_core.payload`) and the prediction uses the estimate.

Times are seconds from message stamps (or the caller's clock), never the wall clock, so a
replayed bag gives the same outputs. The caller may say when an input arrived (``received``,
its own clock); without it the clock is the newest input accepted (:attr:`Monitor.clock`).
An input stamped more than ``MAX_LEAD`` ahead of that clock is rejected, and a joint state
stamped ``CLOCK_RESTART`` or more before the previous one means that the clock started again
(a looped replay, a reset simulation): the monitor then starts over. A rejected input gives
STALE for ``stale_s`` of that clock, whatever its stamp.

Cycles are driven by the joint states: :meth:`cycle_due` says when a joint state's stamp has
crossed the next point of the ``1/rate`` grid, and the cycle then runs at that stamp
(``step(stamp)``); the base pitch used is the latest whose stamp is not after it. A live node
and an offline evaluation that see the same messages therefore compute the same cycles. Only
STALE is reported from a clock (``step(now)`` on a timer) when joint states stop. A valve
command older than ``deadman_s`` counts as neutral (the machine's own deadman does the same);
without any valve input the spool openings are inferred from the joint speeds.

What a live node's cycle sees still depends on which base-pitch samples and valve commands had
arrived when its joint state came, and on the first joint state it took (the payload estimate
remembers every one since). Each output therefore names those stamps (``MonitorOutput.inputs``;
the joint states' efforts enter the payload estimate at the cycle, not on arrival, so the
stamps are the whole of it): an offline run that hands over exactly those messages before each
cycle reproduces the node's outputs bit for bit.
"""

from __future__ import annotations

import math
import time
from collections import deque
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np

from tipover_core.alerts import AlertLevel, AlertStateMachine, AlertThresholds, PredictionSummary
from tipover_core.errors import ModelError, StateError
from tipover_core.estimate import estimate_base, estimate_hydraulics, gravity_torques
from tipover_core.frames import JOINT_NAMES
from tipover_core.hydraulics import function_speeds, stroke_limits
from tipover_core.model import LogLoaderModel
from tipover_core.params import MP
from tipover_core.payload import PayloadEstimator
from tipover_core.planar import (
    body_inertias,
    body_masses,
    body_state,
    edge_points,
    forward_dynamics_checked,
    suspension,
)
from tipover_core.predict import (
    BRANCH_HOLD,
    BRANCH_NONE,
    BRANCH_STOP,
    BranchResult,
    Predictor,
    Rollout,
    combine,
    pessimistic,
    spool_from_velocity,
    spread,
)
from tipover_core.stability import N_MARGINS, Margins, margins_kernel

PITCH_GUARD = 1e-3
"""Age [s] from which a base-pitch sample counts (see ``Monitor._pitch_at``)."""

VALVE_DELAY = 0.01
"""Age [s] from which a valve command counts (see ``Monitor._hold_commands``)."""

MAX_LEAD = 1.0
"""Largest lead [s] of an input's stamp over the clock it arrives by; a stamp further ahead
comes from a wrong clock, and taking it would hold back every input after it."""

CLOCK_RESTART = 2.0
"""A joint state stamped this long [s] or more before the previous one restarts the monitor."""

RATE_LIMIT = 2.0 * math.pi
"""Largest plausible joint or base pitch rate [rad/s]: a turn a second, several times what
any scenario reaches (the stick 1.9 rad/s, a falling base 0.95 rad/s). Beyond it a sample is
a sensor fault, and one such sample would wreck the payload estimate."""

STROKE_SLACK = 0.05
"""A joint angle that puts its piston this far [m] beyond an end stop is impossible: the
cushion gives 0.6 mm under the cylinder's stall force."""

_BAND = (("heavy", BRANCH_HOLD), ("heavy", BRANCH_STOP), ("soft", BRANCH_HOLD),
         ("light", BRANCH_HOLD))  # fmt: skip
"""The hypothesis rollouts, in the order they take turns."""


@dataclass(frozen=True)
class MonitorConfig:
    """Settings of the monitor (human units in the YAML keys, SI here).

    Attributes:
        horizon: prediction horizon [s] (``horizon_s``).
        rate: prediction cycle rate [Hz] (``rate_hz``); used by the node's timer.
        stale: input age beyond which the monitor reports STALE [s] (``stale_s``).
        deadman: valve command age beyond which it counts as neutral [s] (``deadman_s``).
        payload: payload mass to assume [kg] (``payload_kg``), ``None`` to estimate it.
        max_step: longest rollout integration step [s] (``rollout_max_step_s``).
        rtol: relative error tolerance of the rollout integration [1] (``rollout_rtol``).
        band_every: cycles between two hypothesis rollouts (``band_every``).
        payload_band: half-width of the payload hypotheses around a given payload [1].
        suspension_band: relative stiffness and damping drop of the soft hypothesis [1].
        thresholds: alert thresholds (``thresholds``).
        joint_names: names of the boom and stick joints in ``JointState``.
    """

    horizon: float = 3.0
    rate: float = 50.0
    stale: float = 0.2
    deadman: float = 0.2
    payload: float | None = None
    max_step: float = 0.1
    rtol: float = 1e-6
    band_every: int = 3
    payload_band: float = 0.05
    suspension_band: float = 0.3
    thresholds: AlertThresholds = field(default_factory=AlertThresholds)
    joint_names: tuple[str, str] = JOINT_NAMES

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> MonitorConfig:
        """From the YAML/ROS-parameter structure; missing keys keep their defaults.

        Raises:
            ModelError: unknown key or invalid value.
        """
        keys = {"horizon_s": "horizon", "rate_hz": "rate", "stale_s": "stale",
                "deadman_s": "deadman", "payload_kg": "payload",
                "rollout_max_step_s": "max_step", "rollout_rtol": "rtol",
                "payload_band": "payload_band", "suspension_band": "suspension_band"}  # fmt: skip
        unknown = set(d) - set(keys) - {"thresholds", "joint_names", "band_every"}
        if unknown:
            hint = (" (rollout_dt_s was the fixed rollout step; the steps now adapt below"
                    " rollout_max_step_s)" if "rollout_dt_s" in unknown else "")  # fmt: skip
            raise ModelError(f"monitor config: unknown keys {sorted(unknown)}{hint}")
        kw: dict[str, Any] = {}
        for key, name in keys.items():
            if key in d and d[key] is not None:
                try:
                    kw[name] = float(d[key])
                except (TypeError, ValueError):
                    raise ModelError(f"monitor config: {key} must be a number, "
                                     f"got {d[key]!r}") from None  # fmt: skip
        if "payload" in kw and not (math.isfinite(kw["payload"]) and kw["payload"] >= 0.0):
            kw.pop("payload")  # negative or NaN: "not given"
        if "thresholds" in d:
            kw["thresholds"] = AlertThresholds.from_dict(d["thresholds"] or {})
        if "band_every" in d:
            kw["band_every"] = max(1, int(d["band_every"]))
        if "joint_names" in d:
            kw["joint_names"] = tuple(d["joint_names"])
        cfg = cls(**kw)
        if not (0.0 <= cfg.payload_band < 1.0 and 0.0 <= cfg.suspension_band < 1.0):
            raise ModelError("monitor config: payload_band and suspension_band must be in [0, 1)")
        for name in ("horizon", "rate", "stale", "deadman", "max_step", "rtol"):
            v = getattr(cfg, name)
            if not (math.isfinite(v) and v > 0.0):
                raise ModelError(f"monitor config: {name} must be finite and > 0, got {v!r}")
        return cfg


class InputStamps(NamedTuple):
    """Newest stamps [s] of the inputs a monitor had received (``-inf``: none yet).

    The inputs, valid or not: base pitch, boom valve command, stick valve command; and the
    stamp of the first joint state it took (the payload estimate remembers every one since).
    """

    pitch: float = -math.inf
    boom: float = -math.inf
    stick: float = -math.inf
    first_joint: float = -math.inf


@dataclass(frozen=True)
class CyclePlan:
    """A cycle up to its rollouts (:meth:`Monitor.plan`); :meth:`Monitor.finish` completes it.

    ``stale`` is the reason when the cycle reports STALE (no rollouts then). ``rollouts`` are
    the nominal hold and stop branches — one rollout for both when every spool is at neutral
    already — then the hypothesis ``band``, if any.
    """

    now: float  # [s]
    started: float  # perf_counter at the start [s]
    stale: str
    inputs: InputStamps
    rollouts: tuple[Rollout, ...] = ()
    band: tuple[str, int] | None = None
    stamp: float = math.nan
    pitch: float = math.nan
    mass: float = math.nan
    std: float = math.nan
    margins: Margins | None = None
    edge_forces: tuple[float, float] = (math.nan, math.nan)
    edge_lift: tuple[float, float] = (math.nan, math.nan)


@dataclass(frozen=True)
class MonitorOutput:
    """One prediction cycle's result (core conventions: pitch q3 nose up, SI).

    Attributes mirror the ``StabilityMargin`` and ``TipoverAlert`` messages; predicted
    quantities are NaN and ``margins`` is ``None`` when the level is STALE.
    """

    stamp: float  # time of the joint state this answers [s]
    level: AlertLevel
    reason: str
    changed: bool  # the level changed in this cycle
    margins: Margins | None
    edge_forces: tuple[float, float]  # rear, front [N]
    edge_lift: tuple[float, float]  # rear, front, above the springs' natural length [m]
    pitch: float  # q3 [rad]
    horizon: float  # [s]
    branch: int  # 0 none, 1 hold, 2 stop
    predicted_min_margin: float  # [1]
    predicted_min_margin_spread: float  # [1]
    predicted_peak_pitch: float  # q3 [rad]
    time_to_liftoff: float  # [s]
    time_to_liftoff_spread: float  # [s]
    time_to_no_return: float  # [s]
    time_to_tipover: float  # [s] = time to the point of no return
    payload_mass: float  # [kg]
    payload_mass_std: float  # [kg]
    cycle_time: float  # compute time of this cycle [s]
    inputs: InputStamps  # newest input stamps received when the cycle ran

    @property
    def level_name(self) -> str:
        """``OK``, ``CAUTION``, ``WARNING``, ``DANGER`` or ``STALE``."""
        return self.level.name


class Monitor:
    """Live tip-over monitor of one machine.

    Args:
        model: the machine (the payload of ``config`` replaces its own if given).
        config: settings.
    """

    def __init__(self, model: LogLoaderModel, config: MonitorConfig | None = None) -> None:
        """Build the monitor; see the class docstring for the arguments."""
        self.config = config or MonitorConfig()
        self.model = model
        self.predictor = Predictor(
            model.hp, self.config.horizon, self.config.max_step, self.config.rtol
        )
        self._full_speed = function_speeds(model.hp, 0.3, -1.3)
        self._back = model.hydraulics.holding_back_pressure
        self._joint_limits = tuple(
            stroke_limits(model.hp, j, c.joint_range, STROKE_SLACK)
            for j, c in enumerate((model.hydraulics.boom, model.hydraulics.stick))
        )
        self.restarts = 0
        """How often a clock that started again made the monitor start over."""
        self._start()

    def _start(self) -> None:
        """Forget every input and estimate: the state of a new monitor."""
        self.alerts = AlertStateMachine(self.config.thresholds)
        self.payload = PayloadEstimator(self.model, prior_mass=self.config.payload)
        self._joint: tuple[float, np.ndarray, np.ndarray, tuple[float, float] | None] | None = None
        self._pitch: tuple[float, float, float] | None = None  # latest (stamp, q3, q̇3)
        self._pitch_history: deque[tuple[float, float, float]] = deque(maxlen=16)
        self._valves: tuple[deque[tuple[float, float]], ...] = (deque(maxlen=32),
                                                                deque(maxlen=32))  # fmt: skip
        # joint states with efforts, for the payload estimate at the next cycle
        self._efforts: deque[tuple[float, np.ndarray, np.ndarray, tuple[float, float]]] = deque(
            maxlen=64
        )
        self._newest = [-math.inf, -math.inf, -math.inf]  # see InputStamps
        self._first_joint = -math.inf
        self._clock = -math.inf  # newest stamp of an accepted input [s]
        self._fault: tuple[float, str] | None = None
        self._next_cycle = -math.inf
        self._band: dict[tuple[str, int], BranchResult] = {}

    def warm_up(self) -> None:
        """Compile (or load from the cache) every kernel with throw-away cycles on a copy.

        This makes the first real cycle as fast as the others.
        """
        twin = Monitor(self.model, self.config)
        q = self.model.static_equilibrium(0.5, -1.5)
        tau = self.model.gravity(q, 1)[3:]
        names = self.config.joint_names
        for k in range(len(_BAND) * self.config.band_every + 1):
            t = k / self.config.rate
            twin.on_pitch(t, q[2], 0.0)
            twin.on_valves(t, 0, 0.0)
            twin.on_joint_state(t, names, q[3:], (0.0, 0.0), tau)
            twin.step(t)

    # ------------------------------------------------------------------ inputs
    @property
    def clock(self) -> float:
        """Newest stamp of an input accepted so far [s] (``-inf`` before the first).

        The clock inputs arrive by when their caller does not say (``received``).
        """
        return self._clock

    def reject_input(self, err: StateError, received: float | None = None) -> None:
        """Record an input that failed before it got here (e.g. its message's conversion).

        The monitor then reports STALE with ``err`` for ``stale_s`` from ``received`` [s]
        (default: :attr:`clock`), as for the inputs it rejects itself.
        """
        at = received if received is not None else self._clock
        self._fault = (at if math.isfinite(at) else -math.inf, str(err))

    def _reject(self, received: float | None, what: str, expected: str, actual: object) -> None:
        err = StateError(what, expected, actual)
        self.reject_input(err, received)
        raise err

    def _check_stamp(self, stamp: float, received: float | None, what: str) -> None:
        """Reject a non-finite stamp, or one more than ``MAX_LEAD`` ahead of the clock.

        Before any input is accepted (clock ``-inf``) and without ``received`` no stamp is
        ahead: the first input sets the clock.
        """
        if not math.isfinite(stamp):
            self._reject(received, f"{what} stamp", "a finite time", stamp)
        now = received if received is not None else self._clock
        if math.isfinite(now) and stamp > now + MAX_LEAD:
            self._reject(received, f"{what} stamp",
                         f"at most {MAX_LEAD:.1f} s ahead of the clock ({now:.6f} s)",
                         stamp)  # fmt: skip

    def on_joint_state(
        self,
        stamp: float,
        names: Sequence[str],
        position: Sequence[float],
        velocity: Sequence[float],
        effort: Sequence[float] = (),
        received: float | None = None,
    ) -> None:
        """Take a joint state (boom and stick among ``names``; rad, rad/s, N·m).

        ``received`` is the caller's clock at its arrival [s], if it has one.

        Raises:
            StateError: a joint is missing or named twice, values are non-finite or impossible
                (a piston beyond its end stop, a rate beyond ``RATE_LIMIT``), arrays are
                inconsistent, the stamp is not later than the previous one or far ahead of
                the clock. The monitor then reports STALE with that reason until valid input
                returns. A stamp ``CLOCK_RESTART`` before the previous one restarts the
                monitor first (and raises, this one joint state being lost).
        """
        if (self._joint is not None and math.isfinite(stamp)
                and stamp <= self._joint[0] - CLOCK_RESTART):  # fmt: skip
            previous = self._joint[0]
            self.restarts += 1
            self._start()
            raise StateError("joint state stamp",
                             f"later than the previous {previous:.6f} s (the clock started "
                             "again: the monitor starts over)", stamp)  # fmt: skip
        self._check_stamp(stamp, received, "joint state")
        names = list(names)  # once: a message's names may be any sequence
        idx = []
        for name in self.config.joint_names:
            if name not in names:
                self._reject(received, "joint state", f"joint {name!r}", names)
            if names.count(name) > 1:
                self._reject(received, "joint state", f"joint {name!r} once", names)
            idx.append(names.index(name))
        n = len(names)
        if len(position) != n or len(velocity) not in (0, n) or len(effort) not in (0, n):
            self._reject(received, "joint state arrays",
                         f"{n} positions (velocity, effort: {n} or 0)",
                         (len(position), len(velocity), len(effort)))  # fmt: skip
        q = np.array([position[i] for i in idx], dtype=float)
        if len(velocity):
            qd = np.array([velocity[i] for i in idx], dtype=float)
        elif self._joint is not None and stamp > self._joint[0]:
            qd = (q - self._joint[1]) / (stamp - self._joint[0])
        else:
            qd = np.zeros(2)
        eff = (float(effort[idx[0]]), float(effort[idx[1]])) if len(effort) else None
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(qd))):
            self._reject(received, "joint state", "finite positions and velocities",
                         (q.tolist(), qd.tolist()))  # fmt: skip
        if eff is not None and not all(math.isfinite(e) for e in eff):
            self._reject(received, "joint state", "finite efforts", eff)
        for j, name in enumerate(self.config.joint_names):
            lo, hi = self._joint_limits[j]
            if not lo <= q[j] <= hi:
                within = f"its piston within {STROKE_SLACK * 1e3:.0f} mm of the end stops"
                self._reject(received, f"joint {name!r}",
                             f"an angle in [{lo:.3f}, {hi:.3f}] rad ({within})",
                             float(q[j]))  # fmt: skip
            if abs(qd[j]) > RATE_LIMIT:
                self._reject(received, f"joint {name!r}",
                             f"a rate within ±{RATE_LIMIT:.2f} rad/s", float(qd[j]))  # fmt: skip
        if self._joint is not None and stamp <= self._joint[0]:
            self._reject(received, "joint state stamp",
                         f"later than the previous {self._joint[0]:.6f} s", stamp)  # fmt: skip
        if self._joint is None:
            self._first_joint = stamp
        self._joint = (stamp, q, qd, eff)
        self._clock = max(self._clock, stamp)
        if eff is not None:
            self._efforts.append(self._joint)  # type: ignore[arg-type]

    def on_pitch(self, stamp: float, pitch: float, pitch_rate: float,
                 received: float | None = None) -> None:  # fmt: skip
        """Take the base pitch q3 [rad, nose up] and its rate [rad/s] (``received``: see above).

        Raises:
            StateError: non-finite, beyond ±90° or ``RATE_LIMIT``, out of order, or stamped far
                ahead of the clock.
        """
        if math.isfinite(stamp):
            self._newest[0] = max(self._newest[0], stamp)
        self._check_stamp(stamp, received, "base pitch")
        if not (math.isfinite(pitch) and math.isfinite(pitch_rate)):
            self._reject(received, "base pitch", "finite pitch and rate", (pitch, pitch_rate))
        if abs(pitch) > 0.5 * math.pi:
            self._reject(received, "base pitch", "|pitch| <= pi/2", pitch)
        if abs(pitch_rate) > RATE_LIMIT:
            self._reject(received, "base pitch rate", f"within ±{RATE_LIMIT:.2f} rad/s",
                         pitch_rate)  # fmt: skip
        if self._pitch is not None and stamp < self._pitch[0]:
            self._reject(received, "base pitch stamp", f"not before {self._pitch[0]:.6f} s",
                         stamp)  # fmt: skip
        self._pitch = (stamp, pitch, pitch_rate)
        self._pitch_history.append(self._pitch)
        self._clock = max(self._clock, stamp)

    def on_valves(self, stamp: float, function: int, spool: float,
                  received: float | None = None) -> None:  # fmt: skip
        """Take a valve command (``function`` 0 boom, 1 stick; spool in [-1, 1]).

        Raises:
            StateError: unknown function, non-finite or out-of-range command, or a stamp
                before the function's previous command or far ahead of the clock.
        """
        if function in (0, 1) and math.isfinite(stamp):
            self._newest[1 + function] = max(self._newest[1 + function], stamp)
        if function not in (0, 1):
            self._reject(received, "valve function", "0 (boom) or 1 (stick)", function)
        self._check_stamp(stamp, received, "valve command")
        if not (math.isfinite(spool) and abs(spool) <= 1.0):
            self._reject(received, "valve command", "a finite spool in [-1, 1]", spool)
        history = self._valves[function]
        if history and stamp < history[-1][0]:
            self._reject(received, "valve command stamp", f"not before {history[-1][0]:.6f} s",
                         stamp)  # fmt: skip
        history.append((stamp, float(spool)))
        self._clock = max(self._clock, stamp)

    # ------------------------------------------------------------------ cycle
    def cycle_due(self, stamp: float) -> bool:
        """Whether the joint state stamped ``stamp`` [s] starts a cycle (grid of ``1/rate``).

        Call after :meth:`on_joint_state`; a ``True`` also advances the grid.
        """
        if stamp + 1e-9 < self._next_cycle:
            return False
        period = 1.0 / self.config.rate
        self._next_cycle = (math.floor(stamp / period + 1e-6) + 1) * period
        return True

    @property
    def input_stamps(self) -> InputStamps:
        """Newest stamps of the pitch and valve inputs received so far."""
        return InputStamps(*self._newest, self._first_joint)

    @property
    def last_joint_stamp(self) -> float:
        """Stamp of the latest accepted joint state [s] (``-inf`` before the first)."""
        return self._joint[0] if self._joint is not None else -math.inf

    def _stale_reason(self, now: float) -> str:
        c = self.config
        if self._joint is None:
            return "no joint state received yet"
        if self._pitch is None:
            return "no base pitch received yet"
        if self._fault is not None and now - self._fault[0] <= c.stale:
            return f"bad input: {self._fault[1]}"
        age = now - self._joint[0]
        if age > c.stale:
            return f"joint state is {age:.3f} s old (limit {c.stale:.3f} s)"
        if age < -c.stale:
            return f"the clock is {-age:.3f} s behind the last joint state"
        age = now - self._pitch[0]
        if age > c.stale:
            return f"base pitch is {age:.3f} s old (limit {c.stale:.3f} s)"
        return ""

    def _pitch_at(self, stamp: float) -> tuple[float, float, float]:
        """Base pitch at ``stamp``.

        It is the latest sample stamped at least ``PITCH_GUARD`` before it, carried forward by
        its rate (else the oldest kept). An IMU sample stamped like the joint state may arrive
        just after it; skipping it by rule makes a live node and a replay choose the same
        sample, and the rate makes up the few ms.
        """
        for t, pitch, rate in reversed(self._pitch_history):
            if t <= stamp - PITCH_GUARD:
                return t, pitch + rate * (stamp - t), rate
        return self._pitch_history[0]

    def _hold_commands(self, now: float, qd: np.ndarray) -> tuple[float, float]:
        """Valve commands in force at ``now``.

        Per function, the latest stamped at least ``VALVE_DELAY`` before it (a command
        published with the joint state it answers may arrive just after it; fixing the rule by
        stamps makes a replay choose the same), or neutral when that one is older than the
        deadman. Without any valve input: inferred from the joint speeds.
        """
        if not any(self._valves):
            return spool_from_velocity(self._full_speed, float(qd[0]), float(qd[1]))
        out = []
        for history in self._valves:
            cmd = next((c for c in reversed(history) if c[0] <= now - VALVE_DELAY), None)
            fresh = cmd is not None and now - cmd[0] <= self.config.deadman
            out.append(cmd[1] if fresh else 0.0)
        return out[0], out[1]

    def _parameters(self) -> tuple[float, float, dict[str, np.ndarray]]:
        """Payload in use [kg], its std [kg] (0 when given), and the packed parameters.

        The packed parameters are those of the nominal model and of each hypothesis.
        """
        c = self.config
        if c.payload is not None:
            mass, std = c.payload, 0.0
            half = max(50.0, c.payload_band * mass)
        else:
            est = self.payload.estimate()
            std = est.std
            if est.converged:
                mass, half = est.mass, max(50.0, 0.02 * est.mass, 2.0 * std)
            else:
                # until the estimate has settled, the machine's nominal payload and the band
                # of a given payload (a wide 2σ would put every hypothesis far off)
                mass = self.model.params.payload_mass
                half = max(50.0, c.payload_band * mass)
        nominal = self.model.mp.copy()
        nominal[MP.mpay] = mass
        heavy, light, soft = nominal.copy(), nominal.copy(), nominal.copy()
        heavy[MP.mpay] = mass + half
        light[MP.mpay] = max(0.0, mass - half)
        for k in (MP.k1, MP.k2, MP.b1, MP.b2):
            soft[k] *= 1.0 - c.suspension_band
        return mass, std, {"nominal": nominal, "heavy": heavy, "light": light, "soft": soft}

    def _update_payload(self) -> None:
        """Feed the joint states since the last cycle to the payload estimate.

        Each goes with the base pitch at its stamp (done at the cycle so that its inputs are
        the cycle's).
        """
        while self._efforts:
            stamp, q, qd, eff = self._efforts.popleft()
            if self._pitch_history:
                _, pitch, rate = self._pitch_at(stamp)
                self.payload.update(stamp, q[0], q[1], qd[0], qd[1], eff[0], eff[1], pitch, rate)

    def step(self, now: float) -> MonitorOutput:
        """Run one prediction cycle at time ``now`` [s] (same clock as the stamps)."""
        plan = self.plan(now)
        return self.finish(plan, self.predictor.rollouts(plan.rollouts))

    def plan(self, now: float) -> CyclePlan:
        """A cycle at ``now`` [s] up to its rollouts.

        That is estimation, current margins, and the rollouts to run (nominal hold and stop
        branches, and a hypothesis when its turn comes). Pass it with the rollouts' results to
        :meth:`finish`, plans in the order made.
        """
        t0 = time.perf_counter()
        inputs = self.input_stamps
        self._update_payload()
        reason = self._stale_reason(now)
        if reason:
            return CyclePlan(
                now, t0, reason, inputs, mass=self._parameters()[0],
                stamp=self._joint[0] if self._joint is not None else math.nan,
                pitch=self._pitch[1] if self._pitch is not None else math.nan,
            )  # fmt: skip
        assert self._joint is not None and self._pitch is not None
        stamp, qa, qda, effort = self._joint
        _, pitch, pitch_rate = self._pitch_at(stamp)
        mass, std, mps = self._parameters()
        mp = mps["nominal"]
        q, qd, phase = estimate_base(mp, qa[0], qa[1], qda[0], qda[1], pitch, pitch_rate)
        u = self._hold_commands(now, qda)
        h = estimate_hydraulics(mp, self.model.hp, q, phase, effort, u, self._back)
        tau = np.zeros(5)
        tau[3:] = effort if effort is not None else gravity_torques(mp, q, phase)
        _, qdd = forward_dynamics_checked(mp, q, qd, tau, phase)
        cur, forces, heights = self._current(mp, q, qd, qdd, phase)
        x0 = mp[MP.x0]
        # with every spool at neutral, holding the commands is stopping: one rollout for both
        stop = Rollout(mp, q, qd, h, phase, (0.0, 0.0))
        rollouts = [stop] if u == (0.0, 0.0) else [Rollout(mp, q, qd, h, phase, u), stop]
        # one hypothesis every band_every cycles, in turn; the turn follows the cycle's place
        # on the stamp grid, so a replay refreshes the same ones
        k = round(now * self.config.rate)
        band = None
        if k % self.config.band_every == 0:
            band = _BAND[(k // self.config.band_every) % len(_BAND)]
            name, branch = band
            rollouts.append(Rollout(mps[name], q, qd, h, phase,
                                    u if branch == BRANCH_HOLD else (0.0, 0.0)))  # fmt: skip
        return CyclePlan(
            now=now, started=t0, stale="", inputs=inputs, rollouts=tuple(rollouts), band=band,
            stamp=stamp, pitch=pitch, mass=mass, std=std, margins=cur, edge_forces=forces,
            edge_lift=(max(0.0, heights[0] - x0), max(0.0, heights[1] - x0)),
        )  # fmt: skip

    def finish(self, plan: CyclePlan, results: Sequence[BranchResult]) -> MonitorOutput:
        """Complete ``plan`` with the results of its rollouts (in order): the alert."""
        if plan.stale:
            alert = self.alerts.update(plan.now, PredictionSummary.invalid(plan.stale))
            return self._stale_output(plan, alert.level, alert.reason, alert.changed)
        nominal_runs = len(plan.rollouts) - (plan.band is not None)
        hold, stop = results[0], results[nominal_runs - 1]
        pred = combine(hold, stop, self.config.horizon)
        if plan.band is not None:
            self._band[plan.band] = results[nominal_runs]
        nominal = {BRANCH_HOLD: pred.hold, BRANCH_STOP: pred.stop}
        both = pessimistic([pred.hold, pred.stop])
        worst = pessimistic([pred.hold, pred.stop, *self._band.values()])
        summary = PredictionSummary(worst.min_margin, worst.time_to_liftoff,
                                    worst.time_to_no_return, pred.horizon,
                                    abs(worst.peak_pitch), worst.max_lift)  # fmt: skip
        alert = self.alerts.update(plan.now, summary)
        # spread: how far each hypothesis moves a score from the nominal run of its branch
        margin_spread = max((abs(r.min_margin - nominal[b].min_margin)
                             for (_, b), r in self._band.items()), default=0.0)  # fmt: skip
        lift_spread = max((abs(spread([r.time_to_liftoff, nominal[b].time_to_liftoff]))
                           for (_, b), r in self._band.items()), default=0.0)  # fmt: skip
        return MonitorOutput(
            stamp=plan.stamp, level=alert.level, reason=alert.reason, changed=alert.changed,
            margins=plan.margins, edge_forces=plan.edge_forces, edge_lift=plan.edge_lift,
            pitch=plan.pitch, horizon=pred.horizon, branch=pred.branch,
            predicted_min_margin=both.min_margin, predicted_min_margin_spread=margin_spread,
            predicted_peak_pitch=both.peak_pitch, time_to_liftoff=both.time_to_liftoff,
            time_to_liftoff_spread=lift_spread, time_to_no_return=both.time_to_no_return,
            time_to_tipover=worst.time_to_no_return, payload_mass=plan.mass,
            payload_mass_std=plan.std, cycle_time=time.perf_counter() - plan.started,
            inputs=plan.inputs,
        )  # fmt: skip

    def _current(self, mp: np.ndarray, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray,
                 phase: int) -> tuple[Margins, tuple[float, float],
                                      tuple[float, float]]:  # fmt: skip
        """Current margins, edge forces (rear, front) [N] and edge heights [m]."""
        pos, acc, alpha = np.empty((4, 2)), np.empty((4, 2)), np.empty(4)
        body_state(mp, q, qd, qdd, phase, pos, acc, alpha)
        edges = np.empty((2, 2))
        edge_points(mp, q, phase, edges)
        m = body_masses(mp)
        present = m > 0.0  # an empty grapple carries no payload body
        # the kernel without the public wrapper's checks: every input here was checked finite
        # on arrival, and these arrays come from the compiled kinematics
        buf = np.empty(N_MARGINS)
        margins_kernel(m[present], pos[present], acc[present], body_inertias(mp)[present],
                       alpha[present], edges[0], edges[1], float(mp[MP.g]), buf)  # fmt: skip
        cur = Margins.from_array(buf)
        tau_s, e = np.empty(5), np.empty(4)
        suspension(mp, q, qd, phase, tau_s, e)
        return cur, (float(e[2]), float(e[3])), (float(e[0]), float(e[1]))

    def _stale_output(self, plan: CyclePlan, level: AlertLevel, reason: str,
                      changed: bool) -> MonitorOutput:  # fmt: skip
        nan = math.nan
        return MonitorOutput(
            stamp=plan.stamp, level=level, reason=reason, changed=changed, margins=None,
            edge_forces=(nan, nan), edge_lift=(nan, nan), pitch=plan.pitch,
            horizon=self.config.horizon, branch=BRANCH_NONE, predicted_min_margin=nan,
            predicted_min_margin_spread=nan, predicted_peak_pitch=nan, time_to_liftoff=nan,
            time_to_liftoff_spread=nan, time_to_no_return=nan, time_to_tipover=nan,
            payload_mass=plan.mass, payload_mass_std=nan,
            cycle_time=time.perf_counter() - plan.started, inputs=plan.inputs,
        )  # fmt: skip
