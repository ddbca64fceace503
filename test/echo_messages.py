"""Prints every message on the given topics as one JSON line, the way an autopilot's agent
would receive them: ``python echo_messages.py pkg/msg/Type /topic [pkg/msg/Type /topic ...]``.

Each line: ``{"topic": ..., "t": <CLOCK_MONOTONIC seconds at receipt>, "msg": {fields}}``;
``{"ready": true}`` first, once the subscriptions exist. Stops on SIGINT or SIGTERM. A separate
process, because the message packages it imports need their libraries on the loader's path
from the start.
"""

import importlib
import json
import signal
import sys
import time

import numpy as np
import rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy


def to_plain(msg):
    if hasattr(msg, 'get_fields_and_field_types'):
        return {name: to_plain(getattr(msg, name)) for name in msg.get_fields_and_field_types()}
    if isinstance(msg, (list, tuple, np.ndarray)):
        return [to_plain(v) for v in msg]
    if isinstance(msg, (np.floating, np.integer, np.bool_)):
        return msg.item()
    return msg


def main(argv: list[str]) -> int:
    rclpy.init()
    node = rclpy.create_node('echo_messages')
    # Best effort receives from reliable and best-effort publishers alike.
    qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.BEST_EFFORT)
    for type_name, topic in zip(argv[0::2], argv[1::2]):
        package, _, name = type_name.split('/')
        cls = getattr(importlib.import_module(f'{package}.msg'), name)

        def callback(msg, topic=topic):
            print(json.dumps({'topic': topic, 't': time.monotonic(), 'msg': to_plain(msg)}),
                  flush=True)

        node.create_subscription(cls, topic, callback, qos)
    stop = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.append(True))
    print(json.dumps({'ready': True}), flush=True)
    while not stop:
        rclpy.spin_once(node, timeout_sec=0.05)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv[1:]))
