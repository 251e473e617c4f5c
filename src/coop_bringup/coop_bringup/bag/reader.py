"""Reading bags: raw records, deserialized messages, and numpy arrays of chosen fields.

``BagReader`` opens a bag directory (``metadata.yaml`` + MCAP files) or a single ``.mcap`` file,
reads through the MCAP index (the ``mcap`` package's reader, log-time order) and deserializes
with the installed rclpy message classes (``rclpy.serialization``, C speed). A type that is not
installed falls back to ``mcap_ros2``'s decoder driven by the bag's own schema (objects with the
same field names, not rclpy classes).

``arrays(topic, fields)`` / ``columns({topic: fields})`` are the paths the metrics use: the MCAP
message indexes locate the wanted messages (:mod:`.index_scan`; only chunks that hold the topic
are decompressed), each is deserialized once, fields are taken with ``operator.attrgetter``, and
known geometry / time types are flattened to numbers::

    builtin_interfaces/Time, Duration   -> int64 ns
    geometry_msgs/Vector3, Point        -> (3,) [x, y, z]
    geometry_msgs/Quaternion            -> (4,) [x, y, z, w]
    geometry_msgs/Pose                  -> (7,) [p; q (x, y, z, w)]
    geometry_msgs/Wrench                -> (6,) [f; mu]   (conventions.md)
    geometry_msgs/Twist, Accel          -> (6,) [linear; angular]
    numeric arrays / sequences          -> (k,) rows, stacked to (N, k) when every k is equal
"""

from __future__ import annotations

import operator
from array import array
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace
from typing import Any, Callable, Iterable, Iterator, Mapping, Sequence

import numpy as np

from coop_estimator.errors import ConfigurationError

from .mcap_records import MAGIC
from .metadata import (METADATA_FILENAME, NO_START, BagMetadata, FileInformation, TopicInformation,
                       TopicMetadata, read_metadata)
from .qos import parse_profiles
from .writer import ros_distro


@dataclass(frozen=True)
class RawMessage:
    """One stored message: CDR ``data``; times in ns since the epoch."""

    topic: str
    data: bytes
    log_time_ns: int
    publish_time_ns: int
    sequence: int


def resolve_bag(path: str | Path) -> tuple[Path, list[Path]]:
    """``(bag directory, storage files)`` of a bag directory or of one ``.mcap`` file.

    Raises:
        ConfigurationError: neither a bag directory nor an MCAP file.
    """
    p = Path(path)
    if p.is_file():
        return p.parent, [p]
    if p.is_dir():
        if (p / METADATA_FILENAME).is_file():
            meta = read_metadata(p)
            files = [p / f for f in meta.relative_file_paths]
            missing = [str(f) for f in files if not f.is_file()]
            if missing:
                raise ConfigurationError("bag", str(p), f"a bag whose storage files exist ({missing} missing)")
            return p, files
        files = sorted(p.glob("*.mcap"))
        if files:
            return p, files
    raise ConfigurationError("bag", str(path), "a bag directory (metadata.yaml and *.mcap) or an .mcap file")


class BagReader:
    """Read access to one bag. Use as a context manager or call :meth:`close`.

    Raises:
        ConfigurationError: not a bag, or an MCAP file without a readable summary (run
            ``coop-bag recover`` on bags whose recorder was killed).
    """

    def __init__(self, path: str | Path) -> None:
        from mcap.reader import make_reader

        self.path, self._paths = resolve_bag(path)
        self._files = [open(f, "rb") for f in self._paths]
        try:
            self._readers: list[Any] = []
            for f, p in zip(self._files, self._paths):
                if not _has_footer(f):
                    raise ConfigurationError("bag", str(p), "a complete MCAP file (no footer: the recorder "
                                             "did not close it; run 'coop-bag recover')")
                self._readers.append(make_reader(f))
            self._summaries = [r.get_summary() for r in self._readers]
            if any(s is None for s in self._summaries):
                raise ConfigurationError("bag", str(self.path), "MCAP files with a summary section")
            self._topics = self._collect_topics()
            from_dir = Path(path).is_dir() and (self.path / METADATA_FILENAME).is_file()
            self.metadata = read_metadata(self.path) if from_dir else self._derived_metadata()
        except BaseException:
            self.close()
            raise
        self._classes: dict[str, Callable[[bytes], Any]] = {}

    # ------------------------------------------------------------------ description

    def _collect_topics(self) -> dict[str, TopicInformation]:
        out: dict[str, TopicInformation] = {}
        for s in self._summaries:
            counts = s.statistics.channel_message_counts if s.statistics else {}
            for cid, ch in s.channels.items():
                schema = s.schemas.get(ch.schema_id)
                n = counts.get(cid, 0)
                if ch.topic in out:
                    prev = out[ch.topic]
                    out[ch.topic] = TopicInformation(prev.topic_metadata, prev.message_count + n)
                    continue
                meta = TopicMetadata(
                    name=ch.topic, type=schema.name if schema else "",
                    serialization_format=ch.message_encoding,
                    offered_qos_profiles=parse_profiles(ch.metadata.get("offered_qos_profiles", "")),
                    type_description_hash=ch.metadata.get("topic_type_hash", ""))
                out[ch.topic] = TopicInformation(meta, n)
        return out

    def _derived_metadata(self) -> BagMetadata:
        stats = [s.statistics for s in self._summaries]
        total = sum(st.message_count for st in stats if st)
        starts = [st.message_start_time for st in stats if st and st.message_count]
        ends = [st.message_end_time for st in stats if st and st.message_count]
        start = min(starts) if starts else NO_START
        files = tuple(FileInformation(p.name, st.message_start_time if st and st.message_count else NO_START,
                                      (st.message_end_time - st.message_start_time) if st and st.message_count else 0,
                                      st.message_count if st else 0) for p, st in zip(self._paths, stats))
        return BagMetadata(duration_ns=(max(ends) - start) if ends else 0, starting_time_ns=start,
                           message_count=total, topics_with_message_count=tuple(self._topics.values()),
                           relative_file_paths=tuple(p.name for p in self._paths), files=files,
                           ros_distro=ros_distro())

    @property
    def topics(self) -> dict[str, TopicMetadata]:
        """Recorded topics by name (from the MCAP channels)."""
        return {k: v.topic_metadata for k, v in self._topics.items()}

    def message_count(self, topic: str | None = None) -> int:
        """Messages of ``topic`` (all topics when ``None``)."""
        if topic is None:
            return sum(t.message_count for t in self._topics.values())
        self.check_topics([topic])
        return self._topics[topic].message_count

    def schema_text(self, topic: str) -> str:
        """The stored message definition (schema data) of ``topic``'s type."""
        self.check_topics([topic])
        for s in self._summaries:
            for ch in s.channels.values():
                if ch.topic == topic:
                    return s.schemas[ch.schema_id].data.decode("utf-8")
        raise ConfigurationError("topic", topic, "a topic with a schema")  # pragma: no cover

    def check_topics(self, topics: Iterable[str]) -> list[str]:
        """``topics`` as a list; ConfigurationError naming the ones the bag does not have."""
        topics = list(topics)
        unknown = [t for t in topics if t not in self._topics]
        if unknown:
            raise ConfigurationError("topics", unknown, f"topics of the bag: {sorted(self._topics)}")
        return topics

    # ------------------------------------------------------------------ iteration

    def raw_messages(self, topics: Sequence[str] | None = None, start_ns: int | None = None,
                     end_ns: int | None = None) -> Iterator[RawMessage]:
        """Stored messages in log-time order, optionally filtered by topic and ``[start, end)``."""
        wanted = None if topics is None else self.check_topics(topics)
        for reader in self._readers:
            for _schema, channel, message in reader.iter_messages(
                    topics=wanted, starting_at=start_ns, ending_before=end_ns, log_time_order=True):
                yield RawMessage(channel.topic, message.data, message.log_time, message.publish_time,
                                 message.sequence)

    def messages(self, topics: Sequence[str] | None = None, start_ns: int | None = None,
                 end_ns: int | None = None) -> Iterator[tuple[str, Any, int]]:
        """``(topic, deserialized message, log_time_ns)`` in log-time order."""
        for raw in self.raw_messages(topics, start_ns, end_ns):
            yield raw.topic, self.deserializer(raw.topic)(raw.data), raw.log_time_ns

    def deserializer(self, topic: str) -> Callable[[bytes], Any]:
        """``bytes -> message`` for ``topic``: the rclpy class when installed, else a decoder of
        the bag's schema (``mcap_ros2``)."""
        fn = self._classes.get(topic)
        if fn is None:
            fn = self._classes[topic] = self._make_deserializer(topic)
        return fn

    def _make_deserializer(self, topic: str) -> Callable[[bytes], Any]:
        self.check_topics([topic])
        type_name = self._topics[topic].topic_metadata.type
        try:
            from rclpy.serialization import deserialize_message

            from ..msgtools import import_type

            cls = import_type(type_name)
            return lambda data: deserialize_message(data, cls)
        except (ImportError, ValueError):
            from mcap.records import Schema
            from mcap_ros2.decoder import DecoderFactory

            text = self.schema_text(topic)
            schema = Schema(id=1, name=type_name, encoding="ros2msg", data=text.encode())
            decoder = DecoderFactory().decoder_for("cdr", schema)
            if decoder is None:
                raise ConfigurationError("topic", topic, f"a decodable type ({type_name} is not installed "
                                         "and its schema is not ros2msg)") from None
            return decoder

    # ------------------------------------------------------------------ arrays

    def arrays(self, topic: str, fields: Sequence[str], start_ns: int | None = None,
               end_ns: int | None = None) -> dict[str, np.ndarray]:
        """Columns of ``topic``: ``log_time`` and ``publish_time`` (int64 ns, (N,)) and one array per
        dotted field path (e.g. ``header.stamp``, ``wrenches``, ``object_pose``), converted as in
        the module docstring; other values give object arrays. Rows are in log-time order.

        Raises:
            ConfigurationError: unknown topic, or a field the message type does not have.
        """
        return self.columns({topic: fields}, start_ns, end_ns)[topic]

    def columns(self, request: Mapping[str, Sequence[str]], start_ns: int | None = None,
                end_ns: int | None = None) -> dict[str, dict[str, np.ndarray]]:
        """:meth:`arrays` of several topics in one pass over the file: ``{topic: {field: array}}``.

        Uses the MCAP message indexes (:mod:`.index_scan`) so only chunks holding a requested
        topic are decompressed and only its messages are deserialized; files without message
        indexes are read linearly.
        """
        topics = self.check_topics(request)
        getters = {t: [(f, _getter(f)) for f in request[t]] for t in topics}
        decoders = {t: self.deserializer(t) for t in topics}
        rows: dict[str, list[tuple[int, int, Any]]] = {t: [] for t in topics}
        for topic, log_time, pub_time, data in self._select(topics, start_ns, end_ns):
            rows[topic].append((log_time, pub_time, decoders[topic](data)))
        out: dict[str, dict[str, np.ndarray]] = {}
        for t in topics:
            msgs = rows[t]
            log = np.fromiter((r[0] for r in msgs), dtype=np.int64, count=len(msgs))
            order = np.argsort(log, kind="stable")
            if not (order == np.arange(len(order))).all():
                msgs = [msgs[i] for i in order]
                log = log[order]
            cols = {"log_time": log, "publish_time": np.fromiter((r[1] for r in msgs), dtype=np.int64, count=len(msgs))}
            for f, get in getters[t]:
                try:
                    values = [get(r[2]) for r in msgs]
                except AttributeError as exc:
                    raise ConfigurationError("field", f, f"a field path of {self.topics[t].type}: {exc}") from None
                cols[f] = _stack([_plain(v) for v in values])
            out[t] = cols
        return out

    def _select(self, topics: list[str], start_ns: int | None, end_ns: int | None
                ) -> Iterator[tuple[str, int, int, bytes]]:
        from .index_scan import has_message_indexes, iter_channel_messages

        for path, reader, summary in zip(self._paths, self._readers, self._summaries):
            ids = {cid: ch.topic for cid, ch in summary.channels.items() if ch.topic in topics}
            if not ids:
                continue
            if has_message_indexes(summary):
                for cid, log_time, pub_time, data in iter_channel_messages(path, summary, ids, start_ns, end_ns):
                    yield ids[cid], log_time, pub_time, data
            else:
                for _schema, channel, message in reader.iter_messages(
                        topics=list(set(ids.values())), starting_at=start_ns, ending_before=end_ns, log_time_order=True):
                    yield channel.topic, message.log_time, message.publish_time, message.data

    # ------------------------------------------------------------------ closing

    def close(self) -> None:
        for f in getattr(self, "_files", []):
            f.close()
        self._files = []

    def __enter__(self) -> "BagReader":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _has_footer(f: Any) -> bool:
    f.seek(0, 2)
    size = f.tell()
    if size < 8 + 29 + 8:
        return False
    f.seek(size - 8)
    ok = f.read(8) == MAGIC
    f.seek(0)
    return ok


def _getter(path: str) -> Callable[[Any], Any]:
    if not isinstance(path, str) or not path or any(not p.isidentifier() for p in path.split(".")):
        raise ConfigurationError("field", path, "a dotted field path such as 'header.stamp'")
    return operator.attrgetter(path)


def _plain(value: Any) -> Any:
    """Numbers for the known message types (module docstring), arrays for numeric sequences."""
    if hasattr(value, "get_fields_and_field_types"):  # rclpy message
        key: tuple[str, ...] | None = tuple(value.get_fields_and_field_types())
    elif isinstance(value, SimpleNamespace):  # mcap_ros2 fallback objects list their fields in __slots__
        names = getattr(type(value), "__slots__", ()) or tuple(vars(value))
        key = tuple(k for k in names if not k.startswith("_"))
    else:
        key = None
    if key is not None:
        flat = _FLATTENERS.get(key)
        return value if flat is None else flat(value)
    if isinstance(value, (np.ndarray, array)):
        return np.asarray(value)
    if isinstance(value, (list, tuple)) and all(isinstance(v, (bool, int, float)) for v in value):
        return np.asarray(value)
    return value


def _xyz(v: Any) -> list[float]:
    return [v.x, v.y, v.z]


_FLATTENERS: dict[tuple[str, ...], Callable[[Any], Any]] = {
    ("sec", "nanosec"): lambda t: int(t.sec) * 1_000_000_000 + int(t.nanosec),
    ("x", "y", "z"): lambda v: np.array(_xyz(v)),
    ("x", "y", "z", "w"): lambda q: np.array([q.x, q.y, q.z, q.w]),
    ("position", "orientation"): lambda p: np.array(_xyz(p.position) + [p.orientation.x, p.orientation.y,
                                                                        p.orientation.z, p.orientation.w]),
    ("force", "torque"): lambda w: np.array(_xyz(w.force) + _xyz(w.torque)),
    ("linear", "angular"): lambda t: np.array(_xyz(t.linear) + _xyz(t.angular)),
}


def _stack(values: list[Any]) -> np.ndarray:
    if not values:
        return np.zeros((0,))
    if all(isinstance(v, np.ndarray) for v in values):
        shapes = {v.shape for v in values}
        if len(shapes) == 1:
            return np.stack(values)
    if all(isinstance(v, (bool, np.bool_)) for v in values):
        return np.asarray(values, dtype=bool)
    if all(isinstance(v, (int, np.integer)) and not isinstance(v, bool) for v in values):
        for dtype in (np.int64, np.uint64):
            try:
                return np.asarray(values, dtype=dtype)
            except OverflowError:
                continue
        return np.asarray(values, dtype=object)
    if all(isinstance(v, (float, int, np.number)) and not isinstance(v, bool) for v in values):
        return np.asarray(values, dtype=np.float64)
    if all(isinstance(v, str) for v in values):
        return np.asarray(values, dtype=str)
    out = np.empty(len(values), dtype=object)
    for i, v in enumerate(values):
        out[i] = v
    return out
