"""The robot node's parameters, declared once (coop_estimator.ros.params), and their translation
into a :class:`~coop_admittance.controller.ControllerConfig` plus the node's own options.

Flat ROS parameters: nested data are flat arrays (e.g. ``grasps.xyz_rpy`` holds 6 numbers per
robot, ``graph.edges`` 2 ids per edge). ``coop-experiment params SCENARIO`` writes a parameter
file for every robot of a scenario, the way ``coop-experiment run`` starts them.

Validation happens twice, both times naming the parameter: each value against its own
:class:`ParamSpec` (type, bounds, length, choices), then :func:`build` checks the combinations
(robot id < team size, a strongly connected graph, k0 * period * in-degree <= 1, K_O * period < 1,
one observer gain or one per joint, ...) and re-raises any error of the math configurations under
the parameter it came from.
"""

from __future__ import annotations

from contextlib import contextmanager
from dataclasses import dataclass
from typing import Iterator

import numpy as np

from coop_admittance.adaptive_damping import AdaptiveDampingConfig
from coop_admittance.admittance import (DEFAULT_D_I, SEED001_A, SEED001_D_O, SEED001_K_I, SEED001_K_O,
                                        SEED001_M_I, ExternalAdmittanceConfig, InternalAdmittanceConfig)
from coop_admittance.clik import ClikConfig
from coop_admittance.command_interface import HARDWARE
from coop_admittance.controller import ControllerConfig
from coop_admittance.laws import LAW_NAMES, AdmittanceLawConfig, CooperativeTask, VariableAdmittanceLaw
from coop_admittance import startup_params, torque_params
from coop_admittance.laws.variable_admittance_params import SPECS as VA_SPECS
from coop_admittance.laws.variable_admittance_params import law_config as va_law_config
from coop_admittance.object_model import ObjectModel
from coop_admittance.own_wrench import source_kind
from coop_admittance.saddle_trajectory import SaddleTrajectory
from coop_admittance.trajectory import ArcTrajectory, ConstantPose
from coop_estimator.errors import ConfigurationError
from coop_estimator.ft_sensor import FTSensorConfig
from coop_estimator.graph import CommunicationGraph
from coop_estimator.momentum_observer import MomentumObserverConfig
from coop_estimator.ros.params import ParamSpec
from coop_estimator.spatial import transform_from_xyz_rpy

TOPOLOGIES = ("directed_ring", "bidirectional_ring", "complete", "edges")
TRAJECTORIES = ("arc", "constant", "periodic", "saddle")
ZERO6 = [0.0] * 6


def _six(name: str, default: list[float], description: str, low: float | None = 0.0) -> ParamSpec:
    return ParamSpec(name, "double_array", list(map(float, default)), description, low=low, length=6)


SPECS: tuple[ParamSpec, ...] = (
    ParamSpec("robot_id", "int", None, "This robot's id k (0 .. team_size-1); robot 0's base is the world frame.",
              low=0, high=254),
    ParamSpec("team_size", "int", None, "Number of robots N carrying the object.", low=2, high=254),
    ParamSpec("robot.model", "string", "panda", "Kinematic/dynamic model (panda, ur10: example-robot-data; "
              "puma560: in-repository; er16: coop_estimator/models/er16, published MDH kinematics).",
              choices=("panda", "ur10", "puma560", "er16")),
    ParamSpec("robot.hardware", "string", "panda_fci",
              "Hardware interface: Panda FCI (joint velocity, tau_J), ESTUN EtherCAT (CSP set-points, wrist F/T) "
              "or joint_torque (motor torques, wrist F/T).",
              choices=HARDWARE),
    ParamSpec("robot.base_xyz", "double_array", [0.0, 0.0, 0.0],
              "Nominal (calibrated) position of this robot's base in world [m].", length=3),
    ParamSpec("robot.base_rpy", "double_array", [0.0, 0.0, 0.0],
              "Nominal base orientation in world, roll-pitch-yaw [rad] (R = Rz Ry Rx).", length=3),
    ParamSpec("control.law", "string", "admittance",
              "Control law (coop_admittance.laws): admittance = seed 001's external + internal admittance and CLIK; "
              "torque laws (joint_torque arms): internal_impedance (seed 002), computed_torque, coordinated_adaptive "
              "(seed 003), decentralized_adaptive and decentralized_robust (seed 004); variable_admittance = "
              "seed 000's load distribution and adaptive variable admittance (variable_admittance.*).",
              choices=LAW_NAMES),
    ParamSpec("control.period_s", "double", 0.001, "Nominal control period [s] (1 ms FCI, 5 ms EtherCAT).",
              low=1e-4, high=0.1),
    ParamSpec("control.warmup_s", "double", 0.25,
              "Both filters pass the desired motion through for this long after the first entry into RUNNING, "
              "while the observers converge [s].", low=0.0, high=60.0),
    ParamSpec("control.mode", "string", "lockstep",
              "lockstep: each tick waits for the in-neighbours' banks of the previous control instant; "
              "realtime: each tick uses the latest synchronized banks.", choices=("lockstep", "realtime")),
    ParamSpec("control.lockstep_wait_s", "double", 2.0,
              "Lockstep: longest wall-clock wait for the previous banks before ticking without them [s].",
              low=0.001, high=60.0),
    ParamSpec("graph.topology", "string", "directed_ring",
              "Communication graph: a named topology, or 'edges' to use graph.edges.", choices=TOPOLOGIES),
    ParamSpec("graph.edges", "int_array", [], "Directed edges as flat pairs [sender, receiver, ...] "
              "(graph.topology = edges); the graph must be strongly connected.", low=0),
    ParamSpec("consensus.k0", "double", 500.0, "Consensus gain k0 of eq 11 [1/s]; k0 * period * in-degree <= 1.",
              low=1e-6),
    ParamSpec("consensus.stale_timeout_s", "double", 0.05,
              "An in-neighbour silent for longer than this sends the robot to HOLD [s].", low=1e-4, high=60.0),
    ParamSpec("sync.policy", "string", "exact",
              "Neighbour-bank synchronizer: exact (TimeSynchronizer) or approximate (ApproximateTimeSynchronizer); "
              "latest: each in-neighbour's newest bank (robots at different rates, coop_admittance.robot_io.latest).",
              choices=("exact", "approximate", "latest")),
    ParamSpec("sync.slop_s", "double", 0.0005, "ApproximateTimeSynchronizer slop [s].", low=1e-6, high=1.0),
    ParamSpec("sync.queue_size", "int", 10, "Synchronizer queue size per input.", low=1, high=10000),
    ParamSpec("sync.implementation", "string", "auto",
              "message_filters implementation: auto (ROS package if importable, else coop's), builtin, ros.",
              choices=("auto", "builtin", "ros")),
    ParamSpec("object.shape", "string", "box", "Object shape for the external filter's model (tee: seed 000's two "
              "pipes; give object.inertia).", choices=("box", "cylinder", "tee")),
    ParamSpec("object.size", "double_array", [0.90, 0.45, 0.006],
              "box: edge lengths a, b, c [m]; cylinder: radius, length, inner radius [m].", low=0.0, length=3),
    ParamSpec("object.mass", "double", 0.8, "Object mass [kg].", low=1e-6),
    ParamSpec("object.cylinder_axis", "string", "z", "Cylinder axis in the object frame.", choices=("x", "y", "z")),
    ParamSpec("object.inertia", "double_array", [0.0, 0.0, 0.0], "Principal moments of inertia about the CoM, "
              "object axes [kg m^2]; all zero: those of object.shape (required for a tee).", low=0.0, length=3),
    ParamSpec("object.initial_xyz", "double_array", [0.65, 0.0, 0.35],
              "Object CoM at t = 0 in world [m] (the desired trajectory starts here).", length=3),
    ParamSpec("object.initial_rpy", "double_array", [0.0, 0.0, 1.5707963267948966],
              "Object orientation at t = 0 in world, roll-pitch-yaw [rad].", length=3),
    ParamSpec("grasps.xyz_rpy", "double_array", None,
              "Grasp offset of every robot (6 numbers each: xyz [m], rpy [rad]): pose of end effector k in the "
              "object frame, known to all robots.", min_length=12),
    ParamSpec("observer.gain", "double_array", [50.0], "Momentum observer gain K_O [1/s] (one value or one per "
              "joint); K_O * period < 1.", low=1e-6, min_length=1),
    ParamSpec("observer.damping", "double", 0.005, "Damping of the J^T pseudo-inverse [m].", low=0.0),
    ParamSpec("ft.tool_mass", "double", 0.0, "Tool mass between the wrist sensor and the object [kg].", low=0.0),
    ParamSpec("ft.tool_com", "double_array", [0.0, 0.0, 0.0], "Tool centre of mass in the sensor frame [m].",
              length=3),
    _six("ft.sensor_to_ee_xyz_rpy", ZERO6, "Pose of the grasp frame in the sensor frame (xyz [m], rpy [rad]).",
         low=None),
    ParamSpec("ft.bias_samples", "int", 200, "Start-up samples averaged for the sensor bias (0: use ft.bias).",
              low=0),
    _six("ft.bias", ZERO6, "Known sensor bias (sensor frame) [N, N m], used when ft.bias_samples = 0.", low=None),
    ParamSpec("ft.bias_with_object", "bool", False, "The team holds the object still while the bias is estimated "
              "(seed 000's start-up): the object's static share W^+ [-m g; 0] (non-squeezing split at the start "
              "pose) is taken out of the start-up readings, not folded into the bias."),
    ParamSpec("external.enabled", "bool", True, "External admittance filter (eq 18) on; off passes x_od through."),
    _six("external.A", SEED001_A, "Inertia scaling A of eq 18 (diagonal, every entry >= 1).", low=1.0),
    _six("external.K", SEED001_K_O, "Stiffness K_o of eq 18 (diagonal) [N/m, N m/rad]."),
    _six("external.D", SEED001_D_O, "Damping D_o of eq 18 (diagonal) [N s/m, N m s/rad]."),
    _six("external.deadzone", [1.0, 1.0, 1.0, 0.2, 0.2, 0.2],
         "Dead-zone half-widths on the estimated environment wrench [N, N m]."),
    ParamSpec("internal.enabled", "bool", True, "Internal admittance filter (eq 20) on; off passes x_di through."),
    _six("internal.M", SEED001_M_I, "Virtual inertia M_i of eq 20 (diagonal) [kg, kg m^2]."),
    _six("internal.K", SEED001_K_I, "Stiffness K_i of eq 20 (diagonal) [N/m, N m/rad]."),
    _six("internal.D", DEFAULT_D_I, "Damping D_i of eq 20 (diagonal) [N s/m, N m s/rad]; default 3x seed 001's "
         "(80 -> 240, 25 -> 75), stable on grasps up to ~16 kN/m stiff (admittance.DEFAULT_D_I)."),
    _six("internal.deadzone", [0.5, 0.5, 0.5, 0.05, 0.05, 0.05],
         "Dead-zone half-widths on the own internal wrench [N, N m]."),
    ParamSpec("internal.split_lever_m", "double", 1.0, "External/internal split of eq 17: 1 = Moore-Penrose (seed 001); "
              "else seed 000's weighted right inverse, a grasp moment costing like a force at this lever arm [m].",
              low=1e-4, high=100.0),
    _six("internal.desired_wrench", ZERO6, "Desired internal wrench on the object (seed 000) [N, N m].", low=None),
    ParamSpec("adaptive.enabled", "bool", False, "Seed 000's adaptive variable damping in both filters (eq 22-24)."),
    ParamSpec("adaptive.sigma", "double", 0.01, "Adaptive damping update rate sigma [-].", low=1e-9),
    ParamSpec("adaptive.lambda_s", "double", 0.005, "Adaptive damping update period lambda [s].", low=1e-6),
    _six("clik.kp", [20.0] * 6, "CLIK pose-error gain [1/s].", low=1e-9),
    ParamSpec("clik.k_null", "double", 0.5, "Null-space joint-limit avoidance gain (7-DOF) [1/s].", low=0.0),
    ParamSpec("clik.eps", "double", 0.04, "DLS: smallest singular value below which damping starts.", low=1e-9),
    ParamSpec("clik.damping_max", "double", 0.04, "DLS: damping at a singularity.", low=0.0),
    ParamSpec("clik.position_margin", "double", 0.05, "Joint position margin of the soft limit [rad].", low=0.0),
    ParamSpec("trajectory.type", "string", "arc", "Desired object trajectory: arc (seed 001; seed 000's circle), "
              "constant, periodic (seeds 002-004, trajectory.amplitude/period/ramp_s) or saddle (seed 000 eq "
              "26-27: trajectory.sweep about object x, tilted by eq 27).", choices=TRAJECTORIES),
    ParamSpec("trajectory.start_time_s", "double", 0.0, "Control time at which the trajectory starts [s].",
              low=0.0),
    ParamSpec("trajectory.centre_direction", "double_array", [-1.0, 0.0, 0.0],
              "Direction from the start point to the arc centre (world, normalised).", length=3),
    ParamSpec("trajectory.axis", "double_array", [0.0, 0.0, 1.0], "Arc plane normal (world).", length=3),
    ParamSpec("trajectory.radius", "double", 0.3, "Arc radius [m].", low=1e-6),
    ParamSpec("trajectory.sweep", "double", 0.39269908169872414, "Arc angle about the axis [rad] (signed).",
              low=-100.0, high=100.0),
    ParamSpec("trajectory.rotation", "double", 0.39269908169872414, "Rotation about world z over the motion [rad].",
              low=-100.0, high=100.0),
    ParamSpec("trajectory.t_hold_start", "double", 2.0, "Still phase before the motion [s].", low=0.0),
    ParamSpec("trajectory.duration", "double", 15.0, "Motion duration [s].", low=1e-3),
    ParamSpec("trajectory.t_hold_end", "double", 3.0, "Still phase after the motion [s].", low=0.0),
    ParamSpec("trajectory.profile", "string", "septic", "Time law of the motion.", choices=("septic", "quintic")),
    ParamSpec("trajectory.saddle_radii", "double_array", [0.051, 0.0445], "Saddle: radii r_a >= r_b of the main "
              "and branch pipes in eq 27 [m].", low=1e-6, length=2),
    *VA_SPECS,
    ParamSpec("status.divisor", "int", 10, "Publish the ControllerStatus every this many ticks.", low=1, high=100000),
    ParamSpec("stats_file", "string", "", "If set, a JSON file written at exit: counters, invalid inputs by "
              "reason and the wall time of every stage of the loop (benchmark)."),
    ParamSpec("thread_priority", "int", 0, "SCHED_FIFO priority of the control thread (1-99, as libfranka and "
              "ros2_control run theirs; needs root, CAP_SYS_NICE or an rtprio limit, else a warning); 0: the "
              "normal scheduler.", low=0, high=99),
) + torque_params.SPECS + startup_params.SPECS

# The ROS-tool parameters and the ones a running node applies (issue 16): robot_params_live.py.
from coop_admittance.robot_params_live import with_live_parameters  # noqa: E402
SPECS = with_live_parameters(SPECS)
# Deterministic lossy/delayed in-neighbour links (issue 15): link_params.py.
from coop_admittance import link_params  # noqa: E402
SPECS = SPECS + link_params.SPECS

#: joints of each robot.model (for the per-joint observer gains)
JOINTS = {"panda": 7, "ur10": 6, "puma560": 6, "er16": 6}


@dataclass(frozen=True)
class NodeOptions:
    """What the node shell needs beyond the controller's configuration."""

    robot_id: int
    team_size: int
    in_neighbours: tuple[int, ...]
    hardware: str
    period_s: float
    mode: str
    lockstep_wait_s: float
    sync_policy: str
    sync_slop_s: float
    sync_queue_size: int
    sync_implementation: str
    status_divisor: int
    stale_timeout_s: float
    stats_file: str
    thread_priority: int = 0
    link: object = None  #: coop_admittance.robot_io.links.LinkConfig of the emulated links, or None
    periods_s: tuple[float, ...] = ()


def build(values: dict) -> tuple[ControllerConfig, NodeOptions]:
    """ControllerConfig and NodeOptions from validated parameter values (``declare_and_read``).

    Raises:
        ConfigurationError: a combination of parameters that is invalid; the message names the
            parameter, the value and what was expected (e.g. a robot id >= team_size, a graph that
            is not strongly connected, k0 above the convexity bound of the consensus step).
    """
    v = values
    n = v["team_size"]
    i = v["robot_id"]
    if i >= n:
        raise ConfigurationError("robot_id", i, f"an id < team_size = {n}")
    with _parameters({"edges": "graph.edges", "topology": "graph.topology", "n": "team_size"}):
        graph = _graph(v["graph.topology"], v["graph.edges"], n)
    dt = v["control.period_s"]
    in_degree = graph.in_degree(i)
    if v["consensus.k0"] * dt * in_degree > 1.0 + 1e-9:
        raise ConfigurationError("consensus.k0", v["consensus.k0"],
                                 f"<= {1.0 / (dt * in_degree):g} 1/s (k0 * control.period_s * in-degree <= 1 for a "
                                 f"convex consensus step; period {dt:g} s, robot {i} has {in_degree} in-neighbours)")
    grasps = v["grasps.xyz_rpy"]
    if len(grasps) != 6 * n:
        raise ConfigurationError("grasps.xyz_rpy", grasps, f"6 * team_size = {6 * n} numbers")
    T_obj_ee = tuple(transform_from_xyz_rpy(grasps[6 * k:6 * k + 3], grasps[6 * k + 3:6 * k + 6],
                                            f"grasps.xyz_rpy[robot {k}]") for k in range(n))
    start = np.array(v["object.initial_xyz"] + v["object.initial_rpy"])
    adaptive = None
    if v["adaptive.enabled"]:
        with _parameters({"sigma": "adaptive.sigma", "lam": "adaptive.lambda_s"}):
            adaptive = AdaptiveDampingConfig(sigma=v["adaptive.sigma"], lam=v["adaptive.lambda_s"])
    hardware = v["robot.hardware"]
    observer = ft = None
    ft_bias = None
    if source_kind(hardware) == "observer":
        gain = v["observer.gain"]
        joints = JOINTS[v["robot.model"]]
        if len(gain) not in (1, joints):
            raise ConfigurationError("observer.gain", gain, f"one gain or {joints} (one per joint of "
                                     f"robot.model = {v['robot.model']})")
        if max(gain) * dt >= 1.0:
            raise ConfigurationError("observer.gain", gain, f"every K_O < 1 / control.period_s = {1.0 / dt:g} 1/s")
        with _parameters({"gain": "observer.gain", "damping": "observer.damping", "dt_nominal": "control.period_s"}):
            observer = MomentumObserverConfig(gain=np.array(gain), dt_nominal=dt, damping=v["observer.damping"])
    else:
        s = v["ft.sensor_to_ee_xyz_rpy"]
        with _parameters({"tool_mass": "ft.tool_mass", "tool_com": "ft.tool_com", "T_sensor_ee": "ft.sensor_to_ee_xyz_rpy",
                          "bias_samples": "ft.bias_samples"}):
            ft = FTSensorConfig(tool_mass=v["ft.tool_mass"], tool_com=v["ft.tool_com"],
                                T_sensor_ee=transform_from_xyz_rpy(s[:3], s[3:], "ft.sensor_to_ee_xyz_rpy"),
                                bias_samples=max(1, v["ft.bias_samples"]))
        ft_bias = np.array(v["ft.bias"]) if v["ft.bias_samples"] == 0 else None
    with _parameters({"mass": "object.mass", "size": "object.size", "radius": "object.size", "inertia_body": "object.inertia",
                      "length": "object.size", "inner_radius": "object.size", "axis": "object.cylinder_axis"}):
        obj = _object(v)
    with _parameters({"start": "object.initial_xyz_rpy", "radius_main": "trajectory.saddle_radii",
                      "radius_branch": "trajectory.saddle_radii", **{k: f"trajectory.{k}" for k in (
            "centre_direction", "axis", "radius", "sweep", "rotation", "t_hold_start", "duration", "t_hold_end",
            "profile")}}):
        trajectory = _trajectory(v, start)
    with _parameters({k: f"external.{k}" for k in ("A", "D", "K", "deadzone")}):
        external = ExternalAdmittanceConfig(A=v["external.A"], D=v["external.D"], K=v["external.K"],
                                            deadzone=v["external.deadzone"], enabled=v["external.enabled"])
    with _parameters({k: f"internal.{k}" for k in ("M", "D", "K", "deadzone")}):
        internal = InternalAdmittanceConfig(M=v["internal.M"], D=v["internal.D"], K=v["internal.K"],
                                            deadzone=v["internal.deadzone"], enabled=v["internal.enabled"])
    with _parameters({k: f"clik.{k}" for k in ("kp", "eps", "damping_max", "k_null", "position_margin")}):
        clik = ClikConfig(kp=np.array(v["clik.kp"]), eps=v["clik.eps"], damping_max=v["clik.damping_max"],
                          k_null=v["clik.k_null"], position_margin=v["clik.position_margin"])
    with _parameters({"t_start": "trajectory.start_time_s", "T_obj_ee": "grasps.xyz_rpy"}):
        task = CooperativeTask(obj=obj, T_obj_ee=T_obj_ee, trajectory=trajectory, t_start=v["trajectory.start_time_s"])
    if v["control.law"] in torque_params.TORQUE_LAWS:
        with _parameters(torque_params.PARAMETER_OF):
            law_config = torque_params.law_config(v["control.law"], v, n, dt, in_degree)
    elif v["control.law"] == VariableAdmittanceLaw.NAME:
        law_config = va_law_config(v, clik)
    else:
        with _parameters({"warmup_s": "control.warmup_s", "internal_wrench_desired": "internal.desired_wrench",
                          "ramp_s": "startup.ramp_s", "split_lever_m": "internal.split_lever_m"}):
            law_config = AdmittanceLawConfig(
                external=external, internal=internal, adaptive=adaptive,
                internal_wrench_desired=(np.array(v["internal.desired_wrench"])
                                         if any(v["internal.desired_wrench"]) else None),
                clik=clik, warmup_s=v["control.warmup_s"], ramp_s=v["startup.ramp_s"],
                split_lever_m=v["internal.split_lever_m"])
    with _parameters({"k0": "consensus.k0", "stale_timeout_s": "consensus.stale_timeout_s", "dt": "control.period_s",
                      "T_world_base": "robot.base", "law": "control.law", "law_config": "control.law"}):
        config = ControllerConfig(
            robot_id=i, graph=graph, model=v["robot.model"], hardware=hardware, dt=dt,
            T_world_base=transform_from_xyz_rpy(v["robot.base_xyz"], v["robot.base_rpy"], "robot.base"),
            task=task, law=v["control.law"], law_config=law_config, k0=v["consensus.k0"],
            stale_timeout_s=v["consensus.stale_timeout_s"], observer=observer, ft=ft, ft_bias=ft_bias,
            ft_bias_with_object=v["ft.bias_with_object"], **startup_params.controller_options(v, hardware))
    options = NodeOptions(robot_id=i, team_size=n, in_neighbours=graph.in_neighbours(i), hardware=hardware,
                          period_s=dt, mode=v["control.mode"], lockstep_wait_s=v["control.lockstep_wait_s"],
                          sync_policy=v["sync.policy"], sync_slop_s=v["sync.slop_s"],
                          sync_queue_size=v["sync.queue_size"], sync_implementation=v["sync.implementation"],
                          status_divisor=v["status.divisor"], stale_timeout_s=v["consensus.stale_timeout_s"],
                          stats_file=v["stats_file"], thread_priority=v["thread_priority"], periods_s=_periods(v, n),
                          link=link_params.link_config(v, i, graph.in_neighbours(i), dt))
    if options.link is not None and options.link.active and options.sync_policy == "latest":
        raise ConfigurationError("sync.policy", "latest", "'exact' or 'approximate' when link.* emulates lossy "
                                 "links (the emulation acts on synchronized sets)")
    return config, options


@contextmanager
def _parameters(names: dict[str, str]) -> Iterator[None]:
    """Re-raise a math configuration's ConfigurationError under the node parameter it came from.

    ``names`` maps the configuration's field (e.g. ``"D"`` or ``"gain"``) to the parameter
    (``"external.D"``); an index suffix is kept (``D[2]`` -> ``external.D[2]``).
    """
    try:
        yield
    except ConfigurationError as exc:
        base = exc.field.split("[", 1)[0].split(".", 1)[0]
        if base not in names:
            raise
        raise type(exc)(names[base] + exc.field[len(base):], exc.value, exc.expected) from exc


def _periods(v: dict, n: int) -> tuple[float, ...]:
    """consensus.periods_s: one control period per robot [s] (empty: every robot at control.period_s)."""
    periods = v.get("consensus.periods_s", [])
    if periods and len(periods) != n:
        raise ConfigurationError("consensus.periods_s", periods, f"team_size = {n} periods (one per robot) or []")
    if periods and abs(periods[v["robot_id"]] - v["control.period_s"]) > 1e-12:
        raise ConfigurationError("consensus.periods_s", periods,
                                 f"entry {v['robot_id']} = control.period_s = {v['control.period_s']:g} s")
    return tuple(float(p) for p in periods)


def defaults() -> dict:
    """Every parameter's default (required ones are absent)."""
    return {s.name: s.default for s in SPECS if s.default is not None}


def _graph(topology: str, edges: list[int], n: int) -> CommunicationGraph:
    if topology != "edges":
        return CommunicationGraph.named(topology, n)
    if len(edges) % 2 or not edges:
        raise ConfigurationError("graph.edges", edges, "a non-empty flat list of [sender, receiver] pairs")
    return CommunicationGraph.from_edges(list(zip(edges[0::2], edges[1::2])), n)


def _object(v: dict) -> ObjectModel:
    if any(v["object.inertia"]) or v["object.shape"] == "tee":
        return ObjectModel(v["object.mass"], np.diag(v["object.inertia"]))
    a, b, c = v["object.size"]
    if v["object.shape"] == "box":
        return ObjectModel.box((a, b, c), v["object.mass"])
    return ObjectModel.cylinder(a, b, mass=v["object.mass"], inner_radius=c, axis=v["object.cylinder_axis"])


def _trajectory(v: dict, start: np.ndarray):
    if v["trajectory.type"] == "constant":
        return ConstantPose(start)
    if v["trajectory.type"] == "periodic":
        with _parameters({k: f"trajectory.{k}" for k in ("amplitude", "period", "ramp_s")}):
            return torque_params.periodic_trajectory(v, start)
    if v["trajectory.type"] == "saddle":
        ra, rb = v["trajectory.saddle_radii"]
        return SaddleTrajectory(start=start, radius_main=ra, radius_branch=rb, sweep=v["trajectory.sweep"],
                                t_hold_start=v["trajectory.t_hold_start"], duration=v["trajectory.duration"],
                                t_hold_end=v["trajectory.t_hold_end"], profile=v["trajectory.profile"])
    return ArcTrajectory(start=start, centre_direction=v["trajectory.centre_direction"],
                         radius=v["trajectory.radius"], sweep=v["trajectory.sweep"],
                         rotation=v["trajectory.rotation"], t_hold_start=v["trajectory.t_hold_start"],
                         duration=v["trajectory.duration"], t_hold_end=v["trajectory.t_hold_end"],
                         axis=v["trajectory.axis"], profile=v["trajectory.profile"])
