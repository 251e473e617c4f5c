"""Euler-angle kinematics for the project's one convention (docs/conventions.md).

``phi = [roll, pitch, yaw]`` [rad], ``R(phi) = Rz(yaw) Ry(pitch) Rx(roll)`` (fixed axes x, y, z;
:func:`coop_estimator.spatial.rpy_to_matrix`). A pose is ``x = [p; phi]`` (6,) [m, rad], its
*generalized velocity* ``x_dot = [p_dot; phi_dot]`` and acceleration ``x_ddot``; the *twist* is
``[v; omega]`` (6,) [m/s, rad/s] (velocity of the frame origin and angular velocity, both in the
frame the pose is expressed in, e.g. world).

Angular velocity from Euler rates. With fixed-axis angles the three rates act about
``e_z`` (yaw), ``Rz(yaw) e_y`` (pitch) and ``Rz(yaw) Ry(pitch) e_x`` (roll), so

    omega = T(phi) phi_dot,
    T(phi) = [[cy cp, -sy, 0],
              [sy cp,  cy, 0],
              [  -sp,   0, 1]],          det T = cos(pitch)

(c = cos, s = sin; seed 001 eq 3 and its reference [21], Siciliano et al., *Robotics*, sec. 3.6).
``T`` is singular at ``pitch = +-pi/2``; :func:`T_inv` raises :class:`NumericalError` there.
``T_A(phi) = blkdiag(I3, T(phi))`` maps ``x_dot`` to the twist (seed 001 eq 3), and
``[a; alpha] = T_A x_ddot + [0; T_dot(phi, phi_dot) phi_dot]`` (time derivative of the above).

The functions take (3,) / (6,) arrays and return new arrays; they are written for the 1 kHz loop
(scalar ``math`` on the three angles, one small array built per call).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from coop_estimator.errors import ConfigurationError, NumericalError, ShapeError
from coop_estimator.spatial import wrap_angle

#: Default singularity guard of :func:`T_inv`: |cos(pitch)| below this raises (pitch within
#: ~1e-6 rad of +-pi/2).
MIN_COS_PITCH = 1e-6


class Motion(NamedTuple):
    """A pose with its generalized velocity and acceleration, Euler coordinates.

    Attributes:
        x: (6,) [m, rad] pose ``[p; phi]``.
        x_dot: (6,) [m/s, rad/s] generalized velocity ``[p_dot; phi_dot]``.
        x_ddot: (6,) [m/s^2, rad/s^2] generalized acceleration.
    The frame is stated by whoever returns it (world unless said otherwise). For time arrays of
    length n (trajectory module) each field is (n, 6).
    """

    x: np.ndarray
    x_dot: np.ndarray
    x_ddot: np.ndarray


def _floats(name: str, value: object, size: int) -> list[float]:
    """``value`` as ``size`` finite Python floats (fast path for (size,) arrays)."""
    if isinstance(value, np.ndarray):
        if value.shape != (size,):
            raise ShapeError(name, value, f"shape ({size},), got shape {value.shape}")
        out = value.tolist()
    else:
        try:
            out = [float(v) for v in value]  # type: ignore[union-attr]
        except (TypeError, ValueError) as exc:
            raise ConfigurationError(name, value, f"a numeric sequence of length {size}") from exc
        if len(out) != size:
            raise ShapeError(name, value, f"shape ({size},), got length {len(out)}")
    if not (math.isfinite(sum(out)) or all(math.isfinite(v) for v in out)):  # a finite sum: finite entries
        raise ConfigurationError(name, value, "finite entries (no NaN or inf)")
    return out


def T(phi: object) -> np.ndarray:
    """T(phi) (3, 3): omega = T(phi) phi_dot (seed 001 eq 3), any frame the angles refer to.

    Args:
        phi: (3,) [rad] Euler angles [roll, pitch, yaw].
    """
    _, p, y = _floats("phi", phi, 3)
    cp, sp, cy, sy = math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array([[cy * cp, -sy, 0.0], [sy * cp, cy, 0.0], [-sp, 0.0, 1.0]])


def rotation(phi: object) -> np.ndarray:
    """R(phi) = Rz(yaw) Ry(pitch) Rx(roll) (3, 3) on Python floats: the per-cycle twin of
    :func:`coop_estimator.spatial.rpy_to_matrix` (same formula; equal up to the last bit of the
    trigonometric functions, which numpy and ``math`` may round differently).

    Args:
        phi: (3,) [rad] Euler angles [roll, pitch, yaw].
    """
    r, p, y = _floats("phi", phi, 3)
    return np.array(_rot(_trig(r, p, y))).reshape(3, 3)


def T_dot(phi: object, phi_dot: object) -> np.ndarray:
    """dT/dt (3, 3) along (phi, phi_dot): d/dt T(phi(t)) = dT/dpitch pitch_dot + dT/dyaw yaw_dot.

    Args:
        phi: (3,) [rad]; phi_dot: (3,) [rad/s].

    Returns:
        (3, 3) [1/s]. T does not depend on roll.
    """
    _, p, y = _floats("phi", phi, 3)
    _, pd, yd = _floats("phi_dot", phi_dot, 3)
    cp, sp, cy, sy = math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array([
        [-sy * cp * yd - cy * sp * pd, -cy * yd, 0.0],
        [cy * cp * yd - sy * sp * pd, -sy * yd, 0.0],
        [-cp * pd, 0.0, 0.0],
    ])


def T_inv(phi: object, min_cos_pitch: float = MIN_COS_PITCH) -> np.ndarray:
    """T(phi)^-1 (3, 3) in closed form: phi_dot = T^-1 omega.

    Args:
        phi: (3,) [rad].
        min_cos_pitch: singularity guard (> 0).

    Raises:
        NumericalError: |cos(pitch)| < ``min_cos_pitch`` (pitch at +-pi/2: representation
            singularity of the x-y-z Euler angles; roll and yaw rates are then undefined).
    """
    _, p, y = _floats("phi", phi, 3)
    cp, sp, cy, sy = math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    if abs(cp) < min_cos_pitch:
        raise NumericalError(
            f"T_inv: pitch = {p:.9g} rad is within {min_cos_pitch:g} (in cos) of +-pi/2, the singularity "
            "of the roll-pitch-yaw angles; Euler rates are undefined there")
    return np.array([[cy / cp, sy / cp, 0.0], [-sy, cy, 0.0], [cy * sp / cp, sy * sp / cp, 1.0]])


def T_A(phi: object) -> np.ndarray:
    """T_A(phi) = blkdiag(I3, T(phi)) (6, 6): twist = T_A x_dot, gamma = T_A^T h (seed 001 eq 3)."""
    out = np.eye(6)
    out[3:, 3:] = T(phi)
    return out


def generalized_to_twist(phi: object, x_dot: object) -> np.ndarray:
    """[v; omega] = T_A(phi) x_dot: (6,) [m/s, rad/s] from x_dot = [p_dot; phi_dot] (6,)."""
    xd = np.array(_floats("x_dot", x_dot, 6))
    xd[3:] = T(phi) @ xd[3:]
    return xd


def twist_to_generalized(phi: object, twist: object, min_cos_pitch: float = MIN_COS_PITCH) -> np.ndarray:
    """x_dot = T_A(phi)^-1 [v; omega]: (6,) [m/s, rad/s]. Raises NumericalError at pitch = +-pi/2."""
    out = np.array(_floats("twist", twist, 6))
    out[3:] = T_inv(phi, min_cos_pitch) @ out[3:]
    return out


def generalized_to_twist_acc(phi: object, x_dot: object, x_ddot: object) -> np.ndarray:
    """[a; alpha] = T_A x_ddot + [0; T_dot phi_dot] (6,) [m/s^2, rad/s^2].

    Args:
        phi: (3,) [rad]; x_dot: (6,) generalized velocity; x_ddot: (6,) generalized acceleration.
    """
    phi_dot = _floats("x_dot", x_dot, 6)[3:]
    out = np.array(_floats("x_ddot", x_ddot, 6))
    out[3:] = T(phi) @ out[3:] + T_dot(phi, phi_dot) @ np.array(phi_dot)
    return out


def twist_acc_to_generalized_acc(phi: object, x_dot: object, twist_acc: object,
                                 min_cos_pitch: float = MIN_COS_PITCH) -> np.ndarray:
    """x_ddot = [a; T^-1 (alpha - T_dot phi_dot)] (6,): the inverse of :func:`generalized_to_twist_acc`.

    Args:
        phi: (3,) [rad]; x_dot: (6,) generalized velocity (Euler rates in x_dot[3:]);
        twist_acc: (6,) [a; alpha] [m/s^2, rad/s^2].
    """
    phi_dot = _floats("x_dot", x_dot, 6)[3:]
    out = np.array(_floats("twist_acc", twist_acc, 6))
    out[3:] = T_inv(phi, min_cos_pitch) @ (out[3:] - T_dot(phi, phi_dot) @ np.array(phi_dot))
    return out


def pose_difference(x_a: np.ndarray, x_b: np.ndarray) -> np.ndarray:
    """x_a - x_b (6,) with the Euler-angle part wrapped to [-pi, pi) (conventions.md)."""
    d = np.subtract(x_a, x_b)
    d[3:] = wrap_angle(d[3:])
    return d


# ------------------------------------------------------------------------------------------------
# Scalar kernels (package-internal): the same formulas on Python floats, for the per-cycle code
# paths (closed chain, frames), where a dozen 3-vector numpy calls would cost more than the math.
# A rotation is a row-major 9-tuple, a vector a 3-tuple; trig = (cr, sr, cp, sp, cy, sy).

Trig = tuple[float, float, float, float, float, float]
Mat9 = tuple[float, float, float, float, float, float, float, float, float]
Vec3 = tuple[float, float, float]


def _trig(r: float, p: float, y: float) -> Trig:
    return math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)


def _rot(t: Trig) -> Mat9:
    """R = Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr, cp, sp, cy, sy = t
    return (cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr,
            sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr,
            -sp, cp * sr, cp * cr)


def _mv(R: Mat9, v: Vec3) -> Vec3:
    """R v."""
    x, y, z = v
    return (R[0] * x + R[1] * y + R[2] * z, R[3] * x + R[4] * y + R[5] * z, R[6] * x + R[7] * y + R[8] * z)


def _mm(A: Mat9, B: Mat9) -> Mat9:
    """A B."""
    a0, a1, a2, a3, a4, a5, a6, a7, a8 = A
    b0, b1, b2, b3, b4, b5, b6, b7, b8 = B
    return (a0 * b0 + a1 * b3 + a2 * b6, a0 * b1 + a1 * b4 + a2 * b7, a0 * b2 + a1 * b5 + a2 * b8,
            a3 * b0 + a4 * b3 + a5 * b6, a3 * b1 + a4 * b4 + a5 * b7, a3 * b2 + a4 * b5 + a5 * b8,
            a6 * b0 + a7 * b3 + a8 * b6, a6 * b1 + a7 * b4 + a8 * b7, a6 * b2 + a7 * b5 + a8 * b8)


def _cross(a: Vec3, b: Vec3) -> Vec3:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _omega(t: Trig, rates: Vec3) -> Vec3:
    """T(phi) phi_dot."""
    _, _, cp, sp, cy, sy = t
    rd, pd, yd = rates
    return (cy * cp * rd - sy * pd, sy * cp * rd + cy * pd, yd - sp * rd)


def _T_dot_rates(t: Trig, rates: Vec3) -> Vec3:
    """T_dot(phi, phi_dot) phi_dot."""
    _, _, cp, sp, cy, sy = t
    rd, pd, yd = rates
    return ((-sy * cp * yd - cy * sp * pd) * rd - cy * yd * pd,
            (cy * cp * yd - sy * sp * pd) * rd - sy * yd * pd,
            -cp * pd * rd)


def _rates(t: Trig, w: Vec3, pitch: float, min_cos_pitch: float = MIN_COS_PITCH) -> Vec3:
    """T(phi)^-1 omega (raises NumericalError at pitch = +-pi/2, like :func:`T_inv`)."""
    _, _, cp, sp, cy, sy = t
    if abs(cp) < min_cos_pitch:
        raise NumericalError(
            f"T_inv: pitch = {pitch:.9g} rad is within {min_cos_pitch:g} (in cos) of +-pi/2, the singularity "
            "of the roll-pitch-yaw angles; Euler rates are undefined there")
    rd = (cy * w[0] + sy * w[1]) / cp
    return (rd, -sy * w[0] + cy * w[1], w[2] + sp * rd)


def _angles(R: Mat9, reference: Vec3 | None) -> Vec3:
    """phi(R), as :func:`coop_estimator.spatial.matrix_to_rpy` (same branch rules)."""
    sp = -R[6]
    pitch = math.asin(min(1.0, max(-1.0, sp)))
    if abs(sp) < 1.0 - 1e-12:
        roll, yaw = math.atan2(R[7], R[8]), math.atan2(R[3], R[0])
    else:  # gimbal lock: only yaw -/+ roll is defined; put it all in yaw
        roll, yaw = 0.0, math.atan2(-R[1], R[4])
    if reference is not None:
        roll = reference[0] + _wrap(roll - reference[0])
        yaw = reference[2] + _wrap(yaw - reference[2])
    return roll, pitch, yaw


def _wrap(a: float) -> float:
    """a wrapped to [-pi, pi)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi
