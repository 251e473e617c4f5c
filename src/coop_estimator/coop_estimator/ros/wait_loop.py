"""One rcl wait set over a node's hot entities: the receive loop of the 1 kHz paths.

rclpy's ``SingleThreadedExecutor.spin_once`` rebuilds an rcl wait set over every entity of the
node (parameter services, timers, guard conditions, ...) on each call, dispatches through
generators and coroutines and handles at most one callback per call; on this project's 2-core
machines that is most of the per-message cost (measured: one ``rcl_wait`` ~90 us of CPU even with
a zero timeout, ``spin_once`` ~200 us). :class:`WaitLoop` keeps ONE wait set over the few
subscriptions (and services) of the control path, waits on it, and whenever it wakes takes
*every* message queued on *every* subscription (a take costs ~1.4 us), so messages that arrive
while it wakes up need no second wait. This is the mechanism of rclpy's public
``rclpy.wait_for_message`` (``_rclpy.WaitSet``, ``take_message``), kept to that same small API.

Everything else of the node (parameter services, slow subscriptions) can be served by an ordinary
executor between iterations, every ``housekeeping_period_s``. Both run in the caller's thread, so
a message is taken exactly once, by either of them, and callbacks never run concurrently.

Measured ping-pong round trip between two processes on the reference machine (one ArmState out,
one JointCommand back, Fast DDS shared memory): SingleThreadedExecutor 285 us median / 3,100 Hz,
EventsExecutor 216 us / 4,100 Hz, this loop 215 us / 4,200 Hz with a lower p99 (414 us vs 550 us)
and no idle spinning.
"""

from __future__ import annotations

import time
from typing import Any, Callable, Sequence

from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy


class WaitLoop:
    """Wait on a fixed set of subscriptions and services with one reusable wait set.

    Args:
        context: the rclpy context of the node owning the entities (``node.context``).
        subscriptions: rclpy subscriptions; their callbacks receive the (raw or typed) message.
        services: rclpy services; their callbacks receive (request, response) and return the response.
        executor: an executor with the node added, for everything else; ``None``: no housekeeping.
        housekeeping_period_s: [s] wall time between two ``executor.spin_once(0)`` calls.
    """

    def __init__(self, context: Any, subscriptions: Sequence[Any], services: Sequence[Any] = (),
                 executor: Any | None = None, housekeeping_period_s: float = 0.01) -> None:
        self._subs = list(subscriptions)
        self._services = list(services)
        self._executor = executor
        self._period = float(housekeeping_period_s)
        self._next_housekeeping = 0.0
        self._ws = _rclpy.WaitSet(len(self._subs), 0, 0, 0, len(self._services), 0, context.handle)
        self.messages = 0  #: messages and requests handled since construction

    def spin_once(self, timeout_s: float, wake: Sequence[Any] | None = None) -> int:
        """Wait up to ``timeout_s`` [s] for an input, then handle every queued one; returns their number.

        Args:
            timeout_s: [s] the longest wait.
            wake: the subscriptions whose messages end the wait (default: every one). The others
                are still drained after it: a robot node that only needs its teammates' banks
                when its next arm sample is there waits on the arm alone and takes the banks
                queued meanwhile in the same wake-up (one wake-up per cycle instead of two).

        Housekeeping runs first when it is due, so a quiet hot path still serves the node's services.
        """
        if self._executor is not None:
            now = time.monotonic()
            if now >= self._next_housekeeping:
                self._next_housekeeping = now + self._period
                self._executor.spin_once(timeout_sec=0.0)
        ws = self._ws
        ws.clear_entities()
        for sub in self._subs if wake is None else wake:
            ws.add_subscription(sub.handle)
        for srv in self._services:
            ws.add_service(srv.handle)
        ws.wait(max(0, int(timeout_s * 1e9)))
        handled = 0
        for sub in self._subs:  # ready or not: messages that came in meanwhile are taken too
            handled += self._drain(sub)
        if self._services:
            ready = ws.get_ready_entities("service")
            if ready:
                for srv in self._services:
                    if srv.handle.pointer in ready:
                        handled += self._serve(srv)
        self.messages += handled
        return handled

    def spin_until(self, done: Callable[[], bool], timeout_s: float, step_s: float = 0.005) -> bool:
        """Spin until ``done()`` is true or ``timeout_s`` [s] passes; returns ``done()``."""
        deadline = time.monotonic() + timeout_s
        while not done():
            remaining = deadline - time.monotonic()
            if remaining <= 0.0:
                return done()
            self.spin_once(min(step_s, remaining))
        return True

    def _drain(self, sub: Any) -> int:
        """Take and dispatch every message queued on ``sub`` (overridden to time the takes)."""
        callback: Callable[[Any], None] = sub.callback
        handle, msg_type, raw = sub.handle, sub.msg_type, sub.raw
        count = 0
        while True:
            with handle:
                taken = handle.take_message(msg_type, raw)
            if taken is None:
                return count
            callback(taken[0])
            count += 1

    @staticmethod
    def _serve(srv: Any) -> int:
        with srv.handle:
            request, header = srv.handle.service_take_request(srv.srv_type.Request)
        if header is None:
            return 0
        response = srv.callback(request, srv.srv_type.Response())
        srv.send_response(response, header)
        return 1
