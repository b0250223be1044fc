"""The operator view's server, state and side view, without ROS and without a browser.

The server runs on a free loopback port; the state is fed the plain data the view node makes of
the messages, and runs on a clock the test sets, so the STALE rule is checked without sleeping.
"""

from __future__ import annotations

import http.client
import json
import math
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest

from tipover_core.alerts import AlertLevel
from tipover_core.model import LogLoaderModel
from tipover_predictor.view.geometry import side_view
from tipover_predictor.view.server import ViewServer
from tipover_predictor.view.state import STALE_AFTER_S, ViewState


class Clock:
    """A monotonic clock the test moves [s]."""

    def __init__(self) -> None:
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


def margin(level: int = AlertLevel.OK, **fields: Any) -> dict[str, Any]:
    """A StabilityMargin as the view node hands it over (message_to_data), the fields it reads."""
    data = {
        "header": {"stamp": {"sec": 1_765_000_000, "nanosec": 123_456_789}, "frame_id": "base"},
        "level": int(level),
        "moment_margin_front_fraction": 0.8,
        "moment_margin_rear_fraction": 0.6,
        "pitch": 0.01,
        "rear_edge_lift": 0.0,
        "horizon": 3.0,
        "predicted_min_margin": 0.42,
        "predicted_min_margin_spread": 0.05,
        "predicted_peak_pitch": 0.05,
        "time_to_liftoff": math.inf,
        "time_to_liftoff_spread": 0.0,
        "time_to_no_return": math.inf,
        "payload_mass": 5000.0,
        "payload_mass_std": 120.0,
    }
    return {**data, **fields}


@pytest.fixture(scope="module")
def model() -> LogLoaderModel:
    return LogLoaderModel()


@pytest.fixture
def clock() -> Clock:
    return Clock()


@pytest.fixture
def state(model: LogLoaderModel, clock: Clock) -> ViewState:
    return ViewState(model, clock)


@pytest.fixture
def server(state: ViewState) -> Iterator[ViewServer]:
    srv = ViewServer(state, "127.0.0.1", 0, "/machine1")
    srv.start()
    try:
        yield srv
    finally:
        srv.stop()


def get(server: ViewServer, path: str) -> tuple[int, str, bytes]:
    """``(status, content type, body)`` of a GET."""
    conn = http.client.HTTPConnection(*server.server_address[:2], timeout=10)
    try:
        conn.request("GET", path)
        response = conn.getresponse()
        return response.status, response.getheader("Content-Type", ""), response.read()
    finally:
        conn.close()


def test_the_page_and_its_script_and_style_are_served(server):
    status, kind, page = get(server, "/")
    assert status == 200 and kind.startswith("text/html")
    for part in (b'id="level"', b'src="view.js"', b'href="view.css"', b"<svg"):
        assert part in page
    assert b"http" not in page, "the page must load nothing from elsewhere (offline machine)"
    for path, kind_expected in (("/view.js", "text/javascript"), ("/view.css", "text/css")):
        status, kind, body = get(server, path)
        assert status == 200 and kind.startswith(kind_expected) and body
    assert get(server, "/nothing")[0] == 404


def test_config_gives_the_models_lengths_and_the_level_names(server, model):
    status, kind, body = get(server, "/config.json")
    config = json.loads(body)
    assert status == 200 and kind == "application/json"
    kin = model.params.kinematics
    assert config["machine"]["boom_length"] == kin.boom_length
    assert config["machine"]["stick_length"] == kin.stick_length
    assert config["machine"]["natural_length"] == model.params.suspension.natural_length
    assert config["levels"] == ["OK", "CAUTION", "WARNING", "DANGER", "STALE"]
    assert config["stale_after_s"] == STALE_AFTER_S
    assert config["namespace"] == "/machine1"


def test_state_json_is_stale_before_any_margin_then_carries_the_margin(server, state):
    snap = json.loads(get(server, "/state.json")[2])
    assert snap["margin"] is None and snap["stale"] == ["no margin received yet on tipover/margin"]
    state.set_margin(margin())
    snap = json.loads(get(server, "/state.json")[2])
    assert snap["stale"] == []
    assert snap["margin_seq"] == 1
    assert snap["margin"]["predicted_min_margin"] == 0.42
    assert snap["margin"]["stamp_ns"] == "1765000000123456789"
    # +inf (none within the horizon) has no JSON form: it goes as null
    assert snap["margin"]["time_to_liftoff"] is None


def test_a_margin_older_than_the_limit_is_stale_on_the_servers_clock(state, clock):
    state.set_margin(margin())
    clock.t += STALE_AFTER_S  # at the limit: still fresh
    assert state.stale_reasons() == []
    clock.t += 0.1
    assert state.stale_reasons() == ["no margin for 0.6 s (server clock)"]
    state.set_margin(margin())  # the predictor is back
    assert state.stale_reasons() == []


def test_a_stale_margin_is_stale_with_the_alerts_reason(state):
    state.set_alert({"level": AlertLevel.STALE, "reason": "joint states stale (0.3 s)"})
    state.set_margin(margin(AlertLevel.STALE))
    assert state.stale_reasons() == ["predictor reports STALE: joint states stale (0.3 s)"]
    assert state.snapshot()["side_view"] is None, "no joint state yet: nothing to draw"
    state.set_joints(0.6, -1.8)
    assert state.snapshot()["side_view"]["ghost"] is None, "no prediction: no ghost"


def test_the_event_stream_sends_snapshots_and_the_next_margin(server, state):
    conn = http.client.HTTPConnection(*server.server_address[:2], timeout=10)
    try:
        conn.request("GET", "/events")
        response = conn.getresponse()
        assert response.status == 200
        assert response.getheader("Content-Type") == "text/event-stream"

        def next_event() -> dict[str, Any]:
            line = response.fp.readline()
            assert line.startswith(b"data: "), line
            assert response.fp.readline() == b"\n"
            return json.loads(line[len(b"data: ") :])

        assert next_event()["margin_seq"] == 0
        state.set_margin(margin(AlertLevel.WARNING))
        events = [next_event() for _ in range(3)]
        assert events[-1]["margin_seq"] == 1
        assert events[-1]["margin"]["level"] == AlertLevel.WARNING
    finally:
        conn.close()


def test_stop_ends_an_open_stream(state):
    srv = ViewServer(state, "127.0.0.1", 0)
    srv.start()
    conn = http.client.HTTPConnection(*srv.server_address[:2], timeout=10)
    conn.request("GET", "/events")
    response = conn.getresponse()
    response.fp.readline()
    srv.stop()
    rest = response.fp.read()  # returns at the end of the stream (times out if it never ends)
    conn.close()
    assert rest.count(b"data: ") <= 2


def test_the_side_view_puts_the_grapple_where_the_model_does(model):
    pitch, rear_height, q4, q5 = 0.03, 0.47, 0.6, -1.8
    view = side_view(model, pitch, rear_height, q4, q5)
    q = np.array([0.0, rear_height, -pitch, q4, q5])
    payload = model.bodies(q, np.zeros(5), np.zeros(5), 1)[0][3]  # the payload hangs at the grapple
    np.testing.assert_allclose(view["grapple"], payload, atol=1e-12)
    rear, front = np.array(view["base"][0]), np.array(view["base"][1])
    np.testing.assert_allclose(rear, [0.0, rear_height])
    assert math.isclose(-math.atan2(*(front - rear)[::-1]), pitch)  # REP-103: nose down
    assert math.isclose(np.linalg.norm(front - rear), model.params.kinematics.edge_distance)
    assert view["ghost"] is None


@pytest.mark.parametrize(("peak", "pivot"), [(0.2, 1), (-0.1, 0)])
def test_the_ghost_turns_about_the_edge_it_tips_over(model, peak, pivot):
    view = side_view(model, 0.03, 0.47, 0.6, -1.8, peak_pitch=peak)
    ghost = view["ghost"]
    np.testing.assert_allclose(ghost["base"][pivot], view["base"][pivot], atol=1e-12)
    rear, front = np.array(ghost["base"][0]), np.array(ghost["base"][1])
    assert math.isclose(-math.atan2(*(front - rear)[::-1]), peak)
    assert side_view(model, 0.03, 0.47, 0.6, -1.8, peak_pitch=math.inf)["ghost"] is None


# Without the source tree on the path, the view must come from the colcon install with its page.
_INSTALLED = """
import importlib.resources, json, tipover_predictor.view as view
static = importlib.resources.files("tipover_predictor.view").joinpath("static")
print(json.dumps({"module": view.__file__,
                  "files": {p.name: p.read_text() for p in static.iterdir()}}))
"""


@pytest.mark.ros
def test_colcon_installs_the_page_with_the_package():
    import os
    import subprocess
    import sys
    from pathlib import Path

    result = subprocess.run(
        [sys.executable, "-c", _INSTALLED],
        env=os.environ.copy(),  # scripts/env.sh put the install on PYTHONPATH
        cwd="/",
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert result.returncode == 0, result.stderr
    probe = json.loads(result.stdout.splitlines()[-1])
    assert "install" in Path(probe["module"]).parts, probe["module"]
    source = Path(__file__).resolve().parents[2] / (
        "ros2_ws/src/tipover_predictor/tipover_predictor/view/static"
    )
    assert probe["files"] == {p.name: p.read_text() for p in source.iterdir()}


@pytest.mark.ros  # the tipover command line imports the launcher, which imports rclpy
@pytest.mark.parametrize("port", ["70000", "-1", "http"])
def test_a_bad_port_is_named_before_anything_starts(capsys, port):
    from tipover_predictor import cli

    with pytest.raises(SystemExit) as exc:
        cli.main(["view", "--port", port])
    assert exc.value.code == 2
    assert "--port: expected a port in 0..65535" in capsys.readouterr().err
