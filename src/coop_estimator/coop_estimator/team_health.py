"""Team health relayed over the communication graph: who has been heard how recently, and who stops.

The consensus bank (eq 11) makes every robot's wrench known to every other robot through a strongly
connected graph, but a robot only *hears* its in-neighbours. If robot 1 of the directed ring
0 -> 1 -> 2 -> 0 dies, robot 2 notices (its in-neighbour falls silent) while robot 0 keeps hearing
robot 2 and would carry on alone. So each bank also carries, for every robot k, the age of the
newest information about k and k's own health, relayed the way a leader signal is (each robot
leads its own entry):

    age_i[k] = 0                                                     k = i
    age_i[k] = min over in-neighbours j of (age_j[k] + t - t_j)      k != i   (t_j: stamp of j's bank)
    health_i[k] = health_j*[k] of the minimizing j*

so robot i sees robot k's silence after ``timeout + (hops from k to i) x (period + delay)``.
``health`` is a robot's OWN condition (its inputs, its arm), never a hold it copies from others:
relaying "I hold because you hold" would let a cycle of robots hold each other forever.

Pure Python/numpy, no ROS; the robot node hands it the banks' ``ages``/``health`` fields.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from coop_estimator.errors import ConfigurationError
from coop_estimator.validation import as_int_in_range, as_positive

OK, HOLD, FAULT, NOT_READY, UNKNOWN = 0, 1, 2, 3, 255  # = coop_msgs/WrenchBank.HEALTH_*
HEALTH_NAMES = {OK: "ok", HOLD: "holding", FAULT: "arm fault", NOT_READY: "not ready", UNKNOWN: "unknown"}


@dataclass(frozen=True)
class TeamProblem:
    """Why the team cannot move: robot ``robot`` is silent for ``age_s`` or reports ``health``."""

    robot: int
    age_s: float
    health: int

    def describe(self, timeout_s: float) -> str:
        if self.health == UNKNOWN or not math.isfinite(self.age_s):
            return f"robot {self.robot} never heard"
        if self.age_s > timeout_s:
            return f"robot {self.robot} silent for {self.age_s * 1e3:.1f} ms"
        return f"robot {self.robot} {HEALTH_NAMES.get(self.health, str(self.health))}"


class TeamHealth:
    """Robot i's view of the whole team's liveness and health (module docstring).

    Args:
        robot_id: i.
        team_size: N.
        in_neighbours: the robots whose banks i receives.
        timeout_s: [s] information older than this makes the robot a problem.
    """

    def __init__(self, robot_id: int, team_size: int, in_neighbours: Sequence[int], timeout_s: float) -> None:
        self.n = as_int_in_range("team_size", team_size, 2)
        self.i = as_int_in_range("robot_id", robot_id, 0, self.n - 1)
        for j in in_neighbours:
            as_int_in_range("in_neighbours[]", j, 0, self.n - 1)
        self.in_neighbours = tuple(in_neighbours)
        self.timeout_s = as_positive("timeout_s", timeout_s)
        self._views: dict[int, tuple[float, np.ndarray, np.ndarray]] = {}
        self.ages = np.full(self.n, math.inf)
        self.health = np.full(self.n, UNKNOWN, dtype=np.uint8)
        self._unknown = (self.ages.copy(), self.health.copy())  # templates: nobody heard (never written)

    def receive(self, sender: int, stamp_s: float, ages: np.ndarray, health: np.ndarray) -> None:
        """Keep in-neighbour ``sender``'s relayed view (N ages [s], N health codes) of time ``stamp_s``.

        Raises:
            ConfigurationError: a sender that is not an in-neighbour, or arrays not of length N
                (the node checks these on arrival; this guards the module's own contract).
        """
        if sender not in self.in_neighbours:
            raise ConfigurationError("sender", sender, f"an in-neighbour of robot {self.i}: {list(self.in_neighbours)}")
        a = np.asarray(ages, dtype=float)
        h = np.asarray(health, dtype=np.uint8)
        if a.shape != (self.n,) or h.shape != (self.n,):
            raise ConfigurationError("ages/health", (a.shape, h.shape), f"{self.n} entries each")
        self._views[sender] = (float(stamp_s), a.copy(), h.copy())

    def update(self, now_s: float, own_health: int) -> tuple[np.ndarray, np.ndarray]:
        """The relayed view at ``now_s`` (what i publishes): ages (N,) [s] and health (N,) codes."""
        ages, health = self._unknown[0].copy(), self._unknown[1].copy()
        for stamp, a, h in self._views.values():
            cand = a + max(0.0, now_s - stamp)
            better = cand < ages
            ages[better] = cand[better]
            health[better] = h[better]
        ages[self.i] = 0.0
        health[self.i] = own_health
        self.ages, self.health = ages, health
        return ages, health

    def problems(self) -> list[TeamProblem]:
        """Teammates that are silent beyond the timeout, never heard, or not OK (last update)."""
        out = []
        for k in range(self.n):
            if k == self.i:
                continue
            age, h = float(self.ages[k]), int(self.health[k])
            if h != OK or not age <= self.timeout_s:
                out.append(TeamProblem(k, age, h))
        return out
