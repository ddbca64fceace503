"""Shared fixtures. Node tests get their own ROS_DOMAIN_ID per test session."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
PARAMS = REPO / 'params'


@pytest.fixture(scope='session')
def repo() -> Path:
    return REPO


@pytest.fixture(scope='session')
def python() -> str:
    return sys.executable


@pytest.fixture(scope='module')
def ros():
    """rclpy initialized for the test-side nodes of one test module; at its end, any node
    process a failed test left running is stopped, so that it cannot load the machine (or
    talk on the domain) through the rest of the run."""
    import rclpy  # only node tests need it
    from ros_harness import stop_leftovers
    rclpy.init()
    yield
    stop_leftovers()
    rclpy.try_shutdown()


def pytest_configure(config):
    # One domain per test run (pid-derived, within the 0..101 range Fast DDS allows on Linux)
    # so concurrent runs on one machine never see each other's nodes.
    os.environ.setdefault('ROS_DOMAIN_ID', str(1 + os.getpid() % 100))
    # The tests kill nodes with SIGKILL. A Fast DDS peer killed that way can leave its
    # shared-memory segments inconsistent, and a process that touches them later can crash
    # (the test process did, once, in Node.destroy_node; ros2/launch_ros#562 and
    # ros2/system_tests#605 turn shared memory off in ROS 2's own tests for this). So the
    # test run's processes talk over UDP on loopback: still Fast DDS, without the segments.
    os.environ.setdefault('FASTDDS_BUILTIN_TRANSPORTS', 'UDPv4')


@pytest.fixture(scope='session', autouse=True)
def compiled_solvers():
    """The planner's solvers compiled (and cached on disk) once, before any test starts a
    node: a node compiling them itself would spend its readiness deadline on it."""
    from swingfree_core.planning.greedy import GreedyPlanner
    from swingfree_core.planning.value import ValueFunction
    # With a settle and the minimum-time approach, the warm-up compiles all a node's does
    # (signatures the core's own tests need not all call).
    GreedyPlanner(ValueFunction([-1.0, -1.0, -1.0, -1.0]), settle_s=1.2,
                  min_time_s=12.0).warm_up()


def pytest_collection_modifyitems(config, items):
    """A test that talks DDS must be marked ``serial``: `make test` runs the unmarked ones
    in parallel, and a node beside a busy worker misses ticks that its test counts."""
    for item in items:
        module = getattr(item, 'module', None)
        imported = vars(module) if module is not None else {}
        talks_dds = 'ros' in getattr(item, 'fixturenames', ()) or \
            any(name in imported for name in ('rclpy', 'NodeProcess'))
        if talks_dds and item.get_closest_marker('serial') is None:
            raise pytest.UsageError(
                f'{item.nodeid} starts ROS nodes or DDS participants: mark its module with '
                '`pytestmark = pytest.mark.serial`')
