"""QoS profiles as rosbag2 (Jazzy, metadata version 9) stores them, and rosbag2's QoS adaptation.

A profile is stored as a mapping (rosbag2 ``YAML::convert<Rosbag2QoS>``)::

    history: keep_last            # keep_last | keep_all | system_default | unknown
    depth: 10
    reliability: reliable         # reliable | best_effort | system_default | best_available | unknown
    durability: volatile          # volatile | transient_local | system_default | best_available | unknown
    deadline: {sec: 9223372036, nsec: 854775807}     # RMW_DURATION_INFINITE
    lifespan: {sec: ..., nsec: ...}
    liveliness: automatic         # automatic | manual_by_topic | system_default | best_available | unknown
    liveliness_lease_duration: {sec: ..., nsec: ...}
    avoid_ros_namespace_conventions: false

``metadata.yaml`` holds the list of a topic's offered profiles as a YAML sequence; the MCAP
channel metadata ``offered_qos_profiles`` holds the same list dumped to a YAML string
(:func:`dump_profiles`, yaml-cpp block style). Version-8 files used the rmw enum integers; the
parser accepts both, and the Foxy-era "infinite" durations, like rosbag2.

Adaptation (rosbag2 ``Rosbag2QoS::adapt_request_to_offers`` / ``adapt_offer_to_recorded_offers``):
the recorder requests *reliable* only if every publisher offers it and *transient_local* only if
every publisher offers it (a stricter request would not match the others); the player offers the
recorded profile when all recorded publishers agree on the policies that affect compatibility,
else the default profile.

The rclpy conversions import rclpy lazily; the rest of this module is plain Python.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any, Iterable, Mapping, Sequence

import yaml

from coop_estimator.errors import ConfigurationError

INFINITE_NS = 2**63 - 1
"""RMW_DURATION_INFINITE [ns] = {sec: 9223372036, nsec: 854775807}."""

HISTORY = ("keep_last", "keep_all", "system_default", "unknown")
RELIABILITY = ("reliable", "best_effort", "system_default", "best_available", "unknown")
DURABILITY = ("volatile", "transient_local", "system_default", "best_available", "unknown")
LIVELINESS = ("automatic", "manual_by_topic", "system_default", "best_available", "unknown")

# rmw enum values (rmw/types.h), used by metadata version <= 8 and by rclpy's policy enums.
_HISTORY_INT = {0: "system_default", 1: "keep_last", 2: "keep_all", 3: "unknown"}
_RELIABILITY_INT = {0: "system_default", 1: "reliable", 2: "best_effort", 3: "unknown", 4: "best_available"}
_DURABILITY_INT = {0: "system_default", 1: "transient_local", 2: "volatile", 3: "unknown", 4: "best_available"}
_LIVELINESS_INT = {0: "system_default", 1: "automatic", 3: "manual_by_topic", 4: "unknown", 5: "best_available"}
_FOXY_INFINITE = {(2147483647, 4294967295), (2147483647, 2147483647), (9223372036, 854775807)}


@dataclass(frozen=True)
class QosProfile:
    """One rmw QoS profile; durations in ns (:data:`INFINITE_NS` for infinite)."""

    history: str = "keep_last"
    depth: int = 10
    reliability: str = "reliable"
    durability: str = "volatile"
    deadline_ns: int = INFINITE_NS
    lifespan_ns: int = INFINITE_NS
    liveliness: str = "automatic"
    liveliness_lease_duration_ns: int = INFINITE_NS
    avoid_ros_namespace_conventions: bool = False

    def __post_init__(self) -> None:
        for name, choices in (("history", HISTORY), ("reliability", RELIABILITY),
                              ("durability", DURABILITY), ("liveliness", LIVELINESS)):
            if getattr(self, name) not in choices:
                raise ConfigurationError(f"qos.{name}", getattr(self, name), f"one of {', '.join(choices)}")
        if isinstance(self.depth, bool) or not isinstance(self.depth, int) or not 0 <= self.depth < 2**31:
            raise ConfigurationError("qos.depth", self.depth, "an int in [0, 2147483647]")
        for name in ("deadline_ns", "lifespan_ns", "liveliness_lease_duration_ns"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= INFINITE_NS:
                raise ConfigurationError(f"qos.{name}", value, f"an int in [0, {INFINITE_NS}] ns")
        if not isinstance(self.avoid_ros_namespace_conventions, bool):
            raise ConfigurationError("qos.avoid_ros_namespace_conventions",
                                     self.avoid_ros_namespace_conventions, "a bool")

    def to_dict(self) -> dict[str, Any]:
        """The rosbag2 v9 mapping, keys in rosbag2's order."""
        return {
            "history": self.history,
            "depth": self.depth,
            "reliability": self.reliability,
            "durability": self.durability,
            "deadline": _time_dict(self.deadline_ns),
            "lifespan": _time_dict(self.lifespan_ns),
            "liveliness": self.liveliness,
            "liveliness_lease_duration": _time_dict(self.liveliness_lease_duration_ns),
            "avoid_ros_namespace_conventions": self.avoid_ros_namespace_conventions,
        }

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], *, field: str = "qos", partial: bool = False,
                  base: "QosProfile | None" = None) -> "QosProfile":
        """Parse a rosbag2 mapping (v9 strings or v8 integers).

        Args:
            partial: missing keys keep ``base``'s values (QoS override files); else all keys
                of :meth:`to_dict` are required.
        Raises:
            ConfigurationError: an unknown key, a missing key, or a bad value (named by ``field``).
        """
        if not isinstance(d, Mapping):
            raise ConfigurationError(field, d, "a mapping of QoS policies")
        keys = tuple(cls().to_dict())
        unknown = sorted(set(d) - set(keys))
        if unknown:
            raise ConfigurationError(f"{field}.{unknown[0]}", d[unknown[0]], f"a key among {', '.join(keys)}")
        missing = [k for k in keys if k not in d]
        if missing and not partial:
            raise ConfigurationError(f"{field}.{missing[0]}", None, "a value (every QoS key is required)")
        out = base if base is not None else cls()
        kw: dict[str, Any] = {}
        for key, ints in (("history", _HISTORY_INT), ("reliability", _RELIABILITY_INT),
                          ("durability", _DURABILITY_INT), ("liveliness", _LIVELINESS_INT)):
            if key in d:
                kw[key] = _policy(d[key], ints, f"{field}.{key}")
        if "depth" in d:
            kw["depth"] = d["depth"]
        for key in ("deadline", "lifespan", "liveliness_lease_duration"):
            if key in d:
                kw[f"{key}_ns"] = _time_ns(d[key], f"{field}.{key}")
        if "avoid_ros_namespace_conventions" in d:
            kw["avoid_ros_namespace_conventions"] = d["avoid_ros_namespace_conventions"]
        try:
            return replace(out, **kw)
        except ConfigurationError as exc:
            raise ConfigurationError(f"{field}.{exc.field.removeprefix('qos.')}", exc.value, exc.expected) from None

    def compatibility_key(self) -> tuple:
        """The policies that decide publisher/subscription matching (history and lifespan excluded)."""
        return (self.reliability, self.durability, self.deadline_ns, self.liveliness,
                self.liveliness_lease_duration_ns)


def _time_dict(ns: int) -> dict[str, int]:
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def _time_ns(d: Any, field: str) -> int:
    if not isinstance(d, Mapping) or set(d) != {"sec", "nsec"}:
        raise ConfigurationError(field, d, "a mapping {sec: int, nsec: int}")
    sec, nsec = d["sec"], d["nsec"]
    if any(isinstance(v, bool) or not isinstance(v, int) or v < 0 for v in (sec, nsec)):
        raise ConfigurationError(field, d, "non-negative integers sec and nsec")
    if (sec, nsec) in _FOXY_INFINITE:
        return INFINITE_NS
    return min(sec * 1_000_000_000 + nsec, INFINITE_NS)


def _policy(value: Any, ints: Mapping[int, str], field: str) -> str:
    if isinstance(value, bool):
        raise ConfigurationError(field, value, f"one of {', '.join(ints.values())}")
    if isinstance(value, int):
        if value not in ints:
            raise ConfigurationError(field, value, f"an rmw enum value among {sorted(ints)}")
        return ints[value]
    if isinstance(value, str) and value.lower() in ints.values():
        return value.lower()
    raise ConfigurationError(field, value, f"one of {', '.join(ints.values())}")


# ------------------------------------------------------------------------ YAML string form


def dump_profiles(profiles: Sequence[QosProfile]) -> str:
    """The ``offered_qos_profiles`` channel-metadata string (yaml-cpp ``Dump`` of the sequence)."""
    if not profiles:
        return "[]"
    lines: list[str] = []
    for p in profiles:
        lines.extend(_block(p.to_dict(), 2, first_prefix="- "))
    return "\n".join(lines)


def _block(d: Mapping[str, Any], indent: int, first_prefix: str = "") -> list[str]:
    lines = []
    for i, (key, value) in enumerate(d.items()):
        prefix = first_prefix if i == 0 else " " * len(first_prefix)
        if isinstance(value, Mapping):
            lines.append(f"{prefix}{key}:")
            lines.extend(" " * (len(first_prefix) + indent) + s for s in _block(value, indent))
        else:
            lines.append(f"{prefix}{key}: {_scalar(value)}")
    return lines


def _scalar(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    return str(value)


def parse_profiles(value: str | Sequence[Mapping[str, Any]] | None, *, field: str = "offered_qos_profiles"
                   ) -> tuple[QosProfile, ...]:
    """Profiles from the channel-metadata string or the ``metadata.yaml`` list ("" / [] -> none)."""
    if value is None or value == "":
        return ()
    if isinstance(value, str):
        try:
            value = yaml.safe_load(value)
        except yaml.YAMLError as exc:
            raise ConfigurationError(field, value, f"a YAML list of QoS mappings ({exc})") from exc
        if value is None:
            return ()
    if not isinstance(value, Sequence) or isinstance(value, (str, bytes)):
        raise ConfigurationError(field, value, "a list of QoS mappings")
    return tuple(QosProfile.from_dict(d, field=f"{field}[{i}]") for i, d in enumerate(value))


# ------------------------------------------------------------------------ adaptation


def adapt_request_to_offers(offers: Iterable[QosProfile], depth: int = 10) -> QosProfile:
    """The subscription profile that matches every offered profile (rosbag2 recorder rule).

    Args:
        offers: the publishers' profiles (from the graph).
        depth: history depth of the request (keep_last); it does not affect matching.
    """
    offers = list(offers)
    reliable = bool(offers) and all(o.reliability == "reliable" for o in offers)
    transient = bool(offers) and all(o.durability == "transient_local" for o in offers)
    return QosProfile(history="keep_last", depth=depth,
                      reliability="reliable" if reliable or not offers else "best_effort",
                      durability="transient_local" if transient else "volatile")


def adapt_offer_to_recorded_offers(recorded: Iterable[QosProfile], depth: int = 10) -> QosProfile:
    """The publisher profile for playback (rosbag2 player rule): the recorded one when all
    recorded publishers agree on the matching policies (history reset to keep_last ``depth``),
    else the default profile."""
    recorded = list(recorded)
    if recorded and all(p.compatibility_key() == recorded[0].compatibility_key() for p in recorded):
        return replace(recorded[0], history="keep_last", depth=depth)
    return QosProfile(depth=depth)


# ------------------------------------------------------------------------ overrides file


def load_overrides(path: str) -> dict[str, dict[str, Any]]:
    """Per-topic QoS overrides (rosbag2 ``--qos-profile-overrides-path`` format)::

        /robot_0/arm_state:
          reliability: best_effort
          depth: 100

    Returns the validated policy mappings by absolute topic name; :func:`apply_override` puts one
    on top of the profile the recorder adapted to the offers (keys not given keep its values).

    Raises:
        ConfigurationError: unreadable file, or an entry that is not a valid partial profile.
    """
    try:
        with open(path, encoding="utf-8") as f:
            doc = yaml.safe_load(f) or {}
    except (OSError, yaml.YAMLError) as exc:
        raise ConfigurationError("qos_profile_overrides_path", path, f"a readable YAML file ({exc})") from exc
    if not isinstance(doc, Mapping):
        raise ConfigurationError("qos_profile_overrides_path", path, "a YAML mapping topic -> QoS policies")
    out: dict[str, dict[str, Any]] = {}
    for topic, entry in doc.items():
        name = str(topic) if str(topic).startswith("/") else f"/{topic}"
        fields = dict(entry or {})
        apply_override(QosProfile(), fields, name)  # validates
        out[name] = fields
    return out


def apply_override(profile: QosProfile, fields: Mapping[str, Any], topic: str) -> QosProfile:
    """``profile`` with the policies given in ``fields`` (one entry of an overrides file) replaced."""
    return QosProfile.from_dict(fields, field=f"qos_overrides[{topic}]", partial=True, base=profile)


# ------------------------------------------------------------------------ rclpy


def from_rclpy(qos: Any) -> QosProfile:
    """:class:`QosProfile` of an ``rclpy.qos.QoSProfile`` (e.g. a publisher's offer from the graph)."""
    return QosProfile(
        history=_HISTORY_INT.get(int(qos.history), "unknown"),
        depth=int(qos.depth),
        reliability=_RELIABILITY_INT.get(int(qos.reliability), "unknown"),
        durability=_DURABILITY_INT.get(int(qos.durability), "unknown"),
        deadline_ns=min(int(qos.deadline.nanoseconds), INFINITE_NS),
        lifespan_ns=min(int(qos.lifespan.nanoseconds), INFINITE_NS),
        liveliness=_LIVELINESS_INT.get(int(qos.liveliness), "unknown"),
        liveliness_lease_duration_ns=min(int(qos.liveliness_lease_duration.nanoseconds), INFINITE_NS),
        avoid_ros_namespace_conventions=bool(qos.avoid_ros_namespace_conventions),
    )


def to_rclpy(profile: QosProfile) -> Any:
    """An ``rclpy.qos.QoSProfile`` for a publisher or subscription (``unknown`` policies become
    ``system_default``, a keep_last depth of 0 becomes 1, as rmw cannot create them otherwise)."""
    from rclpy.duration import Duration
    from rclpy.qos import (DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile,
                           ReliabilityPolicy)

    def inv(table: Mapping[int, str], value: str) -> int:
        return {v: k for k, v in table.items()}["system_default" if value == "unknown" else value]

    history = inv(_HISTORY_INT, profile.history)
    return QoSProfile(
        history=HistoryPolicy(history),
        depth=max(profile.depth, 1),
        reliability=ReliabilityPolicy(inv(_RELIABILITY_INT, profile.reliability)),
        durability=DurabilityPolicy(inv(_DURABILITY_INT, profile.durability)),
        deadline=_duration(Duration, profile.deadline_ns),
        lifespan=_duration(Duration, profile.lifespan_ns),
        liveliness=LivelinessPolicy(inv(_LIVELINESS_INT, profile.liveliness)),
        liveliness_lease_duration=_duration(Duration, profile.liveliness_lease_duration_ns),
        avoid_ros_namespace_conventions=profile.avoid_ros_namespace_conventions,
    )


def _duration(cls: Any, ns: int) -> Any:
    return cls(nanoseconds=min(ns, INFINITE_NS))
