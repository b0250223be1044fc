"""The monitor's inputs: checks at the door, the stamp rules, and what a cycle takes from them.

:class:`MonitorInputs` holds the latest joint state, base-pitch samples and valve commands a
:class:`~tipover_core.monitor.Monitor` accepted. Each input is checked on arrival (finite,
plausible, in order, not stamped far ahead of the clock); a rejected one raises
``StateError`` and makes the monitor report STALE for ``stale_s`` of that clock. The stamp
rules fix which inputs a cycle at a given stamp uses (:meth:`MonitorInputs.pitch_at`,
:meth:`MonitorInputs.hold_commands`) and when a joint state starts a cycle
(:meth:`MonitorInputs.cycle_due`), so a live node and a replay choose the same.

Times are seconds from message stamps (or the caller's clock). The caller may say when an input
arrived (``received``, its own clock); without it the clock is the newest input accepted
(:attr:`MonitorInputs.clock`).
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Iterator, Sequence
from typing import NamedTuple

import numpy as np

from tipover_core.errors import StateError
from tipover_core.input_limits import STROKE_SLACK
from tipover_core.monitor_config import MonitorConfig
from tipover_core.predict import spool_from_velocity

PITCH_GUARD = 1e-3
"""Age [s] from which a base-pitch sample counts (see ``MonitorInputs.pitch_at``)."""

VALVE_DELAY = 0.01
"""Age [s] from which a valve command counts (see ``MonitorInputs.hold_commands``)."""

MAX_LEAD = 1.0
"""Largest lead [s] of an input's stamp over the clock it arrives by; a stamp further ahead
comes from a wrong clock, and taking it would hold back every input after it."""

CLOCK_RESTART = 2.0
"""A joint state stamped this long [s] or more before the previous one restarts the monitor."""

RATE_LIMIT = 2.0 * math.pi
"""Largest plausible joint or base pitch rate [rad/s]: a turn a second, several times what
any scenario reaches (the stick 1.9 rad/s, a falling base 0.95 rad/s). Beyond it a sample is
a sensor fault, and one such sample would wreck the payload estimate."""


class InputStamps(NamedTuple):
    """Newest stamps [s] of the inputs a monitor had received (``-inf``: none yet).

    The inputs, valid or not: base pitch, boom valve command, stick valve command; and the
    stamp of the first joint state it took (the payload estimate remembers every one since).
    """

    pitch: float = -math.inf
    boom: float = -math.inf
    stick: float = -math.inf
    first_joint: float = -math.inf


class MonitorInputs:
    """The inputs one monitor accepted since it (re)started.

    Args:
        config: the monitor's settings (joint names, ``stale_s``, ``deadman_s``, ``rate_hz``).
        limits: possible boom and stick angles [rad]
            (:func:`~tipover_core.input_limits.joint_limits`).
        efforts: largest possible boom and stick efforts [N·m]
            (:func:`~tipover_core.input_limits.effort_limits`).
        full_speed: the joint speeds [rad/s] at full spool opening, to infer the spools from
            when no valve command came.
    """

    def __init__(self, config: MonitorConfig, limits: tuple[tuple[float, float], ...],
                 efforts: tuple[float, float], full_speed: np.ndarray) -> None:  # fmt: skip
        """No input yet; see the class docstring for the arguments."""
        self.config = config
        self._joint_limits = limits
        self._effort_limits = efforts
        self._full_speed = full_speed
        self.joint: tuple[float, np.ndarray, np.ndarray, tuple[float, float] | None] | None = None
        """The latest joint state: stamp [s], q4 q5 [rad], their rates [rad/s], efforts [N·m]."""
        self.pitch: tuple[float, float, float] | None = None
        """The latest base pitch: stamp [s], q3 [rad], q̇3 [rad/s]."""
        self._pitch_history: deque[tuple[float, float, float]] = deque(maxlen=16)
        self.valves: tuple[deque[tuple[float, float]], ...] = (deque(maxlen=32),
                                                               deque(maxlen=32))  # fmt: skip
        """Per function, the recent (stamp [s], spool [1]) commands."""
        # joint states with efforts, for the payload estimate at the next cycle
        self._efforts: deque[tuple[float, np.ndarray, np.ndarray, tuple[float, float]]] = deque(
            maxlen=64
        )
        self._newest = [-math.inf, -math.inf, -math.inf]  # see InputStamps
        self._first_joint = -math.inf
        self._clock = -math.inf  # newest stamp of an accepted input [s]
        self._fault: tuple[float, str] | None = None
        self.publishers: dict[str, int] = {}
        """Publishers the caller counts on each input topic (more than one: STALE)."""
        self.lag = 0.0
        """How long after its stamp the latest accepted joint state arrived, or how long it
        was queued, whichever is more [s] (0 when the caller said neither): how far the
        caller runs behind its inputs."""
        self._next_cycle = -math.inf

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

    def restarted_by(self, stamp: float) -> float | None:
        """The previous joint state's stamp [s] if ``stamp`` restarts the clock, else ``None``.

        That is a stamp ``CLOCK_RESTART`` or more before the previous one (a looped replay, a
        reset simulation).
        """
        if (self.joint is not None and math.isfinite(stamp)
                and stamp <= self.joint[0] - CLOCK_RESTART):  # fmt: skip
            return self.joint[0]
        return None

    def on_joint_state(
        self,
        stamp: float,
        names: Sequence[str],
        position: Sequence[float],
        velocity: Sequence[float],
        effort: Sequence[float] = (),
        received: float | None = None,
        queued: float = 0.0,
    ) -> None:
        """Take a joint state (boom and stick among ``names``; rad, rad/s, N·m).

        ``received`` is the caller's clock at its arrival [s], if it has one; ``queued`` how
        long it waited in the caller's queue before this call [s] (its own measure, e.g. the
        wall clock: a caller on a simulated clock that falls behind sees that clock fall
        behind with it). The larger of ``received - stamp`` and ``queued`` is :attr:`lag`.

        Raises:
            StateError: a joint is missing or named twice, values are non-finite or impossible
                (a piston beyond its end stop, a rate beyond ``RATE_LIMIT``, an effort beyond
                what the machine can produce: :mod:`tipover_core.input_limits`), arrays are
                inconsistent, the stamp is not later than the previous one or far ahead of
                the clock. The monitor then reports STALE with that reason until valid input
                returns. (A stamp ``CLOCK_RESTART`` before the previous one is the monitor's
                to handle first: :meth:`restarted_by`.)
        """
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
        elif self.joint is not None and stamp > self.joint[0]:
            qd = (q - self.joint[1]) / (stamp - self.joint[0])
        else:
            qd = np.zeros(2)
        eff = (float(effort[idx[0]]), float(effort[idx[1]])) if len(effort) else None
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(qd))):
            self._reject(received, "joint state", "finite positions and velocities",
                         (q.tolist(), qd.tolist()))  # fmt: skip
        if eff is not None and not all(math.isfinite(e) for e in eff):
            self._reject(received, "joint state", "finite efforts", eff)
        if eff is not None:
            for name, e, limit in zip(self.config.joint_names, eff, self._effort_limits,
                                      strict=True):  # fmt: skip
                if abs(e) > limit:
                    self._reject(received, f"joint {name!r} effort",
                                 f"within ±{limit:.4g} N·m (what its reliefs and linkage "
                                 "can produce)", e)  # fmt: skip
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
        if self.joint is not None and stamp <= self.joint[0]:
            self._reject(received, "joint state stamp",
                         f"later than the previous {self.joint[0]:.6f} s", stamp)  # fmt: skip
        if self.joint is None:
            self._first_joint = stamp
        self.joint = (stamp, q, qd, eff)
        self.lag = max(received - stamp if received is not None else 0.0, queued)
        self._clock = max(self._clock, stamp)
        if eff is not None:
            self._efforts.append(self.joint)  # type: ignore[arg-type]

    def on_pitch(self, stamp: float, pitch: float, pitch_rate: float,
                 received: float | None = None) -> None:  # fmt: skip
        """Take the base pitch q3 [rad, nose up] and its rate [rad/s] (``received``: see above).

        Raises:
            StateError: non-finite, beyond ±90° or ``RATE_LIMIT``, out of order, a second value
                at the previous stamp (two sources on one topic), or stamped far ahead of the
                clock.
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
        if self.pitch is not None and stamp < self.pitch[0]:
            self._reject(received, "base pitch stamp", f"not before {self.pitch[0]:.6f} s",
                         stamp)  # fmt: skip
        if (
            self.pitch is not None
            and stamp == self.pitch[0]
            and self.pitch[1:] != (pitch, pitch_rate)
        ):
            # one sensor gives one value per instant: two values mean two sources mixed
            self._reject(received, "base pitch", f"one value at {stamp:.6f} s (two sources on "
                         f"one topic?) like the previous {self.pitch[1:]}",
                         (pitch, pitch_rate))  # fmt: skip
        self.pitch = (stamp, pitch, pitch_rate)
        self._pitch_history.append(self.pitch)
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
        history = self.valves[function]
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
        return self.joint[0] if self.joint is not None else -math.inf

    def stale_reason(self, now: float) -> str:
        """Why a cycle at ``now`` [s] reports STALE ('' when it need not).

        No joint state or pitch yet, an input topic with more than one publisher, a rejected
        input within ``stale_s``, inputs older than
        ``stale_s`` (or the clock that far behind the joint states), or the latest joint
        state arrived more than ``stale_s`` after its stamp (the caller falls behind: its
        answers would come too late to act on).
        """
        c = self.config
        if self.joint is None:
            return "no joint state received yet"
        if self.pitch is None:
            return "no base pitch received yet"
        mixed = self.mixed()
        if mixed:
            return mixed
        if self._fault is not None and now - self._fault[0] <= c.stale:
            return f"bad input: {self._fault[1]}"
        age = now - self.joint[0]
        if age > c.stale:
            return f"joint state is {age:.3f} s old (limit {c.stale:.3f} s)"
        if age < -c.stale:
            return f"the clock is {-age:.3f} s behind the last joint state"
        if self.lag > c.stale:
            return (f"the predictor runs behind: the joint state arrived {self.lag:.3f} s "
                    f"after its stamp (limit {c.stale:.3f} s)")  # fmt: skip
        age = now - self.pitch[0]
        if age > c.stale:
            return f"base pitch is {age:.3f} s old (limit {c.stale:.3f} s)"
        return ""

    def mixed(self) -> str:
        """Why the inputs may come from two sources ('' if no topic has two publishers)."""
        many = [f"{n} publishers on {t}" for t, n in self.publishers.items() if n > 1]
        return f"two sources mixed: {', '.join(many)}" if many else ""

    def take_efforts(self) -> Iterator[tuple[float, np.ndarray, np.ndarray, tuple[float, float]]]:
        """The joint states with efforts since the last call, oldest first (then forgotten)."""
        while self._efforts:
            yield self._efforts.popleft()

    def pitch_at(self, stamp: float) -> tuple[float, float, float]:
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

    def hold_commands(self, now: float, qd: np.ndarray) -> tuple[float, float]:
        """Valve commands in force at ``now``.

        Per function, the latest stamped at least ``VALVE_DELAY`` before it (a command
        published with the joint state it answers may arrive just after it; fixing the rule by
        stamps makes a replay choose the same), or neutral when that one is older than the
        deadman. Without any valve input: inferred from the joint speeds.
        """
        if not any(self.valves):
            return spool_from_velocity(self._full_speed, float(qd[0]), float(qd[1]))
        out = []
        for history in self.valves:
            cmd = next((c for c in reversed(history) if c[0] <= now - VALVE_DELAY), None)
            fresh = cmd is not None and now - cmd[0] <= self.config.deadman
            out.append(cmd[1] if fresh else 0.0)
        return out[0], out[1]
