"""The robot node: one OS process per robot running robot k's whole decentralized controller.

    ros2 run coop_admittance robot_node --ros-args -p robot_id:=K --params-file PARAMS.yaml

Thin shell over :class:`coop_admittance.controller.CooperativeController` (all the math):
parameters (declared once in :mod:`coop_admittance.robot_params`), publishers and subscriptions
with explicit QoS, and the tick. Topics (coop_estimator.topics):

* in:  ``/robot_k/arm_state`` (own arm), ``/robot_k/arm_status`` (bridge), ``/robot_k/wrist_wrench``
  (ESTUN), ``/robot_j/wrench_bank`` for every in-neighbour j ONLY (so any strongly connected
  digraph works by configuration alone);
* out: ``/robot_k/joint_command`` (one per arm sample, seq echoed), ``/robot_k/wrench_bank``
  (every tick), ``/robot_k/controller_status`` (every ``status.divisor`` ticks and on a state change).

Synchronization: the in-neighbours' banks go through a message_filters synchronizer
(``sync.policy`` exact -> TimeSynchronizer, approximate -> ApproximateTimeSynchronizer with
``sync.slop_s``; ``sync.implementation`` picks ROS' package when importable or coop's own). The
tick is triggered by the own arm sample of control instant t_k and merges the newest synchronized
set. In ``control.mode: lockstep`` the tick waits until the set of the PREVIOUS control instant
t_{k-1} has arrived (each bank of t_{k-1} was published before its robot answered t_{k-1}, so it
exists; DDS only does not order it against the arm sample): the run is then deterministic. A tick
waits at most ``control.lockstep_wait_s`` of wall time, so a dead neighbour cannot freeze it (its
age then grows and the robot goes to HOLD). In realtime mode the tick never waits, and when
several arm samples queued up only the newest is used (the others count as missed cycles).

Bad input never stops the node: an arm sample with wrong sizes or NaN sends it to HOLD for that
tick; a bank with NaN, a wrong size, an unknown or non-neighbour sender or a stamp going backwards
is dropped and counted (``ControllerStatus.invalid_messages``), with a rate-limited log line.
The command is always finite and within the arm's limits (CLIK's guarantee, re-checked here).
"""

from __future__ import annotations

import signal
import sys
import time
from typing import Any

import numpy as np
import rclpy
from coop_msgs.msg import ArmState, ArmStatus, ControllerStatus, JointCommand, WrenchBank
from geometry_msgs.msg import WrenchStamped
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from coop_admittance import messages as m
from coop_admittance.controller import ArmSample, CooperativeController, State, TickResult
from coop_admittance.robot_params import SPECS, NodeOptions, build
from coop_estimator import topics
from coop_estimator.consensus import ConsensusInputError
from coop_estimator.errors import CoopError
from coop_estimator.hot_loop import HotLoop
from coop_estimator.message_filters import load_message_filters
from coop_estimator.ros_params import declare_and_read, help_text

#: Control-path streams: reliable (lockstep must not lose a sample), deep enough for bursts.
STREAM_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100, reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.VOLATILE)
#: The bridge's arm status is latched (transient local): a late subscriber gets the current one.
STATUS_IN_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                           durability=DurabilityPolicy.TRANSIENT_LOCAL)
STATUS_OUT_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100, reliability=ReliabilityPolicy.RELIABLE,
                            durability=DurabilityPolicy.VOLATILE)

SUMMARY = ("One robot of a cooperative team (seed 001): momentum observer / wrist F/T, consensus bank "
           "over the in-neighbours, external and internal admittance, CLIK; joint commands to its arm.")


class RobotNode(Node):
    """ROS shell of one robot's controller (module docstring)."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("robot", **kwargs)
        values = declare_and_read(self, SPECS)
        config, options = build(values)
        self.options: NodeOptions = options
        self.controller = CooperativeController(config)
        k = options.robot_id
        self.k = k
        self.n_joints = self.controller.model.n
        self.team = options.team_size
        self._mode = JointCommand.MODE_VELOCITY if options.hardware == "panda_fci" else JointCommand.MODE_POSITION
        self._period_ns = int(round(options.period_s * 1e9))
        self.cmd_pub = self.create_publisher(JointCommand, topics.joint_command(k), STREAM_QOS)
        self.bank_pub = self.create_publisher(WrenchBank, topics.wrench_bank(k), STREAM_QOS)
        self.status_pub = self.create_publisher(ControllerStatus, topics.controller_status(k), STATUS_OUT_QOS)
        hot = [self.create_subscription(ArmState, topics.arm_state(k), self._on_arm_state, STREAM_QOS)]
        if options.hardware == "estun_ethercat":
            hot.append(self.create_subscription(WrenchStamped, topics.wrist_wrench(k), self._on_wrist, STREAM_QOS))
        self.create_subscription(ArmStatus, topics.arm_status(k), self._on_arm_status, STATUS_IN_QOS)
        mf = load_message_filters(options.sync_implementation)
        self._mf_subs = [mf.Subscriber(self, WrenchBank, topics.wrench_bank(j), qos_profile=STREAM_QOS)
                         for j in options.in_neighbours]
        if options.sync_policy == "exact":
            self.sync = mf.TimeSynchronizer(self._mf_subs, options.sync_queue_size)
        else:
            self.sync = mf.ApproximateTimeSynchronizer(self._mf_subs, options.sync_queue_size, options.sync_slop_s)
        self.sync.registerCallback(self._on_banks)
        hot += [s.sub for s in self._mf_subs]
        self.executor_ = SingleThreadedExecutor(context=self.context)
        self.executor_.add_node(self)
        self.loop = HotLoop(self, hot, self.executor_)
        # tick bookkeeping
        self._pending: ArmState | None = None
        self._pending_since = 0.0
        self._wrist: dict[int, np.ndarray] = {}
        self._synced_ns = -1
        self._neighbour_seq = {j: 0 for j in options.in_neighbours}
        self._prev_tick_ns: int | None = None
        self._prev_tick_wall: float | None = None
        self._seq = 0
        self._ticks = 0
        self._last_state: State | None = None
        self.counters = {"dropped_messages": 0, "invalid_messages": 0, "missed_cycles": 0}
        self._last_log = 0.0
        self.get_logger().info(
            f"robot {k}/{self.team}: {options.hardware}, in-neighbours {list(options.in_neighbours)}, "
            f"{options.mode}, sync {options.sync_policy} ({type(self.sync).__module__})")

    # ----------------------------------------------------------------------------- callbacks
    def _on_arm_state(self, msg: ArmState) -> None:
        if self._pending is not None:
            self.counters["missed_cycles"] += 1  # realtime: an older sample never got its tick
        self._pending = msg
        self._pending_since = time.monotonic()

    def _on_wrist(self, msg: WrenchStamped) -> None:
        self._wrist[m.stamp_ns(msg.header.stamp)] = m.wrench_array(msg.wrench)
        if len(self._wrist) > 16:
            del self._wrist[min(self._wrist)]

    def _on_arm_status(self, msg: ArmStatus) -> None:
        self.controller.set_arm_status(msg.code == ArmStatus.OK, msg.text)

    def _on_banks(self, *banks: WrenchBank) -> None:
        """A synchronized set: one bank per in-neighbour, in in_neighbours order."""
        stamp = None
        for j, msg in zip(self.options.in_neighbours, banks):
            stamp = m.stamp_ns(msg.header.stamp)
            problem = self._bank_problem(j, msg)
            if problem:
                self._invalid(f"bank from robot {j} dropped: {problem}")
                continue
            try:
                self.controller.receive_bank(j, stamp * 1e-9, np.asarray(msg.wrenches, dtype=float).reshape(self.team, 6))
            except ConsensusInputError as exc:
                self._invalid(f"bank from robot {j} dropped: {exc}")
                continue
            self._neighbour_seq[j] = msg.seq
        if stamp is not None:
            self._synced_ns = max(self._synced_ns, stamp)

    def _bank_problem(self, j: int, msg: WrenchBank) -> str:
        if msg.sender_id != j:
            return f"sender_id {msg.sender_id} on robot {j}'s topic"
        if msg.team_size != self.team:
            return f"team_size {msg.team_size}, expected {self.team}"
        if len(msg.wrenches) != 6 * self.team:
            return f"{len(msg.wrenches)} wrench values, expected {6 * self.team}"
        return ""

    def _invalid(self, text: str) -> None:
        self.counters["invalid_messages"] += 1
        now = time.monotonic()
        if now - self._last_log > 1.0:
            self._last_log = now
            self.get_logger().warning(f"{text} ({self.counters['invalid_messages']} invalid so far)")

    # ----------------------------------------------------------------------------- tick
    def ready_to_tick(self) -> bool:
        """A pending arm sample whose inputs are complete (lockstep) or any pending one (realtime)."""
        msg = self._pending
        if msg is None:
            return False
        if self.options.hardware == "estun_ethercat" and m.stamp_ns(msg.header.stamp) not in self._wrist:
            if time.monotonic() - self._pending_since < self.options.lockstep_wait_s:
                return False
        if self.options.mode == "realtime" or self._prev_tick_ns is None:
            return True
        if self._synced_ns >= self._prev_tick_ns:
            return True
        return time.monotonic() - self._pending_since >= self.options.lockstep_wait_s

    def tick(self) -> None:
        msg, self._pending = self._pending, None
        t_ns = m.stamp_ns(msg.header.stamp)
        js = msg.joint_state
        n = self.n_joints
        q, qd, tau = (m.as_float_array(a, n) for a in (js.position, js.velocity, js.effort))
        wrist = self._wrist.pop(t_ns, None)
        problem = ""
        if msg.robot_id != self.k:
            problem = f"arm_state robot_id {msg.robot_id} on robot {self.k}'s topic"
        elif q is None or qd is None or (tau is None and self.options.hardware == "panda_fci"):
            problem = f"arm_state with {len(js.position)}/{len(js.velocity)}/{len(js.effort)} values, expected {n}"
        elif not (np.all(np.isfinite(q)) and np.all(np.isfinite(qd)) and (tau is None or np.all(np.isfinite(tau)))):
            problem = "arm_state with NaN or inf"
        elif self._prev_tick_ns is not None and t_ns <= self._prev_tick_ns:
            problem = f"arm_state stamp {t_ns * 1e-9:.6f} s not after the previous {self._prev_tick_ns * 1e-9:.6f} s"
        if problem:
            self._invalid(problem)
            result = self.controller.hold(ArmSample(t_ns * 1e-9, msg.seq, np.zeros(n), np.zeros(n), np.zeros(n)),
                                          problem)
        else:
            if tau is None:
                tau = np.zeros(n)
            result = self.controller.tick(ArmSample(t_ns * 1e-9, msg.seq, q, qd, tau, wrist))
            self._prev_tick_ns = t_ns
        self._publish(msg, t_ns, result)

    def _publish(self, msg: ArmState, t_ns: int, r: TickResult) -> None:
        stamp = msg.header.stamp
        cmd = JointCommand()
        cmd.header.stamp = stamp
        cmd.header.frame_id = topics.base_frame(self.k)
        cmd.robot_id = self.k
        cmd.seq = msg.seq
        cmd.mode = self._mode
        cmd.values = m.doubles(r.command)
        self.cmd_pub.publish(cmd)
        self._seq += 1
        bank = WrenchBank()
        bank.header.stamp = stamp
        bank.header.frame_id = topics.WORLD_FRAME
        bank.sender_id = self.k
        bank.seq = self._seq
        bank.team_size = self.team
        bank.wrenches = m.doubles(r.bank.ravel())
        self.bank_pub.publish(bank)
        now = time.monotonic()
        period = 0.0 if self._prev_tick_wall is None else now - self._prev_tick_wall
        self._prev_tick_wall = now
        self._ticks += 1
        if self._ticks % self.options.status_divisor == 0 or r.state != self._last_state:
            self.status_pub.publish(self._status(stamp, r, period))
        if r.state != self._last_state:
            self.get_logger().info(f"state {r.state.name}" + (f": {r.reason}" if r.reason else ""))
        self._last_state = r.state

    def _status(self, stamp: Any, r: TickResult, period: float) -> ControllerStatus:
        s = ControllerStatus()
        s.header.stamp = stamp
        s.header.frame_id = topics.WORLD_FRAME
        s.robot_id = self.k
        s.state = int(r.state)
        s.reason = r.reason
        s.seq = self._seq
        s.own_wrench = m.wrench_msg(r.h_own)
        s.object_wrench = m.wrench_msg(r.h_o)
        s.environment_wrench = m.wrench_msg(r.gamma_env)
        s.internal_wrench = m.wrench_msg(r.h_int)
        s.object_desired = m.pose_msg(r.x_od)
        s.object_reference = m.pose_msg(r.x_or)
        s.object_reference_twist = m.twist_msg(r.xd_or)
        s.ee_desired = m.pose_msg(r.x_di)
        s.ee_reference = m.pose_msg(r.x_ri)
        s.ee_measured = m.pose_msg(r.x_ee)
        s.loop_period = period
        s.loop_jitter = abs(period - self.options.period_s) if period else 0.0
        s.compute_time = r.compute_s
        s.missed_cycles = self.counters["missed_cycles"]
        stats = self.sync.stats() if hasattr(self.sync, "stats") else None
        s.dropped_messages = self.counters["dropped_messages"] + (stats.dropped_total if stats else 0)
        s.invalid_messages = self.counters["invalid_messages"]
        s.stale_events = self.controller.counters["stale_events"]
        ages = self.controller.bank.ages(m.stamp_ns(stamp) * 1e-9)
        s.in_neighbours = list(self.options.in_neighbours)
        s.neighbour_age = [float(min(ages.get(j, float("inf")), 1e9)) for j in self.options.in_neighbours]
        s.neighbour_seq = [int(self._neighbour_seq[j]) for j in self.options.in_neighbours]
        return s

    # ----------------------------------------------------------------------------- loop
    def spin(self, stop: list[bool]) -> None:
        """Serve the node until ``stop[0]`` is set or the context shuts down."""
        while not stop[0] and self.context.ok():
            self.loop.spin_once(0.005 if self._pending is None else 0.0005)
            if self.ready_to_tick():
                self.tick()


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv if argv is None else argv)
    if "-h" in argv[1:] or "--help" in argv[1:]:
        sys.stdout.write(help_text("coop_admittance robot_node", SUMMARY, SPECS))
        return 0
    stop = [False]

    def _request_stop(signum: int, frame: Any) -> None:
        stop[0] = True

    rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    signal.signal(signal.SIGINT, _request_stop)
    signal.signal(signal.SIGTERM, _request_stop)
    node = None
    code = 0
    try:
        node = RobotNode()
        node.spin(stop)
    except CoopError as exc:
        print(f"robot_node: {exc}", file=sys.stderr)
        code = 2
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return code


if __name__ == "__main__":
    sys.exit(main())
