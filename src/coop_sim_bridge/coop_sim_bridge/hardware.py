"""Hardware interface models: Franka Panda FCI and an ESTUN EtherCAT drive set (CiA 402 CSP).

Numpy only. A model is driven by :class:`coop_sim_bridge.cell.CellSimulation` in two calls:

* :meth:`cycle` once per hardware cycle with that cycle's command (or ``None`` when the command
  is missing): command-stream supervision (missed commands, limit checks, set-points);
* :meth:`torque` once per physics step: the joint torque the arm's own controller applies,
  given the joint state and the Coriolis/centrifugal torque ``c(q, qd) qd`` of the physics engine.
  Gravity is **not** part of the returned torque: the simulation adds the exact g(q)
  (MuJoCo ``qfrc_gravcomp``) as the FCI and the drives add their gravity model.

Errors latch (``code != OK``): the arm holds the position it had when the error occurred (the
brakes) and ignores commands until :meth:`reset`, after which it holds its current position and
waits for a first command again (a new control loop), exactly like an arm that has just started.

Panda FCI (1 kHz, cycle = physics step):
    velocity mode:  q_d <- q_d + v_cmd dt;  tau = K (q_d - q) + D (v_cmd - qd) + c(q, qd) qd
    torque mode:    tau = tau_cmd                      (the FCI adds gravity, not Coriolis)
    reflex (REFLEX) when a commanded signal violates a datasheet limit: |v| > v_max,
    |dv/dt| > a_max, |d2v/dt2| > j_max, q_d outside the position range (velocity mode);
    |tau_cmd + g| > tau_max, |dtau_cmd/dt| > 1000 N m/s (torque mode). Derivatives are backward
    differences over the cycle, starting from rest (v = a = 0, tau = 0).
ESTUN CSP (cycle = ``cycle_steps`` physics steps, 5 ms):
    set-point sp_k per cycle, linearly interpolated at the physics rate by the drive:
    q_ref(i) = sp_{k-1} + (i + 1)/N (sp_k - sp_{k-1}),  v_ref = (sp_k - sp_{k-1}) / (N dt)
    tau = Kp (q_ref - q) + Kd (v_ref - qd) + c(q, qd) qd
    FOLLOWING_ERROR when |q_ref - q| > window on any axis (checked every physics step).
Both: a missing command reuses the last one (Panda: same velocity / torque; CSP: the last
set-point, i.e. stand still) and counts as missed; ``max_consecutive_missed`` in a row latch
COMMUNICATION_VIOLATION. Before the first command nothing is counted: the arm holds position.
The torque actually applied is clamped so that |tau + g| <= tau_max (motor saturation).
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum

import numpy as np

from coop_estimator.errors import ConfigurationError
from coop_estimator.robot_model import JointLimits
from coop_estimator.validation import as_positive, as_vector

#: Franka datasheet: maximum rate of the commanded joint torque [N m/s].
PANDA_TORQUE_RATE_LIMIT = 1000.0


class Code(IntEnum):
    """Arm status codes (same values as ``coop_msgs/ArmStatus``)."""

    OK = 0
    REFLEX = 1
    COMMUNICATION_VIOLATION = 2
    FOLLOWING_ERROR = 3


class Mode(IntEnum):
    """Command modes (same values as ``coop_msgs/JointCommand``)."""

    VELOCITY = 0
    POSITION = 1
    TORQUE = 2


@dataclass(frozen=True)
class HardwareStatus:
    """Supervision state of one arm.

    Attributes:
        code: :class:`Code`; text: cause of the error ("" when OK).
        started: a first command arrived since start / the last reset (the control loop runs).
        mode: the running command mode (None before the first command).
        consecutive_missed: commands missed in a row now; missed_commands: total since start.
    """

    code: Code
    text: str
    started: bool
    mode: Mode | None
    consecutive_missed: int
    missed_commands: int


class _ArmHardware:
    """Shared state machine: errors, hold position, missed-command counting."""

    modes: tuple[Mode, ...] = ()

    def __init__(self, limits: JointLimits, stiffness: object, damping: object, dt: float,
                 max_consecutive_missed: int, q0: object) -> None:
        self.limits = limits
        n = limits.n
        self.n = n
        self.dt = as_positive("dt", dt)
        self.K = as_vector("stiffness", stiffness, n, freeze=True)
        self.D = as_vector("damping", damping, n, freeze=True)
        if np.any(self.K <= 0) or np.any(self.D < 0):
            raise ConfigurationError("stiffness/damping", (self.K.tolist(), self.D.tolist()),
                                     "stiffness > 0 and damping >= 0")
        if isinstance(max_consecutive_missed, bool) or int(max_consecutive_missed) < 1:
            raise ConfigurationError("max_consecutive_missed", max_consecutive_missed, "an integer >= 1")
        self.max_missed = int(max_consecutive_missed)
        self._code = Code.OK
        self._text = ""
        self._consecutive = 0
        self._missed = 0
        self._hold = as_vector("q0", q0, n).copy()
        self._enter_idle(self._hold)

    # ---------------------------------------------------------------- status
    @property
    def status(self) -> HardwareStatus:
        return HardwareStatus(code=self._code, text=self._text, started=self._started, mode=self._mode,
                              consecutive_missed=self._consecutive, missed_commands=self._missed)

    @property
    def ok(self) -> bool:
        return self._code == Code.OK

    @property
    def applied_command(self) -> np.ndarray:
        """The command applied over the last cycle (n,) (``ArmState.applied_command``), or an empty
        array before the control loop started and while the arm is stopped by an error."""
        if self._code != Code.OK or not self._started:
            return np.zeros(0)
        return self._applied()

    def _applied(self) -> np.ndarray:  # pragma: no cover - each profile defines it
        raise NotImplementedError

    def reset(self, q: np.ndarray) -> str:
        """Clear a latched error; the arm holds ``q`` (n,) [rad] and waits for a first command."""
        if self._code == Code.OK:
            return "no error to reset"
        previous = self._code.name
        self._code, self._text = Code.OK, ""
        self._enter_idle(q)
        return f"{previous} cleared"

    def _fault(self, code: Code, text: str, q: np.ndarray) -> None:
        self._code, self._text = code, text
        self._hold = np.array(q, dtype=np.float64)
        self._consecutive = 0

    def _enter_idle(self, q: np.ndarray) -> None:
        self._started = False
        self._mode: Mode | None = None
        self._consecutive = 0
        self._hold = np.array(q, dtype=np.float64)

    def _count_missed(self, q: np.ndarray) -> bool:
        """Count one missed command; True if the arm may go on (no communication violation)."""
        self._missed += 1
        self._consecutive += 1
        if self._consecutive >= self.max_missed:
            self._fault(Code.COMMUNICATION_VIOLATION,
                        f"{self._consecutive} consecutive commands missed (limit {self.max_missed})", q)
            return False
        return True

    def _clamp(self, tau: np.ndarray, gravity: np.ndarray) -> np.ndarray:
        """Motor saturation: |tau + g| <= tau_max, tau returned without g."""
        t = self.limits.torque
        return np.minimum(np.maximum(tau, -t - gravity), t - gravity)

    def _hold_torque(self, q: np.ndarray, qd: np.ndarray, coriolis: np.ndarray) -> np.ndarray:
        return self.K * (self._hold - q) - self.D * qd + coriolis

    def rejects(self, mode: int) -> str | None:
        """Why a command of ``mode`` cannot be accepted now (None: it can)."""
        if mode not in self.modes:
            return f"mode {mode} is not one of {[f'{m.name}={int(m)}' for m in self.modes]} of this profile"
        if self._started and self._mode is not None and mode != self._mode:
            return f"mode {Mode(mode).name} while the control loop runs in {self._mode.name}"
        return None


class PandaFci(_ArmHardware):
    """Franka Panda behind the FCI: joint velocity or joint torque commands at every physics step.

    Args:
        limits: datasheet limits (velocity, acceleration, jerk, torque) and the position range.
        stiffness, damping: (n,) internal joint controller gains [N m/rad], [N m s/rad].
        dt: cycle = physics step [s].
        max_consecutive_missed: 20 on the real robot.
        q0: (n,) [rad] initial joint positions (held until the first command).
        torque_rate_limit: [N m/s] limit of the commanded torque rate.
        rate_limiting: like libfranka's ``limit_rate`` (on in franka_ros): instead of stopping
            the arm, a velocity command is first limited to the jerk, acceleration and velocity
            bounds (see :func:`limit_velocity_rate`) and a torque command to the torque-rate bound;
            the position range and the torque bound still cause a reflex.
    """

    modes = (Mode.VELOCITY, Mode.TORQUE)

    def __init__(self, limits: JointLimits, stiffness: object, damping: object, dt: float,
                 max_consecutive_missed: int, q0: object,
                 torque_rate_limit: float = PANDA_TORQUE_RATE_LIMIT, rate_limiting: bool = False) -> None:
        super().__init__(limits, stiffness, damping, dt, max_consecutive_missed, q0)
        self.torque_rate_limit = as_positive("torque_rate_limit", torque_rate_limit)
        self.rate_limiting = bool(rate_limiting)
        # velocity, acceleration, jerk bounds stacked (one comparison per command); a rate-limited
        # command meets them up to round-off, hence the relative margin then
        margin = 1.0 + 1e-9 if self.rate_limiting else 1.0
        self._signal_bounds = margin * np.concatenate((limits.velocity, limits.acceleration, limits.jerk))
        self._signal_bounds.setflags(write=False)

    def _enter_idle(self, q: np.ndarray) -> None:
        super()._enter_idle(q)
        n = self.n
        self._q_d = np.array(q, dtype=np.float64)
        self._v = np.zeros(n)
        self._a = np.zeros(n)
        self._tau = np.zeros(n)

    def cycle(self, mode: Mode | None, values: np.ndarray | None, q: np.ndarray, gravity: np.ndarray) -> None:
        """One FCI cycle with its command (``mode=None``: the command is missing).

        Args:
            mode, values: a command accepted by :meth:`rejects` ((n,) finite values), or None.
            q: (n,) [rad] measured joint positions now (latched as hold position on an error).
            gravity: (n,) [N m] g(q) now (torque-limit check of torque commands).
        """
        if self._code != Code.OK:
            return
        if mode is None or values is None:
            if not self._started or not self._count_missed(q):
                return
            if self._mode == Mode.VELOCITY:  # reuse the last command, unchecked
                self._velocity_command(self._v, q, check=False)
            return
        self._consecutive = 0
        if mode == Mode.VELOCITY:
            self._velocity_command(values, q, check=True)
        else:
            self._torque_command(values, q, gravity, check=True)
        if self._code == Code.OK:
            self._started = True
            self._mode = mode

    def _applied(self) -> np.ndarray:
        """The velocity in use (the Panda's dq_d) [rad/s], or the torque command [N m]."""
        return (self._v if self._mode == Mode.VELOCITY else self._tau).copy()

    def _velocity_command(self, v: np.ndarray, q: np.ndarray, check: bool) -> None:
        lim = self.limits
        if check and self.rate_limiting:
            v = limit_velocity_rate(v, self._v, self._a, lim.velocity, lim.acceleration, lim.jerk, self.dt)
        a = (v - self._v) / self.dt
        jerk = (a - self._a) / self.dt
        q_d = self._q_d + v * self.dt
        if check and ((np.abs(np.concatenate((v, a, jerk))) > self._signal_bounds).any()
                      or (q_d < lim.position_lower).any() or (q_d > lim.position_upper).any()):
            n = self.n
            bounds = self._signal_bounds
            for i, (name, value, unit) in enumerate((("velocity", v, "rad/s"), ("acceleration", a, "rad/s^2"),
                                                     ("jerk", jerk, "rad/s^3"))):
                bound = bounds[i * n:(i + 1) * n]
                bad = np.abs(value) > bound
                if bad.any():
                    j = int(np.argmax(bad))
                    self._fault(Code.REFLEX, f"joint {j + 1} commanded {name} {value[j]:.4g} {unit} "
                                f"exceeds {bound[j]:.4g} {unit}", q)
                    return
            out = (q_d < lim.position_lower) | (q_d > lim.position_upper)
            j = int(np.argmax(out))
            self._fault(Code.REFLEX, f"joint {j + 1} commanded position {q_d[j]:.4g} rad outside "
                        f"[{lim.position_lower[j]:.4g}, {lim.position_upper[j]:.4g}] rad", q)
            return
        self._v, self._a, self._q_d = v.copy(), a, q_d

    def _torque_command(self, tau: np.ndarray, q: np.ndarray, gravity: np.ndarray, check: bool) -> None:
        if check and self.rate_limiting:
            step = self.torque_rate_limit * self.dt
            tau = np.clip(tau, self._tau - step, self._tau + step)
        if check:
            total = tau + gravity
            bad = np.abs(total) > self.limits.torque
            if bad.any():
                j = int(np.argmax(bad))
                self._fault(Code.REFLEX, f"joint {j + 1} commanded torque {total[j]:.4g} N m (incl. gravity) "
                            f"exceeds {self.limits.torque[j]:.4g} N m", q)
                return
            rate = (tau - self._tau) / self.dt
            bad = np.abs(rate) > self.torque_rate_limit * (1.0 + 1e-9 if self.rate_limiting else 1.0)
            if bad.any():
                j = int(np.argmax(bad))
                self._fault(Code.REFLEX, f"joint {j + 1} commanded torque rate {rate[j]:.4g} N m/s "
                            f"exceeds {self.torque_rate_limit:.4g} N m/s", q)
                return
        self._tau = tau.copy()
        self._q_d = q.copy()  # a later switch back to holding starts from here

    def torque(self, q: np.ndarray, qd: np.ndarray, coriolis: np.ndarray, gravity: np.ndarray) -> np.ndarray:
        """Joint torque without gravity (n,) [N m] for this physics step.

        Args:
            q, qd: (n,) measured joint positions [rad] and velocities [rad/s].
            coriolis: (n,) [N m] c(q, qd) qd of the arm.
            gravity: (n,) [N m] g(q) (only for the saturation).
        """
        if self._code != Code.OK:
            tau = self._hold_torque(q, qd, coriolis)
        elif not self._started:  # the control loop has not started: hold the start position
            tau = self.K * (self._q_d - q) - self.D * qd + coriolis
        elif self._mode == Mode.VELOCITY:
            tau = self.K * (self._q_d - q) + self.D * (self._v - qd) + coriolis
        else:
            tau = self._tau
        return self._clamp(tau, gravity)


def limit_velocity_rate(v: np.ndarray, v_prev: np.ndarray, a_prev: np.ndarray, v_max: np.ndarray,
                        a_max: np.ndarray, j_max: np.ndarray, dt: float) -> np.ndarray:
    """The commanded joint velocity limited to the jerk, acceleration and velocity bounds (n,) [rad/s].

    Per joint, from the last commanded velocity ``v_prev`` and acceleration ``a_prev``:
    the jerk of the command is clipped to +-j_max, the resulting acceleration to the band in which
    the velocity can still be braked to +-v_max with jerk-limited deceleration (``a <= (j_max / a_max)
    (v_max - v_prev)``, and symmetrically) and to +-a_max; the velocity follows by integration.
    The same scheme as libfranka's ``limitRate`` for joint velocities (written from its description).
    """
    jerk = np.clip(((v - v_prev) / dt - a_prev) / dt, -j_max, j_max)
    a = a_prev + jerk * dt
    ratio = j_max / a_max
    a_hi = np.minimum(ratio * (v_max - v_prev), a_max)
    a_lo = np.maximum(ratio * (-v_max - v_prev), -a_max)
    a = np.clip(a, a_lo, a_hi)
    return v_prev + a * dt


class EstunCsp(_ArmHardware):
    """ESTUN arm on EtherCAT CiA 402 drives, cyclic synchronous position mode.

    Args:
        limits: position range and torque limits (velocity/acceleration/jerk are not checked: the
            drive follows or faults on the following error).
        stiffness, damping: (n,) drive position-loop gains [N m/rad], [N m s/rad].
        dt: physics step [s]; cycle_steps: physics steps per EtherCAT cycle (5 -> 5 ms).
        following_error_window: (n,) [rad] > 0.
        max_consecutive_missed: set-points missed in a row that latch COMMUNICATION_VIOLATION
            (the EtherCAT sync-manager watchdog).
        q0: (n,) [rad] initial joint positions.
    """

    modes = (Mode.POSITION,)

    def __init__(self, limits: JointLimits, stiffness: object, damping: object, dt: float,
                 cycle_steps: int, following_error_window: object, max_consecutive_missed: int,
                 q0: object) -> None:
        if isinstance(cycle_steps, bool) or int(cycle_steps) < 1:
            raise ConfigurationError("cycle_steps", cycle_steps, "an integer >= 1")
        self.cycle_steps = int(cycle_steps)
        super().__init__(limits, stiffness, damping, dt, max_consecutive_missed, q0)
        self.window = as_vector("following_error_window", following_error_window, self.n, freeze=True)
        if np.any(self.window <= 0):
            raise ConfigurationError("following_error_window", self.window.tolist(), "every entry > 0")
        self._substep = self.cycle_steps - 1

    def _enter_idle(self, q: np.ndarray) -> None:
        super()._enter_idle(q)
        self._sp_prev = np.array(q, dtype=np.float64)
        self._sp = np.array(q, dtype=np.float64)

    @property
    def setpoint(self) -> np.ndarray:
        """The current cycle's target set-point (n,) [rad] (copy)."""
        return self._sp.copy()

    def _applied(self) -> np.ndarray:
        """The set-point in use [rad]."""
        return self._sp.copy()

    def cycle(self, mode: Mode | None, values: np.ndarray | None, q: np.ndarray, gravity: np.ndarray) -> None:
        """One EtherCAT cycle with its set-point (``mode=None``: missing). Set-points outside the
        position range are clamped to it (CiA 402 software position limits)."""
        self._substep = -1
        if self._code != Code.OK:
            return
        if mode is None or values is None:
            if not self._started or not self._count_missed(q):
                return
            self._sp_prev = self._sp.copy()  # dwell on the last set-point
            return
        self._consecutive = 0
        self._sp_prev = self._sp.copy()
        self._sp = np.clip(values, self.limits.position_lower, self.limits.position_upper)
        self._started = True
        self._mode = mode

    def reference(self) -> tuple[np.ndarray, np.ndarray]:
        """Interpolated (q_ref, v_ref) (n,) of the current physics step (after :meth:`torque` advanced it)."""
        frac = (self._substep + 1) / self.cycle_steps
        q_ref = self._sp_prev + frac * (self._sp - self._sp_prev)
        v_ref = (self._sp - self._sp_prev) / (self.cycle_steps * self.dt)
        return q_ref, v_ref

    def torque(self, q: np.ndarray, qd: np.ndarray, coriolis: np.ndarray, gravity: np.ndarray) -> np.ndarray:
        """Joint torque without gravity (n,) [N m] for this physics step (advances the interpolator)."""
        self._substep = min(self._substep + 1, self.cycle_steps - 1)
        if self._code != Code.OK:
            return self._clamp(self._hold_torque(q, qd, coriolis), gravity)
        q_ref, v_ref = self.reference()
        err = q_ref - q
        bad = np.abs(err) > self.window
        if bad.any():
            j = int(np.argmax(bad))
            self._fault(Code.FOLLOWING_ERROR, f"axis {j + 1} following error {err[j]:.4g} rad exceeds the "
                        f"window {self.window[j]:.4g} rad", q)
            return self._clamp(self._hold_torque(q, qd, coriolis), gravity)
        return self._clamp(self.K * err + self.D * (v_ref - qd) + coriolis, gravity)
