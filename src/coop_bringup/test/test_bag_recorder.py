"""The recorder's selection rules, timestamps and QoS handling (in-process rclpy, own ROS domain)."""

from __future__ import annotations

import struct
import time

import pytest

from coop_bringup.bag import BagReader
from coop_bringup.bag.recorder import PARAMS, RecorderConfig, _header_stamp
from coop_estimator.errors import ConfigurationError


def test_selection_rules(tmp_path):
    cfg = RecorderConfig(output=tmp_path / "x", topics=("robot_0/arm_state",), regex=r"/robot_\d+/wrench_bank",
                         exclude_regex=r"/robot_9/.*")
    assert cfg.topics == ("/robot_0/arm_state",)  # relative names are taken from the root namespace
    assert cfg.selects("/robot_0/arm_state", hidden=False)
    assert cfg.selects("/robot_1/wrench_bank", hidden=False)
    assert not cfg.selects("/robot_1/wrench_bank_x", hidden=False)  # the regex must match the whole name
    assert not cfg.selects("/robot_9/wrench_bank", hidden=False)
    assert not cfg.selects("/robot_1/wrench_bank", hidden=True)
    every = RecorderConfig(output=tmp_path / "y", all_topics=True, include_hidden_topics=True)
    assert every.selects("/_hidden/x", hidden=True) and every.selects("/anything", hidden=False)


@pytest.mark.parametrize("kwargs, field", [({}, "topics"), ({"regex": "("}, "regex"),
                                            ({"all_topics": True, "exclude_regex": "[z"}, "exclude_regex"),
                                            ({"all_topics": True, "publish_time": "later"}, "publish_time")])
def test_bad_configurations_name_the_parameter(tmp_path, kwargs, field):
    with pytest.raises(ConfigurationError) as info:
        RecorderConfig(output=tmp_path / "z", **kwargs)
    assert info.value.field == field


def test_header_stamp_from_cdr_bytes():
    le = b"\x00\x01\x00\x00" + struct.pack("<iI", 12, 345)
    be = b"\x00\x00\x00\x00" + struct.pack(">iI", 12, 345)
    assert _header_stamp(le, 4, -1) == _header_stamp(be, 4, -1) == 12_000_000_345
    assert _header_stamp(b"\x00\x01\x00\x00" + struct.pack("<iI", -3, 0), 4, 77) == 77  # before the epoch
    assert _header_stamp(b"\x00\x07\x00\x00" + struct.pack("<iI", 1, 0), 4, 77) == 77  # not plain CDR
    assert _header_stamp(b"\x00\x01\x00\x00", 4, 77) == 77  # too short


def test_declared_parameters():
    names = [p.name for p in PARAMS]
    assert len(names) == len(set(names))
    assert {"output", "topics", "regex", "qos_profile_overrides_path", "chunk_size", "chunk_interval"} <= set(names)


@pytest.fixture
def two_nodes(ros_domain):
    """A publishing node and the recorder's node in their own rclpy context (this test's domain)."""
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    context = rclpy.Context()
    rclpy.init(context=context, domain_id=ros_domain.domain_id, signal_handler_options=SignalHandlerOptions.NO)
    try:
        yield (rclpy.create_node("probe_pub", context=context),
               rclpy.create_node("probe_rec", context=context, start_parameter_services=False))
    finally:
        rclpy.try_shutdown(context=context)


@pytest.mark.integration
def test_recorder_loop_with_qos_override_in_process(two_nodes, tmp_path):
    """Discovery, the override of the adapted request, the wait-set loop and the timestamps."""
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    from coop_bringup.bag.recorder import Recorder
    from coop_bringup.msgtools import import_type

    pub_node, rec_node = two_nodes
    wb = import_type("coop_msgs/msg/WrenchBank")
    offer = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.TRANSIENT_LOCAL)
    pub_a = pub_node.create_publisher(wb, "/rec/a", offer)
    pub_b = pub_node.create_publisher(import_type("std_msgs/msg/String"), "/rec/b", offer)
    for i in range(20):  # transient_local: a late-joining reliable subscription still gets them
        m = wb()
        m.seq = i
        m.header.stamp.sec, m.header.stamp.nanosec = 100 + i, 5
        pub_a.publish(m)
    cfg = RecorderConfig(output=tmp_path / "bag", topics=("/rec/a", "/rec/b"),
                         qos_overrides={"/rec/b": {"reliability": "best_effort", "depth": 7}})
    recorder = Recorder(rec_node, cfg)
    deadline = time.monotonic() + 20
    while time.monotonic() < deadline and len(recorder.entries) < 2:
        recorder.discover()
        time.sleep(0.05)
    assert set(recorder.entries) == {"/rec/a", "/rec/b"}
    subs = {t: rec_node.get_subscriptions_info_by_topic(t)[0].qos_profile for t in ("/rec/a", "/rec/b")}
    assert (subs["/rec/a"].reliability, subs["/rec/a"].durability) == (ReliabilityPolicy.RELIABLE,
                                                                       DurabilityPolicy.TRANSIENT_LOCAL)
    assert subs["/rec/b"].reliability == ReliabilityPolicy.BEST_EFFORT  # the override won
    before = time.time_ns()
    recorder.run(lambda: recorder.entries["/rec/a"].count >= 20 or time.monotonic() > deadline)
    result = recorder.close()
    assert result.per_topic["/rec/a"] == 20
    assert pub_b.get_subscription_count() == 1
    with BagReader(tmp_path / "bag") as reader:
        a = reader.arrays("/rec/a", ["seq", "header.stamp"])
        assert list(a["seq"]) == list(range(20))
        assert list(a["publish_time"]) == [(100 + i) * 10**9 + 5 for i in range(20)]  # header.stamp
        assert ((a["log_time"] > before - 10**10) & (a["log_time"] <= time.time_ns())).all()  # receive time
        offered = reader.topics["/rec/b"].offered_qos_profiles
        assert [(q.reliability, q.durability) for q in offered] == [("reliable", "transient_local")]


@pytest.mark.integration
def test_messages_queued_while_the_recorder_sleeps_or_stops_are_all_written(two_nodes, tmp_path):
    """take_interval: the loop sleeps between takes so that one wake-up takes many messages; what
    arrives during the last sleep, or as the stop comes, is taken before the bag closes."""
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    from coop_bringup.bag.recorder import Recorder
    from coop_bringup.msgtools import import_type

    pub_node, rec_node = two_nodes
    wb = import_type("coop_msgs/msg/WrenchBank")
    pub = pub_node.create_publisher(wb, "/rec/burst", QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE))
    recorder = Recorder(rec_node, RecorderConfig(output=tmp_path / "bag", topics=("/rec/burst",),
                                                 take_interval=0.02))
    deadline = time.monotonic() + 20
    while time.monotonic() < deadline and (not recorder.entries or pub.get_subscription_count() < 1):
        recorder.discover()
        time.sleep(0.05)
    sent = 0

    def publish_then_maybe_stop() -> bool:  # 10 messages before each loop iteration, 30 iterations
        nonlocal sent
        for _ in range(10):
            m = wb()
            m.seq = sent
            pub.publish(m)
            sent += 1
        if sent < 300 and time.monotonic() < deadline:
            return False
        time.sleep(0.2)  # the last 10 arrive meanwhile: only the take after the loop writes them
        return True

    recorder.run(publish_then_maybe_stop)
    result = recorder.close()
    assert sent == 300 and result.per_topic["/rec/burst"] == 300
    with BagReader(tmp_path / "bag") as reader:
        assert list(reader.arrays("/rec/burst", ["seq"])["seq"]) == list(range(300))
