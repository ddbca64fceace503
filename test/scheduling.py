"""What the kernel lets a process ask of its scheduler, and what its threads were given."""

import os
import resource

CAP_SYS_NICE = 23  # linux/capability.h


def fifo_permitted(priority: int) -> bool:
    """Whether this process may put a thread under SCHED_FIFO at ``priority``: the kernel's
    own rule (sched(7)), CAP_SYS_NICE or an RLIMIT_RTPRIO of at least ``priority``."""
    with open('/proc/self/status') as status:
        caps = next(int(line.split()[1], 16) for line in status if line.startswith('CapEff:'))
    return bool(caps >> CAP_SYS_NICE & 1) or \
        resource.getrlimit(resource.RLIMIT_RTPRIO)[0] >= priority


def fifo_threads(pid: int) -> list[int]:
    """The SCHED_FIFO priorities of the threads of process ``pid``, one per such thread."""
    out = []
    for tid in sorted(int(t) for t in os.listdir(f'/proc/{pid}/task')):
        try:
            if os.sched_getscheduler(tid) == os.SCHED_FIFO:
                out.append(os.sched_getparam(tid).sched_priority)
        except ProcessLookupError:  # the thread ended meanwhile
            continue
    return out
