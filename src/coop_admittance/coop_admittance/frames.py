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

import numpy as np

from coop_admittance import euler
from coop_admittance.euler import Motion
from coop_estimator.spatial import invert_transform, matrix_to_rpy, rpy_to_matrix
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
        x = as_vector("x", x, 6)
        tw = euler.generalized_to_twist(x[3:], as_vector("x_dot", x_dot, 6))
        T_wx = np.eye(4)
        T_wx[:3, :3] = rpy_to_matrix(x[3:])
        T_wx[:3, 3] = x[:3]
        return self.T_base_world @ T_wx, _rotate6(self.T_base_world[:3, :3], tw)

    # --------------------------------------------------------------------------- internals
    @staticmethod
    def _pose_vector(T_ab: np.ndarray, x_b: np.ndarray, phi_reference: object | None) -> np.ndarray:
        ref = None if phi_reference is None else as_vector("phi_reference", phi_reference, 3)
        R = T_ab[:3, :3]
        out = np.empty(6)
        out[:3] = R @ x_b[:3] + T_ab[:3, 3]
        out[3:] = matrix_to_rpy(R @ rpy_to_matrix(x_b[3:]), ref)
        return out

    def _motion(self, T_ab: np.ndarray, x: object, x_dot: object, x_ddot: object,
                phi_reference: object | None) -> Motion:
        x_b = as_vector("x", x, 6)
        xd_b = as_vector("x_dot", x_dot, 6)
        xdd_b = as_vector("x_ddot", x_ddot, 6)
        R = T_ab[:3, :3]
        x_a = self._pose_vector(T_ab, x_b, phi_reference)
        tw = _rotate6(R, euler.generalized_to_twist(x_b[3:], xd_b))
        acc = _rotate6(R, euler.generalized_to_twist_acc(x_b[3:], xd_b, xdd_b))
        xd_a = euler.twist_to_generalized(x_a[3:], tw)
        xdd_a = euler.twist_acc_to_generalized_acc(x_a[3:], xd_a, acc)
        return Motion(x_a, xd_a, xdd_a)


def _rotate6(R: np.ndarray, v: np.ndarray) -> np.ndarray:
    """[R v[:3]; R v[3:]] (6,)."""
    out = np.empty(6)
    out[:3] = R @ v[:3]
    out[3:] = R @ v[3:]
    return out
