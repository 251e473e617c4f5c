"""Closed-loop inverse kinematics with damped least squares and joint limits (seed 001 app. I, [27]).

Each cycle, in the robot's BASE frame (the admittance reference is moved there with
:class:`coop_admittance.frames.BaseFrame`):

1. Pose error ``e = [p_r - p; log(R_r R^T)]`` (6,) [m, rad]: the orientation error is the
   rotation vector (axis times angle) of ``R_r R^T`` in base axes, singularity-free (no Euler).
2. Task velocity ``v = v_ff + K_p e`` (6,), ``v_ff = [v; omega]`` the reference twist.
3. Damped least squares, from one SVD ``J = U S V^T`` (6 x n, ``LOCAL_WORLD_ALIGNED`` rows
   [v; omega]): ``q_dot = V diag(s / (s^2 + l^2)) U^T v`` with the damping growing only inside
   the singular region (Nakamura & Hanafusa 1986; Chiaverini 1997):
   ``l^2 = 0`` if ``s_min >= eps``, else ``l^2 = l_max^2 (1 - (s_min / eps)^2)``.
4. Redundancy (n > 6, the 7-DOF Panda): ``+ (I - V_6 V_6^T) q_dot_0`` with the exact projector
   onto ker J and Liegeois' joint-limit gradient ``q_dot_0 = -k_null (q - q_mid) / (dq / 2)^2``
   (gradient of ``-1/2 sum((q - q_mid) / (dq / 2))^2``, ``dq`` = joint range).
5. Limits. (a) Joint positions (soft): each joint's velocity is clipped so that it can still stop
   before ``q_max - margin`` (``q_min + margin``) at half its acceleration limit. (b) Joint
   velocities: the whole vector is scaled by one factor (the end effector keeps its direction).
   (c1) Acceleration, relative to the previous command at this step's ``dt``: the requested
   change ``q_dot - q_dot_prev`` is scaled by one factor so that no joint exceeds ``a_max``
   (the change keeps its direction). (c2) Jerk and velocity, per joint (these act for a few
   milliseconds at a time): the new acceleration ``a`` must satisfy ``|a - a_prev| <= j_max dt``,
   ``|a| <= a_max`` and the braking bound ``q_dot + max(a, 0)^2 / (2 j_max) <= v_max`` (and its
   mirror image), so that a jerk-limited stop before ``v_max`` always exists. That bound is
   invariant under any sequence of dt (braking at ``j_max`` lowers it by ``j_max dt^2 / 2`` per
   step), hence the interval is never empty. Inside it, the discrete version of the braking bound
   with the target velocity in place of ``v_max`` makes the approach free of overshoot (and exact
   in one step when the change needs less than ``j_max dt`` of acceleration). Limits are applied with a
   relative margin of 1e-9 so the output NEVER exceeds velocity, acceleration or jerk limits in
   floating point.

Non-finite input (NaN/inf in q, the pose, the twist or J) is not an exception here: the step
returns the limited *braking* command (target zero velocity; finite, within every limit) with
``status`` naming the input. The node therefore never sends NaN and never stops abruptly.
Wrong shapes are programming errors and raise :class:`ShapeError`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple, Sequence

import numpy as np

from coop_estimator.errors import ConfigurationError, ShapeError
from coop_estimator.robot_model import JointLimits, RobotModel, RobotTerms
from coop_estimator.small_linalg import svd_reduced
from coop_estimator.spatial import rpy_to_matrix
from coop_estimator.validation import as_diagonal_gain, as_positive

_MARGIN = 1.0 - 1e-9


def rotation_error(R_ref: np.ndarray, R: np.ndarray) -> np.ndarray:
    """log(R_ref R^T) as a rotation vector (3,) [rad] (axis * angle, angle in [0, pi]), in the
    frame both rotations are expressed in. Robust near 0 and near pi."""
    E = R_ref @ R.T
    cos_a = min(1.0, max(-1.0, 0.5 * (E[0, 0] + E[1, 1] + E[2, 2] - 1.0)))
    w = np.array([E[2, 1] - E[1, 2], E[0, 2] - E[2, 0], E[1, 0] - E[0, 1]])  # 2 sin(a) axis
    if cos_a > -0.99:
        a = math.acos(cos_a)
        s = math.sin(a)
        return w * (0.5 if a < 1e-8 else 0.5 * a / s)  # a / (2 sin a) -> 1/2 as a -> 0
    # near pi: axis from the symmetric part, E + E^T = 2 cos a I + 2 (1 - cos a) n n^T
    a = math.acos(cos_a)
    B = (E + E.T) * 0.5 - cos_a * np.eye(3)  # = (1 - cos a) n n^T
    k = int(np.argmax(np.diag(B)))
    n = B[:, k] / math.sqrt(B[k, k] * (1.0 - cos_a))
    if n @ w < 0.0:
        n = -n
    return a * n


def _rotation_error(R_ref: np.ndarray, R: np.ndarray) -> tuple[float, float, float]:
    """:func:`rotation_error` on Python floats after the one 3 x 3 product (same operations, same
    results); the rare branch near pi calls :func:`rotation_error` itself."""
    e00, e01, e02, e10, e11, e12, e20, e21, e22 = (R_ref @ R.T).ravel().tolist()
    cos_a = min(1.0, max(-1.0, 0.5 * (e00 + e11 + e22 - 1.0)))
    if not cos_a > -0.99:
        return tuple(rotation_error(R_ref, R).tolist())  # type: ignore[return-value]
    a = math.acos(cos_a)
    f = 0.5 if a < 1e-8 else 0.5 * a / math.sin(a)  # a / (2 sin a) -> 1/2 as a -> 0
    return (e21 - e12) * f, (e02 - e20) * f, (e10 - e01) * f


@dataclass(frozen=True)
class ClikConfig:
    """CLIK gains and options.

    Attributes:
        kp: (6,) [1/s] > 0, pose-error gains (position x, y, z; rotation vector x, y, z).
        eps: [-] > 0, singular-region threshold on the smallest singular value of J.
        damping_max: [-] > 0, l_max, the DLS damping at a singularity.
        k_null: [rad^2/s] >= 0, joint-limit avoidance gain (redundant arms only).
        position_margin: [rad] >= 0, distance kept from the joint position limits.
    """

    kp: np.ndarray = (20.0, 20.0, 20.0, 20.0, 20.0, 20.0)  # type: ignore[assignment]
    eps: float = 0.04
    damping_max: float = 0.04
    k_null: float = 0.5
    position_margin: float = 0.05

    def __post_init__(self) -> None:
        object.__setattr__(self, "kp", as_diagonal_gain("kp", self.kp, 6))
        object.__setattr__(self, "eps", as_positive("eps", self.eps))
        object.__setattr__(self, "damping_max", as_positive("damping_max", self.damping_max))
        object.__setattr__(self, "k_null", as_positive("k_null", self.k_null, allow_zero=True))
        object.__setattr__(self, "position_margin",
                           as_positive("position_margin", self.position_margin, allow_zero=True))


class ClikCommand(NamedTuple):
    """One CLIK output (built by :meth:`Clik.step` every cycle: an immutable NamedTuple; arrays
    read-only).

    Attributes:
        q_dot: (n,) [rad/s] joint velocity command, finite, within all limits.
        error: (6,) [m, rad] pose error [p_r - p; log(R_r R^T)], base frame (zeros when braking).
        sigma_min: smallest singular value of J (NaN when braking on non-finite input).
        damping: l^2 used in the DLS inverse.
        scale: (0, 1] factor applied to the requested change by the acceleration limit (c1).
        status: ``"ok"``, ``"limited"`` (a limit was active) or ``"brake: <reason>"``.
    """

    q_dot: np.ndarray
    error: np.ndarray
    sigma_min: float
    damping: float
    scale: float
    status: str


class Clik:
    """Velocity-level CLIK for one n-joint arm (n >= 6).

    Args:
        limits: the arm's joint limits (``RobotModel.limits``).
        config: gains.
    """

    def __init__(self, limits: JointLimits, config: ClikConfig | None = None) -> None:
        if limits.n < 6:
            raise ConfigurationError("limits", f"{limits.n} joints", "an arm with at least 6 joints")
        self.limits = limits
        self.config = config if config is not None else ClikConfig()
        self.n = limits.n
        self._v_max = limits.velocity * _MARGIN
        self._a_max = limits.acceleration * _MARGIN
        self._j_max = limits.jerk * _MARGIN
        self._q_lo = limits.position_lower + self.config.position_margin
        self._q_hi = limits.position_upper - self.config.position_margin
        self._q_mid = 0.5 * (limits.position_lower + limits.position_upper)
        half = 0.5 * (limits.position_upper - limits.position_lower)
        self._null_w = self.config.k_null / (half * half)
        self._redundant = self.n > 6 and self.config.k_null > 0.0
        self._vl, self._al, self._jl = self._v_max.tolist(), self._a_max.tolist(), self._j_max.tolist()
        self._kpl = self.config.kp.tolist()
        self._2jl = [2.0 * j for j in self._jl]  # 2 j_max, as the braking bound evaluates it first
        self._dt_cached = -1.0
        self._per_dt: list[tuple[float, float, float]] = []
        self._qlol, self._qhil = self._q_lo.tolist(), self._q_hi.tolist()
        self.reset()

    @classmethod
    def from_model(cls, model: RobotModel, config: ClikConfig | None = None) -> "Clik":
        """A CLIK using ``model.limits``."""
        return cls(model.limits, config)

    def reset(self, q_dot: object | None = None, q_ddot: object | None = None) -> None:
        """Previous command = ``q_dot`` (n,) [rad/s] (default zero; clipped to the velocity limit),
        previous acceleration = ``q_ddot`` (n,) [rad/s^2] (default zero; clipped to the
        acceleration limit): what the arm really did, so the jerk of the next command is right."""
        v = np.zeros(self.n) if q_dot is None else np.array(q_dot, dtype=float).reshape(-1)
        if v.shape != (self.n,) or not np.all(np.isfinite(v)):
            raise ConfigurationError("q_dot", q_dot, f"a finite ({self.n},) vector")
        a = np.zeros(self.n) if q_ddot is None else np.array(q_ddot, dtype=float).reshape(-1)
        if a.shape != (self.n,) or not np.all(np.isfinite(a)):
            raise ConfigurationError("q_ddot", q_ddot, f"a finite ({self.n},) vector")
        self._v = np.clip(v, -self._v_max, self._v_max).tolist()
        self._a = np.clip(a, -self._a_max, self._a_max).tolist()

    def restart(self, q_dot: Sequence[float], q_ddot: Sequence[float] | None = None) -> None:
        """:meth:`reset` on Python floats: the laws' per-tick restart from the command the arm
        applied (~2 us instead of ~20 us; the same clipping, so the same state bit for bit).

        Args:
            q_dot: n [rad/s] previous command; q_ddot: n [rad/s^2] previous acceleration, or None (zero).

        Raises:
            ConfigurationError: as :meth:`reset` (a wrong length or a non-finite value is handed to it).
        """
        v = list(q_dot)
        a = [0.0] * self.n if q_ddot is None else list(q_ddot)
        if len(v) != self.n or len(a) != self.n or not math.isfinite(sum(v) + sum(a)):
            self.reset(q_dot, q_ddot)  # validates (and names) the bad value; a huge finite one is kept
            return
        self._v = [-m if x < -m else (m if x > m else x) for x, m in zip(v, self._vl)]   # np.clip
        self._a = [-m if x < -m else (m if x > m else x) for x, m in zip(a, self._al)]

    @property
    def last_command(self) -> np.ndarray:
        """The previous q_dot (n,) (copy)."""
        return np.array(self._v)

    @property
    def last_command_floats(self) -> list[float]:
        """The previous q_dot, n Python floats (copy)."""
        return list(self._v)

    # --------------------------------------------------------------------------- main step
    def step(self, q: np.ndarray, T_base_ee: np.ndarray, J: np.ndarray, pose_ref: np.ndarray,
             twist_ff: np.ndarray, dt: float) -> ClikCommand:
        """One CLIK cycle.

        Args:
            q: (n,) [rad] measured joint positions.
            T_base_ee: (4, 4) current end-effector pose in base (forward kinematics at q).
            J: (6, n) LOCAL_WORLD_ALIGNED Jacobian at q, rows [v; omega], base axes.
            pose_ref: reference end-effector pose in base, (4, 4) or (6,) [p; phi].
            twist_ff: (6,) [m/s, rad/s] reference twist [v; omega], base axes.
            dt: [s] > 0, time to the next command (the limits are relative to the previous one).

        Returns:
            :class:`ClikCommand` (never NaN, never beyond the limits).
        """
        n = self.n
        dt = _dt(dt)
        q = _array("q", q, (n,))
        T = _array("T_base_ee", T_base_ee, (4, 4))
        J = _array("J", J, (6, n))
        ref = _array("pose_ref", pose_ref, None)
        if ref.shape not in ((4, 4), (6,)):
            raise ShapeError("pose_ref", pose_ref, f"shape (4, 4) or (6,), got {ref.shape}")
        tw = _array("twist_ff", twist_ff, (6,))
        if not math.isfinite(float(J.sum())):  # the SVD must not see NaN; the rest is checked below
            return self.brake(dt, reason="non-finite J")
        if ref.shape == (6,):
            p_ref, R_ref = ref[:3].tolist(), rpy_to_matrix(ref[3:])
        else:
            p_ref, R_ref = ref[:3, 3].tolist(), ref[:3, :3]
        return self._step(q, T, J, p_ref, R_ref, tw.tolist(), dt, ref)

    def step_floats(self, terms: RobotTerms, p_ref: Sequence[float], R_ref: np.ndarray,
                    twist_ff: Sequence[float], dt: float) -> ClikCommand:
        """:meth:`step_terms` with the reference as Python floats (the controller's per-cycle path).

        Args:
            terms: ``RobotModel.update``'s snapshot (validated there: q (n,), T_base_ee (4, 4), J (6, n)).
            p_ref: (3,) [m] reference position, base frame; R_ref: (3, 3) float64 reference rotation.
            twist_ff: (6,) [m/s, rad/s] reference twist, base axes.
            dt: [s] > 0.
        Shapes and types are not re-validated; non-finite values brake as in :meth:`step`.
        """
        dt = _dt(dt)
        J = terms.J
        if not math.isfinite(float(J.sum())):  # the SVD must not see NaN; the rest is checked below
            return self.brake(dt, reason="non-finite J")
        return self._step(terms.q, terms.T_base_ee, J, p_ref, R_ref, twist_ff, dt, None)

    def _step(self, q: np.ndarray, T: np.ndarray, J: np.ndarray, p_ref: Sequence[float], R_ref: np.ndarray,
              tw: Sequence[float], dt: float, pose_ref: np.ndarray | None) -> ClikCommand:
        """The shared cycle (steps 1-5 of the module docstring) on validated inputs (finite J);
        ``pose_ref`` is the caller's reference for the braking reason (``None``: p_ref and R_ref)."""
        px, py, pz = T[:3, 3].tolist()
        ex, ey, ez = _rotation_error(R_ref, T[:3, :3])
        err = [p_ref[0] - px, p_ref[1] - py, p_ref[2] - pz, ex, ey, ez]
        v_task = np.array([t + k * e for t, k, e in zip(tw, self._kpl, err)])  # v_ff + K_p e
        U, s, Vt = svd_reduced(J)  # 6 singular values, s[-1] the smallest
        s_min = float(s[-1])
        eps = self.config.eps
        lam2 = 0.0 if s_min >= eps else self.config.damping_max ** 2 * (1.0 - (s_min / eps) ** 2)
        s2 = s * s
        if lam2 > 0.0:  # (s^2 + 0 is s^2 exactly: the addition only matters in the singular region)
            s2 += lam2
        y = (s / s2) * (U.T @ v_task)  # DLS: q_dot = V diag(s / (s^2 + l^2)) U^T v
        if self._redundant:
            z = self._null_w * (self._q_mid - q)    # Liegeois: gradient of the joint-range cost
            q_dot = Vt.T @ (y - Vt @ z) + z         # + (I - V_6 V_6^T) z: exact projector onto ker J
        else:
            q_dot = Vt.T @ y
        qd_l, q_l = q_dot.tolist(), q.tolist()
        if not math.isfinite(sum(qd_l) + sum(q_l)):  # NaN/inf in any input ends up here
            ref = list(p_ref) + R_ref.ravel().tolist() if pose_ref is None else pose_ref
            named = (("q", q), ("T_base_ee", T), ("J", J), ("pose_ref", ref), ("twist_ff", tw))
            bad = next((name for name, arr in named if not np.isfinite(np.asarray(arr, dtype=float)).all()),
                       "DLS solution")
            return self.brake(dt, reason=f"non-finite {bad}")
        v, scale, limited = self._apply_limits(qd_l, q_l, dt)
        e = np.array(err)
        e.setflags(write=False)
        return ClikCommand(v, e, s_min, lam2, scale, "limited" if limited else "ok")

    def step_terms(self, terms: RobotTerms, pose_ref: np.ndarray, twist_ff: np.ndarray,
                   dt: float) -> ClikCommand:
        """:meth:`step` with q, T_base_ee and J from ``RobotModel.update``'s snapshot."""
        return self.step(terms.q, terms.T_base_ee, terms.J, pose_ref, twist_ff, dt)

    def brake(self, dt: float, reason: str = "requested") -> ClikCommand:
        """The limited command toward zero velocity (use it whenever no valid step is possible)."""
        dt = _dt(dt)
        v, scale, _ = self._apply_limits([0.0] * self.n, None, dt)
        zeros = np.zeros(6)
        zeros.setflags(write=False)
        return ClikCommand(v, zeros, math.nan, 0.0, scale, f"brake: {reason}")

    # --------------------------------------------------------------------------- limits
    def _apply_limits(self, target: list[float], q: list[float] | None,
                      dt: float) -> tuple[np.ndarray, float, bool]:
        """Limits (a)-(c) of the module docstring applied to a target joint velocity.

        Written on Python floats: for 6-7 joints that is cheaper than ~50 small numpy calls.

        Args:
            target: (n,) [rad/s] requested joint velocities (finite; modified).
            q: (n,) [rad] joint positions for the soft position limits, or None (braking).
            dt: [s] > 0.

        Returns:
            (q_dot (n,) read-only, c1 factor, whether any limit changed the request).
        """
        v_max, a_max = self._vl, self._al
        limited = False
        if q is not None:  # (a) soft position limits: stop at a_max / 2 before q_hi / q_lo
            for i, (ti, qi, am, q_hi, q_lo) in enumerate(zip(target, q, a_max, self._qhil, self._qlol)):
                if ti > 0.0:
                    room = q_hi - qi
                    hi = math.sqrt(am * room) if room > 0.0 else 0.0
                    if ti > hi:
                        target[i], limited = hi, True
                elif ti < 0.0:
                    room = qi - q_lo
                    lo = -math.sqrt(am * room) if room > 0.0 else 0.0
                    if ti < lo:
                        target[i], limited = lo, True
        peak = max([abs(t) / vm for t, vm in zip(target, v_max)])
        if peak > 1.0:  # (b) one factor for the whole vector
            target = [t / peak for t in target]
            limited = True
        v0 = self._v
        if dt != self._dt_cached:  # per-joint products with dt (the node's dt is constant: computed once)
            self._dt_cached = dt
            self._per_dt = [(am * dt, ji * dt, (ji * dt) * (ji * dt))
                            for am, ji in zip(a_max, self._jl)]
        per_dt = self._per_dt
        d = [t - v for t, v in zip(target, v0)]
        ratio = max([abs(di) / am_dt for di, (am_dt, _, _) in zip(d, per_dt)])
        scale = 1.0 if ratio <= 1.0 else 1.0 / ratio  # (c1) one factor: the change keeps its direction
        v_new, a_new = [], []
        sqrt = math.sqrt
        for (_, jdt, jdt2), two_j, ami, vmi, vi, ai, di in zip(per_dt, self._2jl, a_max, v_max, v0, self._a, d):  # (c2)
            a_goal = scale * di / dt
            c = abs(di) / dt  # soft: no overshoot of the target (discrete jerk-limited stop)
            if c <= jdt:
                b = c
            else:
                k = math.floor(0.5 * (sqrt(1.0 + 8.0 * c / jdt) - 1.0))
                b = (c + 0.5 * jdt * k * (k + 1.0)) / (k + 1.0)
            a_soft = abs(a_goal)
            if b < a_soft:
                a_soft = b
            a_soft = math.copysign(a_soft, di)
            # hard: jerk, acceleration, and v + a dt + max(a, 0)^2 / (2 j) <= v_max (and mirror);
            # hi = min(a_prev + j dt, a_max, braking bound), lo = max(a_prev - j dt, -a_max, mirror)
            room = vmi - vi
            bound = sqrt(jdt2 + two_j * (room if room > 0.0 else 0.0)) - jdt
            hi = ai + jdt
            if ami < hi:
                hi = ami
            if bound < hi:
                hi = bound
            room = vmi + vi
            bound = jdt - sqrt(jdt2 + two_j * (room if room > 0.0 else 0.0))
            lo = ai - jdt
            if -ami > lo:
                lo = -ami
            if bound > lo:
                lo = bound
            if lo > hi:  # rounding guard: never in exact arithmetic
                lo = hi
            a = lo if a_soft < lo else (hi if a_soft > hi else a_soft)
            if a != a_goal:
                limited = True
            v = vi + a * dt
            v = -vmi if v < -vmi else (vmi if v > vmi else v)
            v_new.append(v)
            a_new.append((v - vi) / dt)
        self._v, self._a = v_new, a_new
        out = np.array(v_new)
        out.setflags(write=False)
        return out, scale, limited or scale < 1.0


def _dt(dt: object) -> float:
    """A finite step > 0 [s] (a bad dt is a caller bug: it raises, it does not brake)."""
    out = dt if type(dt) is float else as_positive("dt", dt)
    if not (out > 0.0 and math.isfinite(out)):
        raise ConfigurationError("dt", dt, "a finite number > 0 [s]")
    return out


def _array(name: str, value: object, shape: tuple[int, ...] | None) -> np.ndarray:
    """A float array of ``shape`` (any shape if None); no copy for float64 arrays."""
    if type(value) is np.ndarray and value.dtype == np.float64:
        arr = value
    else:
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError) as exc:
            raise ConfigurationError(name, value, f"a numeric array of shape {shape}") from exc
    if shape is not None and arr.shape != shape:
        raise ShapeError(name, value, f"shape {shape}, got shape {arr.shape}")
    return arr
