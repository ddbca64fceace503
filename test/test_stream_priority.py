"""The fixed-rate loop's SCHED_FIFO priority: set on its own thread alone where the system
permits it, and where it does not, a loop at normal priority that says why."""

import json
import os
import subprocess
import sys
import time

import pytest
from scheduling import fifo_permitted, fifo_threads

from swingfree_ros.stream import FixedRateLoop


def started(priority: int) -> tuple[FixedRateLoop, list]:
    ticks: list[float] = []
    loop = FixedRateLoop(0.01, lambda: ticks.append(time.monotonic()), priority=priority)
    loop.start()
    deadline = time.monotonic() + 5.0
    while len(ticks) < 5 and time.monotonic() < deadline:
        time.sleep(0.01)
    return loop, ticks


def policy(loop: FixedRateLoop) -> tuple[int, int]:
    tid = loop._thread.native_id
    return os.sched_getscheduler(tid), os.sched_getparam(tid).sched_priority


def test_priority_zero_leaves_the_thread_to_the_normal_scheduler():
    loop, ticks = started(0)
    try:
        assert len(ticks) >= 5
        assert policy(loop) == (os.SCHED_OTHER, 0)
        assert loop.priority == 0 and loop.priority_error is None
        assert loop.scheduling_note('stream') is None
    finally:
        loop.stop()


@pytest.mark.parametrize('priority', [1, 50, 99])
def test_a_priority_puts_the_loop_thread_alone_under_sched_fifo(priority):
    loop, ticks = started(priority)
    try:
        assert len(ticks) >= 5
        assert os.sched_getscheduler(0) == os.SCHED_OTHER  # the starting thread is unchanged
        if fifo_permitted(priority):
            assert policy(loop) == (os.SCHED_FIFO, priority)
            assert fifo_threads(os.getpid()) == [priority]  # that thread and no other
            assert loop.priority == priority and loop.priority_error is None
            assert loop.scheduling_note('setpoint stream') == \
                f'setpoint stream: SCHED_FIFO priority {priority}'
        else:
            assert policy(loop) == (os.SCHED_OTHER, 0)
            assert loop.priority == 0 and 'not permitted' in loop.priority_error
    finally:
        loop.stop()


REFUSED = """
import json, os, resource, time
from swingfree_ros.stream import FixedRateLoop  # while the interpreter's files are readable
resource.setrlimit(resource.RLIMIT_RTPRIO, (0, 0))
os.setgid(65534)
os.setuid(65534)  # nobody: no CAP_SYS_NICE left, and no rtprio allowance
ticks = []
loop = FixedRateLoop(0.01, lambda: ticks.append(1), priority=50)
loop.start()
deadline = time.monotonic() + 5.0
while len(ticks) < 5 and time.monotonic() < deadline:
    time.sleep(0.01)
loop.stop()
print(json.dumps({'ticks': len(ticks), 'priority': loop.priority,
                  'note': loop.scheduling_note('setpoint stream')}))
"""


@pytest.mark.skipif(os.geteuid() != 0, reason='needs root to become an unprivileged user')
def test_where_fifo_is_refused_the_loop_ticks_at_normal_priority_and_says_how_to_allow_it():
    out = subprocess.run([sys.executable, '-c', REFUSED], capture_output=True, text=True,
                         timeout=60)
    assert out.returncode == 0, out.stderr
    result = json.loads(out.stdout)
    assert result['ticks'] >= 5 and result['priority'] == 0
    assert result['note'] == (
        'setpoint stream at normal priority: SCHED_FIFO priority 50 refused (Operation not '
        'permitted); allow it with an rtprio limit (README, "Real-time scheduling"), or set '
        'thread_priority to 0')
