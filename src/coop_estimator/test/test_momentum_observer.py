"""Momentum observer on a Pinocchio-only Panda simulation (aba, 1 kHz, semi-implicit Euler).

The simulated arm is held by a PD + gravity controller; a known wrench F(t) acts ON the end
effector (tau_ext = J^T F, J the LOCAL_WORLD_ALIGNED Jacobian of the end-effector point). The
controller's torque computed at t_k is held over [t_k, t_k + dt): the observer is configured with
torque_weight = 0 (zero-order hold) unless a test says otherwise.
"""

from __future__ import annotations

from typing import Callable

import numpy as np
import pinocchio as pin
import pytest

from coop_estimator.errors import ConfigurationError, ShapeError
from coop_estimator.momentum_observer import MomentumObserver, MomentumObserverConfig
from coop_estimator.robot_model import RobotModel
from coop_estimator.spatial import rot_z

DT = 1e-3
K_O = 50.0  # 1/s: lag 20 ms
Q_HOME = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8])
KP = np.array([300.0, 300.0, 300.0, 300.0, 50.0, 50.0, 10.0])  # N m / rad
KD = np.array([30.0, 30.0, 30.0, 30.0, 2.0, 2.0, 0.5])  # N m s / rad
F0 = np.array([5.0, -3.0, -10.0, 0.5, 0.3, -0.2])  # N, N m, on the end effector


@pytest.fixture(scope="module")
def panda() -> RobotModel:
    return RobotModel.from_name("panda")


def simulate(robot: RobotModel, F: Callable[[float], np.ndarray], duration: float, *, dt: float = DT,
             q_des: Callable[[float], np.ndarray] = lambda t: Q_HOME, torque_weight: float = 0.0,
             damping: float = 0.005, R_world_base: np.ndarray = np.eye(3)) -> dict[str, np.ndarray]:
    """Run the closed loop; return time, true F, estimated F_base, h_world and tau_ext histories."""
    model = robot.pinocchio_model
    data = model.createData()
    sim = RobotModel(model, robot.ee_frame, robot.limits)  # its own Data, same model
    obs = MomentumObserver(robot, MomentumObserverConfig(K_O, dt, damping, torque_weight), R_world_base)
    q, qd = Q_HOME.copy(), np.zeros(7)
    steps = int(round(duration / dt))
    out = {key: np.empty((steps, 6)) for key in ("F_true", "F_est", "h_world")}
    out["tau_err"] = np.empty((steps, 7))
    out["t"] = dt * np.arange(steps)
    for k, t in enumerate(out["t"]):
        terms = sim.update(q, qd)
        tau = KP * (q_des(t) - q) - KD * qd + terms.g  # PD + gravity, held for one step
        est = obs.update(q, qd, tau, t)
        F_k = F(t)
        out["F_true"][k], out["F_est"][k], out["h_world"][k] = F_k, est.F_base, est.h_world
        tau_ext = terms.J.T @ F_k
        out["tau_err"][k] = tau_ext - est.tau_ext
        qdd = pin.aba(model, data, q, qd, tau + tau_ext)
        qd = qd + dt * qdd  # semi-implicit Euler
        q = q + dt * qd
    return out


@pytest.mark.parametrize("torque_weight", [0.0, 0.5])
def test_constant_wrench_is_recovered_within_one_percent(panda: RobotModel, torque_weight: float) -> None:
    res = simulate(panda, lambda t: F0, 2.0, torque_weight=torque_weight)  # 100 time constants
    err = res["F_est"][-1] - F0
    assert np.linalg.norm(err) <= 0.01 * np.linalg.norm(F0)
    np.testing.assert_allclose(res["F_est"][-1], F0, atol=0.01 * np.abs(F0).max())
    # the returned h is the wrench applied ON the object: -F, world = base here
    np.testing.assert_allclose(res["h_world"][-1], -res["F_est"][-1], atol=0)


def test_world_rotation_and_sign(panda: RobotModel) -> None:
    R = rot_z(np.pi / 2)
    res = simulate(panda, lambda t: F0, 1.0, R_world_base=R)
    F = res["F_est"][-1]
    np.testing.assert_allclose(res["h_world"][-1], -np.concatenate([R @ F[:3], R @ F[3:]]), atol=1e-12)


def test_time_varying_wrench_is_tracked_with_lag_one_over_k(panda: RobotModel) -> None:
    """F(t) = F0 (0.5 + sin(2 pi 0.5 t)): the estimate is the signal delayed by ~1/K_O = 20 ms.

    A first-order lag K/(s + K) at omega/K = pi/50 delays by atan(omega/K)/omega = 19.9 ms and
    scales by 1/sqrt(1 + (omega/K)^2) = 0.998: against the 20 ms-delayed signal the error is
    below 1 % of |F0| (measured 0.2-0.7 %); without the delay it is ~6 %.
    """
    omega = np.pi
    res = simulate(panda, lambda t: F0 * (0.5 + np.sin(omega * t)), 3.0)
    start = 500  # skip the observer's and the arm's start-up transients
    delays = np.arange(0, 41)  # ms
    errors = [np.abs(res["F_est"][start:] - res["F_true"][start - d: len(res["t"]) - d]).max(axis=0)
              for d in delays]
    rel = np.array([e / np.abs(F0) for e in errors])  # (delays, 6)
    best = delays[np.argmin(rel.max(axis=1))]
    assert 17 <= best <= 23, best
    assert rel[20].max() < 0.01, rel[20]
    assert rel[0].max() > 0.04  # the lag is real


def test_free_motion_residual_is_first_order_in_dt(panda: RobotModel) -> None:
    """No external wrench, all joints swinging 0.3 rad at 0.5 Hz: the residual is discretisation
    error of the O(dt) simulation, so halving dt halves it (measured 0.065 N / 0.013 N m at 1 kHz,
    ratio 2.0). With C instead of C^T in beta the residual is ~19 N (measured), far above these
    bounds."""
    swing = lambda t: Q_HOME + 0.3 * np.sin(np.pi * t)  # noqa: E731
    peak = []
    for dt in (1e-3, 5e-4):
        res = simulate(panda, lambda t: np.zeros(6), 3.0, dt=dt, q_des=swing)
        peak.append(np.abs(res["F_est"][int(0.5 / dt):]).max(axis=0))
    assert peak[0][:3].max() < 0.1 and peak[0][3:].max() < 0.02  # N, N m at 1 kHz
    ratio = peak[0].max() / peak[1].max()
    assert 1.8 < ratio < 2.2, ratio


def test_recursion_equals_de_lucas_integral_form(panda: RobotModel) -> None:
    """Random (not even physical) states and torques, variable dt: the recursive residual equals
    r_k = K_O [p_k - p_0 - sum_m dt_m (beta_bar_m + r_{m-1})] to round-off."""
    rng = np.random.default_rng(4)
    obs = MomentumObserver(panda, MomentumObserverConfig(np.linspace(20, 80, 7), 2e-3, 0.0, 0.5))
    K = np.linspace(20, 80, 7)
    t, p0, integral, r_prev, prev = 0.0, None, np.zeros(7), np.zeros(7), None
    for k in range(60):
        q = Q_HOME + rng.normal(0, 0.2, 7)
        qd = rng.normal(0, 0.5, 7)
        tau = rng.normal(0, 5.0, 7)
        t += rng.uniform(0.5e-3, 2e-3)
        r = obs.update(q, qd, tau, t).tau_ext
        terms = panda.terms
        p, b = terms.M @ qd, terms.C.T @ qd - terms.g
        if prev is None:
            p0 = p
        else:
            t_prev, b_prev, tau_prev = prev
            integral += (t - t_prev) * (0.5 * (b + b_prev) + 0.5 * (tau + tau_prev) + r_prev)
        expected = K * (p - p0 - integral)
        np.testing.assert_allclose(r, expected, atol=1e-9 * max(1.0, np.abs(expected).max()))
        r_prev, prev = expected, (t, b, tau)


def test_dls_inverse_recovers_wrench_exactly_without_damping(panda: RobotModel) -> None:
    obs = MomentumObserver(panda, MomentumObserverConfig(K_O, DT, damping=0.0))
    J = panda.update(Q_HOME, np.zeros(7)).J
    np.testing.assert_allclose(obs.ee_wrench(J, J.T @ F0), F0, atol=1e-10)
    damped = MomentumObserver(panda, MomentumObserverConfig(K_O, DT, damping=0.05)).ee_wrench(J, J.T @ F0)
    assert np.abs(damped - F0).max() > 1e-3  # damping biases, as documented


def test_late_cycle_saturates_and_validation(panda: RobotModel) -> None:
    obs = MomentumObserver(panda, MomentumObserverConfig(K_O, DT))
    obs.update(Q_HOME, np.zeros(7), np.zeros(7), 0.0)
    assert not obs.update(Q_HOME, np.zeros(7), np.zeros(7), 0.001).saturated
    assert obs.update(Q_HOME, np.zeros(7), np.zeros(7), 0.1).saturated  # K_O dt = 4.95
    assert obs.saturated_steps == 1
    with pytest.raises(ConfigurationError, match="stamp_s"):
        obs.update(Q_HOME, np.zeros(7), np.zeros(7), 0.1)
    with pytest.raises(ConfigurationError, match="stamp_s"):
        obs.update(Q_HOME, np.zeros(7), np.zeros(7), float("nan"))
    with pytest.raises(ShapeError, match="tau_J"):
        obs.update(Q_HOME, np.zeros(7), np.zeros(6), 0.2)
    with pytest.raises(ConfigurationError, match=r"K_O \* dt_nominal < 1.*K_O < 1000"):
        MomentumObserverConfig(1000.0, DT)
    with pytest.raises(ConfigurationError, match="gain"):
        MomentumObserverConfig(-1.0, DT)
    with pytest.raises(ConfigurationError, match="damping"):
        MomentumObserverConfig(K_O, DT, damping=-0.1)
    with pytest.raises(ConfigurationError, match="torque_weight"):
        MomentumObserverConfig(K_O, DT, torque_weight=1.5)
    with pytest.raises(ConfigurationError, match="config.gain"):
        MomentumObserver(panda, MomentumObserverConfig(np.full(6, K_O), DT))
    with pytest.raises(ConfigurationError, match="R_world_base"):
        MomentumObserver(panda, MomentumObserverConfig(K_O, DT), R_world_base=2 * np.eye(3))
    est = obs.update(Q_HOME, np.zeros(7), np.zeros(7), 0.2)
    with pytest.raises(ValueError):
        est.h_world[0] = 1.0


def test_recursion_equals_the_reference_formula_bit_for_bit(panda: RobotModel) -> None:
    """update_from_terms against the discrete scheme of the module docstring written out with numpy
    (random states, torques and steps, including late steps with K_O dt > 1)."""
    rng = np.random.default_rng(17)
    cfg = MomentumObserverConfig(gain=np.array([40.0, 45.0, 50.0, 55.0, 60.0, 65.0, 70.0]), dt_nominal=DT,
                                 damping=0.01, torque_weight=0.3)
    R = rot_z(0.7)
    obs = MomentumObserver(panda, cfg, R)
    lam2_I = 0.01 ** 2 * np.eye(6)
    t, prev, r = 0.0, None, np.zeros(7)
    for k in range(200):
        t += DT * (30.0 if k % 50 == 49 else rng.uniform(0.5, 1.5))
        terms = panda.update(Q_HOME + rng.normal(0.0, 0.3, 7), rng.normal(0.0, 1.0, 7))
        tau = terms.g + rng.normal(0.0, 3.0, 7)
        est = obs.update_from_terms(terms, tau, t)
        p = terms.M @ terms.qd
        b = terms.C.T @ terms.qd - terms.g
        if prev is not None:
            p0, b0, tau0, t0 = prev
            dt = t - t0
            beta_bar = 0.5 * (b + b0) + 0.3 * tau + (1.0 - 0.3) * tau0
            raw = (p - p0) / dt - beta_bar
            alpha = np.minimum(cfg.gain * dt, 1.0)
            r = r + alpha * (raw - r)
            assert est.saturated == bool(np.any(cfg.gain * dt > 1.0))
        prev = (p, b, tau, t)
        F = np.linalg.solve(terms.J @ terms.J.T + lam2_I, terms.J @ r)
        np.testing.assert_array_equal(est.tau_ext, r)
        np.testing.assert_array_equal(est.F_base, F)
        np.testing.assert_array_equal(est.h_world, np.concatenate([-(R @ F[:3]), -(R @ F[3:])]))
        assert not (est.tau_ext.flags.writeable or est.F_base.flags.writeable or est.h_world.flags.writeable)
    assert obs.saturated_steps == 4
