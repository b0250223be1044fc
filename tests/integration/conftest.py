"""Fixtures of the DDS integration tests.

Nodes in subprocesses (``tests/node_processes.py``; processes still alive at the end of a test
get SIGINT, then SIGKILL after a grace period) and a probe node in the test.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest
from node_processes import Processes


@pytest.fixture
def launch(tmp_path: Path) -> Iterator[Processes]:
    """Start nodes as processes (``launch.start``); all are stopped after the test."""
    launcher = Processes(tmp_path)
    try:
        yield launcher
    finally:
        launcher.stop_all()


class Probe:
    """A node inside the test that records topics; spun by the test itself."""

    def __init__(self, context: Any) -> None:
        import rclpy
        from rclpy.executors import SingleThreadedExecutor

        self.node = rclpy.create_node("tipover_test_probe", context=context)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)

    def record(self, msg_type: type, topic: str, qos: Any) -> list[tuple[float, Any]]:
        """Subscribe; the returned list fills with ``(monotonic receive time [s], message)``."""
        received: list[tuple[float, Any]] = []
        self.node.create_subscription(
            msg_type, topic, lambda m: received.append((time.monotonic(), m)), qos
        )
        return received

    def spin_until(self, done: Callable[[], bool], timeout: float) -> bool:
        """Spin until ``done()`` (True) or ``timeout`` wall seconds pass (False)."""
        deadline = time.monotonic() + timeout
        while not done():
            if time.monotonic() > deadline:
                return False
            self.executor.spin_once(timeout_sec=0.01)
        return True

    def spin_for(self, seconds: float) -> None:
        """Spin for ``seconds`` wall seconds."""
        self.spin_until(lambda: False, seconds)

    def now(self) -> float:
        """The probe's ROS time (system clock) [s]."""
        return self.node.get_clock().now().nanoseconds * 1e-9

    def close(self) -> None:
        """Destroy the node and the executor."""
        self.executor.shutdown()
        self.node.destroy_node()


@pytest.fixture
def probe(ros_context: Any) -> Iterator[Probe]:
    """A recording node on this run's domain (fresh rclpy context per test)."""
    p = Probe(ros_context)
    try:
        yield p
    finally:
        p.close()
