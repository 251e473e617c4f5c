"""Hardware models alone (no physics): command supervision, limits, missed commands, reset, CSP."""

from __future__ import annotations

import numpy as np
import pytest

from coop_estimator.errors import ConfigurationError
from coop_estimator.robot_model import JointLimits, panda_limits
from coop_sim_bridge.hardware import Code, EstunCsp, Mode, PandaFci

DT = 0.001
N = 7
LIM = panda_limits(np.full(N, -2.8), np.full(N, 2.8))
Q0 = np.zeros(N)
ZERO = np.zeros(N)


def _panda(max_missed: int = 20) -> PandaFci:
    return PandaFci(LIM, np.full(N, 3000.0), np.full(N, 80.0), DT, max_missed, Q0)


def _run(fci: PandaFci, commands: list[np.ndarray | None], mode: Mode = Mode.VELOCITY) -> None:
    for v in commands:
        fci.cycle(None if v is None else mode, v, Q0, ZERO)


def test_before_the_first_command_nothing_is_missed_and_the_arm_holds() -> None:
    fci = _panda()
    _run(fci, [None] * 100)
    st = fci.status
    assert st.code == Code.OK and not st.started and st.missed_commands == 0
    q = np.full(N, 0.001)  # displaced by 1 mrad: the hold controller pulls back to q0
    np.testing.assert_allclose(fci.torque(q, ZERO, ZERO, ZERO), -3000.0 * q, atol=1e-12)


@pytest.mark.parametrize("misses,code", [(19, Code.OK), (20, Code.COMMUNICATION_VIOLATION)])
def test_exactly_20_consecutive_misses_stop_the_arm(misses: int, code: Code) -> None:
    fci = _panda()
    _run(fci, [ZERO] * 5 + [None] * misses)
    st = fci.status
    assert st.code == code, st
    assert st.missed_commands == misses


def test_a_command_resets_the_consecutive_count() -> None:
    fci = _panda()
    _run(fci, [ZERO] + ([None] * 19 + [ZERO]) * 3)
    st = fci.status
    assert st.code == Code.OK and st.missed_commands == 57 and st.consecutive_missed == 0


def test_missed_velocity_command_reuses_the_last_one() -> None:
    fci = _panda()
    v = np.full(N, 1e-3)  # from rest: accel 1 rad/s^2, jerk 1000 rad/s^3, within every limit
    _run(fci, [v, None, None])
    # q_d integrated three times with v: the missed cycles reused the command
    tau = fci.torque(Q0, ZERO, ZERO, ZERO)
    np.testing.assert_allclose(tau, 3000.0 * 3 * v * DT + 80.0 * v, atol=1e-12)


def _jerk_limited_ramp(joint: int, jerk: float, acc: float, cycles: int) -> list[np.ndarray]:
    """Velocity commands whose acceleration rises at ``jerk`` up to ``acc`` on one joint."""
    a = np.minimum(jerk * DT * np.arange(1, cycles + 1), acc)
    v = np.cumsum(a) * DT
    out = []
    for value in v:
        cmd = np.zeros(N)
        cmd[joint] = value
        out.append(cmd)
    return out


@pytest.mark.parametrize("signal,joint,values", [
    # joint 3: jerk 4000 < 5000 rad/s^3, acceleration 9 < 10 rad/s^2, beyond 2.175 rad/s after 0.24 s
    ("velocity", 2, _jerk_limited_ramp(2, 4000.0, 9.0, 300)),
    # joint 2: jerk 3000 < 3750 rad/s^3 up to 8 > 7.5 rad/s^2
    ("acceleration", 1, _jerk_limited_ramp(1, 3000.0, 8.0, 10)),
    # joint 1 from rest to 8 mrad/s in one cycle: 8 rad/s^2 (< 15) but 8000 > 7500 rad/s^3
    ("jerk", 0, [np.r_[8.0 * DT, 0, 0, 0, 0, 0, 0]]),
])
def test_limit_violation_is_a_reflex_naming_joint_and_signal(signal: str, joint: int, values: list) -> None:
    fci = _panda()
    _run(fci, values)
    st = fci.status
    assert st.code == Code.REFLEX, st
    assert st.text.startswith(f"joint {joint + 1} commanded {signal}"), st.text


def test_velocity_just_below_the_limits_is_accepted() -> None:
    fci = _panda()
    a = 0.99 * LIM.acceleration
    v = np.zeros(N)
    acc = np.zeros(N)
    jerk = 0.99 * LIM.jerk
    for _ in range(100):  # jerk-limited ramp of the acceleration, then constant acceleration
        acc = np.minimum(acc + jerk * DT, a)
        v = v + acc * DT
        fci.cycle(Mode.VELOCITY, v.copy(), Q0, ZERO)
    assert fci.status.code == Code.OK, fci.status.text


def test_rate_limiting_turns_a_step_into_a_jerk_limited_ramp() -> None:
    """With rate_limiting (libfranka's limit_rate) a 1 rad/s step is followed within the bounds, no reflex."""
    fci = PandaFci(LIM, np.full(N, 3000.0), np.full(N, 80.0), DT, 20, Q0, rate_limiting=True)
    target = np.r_[1.0, -1.0, 1.0, 1.0, 3.0, -3.0, 0.0]  # joints 5, 6 beyond their 2.61 rad/s
    v_prev, a_prev = np.zeros(N), np.zeros(N)
    for _ in range(700):  # 0.7 s: every joint reaches its velocity, none its position limit
        fci.cycle(Mode.VELOCITY, target, Q0, ZERO)
        v = fci._v
        a = (v - v_prev) / DT
        jerk = (a - a_prev) / DT
        assert np.all(np.abs(v) <= LIM.velocity * (1 + 1e-9)) and np.all(np.abs(a) <= LIM.acceleration * (1 + 1e-9))
        assert np.all(np.abs(jerk) <= LIM.jerk * (1 + 1e-9))
        v_prev, a_prev = v.copy(), a
    assert fci.status.code == Code.OK, fci.status.text
    np.testing.assert_allclose(fci._v, np.clip(target, -LIM.velocity, LIM.velocity), atol=1e-9)


def test_commanded_position_outside_the_range_is_a_reflex() -> None:
    lim = JointLimits(np.full(N, -0.0005), np.full(N, 0.0005), LIM.velocity, LIM.acceleration, LIM.jerk,
                      LIM.torque)
    fci = PandaFci(lim, np.full(N, 3000.0), np.full(N, 80.0), DT, 20, Q0)
    v = np.r_[1e-3, 0, 0, 0, 0, 0, 0]
    for _ in range(600):
        fci.cycle(Mode.VELOCITY, v, Q0, ZERO)
    assert fci.status.code == Code.REFLEX and "position" in fci.status.text


def test_torque_command_limits() -> None:
    fci = _panda()
    gravity = np.r_[0, 80.0, 0, 0, 0, 0, 0]
    fci.cycle(Mode.TORQUE, np.r_[0, 0.5, 0, 0, 0, 0, 0], Q0, gravity)  # 80.5 < 87 N m, rate 500 N m/s
    assert fci.status.code == Code.OK
    np.testing.assert_allclose(fci.torque(Q0, ZERO, ZERO, gravity), np.r_[0, 0.5, 0, 0, 0, 0, 0], atol=0)
    fci.cycle(Mode.TORQUE, np.r_[0, 1.4, 0, 0, 0, 0, 0], Q0, gravity)  # rate 900 N m/s: fine
    assert fci.status.code == Code.OK
    fci.cycle(Mode.TORQUE, np.r_[0, 2.5, 0, 0, 0, 0, 0], Q0, gravity)  # rate 1100 N m/s
    assert fci.status.code == Code.REFLEX and "torque rate" in fci.status.text
    fci.reset(Q0)
    for tau in np.linspace(0.0, 8.0, 17):  # ramp of 500 N m/s: 87.5 N m with gravity is the first beyond 87
        fci.cycle(Mode.TORQUE, np.r_[0, tau, 0, 0, 0, 0, 0], Q0, gravity)
    assert fci.status.code == Code.REFLEX and "joint 2 commanded torque 87.5 N m" in fci.status.text


def test_error_latches_holds_and_reset_clears_it() -> None:
    fci = _panda()
    _run(fci, [ZERO] + [None] * 20)
    assert fci.status.code == Code.COMMUNICATION_VIOLATION
    q_now = np.full(N, 0.2)
    fci.cycle(Mode.VELOCITY, np.full(N, 1e-3), q_now, ZERO)  # ignored while in error
    assert fci.status.code == Code.COMMUNICATION_VIOLATION
    np.testing.assert_allclose(fci.torque(Q0, ZERO, ZERO, ZERO), ZERO, atol=0)  # holds where it stopped
    message = fci.reset(q_now)
    assert "COMMUNICATION_VIOLATION cleared" in message
    st = fci.status
    assert st.code == Code.OK and not st.started and st.consecutive_missed == 0
    np.testing.assert_allclose(fci.torque(q_now, ZERO, ZERO, ZERO), ZERO, atol=1e-12)  # holds q_now
    _run(fci, [None] * 50)  # a new control loop has not started: nothing counted
    assert fci.status.code == Code.OK and fci.status.missed_commands == 20
    assert fci.reset(q_now) == "no error to reset"


def test_reflex_then_reset_then_new_loop() -> None:
    fci = _panda()
    _run(fci, [np.full(N, 0.1)])  # 0.1 rad/s from rest in one cycle: acceleration 100 rad/s^2
    assert fci.status.code == Code.REFLEX
    fci.reset(Q0)
    _run(fci, [ZERO] * 3)
    assert fci.status.code == Code.OK and fci.status.started


def test_mode_rules() -> None:
    fci = _panda()
    assert fci.rejects(Mode.POSITION) is not None
    assert fci.rejects(Mode.VELOCITY) is None and fci.rejects(Mode.TORQUE) is None
    _run(fci, [ZERO])
    assert "while the control loop runs in VELOCITY" in fci.rejects(Mode.TORQUE)


def test_torque_saturates_at_the_motor_limit() -> None:
    fci = _panda()
    gravity = np.r_[0, 50.0, 0, 0, 0, 0, 0]
    tau = fci.torque(np.r_[0, -1.0, 0, 0, 0, 0, 0], ZERO, ZERO, gravity)  # 3000 N m wanted on joint 2
    np.testing.assert_allclose(tau[1] + gravity[1], 87.0, atol=1e-12)


def _estun(window: float = 0.02) -> EstunCsp:
    n = 6
    lim = JointLimits(np.full(n, -6.0), np.full(n, 6.0), np.full(n, 2.0), np.full(n, 5.0), np.full(n, 500.0),
                      np.full(n, 300.0))
    return EstunCsp(lim, np.full(n, 1e4), np.full(n, 100.0), DT, 5, np.full(n, window), 20, np.zeros(n))


def test_csp_interpolates_set_points_linearly_over_the_cycle() -> None:
    drive = _estun()
    z = np.zeros(6)
    sp = np.full(6, 0.005)
    drive.cycle(Mode.POSITION, sp, z, z)
    for i in range(5):
        tau = drive.torque(z, z, z, z)
        q_ref, v_ref = drive.reference()
        np.testing.assert_allclose(q_ref, sp * (i + 1) / 5, atol=1e-15)
        np.testing.assert_allclose(v_ref, sp / (5 * DT), atol=1e-12)
        np.testing.assert_allclose(tau, 1e4 * q_ref + 100.0 * v_ref, atol=1e-9)
    drive.cycle(None, None, z, z)  # missed: dwell on the last set-point
    drive.torque(z, z, z, z)
    q_ref, v_ref = drive.reference()
    np.testing.assert_allclose(q_ref, sp, atol=0)
    np.testing.assert_allclose(v_ref, z, atol=0)
    assert drive.status.missed_commands == 1


def test_csp_following_error_faults_the_axis() -> None:
    drive = _estun(window=0.02)
    z = np.zeros(6)
    drive.cycle(Mode.POSITION, np.r_[0, 0, 0.2, 0, 0, 0], z, z)
    drive.torque(z, z, z, z)  # q_ref = 0.04 on axis 3, the arm has not moved
    st = drive.status
    assert st.code == Code.FOLLOWING_ERROR and st.text.startswith("axis 3 following error 0.04")
    assert drive.rejects(Mode.VELOCITY) is not None


def test_csp_setpoints_are_clamped_to_the_range() -> None:
    drive = _estun()
    z = np.zeros(6)
    drive.cycle(Mode.POSITION, np.full(6, 9.0), z, z)
    np.testing.assert_allclose(drive.setpoint, np.full(6, 6.0), atol=0)


def test_bad_constructor_arguments() -> None:
    with pytest.raises(ConfigurationError):
        PandaFci(LIM, np.full(N, -1.0), np.full(N, 80.0), DT, 20, Q0)
    with pytest.raises(ConfigurationError):
        PandaFci(LIM, np.full(N, 1.0), np.full(N, 80.0), DT, 0, Q0)
    with pytest.raises(ConfigurationError):
        _estun(window=0.0)
