"""Inverse kinematics of one arm for the initial grasp configuration (damped least squares).

The bridge starts every arm with its end effector exactly on its grasp frame on the object, so
the cell begins grasping with (near) zero internal wrench. The configuration is found with the
controllers' own kinematic model (:class:`coop_estimator.robot_model.RobotModel`, Pinocchio) by
Levenberg-Marquardt iterations on the pose error, started from a configured guess:

    e   = [p_d - p ; log(R_d R^T)]                      (6,)  base axes, LOCAL_WORLD_ALIGNED
    dq  = J^T (J J^T + lambda^2 I)^-1 e                 (damped least squares)
    q  <- clip(q + dq, lower + m, upper - m)

with ``m`` a small margin inside the position limits. Numpy + Pinocchio only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from coop_estimator.errors import NumericalError
from coop_estimator.robot_model import RobotModel
from coop_estimator.validation import as_transform, as_vector

#: distance kept from every position limit by the solver [rad]
LIMIT_MARGIN = 1e-3


@dataclass(frozen=True)
class IkResult:
    """A converged inverse-kinematics solution.

    Attributes:
        q: (n,) [rad] joint positions, read-only.
        position_error: [m] |p_d - p(q)|.
        orientation_error: [rad] |log(R_d R(q)^T)|.
        iterations: iterations used.
        limit_margin: [rad] smallest distance of q to a position limit.
        sigma_min: smallest singular value of the (6, n) Jacobian at q (distance to a singularity;
            units mix m/rad and rad/rad, use it as a relative measure).
    """

    q: np.ndarray
    position_error: float
    orientation_error: float
    iterations: int
    limit_margin: float
    sigma_min: float


def pose_error(T_target: np.ndarray, T: np.ndarray) -> np.ndarray:
    """e = [p_d - p; log3(R_d R^T)] (6,) [m, rad], both poses in the same (base) frame."""
    e = np.empty(6)
    e[:3] = T_target[:3, 3] - T[:3, 3]
    e[3:] = pin.log3(T_target[:3, :3] @ T[:3, :3].T)
    return e


def solve_ik(robot: RobotModel, T_base_target: object, q_guess: object, *, tol: float = 1e-10,
             max_iterations: int = 500, damping: float = 1e-3) -> IkResult:
    """Joint positions placing ``robot``'s end-effector frame at ``T_base_target``.

    Args:
        robot: the arm's kinematic model (its :attr:`RobotModel.ee_frame` is the target frame).
        T_base_target: (4, 4) desired end-effector pose in the robot's base frame.
        q_guess: (n,) [rad] start of the iteration; it selects the solution branch (elbow, wrist).
        tol: convergence threshold on |e| (mixed m and rad).
        max_iterations: iteration budget.
        damping: lambda of the damped least squares (scaled up near singularities by the method).

    Returns:
        The :class:`IkResult`.

    Raises:
        ConfigurationError / ShapeError: bad target or guess.
        NumericalError: no convergence (target out of reach from this guess, or only reachable
            across a joint limit). The message gives the remaining position/orientation error.
    """
    T_d = as_transform("T_base_target", T_base_target)
    q = as_vector("q_guess", q_guess, robot.n).copy()
    lo = robot.limits.position_lower + LIMIT_MARGIN
    hi = robot.limits.position_upper - LIMIT_MARGIN
    q = np.clip(q, lo, hi)
    zeros = np.zeros(robot.n)
    e = np.full(6, np.inf)
    for iteration in range(1, max_iterations + 1):
        terms = robot.update(q, zeros)
        e = pose_error(T_d, terms.T_base_ee)
        if float(np.linalg.norm(e)) < tol:
            sigma = np.linalg.svd(terms.J, compute_uv=False)
            margin = float(min(np.min(q - robot.limits.position_lower),
                               np.min(robot.limits.position_upper - q)))
            q.setflags(write=False)
            return IkResult(q=q, position_error=float(np.linalg.norm(e[:3])),
                            orientation_error=float(np.linalg.norm(e[3:])), iterations=iteration,
                            limit_margin=margin, sigma_min=float(sigma[-1]))
        J = terms.J
        lam2 = damping ** 2 + 1e-2 * float(e @ e)  # Levenberg-Marquardt style damping
        dq = J.T @ np.linalg.solve(J @ J.T + lam2 * np.eye(6), e)
        q = np.clip(q + dq, lo, hi)
    raise NumericalError(
        f"inverse kinematics of {robot.name} did not converge in {max_iterations} iterations: "
        f"position error {np.linalg.norm(e[:3]):.3g} m, orientation error {np.linalg.norm(e[3:]):.3g} rad "
        f"(target out of reach from this guess, or behind a joint limit)")
