"""World <-> base transforms: round trips, rigid-motion invariants, finite differences."""

from __future__ import annotations

import numpy as np
import pytest

from coop_admittance.euler import generalized_to_twist, pose_difference
from coop_admittance.frames import BaseFrame
from coop_estimator.errors import ConfigurationError
from coop_estimator.spatial import pose_matrix, shift_wrench, transform_from_xyz_rpy

H = 1e-5  # [s] central differences


def _frame(seed: int) -> BaseFrame:
    rng = np.random.default_rng(seed)
    return BaseFrame(transform_from_xyz_rpy(rng.normal(0, 1, 3), rng.uniform(-np.pi, np.pi, 3)))


def _traj(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    a = np.array([0.4, -0.2, 0.6, 2.9, 0.3, -1.0])
    b = np.array([0.1, 0.2, 0.05, 0.3, 0.2, 0.5])
    w = np.array([1.0, 1.3, 0.7, 0.9, 1.7, 1.1])
    return a + b * np.sin(w * t), b * w * np.cos(w * t), -b * w**2 * np.sin(w * t)


@pytest.mark.parametrize("seed", range(4))
def test_pose_round_trip_and_composition(seed: int) -> None:
    f = _frame(seed)
    x_w = _traj(0.3)[0]
    T_wx = pose_matrix(x_w)
    np.testing.assert_allclose(f.pose_to_world(f.pose_to_base(T_wx)), T_wx, atol=1e-12)
    np.testing.assert_allclose(f.T_world_base @ f.pose_to_base(T_wx), T_wx, atol=1e-12)
    x_b = f.pose_vector_to_base(x_w)
    np.testing.assert_allclose(pose_matrix(x_b), f.pose_to_base(T_wx), atol=1e-12)
    np.testing.assert_allclose(f.pose_vector_to_world(x_b, phi_reference=x_w[3:]), x_w, atol=1e-12)


@pytest.mark.parametrize("seed", range(4))
def test_motion_to_base_against_finite_differences(seed: int) -> None:
    f = _frame(10 + seed)
    for t in np.linspace(0.0, 4.0, 9):
        m = f.motion_to_base(*_traj(t))
        mp = f.motion_to_base(*_traj(t + H), phi_reference=m.x[3:])
        mm = f.motion_to_base(*_traj(t - H), phi_reference=m.x[3:])
        np.testing.assert_allclose(pose_difference(mp.x, mm.x) / (2 * H), m.x_dot, atol=1e-7)
        np.testing.assert_allclose((mp.x_dot - mm.x_dot) / (2 * H), m.x_ddot, atol=1e-6)
        back = f.motion_to_world(*m, phi_reference=_traj(t)[0][3:])
        for got, want in zip(back, _traj(t)):
            np.testing.assert_allclose(got, want, atol=1e-10)


def test_twists_and_wrenches_rotate_and_keep_power() -> None:
    f = _frame(3)
    rng = np.random.default_rng(0)
    tw, h = rng.normal(size=(2, 6))
    tw_b, h_b = f.twist_to_base(tw), f.wrench_to_base(h)
    assert np.isclose(tw_b @ h_b, tw @ h, atol=1e-12)  # power is frame-independent
    np.testing.assert_allclose(f.twist_to_world(tw_b), tw, atol=1e-14)
    np.testing.assert_allclose(f.wrench_to_world(h_b), h, atol=1e-14)
    # shifting the moment point commutes with the change of axes
    r = rng.normal(size=3)
    r_b = f.T_base_world[:3, :3] @ r
    np.testing.assert_allclose(f.wrench_to_base(shift_wrench(h, r)), shift_wrench(h_b, r_b), atol=1e-12)


def test_twist_motion_for_clik() -> None:
    f = _frame(5)
    x, xd, _ = _traj(1.0)
    T_bx, tw_b = f.twist_motion_to_base(x, xd)
    np.testing.assert_allclose(T_bx, f.pose_to_base(pose_matrix(x)), atol=1e-12)
    np.testing.assert_allclose(tw_b, f.twist_to_base(generalized_to_twist(x[3:], xd)), atol=1e-14)


def test_identity_frame_and_bad_input() -> None:
    f = BaseFrame(np.eye(4))
    m = f.motion_to_base(*_traj(0.5), phi_reference=_traj(0.5)[0][3:])
    for got, want in zip(m, _traj(0.5)):
        np.testing.assert_allclose(got, want, atol=1e-12)
    with pytest.raises(ConfigurationError, match="T_world_base"):
        BaseFrame(np.zeros((4, 4)))
    with pytest.raises(ConfigurationError, match="h_world"):
        f.wrench_to_base([np.inf, 0, 0, 0, 0, 0])
