"""External (eq 18-19) and internal (eq 20) admittance filters.

The external filter is tested in closed loop with the object model under the paper's perfect
tracking assumption: the robots' wrench at step k is the object's eq 3 evaluated on the reference
of step k-1 (a one-sample measurement delay) plus a prescribed environment wrench.
"""

from __future__ import annotations

import re

import numpy as np
import pytest

from coop_admittance.admittance import (ExternalAdmittance, ExternalAdmittanceConfig, InternalAdmittance,
                                        InternalAdmittanceConfig, SEED001_A, SEED001_D_O, SEED001_K_O)
from coop_admittance.euler import T, T_A, T_inv, Motion
from coop_admittance.object_model import ObjectModel
from coop_estimator.errors import ConfigurationError, ShapeError

BOARD = ObjectModel.box((0.90, 0.45, 0.006), 0.8)  # seed 001 section VI
X0 = np.array([0.5, 0.0, 0.3, 0.0, 0.0, 0.0])
Z6 = np.zeros(6)


def _plant_wrench(obj: ObjectModel, prev: Motion, gamma_env: np.ndarray) -> np.ndarray:
    """h_o (world, about the CoM) that makes the object follow ``prev`` against gamma_env (eq 3)."""
    gamma = obj.inverse_dynamics(*prev) + gamma_env
    h = gamma.copy()
    h[3:] = T_inv(prev.x[3:]).T @ gamma[3:]  # h = T_A^-T gamma
    return h


def _closed_loop(filt: ExternalAdmittance, desired, gamma_env, dts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Run the loop; return times (n,) and errors e = x_d - x_r (n, 6)."""
    t = 0.0
    x_d, xd_d, xdd_d = desired(dts[0])
    filt.reset(x_d, xd_d, xdd_d)  # the reference the first measured wrench responds to
    prev = Motion(x_d, xd_d, xdd_d)
    times, errs = np.empty(len(dts)), np.empty((len(dts), 6))
    for k, dt in enumerate(dts):
        t += dt
        x_d, xd_d, xdd_d = desired(t)
        h_o = _plant_wrench(filt.object, prev, gamma_env(t))
        prev = filt.step(x_d, xd_d, xdd_d, h_o, dt)
        times[k], errs[k] = t, x_d - prev.x
    return times, errs


def _still(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    return X0.copy(), Z6.copy(), Z6.copy()


def _wavy(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    a = np.array([0.1, 0.05, 0.03, 0.2, 0.1, 0.3])
    w = np.array([0.5, 0.7, 0.3, 0.4, 0.6, 0.2])
    return X0 + a * np.sin(w * t), a * w * np.cos(w * t), -a * w**2 * np.sin(w * t)


def _step_response(m: float, d: float, k: float, F: float, t: np.ndarray) -> np.ndarray:
    """e(t) of m e'' + d e' + k e = F, e(0) = e'(0) = 0 (closed form)."""
    wn, zeta = np.sqrt(k / m), d / (2.0 * np.sqrt(m * k))
    if zeta < 1.0:
        wd = wn * np.sqrt(1.0 - zeta**2)
        return F / k * (1.0 - np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta / np.sqrt(1 - zeta**2) * np.sin(wd * t)))
    s1, s2 = -zeta * wn + wn * np.sqrt(zeta**2 - 1), -zeta * wn - wn * np.sqrt(zeta**2 - 1)
    return F / k * (1.0 + (s2 * np.exp(s1 * t) - s1 * np.exp(s2 * t)) / (s1 - s2))


# ------------------------------------------------------------------------------------- configuration
def test_seed001_configs() -> None:
    ext, inn = ExternalAdmittanceConfig.seed001(), InternalAdmittanceConfig.seed001()
    np.testing.assert_array_equal(ext.A, [10, 10, 15, 10, 10, 10])
    np.testing.assert_array_equal(inn.M, [15, 15, 15, 5, 5, 5])
    assert not ext.rigid.any() and not inn.rigid.any()
    with pytest.raises(ValueError):
        ext.A[0] = 1.0  # read-only


@pytest.mark.parametrize("kwargs, field, expected", [
    (dict(A=[10, 10, 0.5, 10, 10, 10]), "A", ">= 1"),
    (dict(D=[75, -1, 75, 50, 50, 50]), "D", ">= 0"),
    (dict(K=[15, 15, np.nan, 7.5, 7.5, 7.5]), "K", "finite"),
    (dict(D=[0, 75, 75, 50, 50, 50]), "D[0]", "> 0 since K[0]"),
    (dict(deadzone=[1, 1, 1, -0.1, 0, 0]), "deadzone", ">= 0"),
    (dict(enabled=1), "enabled", "a bool"),
])
def test_external_config_refusals(kwargs: dict, field: str, expected: str) -> None:
    base = dict(A=SEED001_A, D=SEED001_D_O, K=SEED001_K_O)
    base.update(kwargs)
    with pytest.raises(ConfigurationError, match="^" + re.escape(field) + ".*" + re.escape(expected)):
        ExternalAdmittanceConfig(**base)


def test_wrong_shapes_raise_shape_errors() -> None:
    with pytest.raises(ShapeError, match="A"):
        ExternalAdmittanceConfig(A=[10, 10, 10], D=SEED001_D_O, K=SEED001_K_O)
    with pytest.raises(ConfigurationError, match="D"):
        ExternalAdmittanceConfig(A=SEED001_A, D=np.ones((6, 6)), K=SEED001_K_O)  # not diagonal
    f = ExternalAdmittance(ExternalAdmittanceConfig.seed001(), BOARD)
    with pytest.raises(ShapeError, match="x_d_dot"):
        f.step(X0, np.zeros(5), Z6, Z6, 1e-3)
    with pytest.raises(ShapeError, match="h_int"):
        InternalAdmittance(InternalAdmittanceConfig.seed001()).step(X0, Z6, Z6, np.zeros(7), 1e-3)


@pytest.mark.parametrize("kwargs, field", [
    (dict(M=[15, 15, 0, 5, 5, 5]), "M.2."),           # zero inertia on an admittance axis
    (dict(D=[80, 80, 80, 0, 25, 25]), "D.3."),        # zero damping on an admittance axis
    (dict(M=[15, 15, 15, 5, 5, -5]), "M"),
    (dict(K=[45, 45, 50, 15, 15, np.inf]), "K"),
])
def test_internal_config_refusals(kwargs: dict, field: str) -> None:
    base = dict(M=(15, 15, 15, 5, 5, 5), D=(80, 80, 80, 25, 25, 25), K=(45, 45, 50, 15, 15, 15))
    base.update(kwargs)
    with pytest.raises(ConfigurationError, match=f"^{field}"):
        InternalAdmittanceConfig(**base)


def test_step_refuses_nan_and_bad_dt_without_touching_the_state() -> None:
    f = ExternalAdmittance(ExternalAdmittanceConfig.seed001(), BOARD)
    f.reset(X0)
    f.step(X0, Z6, Z6, BOARD.inverse_dynamics(X0, Z6, Z6), 1e-3)
    before = f.state
    h = np.full(6, 1.0)
    h[4] = np.nan
    with pytest.raises(ConfigurationError, match="^h_o.*finite"):
        f.step(X0, Z6, Z6, h, 1e-3)
    bad_x = X0.copy()
    bad_x[0] = np.inf
    with pytest.raises(ConfigurationError, match="^x_d.*finite"):
        f.step(bad_x, Z6, Z6, Z6, 1e-3)
    for dt in (0.0, -1e-3, np.nan):
        with pytest.raises(ConfigurationError, match="^dt"):
            f.step(X0, Z6, Z6, Z6, dt)
    after = f.state
    np.testing.assert_array_equal(after.x, before.x)
    np.testing.assert_array_equal(after.e, before.e)


# ------------------------------------------------------------------------------------- pass-through
def test_switched_off_filters_pass_the_desired_motion_through() -> None:
    rng = np.random.default_rng(0)
    ext = ExternalAdmittance(ExternalAdmittanceConfig.seed001(enabled=False), BOARD)
    inn = InternalAdmittance(InternalAdmittanceConfig.seed001(enabled=False))
    for k in range(50):
        x, xd, xdd = _wavy(0.01 * k)
        h = rng.normal(0, 50, 6)
        for f in (ext, inn):
            out = f.step(x, xd, xdd, h, 1e-3)
            for got, want in zip(out, (x, xd, xdd)):
                np.testing.assert_array_equal(got, want)


def test_enabling_is_bumpless() -> None:
    f = InternalAdmittance(InternalAdmittanceConfig.seed001(enabled=False))
    h = np.array([5.0, 0, 0, 0, 0, 0])
    for k in range(10):
        f.step(*_wavy(1e-3 * k), h, 1e-3)
    f.set_enabled(True)
    x_d = _wavy(1e-2)
    out = f.step(*x_d, h, 1e-3)
    # one step of a force on a filter at rest at the desired: displacement ~ dt^2 h / M
    assert np.abs(out.x - x_d[0]).max() < 1e-6 * 5.0 / 15.0 * 10


def test_no_contact_reference_equals_desired() -> None:
    f = ExternalAdmittance(ExternalAdmittanceConfig.seed001(), BOARD)
    _, e = _closed_loop(f, _wavy, lambda t: Z6, np.full(3000, 1e-3))
    np.testing.assert_allclose(e, 0.0, atol=1e-12)


# ------------------------------------------------------------------------------------- closed forms
def _external_step_error(cfg: ExternalAdmittanceConfig, axis: int, F: float, dt: float, t_end: float,
                         inertia: float) -> float:
    gamma_env = np.zeros(6)
    gamma_env[axis] = F
    f = ExternalAdmittance(cfg, BOARD)
    t, e = _closed_loop(f, _still, lambda _: gamma_env, np.full(int(round(t_end / dt)), dt))
    ref = _step_response(inertia, cfg.D[axis], cfg.K[axis], F, t)
    return float(np.abs(e[:, axis] - ref).max() / (F / cfg.K[axis]))


@pytest.mark.parametrize("axis, D, F, t_end", [
    (0, None, 3.0, 5.0),      # x, paper gains: A m = 8, D = 75, K = 15, zeta = 3.4 (overdamped)
    (1, 2.0, 2.0, 5.0),       # y, D = 2: zeta = 0.09 (underdamped)
    (5, 0.5, 0.2, 4.0),       # yaw, A Izz = 0.675, D = 0.5, K = 7.5: zeta = 0.11
])
def test_external_step_response_matches_eq19_closed_form(axis: int, D: float | None, F: float, t_end: float) -> None:
    d = np.array(SEED001_D_O, dtype=float)
    if D is not None:
        d[axis] = D
    cfg = ExternalAdmittanceConfig(A=SEED001_A, D=d, K=SEED001_K_O)
    inertia = cfg.A[axis] * (BOARD.mass if axis < 3 else BOARD.inertia_body[axis - 3, axis - 3])
    err_1ms = _external_step_error(cfg, axis, F, 1e-3, t_end, inertia)
    err_half = _external_step_error(cfg, axis, F, 5e-4, t_end, inertia)
    assert err_1ms < 0.01            # within 1 % of the step amplitude F/K at 1 kHz
    assert 1.8 < err_1ms / err_half < 2.2  # first-order convergence of backward Euler


def test_A_equal_identity_is_eq19_with_the_object_inertia() -> None:
    cfg = ExternalAdmittanceConfig(A=np.ones(6), D=SEED001_D_O, K=SEED001_K_O)
    err = _external_step_error(cfg, 2, 4.0, 1e-3, 5.0, BOARD.mass)  # z, m = 0.8, D = 75, K = 25
    assert err < 0.01


@pytest.mark.parametrize("D", [80.0, 10.0])  # zeta = 1.54 and 0.19
def test_internal_step_response_matches_closed_form(D: float) -> None:
    cfg = InternalAdmittanceConfig(M=(15, 15, 15, 5, 5, 5), D=(D, 80, 80, 25, 25, 25), K=(45, 45, 50, 15, 15, 15))
    errors = []
    for dt in (1e-3, 5e-4):
        f = InternalAdmittance(cfg)
        f.reset(X0)
        h = np.array([-6.0, 0, 0, 0, 0, 0])  # on the object; the reference moves along +x
        n = int(round(8.0 / dt))
        x = np.array([f.step(X0, Z6, Z6, h, dt).x[0] for _ in range(n)])
        ref = _step_response(15.0, D, 45.0, 6.0, dt * np.arange(1, n + 1))
        errors.append(np.abs((x - X0[0]) - ref).max() / (6.0 / 45.0))
    assert errors[0] < 0.01
    assert 1.8 < errors[0] / errors[1] < 2.2


def test_constant_environment_wrench_gives_steady_error_K_inverse_gamma() -> None:
    """Eq 19 at rest: K_o e = gamma_env. Tolerance: the slowest mode's residual after 60 s."""
    gamma_env = np.array([2.0, -1.0, 0.5, 0.05, -0.02, 0.1])
    for dt in (1e-3, 5e-3):
        f = ExternalAdmittance(ExternalAdmittanceConfig.seed001(), BOARD)
        _, e = _closed_loop(f, _still, lambda _: gamma_env, np.full(int(60.0 / dt), dt))
        e_ss = gamma_env / np.array(SEED001_K_O)
        slow = np.array(SEED001_K_O) / np.array(SEED001_D_O)  # slow pole ~ K/D [1/s]
        np.testing.assert_allclose(e[-1], e_ss, atol=0, rtol=float(2 * np.exp(-slow.min() * 60.0)))


def test_dead_zone_acts_on_the_estimated_environment_wrench() -> None:
    delta = np.array([3.0, 3.0, 3.0, 0.5, 0.5, 0.5])
    cfg = ExternalAdmittanceConfig(A=SEED001_A, D=SEED001_D_O, K=SEED001_K_O, deadzone=delta)
    inside = np.array([2.9, -2.9, 1.0, 0.4, -0.4, 0.0])
    _, e = _closed_loop(ExternalAdmittance(cfg, BOARD), _wavy, lambda _: inside, np.full(2000, 1e-3))
    np.testing.assert_allclose(e, 0.0, atol=1e-12)  # nothing leaves the band: reference = desired
    outside = np.array([5.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    _, e = _closed_loop(ExternalAdmittance(cfg, BOARD), _still, lambda _: outside, np.full(8000, 5e-3))
    assert np.isclose(e[-1, 0], (5.0 - 3.0) / 15.0, rtol=1e-3)  # K e = dz(gamma_env)


# ------------------------------------------------------------------------------------- internal sign
def test_squeezing_internal_wrench_moves_the_reference_out_of_the_squeeze() -> None:
    """Robot i on the +x side of the object; the object surface is at x_s; grasp stiffness k_g.

    Pressing 1 cm in, robot i exerts h_I = [-k_g (x_s - x_r), 0, ...] on the object. With the wrench
    on the end effector driving eq 20 the reference backs out and the squeeze drops to
    k_g/(1 + k_g/K) * 1 cm; with the paper's literal +h_I it is positive feedback (k_g > K).
    """
    k_g, x_s, dt = 1000.0, 0.5, 1e-3
    x_d = X0.copy()
    x_d[0] = x_s - 0.01
    cfg = InternalAdmittanceConfig.seed001()

    def run(sign: float, steps: int) -> np.ndarray:
        f = InternalAdmittance(cfg)
        f.reset(x_d)
        x_r, forces = x_d[0], []
        for _ in range(steps):
            squeeze = k_g * max(x_s - x_r, 0.0)
            forces.append(squeeze)
            h_I = np.array([-squeeze, 0, 0, 0, 0, 0])
            x_r = f.step(x_d, Z6, Z6, sign * h_I, dt).x[0]
        return np.array(forces)

    good = run(+1.0, 10000)
    assert good[0] == pytest.approx(10.0)
    assert good[-1] == pytest.approx(10.0 / (1.0 + k_g / 45.0), rel=1e-3)
    assert good.max() <= 10.0 + 1e-12     # never squeezes harder than at the start
    literal = run(-1.0, 3000)             # eq 20 with +h_I as printed
    assert literal[-1] > 10.0 * literal[0]


def test_rigid_axes_follow_the_desired_motion() -> None:
    cfg = InternalAdmittanceConfig(M=(1, 1, 1, 0, 0, 0), D=(60, 60, 60, 0, 0, 0), K=(0,) * 6)  # seed 000
    np.testing.assert_array_equal(cfg.rigid, [False, False, False, True, True, True])
    f = InternalAdmittance(cfg)
    x0 = X0 + np.array([0, 0, 0, 0.1, 0.1, 0.1])  # a reset off the desired on rigid axes is ignored
    f.reset(x0)
    h = np.array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0])
    for k in range(100):
        x, xd, xdd = _wavy(1e-3 * k)
        out = f.step(x, xd, xdd, h, 1e-3)
        np.testing.assert_array_equal(out.x[3:], x[3:])
        np.testing.assert_array_equal(out.x_ddot[3:], xdd[3:])
    assert np.all(out.x[:3] - x[:3] < 0)  # admittance axes yield: the object pushes the ee along -h


def test_reset_wraps_the_initial_angle_error() -> None:
    f = ExternalAdmittance(ExternalAdmittanceConfig.seed001(), BOARD)
    x_d = X0.copy()
    x_d[5] = -np.pi + 0.01
    x0 = X0.copy()
    x0[5] = np.pi - 0.01
    f.reset(x0)
    out = f.step(x_d, Z6, Z6, BOARD.inverse_dynamics(x0, Z6, Z6), 1e-3)
    assert f.state.initialized
    assert abs(f.state.e[5] - 0.02) < 1e-3      # x_d - x0 = 0.02 rad, not 0.02 - 2 pi
    assert abs(out.x[5] - (x_d[5] - 0.02)) < 1e-3  # continuous with the desired branch


# ------------------------------------------------------------------------------------- stability
@pytest.mark.parametrize("dt, jitter", [(1e-3, 0.0), (5e-3, 0.0), (5e-3, 0.5)])  # jitter: dt in [2.5, 7.5] ms
def test_external_and_internal_stable_for_60_s(dt: float, jitter: float) -> None:
    """Paper gains, board, moving desired, contact with a stiff wall (5000 N/m) from t = 5 s."""
    rng = np.random.default_rng(11)
    n = int(60.0 / dt)
    dts = dt * (1.0 + jitter * rng.uniform(-1.0, 1.0, n))
    wall = X0[1] + 0.02

    class Env:
        y = X0[1]

    def gamma_env(t: float) -> np.ndarray:
        g = np.zeros(6)
        if t > 5.0:
            g[1] = 5000.0 * max(Env.y - wall, 0.0)
        return g

    def desired(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        x, xd, xdd = _wavy(t)
        return x, xd, xdd

    ext = ExternalAdmittance(ExternalAdmittanceConfig.seed001(), BOARD)
    inn = InternalAdmittance(InternalAdmittanceConfig.seed001())
    x_d, xd_d, xdd_d = desired(0.0)
    ext.reset(x_d, xd_d, xdd_d)
    inn.reset(x_d, xd_d, xdd_d)
    prev = Motion(x_d, xd_d, xdd_d)
    t, peak = 0.0, 0.0
    for k in range(n):
        t += dts[k]
        x_d, xd_d, xdd_d = desired(t)
        h_o = _plant_wrench(BOARD, prev, gamma_env(t))
        prev = ext.step(x_d, xd_d, xdd_d, h_o, dts[k])
        Env.y = prev.x[1]
        ee = inn.step(prev.x, prev.x_dot, prev.x_ddot, -0.2 * h_o, dts[k])
        peak = max(peak, np.abs(x_d - prev.x).max(), np.abs(prev.x - ee.x).max())
    assert np.isfinite(peak) and peak < 0.1
    assert np.all(np.isfinite(ee.x))
    assert Env.y - wall < 0.02  # the wall is touched but the reference does not run through it


def test_estimated_environment_wrench_is_exact_in_the_delayed_loop() -> None:
    """With the plant responding to the previous reference, gamma_env_hat equals gamma_env."""
    gamma_env = np.array([1.5, -0.7, 0.3, 0.02, -0.01, 0.04])
    f = ExternalAdmittance(ExternalAdmittanceConfig.seed001(), BOARD)
    x_d, xd_d, xdd_d = _wavy(1e-3)
    f.reset(x_d, xd_d, xdd_d)
    prev = Motion(x_d, xd_d, xdd_d)
    h_env_d = np.array([0.5, 0.0, 0.0, 0.0, 0.0, 0.01])
    for k in range(2, 500):
        h_o = _plant_wrench(BOARD, prev, gamma_env)
        phi_prev = prev.x[3:]  # T_A is evaluated on the previous reference
        prev = f.step(*_wavy(k * 1e-3), h_o, 1e-3, h_env_d=h_env_d if k > 250 else None)
        np.testing.assert_allclose(f.last_gamma_env_hat, gamma_env, atol=1e-12)
    # the desired wrench only shifts the filter input: u = gamma_env_hat - T_A^T h_env_d
    expected_u = gamma_env - np.concatenate([h_env_d[:3], T(phi_prev).T @ h_env_d[3:]])
    np.testing.assert_allclose(f.last_wrench_error, expected_u, atol=1e-12)


def test_A_equal_identity_with_a_prescribed_wrench_settles() -> None:
    """Open loop (h_o does not contain the object's inertial reaction) at A = I, paper's D and K:
    the lagged x_r'' term is a stable one-step recursion here (module docstring), and the
    reference settles at K_o e = gamma_o - g_o."""
    cfg = ExternalAdmittanceConfig(A=np.ones(6), D=SEED001_D_O, K=SEED001_K_O)
    f = ExternalAdmittance(cfg, BOARD)
    f.reset(X0)
    h_o = BOARD.inverse_dynamics(X0, Z6, Z6) + np.array([1.0, -2.0, 0.5, 0.05, 0.02, -0.03])  # T_A = I at X0
    for _ in range(int(60.0 / 5e-3)):
        out = f.step(X0, Z6, Z6, h_o, 5e-3)
    e_ss = np.zeros(6)
    for _ in range(50):  # K e = T_A(phi_d - e)^T h_o - g_o at rest: fixed point (T_A moves with the reference)
        e_ss = (T_A(X0[3:] - e_ss[3:]).T @ h_o - BOARD.gravity_vector()) / np.array(SEED001_K_O)
    slow = float(np.min(np.array(SEED001_K_O) / np.array(SEED001_D_O)))
    np.testing.assert_allclose(X0 - out.x, e_ss, rtol=float(2 * np.exp(-slow * 60.0)), atol=1e-9)


def test_state_accessors_and_copies() -> None:
    """initialized / reference_pose agree with state; the state's arrays are copies of the filter's."""
    ext = ExternalAdmittance(ExternalAdmittanceConfig.seed001(), BOARD)
    assert not ext.initialized and np.isnan(ext.reference_pose).all() and np.isnan(ext.state.x).all()
    ext.reset(X0)
    assert not ext.initialized
    np.testing.assert_array_equal(ext.reference_pose, X0)
    h = np.array([1.0, -2.0, 7.848, 0.1, 0.0, -0.2])
    for _ in range(5):
        out = ext.step(X0, Z6, Z6, h, 1e-3)
    state = ext.state
    assert ext.initialized and state.initialized
    np.testing.assert_array_equal(ext.reference_pose, out.x)
    np.testing.assert_array_equal(state.x, out.x)
    np.testing.assert_array_equal(state.x_dot, out.x_dot)
    np.testing.assert_array_equal(state.x_ddot, out.x_ddot)
    np.testing.assert_allclose(state.e, X0 - out.x, rtol=0, atol=1e-15)  # x_r = x_d - e
    state.x[:] = 0.0
    state.e[:] = 1.0
    np.testing.assert_array_equal(ext.state.x, out.x)  # not aliased
    np.testing.assert_array_equal(ext.state.e_dot, state.e_dot)
