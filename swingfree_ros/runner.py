"""What every node and script shares: the Jazzy ``main()`` (init, build, spin, clean shutdown)
and waiting on messages with a deadline."""

from __future__ import annotations

import gc
import sys
import time

import rclpy
from rclpy.executors import ExternalShutdownException

__all__ = ['run_node', 'spin_until']


def run_node(make_node, name: str, args: list[str] | None = None,
             fatal: tuple[type[BaseException], ...] = ()) -> int:
    """Spin the node ``make_node()`` until Ctrl-C or shutdown; exit status 0.

    An exception of a ``fatal`` type while building the node (a bad parameter or file) is
    printed as one line, ``<name>: error: ...``, with exit status 2.
    """
    rclpy.init(args=args)  # returns None on Jazzy: no `with rclpy.init()`
    try:
        node = make_node()
    except fatal as exc:
        print(f'{name}: error: {exc}', file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    # A full garbage collection scans every object alive since start-up (imports, numpy,
    # rclpy): 10-26 ms measured here, all of it holding the interpreter lock, long enough to
    # delay a 20 ms setpoint tick. Frozen objects are never scanned again.
    gc.freeze()
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except RuntimeError:
        # Ctrl-C can land while the executor takes a message; rclpy then fails inside
        # take_message because the context is already shut down. Only that case is a clean
        # exit; any other runtime error is real.
        if rclpy.ok():
            raise
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


def spin_until(node, predicate, timeout: float, poll: float = 0.01) -> bool:
    """Spin ``node`` until ``predicate()`` holds or ``timeout`` [s] passes; its last value.

    For scripts and tests that wait on messages with a deadline instead of a fixed sleep.
    """
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        rclpy.spin_once(node, timeout_sec=poll)
    return bool(predicate())
