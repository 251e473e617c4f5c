"""Euler kinematics: T, dT/dt, T^-1, T_A and velocity/acceleration maps against finite differences."""

from __future__ import annotations

import numpy as np
import pytest

from coop_admittance import euler
from coop_estimator.errors import ConfigurationError, NumericalError, ShapeError
from coop_estimator.spatial import rpy_to_matrix

RNG_SEED = 7
H = 1e-6  # central-difference step [s]; truncation ~H^2, round-off ~1e-16/H -> ~1e-10


def _vee(S: np.ndarray) -> np.ndarray:
    return np.array([S[2, 1], S[0, 2], S[1, 0]])


def _random_angles(rng: np.random.Generator, n: int) -> np.ndarray:
    phi = rng.uniform(-np.pi, np.pi, (n, 3))
    phi[:, 1] = rng.uniform(-1.3, 1.3, n)  # away from pitch = +-pi/2
    return phi


def _quadratic(phi0: np.ndarray, phid: np.ndarray, phidd: np.ndarray, t: float) -> np.ndarray:
    return phi0 + phid * t + 0.5 * phidd * t * t


def test_T_maps_euler_rates_to_world_angular_velocity() -> None:
    rng = np.random.default_rng(RNG_SEED)
    for phi in _random_angles(rng, 50):
        phid = rng.normal(0.0, 1.0, 3)
        Rp = rpy_to_matrix(phi + H * phid)
        Rm = rpy_to_matrix(phi - H * phid)
        Rdot = (Rp - Rm) / (2 * H)
        omega_fd = _vee(Rdot @ rpy_to_matrix(phi).T)
        np.testing.assert_allclose(euler.T(phi) @ phid, omega_fd, atol=1e-8)


def test_T_closed_form_at_zero_and_pure_yaw() -> None:
    np.testing.assert_allclose(euler.T(np.zeros(3)), np.eye(3), atol=0)
    # pure yaw rate is always about world z, whatever the angles
    rng = np.random.default_rng(RNG_SEED)
    for phi in _random_angles(rng, 10):
        np.testing.assert_allclose(euler.T(phi)[:, 2], [0.0, 0.0, 1.0], atol=0)
        assert np.isclose(np.linalg.det(euler.T(phi)), np.cos(phi[1]), atol=1e-14)


def test_T_dot_against_finite_differences() -> None:
    rng = np.random.default_rng(RNG_SEED + 1)
    for phi in _random_angles(rng, 50):
        phid = rng.normal(0.0, 1.0, 3)
        fd = (euler.T(phi + H * phid) - euler.T(phi - H * phid)) / (2 * H)
        np.testing.assert_allclose(euler.T_dot(phi, phid), fd, atol=1e-8)


def test_T_inv_is_the_inverse_and_raises_at_the_singularity() -> None:
    rng = np.random.default_rng(RNG_SEED + 2)
    for phi in _random_angles(rng, 50):
        np.testing.assert_allclose(euler.T_inv(phi) @ euler.T(phi), np.eye(3), atol=1e-12)
    for pitch in (np.pi / 2, -np.pi / 2, np.pi / 2 + 1e-8):
        with pytest.raises(NumericalError, match="pitch"):
            euler.T_inv([0.3, pitch, -0.2])
    with pytest.raises(NumericalError):
        euler.twist_to_generalized([0.0, np.pi / 2, 0.0], np.ones(6))
    euler.T_inv([0.0, np.pi / 2 - 1e-3, 0.0])  # 1e-3 rad away is still invertible


def test_T_A_blocks() -> None:
    phi = np.array([0.4, -0.7, 2.0])
    TA = euler.T_A(phi)
    np.testing.assert_allclose(TA[:3, :3], np.eye(3), atol=0)
    np.testing.assert_allclose(TA[3:, 3:], euler.T(phi), atol=0)
    np.testing.assert_allclose(TA[:3, 3:], 0.0, atol=0)
    np.testing.assert_allclose(TA[3:, :3], 0.0, atol=0)


def test_twist_and_generalized_velocity_round_trip() -> None:
    rng = np.random.default_rng(RNG_SEED + 3)
    for phi in _random_angles(rng, 20):
        xd = rng.normal(0.0, 1.0, 6)
        tw = euler.generalized_to_twist(phi, xd)
        np.testing.assert_allclose(tw, euler.T_A(phi) @ xd, atol=1e-14)
        np.testing.assert_allclose(euler.twist_to_generalized(phi, tw), xd, atol=1e-12)


def test_accelerations_against_finite_differences_of_the_twist() -> None:
    rng = np.random.default_rng(RNG_SEED + 4)
    for phi0 in _random_angles(rng, 30):
        p0, pd, pdd = rng.normal(size=(3, 3))
        phid, phidd = rng.normal(size=(2, 3))

        def twist(t: float) -> np.ndarray:
            phi = _quadratic(phi0, phid, phidd, t)
            xd = np.concatenate([pd + pdd * t, phid + phidd * t])
            return euler.generalized_to_twist(phi, xd)

        fd = (twist(H) - twist(-H)) / (2 * H)
        xd0 = np.concatenate([pd, phid])
        xdd0 = np.concatenate([pdd, phidd])
        acc = euler.generalized_to_twist_acc(phi0, xd0, xdd0)
        np.testing.assert_allclose(acc, fd, atol=1e-8)
        np.testing.assert_allclose(euler.twist_acc_to_generalized_acc(phi0, xd0, acc), xdd0, atol=1e-10)


def test_pose_difference_wraps_angles_only() -> None:
    a = np.array([1.0, 2.0, 3.0, 3.1, 0.0, -3.1])
    b = np.array([0.5, 2.0, -1.0, -3.1, 0.2, 3.1])
    d = euler.pose_difference(a, b)
    np.testing.assert_allclose(d, [0.5, 0.0, 4.0, 6.2 - 2 * np.pi, -0.2, -6.2 + 2 * np.pi], atol=1e-12)


def test_bad_inputs_raise_project_errors() -> None:
    with pytest.raises(ShapeError, match="phi"):
        euler.T(np.zeros(4))
    with pytest.raises(ShapeError, match="phi"):
        euler.T(np.zeros((3, 1)))
    with pytest.raises(ConfigurationError, match="finite"):
        euler.T([0.0, np.nan, 0.0])
    with pytest.raises(ConfigurationError, match="phi_dot"):
        euler.T_dot(np.zeros(3), "abc")
    with pytest.raises(ShapeError, match="x_dot"):
        euler.generalized_to_twist(np.zeros(3), np.zeros(5))


def test_rotation_is_rpy_to_matrix() -> None:
    """euler.rotation (floats) = spatial.rpy_to_matrix up to the trigonometric functions' last bit."""
    rng = np.random.default_rng(31)
    for _ in range(200):
        phi = rng.uniform(-4.0, 4.0, 3)
        np.testing.assert_allclose(euler.rotation(phi), rpy_to_matrix(phi), rtol=0, atol=4e-16)
    with pytest.raises(ShapeError, match="phi"):
        euler.rotation(np.zeros(4))
    with pytest.raises(ConfigurationError, match="finite"):
        euler.rotation([0.0, np.nan, 0.0])
