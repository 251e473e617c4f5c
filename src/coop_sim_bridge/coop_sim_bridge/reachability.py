"""Can every arm of a scene follow an object path? (inverse kinematics along it, numpy + Pinocchio)

For a sequence of object poses ``T_world_obj(i)`` each arm k must put its end effector at
``T_world_obj(i) @ T_obj_ee_k`` (its grasp), expressed in its TRUE base frame. The check solves the
IK pose after pose (each solution starts the next, as a continuous motion would) and, at every
pose, also for the grasp displaced by each of the given ``offsets`` (world translations, e.g.
+-5 cm along x, y, z as a margin for compliance and admittance deviations). It reports the worst
distance to a joint limit and the worst smallest singular value of the Jacobian over the path.

Used by the scene-file tests and meant for experiment authors who move the start pose, the
bases or the grasps: ``reach_along(load_scene(path), poses)``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from coop_estimator.errors import ConfigurationError, NumericalError
from coop_estimator.spatial import invert_transform
from coop_sim_bridge.ik import solve_ik
from coop_sim_bridge.scene_config import SceneConfig


@dataclass(frozen=True)
class ReachReport:
    """Worst case of one arm over a path.

    Attributes:
        robot_id: the arm.
        min_limit_margin: [rad] smallest distance of any joint to its position limit.
        min_sigma: smallest singular value of the (6, n) Jacobian (distance to a singularity).
        worst_margin_pose: index of the path pose where the margin was smallest.
        q_start, q_end: (n,) [rad] IK solutions at the first and last pose (undisplaced).
    """

    robot_id: int
    min_limit_margin: float
    min_sigma: float
    worst_margin_pose: int
    q_start: np.ndarray
    q_end: np.ndarray


def reach_along(config: SceneConfig, object_poses: Sequence[np.ndarray],
                offsets: Sequence[np.ndarray] = ()) -> tuple[ReachReport, ...]:
    """IK of every grasping arm along ``object_poses`` (each (4, 4) T_world_obj).

    Args:
        config: the scene (true bases = nominal @ calibration error, grasps, tools, q_guess).
        object_poses: the path, first pose = where the IK starts from ``q_guess``.
        offsets: (3,) [m] world translations of the grasp tried at every pose in addition.

    Returns:
        One :class:`ReachReport` per arm with a grasp.

    Raises:
        NumericalError: an arm cannot reach its grasp at some pose (message: robot, pose index, offset).
    """
    from coop_sim_bridge.cell import robot_model_for  # cell imports MuJoCo; only needed here

    if not object_poses:
        raise ConfigurationError("object_poses", object_poses, "a non-empty sequence of (4, 4) poses")
    reports = []
    for robot in config.robots:
        if robot.grasp is None:
            continue
        model = robot_model_for(robot)
        T_base_world = invert_transform(robot.T_world_base_true)
        T_tcp = np.eye(4) if robot.tool is None else invert_transform(robot.tool.tcp.matrix)
        q = np.asarray(robot.q_guess, dtype=np.float64)
        margin, sigma, worst = np.inf, np.inf, 0
        q_start = None
        for i, T_wo in enumerate(object_poses):
            T_goal = np.asarray(T_wo) @ robot.grasp.matrix
            for j, offset in enumerate([np.zeros(3), *offsets]):
                T = T_goal.copy()
                T[:3, 3] += np.asarray(offset, dtype=np.float64)
                try:
                    res = solve_ik(model, T_base_world @ T @ T_tcp, q)
                except NumericalError as exc:
                    raise NumericalError(f"robot {robot.id} cannot reach its grasp at path pose {i} "
                                         f"with offset {np.asarray(offset).tolist()} m: {exc}") from exc
                if res.limit_margin < margin:
                    margin, worst = res.limit_margin, i
                sigma = min(sigma, res.sigma_min)
                if j == 0:
                    q_path = np.array(res.q)
            q = q_path
            if q_start is None:
                q_start = q.copy()
        reports.append(ReachReport(robot_id=robot.id, min_limit_margin=float(margin), min_sigma=float(sigma),
                                   worst_margin_pose=worst, q_start=q_start, q_end=q.copy()))
    return tuple(reports)
