"""The compiled MuJoCo cell against the controllers' Pinocchio models: M(q), g(q), kinematics, layout."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from coop_estimator.robot_model import RobotModel
from coop_estimator.spatial import invert_transform, rpy_to_matrix
from coop_sim_bridge.robot_catalog import default_armature
from coop_sim_bridge.scene import build_scene
from coop_sim_bridge.scene_config import scene_from_mapping

RNG_SEED = 11
TILT = [0.1, -0.2, 0.7]  # rpy of robot 1's base: gravity is not along its base z


def _two_arm_scene(model: str, profile: str) -> dict:
    return {"robots": [{"id": 0, "model": model, "profile": profile},
                       {"id": 1, "model": model, "profile": profile,
                        "base": {"xyz": [1.2, 0.3, 0.1], "rpy": TILT},
                        "calibration_error": {"xyz": [0.004, -0.003, 0.002], "rpy": [0.003, 0.002, -0.004]}}]}


def _random_q(robot: RobotModel, rng: np.random.Generator) -> np.ndarray:
    lo, hi = robot.limits.position_lower, robot.limits.position_upper
    return lo + (hi - lo) * rng.uniform(0.1, 0.9, robot.n)


@pytest.mark.parametrize("model,profile", [("panda", "panda_fci"), ("ur10", "estun_ethercat")])
def test_mass_matrix_and_gravity_match_pinocchio(model: str, profile: str) -> None:
    """MuJoCo's M(q) and g(q) of every arm equal Pinocchio's (+ armature) to ~1e-10, tilted bases too.

    The Panda's momentum observer uses Pinocchio's M, C, g with MuJoCo's tau_J: they must agree.
    The ESTUN profile's tool is not part of the controllers' UR10 model, so it is compared without.
    """
    cfg = scene_from_mapping(_two_arm_scene(model, profile))
    if profile == "estun_ethercat":  # compare the bare arm: no tool mass
        cfg = scene_from_mapping({"robots": [dict(r, tool={"mass": 1e-9, "inertia": [1e-12, 1e-12, 1e-12],
                                                          "com": [0, 0, 0]})
                                             for r in _two_arm_scene(model, profile)["robots"]]})
    sm = build_scene(cfg)
    m, d = sm.model, mujoco.MjData(sm.model)
    rng = np.random.default_rng(RNG_SEED)
    for robot_cfg, arm in zip(cfg.robots, sm.arms):
        R_world_base = robot_cfg.T_world_base_true[:3, :3]
        pin_model = RobotModel.from_name(model, gravity_base=R_world_base.T @ np.array([0.0, 0.0, -9.81]))
        armature = default_armature(model)
        for _ in range(3):
            q = _random_q(pin_model, rng)
            d.qpos[:] = 0.0
            d.qpos[arm.qpos] = q
            d.qvel[:] = 0.0
            mujoco.mj_forward(m, d)
            M_full = np.zeros((m.nv, m.nv))
            mujoco.mj_fullM(m, d, M_full)
            terms = pin_model.update(q, np.zeros(pin_model.n))
            M_mj = M_full[arm.dofs, arm.dofs]
            scale = float(np.abs(terms.M).max())
            np.testing.assert_allclose(M_mj, terms.M + np.diag(armature), atol=1e-10 * scale)
            tool_g = 9.81 * 1e-9 * 2.0  # the 1 ng placeholder tool (ESTUN only)
            np.testing.assert_allclose(d.qfrc_bias[arm.dofs], terms.g, atol=1e-10 * float(np.abs(terms.g).max()) + tool_g)
            np.testing.assert_allclose(d.qfrc_gravcomp[arm.dofs], terms.g, atol=1e-10 * float(np.abs(terms.g).max()) + tool_g)


def test_coriolis_matches_pinocchio() -> None:
    cfg = scene_from_mapping({"robots": [{"id": 0, "model": "panda", "profile": "panda_fci"}]})
    sm = build_scene(cfg)
    m, d = sm.model, mujoco.MjData(sm.model)
    pin_model = RobotModel.from_name("panda")
    rng = np.random.default_rng(RNG_SEED)
    q = _random_q(pin_model, rng)
    qd = rng.uniform(-1.0, 1.0, 7)
    d.qpos[:] = q
    d.qvel[:] = qd
    mujoco.mj_forward(m, d)
    terms = pin_model.update(q, qd)
    np.testing.assert_allclose(d.qfrc_bias - d.qfrc_gravcomp, terms.C @ qd, atol=1e-10)
    np.testing.assert_allclose(d.qfrc_passive, -0.003 * qd, atol=1e-14)  # URDF joint damping 0.003


@pytest.mark.parametrize("model,profile", [("panda", "panda_fci"), ("ur10", "estun_ethercat")])
def test_ee_site_is_the_pinocchio_ee_frame_at_the_true_base(model: str, profile: str) -> None:
    cfg = scene_from_mapping(_two_arm_scene(model, profile))
    sm = build_scene(cfg)
    m, d = sm.model, mujoco.MjData(sm.model)
    pin_model = RobotModel.from_name(model)
    rng = np.random.default_rng(RNG_SEED)
    for robot_cfg, arm in zip(cfg.robots, sm.arms):
        q = _random_q(pin_model, rng)
        d.qpos[arm.qpos] = q
        mujoco.mj_kinematics(m, d)
        T_tool = np.eye(4) if robot_cfg.tool is None else robot_cfg.tool.tcp.matrix
        T_expected = robot_cfg.T_world_base_true @ pin_model.ee_pose(q) @ T_tool
        np.testing.assert_allclose(d.site_xpos[arm.ee_site], T_expected[:3, 3], atol=1e-12)
        np.testing.assert_allclose(d.site_xmat[arm.ee_site].reshape(3, 3), T_expected[:3, :3], atol=1e-12)
        if robot_cfg.tool is not None:  # the F/T sensor sits at the flange (tool0)
            T_flange = robot_cfg.T_world_base_true @ pin_model.ee_pose(q)
            np.testing.assert_allclose(d.site_xpos[arm.ft_site], T_flange[:3, 3], atol=1e-12)


def test_calibration_error_moves_the_simulated_base_only() -> None:
    cfg = scene_from_mapping(_two_arm_scene("panda", "panda_fci"))
    r = cfg.robots[1]
    err = invert_transform(r.T_world_base_nominal) @ r.T_world_base_true
    np.testing.assert_allclose(err[:3, 3], [0.004, -0.003, 0.002], atol=1e-15)
    np.testing.assert_allclose(err[:3, :3], rpy_to_matrix(np.array([0.003, 0.002, -0.004])), atol=1e-15)


def test_only_object_and_obstacles_collide() -> None:
    cfg = scene_from_mapping({
        "robots": [{"id": 0, "model": "panda", "profile": "panda_fci"}],
        "object": {"shape": "box", "size": [0.2, 0.2, 0.02], "mass": 1.0, "pose": {"xyz": [0.5, 0.0, 0.3]}},
        "obstacles": [{"name": "post", "shape": "cylinder", "radius": 0.05, "length": 0.6,
                       "pose": {"xyz": [0.5, 0.0, 0.3]}}]})
    sm = build_scene(cfg)
    m = sm.model

    def collide(a: int, b: int) -> bool:
        return bool((m.geom_contype[a] & m.geom_conaffinity[b]) or (m.geom_contype[b] & m.geom_conaffinity[a]))

    obstacle = sm.obstacle_geoms[0]
    assert collide(sm.object_geom, obstacle)
    arm_geoms = [g for g in range(m.ngeom) if g not in (sm.object_geom, obstacle)]
    assert arm_geoms
    for g in arm_geoms:
        assert not collide(g, sm.object_geom) and not collide(g, obstacle)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)  # the box overlaps the post: one object-obstacle contact set, nothing else
    pairs = {tuple(sorted((int(d.contact.geom1[i]), int(d.contact.geom2[i])))) for i in range(d.ncon)}
    assert pairs == {tuple(sorted((sm.object_geom, obstacle)))}


def test_object_mass_inertia_and_grasp_sites() -> None:
    cfg = scene_from_mapping({
        "robots": [{"id": 0, "model": "panda", "profile": "panda_fci",
                    "grasp": {"xyz": [0.0, 0.225, 0.0], "rpy": [np.pi, 0.0, 0.0]}}],
        "object": {"shape": "box", "size": [0.9, 0.45, 0.006], "mass": 0.8,
                   "pose": {"xyz": [0.5, 0.0, 0.35], "rpy": [0.0, 0.0, 0.3]}}})
    sm = build_scene(cfg)
    m = sm.model
    b = sm.object_body
    np.testing.assert_allclose(m.body_mass[b], 0.8, atol=1e-15)
    np.testing.assert_allclose(m.body_inertia[b], cfg.object.inertia, rtol=1e-12)
    np.testing.assert_allclose(m.body_ipos[b], np.zeros(3), atol=1e-15)
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)
    T_expected = cfg.object.pose.matrix @ cfg.robots[0].grasp.matrix
    site = sm.grasp_sites[0]
    np.testing.assert_allclose(d.site_xpos[site], T_expected[:3, 3], atol=1e-12)
    np.testing.assert_allclose(d.site_xmat[site].reshape(3, 3), T_expected[:3, :3], atol=1e-12)
    assert m.neq == 1 and m.eq_type[0] == mujoco.mjtEq.mjEQ_WELD
