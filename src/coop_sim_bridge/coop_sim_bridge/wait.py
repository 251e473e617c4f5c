"""A lean wait on the bridge's inputs (command subscriptions, reset service) for the stepping loop.

Measured on this project's 2-core machine (Fast DDS): one ``rcl_wait`` costs ~90 us of CPU even
with a zero timeout; rclpy's ``SingleThreadedExecutor.spin_once`` ~200 us (it also rebuilds its
wait set and runs its task machinery) and handles at most one callback per call;
``EventsExecutor.spin_once`` ~90 us. The bridge needs up to N commands per 1 ms step, so it waits
with one rcl wait set over exactly its own entities and, whenever it wakes, takes *every* message
queued on *every* command subscription (a take costs ~1.4 us), so commands that arrive while it
wakes up need no second wait. This is the mechanism of rclpy's public ``rclpy.wait_for_message``
(``_rclpy.WaitSet``, ``take_message``), kept to that same small API.
"""

from __future__ import annotations

from typing import Any, Callable, Sequence

from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy


class InputWaiter:
    """Wait for messages on ``subscriptions`` and requests on ``services``; dispatch them in order.

    Args:
        context: the node's rclpy context.
        subscriptions: rclpy subscriptions; their callbacks receive the message.
        services: rclpy services; their callbacks receive (request, response) and return the response.
    """

    def __init__(self, context: Any, subscriptions: Sequence[Any], services: Sequence[Any]) -> None:
        self._subs = list(subscriptions)
        self._services = list(services)
        self._ws = _rclpy.WaitSet(len(self._subs), 0, 0, 0, len(self._services), 0, context.handle)

    def wait(self, timeout_s: float) -> int:
        """Block until an input is ready or ``timeout_s`` [s] passed; handle all ready inputs.

        Returns:
            The number of messages and requests handled.
        """
        ws = self._ws
        ws.clear_entities()
        for sub in self._subs:
            ws.add_subscription(sub.handle)
        for srv in self._services:
            ws.add_service(srv.handle)
        ws.wait(max(0, int(timeout_s * 1e9)))
        handled = 0
        for sub in self._subs:  # ready or not: messages that came in meanwhile are taken too
            handled += self._drain(sub)
        ready = ws.get_ready_entities("service")
        if ready:
            for srv in self._services:
                if srv.handle.pointer in ready:
                    handled += self._serve(srv)
        return handled

    @staticmethod
    def _drain(sub: Any) -> int:
        callback: Callable[[Any], None] = sub.callback
        count = 0
        while True:
            with sub.handle:
                taken = sub.handle.take_message(sub.msg_type, sub.raw)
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
