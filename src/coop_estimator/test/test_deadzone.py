"""Dead-zone: closed-form values, continuity, odd symmetry, validation."""

from __future__ import annotations

import numpy as np
import pytest

from coop_estimator.deadzone import DeadZone, dead_zone, dead_zone_floats
from coop_estimator.errors import ConfigurationError, ShapeError


def test_closed_form_values() -> None:
    dz = DeadZone(np.array([1.0, 1.0, 2.0, 0.1, 0.0, 0.5]))
    w = np.array([0.5, -3.0, 2.0, -0.05, -0.2, 1.5])
    np.testing.assert_allclose(dz(w), [0.0, -2.0, 0.0, 0.0, -0.2, 1.0], atol=1e-15)


def test_continuous_odd_and_slope_one() -> None:
    rng = np.random.default_rng(3)
    delta = rng.uniform(0.0, 2.0, 6)
    dz = DeadZone(delta)
    for _ in range(50):
        w = rng.normal(0.0, 3.0, 6)
        np.testing.assert_allclose(dz(-w), -dz(w), atol=1e-15)
        eps = 1e-7
        np.testing.assert_allclose(dz(w + eps), dz(w), atol=1.001 * eps)  # Lipschitz constant 1
    # at the band edges the output is zero from both sides (no jump)
    np.testing.assert_allclose(dz(delta + 1e-12), 0.0, atol=1e-11)
    np.testing.assert_allclose(dz(-delta), 0.0, atol=0)
    # outside the band the slope is exactly one
    np.testing.assert_allclose(dz(delta + 2.0) - dz(delta + 1.0), 1.0, atol=1e-12)


def test_zero_band_is_identity() -> None:
    w = np.random.default_rng(4).normal(size=6)
    np.testing.assert_allclose(DeadZone(np.zeros(6))(w), w, atol=0)
    np.testing.assert_allclose(dead_zone(w, 0.0), w, atol=0)


def test_validation() -> None:
    with pytest.raises(ConfigurationError, match="delta"):
        DeadZone(np.array([1.0, -0.1, 0.0, 0.0, 0.0, 0.0]))
    with pytest.raises(ShapeError, match="delta"):
        DeadZone(np.ones(3))
    dz = DeadZone(np.ones(6))
    with pytest.raises(ShapeError, match="w"):
        dz(np.ones(5))
    with pytest.raises(ConfigurationError, match="finite"):
        dz(np.array([np.nan, 0, 0, 0, 0, 0]))
    assert not dz.delta.flags.writeable


def test_float_kernel_is_the_array_formula_bit_for_bit() -> None:
    """dead_zone_floats (the filters' per-cycle path) = dead_zone, signs of zeros and NaN included."""
    rng = np.random.default_rng(5)
    special = np.array([0.0, -0.0, np.nan, np.inf, -np.inf, 0.5, -0.5, 0.2, -0.2, 1e-300])
    for k in range(2000):
        w = rng.normal(0.0, 1.5, 6) if k % 2 else rng.choice(special, 6)
        delta = rng.choice([0.0, 0.2, 0.5, 1.0], 6)
        expected = dead_zone(w, delta)
        got = np.array(dead_zone_floats(w.tolist(), delta.tolist()))
        np.testing.assert_array_equal(got, expected)
        np.testing.assert_array_equal(np.signbit(got), np.signbit(expected))
