"""``bridge_node``: the rclpy shell around :class:`coop_sim_bridge.cell.CellSimulation`.

    ros2 run coop_sim_bridge bridge_node --ros-args -p scene_file:=config/scenes/panda3_board.yaml

Per physics step s (both modes): ``/clock`` = t_s, ``ArmState`` (seq = the arm's cycle counter) of
every arm whose hardware cycle starts at s; then the commands answering them are collected; then
the step is integrated and ``/ground_truth/state`` (every ``ground_truth_rate_divisor`` steps), the
due wrist F/T readings and ``ArmStatus`` (on change, and every ``status_period_s`` of sim time) are
published, all stamped t_s.

* lockstep: integrate as soon as every due arm whose ``joint_command`` topic has a publisher has
  an accepted command for the cycle, or ``lockstep_timeout_s`` of wall time after the states were
  published (the missing ones count as missed). Deterministic for a deterministic controller.
* realtime: states are published at ``t0 + s dt / realtime_factor`` of wall time; commands that
  are not there by the next publication count as missed. If the bridge itself falls more than
  ``realtime_max_lag`` periods behind (it was not scheduled), the schedule shifts (an overrun)
  instead of compressing the controllers' command windows.

Messages: ``/clock``, ``ArmState`` and the ground truth are published as serialized CDR from
templates and ``JointCommand`` is read in place from its bytes (:mod:`coop_sim_bridge.wire`; a
malformed command is counted as a rejection); the rest go through :mod:`coop_sim_bridge.messages`.

The node installs its own SIGINT/SIGTERM handlers: either signal ends the loop between two steps,
the node writes ``stats_file`` (if set), shuts down and the process exits 0.

Names: the arms' topics are relative to the bridge's namespace (``robot_<k>/arm_state``, ...:
``/robot_<k>/...`` in a default start), ``ground_truth/state`` too, the reset service is private
(``~/reset_arm``: ``/bridge/reset_arm``), ``/clock`` is global. For RViz and Foxglove it publishes
the true object and obstacles (:mod:`coop_sim_bridge.bridge_visuals`) and ``/diagnostics``
(:mod:`coop_sim_bridge.bridge_diagnostics`); its parameter services are served by the same wait
set as the commands, and the periods of its outputs can be changed while it runs (applied between
two steps), every other parameter is read-only.
"""

from __future__ import annotations

import gc
import json
import sys
import time
from collections import Counter
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np
from coop_msgs.msg import ArmState, ArmStatus, GroundTruth, JointCommand
from coop_msgs.srv import ResetArm
from geometry_msgs.msg import WrenchStamped
from rclpy.node import Node
from rosgraph_msgs.msg import Clock

from coop_estimator.ros import topics
from coop_estimator.ros.diagnostics import DiagnosticsPublisher, RateWindow
from coop_estimator.ros.live_params import LiveParameters
from coop_estimator.ros.node_cli import StopRequest, run_node
from coop_estimator.ros.qos import CLOCK_QOS, GROUND_TRUTH_QOS, LATCHED_QOS, STREAM_QOS
from coop_estimator.ros.params import declare_and_read, help_text
from coop_estimator.ros.thread_priority import apply_and_log
from coop_estimator.ros.wait_loop import WaitLoop
from coop_sim_bridge import messages as M
from coop_sim_bridge import wire
from coop_sim_bridge.bridge_diagnostics import statuses as diagnostic_statuses
from coop_sim_bridge.bridge_visuals import BridgeVisuals
from coop_sim_bridge.cell import ArmSample, CellSimulation, StepOutput
from coop_sim_bridge.hardware import Code
from coop_sim_bridge.params import PARAMS, SUMMARY
from coop_sim_bridge.scene_config import load_scene

#: wall time between two publications of /clock while waiting at start [s]
_START_CLOCK_PERIOD = 0.05
#: realtime: the shortest command window of a state, in periods (while catching up a delay)
_MIN_WINDOW = 0.5


class _Pacing:
    """Wall-clock statistics of the step publications (realtime pacing accuracy)."""

    def __init__(self) -> None:
        self.publish_times: list[float] = []
        self.lateness: list[float] = []
        self.overruns = 0
        self.slip_s = 0.0

    def summary(self, period: float) -> dict[str, Any]:
        t = np.asarray(self.publish_times)
        if t.size < 3:
            return {"steps": int(t.size)}
        dt = np.diff(t)
        late = np.asarray(self.lateness) if self.lateness else np.zeros(1)
        return {"steps": int(t.size), "wall_s": float(t[-1] - t[0]), "period_nominal_s": period,
                "period_mean_s": float(dt.mean()), "period_std_s": float(dt.std()),
                "period_p99_s": float(np.percentile(dt, 99)), "period_max_s": float(dt.max()),
                "lateness_mean_s": float(late.mean()), "lateness_p99_s": float(np.percentile(late, 99)),
                "rate_hz": float((t.size - 1) / (t[-1] - t[0])), "overruns": self.overruns, "slip_s": self.slip_s,
                "worst_periods": [[int(i), float(dt[i])] for i in np.argsort(dt)[-5:][::-1]]}




class BridgeNode(Node):
    """The bridge node (see the module docstring)."""

    def __init__(self, stop: Callable[[], bool]) -> None:
        super().__init__("bridge")
        self._stop = stop
        self.p = declare_and_read(self, PARAMS)
        self._live = LiveParameters(self, PARAMS, self.p, lambda values: values)
        self.cell = CellSimulation(load_scene(self.p["scene_file"]))
        cfg = self.cell.config
        self.get_logger().info(f"scene '{cfg.name}': {cfg.n_robots} arms "
                               f"({', '.join(r.profile for r in cfg.robots)}), dt = {self.cell.dt:g} s, "
                               f"mode {self.p['mode']}")
        self._names = [list(a.index.joint_names) for a in self.cell.arms]
        # the per-step messages as serialized CDR (coop_sim_bridge.wire: rclpy's conversions cost more)
        self._state_writers = [wire.ArmStateWriter(k, names) for k, names in enumerate(self._names)]
        self._gt_writer = wire.GroundTruthWriter(len(self.cell.arms))
        self._clock_pub = self.create_publisher(Clock, topics.CLOCK, CLOCK_QOS)
        rel = topics.robot_relative
        self._state_pubs = [self.create_publisher(ArmState, rel(k, topics.ARM_STATE), STREAM_QOS)
                            for k in range(cfg.n_robots)]
        self._status_pubs = [self.create_publisher(ArmStatus, rel(k, topics.ARM_STATUS), LATCHED_QOS)
                             for k in range(cfg.n_robots)]
        self._wrench_pubs = {r.id: self.create_publisher(WrenchStamped, rel(r.id, topics.WRIST_WRENCH), STREAM_QOS)
                             for r in cfg.robots if r.ft_sensor is not None}
        self._gt_pub = self.create_publisher(GroundTruth, topics.GROUND_TRUTH_RELATIVE, GROUND_TRUTH_QOS)
        self._cmd_subs = [self.create_subscription(JointCommand, rel(k, topics.JOINT_COMMAND),
                                                   lambda data, k=k: self._on_command(k, data), STREAM_QOS,
                                                   raw=True)
                          for k in range(cfg.n_robots)]
        self._reset_srv = self.create_service(ResetArm, topics.RESET_ARM_PRIVATE, self._on_reset)
        # the same wait set serves the reset and the parameter services (no executor spins this node)
        self._waiter = WaitLoop(self.context, self._cmd_subs, list(self.services))
        self.visuals = BridgeVisuals(self, cfg, self.cell.dt, self.p["visualization.period_s"])
        self.diagnostics = DiagnosticsPublisher(self, self.p["diagnostics.period_s"])
        self._step_rate = RateWindow()
        self._sim_rate = (time.monotonic(), 0.0)
        self._status_every = max(1, int(round(self.p["status_period_s"] / self.cell.dt)))
        self._last_code = [None] * cfg.n_robots
        self._rejections = [Counter() for _ in range(cfg.n_robots)]
        self._last_log = [0.0] * cfg.n_robots
        self._last_reject_text = [""] * cfg.n_robots
        self.pacing = _Pacing()
        self._timeouts = 0
        self._t_start = time.monotonic()

    # ------------------------------------------------------------ callbacks
    def _on_command(self, k: int, data: bytes) -> None:
        try:
            robot_id, seq, mode, values = wire.joint_command_fields(data)
        except wire.CdrError as exc:
            self._rejections[k]["malformed message"] += 1
            self._last_reject_text[k] = str(exc)
            self._log_rejections(k)
            return
        reason = self.cell.submit(k, seq, mode, values, claimed_id=robot_id)
        if reason is not None:
            self._rejections[k][reason.value] += 1
            self._last_reject_text[k] = f"seq {seq} mode {mode} robot_id {robot_id} {len(values)} values"
            self._log_rejections(k)

    def _log_rejections(self, k: int, force: bool = False) -> None:
        now = time.monotonic()
        counts = self._rejections[k]
        if not counts or (not force and now - self._last_log[k] < self.p["log_period_s"]):
            return
        detail = ", ".join(f"{reason}: {n}" for reason, n in sorted(counts.items()))
        self.get_logger().warning(f"robot {k}: {sum(counts.values())} commands rejected ({detail}); "
                                  f"last: {self._last_reject_text[k]}")
        counts.clear()
        self._last_log[k] = now

    def _on_reset(self, request: Any, response: Any) -> Any:
        ids = range(len(self.cell.arms)) if request.robot_id == request.ALL else [int(request.robot_id)]
        results = [self.cell.reset_arm(k) for k in ids]
        response.success = all(ok for ok, _ in results)
        response.message = "; ".join(text for _, text in results)
        self.get_logger().info(f"reset_arm({request.robot_id}): {response.message}")
        for k in ids:
            if 0 <= k < len(self.cell.arms):
                self._publish_status(k, self.cell.time_ns)
        return response

    # ------------------------------------------------------------ publishing
    def _publish_states(self, samples: tuple[ArmSample, ...]) -> None:
        self._clock_pub.publish(wire.clock_bytes(self.cell.time_ns))
        for s in samples:
            self._state_pubs[s.robot_id].publish(self._state_writers[s.robot_id].pack(s))

    def _publish_status(self, k: int, stamp_ns: int) -> None:
        info = self.cell.status(k)
        self._status_pubs[k].publish(M.arm_status_msg(info, stamp_ns))
        if info.code != self._last_code[k]:
            if self._last_code[k] is not None and info.code != Code.OK:
                self.get_logger().error(f"robot {k}: {info.code.name} {info.text}")
            elif self._last_code[k] is not None:
                self.get_logger().info(f"robot {k}: back to OK")
            self._last_code[k] = info.code

    def _publish_outputs(self, out: StepOutput, step: int) -> None:
        for w in out.wrenches:
            self._wrench_pubs[w.robot_id].publish(M.wrench_msg(w))
        if step % self.p["ground_truth_rate_divisor"] == 0:
            self._gt_pub.publish(self._gt_writer.pack(out.ground_truth, out.stamp_ns))
        if self.visuals.due(step):
            self.visuals.publish(out.ground_truth, out.stamp_ns)
        periodic = step % self._status_every == 0
        for k in range(len(self.cell.arms)):
            if periodic or self.cell.arms[k].hw.status.code != self._last_code[k]:
                self._publish_status(k, out.stamp_ns)

    # ------------------------------------------------------------ loops
    def _spin(self, timeout: float, pending: Sequence[int] | None = None) -> None:
        """Handle the inputs that arrive within ``timeout`` [s] (commands, reset requests).

        ``pending``: the arms whose commands the step still waits for; only the last one's command
        (or a service request) ends the wait, and every command queued by then is taken in the same
        wake-up: the answers of a team come within a fraction of a period of each other, so this
        saves most of the wake-ups that one per command would cost (each a few tens of us of CPU
        and a context switch on a machine whose cores the robot nodes need)."""
        self._waiter.spin_once(timeout, None if not pending else [self._cmd_subs[pending[-1]]])

    def _unmatched(self) -> list[int]:
        """Arms whose state has no subscriber or whose command topic has no publisher."""
        return [k for k in range(len(self.cell.arms))
                if self._state_pubs[k].get_subscription_count() == 0
                or self._cmd_subs[k].get_publisher_count() == 0]

    def _unheard(self) -> list[str]:
        """Streams with fewer subscribers than ``start_recorders`` besides their controller."""
        extra = self.p["start_recorders"]
        if extra == 0:
            return []
        needed = [(self._clock_pub, extra), (self._gt_pub, extra)]
        for k in range(len(self.cell.arms)):
            needed += [(self._state_pubs[k], 1 + extra), (self._status_pubs[k], extra)]
        needed += [(pub, extra) for pub in self._wrench_pubs.values()]
        return [pub.topic_name for pub, n in needed if pub.get_subscription_count() < n]

    def _wait_for_peers(self) -> None:
        deadline = time.monotonic() + self.p["start_timeout_s"]
        next_clock = 0.0
        while not self._stop():
            missing, unheard = self._unmatched(), self._unheard()
            now = time.monotonic()
            if not (missing or unheard) or now >= deadline:
                if missing:
                    self.get_logger().warning(f"start: arms {missing} have no controller after "
                                              f"{self.p['start_timeout_s']} s; starting without them")
                if unheard:
                    self.get_logger().warning(f"start: {unheard} have no recorder after "
                                              f"{self.p['start_timeout_s']} s; starting without it")
                if not (missing or unheard):  # matched here; let the other side's discovery of the bridge finish too
                    settle = now + self.p["start_settle_s"]
                    while not self._stop() and time.monotonic() < settle:
                        self._clock_pub.publish(M.clock_msg(self.cell.time_ns))
                        self._spin(min(_START_CLOCK_PERIOD, settle - time.monotonic()))
                return
            self._between_steps()
            if now >= next_clock:  # let use_sim_time nodes see t = 0 while they start
                self._clock_pub.publish(M.clock_msg(self.cell.time_ns))
                next_clock = now + _START_CLOCK_PERIOD
            self._spin(min(0.02, deadline - now))

    def _between_steps(self) -> None:
        """Between two steps: apply a validated parameter change, publish /diagnostics when due."""
        change = self._live.take() if self._live.pending else None
        if change is not None:
            self.p = change.values
            self._status_every = max(1, int(round(self.p["status_period_s"] / self.cell.dt)))
            self.visuals.set_period(self.p["visualization.period_s"])
            self.diagnostics.period_s = self.p["diagnostics.period_s"]
            self.get_logger().info(f"parameters {', '.join(change.changed)} applied before step {self.cell.step_index} "
                                   f"(t = {self.cell.time_ns * 1e-9:.6f} s)")
        if self.diagnostics.due():
            now, sim = time.monotonic(), self.cell.time_ns * 1e-9
            wall0, sim0 = self._sim_rate
            factor = (sim - sim0) / (now - wall0) if now > wall0 else 0.0
            self._sim_rate = (now, sim)
            self.diagnostics.publish(self.cell.time_ns, diagnostic_statuses(
                self.get_name(), self.p["mode"], self.cell, self._step_rate.rate(self.cell.step_index), factor,
                self._timeouts, self.pacing.overruns, self.pacing.slip_s))

    def _done(self) -> bool:
        limit = self.p["duration_s"]
        return self._stop() or (limit > 0 and self.cell.time_ns * 1e-9 >= limit - 1e-12)

    def run(self) -> None:
        for k in range(len(self.cell.arms)):
            self._publish_status(k, 0)
        self._wait_for_peers()
        # Everything built so far (models, imports) lives to the end: move it out of the collector's
        # generations, so that a full collection during the loop only scans the per-step garbage.
        gc.collect()
        gc.freeze()
        apply_and_log(self.p["thread_priority"], self.get_logger())
        self._t_start = time.monotonic()
        if self.p["mode"] == "lockstep":
            self._run_lockstep()
        else:
            self._run_realtime()

    def _run_lockstep(self) -> None:
        cell, timeout = self.cell, self.p["lockstep_timeout_s"]
        subs = self._cmd_subs
        while not self._done():
            self._between_steps()
            step = cell.step_index
            samples = cell.begin_step()
            self._publish_states(samples)
            t_pub = time.monotonic()
            self.pacing.publish_times.append(t_pub)
            while True:
                pending = [k for k in cell.waiting_for() if subs[k].get_publisher_count() > 0]
                if not pending or self._stop():
                    break
                remaining = timeout - (time.monotonic() - t_pub)
                if remaining <= 0.0:
                    self._timeouts += 1
                    break
                self._spin(min(remaining, 0.05), pending)
            self._publish_outputs(cell.finish_step(), step)

    def _run_realtime(self) -> None:
        """Publish state s at its wall time; integrate at the next publication time.

        Every state gets at least ``_MIN_WINDOW`` periods for its commands, also while the loop
        catches up a small delay; a delay beyond ``realtime_max_lag`` periods (the bridge itself was not
        scheduled) shifts the schedule instead (an overrun), so that the bridge's own stall does not
        turn into missed commands of the controllers.
        """
        cell = self.cell
        period = cell.dt / self.p["realtime_factor"]
        max_lag = self.p["realtime_max_lag"] * period
        next_pub = time.monotonic()
        while not self._done():
            self._between_steps()
            while True:  # until the publication time: callbacks (late commands, resets)
                wait = next_pub - time.monotonic()
                if wait <= 0.0:
                    break
                self._spin(wait)
            now = time.monotonic()
            if now - next_pub > max_lag:  # far behind: shift the schedule
                self.pacing.overruns += 1
                self.pacing.slip_s += now - next_pub
                next_pub = now
            self.pacing.publish_times.append(now)
            self.pacing.lateness.append(now - next_pub)
            step = cell.step_index
            self._publish_states(cell.begin_step())
            deadline = max(next_pub + period, now + _MIN_WINDOW * period)
            while (pending := cell.waiting_for()) and not self._stop():
                remaining = deadline - time.monotonic()
                if remaining <= 0.0:
                    break
                self._spin(remaining, pending)
            self._publish_outputs(cell.finish_step(), step)
            next_pub = deadline

    # ------------------------------------------------------------ shutdown
    def report(self) -> dict[str, Any]:
        cell = self.cell
        wall = time.monotonic() - self._t_start
        sim = cell.time_ns * 1e-9
        period = cell.dt / (self.p["realtime_factor"] if self.p["mode"] == "realtime" else 1.0)
        return {"mode": self.p["mode"], "steps": cell.step_index, "sim_time_s": sim, "wall_time_s": wall,
                "realtime_factor": sim / wall if wall > 0 else None, "lockstep_timeouts": self._timeouts,
                "pacing": self.pacing.summary(period), "unknown_robot_commands": cell.unknown_robot_commands,
                "arms": [{"robot_id": s.robot_id, "code": s.code.name, "text": s.text, "seq": s.seq,
                          "missed_commands": s.missed_commands, "rejected_commands": s.rejected_commands}
                         for s in (cell.status(k) for k in range(len(cell.arms)))]}

    def close(self) -> None:
        try:
            for k in range(len(self.cell.arms)):
                self._log_rejections(k, force=True)
            rep = self.report()
            self.get_logger().info(
                f"stopped after {rep['steps']} steps: sim {rep['sim_time_s']:.3f} s in wall "
                f"{rep['wall_time_s']:.3f} s (x{rep['realtime_factor'] or 0:.2f}), "
                f"{rep['lockstep_timeouts']} lockstep timeouts")
            if self.p["stats_file"]:
                path = Path(self.p["stats_file"])
                path.parent.mkdir(parents=True, exist_ok=True)
                path.write_text(json.dumps(rep, indent=2))
        finally:
            self.destroy_node()


def main(argv: list[str] | None = None) -> int:
    """Entry point (console script ``bridge_node``)."""
    return run_node(argv, "bridge_node", lambda: help_text("coop_sim_bridge bridge_node", SUMMARY, PARAMS), _serve)


def _serve(stop: StopRequest) -> int:
    node = BridgeNode(stop)
    try:
        node.run()
        return 0
    finally:
        node.close()


if __name__ == "__main__":
    sys.exit(main())
