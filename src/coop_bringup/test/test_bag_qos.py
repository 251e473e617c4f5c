"""QoS profiles in rosbag2 Jazzy's stored form, and rosbag2's request/offer adaptation."""

from __future__ import annotations

import pytest
import yaml

from coop_bringup.bag.qos import (INFINITE_NS, QosProfile, adapt_offer_to_recorded_offers,
                                  adapt_request_to_offers, apply_override, dump_profiles, from_rclpy,
                                  load_overrides, parse_profiles, to_rclpy)
from coop_estimator.errors import ConfigurationError

# What rosbag2 Jazzy writes into the MCAP channel metadata for one Fast DDS publisher offering
# reliable / transient_local (the graph reports history unknown, depth 0, infinite durations).
JAZZY_CHANNEL_QOS = """\
- history: unknown
  depth: 0
  reliability: reliable
  durability: transient_local
  deadline:
    sec: 9223372036
    nsec: 854775807
  lifespan:
    sec: 9223372036
    nsec: 854775807
  liveliness: automatic
  liveliness_lease_duration:
    sec: 9223372036
    nsec: 854775807
  avoid_ros_namespace_conventions: false"""

OFFER = QosProfile(history="unknown", depth=0, reliability="reliable", durability="transient_local")


def test_channel_metadata_string_is_rosbag2s():
    assert dump_profiles([OFFER]) == JAZZY_CHANNEL_QOS
    assert dump_profiles([]) == "[]"


def test_round_trip_through_string_and_list_forms():
    profiles = (OFFER, QosProfile(history="keep_last", depth=7, reliability="best_effort",
                                  deadline_ns=1_500_000_000, lifespan_ns=3, liveliness="manual_by_topic",
                                  liveliness_lease_duration_ns=2_000_000_001, avoid_ros_namespace_conventions=True))
    assert parse_profiles(dump_profiles(profiles)) == profiles
    assert parse_profiles([p.to_dict() for p in profiles]) == profiles
    assert parse_profiles("") == () and parse_profiles("[]") == () and parse_profiles(None) == ()
    d = profiles[1].to_dict()
    assert d["deadline"] == {"sec": 1, "nsec": 500_000_000}
    assert d["liveliness_lease_duration"] == {"sec": 2, "nsec": 1}


def test_version_8_integers_and_foxy_infinities_are_read_like_rosbag2():
    v8 = yaml.safe_load(JAZZY_CHANNEL_QOS)
    v8[0].update(history=3, reliability=1, durability=1, liveliness=1,
                 deadline={"sec": 2147483647, "nsec": 4294967295})  # Fast DDS "infinite" in Foxy
    (p,) = parse_profiles(v8)
    assert p == OFFER
    assert p.deadline_ns == INFINITE_NS


def test_request_adapts_to_the_offers():
    reliable = QosProfile(reliability="reliable", durability="transient_local")
    best_effort = QosProfile(reliability="best_effort", durability="volatile")
    r = adapt_request_to_offers([reliable, reliable], depth=500)
    assert (r.reliability, r.durability, r.history, r.depth) == ("reliable", "transient_local", "keep_last", 500)
    r = adapt_request_to_offers([reliable, best_effort])
    assert (r.reliability, r.durability) == ("best_effort", "volatile")
    assert adapt_request_to_offers([]).reliability == "reliable"


def test_playback_offer_is_the_recorded_one_when_publishers_agree():
    a = QosProfile(history="unknown", depth=0, reliability="best_effort", durability="transient_local")
    b = QosProfile(history="keep_all", depth=3, reliability="best_effort", durability="transient_local")
    o = adapt_offer_to_recorded_offers([a, b], depth=42)  # history differences do not matter
    assert (o.reliability, o.durability, o.history, o.depth) == ("best_effort", "transient_local", "keep_last", 42)
    mixed = adapt_offer_to_recorded_offers([a, QosProfile(reliability="reliable")], depth=42)
    assert mixed == QosProfile(depth=42)


def test_rclpy_conversion_round_trip():
    for p in (QosProfile(), QosProfile(reliability="best_effort", durability="transient_local", depth=5,
                                       deadline_ns=2_000_000_000, liveliness="manual_by_topic")):
        assert from_rclpy(to_rclpy(p)) == p
    q = to_rclpy(OFFER)  # unknown history / depth 0 must still create an entity
    assert q.depth == 1


def test_overrides_file(tmp_path):
    path = tmp_path / "qos.yaml"
    path.write_text("/a:\n  reliability: best_effort\n  depth: 5\nb:\n  durability: transient_local\n")
    overrides = load_overrides(str(path))
    assert set(overrides) == {"/a", "/b"}
    base = QosProfile(depth=1000)
    assert apply_override(base, overrides["/a"], "/a") == QosProfile(depth=5, reliability="best_effort")
    assert apply_override(base, overrides["/b"], "/b").durability == "transient_local"


@pytest.mark.parametrize("text, field", [
    ("/a:\n  reliability: sometimes\n", "qos_overrides[/a].reliability"),
    ("/a:\n  depth: -1\n", "qos_overrides[/a].depth"),
    ("/a:\n  deadline: 5\n", "qos_overrides[/a].deadline"),
    ("/a:\n  colour: red\n", "qos_overrides[/a].colour"),
    ("- just a list\n", "qos_profile_overrides_path"),
])
def test_bad_overrides_name_the_field(tmp_path, text, field):
    path = tmp_path / "qos.yaml"
    path.write_text(text)
    with pytest.raises(ConfigurationError) as info:
        load_overrides(str(path))
    assert info.value.field == field


def test_profile_validation():
    with pytest.raises(ConfigurationError, match="qos.durability"):
        QosProfile(durability="forever")
    with pytest.raises(ConfigurationError, match="qos.deadline_ns"):
        QosProfile(deadline_ns=-1)
    with pytest.raises(ConfigurationError, match="offered_qos_profiles"):
        parse_profiles("{not: a list}")
