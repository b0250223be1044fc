"""Every package's manifest declares what its code imports, and nothing it does not.

rosdep installs a package's dependencies from its ``package.xml`` on a standard ROS 2 install;
an import missing there works in this venv (where every wheel is present) and fails for users.
Each ROS package's Python files (its modules, launch files and node launchers) are parsed with
``ast``, every top-level import is mapped to its rosdep key, and the keys are compared with the
manifest's ``depend``/``exec_depend`` entries: a missing key fails, and so does a declared
Python or message package that no file imports (a stale entry).
"""

from __future__ import annotations

import ast
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[2] / "ros2_ws" / "src"

ROSDEP_KEY = {
    "numpy": "python3-numpy",
    "scipy": "python3-scipy",
    "numba": "python3-numba",
    "yaml": "python3-yaml",
    "matplotlib": "python3-matplotlib",
    "zstandard": "python3-zstandard",
    "lz4": "python3-lz4",
}
"""Import name -> rosdep key, where they differ (ROS packages import under their own name)."""

NO_ROSDEP_KEY = {"rosbags", "mcap", "mcap_ros2", "rich", "dask", "distributed", "setuptools"}
"""Imports without a rosdep key: installed by ``pip install -r requirements.txt`` (README)."""

PYTHON_PACKAGES = {
    "tipover_core": {"tipover_core"},
    "tipover_ros": {"tipover_ros"},
    "tipover_msgs_sim": {"tipover_sim", "tipover_msgs_sim"},
    "tipover_predictor": {"tipover_predictor"},
}
"""ROS package -> the Python packages it installs (its own imports need no manifest entry)."""

OWNER = {module: pkg for pkg, modules in PYTHON_PACKAGES.items() for module in modules}
"""Python package -> the ROS package that installs it."""

NOT_IMPORTED = {"rosidl_default_runtime", "builtin_interfaces", "std_msgs"}
"""Declared for the generated messages of tipover_msgs_sim, not for any Python import."""


def _python_files(package: Path) -> list[Path]:
    files = [p for p in package.rglob("*.py") if "test" not in p.parts]
    scripts = package / "scripts"
    if scripts.is_dir():
        files += [p for p in scripts.iterdir() if p.is_file()]
    return files


def _imports(path: Path) -> set[str]:
    """Top-level names of the absolute imports in ``path``."""
    tree = ast.parse(path.read_text(), str(path))
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names |= {alias.name.split(".")[0] for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module.split(".")[0])
    return names


def _declared(package: Path) -> set[str]:
    root = ET.parse(package / "package.xml").getroot()
    tags = ("depend", "exec_depend", "build_export_depend")
    return {e.text.strip() for tag in tags for e in root.iter(tag) if e.text}


@pytest.mark.parametrize("name", sorted(PYTHON_PACKAGES))
def test_manifest_declares_every_import(name: str) -> None:
    package = SRC / name
    needed: dict[str, set[str]] = {}
    for path in _python_files(package):
        for module in _imports(path):
            if module in sys.stdlib_module_names or module in PYTHON_PACKAGES[name]:
                continue
            if module in NO_ROSDEP_KEY:
                continue
            key = OWNER.get(module) or ROSDEP_KEY.get(module, module)
            needed.setdefault(key, set()).add(str(path.relative_to(package)))
    declared = _declared(package)
    missing = {key: sorted(files) for key, files in needed.items() if key not in declared}
    assert not missing, f"{name}/package.xml lacks (key: importing files) {missing}"
    stale = declared - set(needed) - NOT_IMPORTED
    assert not stale, f"{name}/package.xml declares what no file imports: {sorted(stale)}"


def test_every_package_is_checked() -> None:
    found = {p.parent.name for p in SRC.glob("*/package.xml")}
    assert found == set(PYTHON_PACKAGES)
