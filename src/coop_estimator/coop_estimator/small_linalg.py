"""Dense linear algebra on small matrices (6 x 7 Jacobians, 6 x 6 systems) for the 1 kHz loop.

:func:`numpy.linalg.svd` and :func:`numpy.linalg.solve` cost ~11 us and ~4 us on a 6 x 7 / 6 x 6
float64 matrix, most of it in their Python wrappers (argument conversion, type dispatch, an
``errstate`` context); the LAPACK work itself (``dgesdd``, ``dgesv``) takes ~7 us and ~1 us. The
functions below call the same LAPACK gufuncs that numpy's wrappers call (``dgesdd``, ``dgesv``,
``dgesv`` on the identity for the inverse), with the wrappers' checks done once by the caller (2-D
float64 and finite: the callers' own validation), so their results are **bitwise identical** to
numpy's (tested).

Failures keep numpy's contract: :class:`numpy.linalg.LinAlgError` with numpy's message when the SVD
does not converge or the matrix is singular (the gufuncs then fill their results with NaN and
numpy also emits its "invalid value" RuntimeWarning, which the wrappers' ``errstate`` turns
into the exception). If this
numpy lays out its private ``numpy.linalg._umath_linalg`` differently, the functions fall back to
the public wrappers.
"""

from __future__ import annotations

import math

import numpy as np

try:  # numpy >= 2: numpy.linalg._umath_linalg; the names have been stable since numpy 1.8
    from numpy.linalg import _umath_linalg as _lapack

    _SVD_REDUCED = _lapack.svd_s   # (m, n) -> U (m, k), s (k,), Vt (k, n), k = min(m, n)
    _SOLVE_VECTOR = _lapack.solve1  # (n, n), (n,) -> (n,)
    _INVERSE = _lapack.inv          # (n, n) -> (n, n)
except (ImportError, AttributeError):  # pragma: no cover - depends on the numpy build
    _SVD_REDUCED = _SOLVE_VECTOR = _INVERSE = None


def svd_reduced(a: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``numpy.linalg.svd(a, full_matrices=False)`` for a finite 2-D float64 array (not checked).

    Returns:
        U (m, k), s (k,) descending, Vt (k, n) with k = min(m, n), new arrays.

    Raises:
        numpy.linalg.LinAlgError: the SVD did not converge.
    """
    if _SVD_REDUCED is None:  # pragma: no cover
        return tuple(np.linalg.svd(a, full_matrices=False))  # type: ignore[return-value]
    u, s, vt = _SVD_REDUCED(a)
    if math.isnan(s[0]):  # LAPACK failure: numpy's gufunc fills the results with NaN
        raise np.linalg.LinAlgError("SVD did not converge")
    return u, s, vt


def solve_vector(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``numpy.linalg.solve(a, b)`` for a finite (n, n) float64 ``a`` and (n,) float64 ``b`` (not
    checked); a new (n,) array.

    Raises:
        numpy.linalg.LinAlgError: ``a`` is singular.
    """
    if _SOLVE_VECTOR is None:  # pragma: no cover
        return np.linalg.solve(a, b)
    x = _SOLVE_VECTOR(a, b)
    if math.isnan(x[0]) and np.isfinite(a).all() and np.isfinite(b).all():  # LAPACK failure: NaN fill
        raise np.linalg.LinAlgError("Singular matrix")
    return x


def inverse(a: np.ndarray) -> np.ndarray:
    """``numpy.linalg.inv(a)`` for a finite (n, n) float64 array (not checked); a new array.

    Raises:
        numpy.linalg.LinAlgError: ``a`` is singular.
    """
    if _INVERSE is None:  # pragma: no cover
        return np.linalg.inv(a)
    x = _INVERSE(a)
    if math.isnan(x[0, 0]) and np.isfinite(a).all():  # LAPACK failure: NaN fill
        raise np.linalg.LinAlgError("Singular matrix")
    return x
