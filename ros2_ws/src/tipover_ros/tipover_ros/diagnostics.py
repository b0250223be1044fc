"""``/diagnostics`` the way ``diagnostic_updater`` writes it (that package has no wheel here).

Monitoring tools (``diagnostic_aggregator``, ``rqt_robot_monitor``, Foxglove) expect its
conventions, which this module follows:

- each status is named ``"<node name>: <task>"`` and carries the hardware id of the device it
  watches (:meth:`Updater.array`);
- a frequency task (:class:`FrequencyStatus`, ``diagnostic_updater.FrequencyStatus``) counts
  events and, at each report, compares the rate over its window, the last ``window_size``
  reports, with ``[min_freq * (1 - tolerance), max_freq * (1 + tolerance)]``: ERROR "No events
  recorded." when none came in the window, WARN "Frequency too low." or "Frequency too high."
  outside it, else OK "Desired frequency met"; its keys are ``Events in window``, ``Events
  since startup``, ``Duration of window (s)``, ``Actual frequency (Hz)`` and, where they apply,
  ``Target frequency (Hz)`` (when min and max are equal), ``Minimum acceptable frequency
  (Hz)`` (min > 0) and ``Maximum acceptable frequency (Hz)`` (max finite).

Times are seconds of any clock that the caller passes consistently (the predictor: its node
clock, counting on while it stands, :mod:`tipover_ros.running_clock`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

from tipover_ros.convert import header

Task = Callable[[float], DiagnosticStatus]
"""A diagnostic task: its status at a time [s], without name and hardware id (the updater's)."""


def status(level: int, message: str, values: Sequence[tuple[str, object]]) -> DiagnosticStatus:
    """A status of ``level`` (``DiagnosticStatus.OK`` ... ``STALE``) with ``key: value`` pairs.

    Floats are written with 6 significant digits, other values with ``str``.
    """
    return DiagnosticStatus(
        level=level,
        message=message,
        values=[
            KeyValue(key=k, value=f"{v:.6g}" if isinstance(v, float) else str(v)) for k, v in values
        ],
    )


class FrequencyStatus:
    """The rate of an event (a topic's messages) against its expected range.

    Args:
        min_freq: lowest expected rate [Hz] (0: no lower bound).
        max_freq: highest expected rate [Hz] (``inf``: no upper bound).
        tolerance: relative slack on both bounds (diagnostic_updater's default 0.1).
        window_size: reports the window spans (diagnostic_updater's default 5).
        start: time of the first window's start [s].
    """

    def __init__(self, min_freq: float, max_freq: float = math.inf, tolerance: float = 0.1,
                 window_size: int = 5, start: float = 0.0) -> None:  # fmt: skip
        """Start counting; see the class docstring for the arguments."""
        self.min_freq = min_freq
        self.max_freq = max_freq
        self.tolerance = tolerance
        self.count = 0
        """Events since startup."""
        self._history = [(0, start)] * window_size  # (count, time) at the last reports
        self._index = 0

    def tick(self) -> None:
        """Count one event."""
        self.count += 1

    def __call__(self, now: float) -> DiagnosticStatus:
        """The status over the window ending at ``now`` [s]; the window then moves on."""
        count0, t0 = self._history[self._index]
        self._history[self._index] = (self.count, now)
        self._index = (self._index + 1) % len(self._history)
        events, window = self.count - count0, now - t0
        freq = events / window if window > 0.0 else math.nan
        low, high = self.min_freq * (1 - self.tolerance), self.max_freq * (1 + self.tolerance)
        if events == 0:
            level, message = DiagnosticStatus.ERROR, "No events recorded."
        elif not window > 0.0:
            level, message = DiagnosticStatus.WARN, "The clock did not advance over the window."
        elif freq < low:
            level, message = DiagnosticStatus.WARN, "Frequency too low."
        elif freq > high:
            level, message = DiagnosticStatus.WARN, "Frequency too high."
        else:
            level, message = DiagnosticStatus.OK, "Desired frequency met"
        values: list[tuple[str, object]] = [
            ("Events in window", events),
            ("Events since startup", self.count),
            ("Duration of window (s)", float(window)),
            ("Actual frequency (Hz)", float(freq)),
        ]
        if self.min_freq == self.max_freq:
            values.append(("Target frequency (Hz)", float(self.min_freq)))
        if self.min_freq > 0.0:
            values.append(("Minimum acceptable frequency (Hz)", float(low)))
        if math.isfinite(self.max_freq):
            values.append(("Maximum acceptable frequency (Hz)", float(high)))
        return status(level, message, values)


class Updater:
    """Names a node's diagnostic tasks and gathers their statuses into one DiagnosticArray.

    Args:
        node_name: the node's name (the statuses' ``"<node name>: <task>"``).
        hardware_id: the device the node watches (every status's ``hardware_id``).
    """

    def __init__(self, node_name: str, hardware_id: str) -> None:
        """No tasks yet; see the class docstring for the arguments."""
        self.node_name = node_name
        self.hardware_id = hardware_id
        self._tasks: list[tuple[str, Task]] = []

    def add(self, name: str, task: Task) -> None:
        """Report ``task`` as ``"<node name>: <name>"``, after the tasks added before it."""
        self._tasks.append((name, task))

    def array(self, now: float, stamp: float | None = None) -> DiagnosticArray:
        """Every task's status at ``now`` [s], stamped ``stamp`` [s] (default ``now``)."""
        statuses = []
        for name, task in self._tasks:
            s = task(now)
            s.name = f"{self.node_name}: {name}"
            s.hardware_id = self.hardware_id
            statuses.append(s)
        return DiagnosticArray(header=header(now if stamp is None else stamp), status=statuses)
