"""A fixed-rate loop on its own thread, with absolute deadlines.

The ``k``-th tick is due at ``t0 + k * period`` (monotonic clock), whatever happened to the
ticks before it: a late tick does not delay the next one, and ticks that are missed entirely
(the process was not scheduled for more than a period) are counted and skipped, so the phase
never drifts. rclpy timers on a multi-threaded executor were measured far less regular here.

The thread can run under the kernel's SCHED_FIFO policy, as ros2_control's controller
manager runs its loop (priority 50, on any kernel): then a busy machine's other processes
no longer delay its ticks, only the node's own threads holding the interpreter lock can.
"""

from __future__ import annotations

import os
import sys
import threading
import time

__all__ = ['FixedRateLoop', 'WARN_MISSED_SHARE', 'log_scheduling']

#: :meth:`FixedRateLoop.rate_warning` speaks when more than this share of the ticks due
#: since its last call were missed.
WARN_MISSED_SHARE = 0.1


class FixedRateLoop:
    """Calls ``tick()`` every ``period`` seconds until :meth:`stop`.

    ``priority`` (1-99) asks SCHED_FIFO at that priority for the loop's thread; 0 leaves it
    to the normal scheduler. Where the system does not permit it, the loop runs all the same
    at normal priority, and :attr:`priority_error` says why.
    """

    def __init__(self, period: float, tick, name: str = 'fixed-rate-loop',
                 priority: int = 0) -> None:
        self.period = float(period)
        self.tick = tick
        self.requested_priority = int(priority)
        self.priority = 0  # the SCHED_FIFO priority the thread runs at; 0: normal scheduling
        self.priority_error: str | None = None
        self.missed = 0
        self.ticks = 0
        self._seen = (0, 0)  # ticks and missed at the last rate_warning()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)

    def start(self) -> None:
        # A short GIL switch interval lets this thread in within ~0.5 ms even while another
        # thread runs pure Python (the default is 5 ms).
        sys.setswitchinterval(5e-4)
        self._thread.start()
        if self.requested_priority > 0:
            self._set_fifo(self.requested_priority)

    def _set_fifo(self, priority: int) -> None:
        try:  # Linux schedules threads: the thread's own id sets that thread alone
            os.sched_setscheduler(self._thread.native_id, os.SCHED_FIFO,
                                  os.sched_param(priority))
        except AttributeError:
            self.priority_error = 'this system has no SCHED_FIFO'
        except OSError as exc:
            self.priority_error = exc.strerror or str(exc)
        else:
            self.priority = priority

    def scheduling_note(self, what: str) -> str | None:
        """One line on how ``what`` (the loop, as a user knows it) is scheduled, after
        :meth:`start`: None when no priority was asked for."""
        if self.requested_priority <= 0:
            return None
        if self.priority:
            return f'{what}: SCHED_FIFO priority {self.priority}'
        return (f'{what} at normal priority: SCHED_FIFO priority {self.requested_priority} '
                f'refused ({self.priority_error}); allow it with an rtprio limit (README, '
                '"Real-time scheduling"), or set thread_priority to 0')

    def stats(self) -> dict:
        """Ticks run and missed since start, and the SCHED_FIFO priority in force."""
        return {'ticks': self.ticks, 'missed': self.missed, 'priority': self.priority}

    def rate_warning(self) -> str | None:
        """A one-line warning when more than :data:`WARN_MISSED_SHARE` of the ticks due since
        the last call were missed (the process was not scheduled in time), else None."""
        ticks, missed = self.ticks - self._seen[0], self.missed - self._seen[1]
        self._seen = (self.ticks, self.missed)
        due = ticks + missed
        if due == 0 or missed <= WARN_MISSED_SHARE * due:
            return None
        return (f'the {1.0 / self.period:g} Hz loop missed {missed} of its last {due} ticks: '
                'the machine is too busy for it (give this node a core of its own)')

    def stop(self) -> None:
        self._stop.set()
        if self._thread.is_alive() and threading.current_thread() is not self._thread:
            self._thread.join(timeout=2.0)

    def _run(self) -> None:
        t0 = time.monotonic()
        k = 0
        while not self._stop.is_set():
            k += 1
            due = t0 + k * self.period
            delay = due - time.monotonic()
            if delay > 0 and self._stop.wait(delay):
                return
            late = time.monotonic() - due
            if late >= self.period:
                skipped = int(late // self.period)
                self.missed += skipped
                k += skipped
            self.tick()
            self.ticks += 1


def log_scheduling(loop: FixedRateLoop, logger, what: str) -> None:
    """Say once, on a node's ``logger``, how its started ``loop`` is scheduled: info when it
    runs at the priority asked for, a warning when that was refused."""
    note = loop.scheduling_note(what)
    if note is not None:
        (logger.info if loop.priority else logger.warning)(note)
