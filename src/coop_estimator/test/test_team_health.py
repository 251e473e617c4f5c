"""Relayed team health: ages grow along the graph, the freshest path wins, own health only."""

from __future__ import annotations

import math

import numpy as np
import pytest

from coop_estimator import team_health as th
from coop_estimator.errors import ConfigurationError
from coop_estimator.graph import CommunicationGraph


def _team(graph: CommunicationGraph, timeout: float = 0.05) -> list[th.TeamHealth]:
    return [th.TeamHealth(i, graph.n, graph.in_neighbours(i), timeout) for i in range(graph.n)]


def _run(graph, steps, dt=0.001, alive=None, own=None):
    """Lockstep: every robot publishes at t, the others use it at t + dt (one-step delay)."""
    team = _team(graph)
    published = {}
    for s in range(steps):
        t = s * dt
        out = {}
        for i, h in enumerate(team):
            if alive is not None and not alive(i, s):
                continue
            for j in graph.in_neighbours(i):
                if j in published:
                    h.receive(j, *published[j])
            ages, health = h.update(t, own(i, s) if own else th.OK)
            out[i] = (t, ages.copy(), health.copy())
        published.update(out)
    return team


def test_ages_equal_hop_delays_on_a_directed_ring():
    g = CommunicationGraph.named("directed_ring", 5)
    team = _run(g, 20)
    for i, h in enumerate(team):
        for k in range(5):
            hops = (i - k) % 5   # k -> k+1 -> ... -> i
            assert h.ages[k] == pytest.approx(hops * 0.001, abs=1e-12)
        assert h.problems() == []


def test_a_silent_robot_is_seen_by_everyone_after_the_timeout():
    """Once robot 1 stops, every teammate's age of it is t - t_last (the relay adds no delay to the
    age, only to the arrival of fresh news): all see the silence when it exceeds the timeout."""
    g = CommunicationGraph.named("directed_ring", 4)
    dead_from = 100                       # robot 1's last bank: step 99, t = 0.099 s
    t_last = (dead_from - 1) * 0.001
    for steps in (140, 150, 151, 200):    # timeout 50 ms: silent beyond it from t = 0.150 s on
        team = _run(g, steps, alive=lambda i, s: i != 1 or s < dead_from)
        t_end = (steps - 1) * 0.001
        for i in (0, 2, 3):
            assert team[i].ages[1] == pytest.approx(t_end - t_last, abs=1e-12)
            probs = {p.robot: p for p in team[i].problems()}
            # (a directed ring relays everything through robot 1: news of robots upstream of it
            # stops too, so they may be reported as well)
            assert (1 in probs) == (t_end - t_last > 0.05 + 1e-12)
            if 1 in probs:
                assert "silent" in probs[1].describe(0.05)


def test_the_freshest_path_wins():
    # 0 -> 1 -> 2 -> 0 and 0 -> 2: robot 2 hears 0 directly (1 hop) and through 1 (2 hops)
    g = CommunicationGraph.from_edges([(0, 1), (1, 2), (2, 0), (0, 2)], 3)
    team = _run(g, 10)
    assert team[2].ages[0] == pytest.approx(0.001)


def test_own_health_is_relayed_but_holds_are_not_echoed():
    g = CommunicationGraph.named("directed_ring", 3)
    team = _run(g, 30, own=lambda i, s: th.HOLD if (i == 1 and 10 <= s < 20) else th.OK)
    for h in team:
        assert h.problems() == []       # robot 1 recovered: nobody keeps holding (no echo cycle)
    team = _run(g, 15, own=lambda i, s: th.FAULT if i == 1 and s >= 5 else th.OK)
    assert [p.robot for p in team[0].problems()] == [1] and team[0].health[1] == th.FAULT
    assert "arm fault" in team[0].problems()[0].describe(0.05)


def test_never_heard_is_unknown_and_infinite():
    h = th.TeamHealth(0, 3, (2,), 0.05)
    ages, health = h.update(0.0, th.OK)
    assert ages[0] == 0.0 and math.isinf(ages[1]) and health[1] == th.UNKNOWN
    assert [p.robot for p in h.problems()] == [1, 2]
    assert h.problems()[0].describe(0.05) == "robot 1 never heard"


def test_bad_input():
    with pytest.raises(ConfigurationError, match="robot_id"):
        th.TeamHealth(3, 3, (2,), 0.05)
    with pytest.raises(ConfigurationError, match="timeout_s"):
        th.TeamHealth(0, 3, (2,), 0.0)
    h = th.TeamHealth(0, 3, (2,), 0.05)
    with pytest.raises(ConfigurationError, match="sender"):
        h.receive(1, 0.0, np.zeros(3), np.zeros(3))
    with pytest.raises(ConfigurationError, match="ages/health"):
        h.receive(2, 0.0, np.zeros(2), np.zeros(3))
