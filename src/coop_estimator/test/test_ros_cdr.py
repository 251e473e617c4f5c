"""The serialized-message readers and writers of the 1 kHz streams (coop_estimator.ros.cdr) against
rclpy's own serializer, and the message conversions of the status (coop_estimator.ros.convert)."""

from __future__ import annotations

import array

import numpy as np
import pytest
from builtin_interfaces.msg import Time
from coop_msgs.msg import ArmState, ControllerStatus, JointCommand, WrenchBank
from rclpy.serialization import deserialize_message, serialize_message

from coop_estimator.ros import cdr as m
from coop_estimator.ros.convert import pose_msg, stamp_ns, time_msg, wrench_array, wrench_msg
from coop_estimator.spatial import rpy_from_quaternion

RNG = np.random.default_rng(7)


def _time(rng: np.random.Generator) -> Time:
    return Time(sec=int(rng.integers(0, 2**31 - 1)), nanosec=int(rng.integers(0, 10**9)))


@pytest.mark.parametrize("trial", range(20))
def test_arm_state_view_reads_what_rclpy_wrote(trial: int) -> None:
    rng = np.random.default_rng(trial)
    n = int(rng.integers(0, 9))
    msg = ArmState()
    msg.header.stamp = _time(rng)
    msg.header.frame_id = "base_" * int(rng.integers(0, 3)) + str(trial)
    msg.robot_id = int(rng.integers(0, 256))
    msg.seq = int(rng.integers(0, 2**63))
    js = msg.joint_state
    js.header.stamp = _time(rng)
    js.header.frame_id = "x" * int(rng.integers(0, 5))
    js.name = [f"joint_{'j' * int(rng.integers(0, 4))}{i}" for i in range(n)]
    sizes = rng.integers(0, 9, 3) if trial % 2 else (n, n, n)
    js.position, js.velocity, js.effort = (array.array("d", rng.normal(size=int(k))) for k in sizes)
    view = m.arm_state_view(serialize_message(msg))
    assert view.stamp_ns == msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
    assert (view.robot_id, view.seq, view.names) == (msg.robot_id, msg.seq, n)
    for got, want in ((view.position, js.position), (view.velocity, js.velocity), (view.effort, js.effort)):
        np.testing.assert_array_equal(got, np.array(want, dtype=float))
        assert not got.flags.writeable


@pytest.mark.parametrize("applied", [0, 1, 6])
def test_arm_state_view_reads_wrist_readings_and_tolerates_the_older_schema(applied: int) -> None:
    """``wrist_readings`` (seed 000's F/T stream count, the last field) is read; an ArmState of
    the schema before that field (the same bytes up to it, with or without end padding) reads 0,
    the rest unchanged."""
    msg = ArmState()
    msg.robot_id, msg.seq = 1, 77
    msg.joint_state.position = array.array("d", [0.1, -0.2])
    msg.applied_command = array.array("d", np.arange(applied, dtype=float))
    msg.wrist_readings = 123_456
    data = serialize_message(msg)
    view = m.arm_state_view(data)
    assert view.wrist_readings == 123_456 and view.applied.tolist() == list(range(applied))
    end = data.rindex((123_456).to_bytes(4, "little"))      # where the older schema ended
    for older in (data[:end], data[:end] + bytes((4 - end) % 8)):   # as is, or padded to 8 (CDR end padding)
        view = m.arm_state_view(older)
        assert view.wrist_readings == 0 and view.seq == 77 and view.applied.tolist() == list(range(applied))
        np.testing.assert_array_equal(view.position, [0.1, -0.2])


@pytest.mark.parametrize("team", [1, 2, 3, 7])
def test_wrench_bank_view_and_writer_round_trip(team: int) -> None:
    bank = RNG.normal(size=(team, 6))
    ages = np.abs(RNG.normal(size=team))
    ages[0] = np.inf                                   # never heard is inf on the wire
    health = RNG.integers(0, 4, size=team).astype(np.uint8)
    writer = m.WrenchBankWriter("world", sender_id=team - 1, team_size=team)
    data = writer.pack(1_234_567_890_123, 42, bank, ages, health)
    msg = deserialize_message(data, WrenchBank)
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (1234, 567_890_123)
    assert (msg.header.frame_id, msg.sender_id, msg.seq, msg.team_size) == ("world", team - 1, 42, team)
    np.testing.assert_array_equal(np.array(msg.wrenches), bank.ravel())
    np.testing.assert_array_equal(np.array(msg.ages), ages)
    np.testing.assert_array_equal(np.frombuffer(bytes(msg.health), dtype=np.uint8), health)
    view = m.wrench_bank_view(serialize_message(msg))
    assert view.header.stamp == msg.header.stamp and view.header.frame_id == "world"
    assert (view.stamp_ns, view.sender_id, view.seq, view.team_size) == (1_234_567_890_123, team - 1, 42, team)
    np.testing.assert_array_equal(view.wrenches, bank.ravel())
    np.testing.assert_array_equal(view.ages, ages)
    np.testing.assert_array_equal(view.health, health)
    data2 = writer.pack(5, 43, -bank, ages + 1.0, 3 - health)  # the template is reused: nothing of the first remains
    msg2 = deserialize_message(data2, WrenchBank)
    assert msg2.seq == 43 and msg2.header.stamp.nanosec == 5
    np.testing.assert_array_equal(np.array(msg2.wrenches), -bank.ravel())
    np.testing.assert_array_equal(np.array(msg2.ages), ages + 1.0)
    np.testing.assert_array_equal(np.frombuffer(bytes(msg2.health), dtype=np.uint8), 3 - health)
    with pytest.raises(m.CdrError, match="ages"):
        writer.pack(5, 44, bank, ages[:-1], health)


@pytest.mark.parametrize("shared", [0, 10])
def test_law_shared_values_round_trip_and_a_bank_without_the_field_reads_as_empty(shared: int) -> None:
    """WrenchBank.law_shared (what a law shares, e.g. seed 003's parameter copy) through the writer,
    rclpy and the view; a bank serialized before the field existed (bytes ending after health) reads
    with an empty law_shared."""
    values = RNG.normal(size=shared)
    writer = m.WrenchBankWriter("world", sender_id=1, team_size=2, shared=shared)
    data = writer.pack(7, 3, np.zeros((2, 6)), np.zeros(2), np.zeros(2, dtype=np.uint8), values)
    msg = deserialize_message(data, WrenchBank)
    np.testing.assert_array_equal(np.array(msg.law_shared), values)
    np.testing.assert_array_equal(m.wrench_bank_view(data).shared, values)
    np.testing.assert_array_equal(m.wrench_bank_view(serialize_message(msg)).shared, values)  # rclpy's bytes
    if shared:
        with pytest.raises(m.CdrError, match="law-shared"):
            writer.pack(7, 4, np.zeros((2, 6)), np.zeros(2), np.zeros(2, dtype=np.uint8), values[:-1])
    old = bytes(data[:len(data) - 4 - 8 * shared]) if not shared else None
    if old is not None:  # the old layout: no law_shared count at all
        assert m.wrench_bank_view(old).shared.size == 0


@pytest.mark.parametrize("frame,joints,mode", [("base_0", 7, 0), ("base_12", 6, 1), ("", 1, 2)])
def test_joint_command_writer_matches_rclpy(frame: str, joints: int, mode: int) -> None:
    values = RNG.normal(size=joints)
    data = m.JointCommandWriter(frame, robot_id=3, mode=mode, joints=joints).pack(7 * 10**9 + 11, 2**40 + 1, values)
    msg = deserialize_message(data, JointCommand)
    assert (msg.header.frame_id, msg.robot_id, msg.mode, msg.seq) == (frame, 3, mode, 2**40 + 1)
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (7, 11)
    np.testing.assert_array_equal(np.array(msg.values), values)
    ref = JointCommand()
    ref.header.stamp, ref.header.frame_id, ref.robot_id, ref.seq, ref.mode = msg.header.stamp, frame, 3, 2**40 + 1, mode
    ref.values = array.array("d", values)
    assert len(serialize_message(ref)) == len(data)


@pytest.mark.parametrize("trial", range(20))
def test_cdr_writer_writes_what_rclpy_reads(trial: int) -> None:
    """CdrWriter field by field (a ControllerStatus: strings and sequences of every length from 0,
    so every alignment case between them) decodes to the message with those values."""
    rng = np.random.default_rng(100 + trial)

    def text() -> str:
        return "".join(rng.choice(list("abcdé_")) for _ in range(int(rng.integers(0, 9))))

    def floats(k: int) -> list[float]:
        return rng.normal(size=k).tolist()

    t_ns = stamp_ns(_time(rng))
    frame, reason, law = text(), text(), text()
    robot_id, state, mode = (int(v) for v in rng.integers(0, 256, 3))
    seq, *counts = (int(v) for v in rng.integers(0, 2**63, 5))
    geometry, timing = floats(6 * 4 + 7 * 5 + 6), floats(3)
    k = int(rng.integers(0, 4))
    ages, neighbours, nseq = floats(k), [int(v) for v in rng.integers(0, 256, k)], [int(v) for v in rng.integers(0, 2**63, k)]
    names = [text() for _ in range(int(rng.integers(0, 4)))]
    values = floats(int(rng.integers(0, 4)))
    w = m.CdrWriter().header(t_ns, frame).u8(robot_id, state).string(reason).u64(seq).f64(*geometry).f64(*timing)
    w.u64(*counts).f64_seq(ages).u8_seq(neighbours).u64_seq(nseq).string(law).u8(mode)
    got = deserialize_message(w.string_seq(names).f64_seq(values).bytes(), ControllerStatus)
    assert stamp_ns(got.header.stamp) == t_ns and got.header.frame_id == frame
    assert (got.robot_id, got.state, got.reason, got.seq) == (robot_id, state, reason, seq)
    g = iter(geometry)
    for field in ("own_wrench", "object_wrench", "environment_wrench", "internal_wrench"):
        assert wrench_array(getattr(got, field)).tolist() == [next(g) for _ in range(6)], field
    for field in ("object_desired", "object_reference"):
        p = getattr(got, field)
        assert [p.position.x, p.position.y, p.position.z, p.orientation.x, p.orientation.y, p.orientation.z,
                p.orientation.w] == [next(g) for _ in range(7)], field
    tw = got.object_reference_twist
    assert [tw.linear.x, tw.linear.y, tw.linear.z, tw.angular.x, tw.angular.y, tw.angular.z] == [next(g) for _ in range(6)]
    for field in ("ee_desired", "ee_reference", "ee_measured"):
        p = getattr(got, field)
        assert [p.position.x, p.position.y, p.position.z, p.orientation.x, p.orientation.y, p.orientation.z,
                p.orientation.w] == [next(g) for _ in range(7)], field
    assert [got.loop_period, got.loop_jitter, got.compute_time] == timing
    assert [got.missed_cycles, got.dropped_messages, got.invalid_messages, got.stale_events] == counts
    assert list(got.neighbour_age) == ages and list(got.in_neighbours) == neighbours
    assert list(got.neighbour_seq) == nseq and got.law == law and got.command_mode == mode
    assert list(got.law_state_names) == names and list(got.law_state) == values


def test_malformed_bytes_raise_cdr_error() -> None:
    good = serialize_message(WrenchBank(team_size=1, wrenches=array.array("d", [0.0] * 6),
                                        ages=array.array("d", [0.0]), health=[0]))
    assert m.wrench_bank_view(good).health.tolist() == [0]
    for cut in (len(good) - 5, 40):            # inside the health count / inside the wrenches
        with pytest.raises(m.CdrError, match="truncated"):
            m.wrench_bank_view(good[:cut])
    with pytest.raises(m.CdrError, match="not little-endian plain CDR"):
        m.wrench_bank_view(b"\x00\x00\x00\x00" + good[4:])
    with pytest.raises(m.CdrError, match="truncated"):
        m.arm_state_view(serialize_message(ArmState())[:10])
    with pytest.raises(m.CdrError, match="7 values for a message of 6"):
        m.JointCommandWriter("b", 0, 0, 6).pack(0, 0, np.zeros(7))


def test_status_conversions() -> None:
    x = np.array([0.1, -0.2, 0.3, 3.0, 0.2, -1.0])
    p = pose_msg(x)
    q = np.array([p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w])
    np.testing.assert_allclose(np.linalg.norm(q), 1.0, atol=1e-15)
    np.testing.assert_allclose(rpy_from_quaternion(q, x[3:]), x[3:], atol=1e-12)
    np.testing.assert_array_equal(wrench_array(wrench_msg(x)), x)
    assert stamp_ns(time_msg(12_345_678_901)) == 12_345_678_901
