"""Replay of a bag: republish every recorded message, paced by its recorded log time.

Semantics follow ``ros2 bag play``:

* one publisher per played topic, offering the recorded QoS when the recorded publishers agreed
  on it (:func:`.qos.adapt_offer_to_recorded_offers`), history keep_last ``queue_depth``;
* message ``k`` is published at wall time ``t0 + (log_time_k - log_time_0) / rate`` (the
  serialized bytes as recorded, no deserialization);
* with ``clock_hz > 0``, ``/clock`` (``rosgraph_msgs/Clock``) carries the bag time
  ``log_time_0 + (now - t0) * rate`` at that frequency, so nodes with ``use_sim_time`` follow the
  replay;
* ``loop`` starts over at the end; a stop request (SIGINT/SIGTERM in ``coop-bag play``) ends the
  replay within 50 ms.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

from coop_estimator.errors import ConfigurationError

from ..msgtools import import_type
from .qos import adapt_offer_to_recorded_offers, apply_override, to_rclpy
from .reader import BagReader

SLEEP_SLICE_S = 0.05
"""Longest uninterrupted sleep; bounds the reaction time to a stop request [s]."""


@dataclass(frozen=True)
class PlayOptions:
    """Options of :func:`play_bag`.

    Attributes:
        rate: replay speed factor (> 0; 2 plays twice as fast).
        topics: topics to play (empty: all).
        loop: start over at the end until stopped.
        clock_hz: publish ``/clock`` at this frequency [Hz] (0: do not).
        start_offset_s: skip the first seconds of the bag [s].
        delay_s: wait this long after creating the publishers [s] (discovery).
        wait_for_subscribers_s: wait up to this long until every publisher has a subscriber [s].
        queue_depth: history depth of the publishers [messages].
    """

    rate: float = 1.0
    topics: tuple[str, ...] = ()
    loop: bool = False
    clock_hz: float = 0.0
    start_offset_s: float = 0.0
    delay_s: float = 0.0
    wait_for_subscribers_s: float = 0.0
    queue_depth: int = 1000
    qos_overrides: dict[str, dict[str, Any]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        checks = (("rate", self.rate, 1e-3, 1e3), ("clock_hz", self.clock_hz, 0.0, 1e4),
                  ("start_offset_s", self.start_offset_s, 0.0, 1e9), ("delay_s", self.delay_s, 0.0, 3600.0),
                  ("wait_for_subscribers_s", self.wait_for_subscribers_s, 0.0, 3600.0))
        for name, value, low, high in checks:
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not low <= value <= high:
                raise ConfigurationError(name, value, f"a number in [{low:g}, {high:g}]")
        if isinstance(self.queue_depth, bool) or not isinstance(self.queue_depth, int) or self.queue_depth < 1:
            raise ConfigurationError("queue_depth", self.queue_depth, "an int >= 1")
        object.__setattr__(self, "topics", tuple(self.topics))


@dataclass(frozen=True)
class PlayResult:
    """Messages published per topic, ``/clock`` messages, and whether a stop request ended it."""

    published: dict[str, int]
    clock_messages: int
    stopped: bool

    @property
    def total(self) -> int:
        return sum(self.published.values())


class Player:
    """Plays one bag on an rclpy node; :meth:`run` returns when done or stopped."""

    def __init__(self, node: Any, reader: BagReader, options: PlayOptions) -> None:
        from rclpy.qos import QoSProfile, ReliabilityPolicy

        self._node = node
        self._reader = reader
        self._opt = options
        topics = list(options.topics) or sorted(reader.topics)
        reader.check_topics(topics)
        self._topics = topics
        self._publishers: dict[str, Any] = {}
        for name in topics:
            meta = reader.topics[name]
            try:
                cls = import_type(meta.type)
            except (ImportError, ValueError) as exc:
                raise ConfigurationError("topics", name, f"a topic whose type {meta.type} is installed ({exc})") from None
            offer = adapt_offer_to_recorded_offers(meta.offered_qos_profiles, options.queue_depth)
            if name in options.qos_overrides:
                offer = apply_override(offer, options.qos_overrides[name], name)
            self._publishers[name] = node.create_publisher(cls, name, to_rclpy(offer))
        self._clock = None
        if options.clock_hz > 0:
            from rosgraph_msgs.msg import Clock

            self._clock_cls = Clock
            self._clock = node.create_publisher(Clock, "/clock", QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE))
        self._clock_count = 0

    @property
    def publishers(self) -> dict[str, Any]:
        return dict(self._publishers)

    def _sleep(self, seconds: float, should_stop: Callable[[], bool]) -> bool:
        end = time.monotonic() + seconds
        while not should_stop():
            left = end - time.monotonic()
            if left <= 0:
                return True
            time.sleep(min(left, SLEEP_SLICE_S))
        return False

    def _wait_for_subscribers(self, should_stop: Callable[[], bool]) -> None:
        deadline = time.monotonic() + self._opt.wait_for_subscribers_s
        pubs = list(self._publishers.values())
        while time.monotonic() < deadline and not should_stop():
            if all(p.get_subscription_count() > 0 for p in pubs):
                return
            time.sleep(0.02)

    def run(self, should_stop: Callable[[], bool] = lambda: False) -> PlayResult:
        published = {t: 0 for t in self._topics}
        if self._opt.wait_for_subscribers_s > 0:
            self._wait_for_subscribers(should_stop)
        if self._opt.delay_s > 0 and not self._sleep(self._opt.delay_s, should_stop):
            return PlayResult(published, self._clock_count, True)
        first = self._reader.metadata.starting_time_ns
        start_ns = first + int(self._opt.start_offset_s * 1e9) if self._reader.message_count() else None
        while True:
            stopped = self._play_once(start_ns, published, should_stop)
            if stopped:
                return PlayResult(published, self._clock_count, True)
            if not self._opt.loop:
                return PlayResult(published, self._clock_count, False)

    def _play_once(self, start_ns: int | None, published: dict[str, int], should_stop: Callable[[], bool]) -> bool:
        rate = self._opt.rate
        clock_period = 1.0 / self._opt.clock_hz if self._clock is not None else None
        t0 = time.monotonic()
        bag0: int | None = None
        next_clock = t0
        for raw in self._reader.raw_messages(self._topics, start_ns=start_ns):
            if bag0 is None:
                bag0 = raw.log_time_ns
            target = t0 + (raw.log_time_ns - bag0) / 1e9 / rate
            while True:
                if should_stop():
                    return True
                now = time.monotonic()
                if clock_period is not None and now >= next_clock:
                    self._publish_clock(bag0 + int((now - t0) * rate * 1e9))
                    next_clock = now + clock_period
                if now >= target:
                    break
                wake = target if clock_period is None else min(target, next_clock)
                time.sleep(min(max(wake - now, 0.0), SLEEP_SLICE_S))
            self._publishers[raw.topic].publish(raw.data)
            published[raw.topic] += 1
        return should_stop()

    def _publish_clock(self, bag_time_ns: int) -> None:
        msg = self._clock_cls()
        msg.clock.sec = bag_time_ns // 1_000_000_000
        msg.clock.nanosec = bag_time_ns % 1_000_000_000
        self._clock.publish(msg)
        self._clock_count += 1


def play_bag(path: str, options: PlayOptions, should_stop: Callable[[], bool] = lambda: False,
             args: Sequence[str] | None = None) -> PlayResult:
    """Open the bag, create a node (``rclpy`` initialised here, without its signal handlers) and play."""
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    with BagReader(path) as reader:
        context = rclpy.Context()
        rclpy.init(args=list(args) if args else None, context=context,
                   signal_handler_options=SignalHandlerOptions.NO)
        node = None
        try:
            node = rclpy.create_node("bag_player", context=context, start_parameter_services=False)
            return Player(node, reader, options).run(should_stop)
        finally:
            if node is not None:
                node.destroy_node()
            rclpy.try_shutdown(context=context)
