"""Prints every message on the given topics as one JSON line, the way an autopilot's agent
would receive them: ``python echo_messages.py [--buffer] pkg/msg/Type /topic [...]``.
With ``--buffer`` nothing is decoded or printed until the process is stopped, so that
measuring arrival times costs the receiver no more than taking the stamp.

Each line: ``{"topic": ..., "t": <CLOCK_MONOTONIC seconds at receipt>, "msg": {fields}}``;
``{"ready": true}`` first, once the subscriptions exist. Stops on SIGINT or SIGTERM. A separate
process, because the message packages it imports need their libraries on the loader's path
from the start.
"""

import importlib
import json
import queue
import signal
import sys
import threading
import time

import numpy as np
import rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message


def to_plain(msg):
    if hasattr(msg, 'get_fields_and_field_types'):
        return {name: to_plain(getattr(msg, name)) for name in msg.get_fields_and_field_types()}
    if isinstance(msg, (list, tuple, np.ndarray)):
        return [to_plain(v) for v in msg]
    if isinstance(msg, (np.floating, np.integer, np.bool_)):
        return msg.item()
    if isinstance(msg, bytes):  # a `byte` field (a diagnostic level)
        return list(msg)
    return msg


def main(argv: list[str]) -> int:
    buffered = bool(argv) and argv[0] == '--buffer'
    argv = argv[1:] if buffered else argv
    rclpy.init()
    node = rclpy.create_node('echo_messages')
    # Best effort receives from reliable and best-effort publishers alike.
    qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.BEST_EFFORT)
    # The callback only stamps and queues the serialized message; decoding and printing happen
    # on another thread, so that a slow print never delays the next receipt's stamp.
    pending: queue.SimpleQueue = queue.SimpleQueue()
    for type_name, topic in zip(argv[0::2], argv[1::2]):
        package, _, name = type_name.split('/')
        cls = getattr(importlib.import_module(f'{package}.msg'), name)

        def callback(data, topic=topic, cls=cls):
            pending.put((topic, time.monotonic(), data, cls))

        node.create_subscription(cls, topic, callback, qos, raw=True)

    def printer():
        while True:
            item = pending.get()
            if item is None:
                return
            topic, t, data, cls = item
            msg = to_plain(deserialize_message(data, cls))
            print(json.dumps({'topic': topic, 't': t, 'msg': msg}), flush=True)

    printing = threading.Thread(target=printer, daemon=True)
    if not buffered:
        printing.start()
    stop = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.append(True))
    print(json.dumps({'ready': True}), flush=True)
    while not stop:
        rclpy.spin_once(node, timeout_sec=0.05)
    pending.put(None)
    if buffered:
        printer()
    else:
        printing.join(timeout=10)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv[1:]))
