"""CommandGuard's finite fast path gives bitwise what the NaN-replacing path gives."""

from __future__ import annotations

import numpy as np

from coop_admittance.records import CommandKind
from coop_admittance.robot_io.commands import CommandGuard
from coop_estimator.robot_model import RobotModel


def test_finite_velocities_are_clipped_as_by_nan_to_num_then_clip():
    limits = RobotModel.from_name("panda").limits
    guard = CommandGuard(CommandKind.VELOCITY, limits)
    v_max = np.array(limits.velocity)
    rng = np.random.default_rng(14)
    clipped = 0
    for _ in range(200):
        cmd = rng.normal(size=7) * v_max  # about a third of the entries beyond the limit
        reference = np.clip(np.nan_to_num(cmd, nan=0.0, posinf=0.0, neginf=0.0), -v_max, v_max)
        out = guard.values(cmd)
        np.testing.assert_array_equal(out.view(np.uint64), reference.view(np.uint64))
        clipped += int(not np.array_equal(reference, cmd))
    assert guard.clipped == clipped > 0
    np.testing.assert_array_equal(guard.values(np.full(7, np.nan)), np.zeros(7))


def test_signed_zeros_bounds_and_an_overflowing_sum_keep_their_values():
    limits = RobotModel.from_name("panda").limits
    guard = CommandGuard(CommandKind.VELOCITY, limits)
    v_max = np.array(limits.velocity)
    cmd = np.array([-0.0, 0.0, v_max[2], -v_max[3], 1e308, 1e308, -0.5])  # the sum overflows to inf
    out = guard.values(cmd)
    reference = np.clip(cmd, -v_max, v_max)
    np.testing.assert_array_equal(out.view(np.uint64), reference.view(np.uint64))
    assert guard.clipped == 1
    within = np.array([-0.0, 0.0, v_max[2], -v_max[3], 0.1, -0.1, 0.0])
    np.testing.assert_array_equal(guard.values(within).view(np.uint64), within.view(np.uint64))
    assert guard.clipped == 1  # nothing changed: not counted
