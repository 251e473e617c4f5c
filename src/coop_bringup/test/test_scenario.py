"""Scenario files: the seed-001 experiment loads; bad fields are refused naming the dotted field."""

from __future__ import annotations

import copy
from pathlib import Path

import pytest
import yaml

from coop_bringup.scenario import DEFAULT_CASES, load_scenario, ros_params_file, scenario_from_mapping
from coop_estimator.errors import ConfigurationError

WS = Path(__file__).resolve().parents[3]
SCENARIO = WS / "config" / "experiments" / "panda3_board.yaml"


@pytest.fixture(scope="module")
def raw() -> dict:
    return yaml.safe_load(SCENARIO.read_text())


def test_seed001_experiment_loads():
    s = load_scenario(SCENARIO)
    assert s.n_robots == 3 and s.duration_s == 20.0 and s.default_case == "full"
    assert set(s.cases) == set(DEFAULT_CASES)
    for case, switches in DEFAULT_CASES.items():
        p = s.robot_parameters(1, case)
        assert p["external.enabled"] is switches["external.enabled"]
        assert p["internal.enabled"] is switches["internal.enabled"]


@pytest.mark.parametrize("path", sorted((WS / "config" / "experiments").glob("*.yaml")), ids=lambda p: p.name)
def test_every_shipped_scenario_loads_and_builds_its_node_parameters(path: Path):
    s = load_scenario(path)
    assert s.mode in ("lockstep", "realtime") and s.duration_s > 0
    for k in range(s.n_robots):
        assert s.robot_parameters(k, s.default_case)["robot_id"] == k


def test_the_realtime_variant_differs_from_seed001_only_in_its_pacing():
    base, rt = load_scenario(SCENARIO), load_scenario(SCENARIO.with_name("panda3_board_realtime.yaml"))
    assert rt.mode == "realtime" and base.mode == "lockstep"
    assert rt.bridge["realtime_factor"] == 0.1
    for k in range(3):
        assert rt.robot_parameters(k, "full") == base.robot_parameters(k, "full") | {"control.mode": "realtime"}


def test_derived_parameters_come_from_the_scene():
    s = load_scenario(SCENARIO)
    for k, robot in enumerate(s.scene.robots):
        p = s.robot_parameters(k)
        assert p["robot_id"] == k and p["team_size"] == 3
        assert p["robot.base_xyz"] == pytest.approx(robot.base.xyz.tolist())  # the NOMINAL base
        assert p["grasps.xyz_rpy"][6 * k:6 * k + 3] == pytest.approx(robot.grasp.xyz.tolist())
        assert p["control.period_s"] == pytest.approx(0.001)
    assert s.robot_parameters(0)["object.mass"] == pytest.approx(0.8)
    # the controllers never see the calibration error
    assert not any("calibration" in name for name in s.robot_parameters(1))


def _err(raw: dict, edit) -> ConfigurationError:
    data = copy.deepcopy(raw)
    edit(data)
    with pytest.raises(ConfigurationError) as info:
        scenario_from_mapping(data, SCENARIO)
    return info.value


@pytest.mark.parametrize("edit,field", [
    (lambda d: d["experiment"].update(duration_s=-1), "experiment.duration_s"),
    (lambda d: d["experiment"].update(mode="fast"), "experiment.mode"),
    (lambda d: d["experiment"].update(case="nope"), "experiment.case"),
    (lambda d: d.update(bogus=1), "bogus"),
    (lambda d: d["controller"].update({"external.A": [0.5] * 6}), "controller.external.A"),
    (lambda d: d["controller"].update({"no.such.param": 1}), "controller.no.such.param"),
    (lambda d: d["controller"].update({"robot_id": 1}), "controller.robot_id"),
    (lambda d: d["team"].update(k0=-3.0), "consensus.k0"),
    (lambda d: d["team"]["graph"].update(topology="star"), "graph.topology"),
    (lambda d: d["trajectory"].update(radius=-0.3), "trajectory.radius"),
    (lambda d: d["cases"]["full"].update({"internal.enabled": "yes"}), "cases.full.internal.enabled"),
    (lambda d: d["scene"]["object"].update(mass=-1), "scene.object.mass"),
    (lambda d: d["scene"]["robots"][2].update(id=1), "scene.robots[2].id"),
])
def test_bad_fields_are_named(raw, edit, field):
    exc = _err(raw, edit)
    assert exc.field == field or str(exc).startswith(field), str(exc)


def test_graph_that_is_not_strongly_connected_is_refused(raw):
    exc = _err(raw, lambda d: d["team"].update(graph={"edges": [[0, 1], [1, 2]]}))
    assert "cannot" in str(exc)


def test_edges_graph_is_accepted(raw):
    data = copy.deepcopy(raw)
    data["team"]["graph"] = {"edges": [[0, 1], [1, 2], [2, 0], [0, 2]]}
    s = scenario_from_mapping(data, SCENARIO)
    p = s.robot_parameters(2)
    assert p["graph.topology"] == "edges" and p["graph.edges"] == [0, 1, 1, 2, 2, 0, 0, 2]


def test_ros_params_file_round_trips():
    s = load_scenario(SCENARIO)
    text = ros_params_file("robot_1", s.robot_parameters(1))
    data = yaml.safe_load(text)
    assert data["robot_1"]["ros__parameters"]["robot_id"] == 1
