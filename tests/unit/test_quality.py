"""The prediction-quality benchmark's bookkeeping: alert episodes, first times, verdicts.

The table in the README is only as right as these counts; they are checked on level
sequences and rows made by hand.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from tipover_core.alerts import AlertLevel
from tipover_core.evaluate import Timeline, _episodes
from tipover_core.scenarios import load_scenario
from tipover_predictor import quality
from tipover_predictor.quality import verdict

OK, CAUTION, WARNING, DANGER, STALE = (int(lvl) for lvl in AlertLevel)


@pytest.mark.parametrize(
    ("levels", "caution", "warning", "danger"),
    [
        ([OK, OK, OK], 0, 0, 0),
        ([CAUTION, OK, CAUTION, CAUTION, OK], 2, 0, 0),  # one from the first cycle on
        ([OK, CAUTION, WARNING, DANGER, WARNING, OK], 1, 1, 1),  # one rise, counted once each
        ([OK, WARNING, STALE, WARNING, OK], 2, 2, 0),  # STALE ends an episode
        ([STALE, STALE, CAUTION], 1, 0, 0),
    ],
)
def test_episodes_are_separate_stretches_at_or_above_a_level(levels, caution, warning, danger):
    lv = np.array(levels)
    counts = [_episodes(lv, lvl) for lvl in (AlertLevel.CAUTION, AlertLevel.WARNING,
                                             AlertLevel.DANGER)]  # fmt: skip
    assert counts == [caution, warning, danger]


def test_first_time_at_a_level_skips_stale():
    from dataclasses import dataclass

    @dataclass
    class Out:
        level: AlertLevel

    levels = [STALE, CAUTION, STALE, WARNING, DANGER]
    tl = Timeline(np.arange(5) * 0.02, [Out(AlertLevel(v)) for v in levels])
    assert tl.first_time(AlertLevel.CAUTION) == 0.02
    assert tl.first_time(AlertLevel.WARNING) == pytest.approx(0.06)
    assert tl.first_time(AlertLevel.DANGER) == pytest.approx(0.08)
    tl = Timeline(np.arange(2) * 0.02, [Out(AlertLevel.STALE), Out(AlertLevel.OK)])
    assert tl.first_time(AlertLevel.CAUTION) == math.inf


def _row(scenario: str, variant: str = "nominal", **kw) -> dict:
    row = {"scenario": scenario, "variant": variant, "first_warning": 5.0, "warning_lead": 3.0,
           "danger_episodes": 0, "warning_episodes": 1, "caution_episodes": 1,
           "caution_time": 0.5}  # fmt: skip
    row.update(kw)
    return row


def test_verdict_counts_short_and_missed_warnings_and_noisy_safe_runs():
    rows = [
        _row("pick_and_place"),
        _row("pick_and_place", "payload -20 %", warning_lead=1.5),  # just enough
        _row("soft_ground", warning_lead=1.49),
        _row("creep_to_limit", first_warning=math.inf, warning_lead=-math.inf),
        _row("braking_stop", warning_lead=-0.2),  # after lift-off: missed
        _row("safe_pick_and_place", warning_episodes=0),
        _row("safe_pick_and_place", "sensors", warning_episodes=0, caution_episodes=2),
        _row("safe_pick_and_place", "payload +20 %", warning_episodes=1),
        _row("safe_pick_and_place", "suspension -30 %", warning_episodes=0, danger_episodes=1),
    ]
    lead, missed, safe = verdict(rows)
    assert lead.startswith("WARNING >= 1.5 s before lift-off: 2/5 tip-over cases — short: ")
    assert "soft_ground [nominal] 1.49 s" in lead and "braking_stop" in lead
    assert missed == "missed (no WARNING before lift-off): 2"
    assert safe.startswith("safe runs without DANGER/WARNING and with at most one CAUTION: 1/4")
    for variant in ("sensors", "payload +20 %", "suspension -30 %"):
        assert f"[{variant}]" in safe


class _CaseStoppedError(Exception):
    """Carries the model a quality case hands its monitor (the case stops there)."""


@pytest.mark.parametrize("variant", quality.VARIANTS, ids=lambda v: v.name)
def test_each_variant_believes_the_machine_it_names(monkeypatch, variant):
    """Payload ±20 %, stiffness and damping of both edges ±30 %; the truth untouched."""

    def capture(model, config):
        raise _CaseStoppedError(model)

    monkeypatch.setattr(quality, "Monitor", capture)
    with pytest.raises(_CaseStoppedError) as caught:
        quality.run_case("safe_pick_and_place", variant)
    believed = caught.value.args[0].params
    truth = load_scenario("safe_pick_and_place").model().params
    assert believed.payload_mass == pytest.approx(truth.payload_mass * variant.payload_factor)
    for key in ("k_rear", "k_front", "b_rear", "b_front"):
        want = getattr(truth.suspension, key) * variant.suspension_factor
        assert getattr(believed.suspension, key) == pytest.approx(want), key
    assert believed.kinematics == truth.kinematics


def _full_row(scenario: str, variant: str, lead: float) -> dict:
    """A row with every column the table shows."""
    row = _row(scenario, variant, warning_lead=lead)
    row.update(liftoff=8.0, no_return=math.inf, peak_pitch=math.radians(-3.5), first_danger=7.5,
               danger_lead=0.5, danger_lead_no_return=math.nan)  # fmt: skip
    return row


def test_the_written_document_holds_every_row_of_the_table_and_the_goals():
    rows = [_full_row("pick_and_place", "nominal", 3.0),
            _full_row("pick_and_place", "sensors", 1.2),
            _full_row("safe_pick_and_place", "nominal", math.nan)]  # fmt: skip
    doc = quality.document(rows)
    lines = doc.splitlines()
    header, rule, *body = quality.table(rows).splitlines()
    start = lines.index(header)
    assert lines[start + 1] == rule
    assert lines[start + 2 : start + 2 + len(rows)] == body
    assert lines[start + 2 + len(rows)] == ""  # the table ends with its last row
    assert "| pick_and_place | sensors | 8.00 | never | -3.50 | 5.00 | 1.20 |" in body[1]
    for line in quality.verdict(rows):
        assert "- " + line in lines
    assert "2 scenarios × 2 variants (`nominal`, `sensors`)" in doc
    for column in ("lift-off [s]", "peak pitch [°]", "WARNING episodes, CAUTION episodes"):
        assert f"- **{column}**: " in doc  # explained below the table


@pytest.mark.slow
def test_quality_output_writes_the_rows_it_printed(tmp_path, capsys):
    out = tmp_path / "sub" / "quality.md"
    argv = ["--quick", "--scenario", "safe_pick_and_place", "--workers", "1", "--output", str(out)]
    assert quality.main(argv) == 0
    printed = capsys.readouterr().out
    rows = [line for line in printed.splitlines() if line.startswith("| safe_pick_and_place |")]
    assert len(rows) == 1
    written = out.read_text(encoding="utf-8").splitlines()
    assert rows[0] in written
    assert sum(line.startswith("| safe_pick_and_place |") for line in written) == 1
    assert "cycle p99" not in out.read_text(encoding="utf-8")  # timings stay on stdout
