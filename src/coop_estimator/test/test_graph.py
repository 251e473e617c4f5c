"""CommunicationGraph: eq 1-2 on closed forms, neighbours, reduced Laplacian Hurwitz, refusals."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from coop_estimator.errors import ConfigurationError, GraphError
from coop_estimator.graph import CommunicationGraph


def random_strongly_connected(n: int, rng: np.random.Generator, p_extra: float = 0.3) -> CommunicationGraph:
    """A directed ring through a random permutation of the nodes plus random extra edges."""
    perm = rng.permutation(n)
    edges = {(int(perm[k - 1]), int(perm[k])) for k in range(n)}
    for j in range(n):
        for i in range(n):
            if i != j and rng.random() < p_extra:
                edges.add((j, i))
    return CommunicationGraph.from_edges(sorted(edges), n)


def test_directed_ring_of_three_closed_form() -> None:
    g = CommunicationGraph.named("directed_ring", 3)
    assert g.edges == ((0, 1), (1, 2), (2, 0))
    # a_ij = 1 iff j sends to i: robot 1 hears 0, robot 2 hears 1, robot 0 hears 2
    np.testing.assert_array_equal(g.adjacency, [[0, 0, 1], [1, 0, 0], [0, 1, 0]])
    np.testing.assert_array_equal(g.laplacian, [[1, 0, -1], [-1, 1, 0], [0, -1, 1]])
    assert g.in_neighbours(0) == (2,) and g.out_neighbours(0) == (1,)
    assert g.in_degree(1) == 1
    np.testing.assert_array_equal(g.reduced_laplacian(0), [[1, 0], [-1, 1]])


def test_named_topologies_degrees_and_row_sums() -> None:
    for n in (2, 3, 5, 8):
        ring = CommunicationGraph.named("directed_ring", n)
        bi = CommunicationGraph.named("bidirectional_ring", n)
        full = CommunicationGraph.named("complete", n)
        for i in range(n):
            assert ring.in_neighbours(i) == ((i - 1) % n,)
            assert bi.in_degree(i) == (1 if n == 2 else 2)
            assert full.in_neighbours(i) == tuple(j for j in range(n) if j != i)
            assert full.out_neighbours(i) == tuple(j for j in range(n) if j != i)
        for g in (ring, bi, full):
            np.testing.assert_allclose(g.laplacian.sum(axis=1), 0.0, atol=0)
            np.testing.assert_array_equal(np.diag(g.laplacian), g.adjacency.sum(axis=1))


def test_edge_direction_convention_of_eq1() -> None:
    g = CommunicationGraph.from_edges([(0, 1), (1, 0), (1, 2), (2, 0)], 3)
    assert g.adjacency[1, 0] == 1 and g.adjacency[0, 1] == 1
    assert g.adjacency[2, 1] == 1 and g.adjacency[1, 2] == 0
    assert g.in_neighbours(0) == (1, 2)
    assert g.out_neighbours(1) == (0, 2)


def test_reduced_laplacian_is_hurwitz_for_random_strongly_connected_graphs() -> None:
    rng = np.random.default_rng(11)
    for trial in range(200):
        n = int(rng.integers(2, 10))
        g = random_strongly_connected(n, rng, p_extra=float(rng.uniform(0.0, 0.6)))
        for i in range(n):
            eig = np.linalg.eigvals(-g.reduced_laplacian(i))
            assert eig.real.max() < -1e-9, (trial, g.edges, i, eig)


def test_reduced_laplacian_not_hurwitz_when_a_follower_is_cut_off() -> None:
    """Control case: the property fails without strong connectivity (so the test above can fail)."""
    A = np.array([[0, 0, 1], [1, 0, 0], [0, 0, 0]], dtype=float)  # robot 2 hears nobody
    L = np.diag(A.sum(axis=1)) - A
    Lbar = L[np.ix_([1, 2], [1, 2])]
    assert np.linalg.eigvals(-Lbar).real.max() >= 0.0


def test_refusals_name_the_problem() -> None:
    with pytest.raises(GraphError, match="n"):
        CommunicationGraph.named("directed_ring", 1)
    with pytest.raises(GraphError, match="self-loops"):
        CommunicationGraph.from_edges([(0, 1), (1, 1), (1, 0)], 2)
    with pytest.raises(GraphError, match="duplicates"):
        CommunicationGraph.from_edges([(0, 1), (1, 0), (0, 1)], 2)
    with pytest.raises(GraphError, match=r"\[0, 2\]"):
        CommunicationGraph.from_edges([(0, 1), (1, 2), (2, 3)], 3)
    with pytest.raises(GraphError, match="integer"):
        CommunicationGraph.from_edges([(0, 1.0), (1, 0)], 2)
    with pytest.raises(GraphError, match="topology"):
        CommunicationGraph.named("star", 3)
    # robot 2 only sends: nobody sends to it
    with pytest.raises(GraphError, match=r"robots \{2\} cannot be reached from robot 0"):
        CommunicationGraph.from_edges([(0, 1), (1, 0), (2, 0)], 3)
    # robot 2 only receives
    with pytest.raises(GraphError, match=r"robots \{2\} cannot reach robot 0"):
        CommunicationGraph.from_edges([(0, 1), (1, 0), (1, 2)], 3)
    # two separate pairs: both messages
    with pytest.raises(GraphError, match=r"\{2, 3\} cannot be reached.*\{2, 3\} cannot reach"):
        CommunicationGraph.from_edges([(0, 1), (1, 0), (2, 3), (3, 2)], 4)
    g = CommunicationGraph.named("complete", 3)
    with pytest.raises(ConfigurationError, match="i"):
        g.in_neighbours(3)


def test_immutable() -> None:
    g = CommunicationGraph.named("directed_ring", 4)
    with pytest.raises(dataclasses.FrozenInstanceError):
        g.n = 5  # type: ignore[misc]
    with pytest.raises(ValueError):
        g.adjacency[0, 1] = 1.0
    with pytest.raises(ValueError):
        g.laplacian[0, 0] = 3.0
    Lbar = g.reduced_laplacian(0)
    Lbar[0, 0] = 99.0  # a copy: the graph is unchanged
    assert g.laplacian[1, 1] == 1.0
    assert g == CommunicationGraph.from_edges([(3, 0), (0, 1), (1, 2), (2, 3)], 4)
