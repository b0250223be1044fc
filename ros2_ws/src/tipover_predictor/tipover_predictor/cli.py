"""The ``tipover`` command: run the loop, echo a topic, or start one node.

::

    tipover run [--scenario NAME] [--time-scale X] ...   simulator + predictor + scenario player
    tipover echo TOPIC [--once | --count N]             print a topic as YAML
    tipover watch [--fail-on LEVEL] [--duration S]       the predictor's level, STALE if it dies
    tipover sim [--ros-args ...]                         the simulator node alone
    tipover predict [--ros-args ...]                     the predictor node alone
    tipover play-scenario [--ros-args ...]               the scenario player alone
    tipover view [--port N] [--namespace NS] ...         operator view in a browser (HTTP)
    tipover simulate [SCENARIO] [--plot PNG]             a scenario offline, no DDS
    tipover describe [--scenario NAME] [--machine YAML]  the machine's URDF on stdout
    tipover quality [--quick]                            prediction-quality benchmark
    tipover report / sweep                               paper report, parameter studies
    tipover record / play / evaluate / recover / info    rosbag2 (MCAP) tools

Also ``python -m tipover_predictor ...``.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from tipover_predictor.arg_types import namespace, positive_int

# Node commands hand the rest of the command line to the node (``--ros-args -p name:=value``),
# so they bypass argparse, which cannot pass ``--ros-args`` through a sub-command.
_NODES = {
    "sim": ("tipover_sim.simulator_node", "the simulator node"),
    "predict": ("tipover_predictor.predictor_node", "the predictor node"),
    "play-scenario": ("tipover_sim.scenario_player", "the scenario player node"),
}


def _parser() -> argparse.ArgumentParser:
    from tipover_predictor import launcher

    parser = argparse.ArgumentParser(
        prog="tipover", description=__doc__.split("\n\n")[0].replace("``", "")
    )
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    launcher.add_arguments(commands.add_parser("run", help="the full loop on a scenario"))
    echo = commands.add_parser("echo", help="print a topic's messages as YAML")
    echo.add_argument("topic", help="topic name, e.g. /tipover/margin")
    echo.add_argument(
        "--namespace",
        type=namespace,
        default="/",
        help="namespace of a relative topic name, e.g. /loader2 (default: %(default)s)",
    )
    count = echo.add_mutually_exclusive_group()
    count.add_argument(
        "--once", action="store_const", const=1, dest="count", help="print one message and exit"
    )
    count.add_argument("--count", type=positive_int, help="print N messages and exit")
    for name, (_, text) in _NODES.items():
        commands.add_parser(name, help=f"{text} (arguments go to the node: --ros-args ...)")
    # offline tools: each registers its parser and a ``func`` that runs it
    from tipover_predictor.bags.cli import add_bag_commands
    from tipover_predictor.offline import add_offline_commands
    from tipover_predictor.quality import add_quality_command
    from tipover_predictor.studies import add_study_commands
    from tipover_predictor.view import add_view_command
    from tipover_predictor.watch_cli import add_watch_command

    describe = commands.add_parser("describe", help="print the machine's URDF")
    describe.add_argument("--scenario", help="bundled scenario name or YAML path (its machine)")
    describe.add_argument("--machine", metavar="YAML", help="machine YAML (default: bundled)")
    describe.add_argument("--payload-kg", type=float, help="payload mass [kg]")
    describe.set_defaults(func=_describe)
    add_bag_commands(commands)
    add_offline_commands(commands)
    add_quality_command(commands)
    add_study_commands(commands)
    add_view_command(commands)
    add_watch_command(commands)
    return parser


def _describe(args: argparse.Namespace) -> int:
    """Print the URDF of a scenario's or a machine file's machine (``tipover describe``)."""
    from tipover_core.description import urdf
    from tipover_core.scenarios import build_machine

    overrides = {} if args.payload_kg is None else {"payload_mass": args.payload_kg}
    model = build_machine(args.scenario or None, args.machine or None, **overrides)
    sys.stdout.write(urdf(model))
    return 0


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``tipover``; returns the exit code."""
    argv = sys.argv[1:] if argv is None else argv
    if argv and argv[0] in _NODES:
        module = importlib.import_module(_NODES[argv[0]][0])
        return module.main([f"tipover {argv[0]}", *argv[1:]])
    args = _parser().parse_args(argv)
    if hasattr(args, "func"):
        from tipover_core.errors import TipoverError

        try:
            return int(args.func(args))
        except (TipoverError, OSError) as err:  # a bad scenario, file or path: one line
            print(f"tipover {args.command}: {err}", file=sys.stderr)
            return 1
    if args.command == "run":
        from tipover_predictor import launcher

        return launcher.run(args)
    from tipover_predictor import echo

    return echo.echo(args.topic, args.count, args.namespace)
