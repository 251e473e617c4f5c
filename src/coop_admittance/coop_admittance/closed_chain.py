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

The per-cycle path is written on Python floats (the scalar kernels of :mod:`coop_admittance.euler`):
the same formulas, about 4x cheaper than a dozen 3-vector numpy calls.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from coop_admittance.euler import (Motion, _angles, _cross, _floats, _mm, _mv, _omega, _rates, _rot,
                                   _T_dot_rates, _trig)
from coop_estimator.spatial import invert_transform
from coop_estimator.validation import as_transform

Vec6 = tuple[float, float, float, float, float, float]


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
        object.__setattr__(self, "_p", tuple(p.tolist()))
        object.__setattr__(self, "_R", tuple(R.ravel().tolist()))

    def virtual_stick(self, phi_o: object) -> np.ndarray:
        """r_k = R(phi_o) p_obj_ee (3,) [m], world frame: from the object CoM to the grasp point (eq 5)."""
        return np.array(_mv(_rot(_trig(*_floats("phi_o", phi_o, 3))), self._p))

    def ee_pose(self, x_o: object, phi_reference: object | None = None) -> np.ndarray:
        """x_k = [p_o + r_k; phi(R_o R_obj_ee)] (6,) [m, rad], world (eq 10, first and fourth rows).

        Args:
            x_o: (6,) object pose [p_o; phi_o], world.
            phi_reference: optional (3,) angles [rad] the result's roll/yaw branch is kept near.
        """
        px, py, pz, r, p, y = _floats("x_o", x_o, 6)
        ref = None if phi_reference is None else tuple(_floats("phi_reference", phi_reference, 3))
        R_o = _rot(_trig(r, p, y))
        rx, ry, rz = _mv(R_o, self._p)
        return np.array((px + rx, py + ry, pz + rz) + _angles(_mm(R_o, self._R), ref))

    def ee_motion(self, x_o: object, x_o_dot: object, x_o_ddot: object,
                  phi_reference: object | None = None) -> Motion:
        """End-effector pose, generalized velocity and acceleration from the object's (eq 10).

        Args:
            x_o: (6,) [m, rad] object pose [p_o; phi_o], world.
            x_o_dot: (6,) [m/s, rad/s] object generalized velocity [p_o_dot; phi_o_dot].
            x_o_ddot: (6,) [m/s^2, rad/s^2] object generalized acceleration.
            phi_reference: optional (3,) [rad] branch reference for phi_k (previous sample).

        Returns:
            :class:`Motion` of end effector k, world, Euler coordinates (new arrays).

        Raises:
            NumericalError: phi_k at pitch = +-pi/2 (T^-1 undefined).
        """
        x = _floats("x_o", x_o, 6)
        xd = _floats("x_o_dot", x_o_dot, 6)
        xdd = _floats("x_o_ddot", x_o_ddot, 6)
        ref = None if phi_reference is None else tuple(_floats("phi_reference", phi_reference, 3))
        out = np.array(self.ee_motion_floats(x, xd, xdd, ref))
        return Motion(out[0], out[1], out[2])

    def ee_motion_floats(self, x: Sequence[float], xd: Sequence[float], xdd: Sequence[float],
                         ref: Sequence[float] | None) -> tuple[Vec6, Vec6, Vec6]:
        """:meth:`ee_motion` on Python floats (the controller's per-cycle path): the object motion
        as three sequences of six finite floats and the branch reference as three floats or
        ``None``, not re-validated. Returns (x_k, x_k', x_k'') as 6-tuples, world (eq 10)."""
        t_o = _trig(x[3], x[4], x[5])
        R_o = _rot(t_o)
        phid_o = (xd[3], xd[4], xd[5])
        omega = _omega(t_o, phid_o)                                  # omega_o = T(phi_o) phi_o_dot
        td = _T_dot_rates(t_o, phid_o)
        tw = _omega(t_o, (xdd[3], xdd[4], xdd[5]))
        alpha = (td[0] + tw[0], td[1] + tw[1], td[2] + tw[2])       # T_dot phi_dot + T phi_ddot
        r = _mv(R_o, self._p)                                        # virtual stick r_k (eq 5)
        w_r = _cross(omega, r)                                       # -S(r) T phi_dot
        a_r = _cross(alpha, r)                                       # -S(r) (T_dot phi_dot + T phi_ddot)
        w_w_r = _cross(omega, w_r)                                   # -S(T phi_dot) S(r) T phi_dot
        phi_k = _angles(_mm(R_o, self._R), ref)                      # eq 10, phi_k = phi(R_o R_k^o)
        t_k = _trig(*phi_k)
        phid_k = _rates(t_k, omega, phi_k[1])                        # eq 10, T^-1(phi_k) T(phi_o) phi_o_dot
        tk = _T_dot_rates(t_k, phid_k)
        phidd_k = _rates(t_k, (alpha[0] - tk[0], alpha[1] - tk[1], alpha[2] - tk[2]), phi_k[1])  # eq 10
        return ((x[0] + r[0], x[1] + r[1], x[2] + r[2]) + phi_k,                                     # eq 10, p_k
                (xd[0] + w_r[0], xd[1] + w_r[1], xd[2] + w_r[2]) + phid_k,                          # p_k_dot
                (xdd[0] + a_r[0] + w_w_r[0], xdd[1] + a_r[1] + w_w_r[1], xdd[2] + a_r[2] + w_w_r[2]) + phidd_k)

    def object_pose(self, T_world_ee: object) -> np.ndarray:
        """T_world_obj (4, 4) from the end-effector pose: T_world_ee T_obj_ee^-1 (rigid grasp)."""
        return as_transform("T_world_ee", T_world_ee) @ invert_transform(self.T_obj_ee)
