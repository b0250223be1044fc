"""Offline evaluation: deterministic, reproduces the predictor's margins, summary figures right."""

from __future__ import annotations

import csv
import itertools
import math
from pathlib import Path

import numpy as np
import pytest

pytestmark = pytest.mark.ros


def _margins(bag: Path) -> list:
    from tipover_predictor.bags.reader import BagReader

    with BagReader(bag) as r:
        return [r.decode(m) for m in r.messages(["/tipover/margin"])]


def _same(a, b) -> bool:
    return a == b or (math.isnan(a) and math.isnan(b))


def test_same_bag_same_outputs(short_bag, tmp_path):
    from tipover_predictor.bags.evaluate import evaluate_bag
    from tipover_predictor.bags.reader import BagReader

    runs = []
    for k in range(2):
        evaluate_bag(short_bag, output=tmp_path / f"out{k}", csv_path=tmp_path / f"out{k}.csv")
        with BagReader(tmp_path / f"out{k}") as r:
            runs.append([(m.topic, m.log_ns, m.data) for m in r.messages()])
    assert runs[0] == runs[1] and len(runs[0]) > 100
    assert (tmp_path / "out0.csv").read_bytes() == (tmp_path / "out1.csv").read_bytes()


def test_reproduces_the_margins_recorded_in_the_bag(short_bag, tmp_path):
    """The example bags' margins come from the predictor run in the loop that made them."""
    from tipover_predictor.bags.evaluate import evaluate_bag

    ev = evaluate_bag(short_bag, output=tmp_path / "out")
    recorded, offline = _margins(short_bag), _margins(tmp_path / "out")
    assert len(recorded) == len(offline) == len(ev.cycles) == 151  # 3 s at 50 Hz
    fields = [
        f
        for f in recorded[0].__dataclass_fields__
        if f not in ("header", "cycle_time", "__msgtype__")
    ]
    for r, o in zip(recorded, offline, strict=True):
        assert (r.header.stamp.sec, r.header.stamp.nanosec) == (
            o.header.stamp.sec,
            o.header.stamp.nanosec,
        )
        for f in fields:
            assert _same(getattr(r, f), getattr(o, f)), f


def test_batched_rollouts_and_recorded_inputs_change_no_bit(short_bag):
    """Cycle by cycle, in pipelined batches, and with the node's recorded inputs: the same."""
    from tipover_predictor.bags.evaluate import evaluate_bag

    runs = [evaluate_bag(short_bag, batch=1), evaluate_bag(short_bag, batch=64),
            evaluate_bag(short_bag, inputs="recorded", batch=7)]  # fmt: skip
    assert not runs[2].incomplete and runs[2].replayed == len(runs[2].cycles)
    for other in runs[1:]:
        assert _outputs(other) == _outputs(runs[0])


def _outputs(ev) -> list[str]:
    """Each cycle's output as exact text (repr of floats round-trips; NaN equals NaN)."""
    return [repr(c.out) for c in ev.cycles]


def _rewrite(src: Path, dst: Path, edit) -> None:
    """Copy a bag, each message logged at ``edit(topic, s since the bag's start, log_ns)``.

    A message is dropped where that is ``None``.
    """
    from tipover_predictor.bags.reader import BagReader
    from tipover_predictor.bags.writer import BagWriter

    with BagReader(src) as r, BagWriter(dst) as w:
        for name, t in r.topics.items():
            w.add_topic(name, t.msgtype, t.offered_qos)
        for m in r.messages():
            log_ns = edit(m.topic, (m.log_ns - r.start_ns) * 1e-9, m.log_ns)
            if log_ns is not None:
                w.write(m.topic, m.data, log_ns)


def test_recorded_inputs_give_the_view_the_node_had(short_bag, tmp_path):
    """A valve command the recorder logged only after the cycle that used it.

    By stamps the offline run misses it there, with the recorded inputs it has it, as the node
    had.
    """
    from tipover_predictor.bags.evaluate import evaluate_bag

    late = 50_000_000  # 50 ms: from 1.5 s on, logged 2.5 cycles after it was sent

    def delay_valves(topic, t, log_ns):
        return log_ns + late if topic.startswith("/valves/") and t >= 1.5 else log_ns

    _rewrite(short_bag, tmp_path / "late", delay_valves)
    reference = _outputs(evaluate_bag(short_bag))
    by_stamp = _outputs(evaluate_bag(tmp_path / "late"))
    replayed = evaluate_bag(tmp_path / "late", inputs="recorded")
    assert not replayed.incomplete
    assert _outputs(replayed) == reference
    assert by_stamp != reference  # the stamp rule saw the late commands later


def test_recorded_inputs_of_a_stamp_are_its_joint_cycles_not_a_stale_timers(short_bag, tmp_path):
    """A STALE timer margin that shares a joint cycle's stamp does not replace its inputs.

    On simulated time a node running behind fires its STALE timer at a clock reading equal to
    a joint state's stamp, with newer inputs than that joint state's cycle had; written after
    the cycle's margin here, and before it in a second bag. The replay keeps the cycle's.
    """
    import dataclasses

    from tipover_core.alerts import AlertLevel
    from tipover_predictor.bags.evaluate import evaluate_bag, recorded_inputs
    from tipover_predictor.bags.reader import BagReader
    from tipover_predictor.bags.writer import BagWriter

    reference = _outputs(evaluate_bag(short_bag, inputs="recorded"))
    for name, offset in (("after", 1_000_000), ("before", -1_000_000)):
        with BagReader(short_bag) as r, BagWriter(tmp_path / name) as w:
            for topic, t in r.topics.items():
                w.add_topic(topic, t.msgtype, t.offered_qos)
            margins = [m for m in r.messages(["/tipover/margin"])]
            victim = margins[len(margins) // 2]
            msg = r.decode(victim)
            newer = dataclasses.replace(msg.input_pitch_stamp, sec=msg.input_pitch_stamp.sec + 1)
            timer = dataclasses.replace(msg, level=int(AlertLevel.STALE), input_pitch_stamp=newer)
            for m in r.messages():
                w.write(m.topic, m.data, m.log_ns)
            w.write("/tipover/margin", r.store.serialize_cdr(timer, victim.msgtype),
                    victim.log_ns + offset)  # fmt: skip
        with BagReader(tmp_path / name) as r:
            got = recorded_inputs(r)
        with BagReader(short_bag) as r:
            assert got == recorded_inputs(r), name
        assert _outputs(evaluate_bag(tmp_path / name, inputs="recorded")) == reference, name


def test_cycles_the_node_did_not_answer_are_reported_and_do_not_run_ahead(short_bag, tmp_path):
    """A node that ran behind: no margins for 0.1 s, then one whose valve inputs are older.

    The cycles it did not answer are reported. The replay runs them with the bag's view, but
    not beyond what the node had at its next answer, so that answer's inputs are the node's
    (not reported as missing from the bag).
    """
    import dataclasses

    from tipover_predictor.bags.evaluate import evaluate_bag
    from tipover_predictor.bags.reader import BagReader
    from tipover_predictor.bags.writer import BagWriter

    with BagReader(short_bag) as r, BagWriter(tmp_path / "behind") as w:
        for topic, t in r.topics.items():
            w.add_topic(topic, t.msgtype, t.offered_qos)
        dropped, first_after, window = [], None, None
        for m in r.messages():
            t = (m.log_ns - r.start_ns) * 1e-9
            if m.topic == "/tipover/margin" and 1.5 <= t < 1.6:
                msg = r.decode(m)
                window = window or msg  # the node's view when it fell behind
                dropped.append(msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9)
                continue
            if m.topic == "/tipover/margin" and t >= 1.6 and first_after is None:
                # its answer after the gap: the valve commands since then not taken yet
                first_after = dataclasses.replace(
                    r.decode(m), input_boom_valve_stamp=window.input_boom_valve_stamp,
                    input_stick_valve_stamp=window.input_stick_valve_stamp,
                )  # fmt: skip
                w.write(m.topic, r.store.serialize_cdr(first_after, m.msgtype), m.log_ns)
                continue
            w.write(m.topic, m.data, m.log_ns)
    ev = evaluate_bag(tmp_path / "behind", inputs="recorded")
    assert len(dropped) == 5 and ev.unanswered == pytest.approx(dropped, abs=1e-6)
    assert not ev.incomplete
    after = next(c for c in ev.cycles if c.time > dropped[-1])
    assert after.out.inputs.boom == pytest.approx(
        window.input_boom_valve_stamp.sec + window.input_boom_valve_stamp.nanosec * 1e-9, abs=1e-6
    )


def test_recorded_inputs_missing_from_the_bag_are_reported(short_bag, tmp_path, caplog):
    from tipover_predictor.bags.evaluate import evaluate_bag

    def drop_boom(topic, t, log_ns):
        return None if topic == "/valves/boom" and t < 2.0 else log_ns

    _rewrite(short_bag, tmp_path / "dropped", drop_boom)
    ev = evaluate_bag(tmp_path / "dropped", inputs="recorded")
    assert ev.incomplete and ev.incomplete[-1] - ev.cycles[0].time < 2.0 + 1e-3
    assert "inputs the bag does not hold" in caplog.text
    with pytest.raises(Exception, match="needs the live /tipover/margin"):
        _rewrite(
            short_bag,
            tmp_path / "no_margins",
            lambda topic, t, log_ns: None if topic == "/tipover/margin" else log_ns,
        )
        evaluate_bag(tmp_path / "no_margins", inputs="recorded")


def test_recorded_inputs_skip_what_the_node_never_had_and_report_what_the_bag_lacks(
    short_bag, tmp_path, caplog
):
    """The payload estimate remembers every joint state since the node's first.

    A bag that starts later than that is reported.
    """
    from tipover_predictor.bags.evaluate import evaluate_bag

    def late_start(topic, t, log_ns):
        return None if topic == "/joint_states" and t < 0.5 else log_ns

    _rewrite(short_bag, tmp_path / "late_start", late_start)
    ev = evaluate_bag(tmp_path / "late_start", inputs="recorded")
    assert "joint states 0.500 s before the bag's first" in caplog.text
    assert ev.cycles


def test_outputs_bag_csv_and_alerts(short_bag, tmp_path):
    from rosbags.highlevel import AnyReader

    from tipover_predictor.bags.evaluate import evaluate_bag

    ev = evaluate_bag(short_bag, output=tmp_path / "out", csv_path=tmp_path / "out.csv")
    with AnyReader([tmp_path / "out"]) as reader:
        alerts = [
            reader.deserialize(raw, c.msgtype)
            for c, _, raw in reader.messages()
            if c.topic == "/tipover/alert"
        ]
        counts = {c.topic: c.msgcount for c in reader.connections}
    assert counts["/tipover/margin"] == len(ev.cycles)
    levels = [int(c.out.level) for c in ev.cycles]
    changes = 1 + sum(a != b for a, b in itertools.pairwise(levels))
    assert changes <= len(alerts) <= changes + 3  # on each change, plus a 1 s heartbeat
    assert [a.level for a in alerts][-1] == levels[-1]
    with (tmp_path / "out.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == len(ev.cycles)
    assert [r["level_name"] for r in rows] == [c.out.level_name for c in ev.cycles]
    assert float(rows[0]["t"]) == 0.0 and float(rows[-1]["t"]) == pytest.approx(3.0, abs=0.02)


def test_pitch_from_base_state_agrees_with_imu(short_bag):
    from tipover_predictor.bags.evaluate import Settings, evaluate_bag

    imu = evaluate_bag(short_bag, settings=Settings(pitch_source="imu"))
    base = evaluate_bag(short_bag, settings=Settings(pitch_source="base_state"))
    a = np.array([c.out.pitch for c in imu.cycles], dtype=float)
    b = np.array([c.out.pitch for c in base.cycles], dtype=float)
    np.testing.assert_allclose(a, b, atol=1e-9)
    assert [c.out.level for c in imu.cycles] == [c.out.level for c in base.cycles]


def test_gap_in_joint_states_gives_stale_cycles(short_bag, tmp_path):
    from tipover_core.alerts import AlertLevel
    from tipover_predictor.bags.evaluate import evaluate_bag
    from tipover_predictor.bags.reader import BagReader

    with BagReader(short_bag) as r:
        t0 = r.start_ns
    # the joint states stop for 0.5 s; the IMU goes on
    _rewrite(short_bag, tmp_path / "gap",
             lambda topic, t, log_ns: None if topic == "/joint_states" and 1.5 <= t < 2.0
             else log_ns)  # fmt: skip
    ev = evaluate_bag(tmp_path / "gap")
    gap = [c for c in ev.cycles if 1.5 < c.time - t0 * 1e-9 < 2.0]
    stale = [c for c in gap if c.out.level == AlertLevel.STALE]
    assert stale and all("joint state is" in c.out.reason for c in stale)
    assert 0.2 < stale[0].time - t0 * 1e-9 - 1.49 < 0.25  # after stale_s
    assert len(stale) == pytest.approx(0.3 * 50, abs=2)  # every cycle period meanwhile


def test_params_file_gives_the_node_defaults():
    from tipover_predictor.bags.evaluate import Settings

    path = (
        Path(__file__).resolve().parents[2] / "ros2_ws/src/tipover_predictor/config/predictor.yaml"
    )
    s = Settings.from_params_file(path)
    assert s.monitor == Settings().monitor
    assert s.pitch_source == "imu" and s.alert_heartbeat_s == 1.0


def test_summary_figures():
    from tipover_core.alerts import AlertLevel as L
    from tipover_predictor.bags.summary import GroundTruth, summarize

    stamps = 100.0 + 0.02 * np.arange(500)  # 10 s of cycles
    levels = np.full(500, int(L.OK))
    levels[:10] = L.STALE
    levels[100:150] = L.CAUTION
    levels[150:300] = L.WARNING
    levels[300:400] = L.DANGER
    truth = GroundTruth()
    for k in range(1000):
        truth.stamps.append(100.0 + 0.01 * k)
        truth.pitch.append(0.1 * math.sin(math.pi * k / 1000))  # peak 0.1 rad at 5 s
        truth.phase.append(2 if 700 <= k < 800 else 1)  # lift-off at 7 s
        truth.rear_height.append(0.4 + (0.2 if 700 <= k < 800 else 0.0))
    s = summarize(stamps, levels, truth)
    assert s.t0 == 100.0 and s.cycles == 500
    assert s.first == {
        "CAUTION": pytest.approx(2.0),
        "WARNING": pytest.approx(3.0),
        "DANGER": pytest.approx(6.0),
    }
    assert s.liftoff == pytest.approx(7.0) and s.warning_lead == pytest.approx(4.0)
    assert s.danger_lead == pytest.approx(1.0)
    assert s.peak_pitch == pytest.approx(0.1) and s.t_peak == pytest.approx(5.0)
    assert s.max_rear_lift == pytest.approx(0.2)
    assert s.time_at_level == pytest.approx(
        {"OK": 3.8, "CAUTION": 1.0, "WARNING": 3.0, "DANGER": 2.0, "STALE": 0.2}
    )
    safe = summarize(stamps, np.zeros(500, dtype=int), GroundTruth())
    assert math.isnan(safe.liftoff) and math.isinf(safe.first["WARNING"])


def test_compare_finds_every_cycle_identical_and_then_the_moved_ones(short_bag):
    import dataclasses

    from tipover_core.monitor import MonitorConfig
    from tipover_predictor.bags.compare import compare_with_recorded, format_comparison
    from tipover_predictor.bags.evaluate import Settings, evaluate_bag

    same = compare_with_recorded(short_bag, evaluate_bag(short_bag).cycles)
    assert same.recorded == same.matched == same.identical > 100 and same.first is None
    heavier = Settings(monitor=dataclasses.replace(MonitorConfig(), payload=6000.0))
    moved = compare_with_recorded(short_bag, evaluate_bag(short_bag, settings=heavier).cycles)
    assert moved.matched == same.matched and moved.identical < moved.matched
    assert moved.fields["payload_mass"] == moved.matched - moved.identical
    assert "first difference at" in format_comparison(moved, 0.0)
