"""Messages cross OS processes over real DDS (Fast DDS), in a per-test domain."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from coop_bringup.msgtools import fill_random, import_type, to_plain

HELPER = str(Path(__file__).parent / "helpers" / "pubsub.py")
pytestmark = pytest.mark.integration


def _spawn(*args: str, env=None) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, HELPER, *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env)


@pytest.mark.parametrize("type_name", ["coop_msgs/msg/WrenchBank", "coop_msgs/msg/ControllerStatus"])
def test_message_arrives_intact_in_another_process(ros_domain, type_name):
    count = 5
    sub = _spawn("sub", "/coop_test/x", type_name, str(count), "30")
    pub = _spawn("pub", "/coop_test/x", type_name, "42", str(count))
    try:
        out, err = sub.communicate(timeout=60)
        pub.communicate(timeout=30)
    finally:
        for p in (sub, pub):
            if p.poll() is None:
                p.kill()
    assert sub.returncode == 0, err
    got = [json.loads(line) for line in out.splitlines()]
    rng = np.random.default_rng(42)
    cls = import_type(type_name)
    expected = [to_plain(fill_random(cls(), rng)) for _ in range(count)]
    assert got == json.loads(json.dumps(expected))
