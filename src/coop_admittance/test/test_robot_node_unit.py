"""The robot node's shell in one process, without traffic: input checks by reason, lockstep gating
and merging, the command re-check, the wrist reading choice, and the published messages (the
publishers are replaced by recorders)."""

from __future__ import annotations

import array
import copy
import math

import numpy as np
import pytest
import rclpy
from builtin_interfaces.msg import Time
from coop_msgs.msg import ArmState, ControllerStatus, JointCommand, WrenchBank
from geometry_msgs.msg import WrenchStamped
from rclpy.parameter import Parameter
from rclpy.serialization import deserialize_message, serialize_message

from coop_admittance.records import State
from coop_admittance import robot_node
from coop_admittance.loop_stats import NODE_STAGES
from coop_admittance.robot_io import INVALID_REASONS
from coop_admittance.robot_io.gate import START_MATCH_TIMEOUT_S
from coop_admittance.robot_node import RobotNode
from helpers.robot_team import PANDA_READY, board_team, team

DT_NS = 1_000_000


class _Recorder:
    """Stands in for a publisher: keeps what would have been published."""

    def __init__(self, msg_type: type | None = None, subscribers: int = 1) -> None:
        self.messages: list = []
        self._type = msg_type
        self.subscribers = subscribers

    def get_subscription_count(self) -> int:
        return self.subscribers

    def publish(self, msg: object) -> None:
        if isinstance(msg, bytes):  # the 1 kHz streams go out serialized
            msg = deserialize_message(msg, self._type)
        self.messages.append(copy.deepcopy(msg))


@pytest.fixture
def context(ros_domain):
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=ros_domain.domain_id)
    try:
        yield ctx
    finally:
        rclpy.try_shutdown(context=ctx)


def make_node(context, params: dict) -> RobotNode:
    overrides = [Parameter(name, value=value) for name, value in params.items()]
    node = RobotNode(context=context, parameter_overrides=overrides)
    node.cmd_pub, node.bank_pub = _Recorder(JointCommand), _Recorder(WrenchBank)
    node.status_pub = _Recorder(ControllerStatus)
    node.io.gate.matched = True  # no DDS peers here; the start-up matching gate has its own tests
    return node


def _time(ns: int) -> Time:
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def bank(sender: int, s: int, n: int = 3, values: list[float] | None = None, team_size: int | None = None,
         ages: list[float] | None = None, health: list[int] | None = None) -> bytes:
    """A serialized WrenchBank (the node subscribes to raw bytes); the team fresh and OK by default."""
    msg = WrenchBank()
    msg.header.stamp = _time(s * DT_NS)
    msg.sender_id = sender
    msg.seq = s + 1
    msg.team_size = n if team_size is None else team_size
    msg.wrenches = array.array("d", [0.0] * (6 * n) if values is None else values)
    msg.ages = array.array("d", [0.0] * n if ages is None else ages)
    msg.health = [0] * n if health is None else health
    return serialize_message(msg)


def arm(k: int, s: int, q: list[float] = PANDA_READY, robot_id: int | None = None) -> bytes:
    """A serialized ArmState."""
    msg = ArmState()
    msg.header.stamp = _time(s * DT_NS)
    msg.robot_id = k if robot_id is None else robot_id
    msg.seq = s
    js = msg.joint_state
    js.position = array.array("d", q)
    js.velocity = array.array("d", [0.0] * len(q))
    js.effort = array.array("d", [0.0] * len(q))
    return serialize_message(msg)


def test_each_bad_bank_is_dropped_and_counted_by_reason(context) -> None:
    """Robot 1 of a 4-robot graph hears robots 0 and 3 (edges 0->1, 1->2, 2->0, 2->3, 3->1)."""
    p = team(4, [(0, 1), (1, 2), (2, 0), (2, 3), (3, 1)], **{"consensus.k0": 400.0})[1]
    node = make_node(context, p)
    try:
        node._on_arm_state(arm(1, 10))
        good = bank(0, 9, 4)
        cases = [
            (bank(9, 9, 4), "bank_unknown_sender"),
            (bank(2, 9, 4), "bank_not_in_neighbour"),
            (bank(3, 9, 4), "bank_sender_mismatch"),          # robot 3's bank on robot 0's topic
            (bank(0, 9, 4, team_size=3), "bank_team_size"),
            (bank(0, 9, 4, values=[0.0] * 18), "bank_wrong_size"),
            (bank(0, 9, 4, values=[0.0] * 23 + [math.nan]), "bank_non_finite"),
            (bank(0, 9, 4, values=[math.inf] + [0.0] * 22 + [-math.inf]), "bank_non_finite"),
            (bank(0, 10 + 51, 4), "bank_stamp_future"),       # > own arm + 50 ms
            (bank(0, 9, 4, ages=[0.0, 0.0]), "bank_wrong_size"),  # team health of the wrong length
            (bank(0, 9, 4, health=[0, 0]), "bank_wrong_size"),
            (bank(0, 9, 4, ages=[0.0, math.nan, 0.0, 0.0]), "bank_non_finite"),
            (bank(0, 9, 4, ages=[0.0, -1.0, 0.0, 0.0]), "bank_non_finite"),
        ]
        for msg, reason in cases:
            before = dict(node.io.invalid)
            node._on_bank(0, msg)
            assert node.io.invalid[reason] == before[reason] + 1, reason
        node._on_bank(0, b"\x00\x01\x00\x00\x01\x02")           # truncated
        node._on_arm_state(b"garbage")                            # not CDR
        assert node.io.invalid["bank_malformed"] == 1 and node.io.invalid["arm_malformed"] == 1
        assert len(node.io.sets) == 0 and node.io._bank_ns[0] == -1   # none reached the synchronizer
        node._on_bank(0, good)
        node._on_bank(0, bank(0, 8, 4))
        assert node.io.invalid["bank_stamp_backwards"] == 1
        node._on_bank(0, bank(0, 10 + 50, 4))                   # exactly the timeout ahead: accepted
        assert node.io._bank_ns[0] == 60 * DT_NS
        assert node.io.counters["invalid_messages"] == 15 == sum(node.io.invalid.values())
        assert set(node.io.invalid) == set(INVALID_REASONS)
    finally:
        node.destroy_node()


def test_bad_arm_samples_are_dropped_or_answered_with_hold(context) -> None:
    node = make_node(context, board_team()[1])  # robot 1 hears robot 0
    try:
        node._on_arm_state(arm(1, 5, robot_id=2))
        assert node.io.invalid["arm_robot_id"] == 1 and node.io.pending is None
        node._on_arm_state(arm(1, 5))
        node._on_arm_state(arm(1, 5))                   # same stamp again: not after the previous
        node._on_arm_state(arm(1, 4))
        assert node.io.invalid["arm_stamp_backwards"] == 2
        node.tick()                                     # a valid sample: WAITING (robot 0 not heard)
        node._on_arm_state(arm(1, 6, q=PANDA_READY[:3]))
        node.tick()
        node._on_arm_state(arm(1, 7, q=[math.nan] + PANDA_READY[1:]))
        node.tick()
        assert node.io.invalid["arm_wrong_size"] == 1 and node.io.invalid["arm_non_finite"] == 1
        cmds = node.cmd_pub.messages
        assert [c.seq for c in cmds] == [5, 6, 7]       # every valid-stamped sample answered
        assert all(c.mode == JointCommand.MODE_VELOCITY and len(c.values) == 7 for c in cmds)
        assert all(np.all(np.isfinite(c.values)) for c in cmds)
        assert node.controller.state is State.HOLD and "NaN" in node.controller.reason
        statuses = node.status_pub.messages             # one per state change (WAITING, HOLD)
        assert [s.state for s in statuses] == [State.WAITING, State.HOLD]
        assert "values, expected 7" in statuses[1].reason and statuses[1].invalid_messages == 4
        assert [b.seq for b in node.bank_pub.messages] == [1, 2, 3]   # banks stamped 5, 6, 7 ms
        assert [b.header.stamp.nanosec for b in node.bank_pub.messages] == [5 * DT_NS, 6 * DT_NS, 7 * DT_NS]
        node._on_arm_state(arm(1, 8))
        node._on_arm_state(arm(1, 9))                   # realtime/late: the older one is never ticked
        assert node.io.counters["missed_cycles"] == 1
    finally:
        node.destroy_node()


def test_lockstep_waits_for_the_previous_banks_merges_exactly_them_and_stops_waiting_after_a_timeout(
        context) -> None:
    node = make_node(context, {**board_team()[1], "control.lockstep_wait_s": 0.05})
    try:
        node._on_arm_state(arm(1, 0))
        assert node.io.ready(node._peers_matched)                     # the first tick waits for no bank
        node.tick()
        node._on_arm_state(arm(1, 1))
        assert not node.io.ready(node._peers_matched)                 # needs robot 0's bank of t = 0
        node._on_bank(0, bank(0, 0, values=[1.0] * 18))
        node._on_bank(0, bank(0, 1, values=[2.0] * 18))  # t = 1 ms already there too (a fast neighbour)
        assert node.io.ready(node._peers_matched)
        node.tick()
        assert node.io.sets.merged_ns == 0 and list(node.io.sets._sets) == [DT_NS]   # exactly t_{k-1}; t_k kept
        np.testing.assert_array_equal(node.controller.bank._banks[0], np.ones((3, 6)))
        node._on_arm_state(arm(1, 2))
        assert node.io.ready(node._peers_matched)                     # the set of t = 1 ms is in
        node.tick()
        assert node.io.sets.merged_ns == DT_NS and node.controller.state is State.RUNNING
        node._on_arm_state(arm(1, 3))                   # robot 0 falls silent
        assert not node.io.ready(node._peers_matched)
        node.io.pending_since -= 0.06                     # ... for longer than lockstep_wait_s
        assert node.io.ready(node._peers_matched) and node.io.counters["lockstep_timeouts"] == 1
        node.tick()
        node._on_arm_state(arm(1, 4))
        assert node.io.ready(node._peers_matched)                     # no more waiting while robot 0 is lost
        node.tick()
        node._on_bank(0, bank(0, 4))
        node._on_arm_state(arm(1, 5))
        assert node.io.ready(node._peers_matched)
        node.tick()
        node._on_arm_state(arm(1, 6))
        assert not node.io.ready(node._peers_matched)                 # caught up: lockstep waits again
    finally:
        node.destroy_node()


def test_lockstep_start_waits_until_every_in_neighbour_bank_is_matched(context, monkeypatch) -> None:
    """The first tick waits until this robot's subscription to every in-neighbour's bank has
    matched a publisher (the banks are transient local: the early ones then still arrive)."""
    node = make_node(context, board_team()[1])
    node.io.gate.matched = False
    try:
        monkeypatch.setattr(type(node._bank_subs[0]), "get_publisher_count", lambda self: 0)
        node._on_arm_state(arm(1, 0))
        assert not node.io.ready(node._peers_matched)                 # robot 0's bank publisher not matched yet
        monkeypatch.setattr(type(node._bank_subs[0]), "get_publisher_count", lambda self: 1)
        assert node.io.ready(node._peers_matched)
        node.tick()
        monkeypatch.setattr(type(node._bank_subs[0]), "get_publisher_count", lambda self: 0)
        node._on_arm_state(arm(1, 1))                   # only the start is gated
        node._on_bank(0, bank(0, 0))
        assert node.io.ready(node._peers_matched)
    finally:
        node.destroy_node()


def test_banks_are_offered_and_requested_transient_local() -> None:
    from rclpy.qos import DurabilityPolicy, ReliabilityPolicy
    assert robot_node.BANK_QOS.durability == DurabilityPolicy.TRANSIENT_LOCAL
    assert robot_node.BANK_QOS.reliability == ReliabilityPolicy.RELIABLE


def test_lockstep_start_gate_gives_up_after_its_timeout(context, monkeypatch) -> None:
    node = make_node(context, board_team()[1])
    node.io.gate.matched = False
    try:
        monkeypatch.setattr(type(node._bank_subs[0]), "get_publisher_count", lambda self: 0)
        node._on_arm_state(arm(1, 0))
        assert not node.io.ready(node._peers_matched)
        node.io.pending_since -= START_MATCH_TIMEOUT_S + 0.1
        assert node.io.ready(node._peers_matched)
    finally:
        node.destroy_node()


def test_commands_are_re_checked_against_the_limits(context) -> None:
    node = make_node(context, board_team()[0])
    try:
        v_max = np.array(node.controller.model.limits.velocity)
        guard = node.io.guard
        inside = 0.5 * v_max
        np.testing.assert_array_equal(guard.values(inside), inside)
        out = guard.values(np.array([10.0, -10.0, math.nan, 0.0, 0.0, math.inf, 0.1]))
        np.testing.assert_array_equal(out, [v_max[0], -v_max[1], 0.0, 0.0, 0.0, 0.0, 0.1])
        assert guard.clipped == 1
        assert guard.values(None) is None
    finally:
        node.destroy_node()


def test_the_wrist_reading_of_a_tick_is_the_newest_before_its_instant(context) -> None:
    from coop_bringup.scenario import scenario_from_mapping
    from helpers.robot_team import WS
    data = {"experiment": {"name": "pipe"}, "scene_file": "../scenes/ur10x2_pipe.yaml", "team": {"k0": 100.0},
            "trajectory": {"type": "constant"}, "cases": {"p": {"external.enabled": False}}}
    sc = scenario_from_mapping(data, WS / "config" / "experiments" / "pipe.yaml")
    node = make_node(context, sc.robot_parameters(0, "p"))
    try:
        assert node.controller.model.ee_frame == "coop_grasp"  # the tool centre point

        def wrist(ms: int, fx: float) -> WrenchStamped:
            w = WrenchStamped()
            w.header.stamp = _time(ms * DT_NS)
            w.wrench.force.x = fx
            return w

        for ms, fx in ((0, 1.0), (5, 2.0), (10, 3.0)):
            node._on_wrist(wrist(ms, fx))
        node._on_wrist(wrist(5, 9.0))
        bad = wrist(15, 1.0)
        bad.wrench.torque.z = math.nan
        node._on_wrist(bad)
        assert node.io.invalid["wrist_stamp_backwards"] == 1 and node.io.invalid["wrist_non_finite"] == 1
        assert node.io._wrist_for(10 * DT_NS)[0] == 2.0    # newest strictly before t
        assert node.io._wrist_for(10 * DT_NS) is None      # already used
        assert node.io._wrist_for(15 * DT_NS)[0] == 3.0
    finally:
        node.destroy_node()


def test_lockstep_waits_for_every_wrist_reading_published_before_the_sample(context) -> None:
    """Seed 000's F/T stream has its own clock and losses: ArmState.wrist_readings says how many
    readings the bridge had published before the sample; the tick waits until that many arrived
    (an invalid one counts: it arrived, and a lost one was never published)."""
    from coop_bringup.scenario import scenario_from_mapping
    from helpers.robot_team import WS
    data = {"experiment": {"name": "pipe"}, "scene_file": "../scenes/ur10x2_pipe.yaml", "team": {"k0": 100.0},
            "trajectory": {"type": "constant"}, "cases": {"p": {"external.enabled": False}}}
    sc = scenario_from_mapping(data, WS / "config" / "experiments" / "pipe.yaml")
    node = make_node(context, {**sc.robot_parameters(0, "p", "lockstep"), "control.lockstep_wait_s": 0.05})
    q = [0.0, -1.2, 1.5, -1.9, -1.57, 0.0]

    def wrist(ms: int, fx: float) -> WrenchStamped:
        w = WrenchStamped()
        w.header.stamp = _time(ms * DT_NS)
        w.wrench.force.x = fx
        return w

    def sample(s: int, readings: int) -> bytes:
        msg = deserialize_message(arm(0, s, q), ArmState)
        msg.wrist_readings = readings
        return serialize_message(msg)

    try:
        assert node.io.gate.needs_wrist
        node._on_arm_state(sample(0, 0))
        assert node.io.ready(node._peers_matched)
        node.tick()
        node._on_bank(1, bank(1, 0, n=2))
        node._on_arm_state(sample(5, 2))
        assert not node.io.ready(node._peers_matched)       # banks in, no reading yet
        node._on_wrist(wrist(1, 1.0))
        assert not node.io.ready(node._peers_matched)       # one of two
        bad = wrist(3, 2.0)
        bad.wrench.force.y = math.nan
        node._on_wrist(bad)                                 # dropped as invalid, but it arrived
        assert node.io.invalid["wrist_non_finite"] == 1 and node.io.wrist_received == 2
        assert node.io.ready(node._peers_matched) and node.io.counters["lockstep_timeouts"] == 0
    finally:
        node.destroy_node()


def run_with_robot_0(node: RobotNode, ticks: int) -> None:
    """Robot 1 of the board team ticks samples 1..ticks, hearing robot 0's bank before each."""
    node._on_bank(0, bank(0, 0))
    for s in range(1, ticks + 1):
        node._on_arm_state(arm(1, s))
        node._on_bank(0, bank(0, s))
        node.tick()


def test_report_lists_counters_and_the_stages(context) -> None:
    node = make_node(context, {**board_team()[1], "stats_file": "/dev/null"})
    try:
        run_with_robot_0(node, 29)
        rep = node.report()
        assert rep["ticks"] == 29 and rep["state"] == "RUNNING" and rep["robot_id"] == 1
        assert set(rep["stage_us"]) == set(node.stats.columns) and set(NODE_STAGES) <= set(rep["stage_us"])
        assert all(v["median"] >= 0.0 for v in rep["stage_us"].values())
        assert rep["stage_us"]["tick"]["median"] > 0.0 and rep["stage_us"]["clik"]["median"] > 0.0
    finally:
        node.destroy_node()


def test_the_serialized_status_holds_every_field_of_its_tick(context) -> None:
    """ControllerStatus goes out as CDR bytes written field by field (status_msg.status_cdr): decoded
    by rclpy, each field is the tick's value (poses as quaternions of their Euler angles), and
    rclpy writes the decoded message back with the same length (the same alignment; rmw leaves its
    padding bytes uninitialized, so bytes are not compared)."""
    from coop_estimator.spatial import quaternion_from_rpy

    node = make_node(context, {**board_team()[1], "status.divisor": 1})
    raw: list[bytes] = []
    recorder = node.status_pub

    def keep(msg: object) -> None:
        raw.append(msg)
        recorder.publish(msg)

    node.status_pub = type("Keep", (), {"publish": staticmethod(keep)})()
    results = []
    io_tick = node.io.tick

    def tick():
        out = io_tick()
        results.append(out.result)
        return out

    node.io.tick = tick
    try:
        run_with_robot_0(node, 5)
        assert len(raw) == 5 and all(isinstance(b, bytes) for b in raw)
        again = serialize_message(deserialize_message(raw[-1], ControllerStatus))  # rclpy's own layout
        assert len(again) == len(raw[-1]) and deserialize_message(again, ControllerStatus) == recorder.messages[-1]
        st = recorder.messages[-1]
        t_ns, r = 5 * DT_NS, results[-1]
        assert st.header.stamp.sec * 1_000_000_000 + st.header.stamp.nanosec == t_ns and st.header.frame_id == "world"
        assert (st.robot_id, st.state, st.reason, st.seq) == (1, int(r.state), r.reason, 5)

        def vec(w) -> list[float]:
            return [w.force.x, w.force.y, w.force.z, w.torque.x, w.torque.y, w.torque.z]

        def pose(p) -> list[float]:
            o = p.orientation
            return [p.position.x, p.position.y, p.position.z, o.x, o.y, o.z, o.w]

        def expect_pose(x) -> list[float]:
            return list(x[:3]) + list(quaternion_from_rpy(x[3:]))

        assert vec(st.own_wrench) == list(r.h_own) and vec(st.object_wrench) == list(r.h_o)
        assert vec(st.environment_wrench) == list(r.gamma_env) and vec(st.internal_wrench) == list(r.h_int)
        for field, x in (("object_desired", r.x_od), ("object_reference", r.x_or), ("ee_desired", r.x_di),
                         ("ee_reference", r.x_ri), ("ee_measured", r.x_ee)):
            assert pose(getattr(st, field)) == expect_pose(x), field
        tw = st.object_reference_twist
        assert [tw.linear.x, tw.linear.y, tw.linear.z, tw.angular.x, tw.angular.y, tw.angular.z] == list(r.xd_or)
        assert st.compute_time == r.compute_s and st.loop_period > 0.0
        assert st.loop_jitter == abs(st.loop_period - node.options.period_s)
        assert list(st.in_neighbours) == [0] and list(st.neighbour_seq) == [node.io.neighbour_seq[0]]
        assert len(st.neighbour_age) == 1 and 0.0 <= st.neighbour_age[0] < 1e9
        assert (st.missed_cycles, st.invalid_messages, st.stale_events) == (0, 0, 0)
        assert st.law == node.controller.config.law and st.command_mode == int(node.controller.command_kind)
        assert list(st.law_state_names) == list(node.controller.law.STATE_NAMES)
        assert list(st.law_state) == [float(v) for v in r.law_state]
    finally:
        node.destroy_node()
