"""The robot node's ROS conventions in one process: its name and namespace from the command line,
parameters changed while it runs (validated, staged, applied before the next tick, reported), and
what it shows RViz (TF, joint states, markers) checked against its own controller."""

from __future__ import annotations

import numpy as np
import pytest
import rclpy
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState
from tf2_msgs.msg import TFMessage
from visualization_msgs.msg import MarkerArray

from coop_admittance.robot_node import RobotNode
from coop_estimator.errors import ConfigurationError
from coop_estimator.ros import naming
from coop_estimator.spatial import make_transform, matrix_from_quaternion
from helpers.robot_team import PANDA_READY, board_team
from test_robot_node_unit import _Recorder, arm, bank, context, make_node  # noqa: F401 (context: a fixture)


def _run(node: RobotNode, first: int, last: int) -> None:
    """Ticks first..last of robot 1 (its in-neighbour robot 0's bank of the previous instant)."""
    for s in range(first, last + 1):
        node._on_arm_state(arm(1, s))
        node._on_bank(0, bank(0, s))
        node.tick()


def _live_node(context, **overrides) -> RobotNode:
    node = make_node(context, {**board_team()[1], "control.warmup_s": 0.0, **overrides})
    node.diagnostics._pub = _Recorder()
    node.visuals._tf_pub, node.visuals._js_pub = _Recorder(TFMessage), _Recorder(JointState)
    node.visuals._marker_pub = _Recorder(MarkerArray)
    node._on_bank(0, bank(0, 0))
    return node


def test_a_gain_change_is_staged_then_applied_before_the_next_tick_and_reported(context) -> None:
    node = _live_node(context)
    try:
        _run(node, 1, 20)
        law = node.controller.law
        assert law.external.config.K.tolist() == [15.0, 15.0, 25.0, 7.5, 7.5, 7.5]
        result = node.set_parameters([Parameter("external.K", value=[1, 2, 3, 4, 5, 6])])[0]
        assert result.successful
        assert node.get_parameter("external.K").type_ == Parameter.Type.DOUBLE_ARRAY   # kept the declared type
        assert node.live.pending and law.external.config.K.tolist() == [15.0, 15.0, 25.0, 7.5, 7.5, 7.5]
        _run(node, 21, 21)
        assert not node.live.pending and law.external.config.K.tolist() == [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]
        assert node.controller.config.law_config.external.K.tolist() == [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]
        report = node.diagnostics._pub.messages[-1]
        assert report.header.stamp.nanosec == 21_000_000                   # the tick it took effect at
        params = next(s for s in report.status if s.name == "controller: parameters")
        values = {kv.key: kv.value for kv in params.values}
        assert values["revision"] == "1" and values["applied_at_control_time_s"] == "0.021"
        assert values["applied_before_tick_seq"] == "21"
        assert values["set.external.K"] == "[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]"
    finally:
        node.destroy_node()


def test_refused_changes_say_why_and_change_nothing(context) -> None:
    node = _live_node(context)
    try:
        cases = [(Parameter("consensus.k0", value=100.0), "read-only parameter: consensus.k0"),
                 (Parameter("robot.model", value="ur10"), "read-only parameter: robot.model"),
                 (Parameter("external.A", value=[0.5] * 6), "external.A"),                 # spec: every entry >= 1
                 (Parameter("external.D", value=[0.0, 75.0, 75.0, 50.0, 50.0, 50.0]), "D[0] = K[0] = 0 makes axis 0"),
                 (Parameter("internal.enabled", value="yes"), "internal.enabled"),
                 (Parameter("status.divisor", value=0), "status.divisor")]
        for param, reason in cases:
            result = node.set_parameters([param])[0]
            assert not result.successful and reason in result.reason, (param.name, result.reason)
        assert not node.live.pending and node.live.revision == 0
        assert node.get_parameter("consensus.k0").value == board_team()[1]["consensus.k0"]
    finally:
        node.destroy_node()


def test_a_change_applied_at_the_same_tick_gives_the_same_run(context) -> None:
    """Lockstep determinism: two nodes with the same inputs and the same change before tick 41
    publish bitwise the same banks and commands; the change does change them."""
    runs = []
    for change_at in (41, 41, None):
        node = _live_node(context)
        try:
            _run(node, 1, 40)
            if change_at is not None:
                assert node.set_parameters([Parameter("internal.K", value=[5.0] * 6),
                                            Parameter("internal.deadzone", value=[0.0] * 6)])[0].successful
            _run(node, 41, 80)
            runs.append((list(node.cmd_pub.messages), list(node.bank_pub.messages)))
        finally:
            node.destroy_node()
    assert runs[0] == runs[1]
    assert runs[0][0][:40] == runs[2][0][:40] and runs[0][0][40:] != runs[2][0][40:]


def test_output_rates_change_while_running(context) -> None:
    node = _live_node(context, **{"visualization.period_s": 0.005, "status.divisor": 10})
    try:
        _run(node, 1, 20)
        assert len(node.visuals._tf_pub.messages) == 4 and len(node.status_pub.messages) >= 2
        node.set_parameters([Parameter("visualization.period_s", value=0.0), Parameter("status.divisor", value=1)])
        before = len(node.status_pub.messages)
        _run(node, 21, 30)
        assert len(node.visuals._tf_pub.messages) == 4 and len(node.status_pub.messages) == before + 10
    finally:
        node.destroy_node()


def _pose(t) -> np.ndarray:
    """T (4, 4) of a geometry_msgs/TransformStamped."""
    tr, r = t.transform.translation, t.transform.rotation
    return make_transform(matrix_from_quaternion([r.x, r.y, r.z, r.w]), np.array([tr.x, tr.y, tr.z]))


def test_tf_of_the_arm_ends_at_the_controller_s_end_effector(context) -> None:
    """world -> base_1 -> robot_1/panda_link0 -> ... -> robot_1/panda_hand_tcp composed from the
    published transforms (the moving joints from /tf, the fixed ones from the URDF) is the pose of
    ee_1 that the controller's own kinematics gives, and the /tf entry base_1 -> ee_1 says so too."""
    node = _live_node(context, **{"visualization.period_s": 0.001})
    try:
        _run(node, 1, 3)
        frames = {t.child_frame_id: t for t in node.visuals._tf_pub.messages[-1].transforms}
        tree = node.visuals.tree
        T_root = {tree.root: np.eye(4)}
        for j in tree.joints:
            moving = frames.get(f"robot_1/{j.child}")
            assert (moving is not None) == (j.type == "revolute"), j.name      # fingers are locked: static
            T_root[j.child] = T_root[j.parent] @ (_pose(moving) if moving is not None else j.matrix(0.04))
        T_world_base = node.controller.config.T_world_base
        expected = T_world_base @ node.controller.model.ee_pose(np.array(PANDA_READY))
        np.testing.assert_allclose(T_world_base @ T_root["panda_hand_tcp"], expected, rtol=0, atol=1e-12)
        np.testing.assert_allclose(T_world_base @ _pose(frames["ee_1"]), expected, rtol=0, atol=1e-12)
        js = node.visuals._js_pub.messages[-1]
        assert list(js.name) == [f"panda_joint{i}" for i in range(1, 8)] and js.header.stamp.nanosec == 3_000_000
        np.testing.assert_array_equal(js.position, PANDA_READY)
        markers = node.visuals._marker_pub.messages[-1].markers
        assert [m.ns for m in markers] == ["robot_1/measured", "robot_1/internal", "robot_1/estimated_environment"]
        np.testing.assert_allclose([markers[0].points[0].x, markers[0].points[0].y, markers[0].points[0].z],
                                   expected[:3, 3], rtol=0, atol=1e-12)
    finally:
        node.destroy_node()


def _identity_with(context_args: list[str]):
    ctx = rclpy.Context()
    rclpy.init(args=["robot_node", "--ros-args", *context_args], context=ctx)
    return ctx


@pytest.mark.parametrize("args, fqn", [
    (["-r", "__ns:=/robot_1"], "/robot_1/controller"),
    (["-r", "__ns:=/robot_1", "-r", "__node:=arm"], "/robot_1/arm"),
    (["-p", "robot_id:=1"], "/robot_1/controller"),                     # namespace derived from the id
    (["-r", "__node:=robot_1", "-p", "robot_id:=1"], "/robot_1/robot_1"),  # the pre-issue-16 command line
])
def test_name_and_namespace_from_the_command_line(ros_domain, tmp_path, args: list[str], fqn: str) -> None:
    from coop_bringup.scenario import ros_params_file

    params = {k: v for k, v in board_team()[1].items() if k != "robot_id"}
    path = tmp_path / "p.yaml"
    path.write_text(ros_params_file("/**", params))
    ctx = _identity_with([*args, "--params-file", str(path)])
    try:
        identity, overrides = naming.probe_robot_identity(context=ctx)
        node = RobotNode(identity, overrides, context=ctx)
        try:
            assert node.get_fully_qualified_name() == fqn and node.k == 1
            names = {n for n, _ in node.get_subscriber_names_and_types_by_node(node.get_name(), node.get_namespace())}
            assert names == {"/robot_1/arm_state", "/robot_1/arm_status", "/robot_0/wrench_bank"}
        finally:
            node.destroy_node()
    finally:
        rclpy.try_shutdown(context=ctx)


def test_a_namespace_that_disagrees_with_robot_id_is_refused(ros_domain) -> None:
    ctx = _identity_with(["-r", "__ns:=/robot_2", "-p", "robot_id:=1"])
    try:
        with pytest.raises(ConfigurationError, match=r"robot_id = 1: expected 2, the id of the node's namespace "
                                                     r"/robot_2 \(or the namespace /robot_1\)"):
            naming.probe_robot_identity(context=ctx)
    finally:
        rclpy.try_shutdown(context=ctx)
