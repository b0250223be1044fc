"""Node processes for the DDS tests (bag and integration suites).

Every node runs as its own process (``python -m <module> [args] --ros-args -p name:=value``) on
this test run's domain (see ``tests/conftest.py``), with the source tree first on its
PYTHONPATH so that it runs the code under test; its output goes to ``<log_dir>/<name>.log``.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]
# every Python package of the workspace, as pytest's own pythonpath (pyproject.toml) has them
SOURCES = [
    REPO / "ros2_ws/src" / pkg
    for pkg in ("tipover_core", "tipover_ros", "tipover_msgs_sim", "tipover_predictor")
]
STOP_GRACE_S = 5.0


class Processes:
    """Starts node processes; stops the ones still alive when the test ends."""

    def __init__(self, log_dir: Path) -> None:
        self.log_dir = log_dir
        self.procs: dict[str, subprocess.Popen] = {}
        self.env = dict(os.environ)
        self.env["PYTHONPATH"] = os.pathsep.join(
            [*map(str, SOURCES), self.env.get("PYTHONPATH", "")]
        )

    def start(self, name: str, module: str, *args: str, **params: Any) -> subprocess.Popen:
        """``python -m module args... [--ros-args -p k:=v ...]`` as process ``name``."""
        argv = [sys.executable, "-m", module, *args]
        if params:
            argv.append("--ros-args")
            for k, v in params.items():  # bools lower-case, floats with a dot
                argv += ["-p", f"{k}:={str(v).lower() if isinstance(v, bool) else v}"]
        with (self.log_dir / f"{name}.log").open("w") as log:
            proc = subprocess.Popen(argv, env=self.env, stdout=log, stderr=subprocess.STDOUT)
        self.procs[name] = proc
        return proc

    def log(self, name: str) -> str:
        """Output of process ``name`` so far."""
        return (self.log_dir / f"{name}.log").read_text()

    def logs(self) -> str:
        """Every process's output (tail), for assertion messages."""
        return "\n".join(f"--- {n}:\n{self.log(n)[-3000:]}" for n in self.procs)

    def stop_all(self) -> None:
        """SIGINT every live process, then SIGKILL those left after the grace period."""
        for p in self.procs.values():
            if p.poll() is None:
                p.send_signal(signal.SIGINT)
        deadline = time.monotonic() + STOP_GRACE_S
        for p in self.procs.values():
            try:
                p.wait(timeout=max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
