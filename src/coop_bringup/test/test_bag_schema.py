"""Message definitions (MCAP ros2msg, rosbag2's concatenation) and type hashes from installed files."""

from __future__ import annotations

import struct
from pathlib import Path

import pytest
from ament_index_python.packages import get_package_share_directory
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from coop_bringup.bag.schema import (DELIMITER, header_stamp_offset, message_definition, msg_dependencies,
                                     normalize_type_name, split_definition, type_description_hash)
from coop_bringup.msgtools import import_type, interface_names
from coop_estimator.errors import ConfigurationError

COOP_TYPES = [n for n in interface_names("coop_msgs") if "/msg/" in n]
STD_TYPES = ["std_msgs/msg/String", "std_msgs/msg/Header", "geometry_msgs/msg/WrenchStamped",
             "geometry_msgs/msg/PoseStamped", "sensor_msgs/msg/JointState", "rosgraph_msgs/msg/Clock"]


def _file(type_name: str) -> str:
    pkg, ns, typ = normalize_type_name(type_name).split("/")
    return (Path(get_package_share_directory(pkg)) / ns / f"{typ}.msg").read_text()


def test_coop_msgs_are_installed_with_msg_files():
    assert len(COOP_TYPES) == 6, COOP_TYPES
    for name in COOP_TYPES:
        assert _file(name).strip()


def test_arm_state_definition_is_rosbag2s_concatenation():
    """Root text, then each dependency once, sorted, depth first, behind the 80 '=' + MSG: lines."""
    d = message_definition("coop_msgs/msg/ArmState")
    sep = "\n" + "=" * 80 + "\n"
    expected = (_file("coop_msgs/msg/ArmState")
                + sep + "MSG: sensor_msgs/JointState\n" + _file("sensor_msgs/msg/JointState")
                + sep + "MSG: std_msgs/Header\n" + _file("std_msgs/msg/Header")
                + sep + "MSG: builtin_interfaces/Time\n" + _file("builtin_interfaces/msg/Time"))
    assert d.type_name == "coop_msgs/msg/ArmState"
    assert d.encoding == "ros2msg"
    assert d.text == expected
    assert d.dependencies == ("sensor_msgs/JointState", "std_msgs/Header", "builtin_interfaces/Time")


def test_type_without_dependencies_is_its_file():
    assert message_definition("std_msgs/String").text == _file("std_msgs/msg/String")
    assert DELIMITER not in message_definition("std_msgs/String").text


@pytest.mark.parametrize("type_name", COOP_TYPES + STD_TYPES)
def test_every_dependency_block_is_the_installed_file_and_appears_once(type_name):
    d = message_definition(type_name)
    blocks = split_definition(d.text)
    names = [n for n, _ in blocks[1:]]
    assert names == list(d.dependencies)
    assert len(set(names)) == len(names)
    assert blocks[0][0] == ""
    for name, text in blocks:
        source = _file(name or type_name)
        # each block is the file, plus the newline that precedes the next delimiter
        assert text in (source, source + "\n"), name


@pytest.mark.parametrize("type_name", COOP_TYPES + STD_TYPES)
def test_rosbags_parses_the_definition_and_computes_the_same_type_hash(type_name):
    """An independent implementation (rosbags.typesys) reads our schema text: same field names as
    the rclpy class, and its REP 2011 hash equals the hash rosidl installed (``.json``)."""
    store = get_typestore(Stores.EMPTY)
    types = {}
    for name, text in split_definition(message_definition(type_name).text):
        types.update(get_types_from_msg(text, normalize_type_name(name) if name else type_name))
    store.register(types)
    rosbags_fields = [f[0] for f in store.fielddefs[type_name][1]]
    assert rosbags_fields == list(import_type(type_name).get_fields_and_field_types())
    assert store.hash_rihs01(type_name) == type_description_hash(type_name)


def test_type_hash_format():
    h = type_description_hash("coop_msgs/WrenchBank")
    assert h.startswith("RIHS01_") and len(h) == 7 + 64
    int(h[7:], 16)


def test_dependency_parser_rules():
    text = ("# geometry_msgs/Pose in a comment is not a field\n"
            "Header header\n"
            "foo_msgs/Bar[3] bars  # fixed array\n"
            "foo_msgs/Bar[<=2] more\n"
            "int32 X=3\n"
            "string<=5 name\n"
            "wstring w\n"
            "  float64[] values\n")
    assert msg_dependencies(text, "std_msgs") == ["foo_msgs/Bar", "std_msgs/Header"]


def test_header_stamp_offset_points_at_the_serialized_stamp():
    from rclpy.serialization import serialize_message

    d = message_definition("coop_msgs/msg/ArmStatus")  # constants come before the header
    assert header_stamp_offset(d) == 4
    assert header_stamp_offset(message_definition("std_msgs/msg/String")) is None
    assert header_stamp_offset(message_definition("rosgraph_msgs/msg/Clock")) is None
    msg = import_type("coop_msgs/msg/ArmStatus")()
    msg.header.stamp.sec, msg.header.stamp.nanosec = 12345, 678901234
    data = serialize_message(msg)
    assert data[:2] == b"\x00\x01"  # CDR little endian
    assert struct.unpack_from("<iI", data, 4) == (12345, 678901234)


@pytest.mark.parametrize("bad", ["no_such_pkg_xyz/msg/X", "std_msgs/msg/NoSuchType", "not a type", "a/b/c/d", 3])
def test_unknown_types_raise_configuration_error_naming_them(bad):
    with pytest.raises(ConfigurationError) as info:
        message_definition(bad)
    assert str(bad) in str(info.value)


IDL_THING = """\
#include "std_msgs/msg/Header.idl"

module fake_idl_msgs {
  module msg {
    struct Thing {
      std_msgs::msg::Header header;
      double value;
    };
  };
};
"""


def test_idl_only_type_falls_back_to_ros2idl(tmp_path, monkeypatch):
    """A type without a .msg file gets rosbag2's ros2idl form: every block behind 'IDL: pkg/msg/Type'."""
    from rosbags.typesys import get_types_from_idl

    prefix = tmp_path / "prefix"
    (prefix / "share" / "ament_index" / "resource_index" / "packages").mkdir(parents=True)
    (prefix / "share" / "ament_index" / "resource_index" / "packages" / "fake_idl_msgs").write_text("")
    (prefix / "share" / "fake_idl_msgs" / "msg").mkdir(parents=True)
    (prefix / "share" / "fake_idl_msgs" / "msg" / "Thing.idl").write_text(IDL_THING)
    import os

    monkeypatch.setenv("AMENT_PREFIX_PATH", f"{prefix}{os.pathsep}{os.environ['AMENT_PREFIX_PATH']}")
    d = message_definition("fake_idl_msgs/msg/Thing")

    def idl(name):
        pkg, ns, typ = name.split("/")
        return (Path(get_package_share_directory(pkg)) / ns / f"{typ}.idl").read_text()

    sep = "=" * 80 + "\n"
    assert d.encoding == "ros2idl"
    assert d.text == (sep + "IDL: fake_idl_msgs/msg/Thing\n" + IDL_THING
                      + "\n" + sep + "IDL: std_msgs/msg/Header\n" + idl("std_msgs/msg/Header")
                      + "\n" + sep + "IDL: builtin_interfaces/msg/Time\n" + idl("builtin_interfaces/msg/Time"))
    assert header_stamp_offset(d) is None  # only worked out for ros2msg
    types = {}
    for name, text in split_definition(d.text):  # rosbags' IDL grammar has no preprocessor lines
        types.update(get_types_from_idl("\n".join(x for x in text.splitlines() if not x.startswith("#include"))))
    assert {"fake_idl_msgs/msg/Thing", "std_msgs/msg/Header", "builtin_interfaces/msg/Time"} <= set(types)
