"""Cross-process DDS helper for the tests: one OS process per role.

    python pubsub.py pub TOPIC TYPE SEED COUNT     publish COUNT seeded random messages (10 ms apart,
                                                   after a subscriber has matched), then exit
    python pubsub.py sub TOPIC TYPE COUNT TIMEOUT  print each received message as one JSON line;
                                                   exit 0 after COUNT messages, 3 on timeout

The domain comes from ROS_DOMAIN_ID in the environment.
"""

from __future__ import annotations

import json
import sys
import time

import numpy as np
import rclpy
from rclpy.qos import QoSDurabilityPolicy, QoSProfile, QoSReliabilityPolicy

from coop_bringup.msgtools import fill_random, import_type, to_plain

QOS = QoSProfile(depth=100, reliability=QoSReliabilityPolicy.RELIABLE,
                 durability=QoSDurabilityPolicy.VOLATILE)


def main(argv: list[str]) -> int:
    role, topic, type_name = argv[:3]
    cls = import_type(type_name)
    rclpy.init()
    node = rclpy.create_node(f"coop_test_{role}")
    try:
        if role == "pub":
            seed, count = int(argv[3]), int(argv[4])
            pub = node.create_publisher(cls, topic, QOS)
            deadline = time.monotonic() + 20.0
            while pub.get_subscription_count() == 0 and time.monotonic() < deadline:
                rclpy.spin_once(node, timeout_sec=0.05)
            if pub.get_subscription_count() == 0:
                print("no subscriber matched", file=sys.stderr)
                return 3
            rng = np.random.default_rng(seed)
            for _ in range(count):
                pub.publish(fill_random(cls(), rng))
                rclpy.spin_once(node, timeout_sec=0.01)
            time.sleep(0.5)  # let reliable delivery finish before the participant goes away
            return 0
        count, timeout = int(argv[3]), float(argv[4])
        received = []
        node.create_subscription(cls, topic, received.append, QOS)
        deadline = time.monotonic() + timeout
        while len(received) < count and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.05)
        for msg in received:
            print(json.dumps(to_plain(msg)), flush=True)
        return 0 if len(received) >= count else 3
    finally:
        node.destroy_node()
        rclpy.shutdown()


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
