"""``visualization_msgs/MarkerArray`` of the machine's stability, for RViz and Foxglove.

One array per published ``StabilityMargin`` (namespace ``tipover``, ids :data:`IDS`):

``rear_edge``, ``front_edge``
    The support edges A and B as cylinders across the tracks, in ``base_link`` (x = ∓l3/2,
    z = 0: its origin is the middle of the edges), coloured by that edge's moment-margin
    fraction: green at 1 (nothing overturns), red at 0 (tipping), clamped outside.
``com``, ``zmp``
    Ground projections (z = 0 in ``odom``) of the total mass centre (from the model at the
    published joint and base state) and of the ZMP (``zmp_x`` along the ground from the rear
    edge A). A ZMP that is undefined (NaN) deletes its sphere.
``ghost``
    The base's body as the URDF draws it, translucent, pitched to the worst predicted
    branch's peak pitch (``predicted_peak_pitch``) about the edge it would pivot on (front B
    for nose down, rear A for nose up), in ``odom``. Deleted when no prediction was made.

Frames: :mod:`tipover_core.description` (``odom`` and ``base_link`` are frames of the URDF).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point, Pose, Quaternion, Vector3
from std_msgs.msg import ColorRGBA, Header
from visualization_msgs.msg import Marker, MarkerArray

from tipover_core import description
from tipover_core.model import LogLoaderModel
from tipover_msgs_sim.msg import StabilityMargin

NAMESPACE = "tipover"
IDS = {"rear_edge": 0, "front_edge": 1, "com": 2, "zmp": 3, "ghost": 4}
"""Marker id of each drawn item (namespace :data:`NAMESPACE`)."""

EDGE_DIAMETER = 0.15  # [m] visual only
SPHERE_DIAMETER = 0.3  # [m] visual only
GHOST_ALPHA = 0.35  # [1] opacity of the ghost


def margin_colour(fraction: float) -> ColorRGBA:
    """Green (1: nothing overturns) to red (0: tipping), linear, clamped; NaN is grey."""
    if math.isnan(fraction):
        return ColorRGBA(r=0.5, g=0.5, b=0.5, a=1.0)
    f = min(1.0, max(0.0, fraction))
    return ColorRGBA(r=1.0 - f, g=f, b=0.0, a=1.0)


def _about_y(angle: float) -> Quaternion:
    """Rotation by ``angle`` [rad] about +y (REP-103 pitch, nose down positive)."""
    return Quaternion(x=0.0, y=math.sin(0.5 * angle), z=0.0, w=math.cos(0.5 * angle))


def _rot_y(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


@dataclass(frozen=True)
class BaseBox:
    """The base body's box visual in ``base_link``: centre (3,) [m] and size (3,) [m]."""

    centre: tuple[float, float, float]
    size: tuple[float, float, float]

    @classmethod
    def from_urdf(cls, urdf: str) -> BaseBox:
        """The (first) box visual of ``base_link`` in the URDF text."""
        link = ET.fromstring(urdf).find(f"link[@name='{description.BASE_FRAME}']")
        visual = link.find("visual")
        centre = tuple(float(v) for v in visual.find("origin").get("xyz").split())
        size = tuple(float(v) for v in visual.find("geometry/box").get("size").split())
        return cls(centre, size)  # type: ignore[arg-type]


class MarkerBuilder:
    """Builds the marker array of one margin for one machine (items in the module docstring).

    Args:
        model: the machine (edge distance, masses for the mass centre).
        urdf: its URDF text (the ghost's box).
        track_width: length of the edge cylinders across the machine [m].
    """

    def __init__(self, model: LogLoaderModel, urdf: str, track_width: float = 2.8) -> None:
        """Keep the geometry the markers need."""
        self._model = model
        self._half = 0.5 * model.params.kinematics.edge_distance
        self._box = BaseBox.from_urdf(urdf)
        self._width = track_width

    def _marker(self, key: str, stamp: Time, frame: str, kind: int) -> Marker:
        return Marker(header=Header(stamp=stamp, frame_id=frame), ns=NAMESPACE, id=IDS[key],
                      type=kind, action=Marker.ADD)  # fmt: skip

    def _deleted(self, key: str, stamp: Time, frame: str) -> Marker:
        return Marker(header=Header(stamp=stamp, frame_id=frame), ns=NAMESPACE, id=IDS[key],
                      action=Marker.DELETE)  # fmt: skip

    def _edge(self, key: str, x: float, fraction: float, stamp: Time) -> Marker:
        m = self._marker(key, stamp, description.BASE_FRAME, Marker.CYLINDER)
        # a cylinder's axis is its z: turned onto y, across the tracks
        half = math.sqrt(0.5)
        m.pose = Pose(position=Point(x=x, y=0.0, z=0.0),
                      orientation=Quaternion(x=half, y=0.0, z=0.0, w=half))  # fmt: skip
        m.scale = Vector3(x=EDGE_DIAMETER, y=EDGE_DIAMETER, z=self._width)
        m.color = margin_colour(fraction)
        return m

    def _sphere(self, key: str, x: float, colour: ColorRGBA, stamp: Time) -> Marker:
        m = self._marker(key, stamp, description.GROUND_FRAME, Marker.SPHERE)
        m.pose = Pose(position=Point(x=x, y=0.0, z=0.0), orientation=Quaternion(w=1.0))
        m.scale = Vector3(x=SPHERE_DIAMETER, y=SPHERE_DIAMETER, z=SPHERE_DIAMETER)
        m.color = colour
        return m

    def ghost_pose(self, q: np.ndarray, phase: int, pitch: float) -> Pose:
        """Pose in ``odom`` of the base box pitched to ``pitch`` [rad, REP-103] about its pivot.

        The pivot is the front edge B for ``pitch`` nose down of the present pitch, else the
        rear edge A; it stays where it is now.
        """
        x, heave, now = description.base_pose(self._model, q, phase)
        origin, rot_now, rot = np.array([x, 0.0, heave]), _rot_y(now), _rot_y(pitch)
        edge = np.array([self._half if pitch > now else -self._half, 0.0, 0.0])
        pivot = origin + rot_now @ edge
        centre = pivot + rot @ (np.array(self._box.centre) - edge)
        return Pose(position=Point(x=float(centre[0]), y=float(centre[1]), z=float(centre[2])),
                    orientation=_about_y(pitch))  # fmt: skip

    def build(self, margin: StabilityMargin, q: np.ndarray, phase: int) -> MarkerArray:
        """The markers of ``margin`` at the model state ``(q (5,), phase 1 or 2)``."""
        stamp = margin.header.stamp
        com_x = float(self._model.com(q, phase)[0])
        markers = [
            self._edge("rear_edge", -self._half, margin.moment_margin_rear_fraction, stamp),
            self._edge("front_edge", self._half, margin.moment_margin_front_fraction, stamp),
            self._sphere("com", com_x, ColorRGBA(r=0.1, g=0.3, b=1.0, a=1.0), stamp),
        ]
        if math.isfinite(margin.zmp_x):
            zmp_x = float(self._model.edges(q, phase)[0, 0]) + margin.zmp_x
            markers.append(self._sphere("zmp", zmp_x, ColorRGBA(r=1.0, g=0.0, b=1.0, a=1.0), stamp))
        else:
            markers.append(self._deleted("zmp", stamp, description.GROUND_FRAME))
        if margin.branch == StabilityMargin.BRANCH_NONE:
            markers.append(self._deleted("ghost", stamp, description.GROUND_FRAME))
        else:
            ghost = self._marker("ghost", stamp, description.GROUND_FRAME, Marker.CUBE)
            ghost.pose = self.ghost_pose(q, phase, margin.predicted_peak_pitch)
            ghost.scale = Vector3(x=self._box.size[0], y=self._box.size[1], z=self._box.size[2])
            colour = margin_colour(margin.predicted_min_margin)
            colour.a = GHOST_ALPHA
            ghost.color = colour
            markers.append(ghost)
        return MarkerArray(markers=markers)
