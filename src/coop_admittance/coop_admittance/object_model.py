"""Rigid-object dynamics in Euler coordinates (seed 001 eq 3), used by the external filter.

The object frame ``obj`` sits at the centre of mass; the body inertia ``I_b`` (3, 3) is taken
about the CoM in ``obj`` axes, ``I_w = R I_b R^T`` in world. Pose ``x = [p; phi]`` (world,
Euler angles, conventions.md), ``omega = T(phi) phi_dot``. Gravity is ``-g e_z`` in world.

Derivation (principle of virtual power). The Newton-Euler equations of the object under the
robots' wrench ``h_o`` (about the CoM, world) and the wrench ``h_env`` it exerts on the
environment are

    m p_ddot + m g e_z = f_o - f_env,
    I_w omega_dot + omega x I_w omega = mu_o - mu_env.

The power of a wrench is ``h^T [v; omega] = (T_A^T h)^T x_dot``, so ``gamma = T_A^T h`` is the
generalized force dual to ``x_dot``. Substituting ``omega_dot = T phi_ddot + T_dot phi_dot`` and
multiplying the moment equation by ``T^T`` gives eq 3,
``M_o(x) x_ddot + C_o(x, x_dot) x_dot + g_o = gamma_o - gamma_env``, with

    M_o = blkdiag(m I3, T^T I_w T),
    C_o x_dot = [0; T^T (I_w T_dot phi_dot + omega x I_w omega)],
    g_o = [0, 0, m g, 0, 0, 0].

These are the Euler-Lagrange equations of ``L = 1/2 x_dot^T M_o x_dot - m g p_z`` (checked by
finite differences in the tests). The matrix factorisation used for ``C_o`` is
``C_rot = T^T I_w T_dot + T^T S(omega) I_w T``; with ``I_w_dot = S(omega) I_w - I_w S(omega)``
one gets ``M_dot - 2 C = (T_dot^T I_w T - T^T I_w T_dot) - T^T (S I_w + I_w S) T``, a
skew-symmetric matrix (passivity property).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple, Sequence

import numpy as np

from coop_admittance import euler
from coop_admittance.euler import Trig, _floats, _trig
from coop_estimator.errors import ConfigurationError
from coop_estimator.spatial import rpy_to_matrix, skew
from coop_estimator.validation import as_positive, as_spd_matrix, as_vector

#: Gravity magnitude [m/s^2] used across the project (RobotModel's default base gravity and
#: MuJoCo's default are 9.81 too, so simulated and modelled weights agree).
GRAVITY = 9.81


class ObjectTerms(NamedTuple):
    """Dynamic terms of eq 3 at one state (new arrays).

    Attributes:
        M: (6, 6) [kg, kg m^2] inertia matrix M_o(x), symmetric positive definite.
        c: (6,) [N, N m] C_o(x, x_dot) x_dot.
        g: (6,) [N] g_o.
        T: (3, 3) Euler rate matrix T(phi) at the same angles (for gamma = T_A^T h).
    """

    M: np.ndarray
    c: np.ndarray
    g: np.ndarray
    T: np.ndarray


@dataclass(frozen=True)
class ObjectModel:
    """A rigid object: mass, body inertia at the CoM, gravity.

    Attributes:
        mass: [kg] > 0.
        inertia_body: (3, 3) [kg m^2] symmetric positive definite inertia about the CoM, ``obj``
            axes, satisfying the triangle inequality of principal moments (read-only copy).
        gravity: [m/s^2] >= 0, magnitude of gravity along world -z.
    """

    mass: float
    inertia_body: np.ndarray
    gravity: float = GRAVITY

    def __post_init__(self) -> None:
        object.__setattr__(self, "mass", as_positive("mass", self.mass))
        object.__setattr__(self, "gravity", as_positive("gravity", self.gravity, allow_zero=True))
        inertia = as_spd_matrix("inertia_body", self.inertia_body, 3)
        principal = np.sort(np.linalg.eigvalsh(inertia))
        if principal[0] + principal[1] < principal[2] * (1.0 - 1e-9):
            raise ConfigurationError("inertia_body", self.inertia_body,
                                     "principal moments with I1 + I2 >= I3 (a physical rigid body)")
        inertia.setflags(write=False)
        object.__setattr__(self, "inertia_body", inertia)
        object.__setattr__(self, "_ib", tuple(tuple(row) for row in inertia.tolist()))

    # --------------------------------------------------------------------------- constructors
    @classmethod
    def box(cls, size: object, mass: float, gravity: float = GRAVITY) -> "ObjectModel":
        """Solid cuboid of edge lengths ``size = (a, b, c)`` [m] along obj x, y, z, mass [kg].

        I_b = m/12 diag(b^2 + c^2, a^2 + c^2, a^2 + b^2). Seed 001's board: ``box((0.90, 0.45, 0.006), 0.8)``.
        """
        a, b, c = as_vector("size", size, 3)
        if min(a, b, c) <= 0.0:
            raise ConfigurationError("size", size, "three edge lengths > 0 [m]")
        m = as_positive("mass", mass)
        return cls(m, np.diag([b * b + c * c, a * a + c * c, a * a + b * b]) * (m / 12.0), gravity)

    @classmethod
    def cylinder(cls, radius: float, length: float, *, mass: float | None = None,
                 density: float | None = None, inner_radius: float = 0.0, axis: str = "z",
                 gravity: float = GRAVITY) -> "ObjectModel":
        """Solid (``inner_radius = 0``) or hollow cylinder (pipe) about obj ``axis``.

        Args:
            radius: outer radius [m] > 0; length: [m] > 0; inner_radius: [m] in [0, radius).
            mass: [kg], or density: [kg/m^3] (exactly one of the two).
            axis: 'x', 'y' or 'z', the cylinder axis in obj.

        I_axial = m (r_o^2 + r_i^2) / 2, I_transverse = m (3 (r_o^2 + r_i^2) + l^2) / 12.
        Seed 000's cylinder: ``cylinder(0.05, 0.2, density=1000.0)`` (m = 1.571 kg).
        """
        r_o = as_positive("radius", radius)
        length = as_positive("length", length)
        r_i = as_positive("inner_radius", inner_radius, allow_zero=True)
        if r_i >= r_o:
            raise ConfigurationError("inner_radius", inner_radius, f"a value in [0, radius = {r_o:g}) m")
        if (mass is None) == (density is None):
            raise ConfigurationError("mass/density", (mass, density), "exactly one of mass [kg] or density [kg/m^3]")
        volume = math.pi * (r_o * r_o - r_i * r_i) * length
        m = as_positive("mass", mass) if mass is not None else as_positive("density", density) * volume
        if axis not in ("x", "y", "z"):
            raise ConfigurationError("axis", axis, "one of 'x', 'y', 'z'")
        r2 = r_o * r_o + r_i * r_i
        inertia = np.full(3, m * (3.0 * r2 + length * length) / 12.0)
        inertia["xyz".index(axis)] = m * r2 / 2.0
        return cls(m, np.diag(inertia), gravity)

    # --------------------------------------------------------------------------- eq 3 terms
    def gravity_vector(self) -> np.ndarray:
        """g_o = [0, 0, m g, 0, 0, 0] (6,) [N]: generalized gravity (seed 001 eq 3 sign)."""
        return np.array([0.0, 0.0, self.mass * self.gravity, 0.0, 0.0, 0.0])

    def inertia_matrix(self, phi: object) -> np.ndarray:
        """M_o(x) = blkdiag(m I3, T^T R I_b R^T T) (6, 6); depends on the angles phi (3,) [rad] only."""
        return self.terms(phi, np.zeros(3)).M

    def coriolis_matrix(self, phi: object, phi_dot: object) -> np.ndarray:
        """C_o (6, 6) [kg m^2/s] with C_o x_dot as in :meth:`terms` and M_dot - 2 C_o skew-symmetric."""
        phi = as_vector("phi", phi, 3)
        phi_dot = as_vector("phi_dot", phi_dot, 3)
        R = rpy_to_matrix(phi)
        Tm = euler.T(phi)
        I_w = R @ self.inertia_body @ R.T
        C = np.zeros((6, 6))
        C[3:, 3:] = Tm.T @ (I_w @ euler.T_dot(phi, phi_dot) + skew(Tm @ phi_dot) @ I_w @ Tm)
        return C

    def terms(self, phi: object, phi_dot: object) -> ObjectTerms:
        """M_o(x), C_o(x, x_dot) x_dot and g_o at angles ``phi`` (3,) [rad], rates ``phi_dot`` (3,) [rad/s].

        The position and linear velocity do not enter (CoM frame, uniform gravity).
        """
        M9, c3, t = self.rotational_terms(_floats("phi", phi, 3), _floats("phi_dot", phi_dot, 3))
        _, _, cp, sp, cy, sy = t
        M = np.zeros((6, 6))
        M[0, 0] = M[1, 1] = M[2, 2] = self.mass
        M[3:, 3:] = np.reshape(M9, (3, 3))
        c = np.zeros(6)
        c[3:] = c3
        g = np.zeros(6)
        g[2] = self.mass * self.gravity
        Tm = np.array([[cy * cp, -sy, 0.0], [sy * cp, cy, 0.0], [-sp, 0.0, 1.0]])
        return ObjectTerms(M, c, g, Tm)

    def rotational_terms(self, phi: Sequence[float], phi_dot: Sequence[float]) -> tuple[tuple[float, ...],
                                                                                       tuple[float, ...],
                                                                                       Trig]:
        """The rotational block of eq 3 on Python floats (the filter's per-cycle path; no validation).

        Computed in body axes: with ``E = R^T T`` (body angular velocity ``omega_b = E phi_dot``;
        for these angles ``E = [[1, 0, -sp], [0, cr, sr cp], [0, -sr, cr cp]]``),
        ``T^T I_w T = E^T I_b E`` and, since ``T_dot = R (S(omega_b) E + E_dot)``,
        ``T^T (I_w T_dot phi_dot + omega x I_w omega) = E^T (I_b E_dot phi_dot + omega_b x I_b omega_b)``.

        Args:
            phi: 3 angles [rad]; phi_dot: 3 rates [rad/s].

        Returns:
            (T^T I_w T as a row-major 9-tuple [kg m^2], the rotational part of C_o x_dot (3-tuple)
            [N m], the trig tuple (cr, sr, cp, sp, cy, sy) of phi).
        """
        rd, pd, yd = phi_dot
        t = _trig(phi[0], phi[1], phi[2])
        cr, sr, cp, sp, _, _ = t
        e02, e11, e12, e21, e22 = -sp, cr, sr * cp, -sr, cr * cp   # E = [[1,0,e02],[0,e11,e12],[0,e21,e22]]
        w0, w1, w2 = rd + e02 * yd, e11 * pd + e12 * yd, e21 * pd + e22 * yd   # omega_b = E phi_dot
        a0 = -cp * pd * yd                                                       # E_dot phi_dot
        a1 = -sr * rd * pd + (cr * cp * rd - sr * sp * pd) * yd
        a2 = -cr * rd * pd - (sr * cp * rd + cr * sp * pd) * yd
        (i00, i01, i02), (i10, i11, i12), (i20, i21, i22) = self._ib
        l0, l1, l2 = i00 * w0 + i01 * w1 + i02 * w2, i10 * w0 + i11 * w1 + i12 * w2, i20 * w0 + i21 * w1 + i22 * w2
        b0 = i00 * a0 + i01 * a1 + i02 * a2 + w1 * l2 - w2 * l1   # I_b E_dot phi_dot + omega_b x I_b omega_b
        b1 = i10 * a0 + i11 * a1 + i12 * a2 + w2 * l0 - w0 * l2
        b2 = i20 * a0 + i21 * a1 + i22 * a2 + w0 * l1 - w1 * l0
        # columns of I E (column 0 of E is e_x), then E^T (I E); the terms multiplied by the 0 and 1
        # entries of E are left out (exact: at most the sign of a zero differs)
        q00, q01, q02 = i00, i10, i20
        q10, q11, q12 = i01 * e11 + i02 * e21, i11 * e11 + i12 * e21, i21 * e11 + i22 * e21
        q20 = i00 * e02 + i01 * e12 + i02 * e22
        q21 = i10 * e02 + i11 * e12 + i12 * e22
        q22 = i20 * e02 + i21 * e12 + i22 * e22
        M9 = (q00, q10, q20,
              e11 * q01 + e21 * q02, e11 * q11 + e21 * q12, e11 * q21 + e21 * q22,
              e02 * q00 + e12 * q01 + e22 * q02, e02 * q10 + e12 * q11 + e22 * q12,
              e02 * q20 + e12 * q21 + e22 * q22)
        c3 = (b0, e11 * b1 + e21 * b2, e02 * b0 + e12 * b1 + e22 * b2)   # E^T b
        return M9, c3, t

    def inverse_dynamics(self, x: object, x_dot: object, x_ddot: object) -> np.ndarray:
        """M_o x_ddot + C_o x_dot + g_o (6,) [N, N m]: the generalized force gamma_o - gamma_env (eq 3)."""
        x = as_vector("x", x, 6)
        xd = as_vector("x_dot", x_dot, 6)
        xdd = as_vector("x_ddot", x_ddot, 6)
        M, c, g, _ = self.terms(x[3:], xd[3:])
        return M @ xdd + c + g
