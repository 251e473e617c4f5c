"""Closed-chain constraints of a rigid grasp (seed 001, section III-A, eq 10).

End effector k holds the object rigidly with the constant grasp offset ``T_obj_ee_k`` (pose of
``ee_k`` in the object frame ``obj`` at the centre of mass). Given the object motion in world
Euler coordinates, ``x_o = [p_o; phi_o]``, ``x_o_dot``, ``x_o_ddot``, the end effector's follows
from the *virtual stick* ``r_k = R_o p_obj_ee_k`` (world, from the CoM to the grasp point, eq 5):

    p_k       = p_o + r_k
    p_k_dot   = p_o_dot - S(r_k) T(phi_o) phi_o_dot                                   (= p_o_dot + omega_o x r_k)
    p_k_ddot  = p_o_ddot - S(r_k) T_dot(phi_o) phi_o_dot
                - S(T(phi_o) phi_o_dot) S(r_k) T(phi_o) phi_o_dot - S(r_k) T(phi_o) phi_o_ddot
    phi_k     = phi(R_o R_obj_ee_k)
    phi_k_dot = T^-1(phi_k) T(phi_o) phi_o_dot                                         (omega_k = omega_o)
    phi_k_ddot = T^-1(phi_k) T_dot(phi_o) phi_o_dot
                 + T^-1(phi_k) (T(phi_o) phi_o_ddot - T_dot(phi_k) phi_k_dot)             (eq 10)

``phi(.)`` is :func:`coop_estimator.spatial.matrix_to_rpy`; a ``phi_reference`` (normally the
previous sample's ``phi_k``) keeps roll and yaw on a continuous branch (no 2 pi jumps).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from coop_admittance import euler
from coop_admittance.euler import Motion
from coop_estimator.spatial import invert_transform, matrix_to_rpy, rpy_to_matrix, skew
from coop_estimator.validation import as_transform, as_vector


@dataclass(frozen=True)
class ClosedChain:
    """The rigid grasp of one end effector (seed 001 eq 10).

    Attributes:
        T_obj_ee: (4, 4) pose of the end-effector (grasp) frame in the object CoM frame; constant
            and known to every robot (read-only copy).
        p_obj_ee: (3,) [m] its translation (the virtual stick in object axes).
        R_obj_ee: (3, 3) its rotation.
    """

    T_obj_ee: np.ndarray
    p_obj_ee: np.ndarray = field(init=False, repr=False)
    R_obj_ee: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        T = as_transform("T_obj_ee", self.T_obj_ee)
        T.setflags(write=False)
        p = T[:3, 3].copy()
        R = T[:3, :3].copy()
        p.setflags(write=False)
        R.setflags(write=False)
        object.__setattr__(self, "T_obj_ee", T)
        object.__setattr__(self, "p_obj_ee", p)
        object.__setattr__(self, "R_obj_ee", R)

    def virtual_stick(self, phi_o: object) -> np.ndarray:
        """r_k = R(phi_o) p_obj_ee (3,) [m], world frame: from the object CoM to the grasp point (eq 5)."""
        return rpy_to_matrix(as_vector("phi_o", phi_o, 3)) @ self.p_obj_ee

    def ee_pose(self, x_o: object, phi_reference: object | None = None) -> np.ndarray:
        """x_k = [p_o + r_k; phi(R_o R_obj_ee)] (6,) [m, rad], world (eq 10, first and fourth rows).

        Args:
            x_o: (6,) object pose [p_o; phi_o], world.
            phi_reference: optional (3,) angles [rad] the result's roll/yaw branch is kept near.
        """
        x_o = as_vector("x_o", x_o, 6)
        ref = None if phi_reference is None else as_vector("phi_reference", phi_reference, 3)
        R_o = rpy_to_matrix(x_o[3:])
        out = np.empty(6)
        out[:3] = x_o[:3] + R_o @ self.p_obj_ee
        out[3:] = matrix_to_rpy(R_o @ self.R_obj_ee, ref)
        return out

    def ee_motion(self, x_o: object, x_o_dot: object, x_o_ddot: object,
                  phi_reference: object | None = None) -> Motion:
        """End-effector pose, generalized velocity and acceleration from the object's (eq 10).

        Args:
            x_o: (6,) [m, rad] object pose [p_o; phi_o], world.
            x_o_dot: (6,) [m/s, rad/s] object generalized velocity [p_o_dot; phi_o_dot].
            x_o_ddot: (6,) [m/s^2, rad/s^2] object generalized acceleration.
            phi_reference: optional (3,) [rad] branch reference for phi_k (previous sample).

        Returns:
            :class:`Motion` of end effector k, world, Euler coordinates.

        Raises:
            NumericalError: phi_k at pitch = +-pi/2 (T^-1 undefined).
        """
        x_o = as_vector("x_o", x_o, 6)
        xd_o = as_vector("x_o_dot", x_o_dot, 6)
        xdd_o = as_vector("x_o_ddot", x_o_ddot, 6)
        ref = None if phi_reference is None else as_vector("phi_reference", phi_reference, 3)
        phi_o, phid_o, phidd_o = x_o[3:], xd_o[3:], xdd_o[3:]
        R_o = rpy_to_matrix(phi_o)
        T_o = euler.T(phi_o)
        omega = T_o @ phid_o                                      # omega_o, world
        alpha = euler.T_dot(phi_o, phid_o) @ phid_o + T_o @ phidd_o  # omega_o_dot, world
        r = R_o @ self.p_obj_ee                                    # virtual stick r_k (eq 5)
        S_r = skew(r)
        x, xd, xdd = np.empty(6), np.empty(6), np.empty(6)
        x[:3] = x_o[:3] + r                                        # eq 10, p_k
        xd[:3] = xd_o[:3] - S_r @ omega                            # eq 10, p_k_dot
        xdd[:3] = xdd_o[:3] - S_r @ alpha - skew(omega) @ (S_r @ omega)  # eq 10, p_k_ddot
        phi_k = matrix_to_rpy(R_o @ self.R_obj_ee, ref)            # eq 10, phi_k
        T_k_inv = euler.T_inv(phi_k)
        phid_k = T_k_inv @ omega                                   # eq 10, phi_k_dot
        x[3:] = phi_k
        xd[3:] = phid_k
        xdd[3:] = T_k_inv @ (alpha - euler.T_dot(phi_k, phid_k) @ phid_k)  # eq 10, phi_k_ddot
        return Motion(x, xd, xdd)

    def object_pose(self, T_world_ee: object) -> np.ndarray:
        """T_world_obj (4, 4) from the end-effector pose: T_world_ee T_obj_ee^-1 (rigid grasp)."""
        return as_transform("T_world_ee", T_world_ee) @ invert_transform(self.T_obj_ee)
