"""Machine parameters: YAML file -> validated, frozen :class:`MachineParams`.

This is the only module that reads parameter files. Values are SI (see
:mod:`tipover_core.frames`); the layout of the packed array used by the compiled kernels is
defined here too (:data:`MP`), so the kernels never see a Python object.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from enum import IntEnum
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from tipover_core import yaml_io
from tipover_core.errors import ModelError


@dataclass(frozen=True)
class Body:
    """A rigid link of the planar machine.

    Attributes:
        mass: mass [kg].
        inertia: centroidal moment of inertia about z [kg·m²].
        com: mass centre (x, y) in the link's own frame [m] (see docs/conventions.md).
    """

    mass: float
    inertia: float
    com: tuple[float, float]


@dataclass(frozen=True)
class Suspension:
    """Unilateral Kelvin–Voigt suspension at the two edges.

    Attributes:
        k_rear: stiffness k1 at the rear edge A [N/m].
        k_front: stiffness k2 at the front edge B [N/m].
        b_rear: damping B1 at A [N·s/m].
        b_front: damping B2 at B [N·s/m].
        natural_length: spring natural length x0 [m]; an edge above it carries no force.
    """

    k_rear: float = 3.5e6
    k_front: float = 3.5e6
    b_rear: float = 1.5e5
    b_front: float = 1.5e5
    natural_length: float = 0.5


@dataclass(frozen=True)
class Kinematics:
    """Table I lengths [m]: a_r, a_f (= -a3 in phase 2), d3, a4, a5."""

    rear_offset: float = 4.0
    front_offset: float = 1.0
    pivot_height: float = 1.5
    boom_length: float = 5.2
    stick_length: float = 1.8

    @property
    def edge_distance(self) -> float:
        """Distance l3 between the rear and the front edge [m]."""
        return self.rear_offset + self.front_offset


@dataclass(frozen=True)
class MachineParams:
    """Everything the mechanical model needs, SI units.

    Attributes:
        kinematics: Table I lengths.
        base, boom, stick: Table II bodies.
        payload_mass: point mass at the stick tip [kg].
        suspension: edge springs and dampers.
        restitution: rigid-contact landing restitution [1].
        gravity: gravitational acceleration [m/s²], acting along -y of W.
        hydraulics: the raw ``hydraulics`` section (parsed by :mod:`tipover_core.hydraulics`).
    """

    kinematics: Kinematics = field(default_factory=Kinematics)
    base: Body = Body(12000.0, 90523.0, (-2.0, -0.6))
    boom: Body = Body(1830.0, 15500.0, (-2.9, 0.2))
    stick: Body = Body(688.0, 610.0, (-0.9, 0.1))
    payload_mass: float = 5000.0
    suspension: Suspension = field(default_factory=Suspension)
    restitution: float = 0.0
    gravity: float = 9.81
    hydraulics: dict[str, Any] = field(default_factory=dict, compare=False, hash=False)

    def replace(self, **changes: Any) -> MachineParams:
        """Return a copy with some fields changed, e.g. ``payload_mass``; validated again."""
        susp = {k: changes.pop(k) for k in list(changes) if k in _SUSPENSION_FIELDS}
        if susp:
            changes["suspension"] = dataclasses.replace(self.suspension, **susp)
        new = dataclasses.replace(self, **changes)
        new.validate()
        return new

    @property
    def total_mass(self) -> float:
        """Mass of base, boom, stick and payload [kg]."""
        return self.base.mass + self.boom.mass + self.stick.mass + self.payload_mass

    def validate(self) -> None:
        """Raise :class:`ModelError` if any value is non-finite or physically impossible."""
        positive = {
            "base.mass": self.base.mass,
            "boom.mass": self.boom.mass,
            "stick.mass": self.stick.mass,
            "base.inertia": self.base.inertia,
            "boom.inertia": self.boom.inertia,
            "stick.inertia": self.stick.inertia,
            "suspension.k_rear": self.suspension.k_rear,
            "suspension.k_front": self.suspension.k_front,
            "suspension.natural_length": self.suspension.natural_length,
            "kinematics.boom_length": self.kinematics.boom_length,
            "kinematics.stick_length": self.kinematics.stick_length,
            "kinematics.edge_distance": self.kinematics.edge_distance,
            "gravity": self.gravity,
        }
        for name, value in positive.items():
            if not (math.isfinite(value) and value > 0.0):
                raise ModelError(f"{name} must be finite and > 0, got {value!r}")
        non_negative = {
            "payload_mass": self.payload_mass,
            "suspension.b_rear": self.suspension.b_rear,
            "suspension.b_front": self.suspension.b_front,
        }
        for name, value in non_negative.items():
            if not (math.isfinite(value) and value >= 0.0):
                raise ModelError(f"{name} must be finite and >= 0, got {value!r}")
        if not 0.0 <= self.restitution <= 1.0:
            raise ModelError(f"restitution must be in [0, 1], got {self.restitution!r}")

    def to_array(self) -> np.ndarray:
        """Pack into the flat float64 layout :data:`MP` read by the compiled kernels."""
        kin, s = self.kinematics, self.suspension
        values = {
            "m3": self.base.mass, "i3": self.base.inertia,
            "c3x": self.base.com[0], "c3y": self.base.com[1],
            "m4": self.boom.mass, "i4": self.boom.inertia,
            "c4x": self.boom.com[0], "c4y": self.boom.com[1],
            "m5": self.stick.mass, "i5": self.stick.inertia,
            "c5x": self.stick.com[0], "c5y": self.stick.com[1],
            "mpay": self.payload_mass,
            "ar": kin.rear_offset, "af": kin.front_offset, "d3": kin.pivot_height,
            "a4": kin.boom_length, "a5": kin.stick_length,
            "k1": s.k_rear, "k2": s.k_front, "b1": s.b_rear, "b2": s.b_front,
            "x0": s.natural_length, "g": self.gravity, "e": self.restitution,
        }  # fmt: skip
        out = np.empty(len(MP))
        for index in MP:
            out[index] = values[index.name]
        return out


class MP(IntEnum):
    """Position of each value in the packed parameter array (``MachineParams.to_array``).

    Compiled kernels index it by name, ``mp[MP.m3]``: numba folds an ``IntEnum`` member to
    its integer at compile time, so the name costs nothing (``bench/bench_names.py``).
    """

    m3 = 0  # base mass [kg]
    i3 = 1  # base centroidal inertia [kg·m²]
    c3x = 2  # base mass centre x in the base frame [m]
    c3y = 3  # base mass centre y in the base frame [m]
    m4 = 4  # boom mass [kg]
    i4 = 5  # boom centroidal inertia [kg·m²]
    c4x = 6  # boom mass centre x in the boom frame [m]
    c4y = 7  # boom mass centre y in the boom frame [m]
    m5 = 8  # stick mass [kg]
    i5 = 9  # stick centroidal inertia [kg·m²]
    c5x = 10  # stick mass centre x in the stick frame [m]
    c5y = 11  # stick mass centre y in the stick frame [m]
    mpay = 12  # payload point mass at the stick tip [kg]
    ar = 13  # rear offset a_r [m]
    af = 14  # front offset a_f [m]
    d3 = 15  # boom pivot height d3 [m]
    a4 = 16  # boom length a4 [m]
    a5 = 17  # stick length a5 [m]
    k1 = 18  # rear spring stiffness [N/m]
    k2 = 19  # front spring stiffness [N/m]
    b1 = 20  # rear damping [N·s/m]
    b2 = 21  # front damping [N·s/m]
    x0 = 22  # spring natural length [m]
    g = 23  # gravitational acceleration [m/s²]
    e = 24  # rigid-contact restitution [1]


_SUSPENSION_FIELDS = {f.name for f in dataclasses.fields(Suspension)}


def _body(d: dict[str, Any], name: str) -> Body:
    try:
        com = d["com"]
        return Body(float(d["mass"]), float(d["inertia"]), (float(com[0]), float(com[1])))
    except (KeyError, TypeError, IndexError, ValueError) as err:
        raise ModelError(f"bodies.{name}: needs mass, inertia and com [x, y] ({err})") from None


def params_from_dict(d: dict[str, Any]) -> MachineParams:
    """Build validated parameters from the YAML structure of ``data/log_loader.yaml``.

    Raises:
        ModelError: a section is missing or a value is invalid.
    """
    try:
        bodies = d["bodies"]
        params = MachineParams(
            kinematics=Kinematics(**{k: float(v) for k, v in d.get("kinematics", {}).items()}),
            base=_body(bodies["base"], "base"),
            boom=_body(bodies["boom"], "boom"),
            stick=_body(bodies["stick"], "stick"),
            payload_mass=float(d.get("payload", {}).get("mass", 5000.0)),
            suspension=Suspension(**{k: float(v) for k, v in d.get("suspension", {}).items()}),
            restitution=float(d.get("rigid_contact", {}).get("restitution", 0.0)),
            gravity=float(d.get("gravity", 9.81)),
            hydraulics=dict(d.get("hydraulics") or _default_hydraulics_section()),
        )
    except (KeyError, TypeError, ValueError) as err:
        raise ModelError(f"invalid machine parameters: {err}") from None
    params.validate()
    return params


def load_params(path: str | Path | None = None) -> MachineParams:
    """Load a machine YAML file; ``None`` loads the bundled paper machine.

    Raises:
        ModelError: the file cannot be read or parsed, or holds invalid values.
    """
    try:
        if path is None:
            text = resources.files("tipover_core.data").joinpath("log_loader.yaml").read_text()
        else:
            text = Path(path).read_text()
        data = yaml_io.safe_load(text)
    except (OSError, yaml.YAMLError) as err:
        where = path or "log_loader.yaml"
        raise ModelError(f"cannot read machine parameters {where}: {err}") from None
    if not isinstance(data, dict):
        raise ModelError(f"{path}: expected a mapping at the top level")
    return params_from_dict(data)


def _default_hydraulics_section() -> dict[str, Any]:
    """The bundled hydraulics section, used when a machine file does not give one."""
    res = resources.files("tipover_core.data").joinpath("hydraulics.yaml")
    if not res.is_file():
        return {}
    data = yaml_io.safe_load(res.read_text()) or {}
    return dict(data.get("hydraulics", data))
