"""Conversions between plain values and ROS field types, shared by every node's message code.

* ``builtin_interfaces/Time`` <-> integer nanoseconds (exact: no float in between);
* numpy float64 arrays -> ``array.array('d')``, rclpy's fast path for ``float64[]`` fields (one
  buffer copy; the setter then skips its per-element range check).
"""

from __future__ import annotations

import array

import numpy as np
from builtin_interfaces.msg import Time


def stamp_ns(t: Time) -> int:
    """Integer nanoseconds of a builtin_interfaces/Time."""
    return int(t.sec) * 1_000_000_000 + int(t.nanosec)


def time_msg(ns: int) -> Time:
    """builtin_interfaces/Time of integer nanoseconds (exact)."""
    return Time(sec=int(ns // 1_000_000_000), nanosec=int(ns % 1_000_000_000))


def doubles(values: np.ndarray) -> array.array:
    """A float64 array as ``array.array('d')`` (rclpy's fast path for float64[] fields)."""
    out = array.array("d")
    out.frombytes(np.ascontiguousarray(values, dtype=np.float64).tobytes())
    return out
