"""``tipover evaluate``: the predictor re-run over a bag without DDS, as fast as it goes.

:class:`OfflinePredictor` drives the predictor node's loop
(:class:`tipover_core.loop.PredictorLoop`: which joint states start a cycle, when STALE cycles
run, when alerts go out) with the bag's messages in their recorded (log-time) order instead
of subscriptions: joint states, base pitch (``/base/imu`` or ``/base/state``,
:mod:`tipover_predictor.pitch_sources`) and valve commands.
The arrival clock offline is the bag's log time (when the recorder received each message), moved
onto the stamps' clock by the first stamped message's offset (0 for a recorder on the stamps'
clock; it bridges a wall-clock recorder of sim-time stamps): it is each input's ``received``,
so the monitor judges "ahead of the clock" against it, as the node judges against its own.
STALE cycles tick on the monitor's clock after each input that starts no cycle (at most one per
cycle period, :meth:`~tipover_core.loop.PredictorLoop.on_input_clock`), and across a gap in the
bag (no message for more than a cycle period) on the arrival clock at the cycle period, as the
node's timer would (:meth:`~tipover_core.loop.PredictorLoop.on_clock`); the evaluation then goes
on. Skipping much of a needed input (:data:`MAX_SKIPPED_SHARE` of a topic's messages, or one
stretch of :data:`MAX_SKIPPED_STRETCH` of the bag's duration) is an error unless gaps are
allowed (``allow_gaps``). The same bag and settings always give the same outputs (``cycle_time``,
the wall-clock compute time, is written as 0). Cycles are planned in order and their rollouts
run in batches (``batch``, a feature of the loop), which changes no bit of them: a cycle's
rollouts depend only on its plan. A batch's rollouts run in a background thread (the compiled
kernels release the GIL) while the next batch is read and planned, and are finished in order
when it is full.

Which inputs a cycle sees: with ``inputs="stamps"`` (the default), every pitch sample and valve
command logged before the joint state that starts the cycle. A live node may have had fewer
(an IMU sample still in flight) or more (a command the recorder logged late), so its outputs
can differ in a few cycles. With ``inputs="recorded"``, each cycle that the live node answered
on the bag's ``/tipover/margin`` gets exactly the pitch samples and valve commands the node
had received then (the message's ``input_*_stamp`` fields): its outputs are then the node's, bit
for bit, provided the bag holds every input since the node started (the online payload
estimate remembers them all; a given ``payload_kg`` does not). ``tests/bags/test_live.py``
checks both on a live run.

:func:`evaluate_bag` writes the margins and alerts to a new bag (``/tipover/margin``,
``/tipover/alert``) and a CSV, and returns the :class:`~.summary.BagSummary` against the
bag's ground truth (``/base/state``).

This module is about 750 lines, and one: the offline driver's arrival clock, its gap ticks,
its recorded-input replay and the skip accounting all act on the one ``OfflinePredictor``
state that ``evaluate_bag`` reads and writes out; the pieces that do not (parameters file,
the fleet table) live in ``bags.fleet`` and the core's schema. Splitting the recorded-input
replay into a module of its own is the next step if it grows.
"""

from __future__ import annotations

import bisect
import csv
import dataclasses
import logging
import math
from collections import Counter, deque
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from tipover_core import loop, yaml_io
from tipover_core.alerts import AlertLevel
from tipover_core.errors import ModelError, StateError
from tipover_core.monitor import Monitor, MonitorConfig, MonitorOutput
from tipover_core.monitor_config import MONITOR_KEYS
from tipover_core.monitor_params import PARAMETERS
from tipover_core.scenarios import build_machine
from tipover_predictor import messages
from tipover_predictor.bags.errors import BagError
from tipover_predictor.bags.metadata import qos_dict
from tipover_predictor.bags.reader import BagReader
from tipover_predictor.bags.summary import BagSummary, GroundTruth, summarize
from tipover_predictor.bags.topics import (
    ALERT_TOPIC,
    BASE_TOPIC,
    IMU_TOPIC,
    JOINT_TOPIC,
    MARGIN_TOPIC,
    PROJECT_TOPICS,
    VALVE_TOPICS,
)
from tipover_predictor.bags.types import from_ros, project_typestore
from tipover_predictor.bags.writer import BagWriter
from tipover_predictor.pitch_sources import PITCH_SOURCES
from tipover_ros import convert

log = logging.getLogger(__name__)

_NODE_KEYS = tuple(p.key for p in PARAMETERS if p.group == "node")
"""The predictor node's own parameters (``min_subscribers`` and ``wait_s`` only gate its
inputs: nothing to do offline)."""
_NODE_DEFAULTS = {p.key: p.default for p in PARAMETERS if p.group == "node"}
_MARGIN_FIELDS = [
    f
    for f in project_typestore().fielddefs["tipover_msgs_sim/msg/StabilityMargin"][1]
    if f[0] != "header"
]


@dataclass(frozen=True)
class Settings:
    """The predictor's settings, as its ROS parameters give them.

    Attributes:
        monitor: the monitor's configuration.
        machine_yaml: machine YAML path, empty for the bundled machine.
        pitch_source: ``imu``, ``base_state``, or ``auto`` (imu if the bag has it).
        alert_heartbeat_s: alert republish period [s].
    """

    monitor: MonitorConfig = field(default_factory=MonitorConfig)
    machine_yaml: str = _NODE_DEFAULTS["machine_yaml"]
    pitch_source: str = "auto"
    alert_heartbeat_s: float = _NODE_DEFAULTS["alert_heartbeat_s"]

    @classmethod
    def from_params_file(cls, path: str | Path, pitch_source: str | None = None) -> Settings:
        """From a ROS parameter file (``config/predictor.yaml`` format).

        Raises:
            ModelError: unreadable file or invalid values.
        """
        shape = "expected 'tipover_predictor: ros__parameters: {...}' as in config/predictor.yaml"
        try:
            data = yaml_io.safe_load(Path(path).read_text())
        except OSError as err:
            raise ModelError(f"{path}: cannot read it ({err.strerror})") from None
        except yaml.YAMLError as err:
            raise ModelError(f"{path}: not YAML ({yaml_io.describe(err)})") from None
        node = None
        if isinstance(data, dict) and data:
            # the node's section: keyed by its name in any namespace (``/**/tipover_predictor``,
            # ``/loader2/tipover_predictor``), or the file's only section
            named = [v for k, v in data.items() if str(k).rsplit("/", 1)[-1] == "tipover_predictor"]
            node = named[0] if named else (next(iter(data.values())) if len(data) == 1 else None)
        params = node.get("ros__parameters") if isinstance(node, dict) else None
        if not isinstance(params, dict):
            raise ModelError(f"{path}: not a predictor parameter file ({shape})")
        unknown = sorted(set(params) - set(MONITOR_KEYS) - set(_NODE_KEYS))
        if unknown:
            raise ModelError(f"{path}: unknown parameters {unknown} (known: "
                             f"{', '.join(sorted(MONITOR_KEYS + _NODE_KEYS))})")  # fmt: skip
        try:
            monitor = MonitorConfig.from_dict({k: params[k] for k in MONITOR_KEYS if k in params})
            heartbeat = float(params.get("alert_heartbeat_s", _NODE_DEFAULTS["alert_heartbeat_s"]))
        except (ValueError, TypeError) as err:  # ModelError is a ValueError too
            raise ModelError(f"{path}: {err}") from None
        return cls(
            monitor,
            str(params.get("machine_yaml", _NODE_DEFAULTS["machine_yaml"])),
            pitch_source or str(params.get("pitch_source", "auto")),
            heartbeat,
        )

    def as_custom_data(self) -> dict[str, str]:
        """The settings as metadata.yaml ``custom_data`` strings."""
        c = self.monitor
        return {
            "tipover.evaluate": yaml.safe_dump(
                {
                    "horizon_s": c.horizon,
                    "rate_hz": c.rate,
                    "stale_s": c.stale,
                    "deadman_s": c.deadman,
                    "payload_kg": c.payload,
                    "rollout_max_step_s": c.max_step,
                    "rollout_rtol": c.rtol,
                    "thresholds": dataclasses.asdict(c.thresholds),
                    "machine_yaml": self.machine_yaml,
                    "pitch_source": self.pitch_source,
                    "alert_heartbeat_s": self.alert_heartbeat_s,
                },
                sort_keys=False,
            )
        }


INPUT_MODES = ("stamps", "recorded")
"""How cycles choose their inputs (see the module docstring)."""

_STAMP_SLACK_NS = 1_000
"""A recorded input stamp went through float seconds (sub-microsecond rounding at epoch times);
messages are far more than this apart."""

MAX_SKIPPED_SHARE = 0.05
"""Largest share of a needed topic's messages (joint states, pitch) that may be skipped."""
MAX_SKIPPED_STRETCH = 0.10
"""Longest stretch of skipped messages of a needed topic, as a share of the bag's duration."""

RecordedInputs = Mapping[int, tuple[int, int, int, int]]
"""Cycle stamp [ns] -> the newest pitch, boom and stick valve stamps the live node had, and
its first joint state's [ns] (0: none)."""


def recorded_inputs(reader: BagReader) -> dict[int, tuple[int, int, int, int]]:
    """The inputs the live node had at each of its cycles, from the bag's ``/tipover/margin``.

    Raises:
        BagError: the bag has no decodable ``/tipover/margin``.
    """
    topic = reader.topics.get(MARGIN_TOPIC)
    if topic is None or not topic.count or MARGIN_TOPIC in reader.undecodable:
        why = reader.undecodable.get(MARGIN_TOPIC, "none in the bag")
        raise BagError(reader.path, f"inputs=recorded needs the live {MARGIN_TOPIC} ({why})")
    out: dict[int, tuple[int, int, int, int]] = {}
    stale: set[int] = set()  # stamps whose entry is a STALE margin's
    for m in reader.messages([MARGIN_TOPIC]):
        msg = reader.decode(m)
        key = convert.stamp_to_ns(msg.header.stamp)
        is_stale = msg.level == AlertLevel.STALE
        # On simulated time the node's STALE timer can fire at a clock reading equal to a joint
        # state's stamp (a node running behind its inputs): the joint state's cycle, which
        # the replay looks up, keeps the stamp's inputs.
        if key in out and (is_stale or key not in stale):
            continue
        if is_stale:
            stale.add(key)
        else:
            stale.discard(key)
        try:
            out[key] = (
                convert.stamp_to_ns(msg.input_pitch_stamp),
                convert.stamp_to_ns(msg.input_boom_valve_stamp),
                convert.stamp_to_ns(msg.input_stick_valve_stamp),
                convert.stamp_to_ns(msg.input_first_joint_stamp),
            )
        except AttributeError as err:
            raise BagError(
                reader.path,
                f"inputs=recorded: its {MARGIN_TOPIC} comes from an older predictor, without "
                f"the input stamps ({err.name})",
            ) from None
    return out


@dataclass(frozen=True)
class Cycle:
    """One prediction cycle's output, when (``log_ns``) and whether an alert went out with it."""

    log_ns: int
    time: float  # the cycle's time [s]: the joint-state stamp, or the clock for timer cycles
    out: MonitorOutput
    alert: bool


GAP_S = 1.0
"""A jump of the input stamps [s] beyond which the evaluation adds the node's timer ticks.

A live node whose simulator or recorder stalled under load shows sub-second jumps whose STALE
cycles its own timer placed on its clock, which a bag does not record; ticks placed by the log
time there can take a slot a later joint state's cycle needs. Beyond a second every input was
missing (a dropped chunk, a paused recorder) and the STALE cycles are what matters."""


class OfflinePredictor:
    """The predictor node's loop on messages handed to it in order (no ROS, no DDS).

    It drives the same :class:`~tipover_core.loop.PredictorLoop` as the node; what differs is
    the clock: the arrival clock is the log time (:meth:`arrival`), and there is no timer: the
    loop's STALE ticks follow the monitor's own clock
    (:meth:`~tipover_core.loop.PredictorLoop.on_input_clock`), and across a gap in the bag the
    ticks a timer would have given (:meth:`~tipover_core.loop.PredictorLoop.on_clock`).

    Args:
        settings: the predictor's settings (``pitch_source`` must be resolved: imu|base_state).
        batch: cycles planned before their rollouts run in one parallel call; :meth:`feed`
            returns the cycles of the batch before once a batch is full, and :meth:`flush`
            the rest. 1: each cycle at once, like the node.
        recorded: the live node's inputs per cycle (:func:`recorded_inputs`); pitch and
            valve messages are then handed over with :meth:`preload` (all of them, before the
            first :meth:`feed`), and each cycle gets those the node had.
    """

    def __init__(self, settings: Settings, batch: int = 1,
                 recorded: RecordedInputs | None = None) -> None:  # fmt: skip
        """Build the monitor the node would build from ``settings``."""
        if settings.pitch_source not in PITCH_SOURCES:
            raise ModelError(
                f"pitch_source: expected one of {sorted(PITCH_SOURCES)}, "
                f"got {settings.pitch_source!r}"
            )
        self.settings = settings
        self.pitch_topic, _, self._pitch_of = PITCH_SOURCES[settings.pitch_source]
        monitor = Monitor(build_machine(machine_yaml=settings.machine_yaml), settings.monitor)
        self.loop = loop.PredictorLoop(
            monitor,
            settings.alert_heartbeat_s,
            on_reject=self._rejected,
            batch=batch,
            before_cycle=self._before_cycle if recorded is not None else None,
        )
        """The predictor loop, the node's."""
        self.skipped: Counter[str] = Counter()  # topic -> messages rejected
        self.first_reason: dict[str, str] = {}
        self._recorded = recorded
        self._recorded_stamps = sorted(recorded or ())
        self._held: dict[str, deque[tuple[int, int, Any]]] = {t: deque() for t in self.topics[1:]}
        self.incomplete: list[float] = []
        """Stamps [s] of the cycles whose recorded inputs the bag does not hold in full."""
        self.unanswered: list[float] = []
        """Stamps [s] of due cycles inside the node's run that it did not answer."""
        self.replayed = 0
        """Cycles run with the live node's recorded inputs (the others: the bag's view)."""
        firsts = [v[3] for v in (recorded or {}).values() if v[3] > 0]
        self._first_joint_ns = min(firsts, default=0)  # the node's first joint state
        self.joints_missing: float | None = None
        """When the bag starts after the node's first joint state: by how much [s]."""
        self._took_joint = False  # with recorded inputs: a joint state was taken
        self._joint_refused = False  # the loop refused the joint state being fed
        self._period = 1.0 / settings.monitor.rate  # the node's timer period [s]
        self._offset: float | None = None  # stamps' clock minus log time [s]
        self._last_arrival = -math.inf  # arrival clock of the previous message [s]
        self._skip_from: dict[str, int] = {}  # topic -> log time [ns] of a skip run's start
        self.skip_stretch: Counter[str] = Counter()
        """Topic -> longest run of skipped messages, first to next taken [ns] of log time."""

    @property
    def monitor(self) -> Monitor:
        """The monitor the loop drives."""
        return self.loop.monitor

    @property
    def topics(self) -> tuple[str, ...]:
        """The topics it consumes."""
        return (JOINT_TOPIC, self.pitch_topic, *VALVE_TOPICS)

    def arrival(self, log_ns: int, msg: Any) -> float:
        """The arrival clock [s] of a message logged at ``log_ns`` (see the module docstring)."""
        if self._offset is None:
            stamp = getattr(getattr(msg, "header", None), "stamp", None)
            if stamp is None or not (stamp.sec or stamp.nanosec):
                return log_ns * 1e-9
            self._offset = convert.stamp_to_ns(stamp) * 1e-9 - log_ns * 1e-9
        return log_ns * 1e-9 + self._offset

    def _gap_ticks(self, now: float, stamp: float) -> list[loop.Cycle]:
        """The node's timer ticks since the previous message, when it is a period or more ago.

        Within the normal flow of inputs none: the loop's STALE ticks follow its inputs
        (:meth:`~tipover_core.loop.PredictorLoop.on_input_clock`). Only where the stamps
        jump by more than :data:`GAP_S` past the newest accepted (:attr:`Monitor.clock`), and up
        to ``stale_s`` before the message's own ``stamp`` [s]: a recorder that stalled logs a
        burst of messages stamped inside its gap, which the node had in time (a gap in the
        inputs shows in their stamps too), and a joint state logged just after an input
        stamped later must still find its cycle due (a tick at or after its stamp would take
        its slot).
        """
        done: list[loop.Cycle] = []
        t, self._last_arrival = self._last_arrival + self._period, now
        stale = self.settings.monitor.stale
        if not math.isfinite(t) or stamp - self.monitor.clock <= GAP_S:  # no gap in the stamps
            return done
        offset = self._offset or 0.0
        end = min(now, stamp) - stale
        while t < end:
            done += self.loop.on_clock(t, tag=round((t - offset) * 1e9))
            t += self._period
        return done

    def _track_skips(self, topic: str, log_ns: int, skipped: bool) -> None:
        """Note the runs of skipped messages of ``topic`` (a message at ``log_ns`` [ns])."""
        start = self._skip_from.get(topic)
        if skipped and start is None:
            self._skip_from[topic] = log_ns
        elif not skipped and start is not None:
            del self._skip_from[topic]
            self.skip_stretch[topic] = max(self.skip_stretch[topic], log_ns - start)

    def close_skips(self, end_ns: int) -> None:
        """Close the runs of skips still open at the bag's end ``end_ns`` [ns]."""
        for topic in list(self._skip_from):
            self._track_skips(topic, end_ns, False)

    def _reject(self, topic: str, err: StateError) -> None:
        self.skipped[topic] += 1
        self.first_reason.setdefault(topic, str(err))

    def _rejected(self, source: str, err: StateError) -> None:
        """The loop's ``on_reject``: counted per topic."""
        topics = {"joint_state": JOINT_TOPIC, "pitch": self.pitch_topic,
                  "boom": VALVE_TOPICS[0], "stick": VALVE_TOPICS[1]}  # fmt: skip
        self._reject(topics[source], err)
        self._joint_refused = source == "joint_state"

    @staticmethod
    def _cycles(done: list[loop.Cycle]) -> list[Cycle]:
        # cycle_time is wall time, which no run reproduces
        return [Cycle(c.tag, c.time, dataclasses.replace(c.out, cycle_time=0.0), c.alert)
                for c in done]  # fmt: skip

    def flush(self) -> list[Cycle]:
        """Run the rollouts of every planned cycle and return those cycles, in order."""
        return self._cycles(self.loop.flush())

    def preload(self, topic: str, log_ns: int, msg: Any) -> None:
        """Hold a pitch or valve message back for the cycles that had it (``recorded``)."""
        self._held[topic].append((convert.stamp_to_ns(msg.header.stamp), log_ns, msg))

    def _release(self, limits: tuple[int, int, int] | None, log_ns: int, key: int) -> None:
        """Hand over the held messages up to the recorded stamps of cycle ``key`` [ns].

        Without recorded stamps (a joint state the node did not answer: it never had it,
        running behind, or the bag holds no node's margins for it) those logged up to
        ``log_ns``, but none newer than what the node had at its next answered cycle: handing
        those over early would put this run ahead of the node there.
        """
        bound = limits
        if bound is None:
            later = bisect.bisect_right(self._recorded_stamps, key)
            if later < len(self._recorded_stamps):
                bound = self._recorded[self._recorded_stamps[later]]
        for i, topic in enumerate(self.topics[1:]):
            held = self._held[topic]
            while held:
                stamp, logged, msg = held[0]
                if (limits is None and logged > log_ns) or (
                    bound is not None and stamp > bound[i] + _STAMP_SLACK_NS
                ):
                    break
                held.popleft()
                self._take(topic, msg, self.arrival(logged, msg))

    def _complete(self, limits: tuple[int, int, int]) -> bool:
        """Whether the monitor now has the newest inputs the node had.

        That is, none missing from the bag, e.g. by a recorder that discovered a publisher
        later than the node.
        """
        have = (round(t * 1e9) if math.isfinite(t) else 0 for t in self.monitor.input_stamps)
        return all(abs(h - w) <= _STAMP_SLACK_NS for h, w in zip(have, limits[:3], strict=False))

    def _take(self, topic: str, msg: Any, received: float) -> None:
        """Hand a pitch or valve message to the loop, as the node's subscriptions do.

        ``received``: its arrival clock [s].
        """
        if topic == self.pitch_topic:
            try:
                fields = self._pitch_of(msg)
            except StateError as err:  # an IMU without a usable orientation
                self.loop.reject("pitch", err, received)
                return
            self.loop.on_pitch(*fields, received=received)
            return
        # an unset stamp counts from its arrival, as in the node
        stamp = convert.stamp_or_arrival(msg.header.stamp, received)
        self.loop.on_valves(stamp, VALVE_TOPICS.index(topic), float(msg.spool), received=received)

    def feed(self, topic: str, log_ns: int, msg: Any) -> list[Cycle]:
        """Hand over one message; returns the cycles finished by it.

        With ``batch`` 1: those it triggers, 0, 1, or timer cycles (after a gap: many).
        """
        now = self.arrival(log_ns, msg)
        stamp = convert.stamp_to_ns(msg.header.stamp) * 1e-9
        done = self._gap_ticks(now, stamp if stamp else now)
        before = self.skipped[topic]
        done += self._handle(topic, log_ns, msg, now)
        self._track_skips(topic, log_ns, self.skipped[topic] > before)
        return self._cycles(done)

    def _handle(self, topic: str, log_ns: int, msg: Any, now: float) -> list[loop.Cycle]:
        """One message arriving at ``now`` [s]; the cycles finished by it."""
        if topic != JOINT_TOPIC:
            self._take(topic, msg, now)
            return self.loop.on_input_clock(log_ns)
        if self._first_joint_ns and not self._node_had(msg):
            return []
        try:
            fields = convert.joint_state_fields(msg)
        except StateError as err:
            self._reject(topic, err)
            return self.loop.on_input_clock(log_ns)
        self._joint_refused = False
        done = self.loop.on_joint_state(*fields, received=now, tag=log_ns)
        if self._joint_refused:  # the node's timer keeps ticking meanwhile
            done += self.loop.on_input_clock(log_ns)
        return done

    def _before_cycle(self, stamp: float, log_ns: int) -> None:
        """With recorded inputs: hand over the inputs the live node had at this cycle.

        Where it answered this stamp, its view; else the bag's up to here (bounded by the
        node's next view). Keyed like the node's margin header: the joint stamp through float
        seconds (which can move it by a few hundred ns at epoch times).
        """
        assert self._recorded is not None
        key = convert.stamp_to_ns(convert.s_to_stamp(stamp))
        limits = self._recorded.get(key)
        self._release(limits, log_ns, key)
        stamps = self._recorded_stamps
        if limits is None and stamps and stamps[0] < key < stamps[-1]:
            self.unanswered.append(stamp)
        if limits is not None:
            self.replayed += 1
            if not self._complete(limits):
                self.incomplete.append(stamp)

    def _node_had(self, msg: Any) -> bool:
        """With recorded inputs: whether to take this joint state (the node had it).

        That is, not one from before the node's first; notes a bag that starts after the
        node's first.
        """
        stamp = convert.stamp_to_ns(msg.header.stamp)
        if stamp < self._first_joint_ns - _STAMP_SLACK_NS:
            return False
        if not self._took_joint and stamp > self._first_joint_ns + _STAMP_SLACK_NS:
            self.joints_missing = (stamp - self._first_joint_ns) * 1e-9
        self._took_joint = True
        return True


def resolve_pitch_source(reader: BagReader, requested: str) -> str:
    """``imu`` or ``base_state`` for this bag (``auto``: imu if present, else base_state).

    Raises:
        BagError: the requested (or any) pitch topic is missing.
    """
    if requested != "auto":
        topic = PITCH_SOURCES[requested].topic if requested in PITCH_SOURCES else "?"
        if topic not in reader.topics:
            raise BagError(
                reader.path,
                f"pitch_source {requested} needs {topic}, which the bag "
                f"does not have (topics: {', '.join(sorted(reader.topics))})",
            )
        return requested
    for name, (topic, *_) in PITCH_SOURCES.items():
        if topic not in reader.topics:
            continue
        if topic not in reader.undecodable:
            return name
        log.warning("%s: no pitch from %s: %s", reader.path, topic, reader.undecodable[topic])
    raise BagError(
        reader.path, f"has neither {IMU_TOPIC} nor {BASE_TOPIC} to take the base pitch from"
    )


@contextmanager
def _progress(total: int, enabled: bool) -> Iterator[Callable[[int], None]]:
    if not enabled:
        yield lambda n: None
        return
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeRemainingColumn

    columns = ("evaluating", BarColumn(), MofNCompleteColumn(), TimeRemainingColumn())
    with Progress(*columns, console=Console(stderr=True), transient=True) as bar:
        task = bar.add_task("messages", total=total)
        yield lambda n: bar.update(task, advance=n)


@dataclass
class Evaluation:
    """Result of :func:`evaluate_bag`: the summary and each cycle (in order)."""

    summary: BagSummary
    cycles: list[Cycle]
    skipped: Mapping[str, int]
    incomplete: list[float] = field(default_factory=list)
    """``inputs="recorded"``: stamps [s] of the cycles whose inputs the bag lacks in part."""
    joints_missing: float | None = None
    """``inputs="recorded"``: how long [s] before the bag's first joint state the node's was."""
    replayed: int = 0
    """``inputs="recorded"``: cycles that got the live node's inputs."""
    unanswered: list[float] = field(default_factory=list)
    """``inputs="recorded"``: stamps [s] of the cycles due inside the node's run that it did
    not answer: it never had their joint states (it ran behind and its queue dropped them)."""


def _csv_value(v: Any) -> str:
    """A field as CSV text: numbers exactly (repr), stamps as integer nanoseconds."""
    return str(convert.stamp_to_ns(v)) if hasattr(v, "nanosec") else repr(v)


def _write_csv(path: Path, cycles: list[Cycle], margins: list[Any], t0: float) -> None:
    with path.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["t", "stamp", "level_name", "reason", *(name for name, _ in _MARGIN_FIELDS)])
        for c, msg in zip(cycles, margins, strict=True):
            w.writerow(
                [
                    repr(c.time - t0),
                    repr(c.time),
                    c.out.level_name,
                    c.out.reason,
                    *(_csv_value(getattr(msg, name)) for name, _ in _MARGIN_FIELDS),
                ]
            )


def evaluate_bag(
    bag: str | Path,
    *,
    settings: Settings | None = None,
    output: str | Path | None = None,
    csv_path: str | Path | None = None,
    progress: bool = False,
    inputs: str = "stamps",
    batch: int = 64,
    allow_gaps: bool = False,
) -> Evaluation:
    """Re-run the predictor over ``bag``; write margins and alerts to ``output`` and a CSV.

    Args:
        bag: the recorded bag (needs /joint_states and /base/imu or /base/state).
        settings: the predictor's settings (default: the node's defaults).
        output: bag directory to create with /tipover/margin and /tipover/alert, or None.
        csv_path: CSV file of every cycle, or None.
        progress: show a progress bar (stderr).
        inputs: ``stamps`` or ``recorded`` (the live node's view; needs its /tipover/margin).
        batch: cycles whose rollouts run in one parallel call.
        allow_gaps: evaluate even a bag whose needed inputs were skipped in large part
            (see :func:`check_skips`).

    Raises:
        BagError: the bag is unreadable, lacks a needed topic, holds no usable joint state, or
            (unless ``allow_gaps``) had a large part of a needed input skipped.
        ModelError: invalid settings.
    """
    if inputs not in INPUT_MODES:
        raise ModelError(f"inputs: expected one of {INPUT_MODES}, got {inputs!r}")
    settings = settings or Settings()
    with BagReader(bag) as reader:
        joints = reader.topics.get(JOINT_TOPIC)
        if joints is None or not joints.count:
            topics = ", ".join(sorted(reader.topics)) or "none"
            raise BagError(reader.path, f"has no {JOINT_TOPIC} messages (topics: {topics})")
        if JOINT_TOPIC in reader.undecodable:
            raise BagError(
                reader.path, f"cannot decode {JOINT_TOPIC}: {reader.undecodable[JOINT_TOPIC]}"
            )
        settings = dataclasses.replace(
            settings, pitch_source=resolve_pitch_source(reader, settings.pitch_source)
        )
        recorded = recorded_inputs(reader) if inputs == "recorded" else None
        predictor = OfflinePredictor(settings, batch, recorded)
        wanted = sorted(t for t in {*predictor.topics, BASE_TOPIC} if t in reader.topics)
        for topic in wanted:
            if topic in reader.undecodable:
                log.warning("%s: skipping %s: %s", reader.path, topic, reader.undecodable[topic])
        wanted = [t for t in wanted if t not in reader.undecodable]
        # recorded inputs: the pitch and valve messages first, held for the cycles that had them
        held = [t for t in wanted if t in predictor.topics[1:]] if recorded is not None else []
        fed = [t for t in wanted if t not in held or t == BASE_TOPIC]
        truth = GroundTruth()
        cycles: list[Cycle] = []
        undecoded: Counter[str] = Counter()
        span = [math.inf, -math.inf]  # first and last log time fed [ns]
        total = sum(reader.topics[t].count for t in held + fed)
        with _progress(total, progress) as advance:
            for stage, topics in (("held", held), ("fed", fed)):
                for i, m in enumerate(reader.messages(topics) if topics else ()):
                    if i % 500 == 0:
                        advance(500 if i else 0)
                    try:
                        msg = reader.decode(m)
                    except BagError as err:
                        if stage == "held" or m.topic not in held:  # count each message once
                            undecoded[m.topic] += 1
                            predictor.first_reason.setdefault(m.topic, err.cause)
                        continue
                    if stage == "held":
                        predictor.preload(m.topic, m.log_ns, msg)
                        continue
                    span = [min(span[0], m.log_ns), max(span[1], m.log_ns)]
                    if m.topic == BASE_TOPIC:
                        truth.add(msg)
                    if m.topic in predictor.topics and m.topic not in held:
                        cycles.extend(predictor.feed(m.topic, m.log_ns, msg))
            cycles.extend(predictor.flush())
        lost = reader.lost_count  # in the chunks read: every one that holds an input
    predictor.close_skips(int(span[1]) if math.isfinite(span[1]) else 0)
    skipped = predictor.skipped + undecoded
    if predictor.joints_missing is not None:
        log.warning(
            "%s: the node's payload estimate started from joint states %.3f s before the bag's "
            "first: every cycle can differ from the node's", bag, predictor.joints_missing,
        )  # fmt: skip
    for stamps, what in (
        (predictor.incomplete, "had inputs the bag does not hold (a recorder that started or "
         "discovered a publisher later than the node): their outputs, and later ones that "
         "remember them, can differ from the node's"),
        (predictor.unanswered, "went unanswered by the node (it ran behind its inputs and "
         "dropped their joint states): the payload estimate of this run remembers joint "
         "states the node never had, and later cycles can differ"),
    ):  # fmt: skip
        if stamps:
            log.warning("%s: %d cycle(s) between %.3f s and %.3f s %s",
                        bag, len(stamps), stamps[0], stamps[-1], what)  # fmt: skip
    for topic, n in skipped.items():
        log.warning(
            "%s: skipped %d %s message(s): %s", bag, n, topic, predictor.first_reason[topic]
        )
    valid = sum(1 for c in cycles if c.out.level != AlertLevel.STALE)
    if not valid and skipped.get(JOINT_TOPIC):
        raise BagError(bag, f"no usable {JOINT_TOPIC}: {predictor.first_reason[JOINT_TOPIC]}")
    if not allow_gaps:
        counts = {t: reader.topics[t].count for t in (JOINT_TOPIC, predictor.pitch_topic)}
        duration = (span[1] - span[0]) * 1e-9 if math.isfinite(span[0]) else 0.0
        check_skips(bag, counts, skipped, predictor.skip_stretch, duration)
    summary = summarize(
        [c.time for c in cycles], [int(c.out.level) for c in cycles], truth, sum(skipped.values())
    )
    summary = dataclasses.replace(summary, lost=-1 if lost is None else lost)
    # each cycle's margin message, built once for the bag and the CSV
    wanted = output is not None or csv_path is not None
    margins = [messages.stability_margin(c.out, c.time) for c in cycles] if wanted else []
    if output is not None:
        _write_bag(Path(output), cycles, margins, settings)
    if csv_path is not None:
        _write_csv(Path(csv_path), cycles, margins, summary.t0)
    return Evaluation(summary, cycles, dict(skipped), predictor.incomplete,
                      predictor.joints_missing, predictor.replayed,
                      predictor.unanswered)  # fmt: skip


def check_skips(bag: str | Path, counts: Mapping[str, int], skipped: Mapping[str, int],
                stretch: Mapping[str, int], duration: float) -> None:  # fmt: skip
    """Refuse an evaluation that skipped a large part of a needed input.

    Args:
        bag: the bag, for the message.
        counts: needed topic -> its messages in the bag.
        skipped: topic -> messages skipped (invalid or undecodable).
        stretch: topic -> longest run of skipped messages [ns of log time].
        duration: the bag's duration [s] (log time of the messages read).

    Raises:
        BagError: more than :data:`MAX_SKIPPED_SHARE` of a needed topic skipped, or one run of
            skips longer than :data:`MAX_SKIPPED_STRETCH` of ``duration``.
    """
    hint = "; --allow-gaps evaluates it anyway"
    for topic, n in counts.items():
        k = skipped.get(topic, 0)
        if n and k > MAX_SKIPPED_SHARE * n:
            raise BagError(bag, f"skipped {k} of {n} {topic} messages ({k / n:.0%}, more than "
                                f"{MAX_SKIPPED_SHARE:.0%}){hint}")  # fmt: skip
        run = stretch.get(topic, 0) * 1e-9
        if duration > 0 and run > MAX_SKIPPED_STRETCH * duration:
            share = f"{run / duration:.0%} of {duration:.2f} s"
            raise BagError(bag, f"skipped {topic} for {run:.2f} s on end ({share}, more than "
                                f"{MAX_SKIPPED_STRETCH:.0%}){hint}")  # fmt: skip


def _write_bag(path: Path, cycles: list[Cycle], margins: list[Any], settings: Settings) -> None:
    store = project_typestore()
    margin_type = PROJECT_TOPICS[MARGIN_TOPIC][0]
    alert_type = PROJECT_TOPICS[ALERT_TOPIC][0]
    with BagWriter(path, custom_data=settings.as_custom_data()) as w:
        for topic in (MARGIN_TOPIC, ALERT_TOPIC):
            msgtype, profile = PROJECT_TOPICS[topic]
            w.add_topic(topic, msgtype, [qos_dict(profile)])
        for c, margin in zip(cycles, margins, strict=True):
            w.write_message(MARGIN_TOPIC, from_ros(margin, margin_type, store), c.log_ns)
            if c.alert:
                w.write_message(
                    ALERT_TOPIC,
                    from_ros(messages.tipover_alert(c.out, c.time), alert_type, store),
                    c.log_ns,
                )
