"""`tipover report --quick` from a clean state.

Every figure and table is made, the CSVs are the figures' data and agree with a recomputation,
the cache is reused and invalidated, and the paper's trends hold on the generated numbers.
"""

from __future__ import annotations

import argparse
import math

import numpy as np
import pytest

from tipover_core.scenarios import load_scenario
from tipover_predictor.studies import add_study_commands, figures
from tipover_predictor.studies.cache import ResultCache
from tipover_predictor.studies.paper import B_NOMINAL, FACTORS, K_NOMINAL, case, limit_name
from tipover_predictor.studies.report import CSV, PNG, build_report
from tipover_predictor.studies.stability_map import QUICK_GRID
from tipover_predictor.studies.sweep import run_cases
from tipover_predictor.studies.tables import read_csv

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    root = tmp_path_factory.mktemp("report")
    cache = ResultCache(root / "cache")
    outcome = build_report(root / "out", quick=True, cache=cache, workers=2, progress=False)
    return root / "out", cache, outcome


def test_every_figure_and_table_is_written(built):
    out, _, outcome = built
    assert outcome.sweep.reused == 0 and outcome.sweep.computed == len(outcome.sweep.results)
    md = (out / "report.md").read_text()
    for name in PNG.values():
        data = (out / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000, name
        assert f"]({name})" in md, name
    for name in CSV.values():
        table = read_csv(out / name)
        assert all(len(v) > 0 for v in table.values()), name
        assert f"`{name}`" in md, name
    assert "Quick configuration" in md
    for verdict in read_csv(out / CSV["claims"])["verdict"]:
        assert verdict in md


def test_csv_matches_a_recomputation_of_the_nominal_run(built):
    out, _, _ = built
    fig6 = read_csv(out / CSV["fig6"])
    res = load_scenario("pick_and_place").run()
    np.testing.assert_array_equal(fig6["t_s"], np.round(res.t, 8))
    np.testing.assert_allclose(
        fig6["forward_rotation_deg"], np.degrees(-res.pitch), rtol=1e-7, atol=1e-9
    )
    np.testing.assert_allclose(fig6["rear_edge_mm"], 1e3 * res.rear_lift, rtol=1e-7, atol=1e-6)
    table = read_csv(out / CSV["cases"])
    i = table["case"].index(case().label)
    assert table["peak_rotation_deg"][i] == pytest.approx(np.degrees(-res.pitch.min()), rel=1e-7)
    assert table["liftoff_s"][i] == pytest.approx(res.liftoff_time())


def test_figures_plot_exactly_the_csv_data(built):
    out, _, _ = built
    fig6 = read_csv(out / CSV["fig6"])
    ax = figures.figure_base_motion(fig6).axes[0]
    np.testing.assert_array_equal(ax.lines[0].get_ydata(), fig6["forward_rotation_deg"])
    np.testing.assert_array_equal(ax.lines[1].get_ydata(), fig6["no_return_rotation_deg"])
    fig7, cases = read_csv(out / CSV["fig7"]), read_csv(out / CSV["cases"])
    ax = figures.figure_stiffness(fig7, cases).axes[0]
    plotted = {line.get_label().split(":")[0]: line.get_ydata() for line in ax.lines}
    for f in FACTORS:
        column = case(k=f * K_NOMINAL).label
        np.testing.assert_array_equal(
            plotted[f"k = {column.split('k = ')[1].split(' N/m')[0]} N/m"], fig7[column]
        )
    np.testing.assert_array_equal(
        plotted["tip-over threshold (static, nominal run)"], fig7[limit_name("valves")]
    )
    # the peaks of the figure's series are the table's
    for i, name in enumerate(cases["case"]):
        if name in fig7:
            assert np.nanmax(fig7[name]) == pytest.approx(cases["peak_rotation_deg"][i], rel=1e-7)


def _peak(table, k=K_NOMINAL, b=B_NOMINAL, drive="valves", contact="compliant"):
    for i in range(len(table["case"])):
        if (table["drive"][i], table["contact"][i]) == (drive, contact) and (
            contact == "rigid" or (table["k_N_per_m"][i], table["b_Ns_per_m"][i]) == (k, b)
        ):
            return table["peak_rotation_deg"][i]
    raise KeyError((k, b, drive, contact))


def test_paper_trends_hold_on_the_generated_data(built):
    out, _, _ = built
    t = read_csv(out / CSV["cases"])
    by_k = [_peak(t, k=f * K_NOMINAL) for f in FACTORS]
    by_b = [_peak(t, b=f * B_NOMINAL) for f in FACTORS]
    assert np.all(np.diff(by_k) < 0), by_k  # softer is less stable
    assert np.all(np.diff(by_b) < 0), by_b  # less damping is less stable (valve-driven)
    assert by_k[0] - by_k[2] > 10 * abs(by_b[0] - by_b[2])  # stiffness matters more
    assert _peak(t, contact="rigid") < 0.5 * _peak(t)  # rigid contact overestimates stability
    i = t["case"].index(case().label)
    assert 0.01 < t["swing_5_6s_deg"][i] < 1.0 and t["liftoff_s"][i] > 6.0  # slight pitch at 5 s
    assert 6.0 < t["peak_rotation_deg"][i] < 12.0 and not t["fell"][i]  # ~8°, recovers
    assert 0.0 < t["warning_lead_s"][i] < math.inf  # the monitor warns before lift-off
    verdicts = dict(
        zip(
            read_csv(out / CSV["claims"])["key"],
            read_csv(out / CSV["claims"])["verdict"],
            strict=True,
        )
    )
    assert verdicts == {
        "softer_less_stable": "REPRODUCED", "less_damping_less_stable": "PARTLY",
        "stiffness_over_damping": "REPRODUCED", "rigid_overestimates": "REPRODUCED",
        "coupled_pitch_at_5s": "REPRODUCED", "tips_and_recovers": "REPRODUCED",
    }  # fmt: skip
    # the leads are the ground truth's lift-off minus the monitor's first WARNING
    for table in (t, read_csv(out / CSV["map"])):
        for lift, warn, lead in zip(table["liftoff_s"], table["first_warning_s"],
                                    table["warning_lead_s"], strict=True):  # fmt: skip
            if math.isfinite(lift) and math.isfinite(warn):
                assert lead == pytest.approx(lift - warn, abs=1e-6)
    # the rated load is RATED_FRACTION (0.75) of the static tipping load, map and load chart
    # (the CSV keeps 4 decimals)
    for name in ("map", "chart"):
        table = read_csv(out / CSV[name])
        rated = 0.75 * np.asarray(table["static_tipping_load_kg"])
        np.testing.assert_allclose(table["rated_load_kg"], rated, atol=1e-3)
    # the stability map: heavier payloads rotate the base more at every reach
    m = read_csv(out / CSV["map"])
    for r in set(m["reach_m"]):
        rows = sorted(
            (p, rot)
            for p, rot, rr in zip(
                m["payload_kg"], m["peak_rotation_deg"], m["reach_m"], strict=True
            )
            if rr == r
        )
        assert rows[-1][1] > rows[0][1]


def test_a_second_run_reuses_every_case(built, tmp_path):
    _, cache, first = built
    again = build_report(tmp_path, quick=True, cache=cache, workers=2, progress=False)
    assert again.sweep.computed == 0
    assert again.sweep.reused == len(first.sweep.results)
    assert (tmp_path / "report.md").read_text().count("REPRODUCED") > 0


def test_changed_parameters_are_recomputed(built):
    _, cache, _ = built
    grid_case = QUICK_GRID.cases()[0]
    changed = [grid_case, type(grid_case)(**{**grid_case.__dict__, "payload": 4321.0})]
    out = run_cases(changed, cache=cache, executor="serial", progress=False)
    assert (out.computed, out.reused) == (1, 1)
    assert out.results[1]["scalars"]["payload"] == 4321.0
    # and a new code version misses every entry
    assert ResultCache(cache.root, version="another-version").get(grid_case) is None
    assert cache.get(grid_case) is not None


def test_cli_wiring(tmp_path):
    parser = argparse.ArgumentParser(prog="tipover")
    add_study_commands(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(["report", "--quick", "--out", str(tmp_path), "--workers", "2"])
    assert args.quick and args.workers == 2 and callable(args.func)
    args = parser.parse_args(
        [
            "sweep",
            "--payload",
            "0:8000:3",
            "--k",
            "1.75e6,3.5e6",
            "--scheduler",
            "tcp://127.0.0.1:8786",
        ]
    )
    assert args.payload == (0.0, 4000.0, 8000.0) and args.k == (1.75e6, 3.5e6)
    assert args.scheduler == "tcp://127.0.0.1:8786" and callable(args.func)


def test_stiffness_matters_more_only_by_the_stated_factor(built):
    """'Matters more' needs a change of rotation STRONGER (5) times the damping's."""
    import copy

    from tipover_predictor.studies.claims import STRONGER, judge

    out, _, _ = built
    base = read_csv(out / CSV["cases"])

    def verdict(k_effect: float) -> str:
        t = copy.deepcopy(base)
        for i in range(len(t["case"])):
            if t["contact"][i] != "compliant":
                continue
            k, b = t["k_N_per_m"][i], t["b_Ns_per_m"][i]
            # 1° from halving to doubling the damping, k_effect° for the stiffness
            bump = {0.5 * K_NOMINAL: k_effect, 0.5 * B_NOMINAL: 1.0}
            t["peak_rotation_deg"][i] = 10.0 + bump.get(k if b == B_NOMINAL else b, 0.0)
        (claim,) = [c for c in judge(t) if c.key == "stiffness_over_damping"]
        return claim.verdict

    assert verdict(1.01 * STRONGER) == "REPRODUCED"
    assert verdict(0.6 * STRONGER) == "PARTLY"
    assert verdict(0.5) == "NOT REPRODUCED"
