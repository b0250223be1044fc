"""A bag with a gap (every topic quiet for a while) evaluates on: STALE over it, alerts after.

Before the arrival clock was the bag's log time, every message after a gap of more than 1 s was
"ahead" of the offline clock and rejected: the evaluation stopped at the gap.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from tipover_core.alerts import AlertLevel
from tipover_predictor.bags.errors import BagError
from tipover_predictor.bags.evaluate import check_skips, evaluate_bag
from tipover_predictor.bags.reader import BagReader
from tipover_predictor.bags.writer import BagWriter

EXAMPLE = Path(__file__).resolve().parents[2] / "bags" / "pick_and_place"
CUT_S = (4.0, 5.5)  # seconds after the bag's start cut out of every topic


def _cut(src: Path, dst: Path, start_s: float, end_s: float) -> int:
    """Copy ``src`` without the messages logged in [start_s, end_s) after its start; t0 [ns]."""
    with BagReader(src) as r, BagWriter(dst) as w:
        for name, t in r.topics.items():
            w.add_topic(name, t.msgtype, t.offered_qos)
        for m in r.messages():
            if not start_s <= (m.log_ns - r.start_ns) * 1e-9 < end_s:
                w.write(m.topic, m.data, m.log_ns)
        return r.start_ns


@pytest.fixture(scope="module")
def evaluations(tmp_path_factory):
    """The example bag and the same with 1.5 s cut out, evaluated."""
    cut = tmp_path_factory.mktemp("gap") / "cut"
    t0_ns = _cut(EXAMPLE, cut, *CUT_S)
    return t0_ns * 1e-9, evaluate_bag(EXAMPLE), evaluate_bag(cut)


def test_a_gap_gives_stale_cycles_at_the_cycle_period(evaluations):
    t0, _, ev = evaluations
    gap = [c for c in ev.cycles if CUT_S[0] <= c.time - t0 < CUT_S[1]]
    stale = [c for c in gap if c.out.level == AlertLevel.STALE]
    assert stale and all(c in stale for c in gap)
    assert all("old" in c.out.reason for c in stale)
    period = 1.0 / 50.0  # the node's default rate_hz
    # from stale_s after the last joint state to stale_s before the inputs resume
    assert stale[0].time - t0 == pytest.approx(CUT_S[0] + 0.2, abs=0.03)
    span = stale[-1].time - stale[0].time
    assert span > CUT_S[1] - CUT_S[0] - 0.5
    assert len(stale) == pytest.approx(span / period + 1, abs=2)


def test_the_evaluation_goes_on_after_a_gap_and_finds_the_alerts(evaluations):
    t0, full, ev = evaluations
    after = [c for c in ev.cycles if c.time - t0 > CUT_S[1] + 1.0]
    assert after and sum(c.out.level != AlertLevel.STALE for c in after) > 0.95 * len(after)
    assert ev.skipped == {}
    for level in ("WARNING", "DANGER"):
        assert ev.summary.first[level] == pytest.approx(full.summary.first[level], abs=0.2)
        assert ev.summary.first[level] > CUT_S[1]


def test_away_from_the_gap_the_cycles_are_the_uncut_bags(evaluations):
    t0, full, ev = evaluations
    before = [repr(c.out) for c in full.cycles if c.time - t0 < CUT_S[0]]
    assert [repr(c.out) for c in ev.cycles[: len(before)]] == before
    # after it the levels agree once the monitor has fresh inputs again
    late = {round(c.time, 6): c.out.level for c in full.cycles if c.time - t0 > CUT_S[1] + 1.0}
    cut_late = {round(c.time, 6): c.out.level for c in ev.cycles if round(c.time, 6) in late}
    same = sum(cut_late[t] == late[t] for t in cut_late)
    assert len(cut_late) > 0.9 * len(late) and same > 0.95 * len(cut_late)


def test_a_large_share_of_skipped_inputs_is_an_error():
    counts = {"/joint_states": 1000, "/base/imu": 1000}
    check_skips("b", counts, {"/joint_states": 50}, {}, 10.0)  # 5 %: still fine
    with pytest.raises(BagError, match=r"skipped 51 of 1000 /joint_states .*--allow-gaps"):
        check_skips("b", counts, {"/joint_states": 51}, {}, 10.0)


def test_a_long_stretch_of_skipped_inputs_is_an_error():
    counts = {"/joint_states": 1000, "/base/imu": 1000}
    check_skips("b", counts, {"/base/imu": 10}, {"/base/imu": 1_000_000_000}, 10.0)
    with pytest.raises(BagError, match=r"skipped /base/imu for 1.10 s"):
        check_skips("b", counts, {"/base/imu": 10}, {"/base/imu": 1_100_000_000}, 10.0)
