"""CLIK: convergence with the Pinocchio models, hard limits under large errors, null-space motion."""

from __future__ import annotations

import numpy as np
import pytest

from coop_admittance.clik import Clik, ClikConfig, rotation_error
from coop_estimator.errors import ConfigurationError, ShapeError
from coop_estimator.robot_model import RobotModel
from coop_estimator.spatial import pose_vector, rot_z, rpy_to_matrix

Q_PANDA = np.array([0.0, -0.5, 0.0, -2.0, 0.0, 1.8, 0.8])
Q_UR10 = np.array([0.3, -1.2, 1.5, -1.9, -1.5, 0.4])


@pytest.fixture(scope="module")
def panda() -> RobotModel:
    return RobotModel.from_name("panda")


@pytest.fixture(scope="module")
def ur10() -> RobotModel:
    return RobotModel.from_name("ur10")


def _run(model: RobotModel, clik: Clik, q: np.ndarray, ref, twist=None, steps: int = 3000,
         dts=None) -> tuple[np.ndarray, np.ndarray, list]:
    """Integrate q_dot exactly (the robot tracks its velocity command); return q, commands, statuses."""
    cmds, statuses = [], []
    twist = np.zeros(6) if twist is None else twist
    for k in range(steps):
        dt = 1e-3 if dts is None else dts[k]
        terms = model.update(q, np.zeros(model.n))
        r = ref(k) if callable(ref) else ref
        c = clik.step_terms(terms, r, twist, dt)
        cmds.append(c.q_dot)
        statuses.append(c)
        q = q + c.q_dot * dt
    return q, np.array(cmds), statuses


def test_rotation_error_is_the_rotation_vector() -> None:
    rng = np.random.default_rng(0)
    for angle in (0.0, 1e-10, 0.3, 2.0, np.pi - 1e-4, np.pi):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
        R_delta = np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K  # Rodrigues
        R = rpy_to_matrix(rng.uniform(-3, 3, 3))
        got = rotation_error(R_delta @ R, R)
        if angle >= np.pi - 1e-12:  # +-axis are the same rotation at pi
            np.testing.assert_allclose(np.abs(got), np.abs(angle * axis), atol=1e-7)
        else:
            np.testing.assert_allclose(got, angle * axis, atol=1e-9)


@pytest.mark.parametrize("name, q0", [("panda", Q_PANDA), ("ur10", Q_UR10)])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_reaches_a_reachable_pose(name: str, q0: np.ndarray, seed: int, panda, ur10) -> None:
    model = panda if name == "panda" else ur10
    rng = np.random.default_rng(seed)
    lo, hi = model.limits.position_lower, model.limits.position_upper
    q_goal = np.clip(q0 + rng.uniform(-0.4, 0.4, model.n), lo + 0.2, hi - 0.2)
    target = model.ee_pose(q_goal)
    for ref in (target, pose_vector(target)):  # (4, 4) or (6,) reference
        clik = Clik.from_model(model)
        q, _, st = _run(model, clik, q0.copy(), ref, steps=2000)
        assert np.abs(st[-1].error).max() < 1e-6, st[-1].error  # [m, rad]
        assert st[-1].status == "ok"


def test_tracks_a_moving_reference_with_feed_forward(panda) -> None:
    """A 5 cm/s straight line: the feed-forward twist leaves only the sampling lag."""
    T0 = panda.ee_pose(Q_PANDA)
    v = np.array([0.05, -0.03, 0.02, 0.0, 0.0, 0.1])

    def ref(k: int) -> np.ndarray:
        t = (k + 1) * 1e-3  # reference for the end of this step
        T = T0.copy()
        T[:3, 3] += v[:3] * t
        T[:3, :3] = rot_z(v[5] * t) @ T0[:3, :3]
        return T

    clik = Clik.from_model(panda)
    _, _, st = _run(panda, clik, Q_PANDA.copy(), ref, twist=v, steps=2000)
    # the error of a first-order loop with gain kp against a ramp of rate |v| sampled at dt: ~|v| dt
    assert np.abs(st[-1].error[:3]).max() < 1e-4
    assert np.abs(st[-1].error[3:]).max() < 2e-4


@pytest.mark.parametrize("name, q0", [("panda", Q_PANDA), ("ur10", Q_UR10)])
def test_never_exceeds_velocity_acceleration_jerk_limits(name: str, q0: np.ndarray, panda, ur10) -> None:
    model = panda if name == "panda" else ur10
    lim = model.limits
    rng = np.random.default_rng(42)
    n_steps = 4000
    dts = 1e-3 * rng.uniform(0.5, 2.0, n_steps)  # jittered control period
    targets = [np.concatenate([rng.uniform(-1.5, 1.5, 3), rng.uniform(-np.pi, np.pi, 3)]) for _ in range(6)]
    twists = [rng.normal(0, 2.0, 6) for _ in range(6)]  # large, inconsistent feed-forward

    def ref(k: int) -> np.ndarray:
        return targets[(k // 800) % 6]  # far (often unreachable) targets, switched every 800 steps

    clik = Clik(lim, ClikConfig(kp=np.full(6, 200.0)))
    cmds, stats = [], []
    q = q0.copy()
    for k in range(n_steps):
        terms = model.update(q, np.zeros(model.n))
        c = clik.step_terms(terms, ref(k), twists[(k // 800) % 6], dts[k])
        cmds.append(c.q_dot)
        stats.append(c.status)
        q = q + c.q_dot * dts[k]
    v = np.vstack([np.zeros(model.n), np.array(cmds)])
    a = np.diff(v, axis=0) / dts[:, None]
    jerk = np.diff(np.vstack([np.zeros(model.n), a]), axis=0) / dts[:, None]
    assert np.all(np.isfinite(v))
    assert np.all(np.abs(v) <= lim.velocity)
    assert np.all(np.abs(a) <= lim.acceleration)
    assert np.all(np.abs(jerk) <= lim.jerk)
    assert "limited" in stats                                   # the limits were actually hit
    assert np.max(np.abs(v) / lim.velocity) > 0.99              # up to the velocity limit
    assert np.max(np.abs(a) / lim.acceleration) > 0.99
    assert np.max(np.abs(jerk) / lim.jerk) > 0.99
    # joint positions stay inside the URDF limits (soft limit with margin 0.05 rad)
    assert np.all(q >= lim.position_lower) and np.all(q <= lim.position_upper)


def test_non_finite_input_brakes_within_the_limits(panda) -> None:
    lim = panda.limits
    clik = Clik.from_model(panda)
    q = Q_PANDA.copy()
    target = panda.ee_pose(Q_PANDA + 0.3)
    prev = np.zeros(7)
    for _ in range(200):  # get moving
        c = clik.step_terms(panda.update(q, np.zeros(7)), target, np.zeros(6), 1e-3)
        q = q + c.q_dot * 1e-3
    moving = np.abs(clik.last_command).max()
    assert moving > 0.1
    bad = target.copy()
    bad[0, 3] = np.nan
    speeds, prev, a_prev = [], clik.last_command, None
    for _ in range(1000):
        c = clik.step_terms(panda.update(q, np.zeros(7)), bad, np.zeros(6), 1e-3)
        assert c.status == "brake: non-finite pose_ref"
        assert np.all(np.isfinite(c.q_dot))
        a = (c.q_dot - prev) / 1e-3
        assert np.all(np.abs(a) <= lim.acceleration)
        if a_prev is not None:
            assert np.all(np.abs(a - a_prev) / 1e-3 <= lim.jerk)
        prev, a_prev = c.q_dot, a
        speeds.append(np.abs(c.q_dot).max())
        q = q + c.q_dot * 1e-3
    assert speeds[-1] == 0.0  # stopped
    c = clik.step(q, panda.ee_pose(q), np.full((6, 7), np.inf), target, np.zeros(6), 1e-3)
    assert c.status == "brake: non-finite J"


def test_null_space_motion_keeps_away_from_joint_limits_without_moving_the_ee(panda) -> None:
    q0 = Q_PANDA.copy()
    q0[0] = panda.limits.position_upper[0] - 0.1  # joint 1 close to its upper limit
    T0 = panda.ee_pose(q0)
    results = {}
    for k_null in (0.0, 2.0):
        clik = Clik(panda.limits, ClikConfig(k_null=k_null))
        q, _, st = _run(panda, clik, q0.copy(), T0, steps=3000)
        results[k_null] = q
        assert np.abs(st[-1].error).max() < 1e-6  # the end effector stays where it is [m, rad]
        drift = max(np.abs(s.error).max() for s in st)
        assert drift < 2e-4                        # also during the null-space motion
    mid = 0.5 * (panda.limits.position_lower + panda.limits.position_upper)
    np.testing.assert_allclose(results[0.0], q0, atol=1e-9)   # nothing to do without the null term
    assert results[2.0][0] < q0[0] - 0.3                      # joint 1 moved well away from its limit
    cost = lambda q: np.sum(((q - mid) / (panda.limits.position_upper - panda.limits.position_lower)) ** 2)
    assert cost(results[2.0]) < cost(q0)


def test_singularity_is_damped(ur10) -> None:
    q = np.array([0.0, -np.pi / 2, 0.0, -np.pi / 2, 0.0, 0.0])  # wrist singular configuration
    terms = ur10.update(q, np.zeros(6))
    clik = Clik.from_model(ur10)
    far = terms.T_base_ee.copy()
    far[:3, 3] += [0.1, 0.1, 0.1]
    c = clik.step_terms(terms, far, np.zeros(6), 1e-3)
    assert c.sigma_min < 1e-6 and c.damping == pytest.approx(0.04**2, rel=1e-6)
    assert np.all(np.isfinite(c.q_dot))


def test_bad_arguments(panda) -> None:
    clik = Clik.from_model(panda)
    terms = panda.update(Q_PANDA, np.zeros(7))
    with pytest.raises(ShapeError, match="J"):
        clik.step(terms.q, terms.T_base_ee, terms.J[:, :6], terms.T_base_ee, np.zeros(6), 1e-3)
    with pytest.raises(ShapeError, match="pose_ref"):
        clik.step_terms(terms, np.zeros(7), np.zeros(6), 1e-3)
    with pytest.raises(ConfigurationError, match="dt"):
        clik.step_terms(terms, terms.T_base_ee, np.zeros(6), 0.0)
    with pytest.raises(ConfigurationError, match="kp"):
        ClikConfig(kp=[1, 1, 1, 1, 1, 0])
    with pytest.raises(ConfigurationError, match="q_dot"):
        clik.reset(np.full(7, np.nan))


def test_error_and_dt_cache_are_exact(panda: RobotModel) -> None:
    """The pose error is [p_r - p; rotation_error(R_r, R)] bit for bit, and a step after a change
    of dt equals the step of a fresh CLIK holding the same previous command and acceleration
    (the per-dt products are recomputed, not reused)."""
    rng = np.random.default_rng(23)
    clik = Clik.from_model(panda)
    q = Q_PANDA.copy()
    for k in range(300):
        terms = panda.update(q, np.zeros(7))
        T_ref = terms.T_base_ee.copy()
        T_ref[:3, 3] += rng.normal(0.0, 0.02, 3)
        T_ref[:3, :3] = rpy_to_matrix(rng.normal(0.0, 0.05 if k % 7 else 1.5, 3)) @ T_ref[:3, :3]
        twist = rng.normal(0.0, 0.05, 6)
        dt = 1e-3 if k % 5 else float(rng.uniform(0.5e-3, 3e-3))
        fresh = Clik.from_model(panda)
        fresh._v, fresh._a = list(clik._v), list(clik._a)
        got = clik.step_terms(terms, T_ref, twist, dt)
        expected = fresh.step_terms(terms, T_ref, twist, dt)
        np.testing.assert_array_equal(got.q_dot, expected.q_dot)
        assert (got.scale, got.status, got.sigma_min, got.damping) == (expected.scale, expected.status,
                                                                       expected.sigma_min, expected.damping)
        np.testing.assert_array_equal(got.error[:3], T_ref[:3, 3] - terms.T_base_ee[:3, 3])
        np.testing.assert_array_equal(got.error[3:], rotation_error(T_ref[:3, :3], terms.T_base_ee[:3, :3]))
        q = q + got.q_dot * dt


@pytest.mark.parametrize("seed", range(5))
def test_restart_on_floats_is_reset_bit_for_bit(panda: RobotModel, seed: int) -> None:
    """Clik.restart (the laws' per-tick path) leaves the state reset leaves: the same next command,
    bit for bit, from commands and accelerations inside and beyond the limits."""
    rng = np.random.default_rng(seed)
    q = panda.limits.position_lower + 0.5 * (panda.limits.position_upper - panda.limits.position_lower)
    terms = panda.update(q, np.zeros(7))
    ref = pose_vector(terms.T_base_ee) + rng.normal(0.0, 0.02, 6)
    a, b = Clik.from_model(panda), Clik.from_model(panda)
    for _ in range(20):
        v = rng.normal(0.0, 1.5, 7) * panda.limits.velocity   # some beyond the velocity limit
        acc = rng.normal(0.0, 1.5, 7) * panda.limits.acceleration if rng.random() < 0.7 else None
        a.reset(v, acc)
        b.restart(v.tolist(), None if acc is None else acc.tolist())
        assert a.last_command_floats == b.last_command_floats
        ca = a.step(q, terms.T_base_ee, terms.J, ref, np.zeros(6), 1e-3).q_dot
        cb = b.step(q, terms.T_base_ee, terms.J, ref, np.zeros(6), 1e-3).q_dot
        assert ca.tobytes() == cb.tobytes()


def test_restart_refuses_what_reset_refuses(panda: RobotModel) -> None:
    clik = Clik.from_model(panda)
    with pytest.raises(ConfigurationError, match="q_dot"):
        clik.restart([0.0] * 6 + [float("nan")])
    with pytest.raises(ConfigurationError, match="q_ddot"):
        clik.restart([0.0] * 7, [float("inf")] + [0.0] * 6)
    with pytest.raises(ConfigurationError, match="q_dot"):
        clik.restart([0.0] * 6)
