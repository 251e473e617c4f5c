"""Continuous per-axis dead-zone on a wrench (seed 001, section VI).

The paper puts a dead-zone on both admittance filter inputs (the estimated external wrench of
eq 18 and the own internal wrench of eq 17/20) so that sensor noise and imperfect gravity
compensation do not make the references drift. The dead-zone used here is the *continuous*
(shrinking) one,

    dz(w)_j = sign(w_j) * max(|w_j| - delta_j, 0),     delta_j >= 0,

which is zero inside the band, continuous at its edges and has slope 1 outside it (a hard
threshold ``w_j if |w_j| > delta_j else 0`` would jump by delta_j and excite the filters).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from coop_estimator.validation import as_diagonal_gain, as_vector


def dead_zone(w: np.ndarray, delta: np.ndarray) -> np.ndarray:
    """dz(w) element-wise; w and delta of the same shape (or delta broadcastable), delta >= 0.

    No validation (hot path); use :class:`DeadZone` for validated thresholds.
    """
    return np.sign(w) * np.maximum(np.abs(w) - delta, 0.0)


def dead_zone_floats(w: list[float], delta: list[float]) -> list[float]:
    """:func:`dead_zone` on Python floats (the per-cycle path of the admittance filters): the same
    operations with numpy's sign (0 for +-0, NaN for NaN), hence the same results bit for bit.

    No validation; ``w`` and ``delta`` of equal length, delta >= 0.
    """
    out = []
    for wj, dj in zip(w, delta):
        m = abs(wj) - dj
        if not m > 0.0:
            m = m if m != m else 0.0  # max(m, 0), NaN kept as np.maximum does
        s = 1.0 if wj > 0.0 else (-1.0 if wj < 0.0 else (0.0 if wj == 0.0 else wj))
        out.append(s * m)
    return out


@dataclass(frozen=True)
class DeadZone:
    """A validated per-axis dead-zone for (6,) wrenches [N, N m].

    Attributes:
        delta: (6,) band half-widths [N, N, N, N m, N m, N m], each >= 0 (read-only).
    """

    delta: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "delta", as_diagonal_gain("delta", self.delta, 6, strict=False))

    def __call__(self, w: object) -> np.ndarray:
        """dz(w) for a (6,) wrench (finite) -> new (6,) array, same frame and moment point."""
        return dead_zone(as_vector("w", w, 6), self.delta)
