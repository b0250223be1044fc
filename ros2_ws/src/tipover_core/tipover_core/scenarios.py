"""Scripted operations: the paper's pick-and-place and its relatives, as valve sequences.

A scenario file (YAML, see ``data/scenarios/``) holds:

.. code-block:: yaml

    name: pick_and_place
    description: text
    initial_pose: {boom: 0.9, stick: -2.2}   # q4, q5 [rad]
    duration_s: 22.0
    payload_kg: 5000.0                       # optional: overrides the machine's payload
    machine:                                 # optional: sections of the machine YAML that
      suspension: {k_rear: 1.75e6}           # differ for this task (merged onto the default)
    valves:                                  # spool commands, linear between rows
      - [0.0, 0.0, 0.0]                      # [t (s), boom (1), stick (1)]
    prescribed:                              # optional: the same task as joint motion
      - [0.0, 0.9, -2.2]                     # [t (s), q4 (rad), q5 (rad)], minimum jerk

The scenario player node publishes the ``valves`` rows; offline tools simulate them directly.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from tipover_core import yaml_io
from tipover_core.errors import ModelError, StateError
from tipover_core.model import LogLoaderModel
from tipover_core.params import MachineParams, load_params, params_from_dict
from tipover_core.simulate import Drive, SimResult, simulate


@dataclass(frozen=True)
class Scenario:
    """A scripted task.

    Attributes:
        name: short identifier.
        description: one paragraph for humans.
        q4, q5: initial arm pose [rad].
        duration: length of the run [s].
        valves: the valve-command drive.
        prescribed: the same task as a prescribed joint trajectory, if given.
        payload_mass: payload for this task [kg], or ``None`` for the machine's.
        machine: machine YAML sections that differ for this task (merged onto the bundled
            machine), or ``None``.
    """

    name: str
    description: str
    q4: float
    q5: float
    duration: float
    valves: Drive
    prescribed: Drive | None = None
    payload_mass: float | None = None
    machine: dict[str, Any] | None = None

    def model(self, **overrides: Any) -> LogLoaderModel:
        """The machine for this scenario: :func:`build_machine` of it on the bundled machine.

        Args:
            **overrides: further :class:`MachineParams` / suspension fields to change.
        """
        return build_machine(self, **overrides)

    def run(self, model: LogLoaderModel | None = None, *, prescribed: bool = False,
            **kwargs: Any) -> SimResult:  # fmt: skip
        """Simulate the scenario (valve-driven unless ``prescribed``); kwargs go to simulate.

        ``model`` defaults to :meth:`model`; a given one is used as it is.
        """
        model = model if model is not None else self.model()
        drive = self.prescribed if prescribed else self.valves
        if drive is None:
            raise StateError(f"scenario {self.name}", "a prescribed trajectory", None)
        return simulate(model, drive, self.duration, q4=self.q4, q5=self.q5, **kwargs)

    def valves_at(self, t: float) -> tuple[float, float]:
        """Valve commands (boom, stick) of the script at time ``t`` [s]."""
        return (
            float(np.interp(t, self.valves.t, self.valves.v[:, 0])),
            float(np.interp(t, self.valves.t, self.valves.v[:, 1])),
        )


def _rows(data: Any, where: str) -> tuple[np.ndarray, np.ndarray]:
    try:
        a = np.asarray(data, dtype=float)
    except (TypeError, ValueError) as err:
        raise ModelError(f"{where}: rows of 3 numbers expected ({err})") from None
    if a.ndim != 2 or a.shape[1] != 3 or a.shape[0] < 2:
        raise ModelError(f"{where}: expected at least 2 rows [t, boom, stick], got {a.shape}")
    return a[:, 0], a[:, 1:]


def scenario_from_dict(d: dict[str, Any], source: str = "<dict>") -> Scenario:
    """Build a :class:`Scenario` from the YAML structure (see the module docstring)."""
    try:
        pose = d["initial_pose"]
        t, v = _rows(d["valves"], f"{source}: valves")
        if np.any(np.abs(v) > 1.0):
            raise ModelError(f"{source}: valve commands must lie in [-1, 1]")
        prescribed = None
        if "prescribed" in d:
            pt, pv = _rows(d["prescribed"], f"{source}: prescribed")
            prescribed = Drive("prescribed", pt, pv)
        return Scenario(
            name=str(d["name"]),
            description=str(d.get("description", "")).strip(),
            q4=float(pose["boom"]),
            q5=float(pose["stick"]),
            duration=float(d["duration_s"]),
            valves=Drive("valves", t, v),
            prescribed=prescribed,
            payload_mass=float(d["payload_kg"]) if "payload_kg" in d else None,
            machine=dict(d["machine"]) if d.get("machine") else None,
        )
    except (KeyError, TypeError, StateError) as err:
        raise ModelError(f"{source}: invalid scenario ({err})") from None


def build_machine(
    scenario: Scenario | str | Path | None = None,
    machine_yaml: str | Path | None = None,
    **overrides: Any,
) -> LogLoaderModel:
    """The machine of a run: the one builder of every entry point (nodes, CLI, offline tools).

    Layers, each later one winning: the machine YAML (``machine_yaml``; ``None`` or ``""``:
    the bundled paper machine), the scenario's ``machine`` sections merged onto it key by key,
    the scenario's ``payload_kg``, then ``overrides`` (explicit node parameters or options).

    Args:
        scenario: a :class:`Scenario`, a bundled scenario's name or a scenario file, or
            ``None`` for none.
        machine_yaml: path of the machine YAML to start from.
        **overrides: :class:`MachineParams` / suspension fields, e.g. ``payload_mass`` [kg],
            ``k_rear`` [N/m].

    Raises:
        ModelError: a file cannot be read, or a value is invalid.
    """
    if isinstance(scenario, (str, Path)):
        scenario = load_scenario(scenario)
    sections = scenario.machine if scenario is not None else None
    params = machine_with(sections, machine_yaml or None)
    if scenario is not None and scenario.payload_mass is not None:
        overrides.setdefault("payload_mass", scenario.payload_mass)
    return LogLoaderModel(params, **overrides)


def machine_with(
    sections: dict[str, Any] | None, machine_yaml: str | Path | None = None
) -> MachineParams:
    """A machine YAML (default: the bundled one) with some sections replaced key by key.

    Nested mappings merge, other values replace.

    Raises:
        ModelError: the file cannot be read, or the result is not a valid machine.
    """
    if not sections:
        return load_params(machine_yaml)
    try:
        text = (
            Path(machine_yaml).read_text()
            if machine_yaml is not None
            else resources.files("tipover_core.data").joinpath("log_loader.yaml").read_text()
        )
        data = yaml_io.safe_load(text)
    except (OSError, yaml.YAMLError) as err:
        raise ModelError(f"cannot read machine parameters {machine_yaml}: {err}") from None
    if not isinstance(data, dict):
        raise ModelError(f"{machine_yaml}: expected a mapping at the top level")

    def merge(into: dict[str, Any], new: dict[str, Any]) -> None:
        for key, value in new.items():
            if isinstance(value, dict) and isinstance(into.get(key), dict):
                merge(into[key], value)
            else:
                into[key] = value

    merge(data, sections)
    return params_from_dict(data)


def bundled_scenarios() -> list[str]:
    """Names of the scenarios shipped in ``tipover_core/data/scenarios``."""
    folder = resources.files("tipover_core.data").joinpath("scenarios")
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".yaml"))


def load_scenario(name_or_path: str | Path = "pick_and_place") -> Scenario:
    """Load a bundled scenario by name, or a scenario file by path.

    Raises:
        ModelError: not found, unreadable or invalid.
    """
    path = Path(name_or_path)
    try:
        if path.suffix in (".yaml", ".yml") or path.exists():
            text, source = path.read_text(), str(path)
        else:
            res = resources.files("tipover_core.data").joinpath("scenarios", f"{name_or_path}.yaml")
            if not res.is_file():
                raise ModelError(
                    f"no scenario {name_or_path!r}; bundled: {', '.join(bundled_scenarios())}"
                )
            text, source = res.read_text(), f"{name_or_path}.yaml"
        data = yaml_io.safe_load(text)
    except (OSError, yaml.YAMLError) as err:
        raise ModelError(f"cannot read scenario {name_or_path}: {err}") from None
    if not isinstance(data, dict):
        raise ModelError(f"{name_or_path}: expected a mapping")
    return scenario_from_dict(data, source)
