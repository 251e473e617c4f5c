"""The robot node's message pattern with no controller: the middleware floor of a control cycle.

    python benchmarks/echo_node.py --ros-args -r __ns:=/robot_K --params-file PARAMS.yaml

Started by :mod:`loop_run` in place of ``coop_admittance robot_node`` (``bench_loop.py --only
floor``), with the robot node's own parameter file. It has the robot node's entities, QoS and
message handling and nothing else: the node ``controller`` in ``/robot_k``; subscriptions to its
``arm_state`` (serialized, read in place with :func:`coop_estimator.ros.cdr.arm_state_view`), its
``arm_status`` and its in-neighbours' ``wrench_bank`` (serialized, read in place); publishers of
``joint_command`` and ``wrench_bank`` (pre-serialized templates, :mod:`coop_estimator.ros.cdr`) and
``controller_status`` (every ``status.divisor`` samples, a fixed serialized message); the same
receive loop (:class:`coop_estimator.ros.wait_loop.WaitLoop`, woken by the own arm's messages
only, the banks taken in the same wake-up) and the same publication order (lockstep: bank, then
command). Each arm sample is answered at once with a zero joint velocity (the arm holds), and a
zero bank. No synchronizer, no checks, no controller, no statistics per stage: the CPU this
process takes per control cycle is a lower bound of what any robot node built on rclpy and Fast
DDS takes on this machine for the same messages (``loop.json`` ``node_floor_cpu_us_per_cycle``).

It writes ``stats_file`` (a parameter of the file) at exit with the counters :mod:`loop_run` reads.
"""

from __future__ import annotations

import gc
import json
import sys
from pathlib import Path

import numpy as np
import yaml


def _parameters(argv: list[str]) -> dict:
    """The robot node's parameters from the ``--params-file`` of ``argv`` (defaults filled in)."""
    from coop_admittance.robot_params import defaults

    path = Path(argv[argv.index("--params-file") + 1])
    (entry,) = yaml.safe_load(path.read_text()).values()
    return {**defaults(), **entry["ros__parameters"]}


def _serve(stop, values: dict) -> int:
    from coop_msgs.msg import ArmState, ArmStatus, ControllerStatus, JointCommand, WrenchBank
    from rclpy.node import Node
    from rclpy.serialization import serialize_message

    from coop_admittance.robot_params import build
    from coop_estimator.ros import cdr, naming, topics
    from coop_estimator.ros.qos import BANK_QOS, LATCHED_QOS, STREAM_QOS
    from coop_estimator.ros.wait_loop import WaitLoop

    _, options = build(values)
    k, team = options.robot_id, options.team_size
    lockstep = options.mode == "lockstep"
    node = Node(naming.NODE_NAME, namespace=f"/robot_{k}")
    ns = node.get_namespace()
    cmd_pub = node.create_publisher(JointCommand, topics.JOINT_COMMAND, STREAM_QOS)
    bank_pub = node.create_publisher(WrenchBank, topics.WRENCH_BANK, BANK_QOS)
    status_pub = node.create_publisher(ControllerStatus, topics.CONTROLLER_STATUS, STREAM_QOS)
    status_bytes = serialize_message(ControllerStatus())
    bank_writer = cdr.WrenchBankWriter(topics.WORLD_FRAME, k, team, 0)
    zeros_bank, ages, health = np.zeros((team, 6)), np.zeros(team), np.zeros(team, dtype=np.uint8)
    counters = {"ticks": 0, "banks": 0}
    cmd: list = [None, None]  # writer, zero command (the joint count comes with the first sample)

    def on_arm(data: bytes) -> None:
        view = cdr.arm_state_view(data)
        if cmd[0] is None:
            n = len(view.position)
            cmd[0], cmd[1] = cdr.JointCommandWriter(topics.base_frame(k), k, JointCommand.MODE_VELOCITY, n), np.zeros(n)
        counters["ticks"] += 1
        bank = bank_writer.pack(view.stamp_ns, counters["ticks"], zeros_bank, ages, health)
        command = cmd[0].pack(view.stamp_ns, view.seq, cmd[1])
        for pub, msg in ((bank_pub, bank), (cmd_pub, command)) if lockstep else ((cmd_pub, command), (bank_pub, bank)):
            pub.publish(msg)
        if counters["ticks"] % options.status_divisor == 0:
            status_pub.publish(status_bytes)

    def on_bank(data: bytes) -> None:
        cdr.wrench_bank_view(data)
        counters["banks"] += 1

    arm_sub = node.create_subscription(ArmState, topics.ARM_STATE, on_arm, STREAM_QOS, raw=True)
    status_sub = node.create_subscription(ArmStatus, topics.ARM_STATUS, lambda _m: None, LATCHED_QOS)
    bank_subs = [node.create_subscription(WrenchBank, naming.neighbour_topic(ns, j, topics.WRENCH_BANK), on_bank,
                                          BANK_QOS, raw=True) for j in options.in_neighbours]
    loop = WaitLoop(node.context, [arm_sub, status_sub] + bank_subs)
    wake = [arm_sub, status_sub]
    gc.collect()
    gc.freeze()
    try:
        while not stop() and node.context.ok():
            loop.spin_once(0.005, wake)
        return 0
    finally:
        if options.stats_file:
            Path(options.stats_file).write_text(json.dumps({
                "robot_id": k, "ticks": counters["ticks"], "banks_taken": counters["banks"],
                "messages_taken": loop.messages, "program": "echo_node",
                "counters": {"unanswered_samples": 0, "late_commands": 0}, "stage_us": {}}, indent=2))
        node.destroy_node()


def main(argv: list[str] | None = None) -> int:
    from coop_estimator.ros.node_cli import run_node

    argv = list(sys.argv if argv is None else argv)
    values = _parameters(argv)
    return run_node(argv, "echo_node", lambda: __doc__, lambda stop: _serve(stop, values))


if __name__ == "__main__":
    sys.exit(main())
