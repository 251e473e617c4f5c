"""The ``coop_msgs/ControllerStatus`` of one tick, serialized (the robot node publishes it every
``status.divisor`` ticks and on every state change; field meanings in the message definition).

It is written as CDR bytes field by field (:class:`coop_estimator.ros.cdr.CdrWriter`) and
published raw: building the rclpy message (a dozen nested geometry messages, each setter
type-checked) and converting it to C cost ~720 us per status on the reference machine, ~70 us
per tick at ``status.divisor: 10``; the bytes cost ~84 us (most of it the five quaternions).
``test_robot_node_unit.py`` decodes a node's statuses with ``rclpy.serialization`` and checks every
field against its tick; ``test_ros_cdr.py`` checks the writer on seeded random statuses.
"""

from __future__ import annotations

import math

from coop_admittance.controller import CooperativeController
from coop_admittance.records import TickResult
from coop_admittance.robot_io import RobotIO
from coop_estimator.ros import topics
from coop_estimator.ros.cdr import CdrWriter
from coop_estimator.spatial import quaternion_from_rpy


def status_cdr(controller: CooperativeController, io: RobotIO, r: TickResult, t_ns: int, seq: int, period: float,
               nominal_period: float, dropped: int) -> bytes:
    """The serialized status of the tick at ``t_ns`` [ns] (control-cycle counter ``seq``) that gave ``r``.

    Args:
        period: [s] wall time since the previous tick (0 for the first); nominal_period: [s];
        dropped: messages the synchronizer dropped so far.
    """
    geometry: list[float] = []
    for h in (r.h_own, r.h_o, r.gamma_env, r.h_int):        # own, object, environment, internal wrench
        geometry += h.tolist()
    for x in (r.x_od, r.x_or):                              # object desired, object reference (Pose)
        geometry += _pose(x)
    geometry += r.xd_or.tolist()                            # object reference twist [v; omega]
    for x in (r.x_di, r.x_ri, r.x_ee):                      # ee desired, reference, measured (Pose)
        geometry += _pose(x)
    ages = controller.bank.ages(t_ns * 1e-9)
    neighbours = list(io.in_neighbours)
    w = CdrWriter().header(t_ns, topics.WORLD_FRAME)
    w.u8(io.k, int(r.state)).string(r.reason).u64(seq)
    w.f64(*geometry)
    w.f64(period, abs(period - nominal_period) if period else 0.0, r.compute_s)
    w.u64(io.counters["missed_cycles"], dropped, io.counters["invalid_messages"], controller.counters["stale_events"])
    w.f64_seq([float(min(ages.get(j, math.inf), 1e9)) for j in neighbours])
    w.u8_seq(neighbours)
    w.u64_seq([int(io.neighbour_seq[j]) for j in neighbours])
    w.string(controller.config.law).u8(int(controller.command_kind))
    w.string_seq(list(controller.law.STATE_NAMES))
    w.f64_seq([float(v) for v in r.law_state])
    return w.bytes()


def _pose(x) -> list[float]:
    """geometry_msgs/Pose fields of a pose vector [p; phi] (6,) [m, rad]: x, y, z, qx, qy, qz, qw."""
    return x[:3].tolist() + quaternion_from_rpy(x[3:]).tolist()
