"""The last check of every command before it leaves the robot: finite and within the arm's limits.

The controller already guarantees this (CLIK limits velocities, accelerations and jerks; the
command interface replaces non-finite values); the guard re-checks it where the command is sent,
so nothing an input can contain makes the node send NaN or an out-of-limit value:

* joint velocities: NaN/inf -> 0, then clipped to +-velocity limit [rad/s];
* joint set-points: any NaN/inf -> nothing is sent (the arm keeps its last set-point; a CSP drive
  has no safe default position), else clipped to the position limits [rad];
* joint torques: NaN/inf -> 0 (on an interface without gravity compensation, ``joint_torque``:
  the last torque sent on that joint, zero would drop the arm), then clipped to +-torque limit [N m].

A command that had to be changed is counted (``clipped``).
"""

from __future__ import annotations

import math

import numpy as np

from coop_admittance.records import CommandKind
from coop_estimator.robot_model import JointLimits


class CommandGuard:
    """Checks the commands of one arm (module docstring).

    Args:
        kind: what the commands are; limits: the arm's joint limits; hold_last: torques: a
        non-finite entry becomes the last value sent on that joint (instead of 0).
    """

    def __init__(self, kind: CommandKind, limits: JointLimits, hold_last: bool = False) -> None:
        self.kind = kind
        self._hold_last = bool(hold_last) and kind is CommandKind.TORQUE
        self._last = np.zeros(limits.n)
        if kind is CommandKind.POSITION:
            self._lo, self._hi = np.array(limits.position_lower), np.array(limits.position_upper)
        else:
            bound = np.array(limits.velocity if kind is CommandKind.VELOCITY else limits.torque)
            self._lo, self._hi = -bound, bound
        self._lol, self._hil = self._lo.tolist(), self._hi.tolist()
        self.clipped = 0  #: commands changed by the guard

    def values(self, cmd: np.ndarray | None) -> np.ndarray | None:
        """The command as it may be sent, or None when nothing may be sent."""
        if cmd is None:
            return None
        if self.kind is CommandKind.POSITION:
            if not np.all(np.isfinite(cmd)):
                return None
            safe = np.clip(cmd, self._lo, self._hi)
        elif self._hold_last:
            safe = np.clip(np.where(np.isfinite(cmd), cmd, self._last), self._lo, self._hi)
            self._last = safe
        elif isinstance(cmd, np.ndarray) and math.isfinite(sum(v := cmd.tolist())):
            # the usual case, on Python floats (a finite sum proves every entry finite): the same
            # values as np.clip, a third of its cost for 6-7 joints
            safe_l = [lo if x < lo else (hi if x > hi else x) for x, lo, hi in zip(v, self._lol, self._hil)]
            if safe_l != v:
                self.clipped += 1
            return np.array(safe_l)
        elif np.isfinite(cmd).all():  # (a finite command whose sum overflows)
            safe = np.clip(cmd, self._lo, self._hi)
        else:
            safe = np.clip(np.nan_to_num(cmd, nan=0.0, posinf=0.0, neginf=0.0), self._lo, self._hi)
        if not np.array_equal(safe, cmd):
            self.clipped += 1
        return safe
