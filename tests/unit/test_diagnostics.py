"""tipover_ros.diagnostics: diagnostic_updater's FrequencyStatus and status names."""

from __future__ import annotations

import math

import pytest

pytestmark = pytest.mark.ros  # needs diagnostic_msgs


@pytest.fixture(scope="module")
def dg():
    from tipover_ros import diagnostics

    return diagnostics


def _values(status) -> dict[str, str]:
    return {kv.key: kv.value for kv in status.values}


def _run(freq, rate_hz: float, seconds: float, t0: float = 0.0) -> float:
    """Tick ``freq`` at ``rate_hz`` for ``seconds``, reporting every second; the end time."""
    t, n = t0, round(rate_hz * seconds)
    for i in range(n):
        freq.tick()
        t_next = t0 + (i + 1) / rate_hz
        if math.floor(t_next) > math.floor(t):
            freq(float(math.floor(t_next)))
        t = t_next
    return t


def test_desired_frequency_met_with_diagnostic_updaters_keys(dg):
    from diagnostic_msgs.msg import DiagnosticStatus

    freq = dg.FrequencyStatus(50.0, 50.0)
    _run(freq, 50.0, 10.0)  # reports at 1, 2, ..., 10 s
    s = freq(10.0)  # a report at once: over the 4 s since the report at 6 s
    assert (s.level, s.message) == (DiagnosticStatus.OK, "Desired frequency met")
    v = _values(s)
    assert v["Events in window"] == "200"  # the window: back to the 5th report before
    assert float(v["Duration of window (s)"]) == pytest.approx(4.0)
    assert float(v["Actual frequency (Hz)"]) == pytest.approx(50.0)
    assert v["Events since startup"] == "500"
    assert float(v["Target frequency (Hz)"]) == 50.0
    assert float(v["Minimum acceptable frequency (Hz)"]) == pytest.approx(45.0)
    assert float(v["Maximum acceptable frequency (Hz)"]) == pytest.approx(55.0)


@pytest.mark.parametrize(
    ("rate_hz", "level", "message"),
    [(40.0, "WARN", "Frequency too low."), (60.0, "WARN", "Frequency too high."),
     (46.0, "OK", "Desired frequency met"), (54.0, "OK", "Desired frequency met")],
)  # fmt: skip
def test_frequency_outside_the_tolerance_warns(dg, rate_hz, level, message):
    from diagnostic_msgs.msg import DiagnosticStatus

    freq = dg.FrequencyStatus(50.0, 50.0, tolerance=0.1)
    _run(freq, rate_hz, 6.0)
    s = freq(6.0)
    assert (s.level, s.message) == (getattr(DiagnosticStatus, level), message)


def test_no_events_in_the_window_is_an_error_and_bounds_only_where_given(dg):
    from diagnostic_msgs.msg import DiagnosticStatus

    freq = dg.FrequencyStatus(5.0)  # at least 5 Hz, no upper bound
    for t in range(1, 7):
        s = freq(float(t))
    assert (s.level, s.message) == (DiagnosticStatus.ERROR, "No events recorded.")
    assert set(_values(s)) == {
        "Events in window", "Events since startup", "Duration of window (s)",
        "Actual frequency (Hz)", "Minimum acceptable frequency (Hz)",
    }  # fmt: skip


def test_the_updater_names_statuses_node_colon_task_with_the_hardware_id(dg):
    from diagnostic_msgs.msg import DiagnosticStatus

    updater = dg.Updater("tipover_predictor", "log_loader")
    updater.add("tip-over prediction", lambda now: dg.status(DiagnosticStatus.OK, "OK", []))
    updater.add("/joint_states topic status", dg.FrequencyStatus(50.0))
    array = updater.array(3.0, stamp=2.0)
    assert [s.name for s in array.status] == [
        "tipover_predictor: tip-over prediction",
        "tipover_predictor: /joint_states topic status",
    ]
    assert {s.hardware_id for s in array.status} == {"log_loader"}
    assert array.header.stamp.sec == 2
