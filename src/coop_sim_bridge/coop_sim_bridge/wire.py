"""The bridge's per-step messages as serialized CDR, written from pre-serialized templates.

Per physics step the bridge publishes ``/clock``, one ``coop_msgs/ArmState`` per due arm and
``/ground_truth/state`` (every ``ground_truth_rate_divisor`` steps). Building those as rclpy
message objects and letting rclpy convert and serialize them cost ~0.3 ms per step on the 2-core
machine (docs/performance.md), more than the physics; here each message is a byte template
(:class:`coop_estimator.ros.cdr._Template`: the fixed parts, frame ids and joint names, written
once) whose stamps, counters and float64 payloads are packed at fixed offsets, and the bytes are
published as they are (rclpy publishes ``bytes`` as a serialized message). The arms'
``JointCommand`` arrive as bytes too and are read in place (:func:`joint_command_fields`).

The bytes are exactly rclpy's: ``test_wire.py`` compares every writer with
``rclpy.serialization.serialize_message`` of :mod:`coop_sim_bridge.messages` on seeded random
samples. Wire format: :mod:`coop_estimator.ros.cdr`.
"""

from __future__ import annotations

import struct

import numpy as np

from coop_estimator.ros import topics
from coop_estimator.ros.cdr import CDR_LE, CdrError, _check_cdr, _f64s, _header_id_seq, _need, _Template
from coop_sim_bridge.cell import ArmSample
from coop_sim_bridge.ground_truth import GroundTruthSample

_STAMP = struct.Struct("<iI")
_U32 = struct.Struct("<I")
_U64 = struct.Struct("<Q")
_F64 = struct.Struct("<d")


def _put(buf: bytearray, at: int, values: np.ndarray, n: int) -> None:
    flat = np.ascontiguousarray(values, dtype="<f8").reshape(-1)
    if flat.shape[0] != n:
        raise CdrError(f"{flat.shape[0]} values for a field of {n}")
    buf[at:at + 8 * n] = flat.tobytes()


def clock_bytes(stamp_ns: int) -> bytes:
    """Serialized ``rosgraph_msgs/Clock`` at ``stamp_ns`` [ns] (sim time)."""
    return CDR_LE + _STAMP.pack(stamp_ns // 1_000_000_000, stamp_ns % 1_000_000_000)


class ArmStateWriter:
    """Serialized ``coop_msgs/ArmState`` of arm ``robot_id`` with its fixed joint names (frame
    ``base_<k>`` in both headers, as :func:`coop_sim_bridge.messages.arm_state_msg`)."""

    def __init__(self, robot_id: int, joint_names: list[str]) -> None:
        self.robot_id = int(robot_id)
        self.names = list(joint_names)
        self.n = len(self.names)
        self._templates: dict[int, tuple[bytearray, tuple[int, ...]]] = {}

    def _template(self, applied: int) -> tuple[bytearray, tuple[int, ...]]:
        """The template for ``applied`` applied-command values (0 before the arm's loop started, n after)."""
        if applied not in self._templates:
            t = _Template()
            frame = topics.base_frame(self.robot_id)
            stamp = t.header_at(frame)
            t.u8(self.robot_id)
            seq = t.u64_at()
            js_stamp = t.header_at(frame)              # joint_state.header = header
            t.string_seq(self.names)                   # joint_state.name
            pos, vel, eff = t.f64s_at(self.n), t.f64s_at(self.n), t.f64s_at(self.n)
            app = t.f64s_at(applied)
            t._align(4)
            wrist = len(t.buf)
            t.buf += bytes(4)
            self._templates[applied] = (t.buf, (stamp, seq, js_stamp, pos, vel, eff, app, wrist))
        return self._templates[applied]

    def pack(self, sample: ArmSample) -> bytes:
        """The message of ``sample`` (its robot id is this writer's; positions, velocities and
        efforts (n,), applied (0,) or (n,))."""
        if sample.robot_id != self.robot_id:
            raise CdrError(f"sample of robot {sample.robot_id} for robot {self.robot_id}'s writer")
        m = len(sample.applied)
        buf, (stamp, seq, js_stamp, pos, vel, eff, app, wrist) = self._template(m)
        sec, nsec = divmod(int(sample.stamp_ns), 1_000_000_000)
        _STAMP.pack_into(buf, stamp, sec, nsec)
        _STAMP.pack_into(buf, js_stamp, sec, nsec)
        _U64.pack_into(buf, seq, int(sample.seq))
        n = self.n
        _put(buf, pos, sample.position, n)
        _put(buf, vel, sample.velocity, n)
        _put(buf, eff, sample.effort, n)
        if m:
            _put(buf, app, sample.applied, m)
        _U32.pack_into(buf, wrist, int(sample.wrist_readings))
        return bytes(buf)


class GroundTruthWriter:
    """Serialized ``coop_msgs/GroundTruth`` of a cell of ``n_arms`` arms (frame ``world``, as
    :func:`coop_sim_bridge.messages.ground_truth_msg`)."""

    def __init__(self, n_arms: int) -> None:
        self.n = int(n_arms)
        t = _Template()
        self._stamp = t.header_at(topics.WORLD_FRAME)
        self._motion = t.f64_at(13)                  # object_pose (position, orientation x y z w), object_twist
        self._grasp = t.f64s_at(6 * self.n)          # grasp_wrenches
        self._ee = t.f64s_at(3 * self.n)             # ee_positions
        self._env = t.f64_at(6)                      # environment_wrench
        self._contact = len(t.buf)                   # in_contact (bool)
        t.u8(0)
        self._first = t.f64_at(1)                    # first_contact_time
        self._dist = t.f64_at(6)                     # disturbance_wrench
        self._buf = t.buf
        self._motion_values = np.zeros(13)

    def pack(self, gt: GroundTruthSample, stamp_ns: int) -> bytes:
        """The message of ``gt`` stamped ``stamp_ns`` [ns]."""
        buf = self._buf
        _STAMP.pack_into(buf, self._stamp, stamp_ns // 1_000_000_000, stamp_ns % 1_000_000_000)
        motion = self._motion_values
        motion[0:3] = gt.object_position
        q = gt.object_quaternion                     # [w, x, y, z]; geometry_msgs/Quaternion is x, y, z, w
        motion[3:6] = q[1:4]
        motion[6] = q[0]
        motion[7:13] = gt.object_twist
        buf[self._motion:self._motion + 104] = motion.tobytes()
        _put(buf, self._grasp, gt.grasp_wrenches, 6 * self.n)
        _put(buf, self._ee, gt.ee_positions, 3 * self.n)
        _put(buf, self._env, gt.environment_wrench, 6)
        buf[self._contact] = 1 if gt.in_contact else 0
        _F64.pack_into(buf, self._first, float(gt.first_contact_time))
        _put(buf, self._dist, gt.disturbance_wrench, 6)
        return bytes(buf)


def joint_command_fields(data: bytes) -> tuple[int, int, int, np.ndarray]:
    """Decode a serialized ``coop_msgs/JointCommand``: (robot_id, seq, mode, values (n,) float64,
    a read-only view into ``data``). The bridge validates the values (coop_sim_bridge.cell.submit).

    Raises:
        CdrError: the bytes are not a complete JointCommand.
    """
    _check_cdr(data)
    try:
        _sec, _nsec, _frame, robot_id, seq, p = _header_id_seq(data)
        _need(data, p)
        mode = data[p]
        values, _ = _f64s(data, p + 1)
    except struct.error as exc:
        raise CdrError(f"truncated message ({exc})") from None
    return robot_id, seq, mode, values
