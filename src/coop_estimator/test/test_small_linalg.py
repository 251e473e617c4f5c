"""small_linalg: bit-for-bit equal to numpy.linalg on the loop's matrix sizes, same failures."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from coop_estimator.small_linalg import inverse, solve_vector, svd_reduced


def _matrices(rng: np.random.Generator, count: int) -> list[np.ndarray]:
    """Jacobian-like (6, 7) and (6, 6) matrices over 6 decades, some nearly rank deficient,
    some non-contiguous (transposed views)."""
    out = []
    for k in range(count):
        A = rng.normal(size=(6, 7)) * 10.0 ** rng.uniform(-3.0, 3.0)
        if k % 3 == 0:
            A[5] = A[4] * (1.0 + 1e-12 * rng.normal())
        out.append(A if k % 4 else A[:, :6].T)
    return out


def test_svd_is_numpys_bit_for_bit() -> None:
    for A in _matrices(np.random.default_rng(1), 300):
        expected = np.linalg.svd(A, full_matrices=False)
        got = svd_reduced(A)
        for e, g in zip(expected, got):
            np.testing.assert_array_equal(g, e)


def test_solve_and_inverse_are_numpys_bit_for_bit() -> None:
    rng = np.random.default_rng(2)
    for A in _matrices(rng, 300):
        S = A[:, :6] @ A[:, :6].T + 1e-6 * np.eye(6)  # the observer's J J^T + lambda^2 I
        b = rng.normal(size=6)
        np.testing.assert_array_equal(solve_vector(S, b), np.linalg.solve(S, b))
        np.testing.assert_array_equal(inverse(S), np.linalg.inv(S))


def test_singular_matrices_raise_like_numpy() -> None:
    singular = np.zeros((6, 6))
    singular[0, 0] = 1.0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # numpy's "invalid value" of the NaN fill
        with pytest.raises(np.linalg.LinAlgError, match="Singular"):
            solve_vector(singular, np.ones(6))
        with pytest.raises(np.linalg.LinAlgError, match="Singular"):
            inverse(singular)
