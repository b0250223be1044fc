"""The one parameter schema and what is derived from it: config, YAML, docs, offline reader.

The node's declarations are checked against it in ``tests/integration/test_predictor_params.py``.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import pytest
import yaml

from tipover_core.alerts import AlertThresholds
from tipover_core.errors import ModelError
from tipover_core.monitor import MonitorConfig
from tipover_core.monitor_config import MONITOR_KEYS, MONITOR_PARAMS
from tipover_core.monitor_params import (
    BY_KEY,
    PARAMETERS,
    Range,
    defaults,
    render_markdown,
    render_yaml,
)

ROOT = Path(__file__).resolve().parents[2]
YAML_PATH = ROOT / "ros2_ws/src/tipover_predictor/config/predictor.yaml"
DOCS_PATH = ROOT / "docs/parameters.md"


def test_predictor_yaml_is_the_one_the_schema_renders():
    """Regenerate with ``python -m tipover_core.monitor_params yaml > .../predictor.yaml``."""
    assert YAML_PATH.read_text() == render_yaml()


def test_the_rendered_yaml_holds_every_default():
    params = yaml.safe_load(render_yaml())["/**/tipover_predictor"]["ros__parameters"]
    assert params == defaults()


def test_the_parameter_docs_are_the_ones_the_schema_renders():
    """Regenerate with ``python -m tipover_core.monitor_params markdown > docs/parameters.md``."""
    assert DOCS_PATH.read_text() == render_markdown()
    for p in PARAMETERS:
        assert f"| `{p.key}` |" in DOCS_PATH.read_text()


def test_every_parameter_says_what_it_is_with_its_unit():
    """The thresholds used to be described as "see tipover_core.alerts", without units."""
    for p in PARAMETERS:
        assert len(p.description) > 20 and "see tipover_core" not in p.description, p.key
        if isinstance(p.default, float):
            assert p.unit, f"{p.key}: a number without a unit"
    units = {p.name: p.unit for p in PARAMETERS if p.group == "thresholds"}
    assert units == {"caution_margin": "1", "warning_margin": "1", "danger_margin": "1",
                     "danger_rotation": "rad", "warning_lift": "m", "release_s": "s",
                     "margin_deadband": "1"}  # fmt: skip


def test_the_monitor_config_defaults_are_the_schemas():
    cfg = MonitorConfig()
    for p in MONITOR_PARAMS:
        want = None if p.key == "payload_kg" else p.default  # negative: "estimate it"
        assert getattr(cfg, p.field) == want, p.key
    for f in dataclasses.fields(AlertThresholds):
        assert BY_KEY[f"thresholds.{f.name}"].default == getattr(cfg.thresholds, f.name)


def test_the_thresholds_in_the_schema_are_the_alert_thresholds():
    names = {p.name for p in PARAMETERS if p.group == "thresholds"}
    assert names == {f.name for f in dataclasses.fields(AlertThresholds)}
    assert {p.field for p in PARAMETERS if p.group == "thresholds"} == names


def test_from_dict_takes_exactly_the_schema_keys():
    assert set(MONITOR_KEYS) == {p.key for p in MONITOR_PARAMS} | {"thresholds"}
    every = {k: v for k, v in defaults().items() if k in MONITOR_KEYS}
    assert MonitorConfig.from_dict(every) == MonitorConfig()
    with pytest.raises(ModelError, match="unknown keys"):
        MonitorConfig.from_dict({"alert_heartbeat_s": 1.0})  # the node's, not the monitor's


def _outside(r: Range, integer: bool = False) -> list[float]:
    """Values just outside ``r`` (and NaN, infinity), for a check that each is refused."""
    if integer:
        return [r.low - 1, r.high + 1]
    out = [math.nan]
    if math.isfinite(r.low):
        out.append(r.low if r.low_open else r.low - 1e-3)
    if math.isfinite(r.high):
        out.append(r.high if r.high_open else r.high + 1e-3)
    elif r.high_open:
        out.append(math.inf)
    return out


@pytest.mark.parametrize(
    "p", [p for p in PARAMETERS if p.group == "thresholds"], ids=lambda p: p.key
)
def test_the_schema_ranges_of_the_thresholds_are_those_alerts_enforces(p):
    """The thresholds are vetted by ``AlertThresholds``; the schema says the same ranges."""
    assert p.range is not None
    AlertThresholds.from_dict({p.name: p.default})
    for value in _outside(p.range):
        with pytest.raises(ModelError, match=p.name):
            AlertThresholds.from_dict({p.name: value})


@pytest.mark.parametrize("p", [p for p in MONITOR_PARAMS if p.range], ids=lambda p: p.key)
def test_from_dict_enforces_the_schema_range(p):
    assert p.range is not None
    MonitorConfig.from_dict({p.key: p.default})
    for value in _outside(p.range, isinstance(p.default, int)):
        with pytest.raises(ModelError, match=p.key):
            MonitorConfig.from_dict({p.key: value})


def test_band_every_below_one_is_refused_not_clamped():
    """It was silently raised to 1 offline, while the node took it as given."""
    with pytest.raises(ModelError, match="band_every"):
        MonitorConfig.from_dict({"band_every": 0})


def test_a_negative_or_nan_payload_means_estimated():
    for value in (-1.0, math.nan):
        assert MonitorConfig.from_dict({"payload_kg": value}).payload is None
    assert MonitorConfig.from_dict({"payload_kg": 450.0}).payload == 450.0


def test_the_offline_reader_takes_every_parameter_of_the_schema(tmp_path):
    """``evaluate --params`` with the node's file: every key known, every value the node's."""
    pytest.importorskip("rclpy")
    from tipover_predictor.bags.evaluate import Settings

    path = tmp_path / "p.yaml"
    path.write_text(render_yaml())
    s = Settings.from_params_file(path)
    assert s.monitor == MonitorConfig()
    assert (s.machine_yaml, s.pitch_source, s.alert_heartbeat_s) == (
        BY_KEY["machine_yaml"].default,
        BY_KEY["pitch_source"].default,
        BY_KEY["alert_heartbeat_s"].default,
    )
    assert Settings() == dataclasses.replace(s, pitch_source="auto")
    path.write_text("tipover_predictor:\n  ros__parameters:\n    horizon_z: 1.0\n")
    with pytest.raises(ModelError, match="unknown parameters"):
        Settings.from_params_file(path)
