"""Parameters of ``bridge_node``, declared once (rclpy descriptors, validation, ``--help``, docs table)."""

from __future__ import annotations

from coop_estimator.ros.params import ParamSpec, mark_dynamic

SUMMARY = ("MuJoCo bridge: owns the simulated cell of a scene file and gives each arm the interface of its "
           "hardware (Panda FCI at 1 kHz, ESTUN EtherCAT CSP at 5 ms, wrist F/T), plus /clock and "
           "ground truth. Stops cleanly on SIGINT/SIGTERM.")

PARAMS: tuple[ParamSpec, ...] = (
    ParamSpec("scene_file", "string", None,
              "scene YAML (a scene mapping, or a file with a top-level 'scene:' mapping, e.g. an experiment "
              "scenario)", check=lambda v: None if v else "a non-empty path"),
    ParamSpec("mode", "string", "lockstep",
              "time mode: 'lockstep' (advance when every due arm's command for the cycle arrived, or after "
              "lockstep_timeout_s; deterministic) or 'realtime' (paced by the wall clock)",
              choices=("lockstep", "realtime")),
    ParamSpec("lockstep_timeout_s", "double", 1.0,
              "lockstep: wall time to wait for the due commands of a step before they count as missed [s]",
              low=1e-4, high=3600.0),
    ParamSpec("start_timeout_s", "double", 30.0,
              "wall time to wait at start until every arm's arm_state has a subscriber and its "
              "joint_command a publisher; 0 starts at once [s]", low=0.0, high=3600.0),
    ParamSpec("start_settle_s", "double", 0.5,
              "once every arm is matched, wall time to wait before the first step, so that the controllers' "
              "own discovery of the bridge completes too (the answer to state 0 must not be lost) [s]",
              low=0.0, high=60.0),
    ParamSpec("start_recorders", "int", 0,
              "recorders that must have subscribed to every stream of the bridge (/clock, ground truth, each "
              "arm's state, status and wrist wrench) before the first step, within start_timeout_s; "
              "coop-experiment sets 1 (its bag recorder), so that the bag holds the first messages", low=0, high=16),
    ParamSpec("ground_truth_rate_divisor", "int", 1,
              "publish /ground_truth/state every n-th physics step", low=1, high=100000),
    ParamSpec("status_period_s", "double", 0.1,
              "ArmStatus period in sim time (also published on every change) [s]", low=1e-3, high=60.0),
    ParamSpec("duration_s", "double", 0.0,
              "stop (exit 0) when the sim time reaches this; 0 runs until SIGINT/SIGTERM [s]", low=0.0),
    ParamSpec("realtime_factor", "double", 1.0,
              "realtime mode: sim seconds per wall second (1 = real time)", low=0.01, high=100.0),
    ParamSpec("realtime_max_lag", "double", 2.0,
              "realtime mode: when the bridge itself is more than this many periods behind schedule, the "
              "schedule shifts (sim time slips) instead of catching up with shortened command windows",
              low=1.0, high=1e6),
    ParamSpec("log_period_s", "double", 1.0,
              "minimum wall time between two warnings about rejected commands of one arm [s]",
              low=0.0, high=3600.0),
    ParamSpec("stats_file", "string", "",
              "if set, a JSON file written at exit: steps, sim/wall time, pacing statistics, per-arm counters"),
    ParamSpec("thread_priority", "int", 0,
              "SCHED_FIFO priority of the stepping thread (1-99; the hardware's own controllers run real time; "
              "needs root, CAP_SYS_NICE or an rtprio limit, else a warning); 0: the normal scheduler",
              low=0, high=99),
)


# --- the ROS tools (issue 16): visualization and diagnostics, and what a running bridge applies
PARAMS = PARAMS + (
    ParamSpec("visualization.period_s", "double", 0.02,
              "period in sim time of /tf (world -> obj) and /ground_truth/markers (object, obstacles, true "
              "grasp and environment forces) [s] (0: off); the obstacles' /tf_static is published once",
              low=0.0, high=10.0),
    ParamSpec("diagnostics.period_s", "double", 1.0,
              "wall-time period of the bridge's /diagnostics status (steps, rates, per-arm state) [s] (0: off)",
              low=0.0, high=3600.0),
)
#: applied by a running bridge between two steps (the others shape the cell, the pacing or the outputs
#: the controllers and the metrics rely on, and are read-only)
DYNAMIC = ("status_period_s", "log_period_s", "visualization.period_s", "diagnostics.period_s")
PARAMS = mark_dynamic(PARAMS, DYNAMIC)
