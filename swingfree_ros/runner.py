"""What every node and script shares: the Jazzy ``main()`` (init, build, spin, clean shutdown)
and waiting on messages with a deadline."""

from __future__ import annotations

import gc
import os
import signal
import sys
import threading
import time
import traceback

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.signals import SignalHandlerOptions
from threadpoolctl import threadpool_info, threadpool_limits

__all__ = ['run_node', 'spin_until', 'UnexpectedErrors', 'single_threaded_blas']


def single_threaded_blas() -> int:
    """Limit every BLAS loaded in this process (numpy's and scipy's OpenBLAS) to one thread;
    the largest thread count left (1, or 0 when none is loaded).

    A node's linear algebra is on matrices of a few rows (the swing filter's, each tick). A
    BLAS that splits such a product over its threads gains nothing, and the caller spin-waits
    for the workers: with two planners and two simulators filling a 2-core machine the
    planners' streams missed 13.6% of their ticks with BLAS on every core, 0.9% on one thread
    (``bench/stream_priority.py``, docs/benchmarks.md).
    """
    threadpool_limits(limits=1, user_api='blas')  # those loaded already
    os.environ['OPENBLAS_NUM_THREADS'] = '1'  # and one loaded later reads it when it loads
    return max((info['num_threads'] for info in threadpool_info()
                if info['user_api'] == 'blas'), default=0)


def run_node(make_node, name: str, args: list[str] | None = None,
             fatal: tuple[type[BaseException], ...] = ()) -> int:
    """Spin the node ``make_node()`` until SIGINT, SIGTERM or shutdown; exit status 0.

    An exception of a ``fatal`` type while building the node (a bad parameter or file) is
    printed as one line, ``<name>: error: ...``, with exit status 2.

    The signals are ours, not rclpy's: rclpy's handler shuts the context down at once, while
    the node's own threads (setpoint stream, mocap intake, simulation loop) may still be
    publishing, and a publish on a dead context raises in them (or left the executor waiting
    forever). Here a signal only asks the spin loop to end; then the node stops its threads
    and finishes its log, and only after that is the context shut down.
    """
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    single_threaded_blas()  # before the node's threads start
    try:
        node = make_node()
    except fatal as exc:
        print(f'{name}: error: {exc}', file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    stop = threading.Event()
    previous = {sig: signal.signal(sig, lambda *_: stop.set())
                for sig in (signal.SIGINT, signal.SIGTERM)}
    # A full garbage collection scans every object alive since start-up (imports, numpy,
    # rclpy): 10-26 ms measured here, all of it holding the interpreter lock, long enough to
    # delay a 20 ms setpoint tick. Frozen objects are never scanned again.
    gc.freeze()
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        while not stop.is_set() and rclpy.ok():
            executor.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        executor.remove_node(node)
        node.destroy_node()
        executor.shutdown(timeout_sec=1.0)
        rclpy.try_shutdown()
    return 0


def spin_until(node, predicate, timeout: float, poll: float = 0.01) -> bool:
    """Spin ``node`` (or each of a sequence of nodes in turn, so that none leaves its
    messages unread while another is waited on) until ``predicate()`` holds or ``timeout``
    [s] passes; its last value.

    For scripts and tests that wait on messages with a deadline instead of a fixed sleep.
    """
    nodes = list(node) if isinstance(node, (list, tuple)) else [node]
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        for each in nodes:
            rclpy.spin_once(each, timeout_sec=poll / len(nodes))
    return bool(predicate())


class UnexpectedErrors:
    """Logs an error that is a bug, with its traceback the first time it is seen, then as one
    throttled line: a node that goes on after an error must still say where it broke."""

    def __init__(self, logger) -> None:
        self.logger = logger
        self._seen: set[tuple[str, str, str]] = set()

    def log(self, where: str, exc: BaseException) -> None:
        key = (where, type(exc).__name__, str(exc).splitlines()[0] if str(exc) else '')
        if key in self._seen:
            self.logger.error(f'{where} failed again: {exc!r}', throttle_duration_sec=5.0)
            return
        self._seen.add(key)
        trace = ''.join(traceback.format_exception(exc))
        self.logger.error(f'{where} failed unexpectedly (the node goes on): {trace}')
