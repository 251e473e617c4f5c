"""WaitLoop delivers every message exactly once, in order, and serves services: its own (the
bridge's reset service) and, through housekeeping, the rest of the node's."""

from __future__ import annotations

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_msgs.msg import UInt64
from std_srvs.srv import Trigger

from coop_estimator.ros.wait_loop import WaitLoop

QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)


def test_messages_once_in_order_and_services_served(ros_domain):
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=ros_domain.domain_id)
    try:
        rx = rclpy.create_node("hot_rx", context=ctx)
        tx = rclpy.create_node("hot_tx", context=ctx)
        got: list[int] = []
        sub = rx.create_subscription(UInt64, "/hot", lambda m: got.append(m.data), QOS)
        calls = []
        rx.create_service(Trigger, "/hot_srv", lambda req, resp: (calls.append(1), resp)[1])
        ex = SingleThreadedExecutor(context=ctx)
        ex.add_node(rx)
        loop = WaitLoop(rx.context, [sub], executor=ex, housekeeping_period_s=0.0)
        pub = tx.create_publisher(UInt64, "/hot", QOS)
        client = tx.create_client(Trigger, "/hot_srv")
        assert loop.spin_until(lambda: pub.get_subscription_count() > 0, 10.0)
        for i in range(500):
            pub.publish(UInt64(data=i))
        assert loop.spin_until(lambda: len(got) >= 500, 20.0)
        loop.spin_once(0.05)
        assert got == list(range(500))  # each exactly once, in order
        assert 0 < loop.messages <= 500  # the rest were taken by housekeeping, never twice
        assert client.wait_for_service(timeout_sec=5.0)
        future = client.call_async(Trigger.Request())
        tx_ex = SingleThreadedExecutor(context=ctx)
        tx_ex.add_node(tx)

        def served() -> bool:
            tx_ex.spin_once(timeout_sec=0.0)
            return future.done()

        assert loop.spin_until(served, 10.0)
        assert calls == [1]
    finally:
        rclpy.shutdown(context=ctx)


def test_own_services_served_without_an_executor(ros_domain):
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=ros_domain.domain_id)
    try:
        rx = rclpy.create_node("wait_rx", context=ctx)
        tx = rclpy.create_node("wait_tx", context=ctx)
        got: list[int] = []
        sub = rx.create_subscription(UInt64, "/wait", lambda m: got.append(m.data), QOS)
        calls = []
        srv = rx.create_service(Trigger, "/wait_srv", lambda req, resp: (calls.append(1), resp)[1])
        loop = WaitLoop(rx.context, [sub], [srv])
        pub = tx.create_publisher(UInt64, "/wait", QOS)
        client = tx.create_client(Trigger, "/wait_srv")
        assert loop.spin_until(lambda: pub.get_subscription_count() > 0, 10.0)
        for i in range(200):
            pub.publish(UInt64(data=i))
        assert loop.spin_until(lambda: len(got) >= 200, 20.0)
        assert got == list(range(200))
        assert loop.messages == 200  # no executor: the loop took every one
        assert client.wait_for_service(timeout_sec=5.0)
        future = client.call_async(Trigger.Request())
        tx_ex = SingleThreadedExecutor(context=ctx)
        tx_ex.add_node(tx)

        def served() -> bool:
            tx_ex.spin_once(timeout_sec=0.0)
            return future.done()

        assert loop.spin_until(served, 10.0)
        assert calls == [1] and loop.messages == 201
    finally:
        rclpy.shutdown(context=ctx)


def test_only_the_wake_subscriptions_end_the_wait_and_every_queue_is_taken(ros_domain):
    """spin_once(wake=[arm]): a message on another subscription (a bank) does not end the wait
    (the call runs to its timeout and then takes it); one on ``arm`` ends it at once, and the
    queued bank is taken in the same call, before the loop returns."""
    import time

    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=ros_domain.domain_id)
    try:
        rx = rclpy.create_node("wake_rx", context=ctx)
        tx = rclpy.create_node("wake_tx", context=ctx)
        got: list[tuple[str, int]] = []
        arm = rx.create_subscription(UInt64, "/wake_arm", lambda m: got.append(("arm", m.data)), QOS)
        bank = rx.create_subscription(UInt64, "/wake_bank", lambda m: got.append(("bank", m.data)), QOS)
        loop = WaitLoop(rx.context, [arm, bank])
        pub_arm = tx.create_publisher(UInt64, "/wake_arm", QOS)
        pub_bank = tx.create_publisher(UInt64, "/wake_bank", QOS)
        assert loop.spin_until(lambda: pub_arm.get_subscription_count() > 0
                               and pub_bank.get_subscription_count() > 0, 10.0)
        pub_bank.publish(UInt64(data=1))
        time.sleep(0.2)  # the bank is delivered to the reader's queue
        t0 = time.monotonic()
        assert loop.spin_once(0.3, wake=[arm]) == 1  # the bank alone: waited the whole timeout
        assert time.monotonic() - t0 >= 0.29 and got == [("bank", 1)]
        pub_bank.publish(UInt64(data=2))
        pub_arm.publish(UInt64(data=3))
        time.sleep(0.2)
        t0 = time.monotonic()
        assert loop.spin_once(5.0, wake=[arm]) == 2  # the arm ends the wait; the bank comes along
        assert time.monotonic() - t0 < 1.0 and sorted(got[1:]) == [("arm", 3), ("bank", 2)]
    finally:
        rclpy.shutdown(context=ctx)
