"""The ``tipover`` command line: help, option checks and one-line errors (no DDS started)."""

from __future__ import annotations

import pytest

pytestmark = pytest.mark.ros  # the launcher and the nodes import rclpy


@pytest.fixture(scope="module")
def cli():
    from tipover_predictor import cli

    return cli


@pytest.mark.parametrize(
    ("node", "expected"),
    [("predict", "horizon_s: 3.0"), ("sim", "Simulator node"), ("play-scenario", "scenario:=")],
)
def test_a_node_prints_its_help_instead_of_starting(cli, capsys, node, expected):
    """``--help`` before ``--ros-args``: description and parameters, exit 0 (a node would spin)."""
    assert cli.main([node, "--help"]) == 0
    out = capsys.readouterr().out
    assert expected in out and "--ros-args -p NAME:=VALUE" in out


@pytest.mark.parametrize(
    ("argv", "message"),
    [(["run", "--status-period", "0"], "--status-period: must be > 0"),
     (["run", "--domain-id", "300"], "--domain-id: 300 is outside 0..101"),
     (["run", "--namespace", "/a b"], "--namespace: not a ROS namespace: '/a b'"),
     (["echo", "x", "--namespace", "/9x"], "--namespace: not a ROS namespace: '/9x'"),
     (["echo", "/tipover/margin", "--count", "0"], "--count: expected a whole number >= 1"),
     (["quality", "--workers", "0"], "--workers: expected a whole number >= 1"),
     (["watch", "--stale-after-ms", "100"], "--stale-after-ms: expected a number >= 200"),
     (["watch", "--fail-on", "BAD"], "--fail-on: invalid choice: 'BAD'")],
)  # fmt: skip
def test_bad_option_values_are_named_before_anything_starts(cli, capsys, argv, message):
    with pytest.raises(SystemExit) as exc:
        cli.main(argv)
    assert exc.value.code == 2
    assert message in capsys.readouterr().err


def test_run_refuses_an_existing_bag_before_starting_a_node(cli, capsys, tmp_path):
    with pytest.raises(SystemExit):
        cli.main(["run", "--record", str(tmp_path)])
    assert f"{tmp_path} exists already; choose a new bag name" in capsys.readouterr().err


def test_run_takes_the_exported_domain_id(monkeypatch):
    from tipover_predictor import launcher

    monkeypatch.setenv("ROS_DOMAIN_ID", "42")
    assert launcher._default_domain() == 42
    monkeypatch.setenv("ROS_DOMAIN_ID", "400")  # outside the range: one of its own
    assert 1 <= launcher._default_domain() <= 101


@pytest.mark.parametrize(
    "argv", [["simulate", "pick_and_plac"], ["quality", "--quick", "--scenario", "pick_and_plac"]]
)
def test_a_scenario_typo_is_one_line(cli, capsys, argv):
    assert cli.main(argv) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no scenario 'pick_and_plac'; bundled:" in err
