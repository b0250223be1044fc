"""Fixtures of the bag tests (helpers in ``bag_helpers.py``)."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest
from node_processes import Processes


@pytest.fixture
def processes(tmp_path: Path) -> Iterator[Processes]:
    """Node processes of one test, all stopped afterwards."""
    p = Processes(tmp_path)
    try:
        yield p
    finally:
        p.stop_all()


@pytest.fixture(scope="session")
def short_bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A 3 s pick-and-place bag made offline (2 s of script after 1 s of rest)."""
    from tipover_predictor.bags.make_bags import make_bag

    return make_bag(tmp_path_factory.mktemp("bags") / "short", "pick_and_place", duration_s=3.0)


@pytest.fixture(scope="session")
def small_bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A 1.2 s pick-and-place bag in chunks of 0.1 s (12 chunks, 571 messages): damage tests."""
    from tipover_predictor.bags.make_bags import make_bag
    from tipover_predictor.bags.reader import BagReader
    from tipover_predictor.bags.writer import BagWriter

    base = tmp_path_factory.mktemp("small")
    src = make_bag(base / "src", "pick_and_place", duration_s=1.2)
    with BagReader(src) as r, BagWriter(base / "small", flush_s=0.1) as w:
        for name, t in r.topics.items():
            w.add_topic(name, t.msgtype, t.offered_qos)
        for m in r.messages():
            w.write(m.topic, m.data, m.log_ns)
    return base / "small"
