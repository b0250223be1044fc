"""Issue #17 items 4 and 11 over real DDS: two machines on one topic, a node that falls behind.

Each node runs in its own process on this run's domain (``tests/node_processes.py``). Waits
are bounded by timeouts (a failure bound, not a timing claim); figures are printed.
"""

from __future__ import annotations

import pytest

from tipover_core.alerts import AlertLevel

pytestmark = [pytest.mark.ros, pytest.mark.slow]

READY_TIMEOUT_S = 180.0  # first output: three processes compile the kernels at once when cold


def _status(diag) -> dict[str, str]:
    """The prediction's status (the others are the topics' frequency statuses)."""
    (status,) = [st for st in diag.status if st.name.endswith(": tip-over prediction")]
    return {"message": status.message, **{kv.key: kv.value for kv in status.values}}


def _record(probe):
    from diagnostic_msgs.msg import DiagnosticArray

    from tipover_msgs_sim.msg import StabilityMargin
    from tipover_ros import qos

    return (
        probe.record(StabilityMargin, "/tipover/margin", qos.MARGIN),
        probe.record(DiagnosticArray, "/diagnostics", qos.DIAGNOSTICS),
    )


def test_two_simulators_on_one_domain_give_stale_naming_the_topic_never_ok(launch, probe):
    """Issue #17 item 4: two machines publishing: STALE with the topic and the count."""
    margins, diags = _record(probe)
    launch.start("sim_a", "tipover_sim.simulator_node", scenario="pick_and_place")
    launch.start("sim_b", "tipover_sim.simulator_node", scenario="safe_pick_and_place")
    launch.start("predictor", "tipover_predictor.predictor_node")

    def named() -> bool:
        return any("publishers on /joint_states" in _status(d)["message"] for _, d in diags)

    assert probe.spin_until(named, READY_TIMEOUT_S), launch.logs()
    probe.spin_for(3.0)  # a few more seconds of both machines
    (msg,) = {_status(d)["message"] for _, d in diags[-1:]}
    print(f"\n{len(margins)} margins, last diagnostics: {msg}")
    assert "2 publishers on /joint_states" in msg
    assert margins and all(m.level == AlertLevel.STALE for _, m in margins)


def test_a_predictor_slowed_in_its_callbacks_says_stale_and_counts_skipped_cycles(launch, probe):
    """Issue #17 item 11: a test hook sleeps 250 ms per joint state (they come at 100 Hz).

    The node then runs behind its inputs: its queue (depth 10, 0.1 s of joint states) stays
    full and drops the rest, so the cycles it answers are 0.1 s + 0.25 s late, beyond
    ``stale_s``: STALE with the reason (the lag, or the last joint state's age at the timer's
    cycles), the skipped cycles counted on /diagnostics and logged.
    (A sleep under ``stale_s`` - 0.1 s gives skipped cycles only: the answers it gives are
    fresh enough.)
    """
    margins, diags = _record(probe)
    launch.start("simulator", "tipover_sim.simulator_node", scenario="pick_and_place")
    launch.env["TIPOVER_TEST_CYCLE_SLEEP_S"] = "0.25"
    launch.start("predictor", "tipover_predictor.predictor_node")

    def behind() -> bool:
        return any(
            # joint-state cycles say it runs behind; the timer's, that the last is too old
            s["message"].startswith("STALE: ")
            and ("runs behind" in s["message"] or "joint state is" in s["message"])
            and int(s["cycles_skipped"]) > 0
            for s in (_status(d) for _, d in diags)
        )

    seen = lambda: {_status(d)["message"][:90] for _, d in diags}  # noqa: E731
    assert probe.spin_until(behind, READY_TIMEOUT_S), f"{seen()}\n{launch.logs()[-1500:]}"
    last = _status(diags[-1][1])
    print(f"\nslowed predictor: {last['message']}; cycles_skipped {last['cycles_skipped']}, "
          f"input_lag_s {last['input_lag_s']}")  # fmt: skip
    assert float(last["input_lag_s"]) > 0.2
    assert not any(m.level not in (AlertLevel.STALE,) for _, m in margins[-20:])
    assert "cycles unanswered" in launch.log("predictor")
