"""The stability markers (tipover_sim.markers): colours, positions and the ghost's pose."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tipover_core import description
from tipover_core.model import LogLoaderModel

pytestmark = pytest.mark.ros  # needs the built messages


@pytest.fixture(scope="module")
def model() -> LogLoaderModel:
    return LogLoaderModel()


@pytest.fixture(scope="module")
def builder(model):
    from tipover_sim.markers import MarkerBuilder

    return MarkerBuilder(model, description.urdf(model))


def _margin(**fields):
    from tipover_msgs_sim.msg import StabilityMargin

    defaults = dict(moment_margin_rear_fraction=0.8, moment_margin_front_fraction=0.3,
                    zmp_x=1.5, branch=StabilityMargin.BRANCH_HOLD, predicted_peak_pitch=0.02,
                    predicted_min_margin=0.2)  # fmt: skip
    return StabilityMargin(**{**defaults, **fields})


Q = np.array([0.0, 0.45, 0.0, 0.9, -2.2])


@pytest.mark.parametrize(("fraction", "rgb"),
                         [(1.0, (0.0, 1.0)), (0.0, (1.0, 0.0)), (0.25, (0.75, 0.25)),
                          (1.7, (0.0, 1.0)), (-0.4, (1.0, 0.0))])  # fmt: skip
def test_margin_colour_runs_green_to_red_and_clamps(fraction, rgb):
    from tipover_sim.markers import margin_colour

    c = margin_colour(fraction)
    assert (c.r, c.g, c.b, c.a) == pytest.approx((*rgb, 0.0, 1.0))


def test_edges_com_and_zmp(builder, model):
    from visualization_msgs.msg import Marker

    from tipover_sim.markers import IDS

    by_id = {m.id: m for m in builder.build(_margin(), Q, 1).markers}
    half = 0.5 * model.params.kinematics.edge_distance
    rear, front = by_id[IDS["rear_edge"]], by_id[IDS["front_edge"]]
    assert rear.header.frame_id == front.header.frame_id == description.BASE_FRAME
    assert (rear.pose.position.x, front.pose.position.x) == (-half, half)
    assert (rear.color.g, front.color.g) == pytest.approx((0.8, 0.3))
    com, zmp = by_id[IDS["com"]], by_id[IDS["zmp"]]
    assert com.header.frame_id == zmp.header.frame_id == description.GROUND_FRAME
    assert com.pose.position.x == pytest.approx(model.com(Q, 1)[0])
    assert (com.pose.position.z, zmp.pose.position.z) == (0.0, 0.0)  # ground projections
    assert zmp.pose.position.x == pytest.approx(model.edges(Q, 1)[0, 0] + 1.5)
    assert all(m.action == Marker.ADD for m in by_id.values())


def test_an_undefined_zmp_and_no_prediction_delete_their_markers(builder):
    from visualization_msgs.msg import Marker

    from tipover_msgs_sim.msg import StabilityMargin
    from tipover_sim.markers import IDS

    margin = _margin(zmp_x=math.nan, branch=StabilityMargin.BRANCH_NONE)
    by_id = {m.id: m for m in builder.build(margin, Q, 1).markers}
    assert by_id[IDS["zmp"]].action == by_id[IDS["ghost"]].action == Marker.DELETE
    assert by_id[IDS["com"]].action == Marker.ADD


def test_the_ghost_at_the_present_pitch_is_the_base_box(builder, model):
    """Pitched to where the base is, the ghost is the URDF's base box at the present pose."""
    q = np.array([0.0, 0.45, 0.03, 0.9, -2.2])
    box = builder._box
    x, heave, pitch = description.base_pose(model, q, 1)
    c, s = math.cos(pitch), math.sin(pitch)
    cx, _, cz = box.centre
    pose = builder.ghost_pose(q, 1, pitch)
    assert (pose.position.x, pose.position.z) == pytest.approx(
        (x + c * cx + s * cz, heave - s * cx + c * cz)
    )
    assert pose.orientation.y == pytest.approx(math.sin(pitch / 2))


@pytest.mark.parametrize("phase", [1, 2])
def test_the_ghost_turns_about_the_pivot_edge_which_stays_put(builder, model, phase):
    """Nose down turns about the front edge B, nose up about the rear edge A."""
    q = np.array([0.0, 0.45, 0.0, 0.9, -2.2])
    x, heave, _ = description.base_pose(model, q, phase)
    half = 0.5 * model.params.kinematics.edge_distance
    for target, edge_x in ((0.2, half), (-0.2, -half)):
        pose = builder.ghost_pose(q, phase, target)
        c, s = math.cos(target), math.sin(target)
        cx, _, cz = builder._box.centre
        # the box centre seen from the edge, rotated back: as in base_link
        dx, dz = pose.position.x - (x + edge_x), pose.position.z - heave
        assert (c * dx - s * dz, s * dx + c * dz) == pytest.approx((cx - edge_x, cz), abs=1e-12)
