"""What the tipover nodes share: vetted read-only parameters, valve subscriptions, ``main``.

The nodes read their parameters once, at start (the model is built from them), so every
parameter is declared read-only; an on-set callback registered before the declarations vets
the values given on the command line or in a params file and names the rule a bad one breaks.
"""

from __future__ import annotations

import math
import signal
import sys
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any, TypeVar

import rclpy
from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.parameter import Parameter

from tipover_core.errors import TipoverError
from tipover_core.frames import FUNCTION_NAMES
from tipover_ros import qos

T = TypeVar("T")


POSITIVE = (lambda v: math.isfinite(v) and v > 0.0, "a finite number > 0")
"""Rule: a finite number > 0."""

Rule = tuple[Callable[[Any], bool], str]
"""A predicate on a parameter value and what it requires, in words."""


def declare(node: Node, name: str, default: T, description: str) -> T:
    """Declare a read-only parameter and return its value (the override, if one was given)."""
    descriptor = ParameterDescriptor(description=description, read_only=True)
    return node.declare_parameter(name, default, descriptor).value


def subscribe_valves(node: Node, msg_type: type, on_valve: Callable[[int, Any], None]) -> None:
    """Subscribe ``on_valve(function, msg)`` to ``valves/boom`` (0) and ``valves/stick`` (1).

    ``msg_type`` is ``tipover_msgs_sim.msg.ValveCommand`` (passed in: this package sits below
    the one that defines it).
    """
    for i, function in enumerate(FUNCTION_NAMES):
        node.create_subscription(
            msg_type, f"valves/{function}", lambda msg, i=i: on_valve(i, msg), qos.VALVE
        )


def require(rules: Mapping[str, Rule]) -> Callable[[list[Parameter]], SetParametersResult]:
    """An on-set-parameters callback rejecting the values that break their rule.

    Register it before declaring, so it vets the initial values too.
    """

    def check(parameters: list[Parameter]) -> SetParametersResult:
        for p in parameters:
            if p.name in rules:
                ok, needs = rules[p.name]
                if not ok(p.value):
                    return SetParametersResult(
                        successful=False, reason=f"{p.name}={p.value!r}: expected {needs}"
                    )
        return SetParametersResult(successful=True)

    return check


def _print_help(factory: Callable[[], Node], params: tuple[str, str] | None) -> None:
    """The node module's docstring and, if it has one, its parameter file with the defaults."""
    print((sys.modules[factory.__module__].__doc__ or "").strip())
    print("\nParameters: --ros-args -p NAME:=VALUE ... or --ros-args --params-file FILE.")
    if params is None:
        return
    from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

    try:
        path = Path(get_package_share_directory(params[0])) / "config" / params[1]
        text = path.read_text()
    except (PackageNotFoundError, OSError):
        return
    print(f"Their defaults ({path}):\n\n{text}", end="")


def run_node(
    factory: Callable[[], Node],
    args: list[str] | None,
    spin: Callable[[Node], None] = rclpy.spin,
    params: tuple[str, str] | None = None,
) -> int:
    """Initialise rclpy, build the node, spin it, and tear everything down: a node's ``main``.

    Ctrl-C and external shutdown are a clean exit (0), also when they interrupt the start-up
    and when a second Ctrl-C follows the first (a terminal and ``ros2 launch`` each send one);
    bad parameters are logged as fatal and give 1. ``-h`` or ``--help`` before any
    ``--ros-args`` prints the node's description and parameters instead (0).

    Args:
        factory: builds the node (its class).
        args: command line for rclpy (``None``: ``sys.argv``), program name first.
        spin: how to spin the node (default: until shutdown).
        params: ``(package, file)`` of the node's parameter file in the package's
            ``config/``, for the help.
    """
    argv = sys.argv if args is None else args
    own = argv[1 : argv.index("--ros-args")] if "--ros-args" in argv else argv[1:]
    if "-h" in own or "--help" in own:
        _print_help(factory, params)
        return 0
    try:
        return _run(factory, args, spin)
    except KeyboardInterrupt:
        # a Ctrl-C that reached the teardown anyway (rclpy's shutdown restores Python's handler)
        return 0
    finally:
        signal.signal(signal.SIGINT, signal.SIG_IGN)  # nor the interpreter's exit


def _run(factory: Callable[[], Node], args: list[str] | None, spin: Callable[[Node], None]) -> int:
    """:func:`run_node` after the help: init, build, spin, tear down."""
    rclpy.init(args=args)
    node = None
    try:
        node = factory()
        spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (TipoverError, ParameterException) as err:
        # named after the node's module: under tipover run it says which node failed
        rclpy.logging.get_logger(factory.__module__.rsplit(".", 1)[-1]).fatal(str(err))
        return 1
    except Exception:
        # Ctrl-C during start-up shuts the context down under the constructor, whose next
        # rcl call then fails: that is a shutdown, not a crash.
        if rclpy.ok():
            raise
    finally:
        # Ctrl-C in a terminal reaches every process of its group, and ``ros2 launch`` sends
        # its own SIGINT as well: the second must not interrupt the teardown of the first.
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0
