"""``metadata.yaml`` of a rosbag2 bag directory, as rosbag2 Jazzy writes it (metadata version 9).

Layout (rosbag2_storage ``YAML::convert<BagMetadata>``, emitted by yaml-cpp in block style)::

    rosbag2_bagfile_information:
      version: 9
      storage_identifier: mcap
      duration:
        nanoseconds: <last log time - first log time>
      starting_time:
        nanoseconds_since_epoch: <first log time>
      message_count: <n>
      topics_with_message_count:
        - topic_metadata:
            name: /topic
            type: pkg/msg/Type
            serialization_format: cdr
            offered_qos_profiles:
              - history: unknown
                ...
            type_description_hash: RIHS01_...
          message_count: <n>
      compression_format: ""
      compression_mode: ""
      relative_file_paths:
        - <bag>_0.mcap
      files:
        - path: <bag>_0.mcap
          starting_time:
            nanoseconds_since_epoch: ...
          duration:
            nanoseconds: ...
          message_count: ...
      custom_data: ~
      ros_distro: jazzy

Chunk compression inside MCAP is a storage option and leaves ``compression_*`` empty (rosbag2
does the same). A bag without messages has ``starting_time`` = 2^63 - 1 (rosbag2's
``time_point::max()``) and duration 0.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import yaml

from coop_estimator.errors import ConfigurationError

from .qos import QosProfile, parse_profiles

METADATA_FILENAME = "metadata.yaml"
METADATA_VERSION = 9
NO_START = 2**63 - 1
"""``starting_time`` of a bag without messages."""


@dataclass(frozen=True)
class TopicMetadata:
    """One recorded topic: ``type`` is ``pkg/msg/Type``; ``type_description_hash`` ``RIHS01_...``."""

    name: str
    type: str
    serialization_format: str = "cdr"
    offered_qos_profiles: tuple[QosProfile, ...] = ()
    type_description_hash: str = ""

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.startswith("/"):
            raise ConfigurationError("topic.name", self.name, "an absolute topic name starting with '/'")
        object.__setattr__(self, "offered_qos_profiles", tuple(self.offered_qos_profiles))

    def to_dict(self) -> dict[str, Any]:
        return {"name": self.name, "type": self.type, "serialization_format": self.serialization_format,
                "offered_qos_profiles": [p.to_dict() for p in self.offered_qos_profiles],
                "type_description_hash": self.type_description_hash}


@dataclass(frozen=True)
class TopicInformation:
    topic_metadata: TopicMetadata
    message_count: int


@dataclass(frozen=True)
class FileInformation:
    """One storage file: ``path`` relative to the bag directory; times in ns."""

    path: str
    starting_time_ns: int
    duration_ns: int
    message_count: int


@dataclass(frozen=True)
class BagMetadata:
    """Contents of ``metadata.yaml``; times in ns since the Unix epoch, durations in ns."""

    duration_ns: int
    starting_time_ns: int
    message_count: int
    topics_with_message_count: tuple[TopicInformation, ...]
    relative_file_paths: tuple[str, ...]
    files: tuple[FileInformation, ...]
    version: int = METADATA_VERSION
    storage_identifier: str = "mcap"
    compression_format: str = ""
    compression_mode: str = ""
    custom_data: Mapping[str, str] | None = None
    ros_distro: str = "jazzy"
    extra: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for name in ("duration_ns", "starting_time_ns", "message_count"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                raise ConfigurationError(f"metadata.{name}", value, "a non-negative int")
        object.__setattr__(self, "topics_with_message_count", tuple(self.topics_with_message_count))
        object.__setattr__(self, "relative_file_paths", tuple(self.relative_file_paths))
        object.__setattr__(self, "files", tuple(self.files))

    @property
    def end_time_ns(self) -> int:
        """Log time of the last message (``starting_time + duration``)."""
        return self.starting_time_ns + self.duration_ns if self.message_count else NO_START

    @property
    def topics(self) -> dict[str, TopicInformation]:
        return {t.topic_metadata.name: t for t in self.topics_with_message_count}

    def to_dict(self) -> dict[str, Any]:
        """The mapping under ``rosbag2_bagfile_information``, keys in rosbag2's order."""
        return {
            "version": self.version,
            "storage_identifier": self.storage_identifier,
            "duration": {"nanoseconds": self.duration_ns},
            "starting_time": {"nanoseconds_since_epoch": self.starting_time_ns},
            "message_count": self.message_count,
            "topics_with_message_count": [
                {"topic_metadata": t.topic_metadata.to_dict(), "message_count": t.message_count}
                for t in self.topics_with_message_count],
            "compression_format": self.compression_format,
            "compression_mode": self.compression_mode,
            "relative_file_paths": list(self.relative_file_paths),
            "files": [{"path": f.path, "starting_time": {"nanoseconds_since_epoch": f.starting_time_ns},
                       "duration": {"nanoseconds": f.duration_ns}, "message_count": f.message_count}
                      for f in self.files],
            "custom_data": dict(self.custom_data) if self.custom_data else None,
            "ros_distro": self.ros_distro,
            **dict(self.extra),
        }

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "BagMetadata":
        """Parse the mapping under ``rosbag2_bagfile_information`` (versions 4..9).

        Raises:
            ConfigurationError: a missing or malformed field, named by its path.
        """
        def get(path: str, mapping: Mapping[str, Any] = d, default: Any = ConfigurationError) -> Any:
            node: Any = mapping
            for part in path.split("."):
                if not isinstance(node, Mapping) or part not in node:
                    if default is ConfigurationError:
                        raise ConfigurationError(f"metadata.{path}", None, "a value (field missing)")
                    return default
                node = node[part]
            return node

        topics = []
        for i, entry in enumerate(get("topics_with_message_count", default=[]) or []):
            tm = get("topic_metadata", entry)
            topics.append(TopicInformation(TopicMetadata(
                name=get("name", tm), type=get("type", tm),
                serialization_format=get("serialization_format", tm, "cdr"),
                offered_qos_profiles=parse_profiles(get("offered_qos_profiles", tm, ""),
                                                    field=f"metadata.topics_with_message_count[{i}]"),
                type_description_hash=get("type_description_hash", tm, "") or ""),
                int(get("message_count", entry))))
        files = tuple(FileInformation(get("path", f), int(get("starting_time.nanoseconds_since_epoch", f)),
                                      int(get("duration.nanoseconds", f)), int(get("message_count", f)))
                      for f in get("files", default=[]) or [])
        known = {"version", "storage_identifier", "duration", "starting_time", "message_count",
                 "topics_with_message_count", "compression_format", "compression_mode",
                 "relative_file_paths", "files", "custom_data", "ros_distro"}
        return cls(duration_ns=int(get("duration.nanoseconds")),
                   starting_time_ns=int(get("starting_time.nanoseconds_since_epoch")),
                   message_count=int(get("message_count")),
                   topics_with_message_count=tuple(topics),
                   relative_file_paths=tuple(get("relative_file_paths")),
                   files=files,
                   version=int(get("version")),
                   storage_identifier=str(get("storage_identifier")),
                   compression_format=str(get("compression_format", default="") or ""),
                   compression_mode=str(get("compression_mode", default="") or ""),
                   custom_data=get("custom_data", default=None),
                   ros_distro=str(get("ros_distro", default="") or ""),
                   extra={k: v for k, v in d.items() if k not in known})


# ------------------------------------------------------------------------ YAML emitter


def render_yaml(value: Any, indent: int = 0) -> str:
    """Block-style YAML as yaml-cpp emits it: 2-space indents, sequences indented under their key,
    ``~`` for null, ``""`` for the empty string, quoted strings only where YAML needs quotes."""
    return "\n".join(_lines(value, indent)) + "\n"


def _lines(value: Any, indent: int) -> list[str]:
    pad = " " * indent
    out: list[str] = []
    if isinstance(value, Mapping):
        for key, item in value.items():
            if _is_block(item):
                out.append(f"{pad}{key}:")
                out.extend(_lines(item, indent + 2))
            else:
                out.append(f"{pad}{key}: {_scalar(item)}")
    elif isinstance(value, (list, tuple)):
        for item in value:
            if _is_block(item):
                inner = _lines(item, indent + 2)
                out.append(f"{pad}- {inner[0].lstrip()}")
                out.extend(inner[1:])
            else:
                out.append(f"{pad}- {_scalar(item)}")
    else:
        out.append(pad + _scalar(value))
    return out


def _is_block(value: Any) -> bool:
    return isinstance(value, (Mapping, list, tuple)) and len(value) > 0


def _scalar(value: Any) -> str:
    if value is None:
        return "~"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return str(value)
    if isinstance(value, (list, tuple)):
        return "[]"
    if isinstance(value, Mapping):
        return "{}"
    text = str(value)
    if text == "":
        return '""'
    try:
        plain_ok = yaml.safe_load(text) == text and not text.startswith((" ", "-", "?", ":", "!", "&", "*",
                                                                          "#", "|", ">", "'", '"', "%", "@", "`"))
    except yaml.YAMLError:
        plain_ok = False
    if plain_ok and ": " not in text and " #" not in text and "\n" not in text and not text.endswith(" "):
        return text
    return json.dumps(text)


# ------------------------------------------------------------------------ files


def write_metadata(bag_dir: str | Path, metadata: BagMetadata) -> Path:
    """Write ``<bag_dir>/metadata.yaml`` atomically (temporary file, fsync, rename)."""
    path = Path(bag_dir) / METADATA_FILENAME
    tmp = path.with_name(METADATA_FILENAME + ".tmp")
    text = render_yaml({"rosbag2_bagfile_information": metadata.to_dict()})
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(text)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)
    return path


def read_metadata(bag_dir: str | Path) -> BagMetadata:
    """Parse ``<bag_dir>/metadata.yaml``.

    Raises:
        ConfigurationError: missing file, not YAML, or not a rosbag2 metadata document.
    """
    path = Path(bag_dir) / METADATA_FILENAME
    try:
        doc = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (OSError, yaml.YAMLError) as exc:
        raise ConfigurationError("bag", str(bag_dir), f"a bag directory with a readable {METADATA_FILENAME} "
                                 f"({exc})") from exc
    if not isinstance(doc, Mapping) or not isinstance(doc.get("rosbag2_bagfile_information"), Mapping):
        raise ConfigurationError("bag", str(path), "a YAML document with a 'rosbag2_bagfile_information' mapping")
    return BagMetadata.from_dict(doc["rosbag2_bagfile_information"])


def serialized_metadata(metadata: BagMetadata) -> str:
    """The ``serialized_metadata`` value of the MCAP ``rosbag2`` Metadata record (the same mapping,
    without the top-level key)."""
    return render_yaml(metadata.to_dict()).rstrip("\n")
