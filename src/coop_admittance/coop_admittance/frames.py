"""World <-> base-frame transforms of one robot (seed 001, section VI).

The admittance filters work in ``world`` (robot 0's base). Robot k's references are sent in its
own base frame ``base_k`` using the *nominal* calibration ``T_world_base_k`` (configuration; the
simulation may place the true base elsewhere). Both frames are inertial, so

* poses compose: ``T_base_x = T_world_base^-1 T_world_x``;
* twists, twist accelerations and wrenches only rotate: ``[R_base_world v; R_base_world omega]``
  (the moment point of a wrench and the reference point of a twist stay the same physical point);
* generalized velocities/accelerations ``[p_dot; phi_dot]`` go through the twist:
  ``x_dot_base = T_A(phi_base)^-1 blkdiag(R, R) T_A(phi_world) x_dot_world`` (and likewise for
  accelerations with the ``T_dot`` terms, see :mod:`coop_admittance.euler`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from coop_admittance.euler import (Mat9, Motion, Vec3, _angles, _floats, _mm, _mv, _omega, _rates, _rot,
                                   _T_dot_rates, _trig)
from coop_estimator.spatial import invert_transform
from coop_estimator.validation import as_transform, as_vector


@dataclass(frozen=True)
class BaseFrame:
    """Nominal pose of one robot base in world and the transforms it induces.

    Attributes:
        T_world_base: (4, 4) pose of ``base_k`` in ``world`` (read-only copy).
        T_base_world: (4, 4) its inverse (derived).
    """

    T_world_base: np.ndarray
    T_base_world: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        T = as_transform("T_world_base", self.T_world_base)
        T.setflags(write=False)
        Ti = invert_transform(T)
        Ti.setflags(write=False)
        object.__setattr__(self, "T_world_base", T)
        object.__setattr__(self, "T_base_world", Ti)
        object.__setattr__(self, "_R_wb", tuple(T[:3, :3].ravel().tolist()))
        object.__setattr__(self, "_t_wb", tuple(T[:3, 3].tolist()))
        object.__setattr__(self, "_R_bw", tuple(Ti[:3, :3].ravel().tolist()))
        object.__setattr__(self, "_t_bw", tuple(Ti[:3, 3].tolist()))

    # --------------------------------------------------------------------------- poses
    def pose_to_base(self, T_world_x: object) -> np.ndarray:
        """T_base_x (4, 4) from T_world_x (4, 4)."""
        return self.T_base_world @ as_transform("T_world_x", T_world_x)

    def pose_to_world(self, T_base_x: object) -> np.ndarray:
        """T_world_x (4, 4) from T_base_x (4, 4)."""
        return self.T_world_base @ as_transform("T_base_x", T_base_x)

    def pose_vector_to_base(self, x_world: object, phi_reference: object | None = None) -> np.ndarray:
        """x_base = [p; phi] (6,) [m, rad] from x_world (6,); angles continuous near ``phi_reference``."""
        return self._pose_vector(self.T_base_world, as_vector("x_world", x_world, 6), phi_reference)

    def pose_vector_to_world(self, x_base: object, phi_reference: object | None = None) -> np.ndarray:
        """x_world (6,) from x_base (6,); angles continuous near ``phi_reference``."""
        return self._pose_vector(self.T_world_base, as_vector("x_base", x_base, 6), phi_reference)

    # --------------------------------------------------------------------------- 6-vectors
    def twist_to_base(self, twist_world: object) -> np.ndarray:
        """[v; omega] (6,) [m/s, rad/s] (or a twist acceleration) rotated from world axes to base axes."""
        return _rotate6(self.T_base_world[:3, :3], as_vector("twist_world", twist_world, 6))

    def twist_to_world(self, twist_base: object) -> np.ndarray:
        """[v; omega] (6,) (or a twist acceleration) rotated from base axes to world axes."""
        return _rotate6(self.T_world_base[:3, :3], as_vector("twist_base", twist_base, 6))

    def wrench_to_base(self, h_world: object) -> np.ndarray:
        """[f; mu] (6,) [N, N m] in base axes; same moment point."""
        return _rotate6(self.T_base_world[:3, :3], as_vector("h_world", h_world, 6))

    def wrench_to_world(self, h_base: object) -> np.ndarray:
        """[f; mu] (6,) [N, N m] in world axes; same moment point."""
        return _rotate6(self.T_world_base[:3, :3], as_vector("h_base", h_base, 6))

    # --------------------------------------------------------------------------- motions
    def motion_to_base(self, x: object, x_dot: object, x_ddot: object,
                       phi_reference: object | None = None) -> Motion:
        """A world :class:`Motion` (Euler coordinates) expressed in the base frame.

        Args:
            x, x_dot, x_ddot: (6,) pose [m, rad], generalized velocity, acceleration in world.
            phi_reference: optional (3,) [rad] branch reference for the base-frame angles.

        Raises:
            NumericalError: the base-frame pitch is at +-pi/2.
        """
        return self._motion(self.T_base_world, x, x_dot, x_ddot, phi_reference)

    def motion_to_world(self, x: object, x_dot: object, x_ddot: object,
                        phi_reference: object | None = None) -> Motion:
        """A base-frame :class:`Motion` expressed in world (inverse of :meth:`motion_to_base`)."""
        return self._motion(self.T_world_base, x, x_dot, x_ddot, phi_reference)

    def twist_motion_to_base(self, x: object, x_dot: object) -> tuple[np.ndarray, np.ndarray]:
        """(T_base_x (4, 4), twist_base (6,)) from a world pose and generalized velocity.

        The form the CLIK takes: pose matrix and twist feed-forward [v; omega] in base axes.
        """
        R_ref, p_ref, twist = self.twist_motion_floats(_floats("x", x, 6), _floats("x_dot", x_dot, 6))
        r0, r1, r2, r3, r4, r5, r6, r7, r8 = R_ref
        p0, p1, p2 = p_ref
        T = np.array([[r0, r1, r2, p0], [r3, r4, r5, p1], [r6, r7, r8, p2], [0.0, 0.0, 0.0, 1.0]])
        return T, np.array(twist)

    def twist_motion_floats(self, x: Sequence[float],
                            x_dot: Sequence[float]) -> tuple[Mat9, Vec3, tuple[float, ...]]:
        """:meth:`twist_motion_to_base` on Python floats (the controller's per-cycle path): a world
        pose and generalized velocity as six finite floats each (not re-validated) ->
        (R_base_x row-major 9-tuple, p_base_x 3-tuple [m], twist [v; omega] 6-tuple, base axes)."""
        px, py, pz, r, p, y = x
        xd = x_dot
        t = _trig(r, p, y)
        R = self._R_bw
        p0, p1, p2 = _mv(R, (px, py, pz))
        t0, t1, t2 = self._t_bw
        twist = _mv(R, (xd[0], xd[1], xd[2])) + _mv(R, _omega(t, (xd[3], xd[4], xd[5])))
        return _mm(R, _rot(t)), (p0 + t0, p1 + t1, p2 + t2), twist

    # --------------------------------------------------------------------------- internals
    @staticmethod
    def _pose_vector(T_ab: np.ndarray, x_b: np.ndarray, phi_reference: object | None) -> np.ndarray:
        ref = None if phi_reference is None else tuple(_floats("phi_reference", phi_reference, 3))
        R = tuple(T_ab[:3, :3].ravel().tolist())
        p = _mv(R, tuple(x_b[:3].tolist()))
        t = T_ab[:3, 3]
        return np.array((p[0] + t[0], p[1] + t[1], p[2] + t[2]) + _angles(_mm(R, _rot(_trig(*x_b[3:].tolist()))), ref))

    def _motion(self, T_ab: np.ndarray, x: object, x_dot: object, x_ddot: object,
                phi_reference: object | None) -> Motion:
        """A motion in frame b expressed in frame a (both inertial): poses compose, twists rotate."""
        xb = _floats("x", x, 6)
        xdb = _floats("x_dot", x_dot, 6)
        xddb = _floats("x_ddot", x_ddot, 6)
        ref = None if phi_reference is None else tuple(_floats("phi_reference", phi_reference, 3))
        R = self._R_bw if T_ab is self.T_base_world else self._R_wb
        t_ab = self._t_bw if T_ab is self.T_base_world else self._t_wb
        t_b = _trig(xb[3], xb[4], xb[5])
        phid_b = (xdb[3], xdb[4], xdb[5])
        pa = _mv(R, (xb[0], xb[1], xb[2]))
        phi_a = _angles(_mm(R, _rot(t_b)), ref)
        t_a = _trig(*phi_a)
        omega = _mv(R, _omega(t_b, phid_b))                        # omega_a = R omega_b
        td = _T_dot_rates(t_b, phid_b)
        tw = _omega(t_b, (xddb[3], xddb[4], xddb[5]))
        alpha = _mv(R, (td[0] + tw[0], td[1] + tw[1], td[2] + tw[2]))  # alpha_a = R alpha_b
        phid_a = _rates(t_a, omega, phi_a[1])                      # T^-1(phi_a) omega_a
        tk = _T_dot_rates(t_a, phid_a)
        phidd_a = _rates(t_a, (alpha[0] - tk[0], alpha[1] - tk[1], alpha[2] - tk[2]), phi_a[1])
        out = np.array([
            (pa[0] + t_ab[0], pa[1] + t_ab[1], pa[2] + t_ab[2]) + phi_a,
            _mv(R, (xdb[0], xdb[1], xdb[2])) + phid_a,
            _mv(R, (xddb[0], xddb[1], xddb[2])) + phidd_a,
        ])
        return Motion(out[0], out[1], out[2])


def _rotate6(R: np.ndarray, v: np.ndarray) -> np.ndarray:
    """[R v[:3]; R v[3:]] (6,)."""
    out = np.empty(6)
    out[:3] = R @ v[:3]
    out[3:] = R @ v[3:]
    return out
