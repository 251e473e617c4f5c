"""Directed communication graph of the robot team (seed 001, section II).

Nodes are robot ids ``0 .. N-1``. An edge ``(j, i)`` means robot ``j`` sends to robot ``i``; the
neighbour set of robot i is ``N_i = {j : (j, i) in E}`` (its *in*-neighbours). Then

* adjacency (eq 1): ``a_ij = 1`` iff ``(j, i) in E``, ``a_ii = 0`` (row i lists who i hears from),
* Laplacian (eq 2): ``L = diag(A 1) - A``, so ``l_ii = |N_i|`` and ``l_ij = -a_ij``,
* reduced Laplacian ``L_bar_i``: L without row and column i. For a strongly connected graph
  ``-L_bar_i`` is Hurwitz for every i (seed 001 ref. [20]): robot i is a leader that reaches
  every follower, which is what makes the consensus bank of eq 11-14 converge.

The graph must be strongly connected (every robot's wrench must reach every other robot);
anything else is refused with a :class:`~coop_estimator.errors.GraphError` that names the robots
that cannot reach, or cannot be reached from, robot 0.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Iterable

import numpy as np

from coop_estimator.errors import GraphError
from coop_estimator.validation import as_int_in_range

#: Named topologies accepted by :meth:`CommunicationGraph.named`.
TOPOLOGIES = ("directed_ring", "bidirectional_ring", "complete")


@dataclass(frozen=True)
class CommunicationGraph:
    """An immutable, validated, strongly connected directed graph on robots 0..N-1.

    Attributes:
        n: number of robots N >= 2.
        edges: sorted tuple of ``(sender j, receiver i)`` pairs.
    """

    n: int
    edges: tuple[tuple[int, int], ...]
    _adjacency: np.ndarray = field(init=False, repr=False, compare=False)
    _laplacian: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        n = _team_size(self.n)
        edges = _validated_edges(self.edges, n)
        object.__setattr__(self, "n", n)
        object.__setattr__(self, "edges", edges)
        A = np.zeros((n, n))
        for j, i in edges:
            A[i, j] = 1.0  # eq (1), seed 001: a_ij = 1 iff (j, i) in E
        L = np.diag(A.sum(axis=1)) - A  # eq (2), seed 001
        A.setflags(write=False)
        L.setflags(write=False)
        object.__setattr__(self, "_adjacency", A)
        object.__setattr__(self, "_laplacian", L)
        _require_strongly_connected(A, edges)

    # ----------------------------------------------------------------------------- construction
    @classmethod
    def from_edges(cls, edges: Iterable[tuple[int, int]], n: int) -> "CommunicationGraph":
        """Graph from ``[(j, i), ...]`` (j sends to i) on ``n`` robots."""
        return cls(n=n, edges=tuple(tuple(e) for e in edges))  # type: ignore[arg-type]

    @classmethod
    def named(cls, topology: str, n: int) -> "CommunicationGraph":
        """A named topology on ``n >= 2`` robots.

        * ``directed_ring`` (default of the stack; the paper's 3-node cycle): i-1 -> i (mod N),
        * ``bidirectional_ring``: i-1 -> i and i -> i-1 (for N = 2 it is the single pair),
        * ``complete``: every j -> i, j != i.
        """
        n = _team_size(n)
        if topology == "directed_ring":
            edges = {((i - 1) % n, i) for i in range(n)}
        elif topology == "bidirectional_ring":
            edges = {((i - 1) % n, i) for i in range(n)} | {(i, (i - 1) % n) for i in range(n)}
        elif topology == "complete":
            edges = {(j, i) for i in range(n) for j in range(n) if j != i}
        else:
            raise GraphError("topology", topology, f"one of {TOPOLOGIES}")
        return cls(n=n, edges=tuple(sorted(edges)))

    # ----------------------------------------------------------------------------- matrices
    @property
    def adjacency(self) -> np.ndarray:
        """A (N, N), eq 1: ``A[i, j] = 1`` iff j sends to i (read-only)."""
        return self._adjacency

    @property
    def laplacian(self) -> np.ndarray:
        """L (N, N), eq 2 (read-only); rows sum to zero."""
        return self._laplacian

    def reduced_laplacian(self, i: int) -> np.ndarray:
        """L_bar_i (N-1, N-1): L without row and column i (new array)."""
        i = self._node("i", i)
        keep = np.arange(self.n) != i
        return self._laplacian[np.ix_(keep, keep)].copy()

    # ----------------------------------------------------------------------------- neighbours
    def in_neighbours(self, i: int) -> tuple[int, ...]:
        """N_i: the robots that send to robot i, ascending."""
        i = self._node("i", i)
        return tuple(int(j) for j in np.flatnonzero(self._adjacency[i]))

    def out_neighbours(self, i: int) -> tuple[int, ...]:
        """The robots that robot i sends to, ascending."""
        i = self._node("i", i)
        return tuple(int(k) for k in np.flatnonzero(self._adjacency[:, i]))

    def in_degree(self, i: int) -> int:
        """|N_i| = l_ii (eq 2)."""
        i = self._node("i", i)
        return int(self._laplacian[i, i])

    def _node(self, name: str, i: object) -> int:
        return as_int_in_range(name, i, 0, self.n - 1)


def _team_size(n: object) -> int:
    """N as an int >= 2 (a team of one has nobody to talk to)."""
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or int(n) < 2:
        raise GraphError("n", n, "an integer number of robots >= 2")
    return int(n)


def _validated_edges(edges: object, n: int) -> tuple[tuple[int, int], ...]:
    """Sorted tuple of integer pairs in range, without self-loops or duplicates."""
    try:
        pairs = [tuple(e) for e in edges]  # type: ignore[union-attr]
    except TypeError as exc:
        raise GraphError("edges", edges, "an iterable of (sender, receiver) pairs") from exc
    out: list[tuple[int, int]] = []
    for e in pairs:
        if len(e) != 2 or any(isinstance(v, bool) or not isinstance(v, (int, np.integer)) for v in e):
            raise GraphError("edges", e, "a pair of integer robot ids (sender j, receiver i)")
        j, i = int(e[0]), int(e[1])
        if not (0 <= j < n and 0 <= i < n):
            raise GraphError("edges", (j, i), f"robot ids in [0, {n - 1}]")
        if j == i:
            raise GraphError("edges", (j, i), "no self-loops (a_ii = 0, eq 1)")
        out.append((j, i))
    dup = sorted({e for e in out if out.count(e) > 1})
    if dup:
        raise GraphError("edges", dup, "each edge at most once (duplicates found)")
    return tuple(sorted(out))


def _reachable(M: np.ndarray, start: int) -> np.ndarray:
    """Boolean (N,) mask of nodes reachable from ``start`` following M[src, dst] != 0."""
    seen = np.zeros(M.shape[0], dtype=bool)
    seen[start] = True
    frontier = seen.copy()
    while frontier.any():
        nxt = (M[frontier].sum(axis=0) > 0) & ~seen
        seen |= nxt
        frontier = nxt
    return seen


def _require_strongly_connected(A: np.ndarray, edges: tuple[tuple[int, int], ...]) -> None:
    """Raise GraphError unless every robot reaches and is reached from robot 0."""
    send = A.T  # send[j, i] = 1 iff j sends to i
    unreached = np.flatnonzero(~_reachable(send, 0))
    cannot_reach = np.flatnonzero(~_reachable(A, 0))  # follow edges backwards
    problems = []
    if unreached.size:
        problems.append(f"robots {set(unreached.tolist())} cannot be reached from robot 0")
    if cannot_reach.size:
        problems.append(f"robots {set(cannot_reach.tolist())} cannot reach robot 0")
    if problems:
        raise GraphError("edges", list(edges), "a strongly connected graph (seed 001, section II); "
                         + " and ".join(problems))
