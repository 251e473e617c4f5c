"""Grasp matrix and the external / internal split of end-effector wrenches.

Seed 001 eq 4-9 and 16-17 (Moore-Penrose split) and seed 000 eq 12-21 (weighted, "non-squeezing"
pseudo-inverse). Frames and signs (docs/conventions.md): every vector is expressed in ``world``;
``h_k = [f_k; mu_k]`` is the wrench end effector k applies **on the object**, moment about its
grasp point p_k; the virtual stick is ``r_k = p_k - p_o`` (object CoM to grasp point, seed 001).
Seed 000 defines its stick the other way (``p_m = p_i + r_i``) yet writes the same W = G, whose
moment rows need ``r_k = p_k - p_o``; this module uses seed 001's definition throughout.

Shapes: a team's wrenches are an (N, 6) array ``h_e`` whose row k is h_k; the paper's stacked
vector is ``h_e.reshape(-1) = [h_1; ...; h_N]`` (6N,). Dense matrices (``G`` (6, 6N), ``G^+``
(6N, 6), ``V`` (6N, 6N-6)) act on the stacked vector and are for tests and inspection.

Cost: a :class:`Grasp` stores G (6 x 6N) and (G G^T)^-1 (6 x 6); building it and every split below
is O(N) time and memory. No 6N x 6N matrix (``G^+ G``, ``V V^+``) is ever formed on the run-time
path: ``V V^+ = I - G^+ G`` (both are the orthogonal projector onto null(G)), so
``h_I = h_e - G^T (G G^T)^-1 (G h_e)``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from coop_estimator.errors import ConfigurationError, NumericalError
from coop_estimator.validation import as_array, as_int_in_range, as_vector

#: largest accepted condition number of G A G^T (weighted pseudo-inverse).
MAX_CONDITION = 1e12


def _skews(r: np.ndarray) -> np.ndarray:
    """S(r_k) for every row of r: (N, 3) -> (N, 3, 3), S(r) w = r x w (seed 001 eq 5)."""
    S = np.zeros((r.shape[0], 3, 3))
    S[:, 0, 1], S[:, 0, 2] = -r[:, 2], r[:, 1]
    S[:, 1, 0], S[:, 1, 2] = r[:, 2], -r[:, 0]
    S[:, 2, 0], S[:, 2, 1] = -r[:, 1], r[:, 0]
    return S


def _wrenches(name: str, value: object, n: int) -> np.ndarray:
    """A finite (n, 6) float array (validated; not copied when already float64)."""
    if isinstance(value, np.ndarray) and value.shape == (n, 6) and value.dtype == np.float64:
        if not np.isfinite(value).all():
            raise ConfigurationError(name, value, "finite entries (no NaN or inf)")
        return value
    return as_array(name, value, (n, 6))


@dataclass(frozen=True)
class Grasp:
    """Grasp matrix G = [G_1 ... G_N] of N >= 1 end effectors (seed 001 eq 4-5), world frame.

    Attributes:
        r: (N, 3) [m] virtual sticks r_k = p_k - p_o, world frame (read-only copy).

    Derived (read-only): :attr:`G` (6, 6N), :attr:`gram` = G G^T (6, 6) = sum_k G_k G_k^T (SPD
    because every G_k is invertible), and its inverse.
    """

    r: np.ndarray
    _G: np.ndarray = field(init=False, repr=False, compare=False)
    _gram_inv: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        r = as_array("r", self.r, (None, 3), freeze=True)
        n = as_int_in_range("len(r)", r.shape[0], 1)
        G = np.zeros((6, n, 6))  # G[a, k, b] = (G_k)[a, b]
        diag = np.arange(6)
        G[diag, :, diag] = 1.0  # G_k = [[I, 0], [S(r_k), I]], eq (5)
        x, y, z = r[:, 0], r[:, 1], r[:, 2]
        G[3, :, 1], G[3, :, 2] = -z, y  # S(r_k) = [[0, -z, y], [z, 0, -x], [-y, x, 0]]
        G[4, :, 0], G[4, :, 2] = z, -x
        G[5, :, 0], G[5, :, 1] = -y, x
        G = G.reshape(6, 6 * n)
        gram_inv = np.linalg.inv(G @ G.T)  # (G G^T)^-1, 6x6, O(N) to form
        for arr in (G, gram_inv):
            arr.setflags(write=False)
        object.__setattr__(self, "r", r)
        object.__setattr__(self, "_G", G)
        object.__setattr__(self, "_gram_inv", gram_inv)

    @classmethod
    def from_points(cls, p_ee: object, p_o: object) -> "Grasp":
        """Grasp from grasp points p_k (N, 3) and object CoM p_o (3,), world frame [m]."""
        p = as_array("p_ee", p_ee, (None, 3))
        return cls(p - as_vector("p_o", p_o, 3)[None, :])

    # ----------------------------------------------------------------------------- dense (O(N) memory)
    @property
    def n(self) -> int:
        """Number of end effectors N."""
        return int(self.r.shape[0])

    @property
    def G(self) -> np.ndarray:
        """G (6, 6N), eq 4-5 (read-only)."""
        return self._G

    @property
    def gram(self) -> np.ndarray:
        """G G^T (6, 6) = sum_k G_k G_k^T (new array)."""
        return self._G @ self._G.T

    def block(self, k: int) -> np.ndarray:
        """G_k (6, 6), eq 5 (read-only view)."""
        k = as_int_in_range("k", k, 0, self.n - 1)
        return self._G[:, 6 * k: 6 * k + 6]

    def pinv(self) -> np.ndarray:
        """Moore-Penrose G^+ = G^T (G G^T)^-1 (6N, 6) (new array). O(N)."""
        return self._G.T @ self._gram_inv

    def null_space_basis(self) -> np.ndarray:
        """V (6N, 6N-6) of eq 7 (new array): block (k, k) = -V_k for k < N, last block row V_N.

        V_k = G_k^-1 = [[I, 0], [-S(r_k), I]], hence column block k of G V is -I + I = 0. O(N^2)
        memory: for tests and inspection only.
        """
        n = self.n
        Vk = np.broadcast_to(np.eye(6), (n, 6, 6)).copy()
        Vk[:, 3:, :3] = -_skews(self.r)
        V = np.zeros((6 * n, 6 * (n - 1)))
        for k in range(n - 1):
            V[6 * k: 6 * k + 6, 6 * k: 6 * k + 6] = -Vk[k]
            V[6 * (n - 1):, 6 * k: 6 * k + 6] = Vk[n - 1]
        return V

    # ----------------------------------------------------------------------------- O(N) splits
    def object_wrench(self, h_e: object) -> np.ndarray:
        """h_o = G h_e (6,) [N, N m] about the object CoM, eq 4 / 16. O(N).

        Args:
            h_e: (N, 6) wrenches applied on the object, row k about p_k.
        """
        return self._G @ _wrenches("h_e", h_e, self.n).reshape(-1)

    def distribute(self, h_o: object) -> np.ndarray:
        """G^+ h_o (N, 6): the least-norm end-effector wrenches producing h_o (eq 6, h_i = 0). O(N)."""
        y = self._gram_inv @ as_vector("h_o", h_o, 6)
        return (self._G.T @ y).reshape(self.n, 6)

    def external_part(self, h_e: object) -> np.ndarray:
        """h_E = G^+ G h_e (N, 6), eq 8. O(N)."""
        return self.distribute(self.object_wrench(h_e))

    def internal_part(self, h_e: object) -> np.ndarray:
        """h_I = V V^+ h_e = (I - G^+ G) h_e (N, 6), eq 9; G h_I = 0. O(N)."""
        h = _wrenches("h_e", h_e, self.n)
        return h - self.distribute(self._G @ h.reshape(-1))

    def own_internal(self, h_e: object, i: int) -> np.ndarray:
        """^i h_Ii = Gamma_i V V^+ h_e = h_i - G_i^T (G G^T)^-1 h_o (6,), eq 17. O(N).

        Args:
            h_e: (N, 6) robot i's collective estimate ^i h_e (eq 15).
            i: the robot, in [0, N-1].
        """
        i = as_int_in_range("i", i, 0, self.n - 1)
        h = _wrenches("h_e", h_e, self.n)
        y = self._gram_inv @ (self._G @ h.reshape(-1))  # (G G^T)^-1 h_o
        return h[i] - self._G[:, 6 * i: 6 * i + 6].T @ y


@dataclass(frozen=True)
class WeightedGrasp:
    """Weighted right inverse W^+ = A W^T (W A W^T)^-1 of W = G (seed 000 eq 12-13).

    A = blkdiag(A_1, ..., A_N) with one (6, 6) block per end effector; A = I gives Moore-Penrose.
    The "non-squeezing" choice of seed 000 eq 15 is :meth:`non_squeezing`. Seed 000 calls A
    positive definite, but its eq 15 block k [[0, I], [I, 0]] is symmetric *indefinite*
    (eigenvalues +-k); W A W^T = k N [[0, I], [I, 0]] is nevertheless always invertible, so W^+ is
    well defined. This class accepts any blocks for which W A W^T is invertible.

    Attributes:
        grasp: the grasp (W = grasp.G).
        weights: (N, 6, 6) blocks A_k (read-only copy).

    Cost: O(N) to build (W^+ stored as (6N, 6)), O(N) per split.
    """

    grasp: Grasp
    weights: np.ndarray
    _pinv: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not isinstance(self.grasp, Grasp):
            raise ConfigurationError("grasp", self.grasp, "a Grasp")
        n = self.grasp.n
        A = as_array("weights", self.weights, (n, 6, 6), freeze=True)
        G_blocks = self.grasp.G.reshape(6, n, 6).transpose(1, 0, 2)  # (N, 6, 6): G_k
        AGt = A @ G_blocks.transpose(0, 2, 1)  # A_k G_k^T
        WAWt = np.einsum("kij,kjl->il", G_blocks, AGt)  # sum_k G_k A_k G_k^T
        cond = np.linalg.cond(WAWt)
        if not np.isfinite(cond) or cond > MAX_CONDITION:
            raise NumericalError(f"W A W^T is singular or ill-conditioned (cond = {cond:.3g} > "
                                 f"{MAX_CONDITION:g}); choose other weights")
        pinv = (AGt @ np.linalg.inv(WAWt)).reshape(6 * n, 6)  # eq (13): A W^T (W A W^T)^-1
        pinv.setflags(write=False)
        object.__setattr__(self, "weights", A)
        object.__setattr__(self, "_pinv", pinv)

    @classmethod
    def non_squeezing(cls, grasp: Grasp, k: float = 1.0) -> "WeightedGrasp":
        """Seed 000 eq 15: A_k = k [[0, I3], [I3, 0]] (k != 0 cancels).

        Result (eq 16 for N = 2): W^+_k = (1/N) [[I, 0], [-S(r_k), I]] = G_k^-1 / N, i.e. every end
        effector carries the same share h_o / N of the object wrench (moved to its own grasp
        point): equal forces f_k = f_o / N, so no two end effectors push or pull against each other.
        """
        if not isinstance(k, (int, float, np.floating)) or not np.isfinite(k) or k == 0:
            raise ConfigurationError("k", k, "a finite non-zero number")
        block = np.zeros((6, 6))
        block[:3, 3:] = block[3:, :3] = k * np.eye(3)
        return cls(grasp, np.broadcast_to(block, (grasp.n, 6, 6)).copy())

    def pinv(self) -> np.ndarray:
        """W^+ (6N, 6), read-only."""
        return self._pinv

    def distribute(self, h_o: object) -> np.ndarray:
        """W^+ h_o (N, 6) (seed 000 eq 20, h_E for a desired object wrench). O(N)."""
        return (self._pinv @ as_vector("h_o", h_o, 6)).reshape(self.grasp.n, 6)

    def external_part(self, h: object) -> np.ndarray:
        """h_Er = W^+ W h (N, 6), seed 000 eq 21. O(N)."""
        return self.distribute(self.grasp.object_wrench(h))

    def internal_part(self, h: object) -> np.ndarray:
        """h_Ir = (I - W^+ W) h (N, 6), seed 000 eq 21; W h_Ir = 0 (eq 14). O(N)."""
        h = _wrenches("h", h, self.grasp.n)
        return h - self.external_part(h)

    def own_internal(self, h: object, i: int) -> np.ndarray:
        """Row i of (I - W^+ W) h (6,): h_i - W^+_i (W h). O(N)."""
        i = as_int_in_range("i", i, 0, self.grasp.n - 1)
        h = _wrenches("h", h, self.grasp.n)
        return h[i] - self._pinv[6 * i: 6 * i + 6] @ self.grasp.object_wrench(h)

