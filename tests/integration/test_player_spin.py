"""The scenario player's spin loop holds no per-wake-up state (issue #17, item 9).

rclpy's ``spin_until_future_complete`` adds a done-callback to the future on every wake-up;
with ``loop`` the player's ``finished`` future never completes, so the callbacks piled up
(~0.8 MB/min). The RSS bound over a whole run is in ``test_soak.py``.
"""

from __future__ import annotations

import threading
import time

import pytest

pytestmark = pytest.mark.ros


def test_looping_player_adds_no_callbacks_to_its_future(ros_context):
    from rclpy.executors import ExternalShutdownException
    from rclpy.parameter import Parameter

    from tipover_sim.scenario_player import ScenarioPlayer, spin_until_finished

    rate_hz = 200.0
    node = ScenarioPlayer(
        context=ros_context,
        parameter_overrides=[Parameter("loop", value=True), Parameter("rate_hz", value=rate_hz)],
    )
    errors: list[BaseException] = []

    def spin() -> None:
        try:
            spin_until_finished(node)
        except ExternalShutdownException:
            pass
        except BaseException as err:  # reported by the assertion below
            errors.append(err)

    thread = threading.Thread(target=spin)
    thread.start()
    time.sleep(1.0)  # ~200 timer wake-ups
    callbacks = len(node.finished._callbacks)
    ros_context.try_shutdown()
    thread.join(timeout=10.0)
    node.destroy_node()
    print(f"done-callbacks on the player's future after ~{rate_hz:.0f} wake-ups: {callbacks}")
    assert not errors and not thread.is_alive()
    assert callbacks == 0
