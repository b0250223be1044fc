"""The machine's URDF, generated from the model's parameters, and its joint values from ``q``.

The URDF is written from the same :class:`~tipover_core.params.MachineParams` the dynamics use
(lengths, masses, mass centres, inertias), so the description and the model cannot disagree.

Frames (REP-103: x forward, y left, z up; the plane ``W`` of :mod:`tipover_core.frames` maps
as ``(x, y)_W -> (x, 0, y)`` and a rotation ``θ`` about ``+z_W`` is ``-θ`` about ``+y``):

``odom``
    Fixed on the level ground: ``W``'s origin, below the rear edge A at start (``q1 = 0``).
``base_link``
    On the base, origin at the **middle of the support edges**: half-way between the rear
    edge A and the front edge B (the tracks' ground-contact line), x along A→B (forward),
    z up perpendicular to it. Its height above ``odom`` is ``BaseState.heave`` (the mean
    edge height) and its rotation about +y is ``BaseState.pitch`` (``-q3``, nose down
    positive). The boom pivot sits at ``((a_r - a_f)/2, 0, d3)`` in it.
``imu_link``
    Fixed on ``base_link`` at the base's mass centre, same axes: where the simulated IMU is.
``tracks_link``
    Fixed on ``base_link`` at its origin: the tracks' visual, no mass (the base body
    carries the undercarriage's mass).
``boom_link``, ``stick_link``
    At the boom pivot and the boom–stick joint, x along the link (frames 3→4 of
    docs/conventions.md). ``boom_joint`` and ``stick_joint`` turn about ``-y`` so their
    positions are ``q4`` and ``q5`` exactly as ``/joint_states`` carries them.
``grapple_link``
    The stick tip (no mass of its own in the model); ``payload_link`` at the same point
    carries the payload as a point mass.

The base's planar pose is three joints from ``odom``: prismatic ``base_x_joint`` (x),
prismatic ``base_heave_joint`` (z) and continuous ``base_pitch_joint`` (about +y), through
the massless links ``base_x_link`` and ``base_heave_link``.

Inertias: the planar model knows each body's moment about the plane's normal only (``iyy``
here). The URDF treats each body as a lamina in the x–z plane, ``ixx = izz = iyy / 2`` (the
perpendicular-axis theorem), so the tensor is physically valid; only ``iyy`` is the model's.

>>> from tipover_core.model import LogLoaderModel
>>> "boom_joint" in urdf(LogLoaderModel())
True
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np

from tipover_core.cylinder_geometry import cosine_law_constants
from tipover_core.frames import JOINT_NAMES, PHASE_FRONT, PHASE_REAR, Q1, Q2, Q3, Q4, Q5
from tipover_core.hydraulics import CylinderParams
from tipover_core.model import LogLoaderModel
from tipover_core.params import Body

GROUND_FRAME = "odom"
BASE_FRAME = "base_link"
IMU_FRAME = "imu_link"
TRACKS_FRAME = "tracks_link"
BOOM_FRAME = "boom_link"
STICK_FRAME = "stick_link"
GRAPPLE_FRAME = "grapple_link"
PAYLOAD_FRAME = "payload_link"
BASE_JOINTS = ("base_x_joint", "base_heave_joint", "base_pitch_joint")
"""The base's planar pose joints: x [m], heave [m] and REP-103 pitch [rad] of ``base_link``."""

# Visual sizes only [m]: the machine YAML has no widths; nothing physical depends on them.
_TRACK_GAUGE = 2.2
_TRACK_WIDTH = 0.6
_TRACK_HEIGHT = 0.8
_BODY_WIDTH = 2.4


def _num(*values: float) -> str:
    """Space-separated ``repr`` of floats: exact round trip, so FK matches to the last bit."""
    return " ".join(repr(float(v)) for v in values)


def _box(link: ET.Element, size: tuple[float, float, float], x: float, y: float, z: float) -> None:
    visual = ET.SubElement(link, "visual")
    ET.SubElement(visual, "origin", xyz=_num(x, y, z), rpy=_num(0.0, 0.0, 0.0))
    ET.SubElement(ET.SubElement(visual, "geometry"), "box", size=_num(*size))


def _inertial(link: ET.Element, mass: float, iyy: float, x: float, z: float) -> None:
    inertial = ET.SubElement(link, "inertial")
    ET.SubElement(inertial, "origin", xyz=_num(x, 0.0, z), rpy=_num(0.0, 0.0, 0.0))
    ET.SubElement(inertial, "mass", value=_num(mass))
    ET.SubElement(inertial, "inertia", ixx=_num(iyy / 2), ixy="0.0", ixz="0.0",
                  iyy=_num(iyy), iyz="0.0", izz=_num(iyy / 2))  # fmt: skip


def _body_inertial(link: ET.Element, body: Body, tip: float) -> None:
    """A link's inertial from a Table II body whose mass centre is given in the tip frame."""
    _inertial(link, body.mass, body.inertia, tip + body.com[0], body.com[1])


@dataclass(frozen=True)
class Joint:
    """One URDF joint; its origin has no rotation (every frame keeps REP-103 axes at rest).

    Attributes:
        name: joint name.
        kind: ``fixed``, ``prismatic``, ``revolute`` or ``continuous``.
        parent, child: link names.
        origin: child frame's origin in the parent at position 0, (x, y, z) [m].
        axis: unit axis in the parent (= child at rest) [1], or ``None`` for a fixed joint.
        limits: (lower, upper) position [m or rad], or ``None``.
    """

    name: str
    kind: str
    parent: str
    child: str
    origin: tuple[float, float, float] = (0.0, 0.0, 0.0)
    axis: tuple[float, float, float] | None = None
    limits: tuple[float, float] | None = None

    def transform(self, position: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """Child frame in the parent at ``position``: ``(translation (3,) [m], quaternion (4,))``.

        The quaternion is ``(x, y, z, w)`` as in ``geometry_msgs/Quaternion``.
        """
        t = np.array(self.origin)
        quat = np.array([0.0, 0.0, 0.0, 1.0])
        if self.kind == "prismatic":
            t = t + position * np.array(self.axis)
        elif self.kind in ("revolute", "continuous"):
            s = math.sin(0.5 * position)
            quat = np.array([s * self.axis[0], s * self.axis[1], s * self.axis[2],
                             math.cos(0.5 * position)])  # fmt: skip
        return t, quat


def _write_joint(robot: ET.Element, joint: Joint) -> None:
    element = ET.SubElement(robot, "joint", name=joint.name, type=joint.kind)
    ET.SubElement(element, "parent", link=joint.parent)
    ET.SubElement(element, "child", link=joint.child)
    ET.SubElement(element, "origin", xyz=_num(*joint.origin), rpy=_num(0.0, 0.0, 0.0))
    if joint.axis is not None:
        ET.SubElement(element, "axis", xyz=_num(*joint.axis))
    if joint.limits is not None:
        # effort and velocity are required by the format; the model imposes no such limit
        ET.SubElement(element, "limit", lower=_num(joint.limits[0]), upper=_num(joint.limits[1]),
                      effort="1e9", velocity="10.0")  # fmt: skip


def stroke_limits(cylinder: CylinderParams) -> tuple[float, float]:
    """Joint angles [rad] at the cylinder's end stops, ``(lower, upper)``.

    The law of cosines of :mod:`tipover_core.cylinder_geometry` inverted at the pin-to-pin
    lengths ``retracted_length`` and ``retracted_length + stroke``, on the branch of the
    moment arm's sign over ``joint_range`` and in the turn nearest to it.
    """
    sum_sq, two_prod, theta0 = cosine_law_constants(cylinder.base_pin, cylinder.rod_pin)
    middle = 0.5 * sum(cylinder.joint_range)
    branch = math.copysign(1.0, math.sin(middle + theta0))
    angles = []
    for length in (cylinder.retracted_length, cylinder.retracted_length + cylinder.stroke):
        cos_theta = max(-1.0, min(1.0, (sum_sq - length * length) / two_prod))
        q = branch * math.acos(cos_theta) - theta0
        angles.append(q + 2.0 * math.pi * round((middle - q) / (2.0 * math.pi)))
    return min(angles), max(angles)


def joints(model: LogLoaderModel) -> tuple[Joint, ...]:
    """Every joint of the description, root first (frames in the module docstring)."""
    p = model.params
    kin = p.kinematics
    pivot_x = 0.5 * (kin.rear_offset - kin.front_offset)  # boom pivot in base_link [m]
    span = 1e3  # [m] travel of the base's prismatic joints: unbounded in the model
    down = (0.0, -1.0, 0.0)  # -y of REP-103 is +z of W: positive joint angles as q4, q5
    return (
        Joint(BASE_JOINTS[0], "prismatic", GROUND_FRAME, "base_x_link",
              axis=(1.0, 0.0, 0.0), limits=(-span, span)),
        Joint(BASE_JOINTS[1], "prismatic", "base_x_link", "base_heave_link",
              axis=(0.0, 0.0, 1.0), limits=(-span, span)),
        Joint(BASE_JOINTS[2], "continuous", "base_heave_link", BASE_FRAME, axis=(0.0, 1.0, 0.0)),
        Joint("tracks_joint", "fixed", BASE_FRAME, TRACKS_FRAME),
        Joint("imu_joint", "fixed", BASE_FRAME, IMU_FRAME,
              origin=(pivot_x + p.base.com[0], 0.0, kin.pivot_height + p.base.com[1])),
        Joint(JOINT_NAMES[0], "revolute", BASE_FRAME, BOOM_FRAME,
              origin=(pivot_x, 0.0, kin.pivot_height), axis=down,
              limits=stroke_limits(model.hydraulics.boom)),
        Joint(JOINT_NAMES[1], "revolute", BOOM_FRAME, STICK_FRAME,
              origin=(kin.boom_length, 0.0, 0.0), axis=down,
              limits=stroke_limits(model.hydraulics.stick)),
        Joint("grapple_joint", "fixed", STICK_FRAME, GRAPPLE_FRAME,
              origin=(kin.stick_length, 0.0, 0.0)),
        Joint("payload_joint", "fixed", GRAPPLE_FRAME, PAYLOAD_FRAME),
    )  # fmt: skip


def urdf(model: LogLoaderModel, name: str = "log_loader") -> str:
    """The URDF (XML text) of ``model``'s machine; frames and joints in the module docstring."""
    p = model.params
    kin = p.kinematics
    pivot_x = 0.5 * (kin.rear_offset - kin.front_offset)  # boom pivot in base_link [m]
    all_joints = joints(model)
    robot = ET.Element("robot", name=name)
    links = {GROUND_FRAME: ET.SubElement(robot, "link", name=GROUND_FRAME)}
    for joint in all_joints:
        links[joint.child] = ET.SubElement(robot, "link", name=joint.child)
    base = links[BASE_FRAME]
    _inertial(base, p.base.mass, p.base.inertia, pivot_x + p.base.com[0],
              kin.pivot_height + p.base.com[1])  # fmt: skip
    upper = max(kin.pivot_height - _TRACK_HEIGHT, 0.1)
    _box(base, (kin.edge_distance, _BODY_WIDTH, upper), 0.0, 0.0, _TRACK_HEIGHT + upper / 2)
    for side in (1.0, -1.0):
        _box(links[TRACKS_FRAME], (kin.edge_distance, _TRACK_WIDTH, _TRACK_HEIGHT),
             0.0, side * _TRACK_GAUGE / 2, _TRACK_HEIGHT / 2)  # fmt: skip
    _body_inertial(links[BOOM_FRAME], p.boom, kin.boom_length)
    _box(links[BOOM_FRAME], (kin.boom_length, 0.4, 0.4), kin.boom_length / 2, 0.0, 0.0)
    _body_inertial(links[STICK_FRAME], p.stick, kin.stick_length)
    _box(links[STICK_FRAME], (kin.stick_length, 0.3, 0.3), kin.stick_length / 2, 0.0, 0.0)
    _box(links[GRAPPLE_FRAME], (0.5, 0.5, 0.5), 0.0, 0.0, -0.25)
    # a point mass: zero inertia about its own centre
    _inertial(links[PAYLOAD_FRAME], p.payload_mass, 0.0, 0.0, 0.0)
    for joint in all_joints:
        _write_joint(robot, joint)
    ET.indent(robot)
    return '<?xml version="1.0"?>\n' + ET.tostring(robot, encoding="unicode") + "\n"


def base_pose(model: LogLoaderModel, q: np.ndarray, phase: int) -> tuple[float, float, float]:
    """``base_link``'s planar pose in ``odom``: ``(x [m], heave [m], pitch [rad])``.

    Args:
        model: the machine.
        q: joint coordinates (5,) [m, m, rad, rad, rad] (:mod:`tipover_core.frames`).
        phase: 1 (pivot on the rear edge A) or 2 (pivot on the front edge B); the rigid
            model's phase 0 moves like 1.

    ``x`` and ``heave`` are those of the middle of the edges; pitch is REP-103's, ``-q3``.
    """
    half = 0.5 * model.params.kinematics.edge_distance
    sign = -1.0 if phase == PHASE_FRONT else 1.0  # from the pivot edge towards the middle
    x = q[Q1] + sign * half * math.cos(q[Q3])
    heave = q[Q2] + sign * half * math.sin(q[Q3])
    return float(x), float(heave), -float(q[Q3])


def joint_positions(model: LogLoaderModel, q: np.ndarray, phase: int) -> dict[str, float]:
    """Positions of every movable URDF joint for the model state ``(q, phase)``.

    Returns:
        ``{joint name: position}``: the base joints of :func:`base_pose` [m, m, rad] and
        ``boom_joint`` = ``q4``, ``stick_joint`` = ``q5`` [rad].
    """
    pose = base_pose(model, q, phase)
    return {
        **dict(zip(BASE_JOINTS, pose, strict=True)),
        JOINT_NAMES[0]: float(q[Q4]),
        JOINT_NAMES[1]: float(q[Q5]),
    }


class PivotTrack:
    """The model state ``q`` rebuilt from the base's published state, pivot by pivot.

    ``BaseState`` gives the edges' heights and the pitch but not the horizontal position. The
    model holds the pivot edge's ``x`` (``q1``) fixed and moves it to the other edge when the
    phase changes (:func:`tipover_core.phases.map_pivot`); this does the same on the samples it
    is given, from ``q1 = 0`` in phase 1 (the simulator's start). At a switch it uses the pitch
    of the first sample of the new phase, which the model switched at a little earlier: the
    new pivot's ``x`` is then off by about ``l3 · sin(q3) · Δq3`` (sub-millimetre at the
    rates seen).

    Args:
        model: the machine.
    """

    def __init__(self, model: LogLoaderModel) -> None:
        """Start on the rear edge at ``x = 0``."""
        self._l3 = model.params.kinematics.edge_distance
        self.phase = PHASE_REAR
        self.pivot_x = 0.0
        """``q1``: x of the current pivot edge in ``odom`` [m]."""

    def q(self, phase: int, pitch: float, rear_height: float, front_height: float,
          q4: float, q5: float) -> tuple[np.ndarray, int]:  # fmt: skip
        """The model state for one sample.

        Args:
            phase: ``BaseState.phase`` (0 rigid and grounded, moving like 1; 1 or 2).
            pitch: ``BaseState.pitch``, REP-103 [rad] (nose down positive).
            rear_height: height of the rear edge A [m].
            front_height: height of the front edge B [m].
            q4: boom joint position [rad].
            q5: stick joint position [rad].

        Returns:
            ``(q (5,), kinematic phase 1 or 2)``.
        """
        kin_phase = PHASE_FRONT if phase == PHASE_FRONT else PHASE_REAR
        q3 = -pitch
        if kin_phase != self.phase:
            sign = 1.0 if kin_phase == PHASE_FRONT else -1.0
            self.pivot_x += sign * self._l3 * math.cos(q3)
            self.phase = kin_phase
        height = front_height if kin_phase == PHASE_FRONT else rear_height
        return np.array([self.pivot_x, height, q3, q4, q5]), kin_phase
