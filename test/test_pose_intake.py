"""The pose intake takes messages on its own thread, outside the executor, and stops cleanly."""

from __future__ import annotations

import threading
import time

import pytest
import rclpy
from geometry_msgs.msg import PoseStamped
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message

from swingfree_ros.pose_intake import PoseIntake

pytestmark = pytest.mark.serial

RELIABLE = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)


@pytest.fixture
def node():
    rclpy.init()
    node = rclpy.create_node('intake_test', namespace='/intake')
    yield node
    node.destroy_node()
    rclpy.try_shutdown()


def wait_for(predicate, timeout: float) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and not predicate():
        time.sleep(0.005)
    return predicate()


def test_every_pose_reaches_the_handler_in_order_and_none_the_executor(node):
    got = {'a': [], 'b': []}
    threads = set()

    def handler(data: bytes, key: str) -> None:
        threads.add(threading.current_thread().name)
        got[key].append(deserialize_message(data, PoseStamped).pose.position.x)

    intake = PoseIntake(node, PoseStamped, {'a': 'a/pose', 'b': '/abs/pose'}, RELIABLE,
                        handler)
    assert intake.topic_names == {'a': '/intake/a/pose', 'b': '/abs/pose'}
    assert node.subscriptions == [] or all(s.topic_name not in intake.topic_names.values()
                                           for s in node.subscriptions)
    pub_a = node.create_publisher(PoseStamped, 'a/pose', RELIABLE)
    pub_b = node.create_publisher(PoseStamped, '/abs/pose', RELIABLE)
    intake.start()
    # The executor spins the same node meanwhile: it must not take the intake's messages.
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    spinner = threading.Thread(target=executor.spin, daemon=True)
    spinner.start()
    assert wait_for(lambda: pub_a.get_subscription_count() and pub_b.get_subscription_count(),
                    10.0)
    n = 500
    for k in range(n):
        msg = PoseStamped()
        msg.pose.position.x = float(k)
        pub_a.publish(msg)
        pub_b.publish(msg)
    assert wait_for(lambda: len(got['a']) == n and len(got['b']) == n, 10.0), \
        (len(got['a']), len(got['b']))
    assert got['a'] == [float(k) for k in range(n)] == got['b']
    assert threads == {'pose-intake'}
    assert intake.taken == 2 * n
    assert 1 <= intake.wakes <= 2 * n
    executor.shutdown()
    intake.stop()
    assert not intake._thread.is_alive()


def test_stop_before_any_message_and_twice_is_harmless(node):
    intake = PoseIntake(node, PoseStamped, {'a': 'a/pose'}, RELIABLE, lambda d, k: None)
    intake.start()
    started = time.monotonic()
    intake.stop()
    assert time.monotonic() - started < 1.0  # the wait is bounded, so stop is prompt
    intake.stop()


def test_a_failing_handler_is_reported_and_the_intake_goes_on(node):
    errors, good = [], []

    def handler(data: bytes, key: str) -> None:
        x = deserialize_message(data, PoseStamped).pose.position.x
        if x < 0:
            raise ValueError('boom')
        good.append(x)

    intake = PoseIntake(node, PoseStamped, {'a': 'a/pose'}, RELIABLE, handler,
                        on_error=errors.append)
    pub = node.create_publisher(PoseStamped, 'a/pose', RELIABLE)
    intake.start()
    assert wait_for(lambda: pub.get_subscription_count() > 0, 10.0)
    for x in (-1.0, 2.0, -3.0, 4.0):
        msg = PoseStamped()
        msg.pose.position.x = x
        pub.publish(msg)
    assert wait_for(lambda: len(good) == 2, 10.0)
    assert good == [2.0, 4.0]
    assert len(errors) == 2 and all('boom' in repr(e) for e in errors)
    intake.stop()


def test_remapping_applies_to_the_intake_subscriptions(node):
    remapped = rclpy.create_node('intake_remap', namespace='/intake', cli_args=[
        '--ros-args', '-r', 'a/pose:=/vrpn_mocap/quad/pose'])
    try:
        intake = PoseIntake(remapped, PoseStamped, {'a': 'a/pose', 'b': 'b/pose'}, RELIABLE,
                            lambda d, k: None)
        assert intake.topic_names == {'a': '/vrpn_mocap/quad/pose', 'b': '/intake/b/pose'}
        intake.stop()
    finally:
        remapped.destroy_node()
