"""tipover_core installs whole, data files included: by colcon, and by pip with no ROS at all."""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SRC = ROOT / "ros2_ws" / "src" / "tipover_core"

# Without the source tree on the path, tipover_core must come from the install; lists the
# package's files and the data files as importlib.resources sees them.
_PROBE = """
import importlib.resources, json, pathlib, yaml
import tipover_core
root = pathlib.Path(tipover_core.__file__).parent
data = importlib.resources.files("tipover_core.data")
print(json.dumps({
    "root": str(root),
    "files": sorted(str(p.relative_to(root)) for p in root.rglob("*")
                    if p.is_file() and "__pycache__" not in p.parts),
    "yaml": {p.name: yaml.safe_load(p.read_text()) is not None
             for p in data.iterdir() if p.name.endswith(".yaml")},
}))
"""


@pytest.mark.ros
def test_installed_tipover_core_matches_source_and_loads_its_data() -> None:
    result = subprocess.run(
        [sys.executable, "-c", _PROBE],
        env=os.environ.copy(),  # scripts/env.sh put the install on PYTHONPATH
        cwd="/",
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert result.returncode == 0, result.stderr
    probe = json.loads(result.stdout.splitlines()[-1])
    root = Path(probe["root"])
    assert "install" in root.parts, f"tipover_core imported from {root}, not the colcon install"
    source = SRC / "tipover_core"
    expected = sorted(
        str(p.relative_to(source))
        for p in source.rglob("*")
        if p.is_file() and "__pycache__" not in p.parts
    )
    assert probe["files"] == expected
    assert probe["yaml"], "no YAML data files installed in tipover_core/data"
    assert all(probe["yaml"].values()), f"empty YAML data files: {probe['yaml']}"


# In the ROS-free venv: the model builds and computes, and no ROS package is importable.
_PIP_PROBE = """
import importlib.util, json
from tipover_core.model import LogLoaderModel
m = LogLoaderModel()
q = m.static_equilibrium(0.9, -2.2)
print(json.dumps({"q": [float(v) for v in q],
                  "rclpy": importlib.util.find_spec("rclpy") is not None}))
"""


@pytest.mark.slow
def test_pip_installs_tipover_core_into_a_venv_without_ros(tmp_path: Path) -> None:
    """``pip install ros2_ws/src/tipover_core`` in a fresh venv: no ROS wheel, a working model.

    The dependencies come from the pip cache that scripts/setup.sh filled (the same pins,
    ``requirements-lock.txt``); the build uses the venv's own setuptools.
    """
    # a copy: setuptools leaves a build tree beside the sources it installs
    source = shutil.copytree(
        SRC,
        tmp_path / "tipover_core",
        ignore=shutil.ignore_patterns("build", "__pycache__", "*.egg-info"),
    )
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True, timeout=120)
    python = venv / "bin" / "python"
    env = {
        k: v
        for k, v in os.environ.items()
        if k not in ("PYTHONPATH", "AMENT_PREFIX_PATH", "LD_LIBRARY_PATH", "VIRTUAL_ENV")
    }
    # pip's own warnings about this machine's absent mirrors are not failures
    install = subprocess.run(
        [str(python), "-m", "pip", "install", "--quiet", "--disable-pip-version-check",
         "--no-input", "-c", str(ROOT / "requirements-lock.txt"), str(source)],
        env=env, capture_output=True, text=True, timeout=600, check=False,
    )  # fmt: skip
    assert install.returncode == 0, install.stderr[-3000:]
    probe = subprocess.run(
        [str(python), "-c", _PIP_PROBE], env=env, cwd=tmp_path,
        capture_output=True, text=True, timeout=300, check=False,
    )  # fmt: skip
    assert probe.returncode == 0, probe.stderr[-3000:]
    out = json.loads(probe.stdout.splitlines()[-1])
    assert not out["rclpy"], "rclpy is importable in the ROS-free venv"
    assert len(out["q"]) == 5 and 0.8 < out["q"][3] < 1.0
