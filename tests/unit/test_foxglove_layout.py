"""The Foxglove layout (docs/foxglove/tipover_layout.json) names only topics and fields that exist.

Topics: every one the layout names is in the example bags (``bags/*``) or published by the live
graph's nodes (the project topics, and the state publisher's publishers as it creates them).
Fields: every message path ``/topic.field.field`` resolves in the topic's message definition.
"""

from __future__ import annotations

import importlib
import json
from collections.abc import Iterator
from pathlib import Path

import pytest

pytestmark = pytest.mark.ros  # message definitions and the state publisher need ROS

REPO = Path(__file__).resolve().parents[2]
LAYOUT = REPO / "docs/foxglove/tipover_layout.json"
PATH_KEYS = ("path", "topicPath", "value")  # a message path: /topic.field...
TOPIC_KEYS = ("topic",)  # a bare topic name


def _walk(node: object) -> Iterator[tuple[str, object]]:
    if isinstance(node, dict):
        for key, value in node.items():
            yield key, value
            yield from _walk(value)
    elif isinstance(node, list):
        for value in node:
            yield from _walk(value)


def _named(layout: dict) -> tuple[set[str], set[tuple[str, tuple[str, ...]]]]:
    """``(topics, {(topic, field path)})`` that the layout's panels name."""
    topics, paths = set(), set()
    for key, value in _walk(layout["configById"]):
        if key in TOPIC_KEYS and isinstance(value, str):
            topics.add(value)
        elif key in PATH_KEYS and isinstance(value, str) and value.startswith("/"):
            topic, *fields = value.split(".")
            topics.add(topic)
            paths.add((topic, tuple(fields)))
        elif key == "topics" and isinstance(value, dict):  # the 3-D panel's topic settings
            topics.update(value)
    return topics, paths


def _message_class(type_name: str) -> type:
    """``pkg/msg/Name`` or ``pkg/Name`` -> the generated Python class."""
    package, *_, name = type_name.split("/")
    return getattr(importlib.import_module(f"{package}.msg"), name)


def _bag_topics() -> dict[str, str]:
    from tipover_predictor.bags.reader import BagReader

    types = {}
    for bag in sorted(p for p in (REPO / "bags").iterdir() if p.is_dir()):
        with BagReader(bag) as r:
            types |= {name: info.msgtype for name, info in r.topics.items()}
    return types


@pytest.fixture
def live_topics(ros_context) -> dict[str, str]:
    """Topic -> type of the live graph: the project topics and the state publisher's."""
    from tipover_predictor.bags.topics import PROJECT_TOPICS
    from tipover_sim.state_publisher import StatePublisherNode

    node = StatePublisherNode(context=ros_context)
    try:
        published = {p.topic_name: p.msg_type for p in node.publishers}
    finally:
        node.destroy_node()
    types = {name: msgtype for name, (msgtype, _) in PROJECT_TOPICS.items()}
    for name, cls in published.items():
        types[name] = f"{cls.__module__.split('.')[0]}/msg/{cls.__name__}"
    return types


@pytest.fixture(scope="module")
def layout() -> dict:
    return json.loads(LAYOUT.read_text())


def test_the_layout_has_the_panels_it_claims(layout):
    kinds = {panel_id.split("!")[0] for panel_id in layout["configById"]}
    assert {"3D", "Plot", "Indicator", "StateTransitions", "RawMessages"} <= kinds
    layers = layout["configById"]["3D!machine"]["layers"].values()
    assert {"layerId": "foxglove.Urdf", "topic": "/robot_description"}.items() <= next(
        layer for layer in layers if layer["layerId"] == "foxglove.Urdf").items()  # fmt: skip

    def leaves(node: object) -> Iterator[str]:
        if isinstance(node, str):
            yield node
        else:
            yield from leaves(node["first"])
            yield from leaves(node["second"])

    assert sorted(leaves(layout["layout"])) == sorted(layout["configById"])


def test_every_named_topic_exists_in_the_bags_or_the_live_graph(layout, live_topics):
    topics, _ = _named(layout)
    known = _bag_topics() | live_topics
    assert {"/robot_description", "/tipover/markers", "/tipover/alert", "/tipover/margin"} <= topics
    assert topics <= set(known), sorted(topics - set(known))


def test_every_field_path_exists_in_its_message_definition(layout, live_topics):
    _, paths = _named(layout)
    known = _bag_topics() | live_topics
    assert paths
    for topic, fields in paths:
        cls = _message_class(known[topic])
        for field in fields:
            types = cls.get_fields_and_field_types()
            assert field in types, f"{topic}: {cls.__name__} has no field {field!r}"
            if "/" in types[field]:
                cls = _message_class(types[field])


def test_a_field_that_does_not_exist_is_caught(live_topics):
    """The check above could fail: a misspelt field is not found."""
    from tipover_msgs_sim.msg import StabilityMargin

    assert "predicted_min_margin" in StabilityMargin.get_fields_and_field_types()
    assert "predicted_margin_min" not in StabilityMargin.get_fields_and_field_types()
