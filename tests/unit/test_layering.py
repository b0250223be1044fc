"""The layering rule: tipover_core is ROS-free.

Every module of tipover_core is imported in a fresh interpreter (so no other test's imports
interfere) from the source tree, and none of them may pull in rclpy or any generated ROS
message package.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

SRC = Path(__file__).resolve().parents[2] / "ros2_ws" / "src" / "tipover_core"

# Imports every tipover_core module in turn and reports, per module, the top-level ROS
# packages that importing it added to sys.modules.
_PROBE = """
import importlib, json, pkgutil, sys
ROS = {"rclpy", "rosidl_runtime_py", "rosidl_parser", "rcl_interfaces", "builtin_interfaces",
       "std_msgs", "sensor_msgs", "diagnostic_msgs", "tipover_msgs_sim", "tipover_sim",
       "tipover_ros"}
def ros_loaded():
    return {m.split(".")[0] for m in sys.modules} & ROS
import tipover_core
names = ["tipover_core"] + [
    info.name for info in pkgutil.walk_packages(tipover_core.__path__, "tipover_core.")]
report, seen = {}, ros_loaded()
for name in names:
    importlib.import_module(name)
    report[name] = sorted(ros_loaded() - seen)
    seen = ros_loaded()
print(json.dumps({"file": tipover_core.__file__, "report": report}))
"""


def test_tipover_core_imports_no_ros() -> None:
    result = subprocess.run(
        [sys.executable, "-c", _PROBE],
        env={**os.environ, "PYTHONPATH": str(SRC)},
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert result.returncode == 0, result.stderr
    probe = json.loads(result.stdout.splitlines()[-1])
    assert Path(probe["file"]).is_relative_to(SRC), (
        "imported tipover_core from outside the source tree"
    )
    report = probe["report"]
    assert len(report) > 1, f"found no submodules of tipover_core: {sorted(report)}"
    offenders = {name: mods for name, mods in report.items() if mods}
    assert not offenders, f"importing these modules loaded ROS modules: {offenders}"
