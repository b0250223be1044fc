"""The sweep engine: executors agree, failures and foreign code versions are reported.

The Dask path runs on a local multi-process cluster (2 workers) and must give the local pool's
results.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from tipover_predictor.studies.cache import ResultCache, code_version
from tipover_predictor.studies.cases import DUMP_TASK, Case
from tipover_predictor.studies.sweep import SweepError, run_cases, stability_grid

CASES = [
    *stability_grid((4000.0, 7000.0), (5.0, 6.6), (3.5e6,), monitor_hz=0.0),
    Case("paper, rigid", contact="rigid"),
]


@pytest.fixture(scope="module")
def pooled():
    return run_cases(CASES, executor="process", workers=2, progress=False)


@pytest.mark.slow
@pytest.mark.timeout(240)
def test_dask_local_cluster_gives_the_local_pool_results(pooled):
    pytest.importorskip("dask.distributed")
    on_dask = run_cases(CASES, executor="dask", workers=2, progress=False)
    assert on_dask.computed == len(CASES)
    for a, b in zip(pooled.results, on_dask.results, strict=True):
        np.testing.assert_equal(a["scalars"], b["scalars"])  # NaN == NaN here
        assert a["code_version"] == b["code_version"] == code_version()


def test_serial_gives_the_pool_results(pooled):
    serial = run_cases(CASES[:2], executor="serial", progress=False)
    for a, b in zip(pooled.results[:2], serial.results, strict=True):
        np.testing.assert_equal(a["scalars"], b["scalars"])


def test_results_are_deterministic_across_payloads(pooled):
    light, heavy = pooled.results[0]["scalars"], pooled.results[2]["scalars"]
    assert light["payload"] == 4000.0 and heavy["payload"] == 7000.0
    assert heavy["peak_rotation_deg"] > light["peak_rotation_deg"]


def test_a_failing_case_is_named():
    bad = Case("unreachable dump", task=DUMP_TASK, drive="prescribed", reach=9.0)
    with pytest.raises(SweepError, match="unreachable dump"):
        run_cases([bad], executor="serial", progress=False)


def test_results_of_another_code_version_fail_the_sweep_but_stay_cached(tmp_path):
    cache = ResultCache(tmp_path, version="not-this-code")
    with pytest.raises(SweepError, match="not-this-code"):
        run_cases(CASES[:1], cache=cache, executor="serial", progress=False)
    assert ResultCache(tmp_path).get(CASES[0]) is not None  # under the code that made it


def test_unknown_executor():
    with pytest.raises(ValueError, match="executor"):
        run_cases(CASES[:1], executor="threads", progress=False)


def test_a_payload_override_applies_to_a_scenario_task(pooled):
    lighter = run_cases(
        [Case("paper, rigid, 3 t", contact="rigid", payload=3000.0)],
        executor="serial",
        progress=False,
    ).results[0]["scalars"]
    nominal = pooled.results[-1]["scalars"]
    assert (lighter["payload"], nominal["payload"]) == (3000.0, 5000.0)
    assert lighter["peak_rotation_deg"] < nominal["peak_rotation_deg"]


def test_a_repeated_case_is_computed_once():
    twice = run_cases([CASES[0], CASES[0]], executor="serial", progress=False)
    assert twice.computed == 1 and len(twice.results) == 2
    np.testing.assert_equal(twice.results[0]["scalars"], twice.results[1]["scalars"])


def test_a_case_monitors_up_to_half_a_second_after_lift_off_or_the_motion_s_end(monkeypatch):
    """The monitor runs until lift-off + 0.5 s, or until the arm's last command has changed.

    A drive's motion ends where its value last changes (7 s for a 5–7 s move), not at the
    start of that change.
    """
    from tipover_core.simulate import Drive
    from tipover_predictor.studies import cases

    move = Drive("prescribed", np.array([0.0, 5.0, 7.0, 30.0]),
                 np.array([[0.9, -2.2], [0.9, -2.2], [0.2, -0.8], [0.2, -0.8]]))  # fmt: skip
    assert cases._motion_end(move) == 7.0
    still = Drive("prescribed", np.array([0.0, 30.0]), np.array([[0.9, -2.2], [0.9, -2.2]]))
    assert cases._motion_end(still) == 0.0
    ends = []
    real = cases.monitor_simulation

    def spy(monitor, result, *args, **kwargs):
        ends.append(float(result.t[-1]))
        return real(monitor, result, *args, **kwargs)

    monkeypatch.setattr(cases, "monitor_simulation", spy)
    out = cases.evaluate_case(Case("paper", monitor_hz=50.0))
    lift = out["scalars"]["liftoff"]
    assert math.isfinite(lift)
    assert ends == [pytest.approx(lift + cases.MONITOR_LEAD_WINDOW, abs=0.011)]
