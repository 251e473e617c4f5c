"""The robot node: one OS process per robot running robot k's whole decentralized controller.

    ros2 run coop_admittance robot_node --ros-args -r __ns:=/robot_K --params-file PARAMS.yaml

A shell: parameters (declared once in :mod:`coop_admittance.robot_params`), publishers and
subscriptions with explicit QoS (:mod:`coop_estimator.ros.qos`), the loop, and calls into the
robot-I/O core (:class:`coop_admittance.robot_io.RobotIO`: arrival checks, synchronized sets and
their merge, the lockstep gate, the wrist-reading choice, the command guard) and through it the
controller (:class:`coop_admittance.controller.CooperativeController`: all the math). Topics
(:mod:`coop_estimator.ros.topics`). The node is ``controller`` in the namespace ``/robot_k``; its own
topics are relative names, the in-neighbours' banks absolute names of the sibling namespaces, and
``robot_id`` and the namespace must agree (either one alone is enough; :mod:`coop_estimator.ros.naming`):

* in:  ``arm_state`` (own arm), ``arm_status`` (bridge), ``wrist_wrench`` (F/T arms), and
  ``/robot_j/wrench_bank`` for every in-neighbour j ONLY (so any strongly connected digraph works by
  configuration alone; a remap rule re-routes one; a bank also carries what the sender's law
  shares, ``law_shared``, e.g. seed 003's parameter copy);
* out: ``joint_command`` (one per arm sample, seq echoed), ``wrench_bank`` (every tick),
  ``controller_status`` (every ``status.divisor`` ticks and on a state change); for RViz and
  Foxglove ``robot_description``, ``joint_states``, ``markers``, ``/tf``, ``/tf_static``
  (:mod:`coop_admittance.robot_visuals`, every ``visualization.period_s`` of control time) and
  ``/diagnostics`` (:mod:`coop_admittance.robot_diagnostics`, every ``diagnostics.period_s`` of wall time).

Parameters: the filters' gains, dead-zones and switches and the output periods can be changed while
the node runs (:mod:`coop_admittance.robot_params_live`); a change is validated in the set-callback
and applied between two ticks, before the next one, and reported on ``/diagnostics`` with that
tick's control instant. Every other parameter is read-only.

Synchronization: the banks that pass their checks go through a message_filters synchronizer
(``sync.policy`` exact -> TimeSynchronizer, approximate -> ApproximateTimeSynchronizer with
``sync.slop_s``; ``sync.implementation`` picks ROS' package when importable or coop's own), fed by
one ``SimpleFilter`` per in-neighbour; its sets go to the core.

Messages: ``ArmState`` and ``WrenchBank`` are read in place from their serialized bytes, and
``JointCommand`` and ``WrenchBank`` are published from pre-serialized templates
(:mod:`coop_estimator.ros.cdr`: rclpy's message conversions cost more than the middleware here).

Publication order: in lockstep the bank goes out before the command (a neighbour's next tick waits
for the bank, the bridge's next step for the command); in realtime the command goes first (it has
the 1 ms deadline). With ``stats_file`` set, the node writes at exit its counters and the wall time
of every stage of its loop (:mod:`coop_admittance.loop_stats`).
"""

from __future__ import annotations

import gc
import json
import sys
import time
from pathlib import Path
from typing import Any, Callable

from coop_msgs.msg import ArmState, ArmStatus, ControllerStatus, JointCommand, WrenchBank
from geometry_msgs.msg import WrenchStamped
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

from coop_admittance.controller import CooperativeController
from coop_admittance.loop_stats import LoopStats, TimedWaitLoop
from coop_admittance.own_wrench import source_kind
from coop_admittance.robot_diagnostics import loop_status, parameter_status
from coop_admittance.robot_io import RobotIO, TickOutcome
from coop_admittance.robot_params import SPECS, NodeOptions, build
from coop_admittance.robot_visuals import RobotVisuals
from coop_admittance.status_msg import status_cdr
from coop_estimator.errors import ConfigurationError
from coop_estimator.ros import cdr, naming, topics
from coop_estimator.ros.diagnostics import DiagnosticsPublisher, RateWindow
from coop_estimator.ros.live_params import LiveParameters, StagedChange
from coop_estimator.ros.convert import stamp_ns, wrench_array
from coop_estimator.ros.message_filters import load_message_filters
from coop_estimator.ros.node_cli import StopRequest, run_node
from coop_estimator.ros.params import declare_and_read, help_text
from coop_estimator.ros.qos import BANK_QOS, LATCHED_QOS, STREAM_QOS
from coop_estimator.ros.thread_priority import apply_and_log

SUMMARY = ("One robot of a cooperative team: momentum observer / wrist F/T, consensus bank over the "
           "in-neighbours, a control law (seed 001's admittance by default); joint commands to its arm.")
#: Wall time between two housekeeping passes (parameter services; one pass costs ~1-3 ms here) [s].
HOUSEKEEPING_PERIOD_S = 0.25
#: Longest idle wait of one loop iteration [s] (how fast a stop request is seen).
_IDLE_WAIT_S = 0.005


class RobotNode(Node):
    """ROS shell of one robot's controller (module docstring)."""

    def __init__(self, identity: naming.RobotIdentity | None = None, overrides: list | None = None,
                 **kwargs: Any) -> None:
        """``identity, overrides``: from :func:`coop_estimator.ros.naming.probe_robot_identity` (the
        executable); None (in-process use): the robot id of ``parameter_overrides`` names the
        namespace. ``kwargs`` go to rclpy's Node (``context``, ``parameter_overrides``, ...)."""
        overrides = list(overrides or []) + list(kwargs.pop("parameter_overrides", None) or [])
        if identity is None:
            given = {p.name: p.value for p in overrides}.get("robot_id")
            identity = naming.robot_identity(kwargs.get("namespace") or "/", given)
        super().__init__(naming.NODE_NAME, namespace=identity.namespace if identity.derived_namespace else
                         kwargs.pop("namespace", None), parameter_overrides=overrides, **kwargs)
        values = declare_and_read(self, SPECS, strict_for="coop_admittance robot_node")
        if values["robot_id"] != identity.robot_id:  # the probe read the same overrides: not expected
            raise ConfigurationError("robot_id", values["robot_id"], f"{identity.robot_id} ({identity.namespace})")
        config, options = build(values)
        self.options: NodeOptions = options
        self.controller = CooperativeController(config)
        k = self.k = options.robot_id
        ns = self.get_namespace()
        self.team, self.in_neighbours = options.team_size, options.in_neighbours
        self._lockstep = options.mode == "lockstep"
        self.io = RobotIO(self.controller, self._lockstep, options.lockstep_wait_s, options.stale_timeout_s,
                          log=self._log, link=options.link, sync_policy=options.sync_policy,
                          periods_ns={j: int(round(p * 1e9)) for j, p in enumerate(options.periods_s)})
        self.stats = LoopStats(self.controller.stages, record=bool(options.stats_file))
        # publishers, with pre-serialized messages
        self.cmd_pub = self.create_publisher(JointCommand, topics.JOINT_COMMAND, STREAM_QOS)
        self.bank_pub = self.create_publisher(WrenchBank, topics.WRENCH_BANK, BANK_QOS)
        self.status_pub = self.create_publisher(ControllerStatus, topics.CONTROLLER_STATUS, STREAM_QOS)
        self._cmd_writer = cdr.JointCommandWriter(topics.base_frame(k), k, int(self.controller.command_kind),
                                                  self.controller.model.n)
        self._bank_writer = cdr.WrenchBankWriter(topics.WORLD_FRAME, k, self.team, self.controller.shared_size)
        # subscriptions: own arm, arm status, wrist sensor, and the in-neighbours' banks only
        self._arm_sub = self.create_subscription(ArmState, topics.ARM_STATE, self._on_arm_state, STREAM_QOS,
                                                 raw=True)
        hot = [self._arm_sub, self.create_subscription(
            ArmStatus, topics.ARM_STATUS, lambda s: self.io.on_arm_status(s.code == ArmStatus.OK, s.text),
            LATCHED_QOS)]
        if source_kind(options.hardware) == "wrist":
            hot.append(self.create_subscription(WrenchStamped, topics.WRIST_WRENCH, self._on_wrist, STREAM_QOS))
        mf = load_message_filters(options.sync_implementation)
        self._sources = {j: mf.SimpleFilter() for j in self.in_neighbours}
        self._bank_subs = [self.create_subscription(WrenchBank, naming.neighbour_topic(ns, j, topics.WRENCH_BANK),
                                                    lambda data, j=j: self._on_bank(j, data), BANK_QOS, raw=True)
                           for j in self.in_neighbours]
        inputs = [self._sources[j] for j in self.in_neighbours]
        if options.sync_policy == "latest":  # no sets: each in-neighbour's newest bank (robot_io.latest)
            for j in self.in_neighbours:
                self._sources[j].registerCallback(lambda msg, j=j: self.io.on_latest(j, msg))
            self.sync = None
        else:
            self.sync = (mf.TimeSynchronizer(inputs, options.sync_queue_size) if options.sync_policy == "exact"
                         else mf.ApproximateTimeSynchronizer(inputs, options.sync_queue_size, options.sync_slop_s))
            self.sync.registerCallback(self.io.on_synchronized)
        self.executor_ = SingleThreadedExecutor(context=self.context)
        self.executor_.add_node(self)
        self.loop = TimedWaitLoop(self.context, hot + self._bank_subs, self.executor_, HOUSEKEEPING_PERIOD_S,
                                  self.stats)
        self._wake_on_arm = hot  # between ticks only the own arm's messages wake the loop (spin)
        self._seq = self._ticks = 0
        self._last_state = None
        self._calibration = self.controller.startup_bias   # logged once calibrated, then None
        self._last_result = None
        self._prev_tick_wall: float | None = None
        self._t_start = time.monotonic()
        self._status_divisor = options.status_divisor
        self.visuals = RobotVisuals(self, self.controller, values["visualization.period_s"])
        self.diagnostics = DiagnosticsPublisher(self, values["diagnostics.period_s"])
        self._rates = (RateWindow(), RateWindow(start=0.0))  # wall, control time
        self.live = LiveParameters(self, SPECS, values, build)
        self._applied: tuple[float, int, dict] | None = None  # (control time, seq, changes) of the last change
        self.get_logger().info(
            f"robot {k}/{self.team} as {self.get_fully_qualified_name()}"
            f"{' (namespace from robot_id)' if identity.derived_namespace else ''}: {options.hardware}, law "
            f"{config.law}, in-neighbours {list(self.in_neighbours)}, {options.mode}, sync {options.sync_policy} "
            f"({type(self.sync).__module__})")

    def _log(self, level: str, text: str) -> None:
        getattr(self.get_logger(), level)(text)

    # ----------------------------------------------------------------------------- callbacks
    def _on_arm_state(self, data: bytes) -> None:
        try:
            self.io.on_arm_state(cdr.arm_state_view(data))
        except cdr.CdrError as exc:
            self.io.drop("arm_malformed", f"arm_state dropped: {exc}")

    def _on_wrist(self, msg: WrenchStamped) -> None:
        self.io.on_wrist(stamp_ns(msg.header.stamp), wrench_array(msg.wrench))

    def _on_bank(self, j: int, data: bytes) -> None:
        """A bank on in-neighbour j's topic: checked by the core, then handed to the synchronizer."""
        try:
            msg = cdr.wrench_bank_view(data)
        except cdr.CdrError as exc:
            self.io.drop("bank_malformed", f"bank on robot {j}'s topic dropped: {exc}")
            return
        if self.io.on_bank(j, msg):
            t0 = time.perf_counter()
            self._sources[j].signalMessage(msg)
            self.stats.pending["sync"] += time.perf_counter() - t0

    def _peers_matched(self) -> bool:
        """Lockstep start: every in-neighbour's bank publisher matched (its early banks then come
        from its transient-local history) and a command reader, or the first answer is lost."""
        return (all(sub.get_publisher_count() >= 1 for sub in self._bank_subs)
                and self.cmd_pub.get_subscription_count() >= 1)

    # ----------------------------------------------------------------------------- tick
    def tick(self) -> None:
        pc = time.perf_counter
        gate = time.monotonic() - self.io.pending_since  # sample arrival -> tick (lockstep: waiting for banks)
        if self.live.pending:  # a parameter change validated since the last tick: it takes effect now
            self._apply(self.live.take())
        t0 = pc()
        out = self.io.tick()
        self._publish(out, {"gate": gate, "merge": self.io.merge_s, "tick": pc() - t0 - self.io.merge_s})

    def _publish(self, out: TickOutcome, node_s: dict[str, float]) -> None:
        pc = time.perf_counter
        sample, r = out.sample, out.result
        t_ns = sample.stamp_ns
        self._seq += 1
        bank = self._bank_writer.pack(t_ns, self._seq, r.bank, r.ages, r.health, r.shared)
        cmd = None if out.command is None else self._cmd_writer.pack(t_ns, sample.seq, out.command)
        first, second = ((self.bank_pub, bank), (self.cmd_pub, cmd)) if self._lockstep else (
            (self.cmd_pub, cmd), (self.bank_pub, bank))
        t0 = pc()
        if first[1] is not None:
            first[0].publish(first[1])
        t1 = pc()
        response = time.monotonic() - self.io.pending_since
        if second[1] is not None:
            second[0].publish(second[1])
        t2 = pc()
        if self._lockstep:
            response = time.monotonic() - self.io.pending_since
        elif cmd is not None:
            self.io.late = self._newer_sample_waiting()
        now = time.monotonic()
        period = 0.0 if self._prev_tick_wall is None else now - self._prev_tick_wall
        self._prev_tick_wall = now
        self._ticks += 1
        changed = r.state != self._last_state
        if self._ticks % self._status_divisor == 0 or changed:
            sync = self.sync.stats() if hasattr(self.sync, "stats") else None
            self.status_pub.publish(status_cdr(self.controller, self.io, r, t_ns, self._seq, period,
                                               self.options.period_s, sync.dropped_total if sync else 0))
        if changed:
            self.get_logger().info(f"state {r.state.name}" + (f": {r.reason}" if r.reason else ""))
        if self._calibration is not None and self._calibration.calibrated:   # once: what the start-up found
            self.get_logger().info(self._calibration.describe())
            self._calibration = None
        self._last_state = r.state
        self._last_result = (t_ns, r.reason)
        t3 = pc()
        if self.visuals.due(self._ticks):
            self.visuals.publish(sample, r)
        node_s.update(publish_first=t1 - t0, publish_second=t2 - t1, status=t3 - t2, visuals=pc() - t3,
                      response=response)
        self.stats.tick(self.controller.stage_s, node_s)

    # ----------------------------------------------------------------------------- parameters, diagnostics
    def _apply(self, change: StagedChange) -> None:
        """Apply a validated parameter change before the pending tick (between two ticks)."""
        config, options = change.checked
        law_changed = [n for n in change.changed if n.startswith(("external.", "internal."))]
        if law_changed:
            self.controller.reconfigure_law(config.law_config)
        self._status_divisor = options.status_divisor
        self.visuals.set_period(change.values["visualization.period_s"])
        self.diagnostics.period_s = change.values["diagnostics.period_s"]
        t_ns = self.io.pending.stamp_ns
        self._applied = (t_ns * 1e-9, self._seq + 1, {n: change.values[n] for n in change.changed})
        self.get_logger().info(f"parameters {', '.join(change.changed)} applied before the tick at "
                               f"t = {t_ns * 1e-9:.6f} s (seq {self._seq + 1}), revision {self.live.revision}")
        self._publish_diagnostics(t_ns)

    def _publish_diagnostics(self, stamp_ns: int | None = None) -> None:
        t_ns, reason = self._last_result if self._last_result is not None else (0, "")
        stamp = t_ns if stamp_ns is None else stamp_ns
        name = self.get_name()
        applied_t, applied_seq, changed = self._applied if self._applied is not None else (None, None, {})
        ticks = self._ticks
        self.diagnostics.publish(stamp, [
            loop_status(name, self.k, self._last_state, reason, self.io, self.controller, ticks,
                        self._rates[0].rate(ticks), self._rates[1].rate(ticks, t_ns * 1e-9), t_ns * 1e-9),
            parameter_status(name, self.k, self.live.revision, self.live.refused, applied_t, applied_seq, changed)])

    def _newer_sample_waiting(self) -> bool:
        """Take the arm samples already received: if one is there, the command just sent was late
        (the bridge publishes the next sample at the command's deadline) and the arm will reuse its
        previous one."""
        handle = self._arm_sub.handle
        while (taken := handle.take_message(ArmState, True)) is not None:
            self._on_arm_state(taken[0])
        late = self.io.pending is not None
        self.io.counters["late_commands"] += int(late)
        return late

    # ----------------------------------------------------------------------------- loop
    def spin(self, stop: Callable[[], bool]) -> None:
        """Serve the node until ``stop()`` is True (a :class:`StopRequest`) or the context shuts down."""
        pc = time.perf_counter
        stats = self.stats
        while not stop() and self.context.ok():
            before = dict(stats.pending)
            t0 = pc()
            stats.loops += 1
            # no sample pending: the banks that come meanwhile are taken when the next sample
            # wakes the loop (before its tick); a pending sample waiting for banks wakes on them too
            wake = self._wake_on_arm if self.io.pending is None else None
            self.loop.spin_once(self.io.wait_timeout(_IDLE_WAIT_S), wake)
            busy = sum(stats.pending[k] - before[k] for k in ("take", "callbacks", "housekeeping"))
            stats.pending["wait"] += max(0.0, pc() - t0 - busy)
            if self.io.ready(self._peers_matched):
                self.tick()
            if self.diagnostics.due():
                self._publish_diagnostics()

    def report(self) -> dict[str, Any]:
        """Counters and per-stage timing (the stats file)."""
        sync_stats = self.sync.stats() if hasattr(self.sync, "stats") else None
        return {"robot_id": self.k, "mode": self.options.mode, "hardware": self.options.hardware,
                "law": self.controller.config.law, "in_neighbours": list(self.in_neighbours), "ticks": self._ticks,
                "tick_rate_hz": self.stats.rate_hz(), "wall_time_s": time.monotonic() - self._t_start,
                "state": self._last_state.name if self._last_state is not None else None,
                "counters": dict(self.io.counters), "invalid": dict(self.io.invalid),
                "controller": dict(self.controller.counters),
                "sync_dropped": sync_stats.dropped_total if sync_stats else None,
                "messages_taken": self.stats.messages, "loops": self.stats.loops, "stage_us": self.stats.summary(),
                "links": self.io.sets.summary() if hasattr(self.io.sets, "summary") else None,
                "response_within_period": self.stats.fraction_within("response", self.options.period_s)}

    def write_stats(self) -> None:
        if self.options.stats_file:
            path = Path(self.options.stats_file)
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(json.dumps(self.report(), indent=2))


def main(argv: list[str] | None = None) -> int:
    return run_node(argv, "robot_node", lambda: help_text("coop_admittance robot_node", SUMMARY, SPECS), _serve)


def _serve(stop: StopRequest) -> int:
    node = RobotNode(*naming.probe_robot_identity())
    try:
        gc.collect()
        gc.freeze()  # the start-up objects leave the collector's generations: shorter pauses at 1 kHz
        apply_and_log(node.options.thread_priority, node.get_logger())
        node.spin(stop)
        return 0
    finally:
        node.get_logger().info(f"stopped after {node._ticks} ticks")
        node.write_stats()
        node.executor_.remove_node(node)
        node.executor_.shutdown(timeout_sec=0.0)
        node.destroy_node()


if __name__ == "__main__":
    sys.exit(main())
