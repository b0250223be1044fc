"""The generated URDF against the model, read back by a real URDF library (yourdfpy)."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest
import yourdfpy

from tipover_core import description
from tipover_core.cylinder_geometry import cosine_law_constants, length_and_arm
from tipover_core.model import LogLoaderModel
from tipover_core.planar import body_positions

TOL = 1e-9
BODY_LINKS = ("base_link", "boom_link", "stick_link", "payload_link")
"""URDF links carrying the model's bodies, in the order of ``planar.body_positions``."""


def _load(model: LogLoaderModel, tmp_path) -> yourdfpy.URDF:
    path = tmp_path / "machine.urdf"
    path.write_text(description.urdf(model))
    return yourdfpy.URDF.load(str(path), load_meshes=False, build_collision_scene_graph=False)


def _to_rep103(p_w: np.ndarray) -> np.ndarray:
    """A point of the plane W in odom (REP-103): (x, y)_W -> (x, 0, y)."""
    return np.array([p_w[0], 0.0, p_w[1]])


def _random_states(n: int, seed: int) -> list[tuple[np.ndarray, int]]:
    rng = np.random.default_rng(seed)
    states = []
    for _ in range(n):
        q = np.array([rng.uniform(-3, 3), rng.uniform(0.2, 0.6), rng.uniform(-0.5, 0.5),
                      rng.uniform(-0.9, 1.1), rng.uniform(-2.6, -0.35)])  # fmt: skip
        states.append((q, int(rng.integers(1, 3))))
    return states


def _model_points(model: LogLoaderModel, q: np.ndarray, phase: int) -> dict[str, np.ndarray]:
    """Boom pivot, boom–stick joint, grapple and base mass centre in W, from the model."""
    pos = np.empty((4, 2))
    body_positions(model.mp, q, phase, pos)
    kin = model.params.kinematics
    pivot = q[:2]
    a3 = kin.rear_offset if phase == 1 else -kin.front_offset
    c3, s3 = math.cos(q[2]), math.sin(q[2])
    boom_pivot = pivot + np.array([c3 * a3 - s3 * kin.pivot_height,
                                   s3 * a3 + c3 * kin.pivot_height])  # fmt: skip
    t4 = q[2] + q[3]
    stick_joint = boom_pivot + kin.boom_length * np.array([math.cos(t4), math.sin(t4)])
    return {"boom_link": boom_pivot, "stick_link": stick_joint, "grapple_link": pos[3],
            "imu_link": pos[0]}  # fmt: skip


@pytest.fixture(scope="module")
def model() -> LogLoaderModel:
    return LogLoaderModel()


def test_forward_kinematics_puts_the_links_where_the_model_does(model, tmp_path):
    robot = _load(model, tmp_path)
    for q, phase in _random_states(50, seed=1):
        robot.update_cfg(description.joint_positions(model, q, phase))
        for link, p_w in _model_points(model, q, phase).items():
            origin = robot.get_transform(link, "odom")[:3, 3]
            np.testing.assert_allclose(origin, _to_rep103(p_w), rtol=0, atol=TOL, err_msg=link)


def test_every_mass_centre_and_the_total_one_are_the_models(model, tmp_path):
    robot = _load(model, tmp_path)
    masses = [model.params.base.mass, model.params.boom.mass, model.params.stick.mass,
              model.params.payload_mass]  # fmt: skip
    for q, phase in _random_states(20, seed=2):
        robot.update_cfg(description.joint_positions(model, q, phase))
        pos = np.empty((4, 2))
        body_positions(model.mp, q, phase, pos)
        total = np.zeros(3)
        for link, p_w in zip(BODY_LINKS, pos, strict=True):
            inertial = robot.link_map[link].inertial
            com = (robot.get_transform(link, "odom") @ inertial.origin)[:3, 3]
            np.testing.assert_allclose(com, _to_rep103(p_w), rtol=0, atol=TOL, err_msg=link)
            total += inertial.mass * com
        np.testing.assert_allclose(total / model.params.total_mass,
                                   _to_rep103(masses @ pos / model.params.total_mass),
                                   rtol=0, atol=TOL)  # fmt: skip


def test_masses_and_planar_inertias_are_the_models(tmp_path):
    model = LogLoaderModel(payload_mass=3210.0)
    robot = _load(model, tmp_path)
    p = model.params
    links = robot.link_map
    inertial = {name: links[name].inertial for name in links if links[name].inertial is not None}
    assert set(inertial) == set(BODY_LINKS)
    assert sum(i.mass for i in inertial.values()) == pytest.approx(p.total_mass, abs=TOL)
    for link, body in zip(BODY_LINKS[:3], (p.base, p.boom, p.stick), strict=True):
        assert inertial[link].mass == body.mass
        # the model's moment is about the plane's normal: REP-103's y
        assert inertial[link].inertia[1, 1] == body.inertia
        np.testing.assert_array_equal(inertial[link].origin[:3, :3], np.eye(3))
    assert inertial["payload_link"].mass == 3210.0
    np.testing.assert_array_equal(inertial["payload_link"].inertia, np.zeros((3, 3)))


def test_base_link_sits_at_the_middle_of_the_edges_at_the_published_heave_and_pitch(
    model, tmp_path
):
    robot = _load(model, tmp_path)
    for q, phase in _random_states(20, seed=3):
        robot.update_cfg(description.joint_positions(model, q, phase))
        pose = robot.get_transform("base_link", "odom")
        rear, front = model.edge_heights(q, phase)
        assert pose[2, 3] == pytest.approx(0.5 * (rear + front), abs=TOL)
        # REP-103 pitch about +y is -q3: the x axis' vertical component is -sin(pitch)
        assert pose[2, 0] == pytest.approx(math.sin(q[2]), abs=TOL)


def test_imu_link_is_fixed_at_the_base_mass_centre(model, tmp_path):
    robot = _load(model, tmp_path)
    q, phase = _random_states(1, seed=4)[0]
    robot.update_cfg(description.joint_positions(model, q, phase))
    np.testing.assert_array_equal(robot.get_transform("imu_link", "base_link")[:3, :3], np.eye(3))
    joint = robot.joint_map["imu_joint"]
    assert joint.type == "fixed"
    np.testing.assert_array_equal(joint.origin[:3, 3],
                                  robot.link_map["base_link"].inertial.origin[:3, 3])  # fmt: skip


def test_joint_transforms_compose_like_the_library(model, tmp_path):
    """The transforms the state publisher sends (/tf) against yourdfpy's forward kinematics."""
    robot = _load(model, tmp_path)
    for q, phase in _random_states(10, seed=5):
        positions = description.joint_positions(model, q, phase)
        robot.update_cfg(positions)
        for joint in description.joints(model):
            t, quat = joint.transform(positions.get(joint.name, 0.0))
            expected = robot.get_transform(joint.child, joint.parent)
            np.testing.assert_allclose(t, expected[:3, 3], rtol=0, atol=TOL)
            x, y, z, w = quat
            rotation = np.array([
                [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
            ])  # fmt: skip
            np.testing.assert_allclose(rotation, expected[:3, :3], rtol=0, atol=TOL)


def test_joint_limits_are_the_cylinders_end_stops(model):
    for name, cylinder in (("boom_joint", model.hydraulics.boom),
                           ("stick_joint", model.hydraulics.stick)):  # fmt: skip
        joint = next(j for j in description.joints(model) if j.name == name)
        lower, upper = joint.limits
        assert lower < cylinder.joint_range[0] and cylinder.joint_range[1] < upper
        consts = cosine_law_constants(cylinder.base_pin, cylinder.rod_pin)
        lengths = sorted(length_and_arm(*consts, angle)[0] for angle in (lower, upper))
        assert lengths[0] == pytest.approx(cylinder.retracted_length, abs=TOL)
        assert lengths[1] == pytest.approx(cylinder.retracted_length + cylinder.stroke, abs=TOL)


def test_pivot_track_follows_the_models_pivot_through_a_switch(model):
    """The state rebuilt from base-state fields equals the model's q, also after a phase switch."""
    from tipover_core.phases import map_pivot

    track = description.PivotTrack(model)
    q = np.array([0.0, 0.45, 0.01, 0.6, -1.8])
    for phase in (1, 2, 1):
        if phase != track.phase:
            map_pivot(model.mp, q, np.zeros(5), track.phase)
        rear, front = model.edge_heights(q, phase)
        rebuilt, kin_phase = track.q(phase, -q[2], rear, front, q[3], q[4])
        assert kin_phase == phase
        np.testing.assert_allclose(rebuilt, q, rtol=0, atol=TOL)


def test_the_text_is_well_formed_urdf_with_the_joint_state_names(model):
    root = ET.fromstring(description.urdf(model))
    assert root.tag == "robot"
    names = {j.get("name") for j in root.iter("joint")}
    assert {"boom_joint", "stick_joint", *description.BASE_JOINTS} <= names


def test_cli_describe_prints_the_scenarios_machine(capsys):
    from tipover_core.scenarios import load_scenario
    from tipover_predictor.cli import main

    assert main(["describe", "--scenario", "pick_and_place", "--payload-kg", "1234.5"]) == 0
    text = capsys.readouterr().out
    expected = load_scenario("pick_and_place").model(payload_mass=1234.5)
    assert text == description.urdf(expected)
    payload = ET.fromstring(text).find("link[@name='payload_link']/inertial/mass")
    assert float(payload.get("value")) == 1234.5
