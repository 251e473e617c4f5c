"""Rigid-object model in Euler coordinates: closed-form inertias, Lagrangian and Newton-Euler checks."""

from __future__ import annotations

import numpy as np
import pytest

from coop_admittance.euler import T, T_A, generalized_to_twist_acc
from coop_admittance.object_model import GRAVITY, ObjectModel
from coop_estimator.errors import ConfigurationError
from coop_estimator.spatial import rpy_to_matrix

H = 1e-6  # finite-difference step [rad]


def _states(seed: int, n: int) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        x = np.concatenate([rng.normal(0, 1, 3), rng.uniform(-np.pi, np.pi, 3)])
        x[4] = rng.uniform(-1.2, 1.2)
        out.append((x, rng.normal(0, 1, 6), rng.normal(0, 1, 6)))
    return out


def _objects() -> list[ObjectModel]:
    rng = np.random.default_rng(1)
    Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    general = ObjectModel(2.0, Q @ np.diag([0.3, 0.5, 0.7]) @ Q.T)  # non-diagonal body inertia
    return [ObjectModel.box((0.90, 0.45, 0.006), 0.8), general]


def test_box_closed_form_board() -> None:
    board = ObjectModel.box((0.90, 0.45, 0.006), 0.8)
    m = 0.8
    np.testing.assert_allclose(np.diag(board.inertia_body),
                               [m / 12 * (0.45**2 + 0.006**2), m / 12 * (0.9**2 + 0.006**2),
                                m / 12 * (0.9**2 + 0.45**2)], rtol=1e-14)
    np.testing.assert_allclose(board.gravity_vector(), [0, 0, 0.8 * GRAVITY, 0, 0, 0], atol=0)


def test_cylinder_solid_and_pipe() -> None:
    cyl = ObjectModel.cylinder(0.05, 0.2, density=1000.0)  # seed 000 section 5.1
    m = 1000.0 * np.pi * 0.05**2 * 0.2
    assert np.isclose(cyl.mass, m, rtol=1e-14)
    np.testing.assert_allclose(np.diag(cyl.inertia_body),
                               [m * (3 * 0.05**2 + 0.04) / 12] * 2 + [m * 0.05**2 / 2], rtol=1e-14)
    pipe = ObjectModel.cylinder(0.051, 0.12, inner_radius=0.048, density=1000.0, axis="x")
    m = 1000.0 * np.pi * (0.051**2 - 0.048**2) * 0.12
    r2 = 0.051**2 + 0.048**2
    np.testing.assert_allclose(np.diag(pipe.inertia_body), [m * r2 / 2] + [m * (3 * r2 + 0.12**2) / 12] * 2,
                               rtol=1e-13)
    thin = ObjectModel.cylinder(0.1, 1.0, mass=2.0, inner_radius=0.0999999)
    assert np.isclose(thin.inertia_body[2, 2], 2.0 * 0.1**2, rtol=1e-5)  # thin ring: m r^2


@pytest.mark.parametrize("obj_index", [0, 1])
def test_coriolis_equals_the_lagrangian_terms(obj_index: int) -> None:
    """C x_dot = M_dot x_dot - 1/2 d/dx (x_dot^T M(x) x_dot) (Euler-Lagrange), by finite differences."""
    obj = _objects()[obj_index]
    for x, xd, _ in _states(2, 20):
        phi, phid = x[3:], xd[3:]
        Mdot = (obj.inertia_matrix(phi + H * phid) - obj.inertia_matrix(phi - H * phid)) / (2 * H)
        grad = np.zeros(6)
        for i in range(3):
            e = np.zeros(3)
            e[i] = H
            grad[3 + i] = (xd @ obj.inertia_matrix(phi + e) @ xd - xd @ obj.inertia_matrix(phi - e) @ xd) / (2 * H)
        expected = Mdot @ xd - 0.5 * grad
        scale = max(1.0, np.abs(expected).max())
        np.testing.assert_allclose(obj.terms(phi, phid).c, expected, atol=1e-7 * scale)
        np.testing.assert_allclose(obj.coriolis_matrix(phi, phid) @ xd, expected, atol=1e-7 * scale)
        S = Mdot - 2 * obj.coriolis_matrix(phi, phid)
        np.testing.assert_allclose(S, -S.T, atol=1e-7 * scale)


@pytest.mark.parametrize("obj_index", [0, 1])
def test_eq3_is_newton_euler_projected_by_T_A(obj_index: int) -> None:
    obj = _objects()[obj_index]
    for x, xd, xdd in _states(3, 20):
        phi = x[3:]
        acc = generalized_to_twist_acc(phi, xd, xdd)  # [p_ddot; omega_dot]
        omega = T(phi) @ xd[3:]
        R = rpy_to_matrix(phi)
        I_w = R @ obj.inertia_body @ R.T
        h = np.concatenate([obj.mass * (acc[:3] + [0, 0, GRAVITY]), I_w @ acc[3:] + np.cross(omega, I_w @ omega)])
        np.testing.assert_allclose(obj.inverse_dynamics(x, xd, xdd), T_A(phi).T @ h, atol=1e-11)


def test_kinetic_energy_and_positive_definiteness() -> None:
    obj = _objects()[1]
    for x, xd, _ in _states(4, 10):
        M = obj.inertia_matrix(x[3:])
        omega = T(x[3:]) @ xd[3:]
        R = rpy_to_matrix(x[3:])
        ke = 0.5 * obj.mass * xd[:3] @ xd[:3] + 0.5 * omega @ R @ obj.inertia_body @ R.T @ omega
        assert np.isclose(0.5 * xd @ M @ xd, ke, rtol=1e-12)
        np.testing.assert_allclose(M, M.T, atol=1e-15)
        assert np.linalg.eigvalsh(M).min() > 0


def test_bad_parameters() -> None:
    with pytest.raises(ConfigurationError, match="mass"):
        ObjectModel(-1.0, np.eye(3))
    with pytest.raises(ConfigurationError, match="inertia_body"):
        ObjectModel(1.0, np.diag([1.0, 1.0, 3.0]))  # violates I1 + I2 >= I3
    with pytest.raises(ConfigurationError, match="inertia_body"):
        ObjectModel(1.0, np.diag([1.0, -1.0, 1.0]))
    with pytest.raises(ConfigurationError, match="size"):
        ObjectModel.box((0.9, 0.0, 0.1), 1.0)
    with pytest.raises(ConfigurationError, match="mass/density"):
        ObjectModel.cylinder(0.05, 0.2)
    with pytest.raises(ConfigurationError, match="inner_radius"):
        ObjectModel.cylinder(0.05, 0.2, mass=1.0, inner_radius=0.05)
    with pytest.raises(ConfigurationError, match="axis"):
        ObjectModel.cylinder(0.05, 0.2, mass=1.0, axis="w")
