"""The recorder node over real DDS: what is published is what the bag holds, on every stop.

The recorder runs as its own process; a publisher node lives in the test. SIGINT and SIGTERM
must lose nothing; after SIGKILL, ``recover`` must give back everything up to the last
flushed chunk.
"""

from __future__ import annotations

import signal
import time
from pathlib import Path

import pytest
from bag_helpers import assert_fields_equal, sample_messages

pytestmark = pytest.mark.ros

N = 60
DISCOVERY_TIMEOUT_S = 20.0


class Publishers:
    """A publisher per project topic, in the test process."""

    def __init__(self, context) -> None:
        import rclpy
        from rclpy.qos import QoSProfile

        from tipover_predictor.bags.topics import PROJECT_TOPICS

        self.node = rclpy.create_node("bag_test_publisher", context=context)
        self.pubs = {}
        for topic, msg in sample_messages(0).items():
            # the project's reliability and durability; a deep history so that a recorder
            # stalled by a loaded machine still gets every message
            p = PROJECT_TOPICS[topic][1]
            qos = QoSProfile(depth=1000, reliability=p.reliability, durability=p.durability)
            self.pubs[topic] = self.node.create_publisher(type(msg), topic, qos)

    def wait_matched(self, topics=None) -> None:
        deadline = time.monotonic() + DISCOVERY_TIMEOUT_S
        for topic in topics or self.pubs:
            while self.pubs[topic].get_subscription_count() == 0:
                assert time.monotonic() < deadline, f"the recorder never subscribed to {topic}"
                time.sleep(0.02)

    def publish(self, first: int, count: int, topics=None, period: float = 0.002) -> dict:
        sent: dict[str, list] = {}
        for i in range(first, first + count):
            for topic, msg in sample_messages(i).items():
                if topics is None or topic in topics:
                    self.pubs[topic].publish(msg)
                    sent.setdefault(topic, []).append(msg)
            time.sleep(period)
        return sent

    def close(self) -> None:
        self.node.destroy_node()


@pytest.fixture
def publishers(ros_context):
    p = Publishers(ros_context)
    try:
        yield p
    finally:
        p.close()


def _read(bag: Path) -> dict[str, list]:
    from tipover_predictor.bags.reader import BagReader

    got: dict[str, list] = {}
    with BagReader(bag) as r:
        assert not r.undecodable
        for m in r.messages():
            got.setdefault(m.topic, []).append(r.decode(m))
    return got


def _by_stamp(msgs):
    return sorted(msgs, key=lambda m: (m.header.stamp.sec, m.header.stamp.nanosec))


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_clean_stop_loses_nothing(tmp_path, processes, publishers, sig):
    from rosbags.highlevel import AnyReader

    bag = tmp_path / "bag"
    latched = sample_messages(999)["/tipover/alert"]
    publishers.pubs["/tipover/alert"].publish(latched)  # before the recorder exists
    rec = processes.start(
        "recorder", "tipover_predictor.bags.recorder_node", output=str(bag), flush_s=0.2
    )
    publishers.wait_matched()
    time.sleep(0.5)  # the latched alert reaches the late-joining recorder
    sent = publishers.publish(0, N)
    time.sleep(1.0)
    rec.send_signal(sig)
    assert rec.wait(timeout=15) == 0, processes.logs()
    sent["/tipover/alert"].insert(0, latched)
    got = _read(bag)
    assert set(got) == set(sent)
    for topic, msgs in sent.items():
        assert len(got[topic]) == len(msgs), topic
        for i, (e, a) in enumerate(zip(_by_stamp(msgs), _by_stamp(got[topic]), strict=True)):
            assert_fields_equal(e, a, f"{topic}[{i}]")
    with AnyReader([bag]) as reader:  # Jazzy-compatible metadata and schemas
        counts = {c.topic: c.msgcount for c in reader.connections}
        assert counts == {t: len(m) for t, m in sent.items()}
        for conn, _, raw in reader.messages():
            reader.deserialize(raw, conn.msgtype)
    log = processes.log("recorder")
    assert "0 dropped" in log and "Traceback" not in log


def test_sigkill_then_recover_keeps_every_flushed_chunk(tmp_path, processes, publishers):
    from tipover_predictor.bags.errors import BagError
    from tipover_predictor.bags.reader import BagReader
    from tipover_predictor.bags.recover import recover

    bag = tmp_path / "bag"
    topics = ["/joint_states", "/tipover/margin"]
    rec = processes.start(
        "recorder",
        "tipover_predictor.bags.recorder_node",
        output=str(bag),
        flush_s=0.2,
        topics=",".join(topics),
    )
    publishers.wait_matched(topics)
    first = publishers.publish(0, N, topics)
    time.sleep(1.5)  # the idle writer flushes its chunk within flush_s
    second = publishers.publish(N, N, topics, period=0.0)
    rec.send_signal(signal.SIGKILL)
    rec.wait(timeout=10)
    assert not (bag / "metadata.yaml").exists()
    with pytest.raises(BagError, match="truncated or damaged"):
        BagReader(bag)
    reports = recover(bag)
    assert len(reports) == 1 and reports[0].rebuilt
    got = _read(bag)
    for topic in topics:
        msgs = _by_stamp(got[topic])
        # everything before the kill, then a prefix (maybe empty) of what came after
        expected = first[topic] + second[topic][: len(msgs) - N]
        assert N <= len(msgs) <= 2 * N, topic
        for i, (e, a) in enumerate(zip(expected, msgs, strict=True)):
            assert_fields_equal(e, a, f"{topic}[{i}]")
    meta = (bag / "metadata.yaml").read_text()
    assert f"message_count: {sum(len(v) for v in got.values())}" in meta
    assert (bag / "bag_0.mcap.damaged").is_file()


def test_record_command_with_a_topic_list_and_split(tmp_path, processes, publishers):
    import yaml

    bag = tmp_path / "cli"
    rec = processes.start(
        "record", "tipover_predictor.bags", "record", "-o", str(bag), "/joint_states",
        "/valves/boom", "--split-duration", "0.2",
    )  # fmt: skip
    publishers.wait_matched(["/joint_states", "/valves/boom"])
    # 1.2 s of messages: the recorder logs reception times, and a recorder stalled by a loaded
    # machine can still take a burst within one 0.2 s file
    sent = publishers.publish(0, N, ["/joint_states", "/valves/boom", "/base/imu"], period=0.02)
    time.sleep(0.5)
    rec.send_signal(signal.SIGINT)
    assert rec.wait(timeout=15) == 0, processes.logs()
    got = _read(bag)
    assert set(got) == {"/joint_states", "/valves/boom"}  # /base/imu was not asked for
    assert len(got["/joint_states"]) == len(sent["/joint_states"])
    info = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert len(info["relative_file_paths"]) >= 2  # split every 0.2 s


def test_best_effort_publisher_of_a_project_topic_is_recorded(tmp_path, processes, ros_context):
    """A sensor driver's best-effort /base/imu: the recorder adapts its subscription."""
    import rclpy
    from rclpy.qos import qos_profile_sensor_data
    from sensor_msgs.msg import Imu

    bag = tmp_path / "bag"
    rec = processes.start("recorder", "tipover_predictor.bags.recorder_node", output=str(bag))
    node = rclpy.create_node("best_effort_imu", context=ros_context)
    pub = node.create_publisher(Imu, "/base/imu", qos_profile_sensor_data)
    deadline = time.monotonic() + DISCOVERY_TIMEOUT_S
    while pub.get_subscription_count() == 0:  # the up-front reliable one does not match
        assert time.monotonic() < deadline, processes.logs()
        time.sleep(0.02)
    time.sleep(0.3)
    sent = [sample_messages(i)["/base/imu"] for i in range(N)]
    for msg in sent:
        pub.publish(msg)
        time.sleep(0.005)
    time.sleep(0.5)
    rec.send_signal(signal.SIGINT)
    assert rec.wait(timeout=15) == 0, processes.logs()
    node.destroy_node()
    got = _read(bag)["/base/imu"]
    assert len(got) >= 0.95 * N  # best effort, on one machine: (nearly) all
    for e, a in zip(sent[N - len(got) :], got, strict=True):
        assert_fields_equal(e, a)
    assert "re-subscribing" in processes.log("recorder")


@pytest.mark.parametrize("topics", ["", "'*'"], ids=["project", "all"])  # YAML-quoted *
def test_a_namespaced_recorder_records_its_machine_under_the_root_names(
    tmp_path, processes, ros_context, topics
):
    """In /loader2 it records /loader2/joint_states as /joint_states, and not the root's."""
    import rclpy

    from tipover_predictor.bags.topics import PROJECT_TOPICS, node_topic

    bag = tmp_path / "bag"
    rec = processes.start(
        "recorder", "tipover_predictor.bags.recorder_node", "--ros-args", "-r",
        "__ns:=/loader2", output=str(bag), **({"topics": topics} if topics else {}),
    )  # fmt: skip
    profile = PROJECT_TOPICS["/joint_states"][1]
    ours = rclpy.create_node("machine", namespace="/loader2", context=ros_context)
    root = rclpy.create_node("other_machine", context=ros_context)
    msg_class = type(sample_messages(0)["/joint_states"])
    pubs = [
        n.create_publisher(msg_class, node_topic("/joint_states"), profile) for n in (ours, root)
    ]
    try:
        assert pubs[0].topic_name == "/loader2/joint_states"
        deadline = time.monotonic() + DISCOVERY_TIMEOUT_S
        while pubs[0].get_subscription_count() == 0:
            assert time.monotonic() < deadline, processes.logs()
            time.sleep(0.02)
        time.sleep(0.5)  # with "*", time for the recorder to see (and skip) the root's topic
        sent = [sample_messages(i)["/joint_states"] for i in range(N)]
        for i, msg in enumerate(sent):
            pubs[0].publish(msg)
            pubs[1].publish(sample_messages(N + i)["/joint_states"])
            time.sleep(0.005)
        time.sleep(0.5)
        rec.send_signal(signal.SIGINT)
        assert rec.wait(timeout=15) == 0, processes.logs()
    finally:
        ours.destroy_node()
        root.destroy_node()
    got = _read(bag)
    assert not any(t.startswith("/loader2") for t in got), sorted(got)
    assert len(got["/joint_states"]) == N
    for i, (e, a) in enumerate(zip(sent, _by_stamp(got["/joint_states"]), strict=True)):
        assert_fields_equal(e, a, f"/joint_states[{i}]")
