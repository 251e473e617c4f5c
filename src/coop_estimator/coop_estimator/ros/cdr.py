"""CDR fast paths of the 1 kHz streams: serialized messages read in place and written from templates.

The 1 kHz streams bypass rclpy's message objects (conversion between Python objects and C
structs costs more than the middleware's own work for these small messages):

* in: ``ArmState`` and ``WrenchBank`` arrive as serialized bytes (``raw=True`` subscriptions) and
  are read in place by :func:`arm_state_view` / :func:`wrench_bank_view` into read-only views whose
  arrays point into the received buffer;
* out: :class:`JointCommandWriter` / :class:`WrenchBankWriter` fill a pre-serialized template at
  fixed offsets and ``publish()`` the bytes; :class:`CdrWriter` writes a message with variable
  strings and sequences field by field (the robot's ``ControllerStatus``).

Wire format: ROS 2's default (rmw_fastrtps) plain CDR, little endian: the 4-byte encapsulation
header ``00 01 00 00``, then the fields in declaration order, each primitive aligned to its size
relative to the end of that header; a string is a uint32 length (NUL included) and its bytes; a
sequence a uint32 count and its elements. ``test_robot_node_messages.py`` checks every reader and
writer against ``rclpy.serialization`` on random messages.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass, field

import numpy as np
from builtin_interfaces.msg import Time

from coop_estimator.errors import CoopError

#: CDR little endian, no options (what rmw_fastrtps writes and reads)
CDR_LE = b"\x00\x01\x00\x00"
_U32 = struct.Struct("<I")
_I32_U32 = struct.Struct("<iI")
_U64 = struct.Struct("<Q")
_NO_VALUES = np.zeros(0)
_NO_VALUES.setflags(write=False)


# ----------------------------------------------------------------------------- serialized CDR
class CdrError(CoopError, ValueError):
    """Serialized bytes that do not decode as the expected message (truncated, wrong encoding)."""


@dataclass(frozen=True, slots=True)
class Header:
    """The part of ``std_msgs/Header`` a synchronizer reads (``header.stamp``)."""

    stamp: Time
    frame_id: str


@dataclass(frozen=True, slots=True)
class ArmStateView:
    """A decoded ``coop_msgs/ArmState``; the arrays are read-only views into the received bytes.

    Attributes:
        stamp_ns: [ns] header stamp (time of the sample).
        robot_id, seq: as in the message.
        position, velocity, effort: (n,) float64 [rad, rad/s, N m] (lengths as received).
        names: number of joint names.
        applied: the command the arm applied over the cycle that ended at this sample (empty
            before the arm's control loop started or while it is stopped).
        wrist_readings: wrist F/T readings of the arm published before this sample (lockstep
            bookkeeping; 0 without a sensor).
    """

    stamp_ns: int
    robot_id: int
    seq: int
    position: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray
    names: int
    applied: np.ndarray
    wrist_readings: int = 0


@dataclass(frozen=True, slots=True)
class WrenchBankView:
    """A decoded ``coop_msgs/WrenchBank``; ``wrenches`` (6 N,) float64 is a read-only view.

    ``header.stamp`` is a ``builtin_interfaces/Time``, what a message_filters synchronizer reads.
    ``ages`` (float64) and ``health`` (uint8) are the relayed team health (coop_estimator.team_health);
    ``shared`` (float64) what the sender's control law shares (``law_shared``; empty for most laws,
    and for banks serialized before the field existed).
    """

    header: Header
    stamp_ns: int
    sender_id: int
    seq: int
    team_size: int
    wrenches: np.ndarray
    ages: np.ndarray
    health: np.ndarray
    shared: np.ndarray = field(default_factory=lambda: _NO_VALUES)


def _check_cdr(data: bytes) -> None:
    if len(data) < 4 or data[:4] != CDR_LE:
        raise CdrError(f"not little-endian plain CDR (header {bytes(data[:4]).hex() or 'missing'})")


def _need(data: bytes, p: int) -> None:
    if p >= len(data):
        raise CdrError(f"truncated message at offset {p} of {len(data)}")


def _header_id_seq(data: bytes) -> tuple[int, int, bytes, int, int, int]:
    """The common head of ArmState and WrenchBank: ``std_msgs/Header header; uint8 <id>; uint64 seq``.

    Returns:
        (stamp sec, stamp nanosec, frame_id bytes, the uint8 id, seq, offset of the next field).
    """
    sec, nanosec = _I32_U32.unpack_from(data, 4)              # header.stamp
    (n,) = _U32.unpack_from(data, 12)                          # header.frame_id: length incl. NUL
    frame = bytes(data[16:15 + n]) if n else b""
    p = 16 + n
    _need(data, p)
    ident = data[p]
    p += 1
    p += (4 - p) % 8                                           # uint64 aligned to 8 in the payload
    (seq,) = _U64.unpack_from(data, p)
    return sec, nanosec, frame, ident, seq, p + 8


def _f64s(data: bytes, p: int) -> tuple[np.ndarray, int]:
    """float64[] at offset p (count aligned to 4, elements to 8, relative to the payload at 4)."""
    p += (4 - p) % 4
    (n,) = _U32.unpack_from(data, p)
    p += 4
    if n:
        p += (4 - p) % 8
    if p + 8 * n > len(data):
        raise CdrError(f"truncated message: {8 * n} bytes needed at offset {p} of {len(data)}")
    return np.frombuffer(data, dtype="<f8", count=n, offset=p), p + 8 * n


def _u8s(data: bytes, p: int) -> tuple[np.ndarray, int]:
    """uint8[] at offset p (count aligned to 4)."""
    p += (4 - p) % 4
    (n,) = _U32.unpack_from(data, p)
    p += 4
    if p + n > len(data):
        raise CdrError(f"truncated message: {n} bytes needed at offset {p} of {len(data)}")
    return np.frombuffer(data, dtype=np.uint8, count=n, offset=p), p + n


def arm_state_view(data: bytes) -> ArmStateView:
    """Decode a serialized ``coop_msgs/ArmState`` (see the module docstring).

    Offsets count from the start of ``data``; the payload (alignment origin) starts at 4.

    Raises:
        CdrError: the bytes are not a complete ArmState.
    """
    _check_cdr(data)
    try:
        sec, nanosec, _frame, robot_id, seq, p = _header_id_seq(data)
        # joint_state.header: stamp, frame_id
        (n,) = _U32.unpack_from(data, p + 8)
        p += 12 + n
        p += (4 - p) % 4
        (names,) = _U32.unpack_from(data, p)
        p += 4
        for _ in range(names):
            p += (4 - p) % 4
            (n,) = _U32.unpack_from(data, p)
            p += 4 + n
        position, p = _f64s(data, p)
        velocity, p = _f64s(data, p)
        effort, p = _f64s(data, p)
        applied, p = _f64s(data, p)
        p += (4 - p) % 4
        # wrist_readings (uint32); an ArmState of an older schema (a bag recorded before the field) ends here
        wrist_readings = _U32.unpack_from(data, p)[0] if p + 4 <= len(data) else 0
    except struct.error as exc:
        raise CdrError(f"truncated message ({exc})") from None
    return ArmStateView(sec * 1_000_000_000 + nanosec, robot_id, seq, position, velocity, effort, names, applied,
                        wrist_readings)


def wrench_bank_view(data: bytes) -> WrenchBankView:
    """Decode a serialized ``coop_msgs/WrenchBank``.

    Raises:
        CdrError: the bytes are not a complete WrenchBank.
    """
    _check_cdr(data)
    try:
        sec, nanosec, frame_bytes, sender, seq, p = _header_id_seq(data)
        frame = frame_bytes.decode("utf-8", "replace")
        _need(data, p)
        team = data[p]
        wrenches, p = _f64s(data, p + 1)
        ages, p = _f64s(data, p)
        health, p = _u8s(data, p)
        shared = _f64s(data, p)[0] if len(data) - p >= 4 else _NO_VALUES  # law_shared (absent: an older bank)
    except struct.error as exc:
        raise CdrError(f"truncated message ({exc})") from None
    return WrenchBankView(Header(Time(sec=sec, nanosec=nanosec), frame), sec * 1_000_000_000 + nanosec, sender, seq,
                          team, wrenches, ages, health, shared)


class CdrWriter:
    """A serialized message written field by field in declaration order (variable strings and
    sequences: the messages that do not fit a fixed :class:`_Template`, e.g. ``ControllerStatus``).

    Each ``put`` appends one field with its CDR alignment (relative to the payload, after the
    4-byte encapsulation header); :meth:`bytes` returns the message. Runs of fixed-size fields of
    one type (a ``geometry_msgs/Pose`` is 7 float64) go in one :meth:`f64` / :meth:`u64` call.
    """

    __slots__ = ("buf",)

    def __init__(self) -> None:
        self.buf = bytearray(CDR_LE)

    def _align(self, n: int) -> None:
        pad = (4 - len(self.buf)) % n  # (-(len - 4)) mod n: the payload starts after the 4-byte header
        if pad:
            self.buf += bytes(pad)

    def header(self, stamp_ns: int, frame_id: str) -> "CdrWriter":
        """``std_msgs/Header``: stamp (int32 sec, uint32 nanosec) of ``stamp_ns`` [ns], frame id."""
        self._align(4)
        self.buf += _I32_U32.pack(stamp_ns // 1_000_000_000, stamp_ns % 1_000_000_000)
        return self.string(frame_id)

    def u8(self, *values: int) -> "CdrWriter":
        self.buf += bytes(values)
        return self

    def u64(self, *values: int) -> "CdrWriter":
        self._align(8)
        self.buf += struct.pack(f"<{len(values)}Q", *values)
        return self

    def f64(self, *values: float) -> "CdrWriter":
        self._align(8)
        self.buf += struct.pack(f"<{len(values)}d", *values)
        return self

    def string(self, text: str) -> "CdrWriter":
        raw = text.encode("utf-8")
        self._align(4)
        self.buf += _U32.pack(len(raw) + 1)
        self.buf += raw
        self.buf.append(0)
        return self

    def f64_seq(self, values: list[float]) -> "CdrWriter":
        self._align(4)
        self.buf += _U32.pack(len(values))
        return self.f64(*values) if values else self

    def u64_seq(self, values: list[int]) -> "CdrWriter":
        self._align(4)
        self.buf += _U32.pack(len(values))
        return self.u64(*values) if values else self

    def u8_seq(self, values: list[int]) -> "CdrWriter":
        self._align(4)
        self.buf += _U32.pack(len(values))
        return self.u8(*values)

    def string_seq(self, texts: list[str]) -> "CdrWriter":
        self._align(4)
        self.buf += _U32.pack(len(texts))
        for text in texts:
            self.string(text)
        return self

    def bytes(self) -> bytes:
        return bytes(self.buf)


class _Template(CdrWriter):
    """A serialized message whose variable parts sit at fixed offsets (fixed frame id and sizes):
    the :class:`CdrWriter` fields, plus placeholders (zeros) that return where they start."""

    def header_at(self, frame_id: str) -> int:
        """Appends a Header with a zero stamp; returns the offset of its stamp."""
        self._align(4)
        at = len(self.buf)
        self.header(0, frame_id)
        return at

    def u64_at(self) -> int:
        """Appends a zero uint64; returns its offset."""
        self._align(8)
        at = len(self.buf)
        self.u64(0)
        return at

    def f64_at(self, n: int) -> int:
        """Appends n fixed float64 fields (a Pose, a Wrench, ...) as zeros; returns their offset."""
        self._align(8)
        at = len(self.buf)
        self.f64(*([0.0] * n))
        return at

    def f64s_at(self, n: int) -> int:
        """Appends a float64[] of n zeros; returns the offset of its first element."""
        self.f64_seq([0.0] * n)
        return len(self.buf) - 8 * n

    def u8s_at(self, n: int) -> int:
        """Appends a uint8[] of n zeros; returns the offset of its first element."""
        self.u8_seq([0] * n)
        return len(self.buf) - n


class _Writer:
    """Shared ``pack``: stamp, seq and the float64 payload written into the template's buffer."""

    _stamp_at: int
    _seq_at: int
    _values_at: int
    _n: int
    _buf: bytearray

    def _pack(self, stamp_ns: int, seq: int, values: np.ndarray) -> bytes:
        flat = np.ascontiguousarray(values, dtype="<f8").reshape(-1)
        if flat.shape[0] != self._n:
            raise CdrError(f"{flat.shape[0]} values for a message of {self._n}")
        buf = self._buf
        _I32_U32.pack_into(buf, self._stamp_at, stamp_ns // 1_000_000_000, stamp_ns % 1_000_000_000)
        _U64.pack_into(buf, self._seq_at, seq)
        buf[self._values_at:self._values_at + 8 * self._n] = flat.tobytes()
        return bytes(buf)


class JointCommandWriter(_Writer):
    """Serialized ``coop_msgs/JointCommand`` of one arm: frame id, robot id, mode and joint count fixed."""

    def __init__(self, frame_id: str, robot_id: int, mode: int, joints: int) -> None:
        t = _Template()
        self._stamp_at = t.header_at(frame_id)
        t.u8(robot_id)
        self._seq_at = t.u64_at()
        t.u8(mode)
        self._values_at = t.f64s_at(joints)
        self._n = joints
        self._buf = t.buf

    def pack(self, stamp_ns: int, seq: int, values: np.ndarray) -> bytes:
        """The message answering sample ``seq`` stamped ``stamp_ns`` [ns] with ``values`` (n,)."""
        return self._pack(stamp_ns, seq, values)


class WrenchBankWriter(_Writer):
    """Serialized ``coop_msgs/WrenchBank`` of one robot: frame id, sender, team size and the number of
    law-shared values (``shared``, 0 for a law that shares nothing) fixed."""

    def __init__(self, frame_id: str, sender_id: int, team_size: int, shared: int = 0) -> None:
        t = _Template()
        self._stamp_at = t.header_at(frame_id)
        t.u8(sender_id)
        self._seq_at = t.u64_at()
        t.u8(team_size)
        self._values_at = t.f64s_at(6 * team_size)
        self._ages_at = t.f64s_at(team_size)
        self._health_at = t.u8s_at(team_size)
        self._shared_at = t.f64s_at(shared)
        self._shared = shared
        self._n = 6 * team_size
        self._team = team_size
        self._buf = t.buf

    def pack(self, stamp_ns: int, seq: int, bank: np.ndarray, ages: np.ndarray, health: np.ndarray,
             shared: np.ndarray | None = None) -> bytes:
        """The bank (N, 6) [N, N m], team ages (N,) [s], health (N,) and the law-shared values
        stamped ``stamp_ns`` [ns], counter ``seq``."""
        a = np.ascontiguousarray(ages, dtype="<f8").reshape(-1)
        h = np.ascontiguousarray(health, dtype=np.uint8).reshape(-1)
        if a.shape[0] != self._team or h.shape[0] != self._team:
            raise CdrError(f"{a.shape[0]} ages / {h.shape[0]} health codes for a team of {self._team}")
        buf = self._buf
        buf[self._ages_at:self._ages_at + 8 * self._team] = a.tobytes()
        buf[self._health_at:self._health_at + self._team] = h.tobytes()
        if self._shared:
            v = np.ascontiguousarray(shared, dtype="<f8").reshape(-1)
            if v.shape[0] != self._shared:
                raise CdrError(f"{v.shape[0]} law-shared values for a bank of {self._shared}")
            buf[self._shared_at:self._shared_at + 8 * self._shared] = v.tobytes()
        return self._pack(stamp_ns, seq, bank)
