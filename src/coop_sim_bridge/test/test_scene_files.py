"""The shipped scene files: contents, reachability along the seed trajectories, obstacle placement."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from coop_estimator.errors import NumericalError
from coop_estimator.spatial import make_transform, rot_z
from coop_sim_bridge.reachability import reach_along
from coop_sim_bridge.scene_config import load_scene

SCENES = Path(__file__).resolve().parents[3] / "config" / "scenes"
MARGIN = 0.05  # [m] grasp displacement tried at every pose, along +-x, +-y, +-z
OFFSETS = [s * MARGIN * e for e in np.eye(3) for s in (1.0, -1.0)]


def seed001_poses(T0: np.ndarray, sign: float, samples: int = 21) -> list[np.ndarray]:
    """Seed 001's motion: CoM along an arc of radius 0.3 m and angle pi/8, yaw turning by pi/8 with it.

    The arc centre is 0.3 m from the start CoM towards robot 0 (world -x); ``sign`` picks the
    direction. Angle of arc = angle of rotation, so the motion is the rigid rotation of the
    board about the vertical axis through the centre.
    """
    centre = T0[:3, 3] - np.array([0.3, 0.0, 0.0])
    out = []
    for s in np.linspace(0.0, 1.0, samples):
        R = rot_z(sign * s * np.pi / 8)
        out.append(make_transform(R @ T0[:3, :3], centre + R @ (T0[:3, 3] - centre)))
    return out


def test_panda3_board_contents() -> None:
    cfg = load_scene(SCENES / "panda3_board.yaml")
    assert cfg.n_robots == 3 and all(r.model == "panda" and r.profile == "panda_fci" for r in cfg.robots)
    obj = cfg.object
    assert obj.shape == "box" and obj.mass == 0.8
    np.testing.assert_allclose(obj.size, [0.90, 0.45, 0.006], atol=0)
    assert cfg.physics.timestep == 0.001
    assert [o.shape for o in cfg.obstacles] == ["cylinder"]
    assert cfg.robots[0].calibration_error.is_identity
    for r in cfg.robots[1:]:
        err = r.calibration_error
        assert 1e-3 <= np.abs(err.xyz).max() <= 5e-3           # a few mm
        assert 1e-3 <= np.abs(err.rpy).max() <= np.deg2rad(0.5)  # tenths of a degree
    for r in cfg.robots:  # grippers point down: roll pi, pitch 0 (far from the Euler singularity)
        np.testing.assert_allclose(r.grasp.rpy[:2], [np.pi, 0.0], atol=1e-12)


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_panda3_board_reaches_the_seed001_motion_with_5cm_margin(sign: float) -> None:
    cfg = load_scene(SCENES / "panda3_board.yaml")
    reports = reach_along(cfg, seed001_poses(cfg.object.pose.matrix, sign), OFFSETS)
    assert len(reports) == 3
    for rep in reports:  # measured: margins >= 0.44 rad, sigma_min >= 0.14 (Panda 'ready' pose: 0.22)
        assert rep.min_limit_margin > 0.3, rep
        assert rep.min_sigma > 0.1, rep


def test_obstacle_is_clear_at_start_and_in_the_way_of_the_counter_clockwise_motion() -> None:
    """2-D check: distance from the cylinder axis to the board rectangle along the +pi/8 motion."""
    cfg = load_scene(SCENES / "panda3_board.yaml")
    obs = cfg.obstacles[0]
    half = 0.5 * cfg.object.size[:2]

    def gap(T: np.ndarray) -> float:
        local = T[:3, :3].T @ (obs.pose.xyz - T[:3, 3])
        d = np.maximum(np.abs(local[:2]) - half, 0.0)
        return float(np.hypot(*d) - obs.radius)

    poses = seed001_poses(cfg.object.pose.matrix, +1.0, samples=1001)
    gaps = np.array([gap(T) for T in poses])
    assert gaps[0] > 0.08  # 8.8 cm between the surfaces at the start
    first = int(np.argmax(gaps < 0.0)) / 1000
    assert 0.6 < first < 0.75, first  # contact at 68 % of the arc: t = 11 s for a quintic 2 + 15 + 3 s task
    assert np.all(np.array([gap(T) for T in seed001_poses(cfg.object.pose.matrix, -1.0)]) > 0.08)  # clockwise: never closer than at the start


def seed000_circle(T0: np.ndarray, centred: bool, samples: int = 37) -> list[np.ndarray]:
    """Horizontal circle of radius 0.25 m, centred at the object frame or starting there."""
    centre = T0[:3, 3] - (0.0 if centred else 0.25) * np.array([1.0, 0.0, 0.0])
    out = []
    for a in np.linspace(0.0, 2 * np.pi, samples):
        out.append(make_transform(T0[:3, :3], centre + 0.25 * np.array([np.cos(a), np.sin(a), 0.0])))
    if centred:
        out.insert(0, T0)
    return out


@pytest.mark.parametrize("centred", [True, False])
def test_ur10x2_pipe_reaches_the_seed000_circle(centred: bool) -> None:
    cfg = load_scene(SCENES / "ur10x2_pipe.yaml")
    assert cfg.n_robots == 2 and all(r.profile == "estun_ethercat" and r.cycle_steps == 5 for r in cfg.robots)
    np.testing.assert_allclose(cfg.robots[1].base.xyz, [0.0, -1.5, 0.0], atol=0)
    np.testing.assert_allclose(cfg.object.mass, 1000.0 * np.pi * 0.05 ** 2 * 0.2, rtol=1e-12)
    reports = reach_along(cfg, seed000_circle(cfg.object.pose.matrix, centred))
    for rep in reports:  # measured: margins >= 0.77 rad, sigma_min >= 0.17
        assert rep.min_limit_margin > 0.5 and rep.min_sigma > 0.1, rep


def test_the_papers_pipe_pose_is_out_of_ur10_reach() -> None:
    """Why the object frame moved from seed 000's [0.8, -0.75, 0.85]: the circle is not reachable there."""
    cfg = load_scene(SCENES / "ur10x2_pipe.yaml")
    T0 = cfg.object.pose.matrix.copy()
    T0[:3, 3] = [0.8, -0.75, 0.85]
    with pytest.raises(NumericalError):
        reach_along(cfg, seed000_circle(T0, centred=True))
