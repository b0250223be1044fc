"""``tipover make-bags``: example bags of a scenario run, made offline and deterministically.

What the live loop (simulator, scenario player, predictor, recorder) would record, produced
without DDS at the same rates and in the same message order: the machine is advanced by
``tipover_core.stepper.MachineStepper`` as the simulator node does (states published at
``sensor_rate_hz``, stamped with simulated time from a fixed epoch), the valve commands come
from the scenario script at ``valve_rate_hz`` after ``pre_roll_s`` of rest (as the scenario
player sends them), and the predictor is :class:`~.evaluate.OfflinePredictor` with the
node's default settings (``/tipover/margin`` at 50 Hz, ``/tipover/alert`` on changes and every
second, ``/diagnostics`` at 1 Hz). The messages are built by ``tipover_ros.convert``,
``tipover_sim.messages`` and ``tipover_predictor.messages``, as the nodes build them. Log
times are the stamps plus a few microseconds that keep the live order within one step: joint
states, base state, IMU, hydraulics, then the valve commands and the predictor's outputs.
"""

from __future__ import annotations

import argparse
import math
import shutil
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from tipover_core.scenarios import load_scenario
from tipover_core.stepper import MachineStepper
from tipover_predictor import messages
from tipover_predictor.bags.errors import BagError
from tipover_predictor.bags.evaluate import OfflinePredictor, Settings
from tipover_predictor.bags.metadata import qos_dict
from tipover_predictor.bags.topics import ALERT_TOPIC, MARGIN_TOPIC, PROJECT_TOPICS, VALVE_TOPICS
from tipover_predictor.bags.types import from_ros, project_typestore
from tipover_predictor.bags.writer import BagWriter
from tipover_ros import convert
from tipover_sim import messages as sim_messages

EPOCH_NS = 1_735_689_600 * 1_000_000_000
"""Stamp of simulated time 0: 2025-01-01 00:00:00 UTC (fixed, so bags are reproducible)."""

_US = 1000  # [ns]
_OUTPUT_DELAY_NS = 500 * _US  # the predictor's outputs follow their joint state by this


@dataclass(frozen=True)
class Example:
    """One of the example bags in ``bags/``."""

    name: str
    scenario: str
    contact: Literal["compliant", "rigid"]
    description: str


EXAMPLES = (
    Example(
        "pick_and_place",
        "pick_and_place",
        "compliant",
        "the paper's pick-and-place with the 5 t log, compliant base: tips over the front "
        "edge, rolls back when the stick is folded in",
    ),
    Example(
        "pick_and_place_rigid",
        "pick_and_place",
        "rigid",
        "the same task with rigid ground contact: the rear edge lifts when the static "
        "moment balance is lost",
    ),
    Example(
        "safe_pick_and_place",
        "safe_pick_and_place",
        "compliant",
        "a pick-and-place that stays stable (compliant base)",
    ),
)
"""The example bags."""


def make_bag(
    path: str | Path,
    scenario: str = "pick_and_place",
    contact: Literal["compliant", "rigid"] = "compliant",
    *,
    sensor_rate_hz: float = 100.0,
    valve_rate_hz: float = 50.0,
    pre_roll_s: float = 1.0,
    duration_s: float | None = None,
    settings: Settings | None = None,
) -> Path:
    """Write the bag of one scenario run.

    Args:
        path: bag directory to create.
        scenario: bundled scenario name or YAML path.
        contact: ground contact of the simulated machine.
        sensor_rate_hz: rate of joint states, base state, IMU and hydraulics [Hz].
        valve_rate_hz: rate of the valve commands [Hz].
        pre_roll_s: rest before the script starts [s].
        duration_s: length of the bag [s]; default pre-roll plus the scenario's duration.
        settings: the predictor's settings (default: the node's, pitch from the IMU).

    Raises:
        BagError: the bag exists or cannot be written.
        ModelError: unknown scenario or invalid settings.
    """
    sc = load_scenario(scenario)
    model = sc.model()
    stepper = MachineStepper(model, sc.q4, sc.q5, contact=contact)
    settings = settings or Settings(pitch_source="imu")
    predictor = OfflinePredictor(settings)
    store = project_typestore()
    end = pre_roll_s + sc.duration if duration_s is None else duration_s
    steps = math.floor(end * sensor_rate_hz + 1e-9)
    valve_every = max(1, round(sensor_rate_hz / valve_rate_hz))
    custom = {
        "tipover.make_bags": f"scenario={sc.name} contact={contact} "
        f"sensor_rate_hz={sensor_rate_hz} valve_rate_hz={valve_rate_hz} "
        f"pre_roll_s={pre_roll_s}"
    }
    with BagWriter(path, custom_data=custom) as bag:
        for topic in (
            "/joint_states",
            "/base/state",
            "/base/imu",
            "/hydraulics/state",
            *VALVE_TOPICS,
            MARGIN_TOPIC,
            ALERT_TOPIC,
            "/diagnostics",
        ):
            msgtype, profile = PROJECT_TOPICS[topic]
            bag.add_topic(topic, msgtype, [qos_dict(profile)])

        def put(topic: str, msg: Any, log_ns: int) -> list:
            bag.write_message(topic, from_ros(msg, PROJECT_TOPICS[topic][0], store), log_ns)
            if topic in predictor.topics:
                return predictor.feed(topic, log_ns, msg)
            return []

        next_diag = 0.0
        for k in range(steps + 1):
            if k:
                stepper.advance(1.0 / sensor_rate_hz)
            snap = stepper.snapshot()
            t = snap.t
            ns = EPOCH_NS + round(t * 1e9)
            stamp = ns * 1e-9
            cycles = put("/joint_states", convert.joint_state(snap, stamp), ns)
            put("/base/state", sim_messages.base_state(snap, stamp, model), ns + _US)
            cycles += put("/base/imu", convert.imu(snap, stamp, model.params.gravity), ns + 2 * _US)
            put("/hydraulics/state", sim_messages.hydraulic_state(snap, stamp), ns + 3 * _US)
            if k % valve_every == 0 and t >= pre_roll_s:
                u = sc.valves_at(t - pre_roll_s) if t - pre_roll_s <= sc.duration else (0.0, 0.0)
                for i, (topic, spool) in enumerate(zip(VALVE_TOPICS, u, strict=True)):
                    cycles += put(
                        topic, sim_messages.valve_command(spool, stamp), ns + (4 + i) * _US
                    )
                stepper.set_valves(u)
            for c in cycles:
                out_ns = c.log_ns + _OUTPUT_DELAY_NS
                put(MARGIN_TOPIC, messages.stability_margin(c.out, c.time), out_ns)
                if c.alert:
                    put(ALERT_TOPIC, messages.tipover_alert(c.out, c.time), out_ns + 1)
                if c.time >= next_diag:
                    next_diag = c.time + 1.0
                    put(
                        "/diagnostics",
                        messages.diagnostics(c.out, c.time, "tipover_predictor", "log_loader"),
                        out_ns + 2,
                    )
    return Path(path)


def main(argv: list[str] | None = None) -> int:
    """``tipover make-bags [OUTDIR] [--only NAME ...]``: write the example bags."""
    parser = argparse.ArgumentParser(prog="tipover make-bags", description=__doc__.split("\n\n")[0])
    add_arguments(parser)
    return run(parser.parse_args(argv))


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The ``tipover make-bags`` options."""
    names = [e.name for e in EXAMPLES]
    parser.add_argument("outdir", nargs="?", default="bags", help="directory (default: bags)")
    parser.add_argument(
        "--only",
        nargs="+",
        choices=names,
        metavar="NAME",
        help=f"make only these ({', '.join(names)})",
    )
    parser.add_argument("--force", action="store_true", help="replace existing bags of these names")


def run(args: argparse.Namespace) -> int:
    """Make the example bags; 1 if one exists already or cannot be written."""
    for e in EXAMPLES:
        if args.only and e.name not in args.only:
            continue
        path = Path(args.outdir) / e.name
        if args.force and (path / "metadata.yaml").is_file():
            shutil.rmtree(path)  # only what is a bag: a stray directory stays and is refused
        try:
            path = make_bag(path, e.scenario, e.contact)
        except BagError as err:
            print(f"tipover make-bags: {err}", file=sys.stderr)
            return 1
        print(f"{path}: {e.description}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
