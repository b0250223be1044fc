"""``tipover run``: the whole loop from one command.

It runs the simulator, predictor and scenario player, with ``--state-publisher`` the state
publisher (robot_description, /tf and the ``tipover/markers`` for RViz or Foxglove; off by
default: its 100 Hz /tf costs about a sixth of a core, which on a 2-core machine puts the
predictor behind its inputs) and, with ``--record BAG``, the recorder.

The nodes run as separate processes on one DDS domain (``--domain-id``; by default the exported
``ROS_DOMAIN_ID``, else this launcher's own, derived from its pid so that two runs on a machine
do not cross-talk) with discovery kept on this machine unless ``ROS_AUTOMATIC_DISCOVERY_RANGE``
says otherwise. The scenario player starts once the predictor gives valid margins, and plays
once simulator and predictor subscribe to its valve topics, so the script is not played into a
void (the launch file ``tipover_launch.py`` holds the player the same way and also ends with
it). While it runs the launcher prints one line per alert-level change and a status line every
``--status-period`` seconds. It stops every node (SIGINT, then SIGKILL after a grace period)
when the scenario ends (unless ``--keep-alive``), on Ctrl-C or SIGTERM, or when a node dies;
the exit code is 1 if a node crashed or had to be killed, else 0. With ``--namespace /loader2``
every node runs in that namespace (``--ros-args -r __ns:=/loader2``), so its topics are
``/loader2/joint_states``, ``/loader2/tipover/margin``, …: several machines can share a domain.
"""

from __future__ import annotations

import argparse
import ctypes
import math
import os
import signal
import subprocess
import sys
import threading
import time

import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import QoSProfile
from rclpy.signals import SignalHandlerOptions

from tipover_msgs_sim.msg import StabilityMargin, TipoverAlert
from tipover_predictor.arg_types import namespace, positive_float
from tipover_ros import convert, qos

_LEVEL_NAMES = ("OK", "CAUTION", "WARNING", "DANGER", "STALE")
_READY_TIMEOUT_S = 60.0  # wall time allowed for simulator and predictor to give valid margins
_STOP_GRACE_S = 5.0  # wall time a node gets to exit after SIGINT before it is killed
_PR_SET_PDEATHSIG = 1


def _domain_id(text: str) -> int:
    """A ROS domain id in 0..101, the range ROS 2 gives for Linux without port clashes."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if not 0 <= value <= 101:
        raise argparse.ArgumentTypeError(f"{value} is outside 0..101")
    return value


def _new_bag(text: str) -> str:
    """A bag directory that does not exist yet (checked before any node starts)."""
    if os.path.exists(text):
        raise argparse.ArgumentTypeError(f"{text} exists already; choose a new bag name")
    return text


def _default_domain() -> int:
    env = os.environ.get("ROS_DOMAIN_ID", "")
    return int(env) if env.isdigit() and int(env) <= 101 else 1 + os.getpid() % 101


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The ``tipover run`` options."""
    parser.add_argument(
        "--scenario",
        default="pick_and_place",
        help="bundled scenario name or YAML path (default: %(default)s)",
    )
    parser.add_argument("--machine-yaml", default="", help="machine YAML (default: bundled)")
    parser.add_argument(
        "--domain-id",
        type=_domain_id,
        default=_default_domain(),
        help="ROS_DOMAIN_ID of the run, 0..101 (default: the exported ROS_DOMAIN_ID, else one "
        "from the pid)",
    )
    parser.add_argument(
        "--namespace",
        type=namespace,
        default="/",
        help="ROS namespace of every node and topic but /clock and /diagnostics, e.g. /loader2 "
        "(default: %(default)s)",
    )
    parser.add_argument(
        "--time-scale",
        type=float,
        default=1.0,
        help="simulated seconds per wall second; other than 1 runs on /clock",
    )
    parser.add_argument("--loop", action="store_true", help="repeat the scenario until Ctrl-C")
    parser.add_argument(
        "--keep-alive",
        action="store_true",
        help="keep simulator and predictor running after the scenario ends, until Ctrl-C",
    )
    parser.add_argument(
        "--contact",
        choices=("compliant", "rigid"),
        default="compliant",
        help="ground contact of the simulated machine (default: %(default)s)",
    )
    parser.add_argument(
        "--record",
        metavar="BAG",
        type=_new_bag,
        default="",
        help="also record every project topic into this new bag directory",
    )
    parser.add_argument(
        "--state-publisher",
        action="store_true",
        help="also run the state publisher (robot_description, /tf, tipover/markers)",
    )
    parser.add_argument(
        "--status-period",
        type=positive_float,
        default=1.0,
        help="seconds between status lines (default: %(default)s)",
    )


def _node_argv(module: str, params: dict[str, object], ns: str = "/") -> list[str]:
    argv = [sys.executable, "-m", module, "--ros-args", "--log-level", "warn"]
    if ns != "/":
        argv += ["-r", f"__ns:={ns}"]
    for name, value in params.items():
        text = str(value).lower() if isinstance(value, bool) else str(value)
        argv += ["-p", f"{name}:={text}"]
    return argv


def _die_with_launcher() -> None:
    """In the child before exec: get SIGTERM if the launcher dies (Linux), so none is orphaned."""
    ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGTERM)


def _start(argv: list[str], env: dict[str, str]) -> subprocess.Popen:
    # A session of its own: a terminal's Ctrl-C reaches the launcher only, which stops the
    # nodes in order instead of all at once.
    return subprocess.Popen(argv, env=env, start_new_session=True, preexec_fn=_die_with_launcher)


def _stop(children: dict[str, subprocess.Popen]) -> list[str]:
    """Stop every child (SIGINT, SIGKILL after the grace period); return the problems."""
    problems = []
    for proc in children.values():
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
    deadline = time.monotonic() + _STOP_GRACE_S
    for name, proc in children.items():
        try:
            code = proc.wait(timeout=max(0.0, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
            problems.append(f"{name} did not stop within {_STOP_GRACE_S} s and was killed")
            continue
        if code != 0:
            problems.append(f"{name} exited with code {code}")
    return problems


def _fmt_s(t: float) -> str:
    return "never" if math.isinf(t) else f"{t:.2f} s"


class StreamPrinter(Node):
    """Prints alert changes as they come and a status line periodically (stdout)."""

    def __init__(self, status_period: float, namespace: str = "/") -> None:
        """Subscribe in ``namespace``; print a status line every ``status_period`` wall s."""
        super().__init__("tipover_run", namespace=namespace, start_parameter_services=False)
        alert_qos = QoSProfile(
            depth=10, reliability=qos.ALERT.reliability, durability=qos.ALERT.durability
        )
        self.create_subscription(TipoverAlert, "tipover/alert", self._on_alert, alert_qos)
        self.create_subscription(StabilityMargin, "tipover/margin", self._on_margin, qos.MARGIN_ANY)
        self.create_timer(
            status_period, self._on_status, clock=Clock(clock_type=ClockType.STEADY_TIME)
        )
        self.ready = False  # a valid (non-STALE) margin has arrived
        self._t0: float | None = None
        self._level: int | None = None
        self._margin: StabilityMargin | None = None
        self._told_waiting = False

    def _t(self, msg: StabilityMargin | TipoverAlert) -> float:
        t = convert.stamp_to_s(msg.header.stamp)
        self._t0 = t if self._t0 is None else self._t0
        return t - self._t0

    def _on_alert(self, msg: TipoverAlert) -> None:
        if msg.level != self._level:
            print(f"{self._t(msg):8.2f} s  {msg.level_name:8s} {msg.reason}", flush=True)
            self._level = msg.level

    def _on_margin(self, msg: StabilityMargin) -> None:
        self._margin = msg
        self.ready = self.ready or msg.level != StabilityMargin.LEVEL_STALE

    def _on_status(self) -> None:
        m = self._margin
        if m is None:
            if not self._told_waiting:  # once: the status lines resume with its first margin
                print("         waiting for the predictor (a first start compiles its kernels, "
                      "about 15 s)", flush=True)  # fmt: skip
                self._told_waiting = True
            return
        if m.level == StabilityMargin.LEVEL_STALE:
            print("         no valid prediction (STALE)", flush=True)
            return
        print(
            f"{self._t(m):8.2f} s  {_LEVEL_NAMES[m.level]:8s} "
            f"margin front {m.moment_margin_front_fraction:6.1%} "
            f"rear {m.moment_margin_rear_fraction:6.1%} | "
            f"predicted min {m.predicted_min_margin:6.1%}, "
            f"lift-off {_fmt_s(m.time_to_liftoff)}, no return {_fmt_s(m.time_to_no_return)} | "
            f"pitch {math.degrees(m.pitch):+5.2f} deg | cycle {m.cycle_time * 1e3:4.1f} ms",
            flush=True,
        )


def run(args: argparse.Namespace) -> int:
    """Run the loop until the scenario ends, Ctrl-C, SIGTERM or a node's death."""
    os.environ["ROS_DOMAIN_ID"] = str(args.domain_id)
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    env = dict(os.environ)
    machine = {"machine_yaml": args.machine_yaml} if args.machine_yaml else {}
    sim_time = args.time_scale != 1.0
    clock = {"use_sim_time": True} if sim_time else {}
    # The machine's states and the script start once everyone who must hear them does: the
    # predictor (and the simulator, for the valves) and, with --record, the recorder; the bag
    # then holds every input the predictor used (``tipover evaluate --inputs recorded``).
    recorder = 1 if args.record else 0
    simulator = {"scenario": args.scenario, "contact": args.contact, **machine,
                 "min_subscribers": 1 + recorder}  # fmt: skip
    # with --record the predictor takes inputs once the recorder (and this launcher's status
    # line) hear its answers, so that the bag holds them from the first
    # its own simulator publishes reliably: reliable inputs lose no sample to a busy predictor,
    # so a recorded run replays bit for bit
    predictor = {"min_subscribers": 2 if recorder else 0, "sensor_reliability": "reliable"}
    if sim_time:
        simulator.update(publish_clock=True, time_scale=float(args.time_scale))
    player = {"scenario": args.scenario, "loop": args.loop, **clock,
              "min_subscribers": 2 + recorder}  # fmt: skip
    ns = args.namespace
    player_argv = _node_argv("tipover_sim.scenario_player", player, ns)
    children = {}
    if args.record:
        recorder_params = {"output": args.record, **clock}
        children["recorder"] = _start(
            _node_argv("tipover_predictor.bags.recorder_node", recorder_params, ns), env
        )
    children |= {
        "simulator": _start(_node_argv("tipover_sim.simulator_node", simulator, ns), env),
        "predictor": _start(
            _node_argv("tipover_predictor.predictor_node", {**machine, **clock, **predictor}, ns),
            env,
        ),
    }
    if args.state_publisher:
        describe = {"scenario": args.scenario, **machine, **clock}
        children["state_publisher"] = _start(
            _node_argv("tipover_sim.state_publisher", describe, ns), env
        )
    print(
        f"tipover run: {args.scenario} on ROS_DOMAIN_ID={args.domain_id} "
        f"(watch it: ROS_DOMAIN_ID={args.domain_id} tipover echo {ns.rstrip('/')}/tipover/alert)",
        flush=True,
    )

    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    rclpy.init(domain_id=args.domain_id, signal_handler_options=SignalHandlerOptions.NO)
    printer = StreamPrinter(args.status_period, ns)
    problems: list[str] = []
    started = time.monotonic()
    finished = False  # the player has played the scenario to its end
    try:
        while not stop.is_set():
            rclpy.spin_once(printer, timeout_sec=0.05)
            if "player" not in children:
                if printer.ready:
                    children["player"] = _start(player_argv, env)
                elif time.monotonic() - started > _READY_TIMEOUT_S:
                    problems.append(f"no valid margin within {_READY_TIMEOUT_S:.0f} s")
                    break
            for name, proc in children.items():
                code = proc.poll()
                if code == 0 and name == "player":
                    if not finished:
                        print(f"tipover run: {args.scenario} finished", flush=True)
                        finished = True
                    if not args.keep_alive:
                        stop.set()
                elif code is not None:
                    problems.append(f"{name} exited with code {code}")
                    stop.set()
    finally:
        # the recorder last, so that it keeps what the others sent until they stopped
        recorder = children.pop("recorder", None)
        problems += _stop({n: p for n, p in children.items() if p.returncode is None})
        if recorder is not None:
            problems += _stop({"recorder": recorder} if recorder.returncode is None else {})
            if not problems:
                print(f"tipover run: recorded {args.record}", flush=True)
        printer.destroy_node()
        rclpy.try_shutdown()
    for problem in problems:
        print(f"tipover run: {problem}", file=sys.stderr)
    return 1 if problems else 0
