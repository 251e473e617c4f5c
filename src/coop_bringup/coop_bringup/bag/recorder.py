"""``bag_recorder``: records ROS 2 topics into a rosbag2-layout MCAP bag, as its own OS process.

Run it like ``ros2 bag record`` through the ``ros2 run`` stand-in::

    ros2 run coop_bringup bag_recorder --ros-args -p output:=out/run1 \\
        -p topics:="['/robot_0/arm_state', '/ground_truth/state']"
    ros2 run coop_bringup bag_recorder --ros-args -p output:=out/run2 -p regex:='/robot_.*'

Design (rosbag2's recorder, made to keep up in Python on two cores):

* Topics are discovered by polling the graph every ``discovery_interval``; a selected topic is
  subscribed once it has a publisher, with the profile that matches every publisher's offer
  (:func:`.qos.adapt_request_to_offers`) and a deep history (``queue_depth``), then the optional
  per-topic override. The publishers' offered QoS and their announced type hash go into the bag.
* Subscriptions are ``raw=True`` (serialized CDR bytes, never deserialized) and are not spun by
  an rclpy executor: one loop waits on a wait set of all subscriptions and drains every ready one
  with ``take_message`` until it is empty (rclpy's own ``wait_for_message`` pattern). That avoids
  the executor's per-message task machinery, which is what limits rclpy subscriptions to a few
  thousand messages per second. After each take the loop sleeps until ``take_interval`` has passed,
  so one wake-up takes ~10 ms of every stream (a team at 1 kHz: ~120 messages instead of one wake-up
  each; measured: 970 -> 410 us of CPU per control cycle, which the nodes on the same cores get),
  and the messages still queued when it stops are taken before the bag is closed.
* ``log_time`` is the receive time stamped by the middleware (``received_timestamp`` of the
  message info, system clock); ``publish_time`` is chosen by ``publish_time``: ``header`` (the
  default) takes ``header.stamp`` read from the CDR bytes when the type starts with a
  ``std_msgs/Header`` and falls back to the publisher's ``source_timestamp``; ``source`` always
  takes ``source_timestamp`` (rosbag2 Jazzy's choice); ``receive`` copies ``log_time``. The MCAP
  ``sequence`` is the publisher's sequence number (low 32 bits).
* Chunks are written at ``chunk_size`` bytes or ``chunk_interval`` seconds, whichever comes first,
  so a SIGKILL loses at most the open chunk (``coop-bag recover`` restores the rest).
* SIGINT and SIGTERM stop the loop; the bag is closed (summary, ``metadata.yaml``) and the
  process exits 0. ``--help`` prints the parameters and exits 0 without starting ROS.
* The node's parameter services (``ros2 param``; every parameter is read-only: they shape the
  recording from its start) are served by the same wait set as the subscriptions, and
  ``/diagnostics`` reports the topics and messages recorded every ``diagnostics.period_s``,
  stamped with the newest recorded publish time (the bag's timeline).
"""

from __future__ import annotations

import re
import struct
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Sequence

from coop_estimator.errors import ConfigurationError
from coop_estimator.ros.node_cli import StopRequest, wants_help
from coop_estimator.ros.params import ParamSpec, declare_and_read, help_text
from coop_estimator.ros.wait_loop import WaitLoop

from .mcap_writer import DEFAULT_CHUNK_SIZE
from .qos import adapt_request_to_offers, apply_override, from_rclpy, load_overrides, to_rclpy
from .schema import header_stamp_offset, message_definition, type_description_hash
from .writer import BagWriter

NODE_NAME = "bag_recorder"
SUMMARY = ("Record ROS 2 topics into a rosbag2 bag directory (metadata.yaml + MCAP, Jazzy layout). "
           "Stops cleanly on SIGINT/SIGTERM (exit 0).")

PARAMS: tuple[ParamSpec, ...] = (
    ParamSpec("output", "string", "", "Bag directory to create (must not exist); empty: "
              "rosbag2_YYYY_MM_DD-HH_MM_SS in the working directory."),
    ParamSpec("topics", "string_array", [], "Topics to record (absolute names)."),
    ParamSpec("regex", "string", "", "Also record every topic whose full name matches this regular expression."),
    ParamSpec("exclude_regex", "string", "", "Do not record topics matching this regular expression "
              "(applies to regex and all_topics selection)."),
    ParamSpec("all_topics", "bool", False, "Record every topic (hidden ones only with include_hidden_topics)."),
    ParamSpec("include_hidden_topics", "bool", False, "Let regex / all_topics select hidden topics (a name part "
              "starting with '_')."),
    ParamSpec("qos_profile_overrides_path", "string", "", "YAML file of per-topic QoS policies that replace the "
              "adapted subscription profile's (rosbag2 format); empty: none."),
    ParamSpec("queue_depth", "int", 1000, "History depth of every subscription [messages].", low=1, high=1_000_000),
    ParamSpec("discovery_interval", "double", 0.2, "Period of the graph polling for new topics [s].",
              low=0.01, high=10.0),
    ParamSpec("take_interval", "double", 0.01, "Least wall time between two takes of the queued messages [s]: "
              "the recorder sleeps that long after each, so that one wake-up takes many messages (it needs no "
              "low latency; the receive time is stamped by the middleware on arrival). Must stay well below "
              "queue_depth / the fastest topic's rate (1 s at 1 kHz with the default depth); 0: take at every "
              "arrival.", low=0.0, high=0.1),
    ParamSpec("chunk_size", "int", DEFAULT_CHUNK_SIZE, "Uncompressed MCAP chunk size that triggers a write "
              "[bytes].", low=1024, high=536_870_912),
    ParamSpec("chunk_interval", "double", 1.0, "Age of an open chunk that triggers a write [s]: the most "
              "data a SIGKILL can lose.", low=0.01, high=3600.0),
    ParamSpec("compression", "string", "none", "MCAP chunk compression.", choices=("none", "zstd", "lz4")),
    ParamSpec("publish_time", "string", "header", "Source of the MCAP publish_time: header.stamp (fallback: "
              "the publisher's source timestamp), the source timestamp, or the receive time.",
              choices=("header", "source", "receive")),
    ParamSpec("fsync", "bool", False, "fsync the file after every chunk (survives power loss)."),
    ParamSpec("diagnostics.period_s", "double", 1.0, "Wall-time period of the recorder's /diagnostics status "
              "(topics, messages, rate) [s] (0: off).", low=0.0, high=3600.0),
)

MAX_BATCH = 2000
"""Messages taken from one subscription before the loop looks at the others [messages]."""
WAIT_TIMEOUT_NS = 50_000_000
"""Longest wait for data; bounds the reaction time to signals and the idle flush [ns]."""


@dataclass(frozen=True)
class RecorderConfig:
    """Validated recorder settings (the parameters of :data:`PARAMS`)."""

    output: Path
    topics: tuple[str, ...] = ()
    regex: str = ""
    exclude_regex: str = ""
    all_topics: bool = False
    include_hidden_topics: bool = False
    qos_overrides: dict[str, dict[str, Any]] = field(default_factory=dict)
    queue_depth: int = 1000
    discovery_interval: float = 0.2
    take_interval: float = 0.01
    chunk_size: int = DEFAULT_CHUNK_SIZE
    chunk_interval: float = 1.0
    compression: str = ""
    publish_time: str = "header"
    fsync: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(self, "topics", tuple(t if t.startswith("/") else f"/{t}" for t in self.topics))
        if not (self.topics or self.regex or self.all_topics):
            raise ConfigurationError("topics", list(self.topics), "at least one topic, a regex, or all_topics:=true")
        for name in ("regex", "exclude_regex"):
            try:
                re.compile(getattr(self, name))
            except re.error as exc:
                raise ConfigurationError(name, getattr(self, name), f"a valid regular expression ({exc})") from None
        if self.publish_time not in ("header", "source", "receive"):
            raise ConfigurationError("publish_time", self.publish_time, "one of header, source, receive")

    @classmethod
    def from_params(cls, p: dict[str, Any]) -> "RecorderConfig":
        output = p["output"] or time.strftime("rosbag2_%Y_%m_%d-%H_%M_%S")
        overrides = load_overrides(p["qos_profile_overrides_path"]) if p["qos_profile_overrides_path"] else {}
        return cls(output=Path(output), topics=tuple(p["topics"]), regex=p["regex"],
                   exclude_regex=p["exclude_regex"], all_topics=p["all_topics"],
                   include_hidden_topics=p["include_hidden_topics"], qos_overrides=overrides,
                   queue_depth=p["queue_depth"], discovery_interval=p["discovery_interval"],
                   take_interval=p["take_interval"],
                   chunk_size=p["chunk_size"], chunk_interval=p["chunk_interval"],
                   compression="" if p["compression"] == "none" else p["compression"],
                   publish_time=p["publish_time"], fsync=p["fsync"])

    def selects(self, topic: str, hidden: bool) -> bool:
        """Whether ``topic`` is to be recorded (explicit list first, then all / regex, minus exclude)."""
        if topic in self.topics:
            return True
        if hidden and not self.include_hidden_topics:
            return False
        if not (self.all_topics or (self.regex and re.fullmatch(self.regex, topic))):
            return False
        return not (self.exclude_regex and re.fullmatch(self.exclude_regex, topic))


@dataclass
class _Entry:
    """One recorded topic: its subscription and write path."""

    name: str
    subscription: Any
    msg_type: type
    channel_id: int
    stamp_offset: int | None
    count: int = 0


@dataclass(frozen=True)
class RecorderResult:
    """What a recording holds when it is closed; ``cpu_s`` is the process CPU time [s]."""

    path: Path
    message_count: int
    per_topic: dict[str, int]
    duration_s: float
    cpu_s: float

    def summary(self) -> str:
        rate = self.message_count / self.duration_s if self.duration_s > 0 else 0.0
        lines = [f"recorded {self.message_count} messages on {len(self.per_topic)} topics into {self.path} "
                 f"in {self.duration_s:.1f} s ({rate:.0f} msg/s, process CPU {self.cpu_s:.1f} s)"]
        lines += [f"  {t}: {n}" for t, n in sorted(self.per_topic.items())]
        return "\n".join(lines)


class Recorder:
    """The recorder of one rclpy node (see the module docstring); :meth:`run` then :meth:`close`."""

    def __init__(self, node: Any, config: RecorderConfig) -> None:
        self._node = node
        self._cfg = config
        self._bag = BagWriter(config.output, chunk_size=config.chunk_size, chunk_interval_s=config.chunk_interval,
                              compression=config.compression, fsync=config.fsync)
        self._mcap_write = self._bag.write_channel
        self._entries: dict[str, _Entry] = {}
        self._rejected: set[str] = set()
        self._changed = True
        self._start = time.monotonic()
        self._cpu0 = time.process_time()
        self._closed: RecorderResult | None = None
        self._services = list(node.services)  # the parameter services, served by the recording loop
        self._newest_ns = 0  # newest publish time written [ns]: the diagnostics' stamp
        self.diagnostics: Any = None  # a DiagnosticsPublisher, set by main()
        from coop_estimator.ros.diagnostics import RateWindow

        self._rate = RateWindow()

    @property
    def entries(self) -> dict[str, _Entry]:
        return dict(self._entries)

    # ------------------------------------------------------------------ discovery

    def discover(self) -> None:
        """Subscribe to every newly seen, selected topic that has a publisher."""
        from rclpy.topic_or_service_is_hidden import topic_or_service_is_hidden

        from ..msgtools import import_type

        log = self._node.get_logger()
        for name, types in self._node.get_topic_names_and_types():
            if name in self._entries or name in self._rejected:
                continue
            if not self._cfg.selects(name, topic_or_service_is_hidden(name)):
                continue
            if len(types) != 1:
                log.warning(f"not recording {name}: it has several types {types}")
                self._rejected.add(name)
                continue
            publishers = self._node.get_publishers_info_by_topic(name)
            if not publishers:
                continue  # only subscribers so far: the offered QoS is unknown; retry later
            type_name = types[0]
            try:
                msg_type = import_type(type_name)
                definition = message_definition(type_name)
            except (ImportError, ValueError) as exc:
                log.error(f"not recording {name}: type {type_name} is not usable here ({exc})")
                self._rejected.add(name)
                continue
            offers = [from_rclpy(p.qos_profile) for p in publishers]
            hashes = [str(p.topic_type_hash) for p in publishers if str(p.topic_type_hash).startswith("RIHS")]
            type_hash = hashes[0] if hashes else _installed_hash(type_name)
            request = adapt_request_to_offers(offers, self._cfg.queue_depth)
            if name in self._cfg.qos_overrides:
                request = apply_override(request, self._cfg.qos_overrides[name], name)
            sub = self._node.create_subscription(msg_type, name, _never_called, to_rclpy(request), raw=True)
            topic = self._bag.add_topic(name, type_name, offers, type_hash, definition)
            self._entries[name] = _Entry(name, sub, msg_type, topic.channel_id, header_stamp_offset(definition))
            self._changed = True
            log.info(f"Subscribed to topic '{name}' ({type_name}, {request.reliability}, {request.durability})")

    # ------------------------------------------------------------------ loop

    def run(self, should_stop: Callable[[], bool]) -> None:
        """Record until ``should_stop()`` is true (checked at least every 50 ms)."""
        from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy

        context = self._node.context
        wait_set = None
        entries: list[_Entry] = []
        next_discovery = 0.0
        while not should_stop():
            took = False
            now = time.monotonic()
            if now >= next_discovery:
                self.discover()
                next_discovery = now + self._cfg.discovery_interval
            if self._changed:
                entries = list(self._entries.values())
                services = self._services
                wait_set = (_rclpy.WaitSet(len(entries), 0, 0, 0, len(services), 0, context.handle)
                            if entries or services else None)
                self._changed = False
            if wait_set is None:
                time.sleep(min(0.05, self._cfg.discovery_interval))
            else:
                wait_set.clear_entities()
                for e in entries:
                    wait_set.add_subscription(e.subscription.handle)
                for srv in services:
                    wait_set.add_service(srv.handle)
                wait_set.wait(WAIT_TIMEOUT_NS)
                woke = time.monotonic()
                ready = wait_set.get_ready_entities("subscription")
                took = bool(ready)
                if ready:
                    for e in entries:
                        if e.subscription.handle.pointer in ready:
                            self._drain(e)
                if services:
                    ready = wait_set.get_ready_entities("service")
                    for srv in services:
                        if srv.handle.pointer in ready:
                            WaitLoop._serve(srv)
            self._bag.flush_if_due()
            if self.diagnostics is not None and self.diagnostics.due():
                self._publish_diagnostics()
            if took and self._cfg.take_interval > 0.0:
                rest = self._cfg.take_interval - (time.monotonic() - woke)
                if rest > 0.0:  # let the next messages queue up: one wake-up takes them all
                    time.sleep(rest)
        for e in entries:  # what came in since the last take (e.g. during the last sleep)
            while self._drain(e) == MAX_BATCH:
                pass

    def _publish_diagnostics(self) -> None:
        from coop_estimator.ros import diagnostics as diag

        total = sum(e.count for e in self._entries.values())
        rate = self._rate.rate(total)
        values = {"output": str(self._cfg.output), "topics": len(self._entries), "messages": total,
                  "message_rate_hz (wall)": round(rate, 1), "newest_publish_time_ns": self._newest_ns,
                  **{f"count.{e.name}": e.count for e in self._entries.values()}}
        self.diagnostics.publish(self._newest_ns, [diag.status(
            f"{self._node.get_name()}: recording", "bag_recorder", diag.OK,
            f"{total} messages on {len(self._entries)} topics", values)])

    def _drain(self, e: _Entry) -> int:
        """Write the messages queued on ``e`` (at most :data:`MAX_BATCH`); returns their number."""
        take = e.subscription.handle.take_message
        cls = e.msg_type
        write = self._mcap_write
        cid = e.channel_id
        mode = self._cfg.publish_time
        offset = e.stamp_offset if mode == "header" else None
        n = 0
        while n < MAX_BATCH:
            got = take(cls, True)
            if got is None:
                break
            data, info = got
            log = info["received_timestamp"] or time.time_ns()
            if mode == "receive":
                pub = log
            else:
                pub = info["source_timestamp"] or log
                if offset is not None:
                    pub = _header_stamp(data, offset, pub)
            seq = info["publication_sequence_number"]
            write(cid, data, log, pub, (seq if seq is not None else e.count + n) & 0xFFFFFFFF)
            n += 1
        e.count += n
        if n and offset is not None and pub > self._newest_ns:  # the last message's header stamp
            self._newest_ns = pub
        return n

    # ------------------------------------------------------------------ closing

    def abort(self) -> None:
        """Close the file as it is after a failure (``coop-bag recover`` completes it)."""
        self._bag.abort()

    def close(self) -> RecorderResult:
        """Close the bag (summary and metadata.yaml). Idempotent."""
        if self._closed is None:
            meta = self._bag.close()
            self._closed = RecorderResult(self._cfg.output, meta.message_count,
                                          {e.name: e.count for e in self._entries.values()},
                                          time.monotonic() - self._start, time.process_time() - self._cpu0)
        return self._closed


def _never_called(_msg: Any) -> None:  # pragma: no cover - no executor spins the recorder's node
    pass


def _installed_hash(type_name: str) -> str:
    try:
        return type_description_hash(type_name)
    except ConfigurationError:
        return ""


_STAMP_LE = struct.Struct("<iI")
_STAMP_BE = struct.Struct(">iI")


def _header_stamp(data: bytes, offset: int, fallback: int) -> int:
    """``header.stamp`` [ns] from plain-CDR bytes (encapsulation 0x0000 big / 0x0001 little endian)."""
    if len(data) < offset + 8 or data[0] != 0 or data[1] > 1:
        return fallback
    sec, nanosec = (_STAMP_LE if data[1] else _STAMP_BE).unpack_from(data, offset)
    if sec < 0:
        return fallback
    return sec * 1_000_000_000 + nanosec


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``bag_recorder``; returns the exit code (0 after a clean stop)."""
    argv = list(sys.argv if argv is None else argv)
    if wants_help(argv):
        sys.stdout.write(help_text(f"coop_bringup {NODE_NAME}", SUMMARY, PARAMS))
        return 0
    import rclpy
    from rclpy.signals import SignalHandlerOptions
    from rclpy.utilities import remove_ros_args

    extra = remove_ros_args(argv)[1:]
    if extra:
        print(f"{NODE_NAME}: unexpected arguments {extra}; parameters go after --ros-args (see --help)",
              file=sys.stderr)
        return 2
    stop = StopRequest()
    rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    node = None
    try:
        node = rclpy.create_node(NODE_NAME)
        try:
            values = declare_and_read(node, PARAMS)
            config = RecorderConfig.from_params(values)
            recorder = Recorder(node, config)
        except ConfigurationError as exc:
            print(f"{NODE_NAME}: {exc}", file=sys.stderr)
            return 2
        from coop_estimator.ros.diagnostics import DiagnosticsPublisher

        recorder.diagnostics = DiagnosticsPublisher(node, values["diagnostics.period_s"])
        node.get_logger().info(f"Recording into {config.output}")
        try:
            recorder.run(stop)
        except BaseException:
            recorder.abort()
            raise
        print(recorder.close().summary(), file=sys.stderr, flush=True)
        return 0
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    sys.exit(main())
