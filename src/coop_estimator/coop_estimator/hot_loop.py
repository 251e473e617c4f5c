"""A lean receive loop for the 1 kHz path of a node (rclpy's executors cost too much per message).

rclpy's ``SingleThreadedExecutor.spin_once`` rebuilds an rcl wait set over every entity of the
node (parameter services, timers, guard conditions, ...) on each call and dispatches through
generators and coroutines; on this project's 2-core machines that is most of the per-message
cost. :class:`HotLoop` keeps ONE rcl wait set over the few subscriptions of the control path,
waits on it, and takes every ready message straight into the subscription's own callback.
Everything else of the node (parameter services, the ResetArm service, slow subscriptions) is
served by an ordinary executor between hot iterations, at ``housekeeping_period_s``.

Both loops run in the caller's thread, so a message is taken exactly once, by either of them, and
callbacks never run concurrently. Measured ping-pong round trip between two processes on the
reference machine (one ArmState out, one JointCommand back, Fast DDS shared memory):
SingleThreadedExecutor 285 us median / 3,100 Hz, EventsExecutor 216 us / 4,100 Hz, HotLoop 215 us /
4,200 Hz with a lower p99 (414 us vs 550 us) and no idle spinning.
"""

from __future__ import annotations

import time
from typing import Any, Callable, Sequence

from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy


class HotLoop:
    """Wait on a fixed set of subscriptions with one reusable wait set.

    Args:
        node: the rclpy node owning the subscriptions (its context is used).
        subscriptions: the hot-path subscriptions (created with ``node.create_subscription``).
        executor: an executor with ``node`` added, for everything else; ``None`` disables
            housekeeping.
        housekeeping_period_s: how often ``executor.spin_once(0)`` runs [s] (wall time).
    """

    def __init__(self, node: Any, subscriptions: Sequence[Any], executor: Any | None = None,
                 housekeeping_period_s: float = 0.01) -> None:
        self._node = node
        self._subs = list(subscriptions)
        self._executor = executor
        self._period = float(housekeeping_period_s)
        self._next_housekeeping = 0.0
        self._wait_set = _rclpy.WaitSet(len(self._subs), 0, 0, 0, 0, 0, node.context.handle)
        self.messages = 0  #: messages handled by the hot loop since construction

    def spin_once(self, timeout_s: float) -> int:
        """Wait up to ``timeout_s`` for hot messages, handle all ready ones; returns their number.

        Housekeeping runs first when it is due, so a quiet hot path still serves services.
        """
        now = time.monotonic()
        if self._executor is not None and now >= self._next_housekeeping:
            self._next_housekeeping = now + self._period
            self._executor.spin_once(timeout_sec=0.0)
        ws = self._wait_set
        ws.clear_entities()
        for sub in self._subs:
            ws.add_subscription(sub.handle)
        ws.wait(int(max(timeout_s, 0.0) * 1e9))
        ready = ws.get_ready_entities("subscription")
        handled = 0
        for sub in self._subs:
            if sub.handle.pointer in ready:
                handled += self._drain(sub)
        self.messages += handled
        return handled

    def spin_until(self, done: Callable[[], bool], timeout_s: float, step_s: float = 0.005) -> bool:
        """Spin until ``done()`` is true or ``timeout_s`` passes; returns ``done()``."""
        deadline = time.monotonic() + timeout_s
        while not done():
            remaining = deadline - time.monotonic()
            if remaining <= 0.0:
                return done()
            self.spin_once(min(step_s, remaining))
        return True

    @staticmethod
    def _drain(sub: Any) -> int:
        n = 0
        handle = sub.handle
        while True:
            taken = handle.take_message(sub.msg_type, sub.raw)
            if taken is None:
                return n
            sub.callback(taken[0])
            n += 1
