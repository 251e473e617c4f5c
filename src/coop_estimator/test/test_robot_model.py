"""RobotModel: kinematics against finite differences, dynamics against Pinocchio's RNEA identities."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from coop_estimator.errors import ConfigurationError, ShapeError
from coop_estimator.robot_model import (PANDA_HAND_TO_TCP_Z, ROBOTS_DIR, UR10_URDF, JointLimits,
                                        RobotModel)

RNG_SEED = 7


@pytest.fixture(scope="module")
def panda() -> RobotModel:
    return RobotModel.from_name("panda")


@pytest.fixture(scope="module")
def ur10() -> RobotModel:
    return RobotModel.from_name("ur10")


def _random_state(robot: RobotModel, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    lo, hi = robot.limits.position_lower, robot.limits.position_upper
    q = lo + (hi - lo) * rng.uniform(0.1, 0.9, robot.n)
    qd = rng.uniform(-1.0, 1.0, robot.n)
    return q, qd


def _rotation_log(R: np.ndarray) -> np.ndarray:
    return pin.log3(R)


def test_panda_dimensions_frame_and_limits(panda: RobotModel) -> None:
    assert panda.n == 7
    assert panda.ee_frame == "panda_hand_tcp"
    np.testing.assert_allclose(panda.limits.velocity, [2.175] * 4 + [2.61] * 3, atol=0)
    np.testing.assert_allclose(panda.limits.torque, [87] * 4 + [12] * 3, atol=0)
    np.testing.assert_allclose(panda.limits.acceleration, [15, 7.5, 10, 12.5, 15, 20, 20], atol=0)
    np.testing.assert_allclose(panda.limits.jerk, [7500, 3750, 5000, 6250, 7500, 10000, 10000], atol=0)
    np.testing.assert_allclose(panda.limits.position_lower[3], -3.0718, atol=1e-12)  # URDF value


def test_panda_tcp_is_0_1034_m_along_hand_z(panda: RobotModel) -> None:
    model = panda.pinocchio_model
    data = model.createData()
    q = np.array([0.1, -0.4, 0.2, -2.0, 0.3, 1.8, 0.5])
    pin.framesForwardKinematics(model, data, q)
    T_hand = data.oMf[model.getFrameId("panda_hand")]
    T_tcp = data.oMf[model.getFrameId("panda_hand_tcp")]
    T_hand_tcp = (T_hand.inverse() * T_tcp).homogeneous
    expected = np.eye(4)
    expected[2, 3] = PANDA_HAND_TO_TCP_Z
    np.testing.assert_allclose(T_hand_tcp, expected, atol=1e-12)


def test_ur10_dimensions_and_limits(ur10: RobotModel) -> None:
    assert ur10.n == 6
    assert ur10.ee_frame == "tool0"
    np.testing.assert_allclose(ur10.limits.velocity, [2.094, 2.094, 3.14, 3.14, 3.14, 3.14], atol=0)
    np.testing.assert_allclose(ur10.limits.torque, [330, 330, 150, 54, 54, 54], atol=0)
    # UR10 DH (a2 = -0.612, a3 = -0.5723, d1 = 0.1273, d4 = 0.163941, d5 = 0.1157, d6 = 0.0922 m):
    # at q = 0, tool0 is at (a2 + a3, -(d4 + d6), d1 - d5) in UR's 'base' frame; the URDF root
    # (ROS base_link) is 'base' turned by pi about z, which flips x and y.
    T = ur10.update(np.zeros(6), np.zeros(6)).T_base_ee
    np.testing.assert_allclose(T[:3, 3], [0.612 + 0.5723, 0.163941 + 0.0922, 0.1273 - 0.1157], atol=1e-6)


@pytest.mark.parametrize("name", ["panda", "ur10"])
def test_jacobian_matches_finite_differences_of_pose(name: str) -> None:
    robot = RobotModel.from_name(name)
    rng = np.random.default_rng(RNG_SEED)
    q, _ = _random_state(robot, rng)
    J = robot.update(q, np.zeros(robot.n)).J
    T0 = robot.ee_pose(q)
    eps = 1e-6
    for k in range(robot.n):
        dq = np.zeros(robot.n)
        dq[k] = eps
        Tp, Tm = robot.ee_pose(q + dq), robot.ee_pose(q - dq)
        v = (Tp[:3, 3] - Tm[:3, 3]) / (2 * eps)  # point velocity, base axes
        w = _rotation_log(Tp[:3, :3] @ Tm[:3, :3].T) / (2 * eps)  # angular velocity, base axes
        np.testing.assert_allclose(J[:3, k], v, atol=1e-8)
        np.testing.assert_allclose(J[3:, k], w, atol=1e-8)
    np.testing.assert_allclose(robot.terms.T_base_ee, T0, atol=1e-14)


@pytest.mark.parametrize("name", ["panda", "ur10"])
def test_dynamics_identities(name: str) -> None:
    """M e_k = rnea(q, 0, e_k) - g, C qd + g = rnea(q, qd, 0), M SPD, Mdot - 2C skew-symmetric."""
    robot = RobotModel.from_name(name)
    model, data = robot.pinocchio_model, robot.pinocchio_model.createData()
    rng = np.random.default_rng(RNG_SEED + 1)
    q, qd = _random_state(robot, rng)
    t = robot.update(q, qd)
    n = robot.n
    g = pin.rnea(model, data, q, np.zeros(n), np.zeros(n))
    np.testing.assert_allclose(t.g, g, atol=1e-10)
    M_ref = np.column_stack([pin.rnea(model, data, q, np.zeros(n), e) - g for e in np.eye(n)])
    np.testing.assert_allclose(t.M, M_ref, atol=1e-10)
    np.testing.assert_allclose(t.M, t.M.T, atol=0)
    assert np.linalg.eigvalsh(t.M).min() > 0.0
    np.testing.assert_allclose(t.C @ qd + t.g, pin.rnea(model, data, q, qd, np.zeros(n)), atol=1e-10)
    eps = 1e-6
    M_dot = (robot.update(q + eps * qd, qd).M - robot.update(q - eps * qd, qd).M) / (2 * eps)
    S = M_dot - 2 * t.C
    np.testing.assert_allclose(S, -S.T, atol=1e-7)


@pytest.mark.parametrize("name", ["panda", "ur10"])
def test_bias_acceleration_is_jdot_qd(name: str) -> None:
    """dJ_qd = d/dt (J(q + t qd) qd) at t = 0 (central differences)."""
    robot = RobotModel.from_name(name)
    q, qd = _random_state(robot, np.random.default_rng(RNG_SEED + 2))
    dJ_qd = robot.update(q, qd, bias_acceleration=True).dJ_qd
    eps = 1e-6
    Jp = robot.update(q + eps * qd, qd).J
    Jm = robot.update(q - eps * qd, qd).J
    np.testing.assert_allclose(dJ_qd, (Jp - Jm) @ qd / (2 * eps), atol=1e-7)
    assert robot.update(q, qd).dJ_qd is None


def test_outputs_are_read_only_snapshots(panda: RobotModel) -> None:
    q = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8])
    qd = np.full(7, 0.2)
    first = panda.update(q, qd)
    M_first = first.M.copy()
    q[0] = 1.0  # the caller's array is not aliased
    assert first.q[0] == 0.0
    panda.update(q, qd)
    np.testing.assert_array_equal(first.M, M_first)
    for arr in (first.q, first.qd, first.T_base_ee, first.J, first.M, first.C, first.g):
        with pytest.raises(ValueError):
            arr[0] = 0.0


def test_update_rejects_bad_input(panda: RobotModel) -> None:
    with pytest.raises(ShapeError, match="q"):
        panda.update(np.zeros(6), np.zeros(7))
    with pytest.raises(ShapeError, match="qd"):
        panda.update(np.zeros(7), np.zeros((7, 1)))
    with pytest.raises(ConfigurationError, match="finite"):
        panda.update(np.array([0, 0, 0, np.nan, 0, 0, 0]), np.zeros(7))
    with pytest.raises(ConfigurationError, match="finite"):
        panda.update(np.zeros(7), np.full(7, np.inf))
    with pytest.raises(ShapeError):
        panda.update([0.0] * 8, [0.0] * 7)


def test_constructor_validation() -> None:
    with pytest.raises(ConfigurationError, match="name"):
        RobotModel.from_name("kuka")
    with pytest.raises(ConfigurationError, match="finger_opening"):
        RobotModel.from_name("panda", finger_opening=0.05)
    with pytest.raises(ConfigurationError, match="ee_frame"):
        RobotModel.from_name("ur10", ee_frame="no_such_frame")
    with pytest.raises(ConfigurationError, match="locked_joints"):
        RobotModel.from_urdf(ROBOTS_DIR / UR10_URDF, "tool0", locked_joints={"nope": 0.0})
    with pytest.raises(ConfigurationError, match="urdf"):
        RobotModel.from_urdf("/nonexistent.urdf", "tool0")
    with pytest.raises(ConfigurationError, match="velocity"):
        JointLimits(np.zeros(2), np.ones(2), np.array([1.0, 0.0]), np.ones(2), np.ones(2), np.ones(2))
    with pytest.raises(ConfigurationError, match="position_upper"):
        JointLimits(np.zeros(2), np.array([1.0, -1.0]), np.ones(2), np.ones(2), np.ones(2), np.ones(2))
    with pytest.raises(ShapeError, match="jerk"):
        JointLimits(np.zeros(2), np.ones(2), np.ones(2), np.ones(2), np.ones(3), np.ones(2))
    with pytest.raises(ConfigurationError, match="terms"):
        RobotModel.from_name("ur10").terms


def test_from_urdf_locks_joints_and_adds_frame() -> None:
    """UR10 with the wrist-3 joint locked at 0.5 rad and a TCP 0.2 m along tool0's z."""
    T_tool_tcp = np.eye(4)
    T_tool_tcp[2, 3] = 0.2
    robot = RobotModel.from_urdf(ROBOTS_DIR / UR10_URDF, "tcp", locked_joints={"wrist_3_joint": 0.5},
                                 T_parent_ee=T_tool_tcp, ee_parent_frame="tool0")
    full = RobotModel.from_name("ur10")
    assert robot.n == 5
    q5 = np.array([0.1, -1.0, 1.2, -0.5, 0.3])
    T_full = full.ee_pose(np.append(q5, 0.5))
    np.testing.assert_allclose(robot.ee_pose(q5), T_full @ T_tool_tcp, atol=1e-12)


def test_gravity_vector_is_configurable() -> None:
    up = RobotModel.from_name("ur10")
    down = RobotModel.from_name("ur10", gravity_base=[0.0, 0.0, 9.81])
    q = np.array([0.1, -1.0, 1.2, -0.5, 0.3, 0.2])
    np.testing.assert_allclose(down.update(q, np.zeros(6)).g, -up.update(q, np.zeros(6)).g, atol=1e-12)


@pytest.mark.parametrize("name", ["panda", "ur10"])
def test_snapshots_never_alias_pinocchio_data(name: str) -> None:
    """Every array of a snapshot keeps its values through later updates (the arrays Pinocchio
    returns are used without a second copy only because they are new arrays), and M is exactly
    symmetric (lower triangle copied from CRBA's upper one)."""
    robot = RobotModel.from_name(name)
    rng = np.random.default_rng(RNG_SEED + 5)
    q, qd = _random_state(robot, rng)
    first = robot.update(q, qd, bias_acceleration=True)
    kept = {f: np.array(getattr(first, f)) for f in ("T_base_ee", "J", "M", "C", "g", "dJ_qd")}
    np.testing.assert_array_equal(first.M, first.M.T)
    for _ in range(3):
        robot.update(*_random_state(robot, rng), bias_acceleration=True)
        robot.ee_pose(_random_state(robot, rng)[0])
    for f, value in kept.items():
        np.testing.assert_array_equal(getattr(first, f), value)
