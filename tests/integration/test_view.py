"""``tipover view`` in a real headless browser (Debian's Chromium) beside the running nodes.

Simulator, predictor, scenario player and the view run as processes on this run's domain; the
page is loaded in Chromium (``tests/chromium.py``) and read from its DOM: what the operator
sees. Waits poll with generous timeouts and then check the state; the time the page took to
show STALE is printed, not asserted (run with ``-s`` to see it).

With ``TIPOVER_VIEW_SCREENSHOT=PATH`` the test that follows the predictor also saves the page
as a PNG once the rear edge has lifted by ``SCREENSHOT_LIFT_M`` (``scripts/screenshot_view.sh``
makes ``docs/operator_view.png`` that way).
"""

from __future__ import annotations

import json
import os
import re
import time
import urllib.request
from collections import defaultdict
from pathlib import Path

import pytest
from chromium import Chromium, chromium_path

from tipover_core.alerts import AlertLevel
from tipover_core.model import LogLoaderModel
from tipover_core.scenarios import load_scenario

pytestmark = [pytest.mark.ros, pytest.mark.slow]

READY_TIMEOUT_S = 120.0  # first valid margin on the page (numba compiles on a cold cache)
STALE_TIMEOUT_S = 10.0  # generous: the page's rule is 0.5 s
SCREENSHOT_LIFT_M = 0.05  # the screenshot waits for the rear edge this high above rest [m]
SCENARIO = "pick_and_place"  # lifts the rear edge: the page goes OK -> WARNING -> DANGER

# What the operator sees, read from the DOM (the body's data attributes carry the raw values
# of the margin on screen, so they can be matched to the published message).
PAGE = """({
  level: document.getElementById("level").textContent,
  reason: document.getElementById("reason").textContent,
  minMarginText: document.getElementById("min-margin").textContent,
  bodyLevel: document.body.dataset.level,
  stamp: document.body.dataset.stamp || null,
  minMargin: document.body.dataset.minMargin || null,
})"""


@pytest.fixture
def browser(tmp_path: Path):
    if chromium_path() is None:
        message = "chromium not installed (scripts/setup.sh installs it)"
        if os.environ.get("TIPOVER_REQUIRE_ROS") == "1":
            pytest.fail(message)
        pytest.skip(message)
    (tmp_path / "profile").mkdir()
    b = Chromium(tmp_path / "profile", tmp_path / "chromium.log")
    try:
        yield b
    finally:
        b.close()


def _start_view(launch, *args: str) -> str:
    """Start ``tipover view [args]`` on a free port; its URL once it serves."""
    proc = launch.start("view", "tipover_predictor", "view", "--port", "0", *args)
    deadline = time.monotonic() + 60.0
    while time.monotonic() < deadline and proc.poll() is None:
        found = re.search(r"tipover view: (http://\S+)", launch.log("view"))
        if found:
            return found.group(1)
        time.sleep(0.1)
    raise AssertionError(f"tipover view did not start\n{launch.logs()}")


def _stamp_ns(msg) -> str:
    return str(msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec)


def test_without_a_predictor_the_page_shows_stale_and_why(launch, browser):
    browser.open(_start_view(launch))
    page = browser.wait_for(f"(p => p.reason.includes('no margin') && p)({PAGE})", 30.0)
    assert page is not None, f"{browser.evaluate(PAGE)}\n{launch.logs()}"
    assert page["level"] == page["bodyLevel"] == "STALE"
    assert "no margin received yet" in page["reason"]


def test_the_view_listens_in_its_namespace(launch, probe):
    """Margin, joint state and base state under ``--namespace`` reach the state the page gets."""
    from sensor_msgs.msg import JointState

    from tipover_msgs_sim.msg import BaseState, StabilityMargin
    from tipover_ros import qos

    url = _start_view(launch, "--namespace", "/loader7")
    node = probe.node
    margin = StabilityMargin(level=StabilityMargin.LEVEL_CAUTION, predicted_min_margin=0.2)
    joints = JointState(name=["boom_joint", "stick_joint"], position=[0.6, -1.8])
    base = BaseState(pitch=0.01, rear_edge_height=0.47)
    pubs = [
        (node.create_publisher(type(msg), f"/loader7/{topic}", qos.STATE), msg)
        for topic, msg in (("tipover/margin", margin), ("joint_states", joints),
                           ("base/state", base))
    ]  # fmt: skip

    def state() -> dict:
        with urllib.request.urlopen(f"{url}state.json", timeout=10) as response:
            return json.load(response)

    deadline = time.monotonic() + 30.0
    snap = state()
    while time.monotonic() < deadline and (snap["margin"] is None or snap["side_view"] is None):
        for pub, msg in pubs:
            pub.publish(msg)
        probe.spin_for(0.1)
        snap = state()
    assert snap["margin"] is not None, f"no margin reached the view\n{launch.logs()}"
    assert snap["margin"]["level"] == AlertLevel.CAUTION
    assert snap["margin"]["predicted_min_margin"] == 0.2
    assert snap["side_view"] is not None, "no joint state or base state reached the view"
    assert snap["side_view"]["base"][0] == [0.0, 0.47]


def test_the_page_follows_the_predictor_and_shows_stale_when_it_stops(launch, probe, browser):
    from tipover_msgs_sim.msg import BaseState, StabilityMargin
    from tipover_ros import qos

    margins = probe.record(StabilityMargin, "/tipover/margin", qos.MARGIN_ANY)
    bases = probe.record(BaseState, "/base/state", qos.STATE)
    x0 = LogLoaderModel().params.suspension.natural_length
    launch.start("simulator", "tipover_sim.simulator_node", scenario=SCENARIO)
    launch.start("predictor", "tipover_predictor.predictor_node")
    browser.open(_start_view(launch))
    ready = browser.wait_for(f"({PAGE}).level !== 'STALE'", READY_TIMEOUT_S)
    assert ready, f"the page never left STALE: {browser.evaluate(PAGE)}\n{launch.logs()}"

    # Follow the lift: sample the page until it shows DANGER (or the scenario is over).
    launch.start("player", "tipover_sim.scenario_player", scenario=SCENARIO)
    seen = []
    deadline = time.monotonic() + load_scenario(SCENARIO).duration + 30.0
    while time.monotonic() < deadline:
        probe.spin_for(0.1)
        seen.append(browser.evaluate(PAGE))
        if seen[-1]["level"] == "DANGER":
            break
    if os.environ.get("TIPOVER_VIEW_SCREENSHOT"):  # mid-lift: the rear edge 5 cm up
        lifted = x0 + SCREENSHOT_LIFT_M
        probe.spin_until(lambda: bases and bases[-1][1].rear_edge_height > lifted, 5.0)
        browser.screenshot(Path(os.environ["TIPOVER_VIEW_SCREENSHOT"]))
    probe.spin_for(0.5)  # the margins the page showed last are in the probe too

    published = defaultdict(list)  # a STALE cycle may repeat the stamp of the last valid one
    for _, m in margins:
        published[_stamp_ns(m)].append(m)
    shown = [p for p in seen if p["level"] != "STALE"]
    levels = [p["level"] for p in shown]
    print(f"\npage levels: {sorted(set(levels))} over {len(shown)} samples of {len(seen)}")
    assert {"WARNING", "DANGER"} & set(levels), f"the page never warned: {seen[-3:]}"
    assert len({p["stamp"] for p in shown}) > 10, "the page did not update"
    for p in shown:  # every value on screen is one the predictor published
        same = [
            m
            for m in published[p["stamp"]]
            if p["level"] == AlertLevel(m.level).name
            and float(p["minMargin"]) == m.predicted_min_margin
        ]
        assert same, f"the page shows a margin never published: {p}, {published[p['stamp']]}"
        assert abs(float(p["minMarginText"]) - same[0].predicted_min_margin) <= 0.005 + 1e-9

    # The predictor dies: the page must turn STALE (grey) because no margin comes any more (it
    # may show STALE before, when the loaded machine starves the predictor: not the point).
    launch.procs["predictor"].kill()
    killed = time.monotonic()
    silent = "p.reason.includes('no new margin') || p.reason.includes('no margin for')"
    page = browser.wait_for(f"(p => ({silent}) && p)({PAGE})", STALE_TIMEOUT_S)
    print(f"page STALE for no margin {time.monotonic() - killed:.2f} s after the kill")
    assert page is not None, f"still {browser.evaluate(PAGE)} after the predictor died"
    assert page["level"] == page["bodyLevel"] == "STALE"

    # The view server dies too: the page says the stream is lost, still STALE.
    launch.procs["view"].kill()
    page = browser.wait_for(f"(p => p.reason.includes('stream') && p)({PAGE})", STALE_TIMEOUT_S)
    assert page is not None and page["level"] == "STALE", browser.evaluate(PAGE)
