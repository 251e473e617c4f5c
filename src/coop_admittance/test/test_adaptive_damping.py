"""Seed 000 adaptive variable damping (eq 22-24): force tracking against an unknown environment.

Scenario (1 DOF along x, 5 ms period as in seed 000): a wall of stiffness k_env = 5000 N/m sits at
x_w = 0.42 m, unknown to the controller; the desired trajectory starts 2 cm before it and keeps
moving into it at v = 2 cm/s (a trajectory deviation); the desired contact force is 20 N.
Constant damping B = 60 N s/m with K = 0 settles at f = 20 + B v = 21.2 N (6 % error); the
adaptive law integrates the force error and removes it.
"""

from __future__ import annotations

import numpy as np
import pytest

from coop_admittance.adaptive_damping import (AdaptiveDamping, AdaptiveDampingConfig, ConstantDamping,
                                              VariableAdmittance)
from coop_admittance.admittance import (ExternalAdmittance, ExternalAdmittanceConfig, InternalAdmittance,
                                        InternalAdmittanceConfig, SEED001_A, SEED001_D_O)
from coop_admittance.euler import Motion
from coop_admittance.object_model import ObjectModel
from coop_estimator.errors import ConfigurationError

K_ENV, X_WALL, V, F_D, DT, T_END = 5000.0, 0.42, 0.02, 20.0, 5e-3, 20.0
X0 = np.array([0.40, 0.0, 0.3, np.pi, 0.0, 0.0])
SEED000 = InternalAdmittanceConfig(M=(1, 1, 1, 0, 0, 0), D=(60, 60, 60, 0, 0, 0), K=(0,) * 6)  # seed 000 sec 5


def _desired(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    x, xd = X0.copy(), np.zeros(6)
    x[0] += V * t
    xd[0] = V
    return x, xd, np.zeros(6)


def _contact_force(x_r: float) -> float:
    return K_ENV * max(x_r - X_WALL, 0.0)


def _run_internal(law) -> np.ndarray:
    """Contact force history [N] (the wrench the end effector exerts on the environment)."""
    f = InternalAdmittance(SEED000, damping=law)
    f.reset(X0)
    x_r, forces = X0[0], []
    h_d = np.array([F_D, 0, 0, 0, 0, 0])
    for k in range(int(round(T_END / DT))):
        force = _contact_force(x_r)
        forces.append(force)
        x_r = f.step(*_desired((k + 1) * DT), np.array([force, 0, 0, 0, 0, 0]), DT, h_int_d=h_d).x[0]
    return np.array(forces)


def test_adaptive_law_removes_the_force_error_that_constant_damping_leaves() -> None:
    constant = _run_internal(None)
    adaptive = _run_internal(AdaptiveDamping(AdaptiveDampingConfig(sigma=0.01, lam=0.005)))
    err_constant = abs(constant[-1] - F_D) / F_D
    err_adaptive = abs(adaptive[-1] - F_D) / F_D
    assert err_constant == pytest.approx(60.0 * V / F_D, rel=1e-6)  # B v / f_d = 6 %
    assert err_adaptive < 0.01
    assert np.abs(adaptive[-400:] - F_D).max() / F_D < 0.01  # and it stays there (last 2 s)


def test_literal_eq24_reaches_the_same_force() -> None:
    filt = VariableAdmittance((1, 1, 1, 0, 0, 0), (60, 60, 60, 0, 0, 0))
    filt.reset(X0)
    x_r, force = X0[0], 0.0
    for k in range(int(round(T_END / DT))):
        force = _contact_force(x_r)
        # seed 000 signs: h_r > h_d accelerates along +x, so pass the environment's reaction
        x, _, _ = filt.step(*_desired((k + 1) * DT), np.array([-force, 0, 0, 0, 0, 0]),
                            np.array([-F_D, 0, 0, 0, 0, 0]), DT)
        np.testing.assert_array_equal(x[3:], X0[3:])  # zero-inertia axes are rigid
        x_r = x[0]
    assert abs(force - F_D) / F_D < 0.01
    np.testing.assert_allclose(filt.phi[0], V, rtol=1e-3)  # Phi converges to the deviation rate


def test_external_filter_with_adaptive_damping_tracks_a_desired_environment_wrench() -> None:
    board = ObjectModel.box((0.90, 0.45, 0.006), 0.8)
    cfg = ExternalAdmittanceConfig(A=SEED001_A, D=SEED001_D_O, K=np.zeros(6))  # K = 0 allowed
    results = {}
    for name, law in (("constant", ConstantDamping()), ("adaptive", AdaptiveDamping())):
        f = ExternalAdmittance(cfg, board, damping=law)
        x, xd, xdd = _desired(DT)
        f.reset(x, xd, xdd)
        prev = Motion(x, xd, xdd)
        for k in range(int(round(T_END / DT))):
            gamma_env = np.array([_contact_force(prev.x[0]), 0, 0, 0, 0, 0])
            h_o = board.inverse_dynamics(*prev) + gamma_env  # T_A = I at roll = pi, pitch = yaw = 0
            prev = f.step(*_desired((k + 2) * DT), h_o, DT, h_env_d=np.array([F_D, 0, 0, 0, 0, 0]))
        results[name] = abs(_contact_force(prev.x[0]) - F_D) / F_D
    assert results["constant"] == pytest.approx(75.0 * V / F_D, rel=1e-3)  # D v / f_d = 7.5 %
    assert results["adaptive"] < 0.01


def test_delta_b_is_the_guarded_division() -> None:
    law = AdaptiveDamping(AdaptiveDampingConfig(eps=1e-4))
    b = np.array([60.0, 60.0, 60.0, 0.0, 0.0, 0.0])
    law.extra_force(np.full(6, 3.0), b, 0.005)
    extra = law.extra_force(np.zeros(6), b, 0.005)  # Phi = sigma * 3 / 60 on the first three axes
    np.testing.assert_allclose(law.phi[:3], 0.01 * 3.0 / 60.0, rtol=1e-12)
    np.testing.assert_allclose(law.phi[3:], 0.0, atol=0)  # B = 0: not adapted
    np.testing.assert_allclose(extra, b * law.phi, atol=0)
    ed = np.array([0.5, 0.0, -1e-9, 0.1, 0.0, 0.0])
    db = law.delta_b(ed)
    assert np.all(np.isfinite(db))
    assert db[0] == pytest.approx(60.0 * law.phi[0] / 0.5, rel=1e-6)  # paper's value for |E'| >> eps
    assert db[1] == 0.0
    assert abs(db[2]) <= 60.0 * law.phi[2] / (2 * 1e-4) + 1e-12     # bounded near E' = 0


def test_rate_form_matches_the_paper_at_lambda_and_keeps_the_gain_at_other_periods() -> None:
    b = np.full(6, 60.0)
    u = np.full(6, 2.0)
    slow, fast = AdaptiveDamping(), AdaptiveDamping()
    for _ in range(101):
        slow.extra_force(u, b, 0.005)  # 100 updates of the previous error at dt = lambda
    for _ in range(501):
        fast.extra_force(u, b, 0.001)  # same 0.5 s at 1 kHz
    np.testing.assert_allclose(slow.phi, 100 * 0.01 * 2.0 / 60.0, rtol=1e-12)
    np.testing.assert_allclose(fast.phi, slow.phi, rtol=1e-12)


def test_phi_clamp_and_config_refusals() -> None:
    law = AdaptiveDamping(AdaptiveDampingConfig(phi_max=0.01))
    for _ in range(100):
        law.extra_force(np.full(6, 100.0), np.full(6, 1.0), 0.005)
    np.testing.assert_allclose(law.phi, 0.01, atol=0)
    for kwargs, name in ((dict(sigma=0.0), "sigma"), (dict(lam=-1.0), "lam"), (dict(phi_max=np.nan), "phi_max")):
        with pytest.raises(ConfigurationError, match=f"^{name}"):
            AdaptiveDampingConfig(**kwargs)
    with pytest.raises(ConfigurationError, match=r"M\[3\], B\[3\]"):
        VariableAdmittance((1, 1, 1, 1, 0, 0), (60, 60, 60, 0, 0, 0))


def test_reset_of_the_filter_resets_the_law() -> None:
    law = AdaptiveDamping()
    f = InternalAdmittance(SEED000, damping=law)
    f.reset(X0)
    for k in range(10):
        f.step(X0, np.zeros(6), np.zeros(6), np.array([5.0, 0, 0, 0, 0, 0]), DT)
    assert law.phi[0] != 0.0
    f.reset(X0)
    np.testing.assert_array_equal(law.phi, 0.0)
