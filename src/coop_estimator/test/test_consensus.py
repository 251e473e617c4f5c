"""ConsensusBank (seed 001 eq 11-15): closed-form steps, lockstep team simulations, refusals.

The team simulations run all N banks together; at step t every bank first receives the banks its
in-neighbours published at step t-1 (one-step network delay), then updates with its own wrench.
"""

from __future__ import annotations

from typing import Callable

import numpy as np
import pytest

from coop_estimator.consensus import ConsensusBank, ConsensusInputError
from coop_estimator.errors import ConfigurationError, ShapeError
from coop_estimator.graph import CommunicationGraph

DT = 1e-3
K0 = 50.0  # 1/s: a = 0.05 per 1 ms step


def _random_strongly_connected(n: int, rng: np.random.Generator, p_extra: float) -> CommunicationGraph:
    perm = rng.permutation(n)
    edges = {(int(perm[k - 1]), int(perm[k])) for k in range(n)}
    edges |= {(j, i) for j in range(n) for i in range(n) if i != j and rng.random() < p_extra}
    return CommunicationGraph.from_edges(sorted(edges), n)


NON_SYMMETRIC = CommunicationGraph.from_edges([(0, 1), (1, 2), (2, 3), (3, 0), (0, 2), (3, 1)], 4)


def simulate(graph: CommunicationGraph, wrench: Callable[[float], np.ndarray], stamps: np.ndarray,
             k0: float = K0, initial: np.ndarray | None = None) -> tuple[list[ConsensusBank], np.ndarray]:
    """Run the team; return the banks and the error history (T, N, N, 6): err[t, i, k] = h_k - ^i h_k."""
    n = graph.n
    banks = [ConsensusBank.from_graph(graph, i, k0, DT, initial_estimate=initial) for i in range(n)]
    published: list[tuple[float, np.ndarray] | None] = [None] * n
    err = np.empty((len(stamps), n, n, 6))
    for t, now in enumerate(stamps):
        h = wrench(now)
        for i, bank in enumerate(banks):
            for j in bank.in_neighbours:
                if published[j] is not None:
                    bank.receive(j, *published[j])
        out = [bank.update(h[i], now) for i, bank in enumerate(banks)]
        published = [(now, o) for o in out]
        err[t] = h[None, :, :] - np.stack(out)
    return banks, err


def _constant_wrenches(n: int, seed: int) -> np.ndarray:
    return np.random.default_rng(seed).normal(0.0, 10.0, (n, 6))


@pytest.mark.parametrize("graph", [CommunicationGraph.named("directed_ring", 3),
                                   CommunicationGraph.named("directed_ring", 5), NON_SYMMETRIC],
                         ids=["ring3", "ring5", "nonsymmetric4"])
def test_error_vanishes_for_constant_wrenches(graph: CommunicationGraph) -> None:
    h = _constant_wrenches(graph.n, 1)
    stamps = DT * np.arange(2000)  # 2 s = 100 time constants 1/k0
    banks, err = simulate(graph, lambda t: h, stamps)
    assert np.abs(err[0]).max() > 1.0  # the estimates start at zero, far from h
    np.testing.assert_allclose(err[-1], 0.0, atol=1e-9 * np.abs(h).max())
    for b in banks:
        assert b.saturated_steps == 0


def test_error_vanishes_on_random_strongly_connected_graphs() -> None:
    rng = np.random.default_rng(5)
    for _ in range(5):
        n = int(rng.integers(2, 7))
        graph = _random_strongly_connected(n, rng, 0.3)
        k0 = 1.0 / (DT * max(graph.in_degree(i) for i in range(n)))  # the largest admissible k0
        h = _constant_wrenches(n, int(rng.integers(1000)))
        _, err = simulate(graph, lambda t: h, DT * np.arange(600), k0=k0)
        np.testing.assert_allclose(err[-1], 0.0, atol=1e-9 * np.abs(h).max())


@pytest.mark.parametrize("graph", [CommunicationGraph.named("directed_ring", 3), NON_SYMMETRIC],
                         ids=["ring3", "nonsymmetric4"])
def test_ramp_error_is_bounded_by_the_steady_state_lag(graph: CommunicationGraph) -> None:
    """Ramp h_k(t) = h_k(0) + rho_k t.

    Bound: the followers' errors of leader k obey e(t) = (I - a L_bar_k) e(t-1) + rho_k dt 1 with a
    nonnegative iteration matrix (a N_i <= 1). Starting from e(0) = 0 (estimates initialised at
    the true h(0)) the errors rise monotonically to the fixed point e_ss = (rho_k / k0) L_bar_k^-1 1,
    so |e(t)| <= |e_ss| for all t, and e(t) -> e_ss (the continuous-time lag of eq 14).
    """
    n = graph.n
    rng = np.random.default_rng(2)
    h0 = rng.normal(0.0, 10.0, (n, 6))
    rho = rng.normal(0.0, 5.0, (n, 6))  # N/s, N m/s
    stamps = DT * np.arange(3000)
    _, err = simulate(graph, lambda t: h0 + rho * t, stamps, initial=h0)
    for k in range(n):
        followers = [i for i in range(n) if i != k]
        lag = np.linalg.solve(graph.reduced_laplacian(k), np.ones(n - 1)) / K0  # s, per follower
        e_ss = lag[:, None] * rho[k][None, :]  # (N-1, 6)
        e_k = err[:, followers, k, :]  # (T, N-1, 6)
        assert np.all(np.abs(e_k) <= np.abs(e_ss)[None] * (1 + 1e-9) + 1e-12)
        np.testing.assert_allclose(e_k[-1], e_ss, atol=1e-8 * np.abs(e_ss).max())


def test_single_step_closed_forms() -> None:
    # robot 2 of 3 hears robots 0 and 1; k0 dt_nominal N_i = 100 * 1e-3 * 2 = 0.2
    bank = ConsensusBank(2, 3, [0, 1], k0=100.0, dt_nominal=DT)
    b0 = np.arange(18.0).reshape(3, 6)
    b1 = -2.0 * np.arange(18.0).reshape(3, 6)
    bank.receive(0, 0.0, b0)
    bank.receive(1, 0.0, b1)
    own = np.full(6, 7.0)
    out = bank.update(own, 0.0)  # first call: dt = dt_nominal, a = 0.1, estimates were zero
    expected = 0.1 * (b0 + b1)
    expected[2] = own
    np.testing.assert_allclose(out, expected, atol=1e-12)
    # a late cycle of 1.5 ms: a = 0.15, still convex (0.3 <= 1)
    prev = out.copy()
    out = bank.update(own, 1.5e-3)
    expected = prev + 0.15 * (b0 + b1 - 2 * prev)
    expected[2] = own
    np.testing.assert_allclose(out, expected, atol=1e-12)
    assert bank.saturated_steps == 0
    # a very late cycle of 20 ms: k0 dt N_i = 4 > 1 -> a = 1/2, the estimate jumps to the average
    out = bank.update(own, 21.5e-3)
    expected = 0.5 * (b0 + b1)
    expected[2] = own
    np.testing.assert_allclose(out, expected, atol=1e-12)
    assert bank.saturated_steps == 1 and bank.updates == 3


def test_variable_dt_converges_and_counts_saturation() -> None:
    graph = CommunicationGraph.named("bidirectional_ring", 4)  # N_i = 2
    k0 = 250.0  # k0 * DT * N_i = 0.5: cycles longer than 2 ms saturate
    rng = np.random.default_rng(9)
    stamps = np.cumsum(rng.uniform(0.5e-3, 4e-3, 1500))
    h = _constant_wrenches(4, 3)
    banks, err = simulate(graph, lambda t: h, stamps, k0=k0)
    np.testing.assert_allclose(err[-1], 0.0, atol=1e-9 * np.abs(h).max())
    # saturation happens exactly on the late cycles (first call uses dt_nominal)
    expected = int(np.sum(k0 * np.diff(stamps) * 2 > 1.0))
    assert expected > 100
    for b in banks:
        assert b.saturated_steps == expected
    # convex updates from zero: every estimate stays between 0 and the true value (no overshoot)
    est = h[None, None] - err  # (T, i, k, 6)
    lo, hi = np.minimum(0.0, h), np.maximum(0.0, h)
    assert np.all(est >= lo[None, None] - 1e-12) and np.all(est <= hi[None, None] + 1e-12)


def test_missing_neighbour_is_reused_and_reported_stale() -> None:
    bank = ConsensusBank(1, 3, [0, 2], k0=100.0, dt_nominal=DT, stale_timeout_s=0.01)
    assert bank.ages(0.0) == {0: np.inf, 2: np.inf}
    b0 = np.ones((3, 6))
    bank.receive(0, 0.0, b0)
    for t in range(1, 201):  # robot 2 never sends; robot 0 stops after its first bank
        out = bank.update(np.zeros(6), t * DT)
    st = bank.staleness()
    assert st.ages[0] == pytest.approx(0.2) and st.ages[2] == np.inf
    assert st.stale == (0, 2)
    # robot 0's last bank is reused: the estimates of robots 0 and 2 converge to its values
    np.testing.assert_allclose(out[[0, 2]], 1.0, atol=1e-8)
    bank.receive(2, 0.2, 2.0 * b0)
    assert bank.staleness(0.205).stale == (0,)


def test_receive_rejections_carry_a_reason() -> None:
    bank = ConsensusBank(0, 3, [2], k0=10.0, dt_nominal=DT)
    good = np.zeros((3, 6))
    cases = [
        ((1, 0.0, good), "unknown_sender"),
        ((True, 0.0, good), "unknown_sender"),
        ((2, 0.0, np.zeros((2, 6))), "shape"),
        ((2, 0.0, "bank"), "shape"),
        ((2, 0.0, np.full((3, 6), np.nan)), "non_finite"),
        ((2, float("inf"), good), "non_finite"),
    ]
    for args, reason in cases:
        with pytest.raises(ConsensusInputError) as exc:
            bank.receive(*args)
        assert exc.value.reason == reason
    bank.receive(2, 1.0, good)
    bank.receive(2, 1.0, good)  # same stamp: replaces
    with pytest.raises(ConsensusInputError, match="stamp_backwards") as exc:
        bank.receive(2, 0.999, good)
    assert exc.value.sender == 2 and exc.value.reason in ConsensusInputError.REASONS
    bank.update(np.zeros(6), 1.0)
    with pytest.raises(ConsensusInputError, match="stamp_backwards"):
        bank.update(np.zeros(6), 0.5)
    with pytest.raises(ShapeError, match="own_wrench"):
        bank.update(np.zeros(3), 2.0)
    with pytest.raises(ConfigurationError, match="own_wrench"):
        bank.update(np.full(6, np.nan), 2.0)


def test_constructor_validation() -> None:
    with pytest.raises(ConfigurationError, match=r"k0 = 600.*dt_nominal = 0.001 s.*N_i = 2.*k0 <= 500"):
        ConsensusBank(0, 3, [1, 2], k0=600.0, dt_nominal=1e-3)
    with pytest.raises(ConfigurationError, match="in_neighbours"):
        ConsensusBank(0, 3, [0, 1], k0=1.0, dt_nominal=1e-3)
    with pytest.raises(ConfigurationError, match="in_neighbours"):
        ConsensusBank(0, 3, [1, 1], k0=1.0, dt_nominal=1e-3)
    with pytest.raises(ConfigurationError, match="in_neighbours"):
        ConsensusBank(0, 3, [], k0=1.0, dt_nominal=1e-3)
    with pytest.raises(ConfigurationError, match="team_size"):
        ConsensusBank(0, 1, [1], k0=1.0, dt_nominal=1e-3)
    with pytest.raises(ConfigurationError, match="robot_id"):
        ConsensusBank(3, 3, [1], k0=1.0, dt_nominal=1e-3)
    with pytest.raises(ConfigurationError, match="k0"):
        ConsensusBank(0, 3, [1], k0=-1.0, dt_nominal=1e-3)
    with pytest.raises(ShapeError, match="initial_estimate"):
        ConsensusBank(0, 3, [1], k0=1.0, dt_nominal=1e-3, initial_estimate=np.zeros((3, 3)))


def test_outputs_and_inputs_are_not_aliased() -> None:
    bank = ConsensusBank(0, 2, [1], k0=100.0, dt_nominal=DT)
    incoming = np.ones((2, 6))
    bank.receive(1, 0.0, incoming)
    incoming[:] = 1e6  # the caller changes its array after sending
    out = bank.update(np.zeros(6), 0.0)
    np.testing.assert_allclose(out[1], 0.1, atol=1e-12)
    with pytest.raises(ValueError):
        out[0, 0] = 1.0
    with pytest.raises(ValueError):
        bank.estimates[1, 0] = 1.0
    own = np.arange(6.0)
    out = bank.update(own, DT)
    own[:] = -1.0
    np.testing.assert_allclose(bank.estimates[0], np.arange(6.0), atol=0)


def test_largest_admissible_gain_is_not_counted_as_saturated() -> None:
    """k0 = 1 / (dt N_i) exactly, stamps accumulated in floating point: no saturation counted."""
    graph = CommunicationGraph.named("complete", 16)
    bank = ConsensusBank.from_graph(graph, 0, 1.0 / (DT * 15), DT)
    t = 0.0
    for _ in range(1000):
        t += DT
        bank.update(np.zeros(6), t)
    assert bank.saturated_steps == 0


def test_discrete_iteration_is_a_contraction_on_random_graphs() -> None:
    """-L_bar_k Hurwitz (section II) and, at the largest admissible gain a = 1 / max N_i, the
    follower error iteration I - a L_bar_k has spectral radius < 1 (what the bank relies on)."""
    rng = np.random.default_rng(21)
    for _ in range(100):
        n = int(rng.integers(2, 12))
        graph = _random_strongly_connected(n, rng, float(rng.uniform(0.0, 0.5)))
        a = 1.0 / max(graph.in_degree(i) for i in range(n))
        for k in range(n):
            Lbar = graph.reduced_laplacian(k)
            assert np.linalg.eigvals(-Lbar).real.max() < 0.0
            assert np.abs(np.linalg.eigvals(np.eye(n - 1) - a * Lbar)).max() < 1.0


def test_per_cycle_paths_equal_the_reference_formulas() -> None:
    """update() (one-neighbour shortcut, in-place step) and stale_neighbours() against eq 11 / 15
    and staleness() written out, bit for bit, on random rings and complete graphs with late,
    missing and never-heard neighbours."""
    rng = np.random.default_rng(33)
    for n, topology in ((2, "directed_ring"), (5, "directed_ring"), (4, "bidirectional_ring"), (5, "complete")):
        graph = CommunicationGraph.named(topology, n)
        i = 1
        nbrs = graph.in_neighbours(i)
        k0 = 0.9 / (DT * len(nbrs))
        bank = ConsensusBank.from_graph(graph, i, k0, DT, stale_timeout_s=0.004)
        est, last = {j: np.zeros((n, 6)) for j in nbrs}, np.zeros((n, 6))
        heard = {j: False for j in nbrs}
        stamps = {j: -np.inf for j in nbrs}
        t = prev = 0.0
        for step in range(300):
            t += DT * (2.5 if step % 40 == 39 else 1.0)
            for j in nbrs:
                if step >= 3 * j and (step + j) % 6:
                    est[j] = rng.normal(0.0, 4.0, (n, 6))
                    bank.receive(j, t - DT, est[j])
                    heard[j], stamps[j] = True, t - DT
            h_i = rng.normal(0.0, 4.0, 6)
            a = min(k0 * (DT if step == 0 else t - prev), 1.0 / len(nbrs))
            total = sum((est[j] for j in nbrs if heard[j]), np.zeros((n, 6)))
            expected = last + a * (total - float(sum(heard.values())) * last)  # eq 11
            expected[i] = h_i                                                  # eq 15
            got = bank.update(h_i, t)
            if sum(heard.values()) <= 1:  # no sum of several banks: same operations
                np.testing.assert_array_equal(got, expected)
            else:
                np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12)
            last, prev = got.copy(), t
            now = t + 0.003 * (step % 3)
            assert bank.stale_neighbours(now) == bank.staleness(now).stale
            assert bank.stale_neighbours(now) == tuple(j for j in nbrs if now - stamps[j] > 0.004)
