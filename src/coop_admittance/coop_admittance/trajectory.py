"""Desired object trajectories x(t), x_dot(t), x_ddot(t) in world Euler coordinates.

* :class:`ArcTrajectory`: the CoM moves along a circular arc of ``radius`` and signed ``sweep``
  angle about a plane normal ``axis`` through the centre ``c = p_start + radius u``
  (``u`` = unit ``centre_direction``, perpendicular to ``axis``), while the orientation turns by
  ``rotation`` about world z; hold, move, hold. Seed 001 (sec. VI): radius 0.3 m, sweep pi/8,
  rotation pi/8, 2 s still + 15 s motion + 3 s still (:func:`seed001_arc`). Seed 000 (eq 25):
  the full circle, r = 0.25 m in a plane, 50 s, fixed orientation (:func:`seed000_circle`; the
  paper's constant angular rate is replaced by a smooth start and stop).
* :class:`ConstantPose`.

Time law. With ``tau = (t - t_hold_start) / duration`` clipped to [0, 1], the path parameter is
``s(tau)``: ``"septic"`` (default) ``35 tau^4 - 84 tau^5 + 70 tau^6 - 20 tau^7`` has zero velocity,
acceleration and jerk at both ends (continuous jerk, kind to the CLIK's jerk limit);
``"quintic"`` ``10 tau^3 - 15 tau^4 + 6 tau^5`` has zero velocity and acceleration (continuous
acceleration, jerk steps). Peak ds/dtau: 2.1875 (septic), 1.875 (quintic).

Geometry. With ``d0 = p_start - c`` and ``alpha = sweep s``,
``p = c + cos(alpha) d0 + sin(alpha) (n x d0)``; its derivatives follow with ``alpha_dot = sweep s_dot``.
A rotation about world z adds to the yaw angle exactly (``Rz(a) Rz(yaw) Ry Rx = Rz(yaw + a) Ry Rx``),
so ``phi = phi_start + [0, 0, rotation s]``.

Calling a trajectory with a float returns (6,) arrays; with an (n,) array of times, (n, 6) arrays.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from coop_admittance.euler import Motion
from coop_estimator.errors import ConfigurationError
from coop_estimator.validation import as_positive, as_vector

_PROFILES = ("septic", "quintic")


def time_law(tau: np.ndarray, profile: str = "septic") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """s(tau), ds/dtau, d2s/dtau2 for tau in [0, 1] (values outside are clipped: holds)."""
    t = np.clip(tau, 0.0, 1.0)
    if profile == "septic":
        s = t**4 * (35.0 + t * (-84.0 + t * (70.0 - 20.0 * t)))
        ds = t**3 * (140.0 + t * (-420.0 + t * (420.0 - 140.0 * t)))
        dds = t**2 * (420.0 + t * (-1680.0 + t * (2100.0 - 840.0 * t)))
    elif profile == "quintic":
        s = t**3 * (10.0 + t * (-15.0 + 6.0 * t))
        ds = t**2 * (30.0 + t * (-60.0 + 30.0 * t))
        dds = t * (60.0 + t * (-180.0 + 120.0 * t))
    else:
        raise ConfigurationError("profile", profile, f"one of {_PROFILES}")
    return s, ds, dds


def _unit(name: str, value: object) -> np.ndarray:
    v = as_vector(name, value, 3)
    n = float(np.linalg.norm(v))
    if n < 1e-12:
        raise ConfigurationError(name, value, "a non-zero 3-vector")
    return v / n


@dataclass(frozen=True)
class ArcTrajectory:
    """Hold, circular arc with a smooth time law and a yaw rotation, hold (see the module docstring).

    Attributes:
        start: (6,) [m, rad] start pose [p; phi], world.
        centre_direction: (3,) direction from the start point to the arc centre (normalised;
            perpendicular to ``axis``).
        radius: [m] > 0.
        sweep: [rad] signed arc angle about ``axis`` (right-hand rule).
        rotation: [rad] signed rotation of the orientation about world z over the motion.
        t_hold_start, duration, t_hold_end: [s] still before (>= 0), motion (> 0), still after (>= 0).
        axis: (3,) plane normal (normalised), default world z.
        profile: ``"septic"`` or ``"quintic"``.
    """

    start: np.ndarray
    centre_direction: np.ndarray
    radius: float
    sweep: float
    rotation: float = 0.0
    t_hold_start: float = 0.0
    duration: float = 1.0
    t_hold_end: float = 0.0
    axis: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))
    profile: str = "septic"

    def __post_init__(self) -> None:
        start = as_vector("start", self.start, 6, freeze=True)
        axis = _unit("axis", self.axis)
        u = _unit("centre_direction", self.centre_direction)
        if abs(float(u @ axis)) > 1e-6:
            raise ConfigurationError("centre_direction", self.centre_direction,
                                     f"a direction perpendicular to axis = {axis.tolist()}")
        if self.profile not in _PROFILES:
            raise ConfigurationError("profile", self.profile, f"one of {_PROFILES}")
        for name in ("sweep", "rotation"):
            value = float(as_vector(name, [getattr(self, name)], 1)[0])
            object.__setattr__(self, name, value)
        object.__setattr__(self, "radius", as_positive("radius", self.radius))
        object.__setattr__(self, "duration", as_positive("duration", self.duration))
        for name in ("t_hold_start", "t_hold_end"):
            object.__setattr__(self, name, as_positive(name, getattr(self, name), allow_zero=True))
        axis.setflags(write=False)
        u.setflags(write=False)
        object.__setattr__(self, "start", start)
        object.__setattr__(self, "axis", axis)
        object.__setattr__(self, "centre_direction", u)
        d0 = -self.radius * u                              # from the centre to the start point
        object.__setattr__(self, "_c", tuple((start[:3] + self.radius * u).tolist()))
        object.__setattr__(self, "_d0", tuple(d0.tolist()))
        object.__setattr__(self, "_b", tuple(np.cross(axis, d0).tolist()))
        object.__setattr__(self, "_phi0", tuple(start[3:].tolist()))

    @property
    def centre(self) -> np.ndarray:
        """c (3,) [m], world: the arc centre."""
        return self.start[:3] + self.radius * self.centre_direction

    @property
    def total_duration(self) -> float:
        """[s] hold + motion + hold."""
        return self.t_hold_start + self.duration + self.t_hold_end

    def __call__(self, t: float | np.ndarray) -> Motion:
        """(x, x_dot, x_ddot) at time(s) t [s] (0 = start of the first hold), world Euler."""
        if type(t) is float or isinstance(t, (int, np.floating)):
            return self._at(float(t))
        tt = np.asarray(t, dtype=float)
        if not np.all(np.isfinite(tt)):
            raise ConfigurationError("t", t, "finite time(s) [s]")
        scalar = tt.ndim == 0
        tt = np.atleast_1d(tt)
        s, ds, dds = time_law((tt - self.t_hold_start) / self.duration, self.profile)
        ds = ds / self.duration
        dds = dds / self.duration**2
        d0 = -self.radius * self.centre_direction
        b = np.cross(self.axis, d0)
        a = self.sweep * s
        ad, add = self.sweep * ds, self.sweep * dds
        ca, sa = np.cos(a)[:, None], np.sin(a)[:, None]
        tangent = -sa * d0 + ca * b        # d p / d alpha
        normal = -ca * d0 - sa * b         # d2 p / d alpha2
        n = tt.shape[0]
        x, xd, xdd = np.empty((n, 6)), np.zeros((n, 6)), np.zeros((n, 6))
        x[:, :3] = self.centre + ca * d0 + sa * b
        xd[:, :3] = ad[:, None] * tangent
        xdd[:, :3] = add[:, None] * tangent + (ad * ad)[:, None] * normal
        x[:, 3:] = self.start[3:]
        x[:, 5] += self.rotation * s       # rotation about world z = yaw increment
        xd[:, 5] = self.rotation * ds
        xdd[:, 5] = self.rotation * dds
        if scalar:
            return Motion(x[0], xd[0], xdd[0])
        return Motion(x, xd, xdd)

    def _at(self, t: float) -> Motion:
        """The same formulas for one time on Python floats (the per-cycle path, ~6 us)."""
        if not math.isfinite(t):
            raise ConfigurationError("t", t, "finite time(s) [s]")
        tau = min(1.0, max(0.0, (t - self.t_hold_start) / self.duration))
        s, ds, dds = _time_law_scalar(tau, self.profile)
        ds /= self.duration
        dds /= self.duration * self.duration
        a, ad, add = self.sweep * s, self.sweep * ds, self.sweep * dds
        ca, sa = math.cos(a), math.sin(a)
        (c0, c1, c2), (d0, d1, d2), (b0, b1, b2) = self._c, self._d0, self._b
        t0, t1, t2 = -sa * d0 + ca * b0, -sa * d1 + ca * b1, -sa * d2 + ca * b2   # d p / d alpha
        n0, n1, n2 = -ca * d0 - sa * b0, -ca * d1 - sa * b1, -ca * d2 - sa * b2   # d2 p / d alpha2
        r, p, y = self._phi0
        ad2 = ad * ad
        out = np.array([
            (c0 + ca * d0 + sa * b0, c1 + ca * d1 + sa * b1, c2 + ca * d2 + sa * b2, r, p, y + self.rotation * s),
            (ad * t0, ad * t1, ad * t2, 0.0, 0.0, self.rotation * ds),
            (add * t0 + ad2 * n0, add * t1 + ad2 * n1, add * t2 + ad2 * n2, 0.0, 0.0, self.rotation * dds),
        ])
        return Motion(out[0], out[1], out[2])


def _time_law_scalar(tau: float, profile: str) -> tuple[float, float, float]:
    """:func:`time_law` for one tau already in [0, 1]."""
    t = tau
    if profile == "septic":
        t2 = t * t
        return (t2 * t2 * (35.0 + t * (-84.0 + t * (70.0 - 20.0 * t))),
                t2 * t * (140.0 + t * (-420.0 + t * (420.0 - 140.0 * t))),
                t2 * (420.0 + t * (-1680.0 + t * (2100.0 - 840.0 * t))))
    return (t * t * t * (10.0 + t * (-15.0 + 6.0 * t)),
            t * t * (30.0 + t * (-60.0 + 30.0 * t)),
            t * (60.0 + t * (-180.0 + 120.0 * t)))


@dataclass(frozen=True)
class ConstantPose:
    """x(t) = pose, zero velocity and acceleration.

    Attributes:
        pose: (6,) [m, rad] world.
    """

    pose: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "pose", as_vector("pose", self.pose, 6, freeze=True))

    def __call__(self, t: float | np.ndarray) -> Motion:
        """(pose, 0, 0): (6,) arrays for a float t, (n, 6) for an (n,) array."""
        tt = np.asarray(t, dtype=float)
        if tt.ndim == 0:
            return Motion(self.pose.copy(), np.zeros(6), np.zeros(6))
        n = tt.shape[0]
        return Motion(np.tile(self.pose, (n, 1)), np.zeros((n, 6)), np.zeros((n, 6)))


def seed001_arc(start: object, centre_direction: object, sweep_sign: float = 1.0,
                profile: str = "septic") -> ArcTrajectory:
    """Seed 001's task: arc r = 0.3 m, sweep pi/8, rotation pi/8 about z, 2 s + 15 s + 3 s.

    Args:
        start: (6,) start pose of the object CoM, world.
        centre_direction: (3,) horizontal direction from the CoM to the arc centre.
        sweep_sign: +1 (counter-clockwise about +z, rotation likewise) or -1.
    """
    if sweep_sign not in (1.0, -1.0):
        raise ConfigurationError("sweep_sign", sweep_sign, "+1 or -1")
    return ArcTrajectory(start=start, centre_direction=centre_direction, radius=0.3,
                         sweep=sweep_sign * np.pi / 8, rotation=sweep_sign * np.pi / 8,
                         t_hold_start=2.0, duration=15.0, t_hold_end=3.0, profile=profile)


def seed000_circle(start: object, centre_direction: object, axis: object = (0.0, 0.0, 1.0),
                   profile: str = "septic") -> ArcTrajectory:
    """Seed 000 eq 25: full circle r = 0.25 m in the plane normal to ``axis``, 50 s, fixed orientation."""
    return ArcTrajectory(start=start, centre_direction=centre_direction, radius=0.25, sweep=2 * np.pi,
                         rotation=0.0, t_hold_start=0.0, duration=50.0, t_hold_end=0.0, axis=axis,
                         profile=profile)
