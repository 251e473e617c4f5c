"""Closed-chain constraints (seed 001 eq 10) against the rigid-body pose and finite differences."""

from __future__ import annotations

import numpy as np
import pytest

from coop_admittance.closed_chain import ClosedChain
from coop_admittance.euler import generalized_to_twist, pose_difference
from coop_estimator.errors import ConfigurationError, ShapeError
from coop_estimator.spatial import pose_matrix, pose_vector, rot_x, make_transform, transform_from_xyz_rpy

H = 1e-5  # [s] central differences: truncation ~H^2 * |x'''| ~ 1e-9, round-off ~1e-16/H


class _SmoothObject:
    """x_o(t) = a + b sin(w t + c) per coordinate (analytic derivatives)."""

    def __init__(self, rng: np.random.Generator) -> None:
        self.a = np.concatenate([rng.normal(0, 0.5, 3), rng.uniform(-2.5, 2.5, 3)])
        self.a[4] = rng.uniform(-0.6, 0.6)  # pitch stays within +-1.1 rad
        self.b = np.concatenate([rng.uniform(0.05, 0.3, 3), rng.uniform(0.1, 0.5, 3)])
        self.w = rng.uniform(0.5, 2.0, 6)
        self.c = rng.uniform(0, 2 * np.pi, 6)

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        s, co = np.sin(self.w * t + self.c), np.cos(self.w * t + self.c)
        return self.a + self.b * s, self.b * self.w * co, -self.b * self.w**2 * s


def _random_grasp(rng: np.random.Generator) -> ClosedChain:
    return ClosedChain(transform_from_xyz_rpy(rng.normal(0, 0.3, 3), rng.uniform(-1, 1, 3)))


@pytest.mark.parametrize("seed", range(5))
def test_pose_is_the_composed_transform(seed: int) -> None:
    rng = np.random.default_rng(seed)
    chain, obj = _random_grasp(rng), _SmoothObject(rng)
    for t in np.linspace(0.0, 5.0, 11):
        x_o, xd_o, xdd_o = obj(t)
        m = chain.ee_motion(x_o, xd_o, xdd_o)
        T_expected = pose_matrix(x_o) @ chain.T_obj_ee
        np.testing.assert_allclose(pose_matrix(m.x), T_expected, atol=1e-12)
        np.testing.assert_allclose(m.x, chain.ee_pose(x_o), atol=1e-14)
        np.testing.assert_allclose(chain.object_pose(T_expected), pose_matrix(x_o), atol=1e-12)


@pytest.mark.parametrize("seed", range(5))
def test_velocity_and_acceleration_against_finite_differences(seed: int) -> None:
    rng = np.random.default_rng(100 + seed)
    chain, obj = _random_grasp(rng), _SmoothObject(rng)
    for t in np.linspace(0.0, 5.0, 11):
        m = chain.ee_motion(*obj(t))
        mp = chain.ee_motion(*obj(t + H), phi_reference=m.x[3:])
        mm = chain.ee_motion(*obj(t - H), phi_reference=m.x[3:])
        np.testing.assert_allclose(pose_difference(mp.x, mm.x) / (2 * H), m.x_dot, atol=1e-7)
        np.testing.assert_allclose((mp.x_dot - mm.x_dot) / (2 * H), m.x_ddot, atol=1e-6)


def test_rigid_body_velocity_relations() -> None:
    rng = np.random.default_rng(3)
    chain, obj = _random_grasp(rng), _SmoothObject(rng)
    x_o, xd_o, xdd_o = obj(1.3)
    m = chain.ee_motion(x_o, xd_o, xdd_o)
    tw_o = generalized_to_twist(x_o[3:], xd_o)
    tw_k = generalized_to_twist(m.x[3:], m.x_dot)
    r = chain.virtual_stick(x_o[3:])
    np.testing.assert_allclose(tw_k[3:], tw_o[3:], atol=1e-12)  # same angular velocity
    np.testing.assert_allclose(tw_k[:3], tw_o[:3] + np.cross(tw_o[3:], r), atol=1e-12)


def test_branch_follows_the_reference_across_roll_pi() -> None:
    # gripper pointing down (roll = pi) on a board rotating about x through roll = pi
    chain = ClosedChain(make_transform(rot_x(np.pi), np.array([0.3, 0.1, 0.0])))
    phis = []
    ref = None
    for roll_o in np.linspace(-0.2, 0.2, 41):
        x_o = np.array([0.5, 0.0, 0.3, roll_o, 0.0, 0.1])
        m = chain.ee_motion(x_o, np.zeros(6), np.zeros(6), phi_reference=ref)
        ref = m.x[3:]
        phis.append(ref.copy())
    phis = np.array(phis)
    assert np.max(np.abs(np.diff(phis[:, 0]))) < 0.02  # continuous: no 2 pi jump
    np.testing.assert_allclose(phis[-1, 0] - phis[0, 0], 0.4, atol=1e-12)


def test_bad_inputs() -> None:
    with pytest.raises(ConfigurationError, match="T_obj_ee"):
        ClosedChain(np.diag([1.0, 1.0, 2.0, 1.0]))
    chain = ClosedChain(np.eye(4))
    with pytest.raises(ShapeError, match="x_o_dot"):
        chain.ee_motion(np.zeros(6), np.zeros(5), np.zeros(6))
    with pytest.raises(ConfigurationError, match="x_o_ddot"):
        chain.ee_motion(np.zeros(6), np.zeros(6), np.full(6, np.nan))
    with pytest.raises(ValueError):
        chain.T_obj_ee[0, 0] = 2.0  # read-only


def test_pose_vector_consistency_with_spatial() -> None:
    chain = ClosedChain(transform_from_xyz_rpy([0.1, -0.2, 0.05], [3.0, 0.1, -0.4]))
    x_o = np.array([0.2, 0.3, 0.4, 0.1, -0.2, 1.0])
    np.testing.assert_allclose(chain.ee_pose(x_o), pose_vector(pose_matrix(x_o) @ chain.T_obj_ee), atol=1e-14)
