"""Mocap poses taken on a thread of their own, outside the rclpy executor.

At Vicon rates (hundreds to a thousand poses a second per body) rclpy's executor is the
bottleneck: for every message it rebuilds its wait set over all of the node's entities and
runs the callback as a task, about 0.3 ms of Python per pose on our machine. That is more than
half a core at 2 x 1000 Hz, and the setpoint stream competes with it for the interpreter.

This intake waits on nothing but the pose subscriptions, in a wait set of its own (the wait
itself runs without the interpreter lock), and on each wake takes every message queued on
both, serialized, before waiting again. The subscriptions are created with rclpy's own
implementation module, the same calls ``Node.create_subscription`` makes, but are not
registered with the node, so the executor never waits on them; they are ordinary
subscriptions on the ROS graph (``ros2 node info`` lists them).
"""

from __future__ import annotations

import contextlib
import threading
from typing import Callable

import rclpy
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.qos import QoSProfile
from rclpy.type_support import check_is_valid_msg_type

__all__ = ['PoseIntake']

_WAIT_NS = 100_000_000  # longest wait before the thread looks at its stop flag [ns]


class PoseIntake:
    """Serialized messages of ``msg_type`` from ``topics`` to ``handler(data, key)``.

    Parameters
    ----------
    node : the rclpy node the subscriptions belong to (names resolve in its namespace)
    msg_type : the message class, e.g. ``geometry_msgs.msg.PoseStamped``
    topics : key -> topic name (relative or absolute)
    qos : the subscriptions' QoS profile
    handler : called on the intake thread with the CDR bytes and the topic's key
    on_error : called with the exception when the handler raises (the intake goes on with the
        next message) or when waiting or taking fails while rclpy runs (the intake stops)
    """

    def __init__(self, node, msg_type, topics: dict[str, str], qos: QoSProfile,
                 handler: Callable[[bytes, str], None],
                 on_error: Callable[[BaseException], None] | None = None) -> None:
        self._node = node
        self._msg_type = msg_type
        self._handler = handler
        self._on_error = on_error
        self._subs = {}
        check_is_valid_msg_type(msg_type)  # also loads the type support, as create_subscription
        with node.handle:
            for key, topic in topics.items():
                self._subs[key] = _rclpy.Subscription(node.handle, msg_type, topic,
                                                      qos.get_c_qos_profile())
        self.topic_names = {key: sub.get_topic_name() for key, sub in self._subs.items()}
        self.wakes = 0     # times the wait returned with something to take
        self.taken = 0     # messages taken
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name='pose-intake', daemon=True)

    def start(self) -> None:
        self._thread.start()

    def _run(self) -> None:
        context = self._node.context
        subs = list(self._subs.items())
        try:
            with contextlib.ExitStack() as in_use:
                in_use.enter_context(context.handle)
                for _, sub in subs:
                    in_use.enter_context(sub)
                wait_set = _rclpy.WaitSet(len(subs), 0, 0, 0, 0, 0, context.handle)
                while not self._stop.is_set() and context.ok():
                    wait_set.clear_entities()
                    for _, sub in subs:
                        wait_set.add_subscription(sub)
                    wait_set.wait(_WAIT_NS)
                    if self._take_all(subs):
                        self.wakes += 1
        except Exception as exc:  # noqa: BLE001 - reported, then the thread ends
            if rclpy.ok(context=context) and not self._stop.is_set() and self._on_error:
                self._on_error(RuntimeError(f'the pose intake stopped: {exc!r}'))

    def _take_all(self, subs) -> int:
        """Take every queued message of every subscription; how many there were."""
        n = 0
        more = True
        while more:
            more = False
            for key, sub in subs:
                taken = sub.take_message(self._msg_type, True)
                if taken is not None:
                    more = True
                    n += 1
                    try:
                        self._handler(taken[0], key)
                    except Exception as exc:  # noqa: BLE001 - one bad message stops nothing
                        if self._on_error:
                            self._on_error(exc)
        self.taken += n
        return n

    def stop(self) -> None:
        """Stop the thread and destroy the subscriptions (before the node is destroyed)."""
        self._stop.set()
        if self._thread.is_alive() and threading.current_thread() is not self._thread:
            self._thread.join(timeout=2.0)
        for sub in self._subs.values():
            sub.destroy_when_not_in_use()
        self._subs.clear()
