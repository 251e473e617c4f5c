"""Every coop_msgs interface round-trips through rclpy.serialization (CDR) unchanged."""

from __future__ import annotations

import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message

from coop_bringup.msgtools import fill_random, import_type, interface_names, to_plain

MSGS = [n for n in interface_names("coop_msgs") if "/msg/" in n]
SRVS = [n for n in interface_names("coop_msgs") if "/srv/" in n]


def test_every_interface_is_found():
    names = {n.split("/")[-1] for n in MSGS + SRVS}
    assert {"WrenchBank", "ArmState", "JointCommand", "ArmStatus", "ControllerStatus",
            "GroundTruth", "ResetArm"} <= names


def _roundtrip_types():
    out = [import_type(n) for n in MSGS]
    for name in SRVS:
        srv = import_type(name)
        out += [srv.Request, srv.Response]
    return out


@pytest.mark.parametrize("cls", _roundtrip_types(), ids=lambda c: c.__name__)
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_roundtrip(cls, seed):
    msg = fill_random(cls(), np.random.default_rng(seed))
    data = serialize_message(msg)
    back = deserialize_message(data, cls)
    assert to_plain(back) == to_plain(msg)
    assert back == msg
    # a different message must not compare equal (the comparison can fail)
    other = fill_random(cls(), np.random.default_rng(seed + 100))
    if cls.get_fields_and_field_types():
        assert to_plain(other) != to_plain(msg)


def test_wrench_bank_layout_is_flat_float64():
    WrenchBank = import_type("coop_msgs/msg/WrenchBank")
    m = WrenchBank(sender_id=1, seq=7, team_size=3, wrenches=np.arange(18.0))
    back = deserialize_message(serialize_message(m), WrenchBank)
    np.testing.assert_array_equal(np.asarray(back.wrenches).reshape(3, 6), np.arange(18.0).reshape(3, 6))


def test_constants_are_distinct():
    ControllerStatus = import_type("coop_msgs/msg/ControllerStatus")
    ArmStatus = import_type("coop_msgs/msg/ArmStatus")
    JointCommand = import_type("coop_msgs/msg/JointCommand")
    states = {ControllerStatus.STATE_WAITING, ControllerStatus.STATE_RUNNING,
              ControllerStatus.STATE_HOLD, ControllerStatus.STATE_FAULT}
    codes = {ArmStatus.OK, ArmStatus.REFLEX, ArmStatus.COMMUNICATION_VIOLATION, ArmStatus.FOLLOWING_ERROR}
    modes = {JointCommand.MODE_VELOCITY, JointCommand.MODE_POSITION, JointCommand.MODE_TORQUE}
    assert len(states) == 4 and len(codes) == 4 and len(modes) == 3
