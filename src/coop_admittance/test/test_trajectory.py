"""Trajectories: endpoint values, finite-difference derivatives, continuity, vectorisation."""

from __future__ import annotations

import numpy as np
import pytest

from coop_admittance.trajectory import ArcTrajectory, ConstantPose, seed000_circle, seed001_arc, time_law
from coop_estimator.errors import ConfigurationError
from coop_estimator.spatial import rot_z

START = np.array([0.6, 0.1, 0.4, np.pi, 0.0, 0.3])
H = 1e-5  # [s] central differences


@pytest.mark.parametrize("profile", ["septic", "quintic"])
def test_time_law_boundary_conditions_and_derivatives(profile: str) -> None:
    s, ds, dds = time_law(np.array([0.0, 1.0]), profile)
    np.testing.assert_allclose(s, [0.0, 1.0], atol=1e-14)
    np.testing.assert_allclose(ds, 0.0, atol=1e-12)
    np.testing.assert_allclose(dds, 0.0, atol=1e-11)
    tau = np.linspace(0.05, 0.95, 19)
    sp, dsp, _ = time_law(tau + H, profile)
    sm, dsm, _ = time_law(tau - H, profile)
    _, ds0, dds0 = time_law(tau, profile)
    np.testing.assert_allclose((sp - sm) / (2 * H), ds0, atol=1e-7)
    np.testing.assert_allclose((dsp - dsm) / (2 * H), dds0, atol=1e-6)
    assert np.all(np.diff(time_law(np.linspace(0, 1, 101), profile)[0]) >= 0)  # monotone
    peak = {"septic": 35 / 16, "quintic": 15 / 8}[profile]
    assert time_law(np.array([0.5]), profile)[1][0] == pytest.approx(peak, rel=1e-12)


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_seed001_arc_endpoints(sign: float) -> None:
    u = np.array([0.0, 1.0, 0.0])
    traj = seed001_arc(START, u, sweep_sign=sign)
    assert traj.total_duration == 20.0
    c = START[:3] + 0.3 * u
    for t in (0.0, 1.0, 2.0):  # initial hold
        m = traj(t)
        np.testing.assert_allclose(m.x, START, atol=1e-14)
        np.testing.assert_allclose(m.x_dot, 0.0, atol=0)
        np.testing.assert_allclose(m.x_ddot, 0.0, atol=0)
    end = START.copy()
    end[:3] = c + rot_z(sign * np.pi / 8) @ (START[:3] - c)
    end[5] += sign * np.pi / 8
    for t in (17.0, 18.5, 20.0, 25.0):  # final hold (and after the end)
        m = traj(t)
        np.testing.assert_allclose(m.x, end, atol=1e-14)
        np.testing.assert_allclose(m.x_dot, 0.0, atol=1e-15)
        np.testing.assert_allclose(m.x_ddot, 0.0, atol=1e-15)
    mid = traj(np.linspace(2.0, 17.0, 301))
    np.testing.assert_allclose(np.linalg.norm(mid.x[:, :3] - c, axis=1), 0.3, atol=1e-14)  # on the circle
    np.testing.assert_allclose(mid.x[:, 2], START[2], atol=1e-15)                            # horizontal
    np.testing.assert_allclose(mid.x[:, 3:5], np.tile(START[3:5], (301, 1)), atol=0)                          # only yaw turns


@pytest.mark.parametrize("make", [
    lambda: seed001_arc(START, [1.0, -1.0, 0.0]),
    lambda: seed000_circle(START, [0.0, 0.0, -1.0], axis=[0.0, 1.0, 0.0], profile="quintic"),
    lambda: ArcTrajectory(START, [0, 0, 1], radius=0.2, sweep=-2.0, rotation=1.0, t_hold_start=0.5,
                          duration=3.0, t_hold_end=0.5, axis=[1, 1, 0]),
])
def test_derivatives_against_finite_differences(make) -> None:
    traj = make()
    t = np.linspace(0.0, traj.total_duration, 97)
    m, mp, mm = traj(t), traj(t + H), traj(t - H)
    scale = 1.0 / traj.duration
    np.testing.assert_allclose((mp.x - mm.x) / (2 * H), m.x_dot, atol=1e-8 + 1e-6 * scale)
    np.testing.assert_allclose((mp.x_dot - mm.x_dot) / (2 * H), m.x_ddot, atol=1e-8 + 1e-6 * scale)


def test_continuity_of_pose_velocity_and_acceleration() -> None:
    traj = seed001_arc(START, [0.0, 1.0, 0.0], profile="quintic")  # continuous acceleration, jerk steps
    dt = 1e-3
    m = traj(np.arange(0.0, 20.0 + dt, dt))
    # Lipschitz consistency: no step changes x (x_dot) by more than dt * max|x_dot| (max|x_ddot|)
    for arr, deriv in ((m.x, m.x_dot), (m.x_dot, m.x_ddot)):
        assert np.all(np.abs(np.diff(arr, axis=0)) <= dt * np.abs(deriv).max(axis=0) * (1 + 1e-3) + 1e-15)
    for t_switch in (2.0, 17.0):  # the acceleration does not jump where motion starts and stops
        before, after = traj(t_switch - 1e-9), traj(t_switch + 1e-9)
        np.testing.assert_allclose(after.x_ddot, before.x_ddot, atol=1e-9)


def test_seed000_circle_is_closed_and_in_its_plane() -> None:
    traj = seed000_circle(START, [1.0, 0.0, 0.0])
    assert traj.total_duration == 50.0
    np.testing.assert_allclose(traj(50.0).x, START, atol=1e-14)
    half = traj(25.0).x
    np.testing.assert_allclose(half[:3], START[:3] + [0.5, 0.0, 0.0], atol=1e-14)  # diametrically opposite
    m = traj(np.linspace(0, 50, 501))
    np.testing.assert_allclose(m.x[:, 2], START[2], atol=1e-15)
    np.testing.assert_allclose(m.x[:, 3:], np.tile(START[3:], (501, 1)), atol=0)
    speed = np.linalg.norm(m.x_dot[:, :3], axis=1)
    assert speed.max() == pytest.approx(2 * np.pi * 0.25 / 50 * 35 / 16, rel=1e-4)


def test_scalar_and_vector_calls_agree_and_constant_pose() -> None:
    traj = seed001_arc(START, [0.0, -1.0, 0.0])
    ts = np.array([0.3, 5.0, 9.9, 16.2])
    vec = traj(ts)
    for k, t in enumerate(ts):
        for a, b in zip(traj(float(t)), vec):
            np.testing.assert_allclose(a, b[k], atol=0)
    c = ConstantPose(START)
    np.testing.assert_array_equal(c(3.0).x, START)
    assert c(ts).x.shape == (4, 6) and not c(ts).x_dot.any()


def test_bad_parameters() -> None:
    with pytest.raises(ConfigurationError, match="centre_direction"):
        ArcTrajectory(START, [0.0, 0.5, 0.5], radius=0.3, sweep=1.0)  # not perpendicular to z
    with pytest.raises(ConfigurationError, match="radius"):
        ArcTrajectory(START, [1.0, 0.0, 0.0], radius=0.0, sweep=1.0)
    with pytest.raises(ConfigurationError, match="profile"):
        ArcTrajectory(START, [1.0, 0.0, 0.0], radius=0.3, sweep=1.0, profile="cubic")
    with pytest.raises(ConfigurationError, match="t_hold_start"):
        ArcTrajectory(START, [1.0, 0.0, 0.0], radius=0.3, sweep=1.0, t_hold_start=-1.0)
    with pytest.raises(ConfigurationError, match="sweep_sign"):
        seed001_arc(START, [1.0, 0.0, 0.0], sweep_sign=2.0)
    with pytest.raises(ConfigurationError, match="^t "):
        seed001_arc(START, [1.0, 0.0, 0.0])(np.nan)
