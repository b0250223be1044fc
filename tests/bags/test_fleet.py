"""``tipover evaluate`` over many bags: finding them, one row each, a bad bag is a row."""

from __future__ import annotations

import csv
import math
import shutil
from pathlib import Path

import pytest

from tipover_core.alerts import AlertLevel
from tipover_predictor.bags.evaluate import Settings, evaluate_bag
from tipover_predictor.bags.fleet import (
    _episodes,
    evaluate_bags,
    find_bags,
    row_of,
    sort_rows,
    write_csv,
)


@pytest.fixture(scope="module")
def fleet(short_bag, tmp_path_factory) -> Path:
    """A folder of two good bags (one a level down), one damaged, and an output to ignore."""
    root = tmp_path_factory.mktemp("fleet")
    shutil.copytree(short_bag, root / "a")
    shutil.copytree(short_bag, root / "week" / "b")
    shutil.copytree(short_bag, root / "a_evaluated")
    (root / "broken").mkdir()
    (root / "broken" / "metadata.yaml").write_text("not: [a bag")
    return root


def test_find_bags_folders_of_bags_globs_and_a_bag_itself(fleet):
    assert find_bags([str(fleet)]) == [fleet / "a", fleet / "broken", fleet / "week" / "b"]
    assert find_bags([str(fleet / "a")]) == [fleet / "a"]
    assert find_bags([str(fleet / "[aw]*"), str(fleet / "a")]) == [
        fleet / "a",
        fleet / "week" / "b",
    ]
    with pytest.raises(FileNotFoundError):
        find_bags([str(fleet / "nothing*")])


def test_a_damaged_bag_is_a_row_with_its_error_and_the_others_are_evaluated(fleet, short_bag):
    rows = evaluate_bags(find_bags([str(fleet)]), Settings(), workers=2)
    assert [r.status for r in rows] == ["error", "ok", "ok"]
    assert rows[0].bag.endswith("broken") and rows[0].error and "\n" not in rows[0].error
    ev = evaluate_bag(short_bag)
    alone = row_of(short_bag, ev.cycles, ev.summary, 0.0)
    for r in rows[1:]:  # the worker's figures are those of the bag evaluated alone
        figures = ("first_warning", "min_predicted_margin", "cycles", "stale_s", "max_edge_lift")
        assert [getattr(r, f) for f in figures] == [getattr(alone, f) for f in figures]
    predicted = [c.out.predicted_min_margin for c in ev.cycles]
    assert alone.min_predicted_margin == min(x for x in predicted if not math.isnan(x))


def test_rows_sort_errors_then_closest_calls_and_the_csv_keeps_every_column(tmp_path):
    from tipover_predictor.bags.fleet import Row

    rows = sort_rows([Row("safe", "ok", min_predicted_margin=0.3),
                      Row("close", "ok", min_predicted_margin=-0.2),
                      Row("unknown", "ok"), Row("bad", "error", "cannot read it")])  # fmt: skip
    assert [r.bag for r in rows] == ["bad", "close", "safe", "unknown"]
    write_csv(tmp_path / "t.csv", rows)
    with (tmp_path / "t.csv").open() as f:
        back = list(csv.DictReader(f))
    assert back[1]["min_predicted_margin"] == "-0.2" and back[0]["error"] == "cannot read it"
    assert math.isnan(float(back[3]["first_warning"]))


def test_episodes_count_rises_and_stale_interrupts_none():
    w, d, s, o = AlertLevel.WARNING, AlertLevel.DANGER, AlertLevel.STALE, AlertLevel.OK
    assert _episodes([o, w, s, w, d, o, w, o], AlertLevel.WARNING) == 2
    assert _episodes([o, w, s, w, d, o, w, o], AlertLevel.DANGER) == 1


def test_cli_many_bags_one_table_and_exit_code_1_for_a_bad_one(fleet, tmp_path, capsys):
    from tipover_predictor.bags.cli import main

    table = tmp_path / "table.csv"
    code = main(["evaluate", str(fleet / "a"), str(fleet / "broken"), "--workers", "1",
                 "--table", str(table), "--no-progress"])  # fmt: skip
    assert code == 1
    with table.open() as f:
        assert [r["status"] for r in csv.DictReader(f)] == ["error", "ok"]
    assert "1 of 2 bag(s) failed" in capsys.readouterr().out
