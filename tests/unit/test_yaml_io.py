"""The project's YAML reader gives what PyYAML's pure-Python safe loader gives."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

import pytest
import yaml

from tipover_core import yaml_io

_ROOT = Path(__file__).resolve().parents[2]


def _files() -> list[Path]:
    data = Path(str(resources.files("tipover_core.data")))
    return [*data.rglob("*.yaml"), *_ROOT.glob("ros2_ws/src/*/config/*.yaml"),
            *_ROOT.glob("bags/*/metadata.yaml")]  # fmt: skip


def test_every_bundled_yaml_file_reads_as_with_the_python_loader():
    files = _files()
    assert len(files) >= 10
    for path in files:
        text = path.read_text()
        assert yaml_io.safe_load(text) == yaml.safe_load(text), path


@pytest.mark.parametrize("text", ["a: [1, 2", "a: b: c", "!!python/object:os.system {}"])
def test_bad_or_unsafe_yaml_raises_the_usual_error(text):
    with pytest.raises(yaml.YAMLError):
        yaml_io.safe_load(text)
