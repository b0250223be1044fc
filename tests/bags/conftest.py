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
