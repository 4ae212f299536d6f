"""Real-time scheduling for a whole process, as real-time robot controllers use.

Under normal scheduling any other task may take the CPU for a time slice
(milliseconds) just as a message arrives or a cycle is due. SCHED_FIFO
threads are not preempted by normal ones. Every thread of the process gets
it — the agents' loop and the transport's threads that receive and send
messages, since a message waits for the slowest thread on its way — and
memory is locked, so the loop takes no page faults. Threads started later
inherit the class from the thread that starts them; on leaving, every
thread goes back to the policy the process had. Where the kernel refuses
(no permission, not Linux), `status` says so and nothing changes.
"""

from __future__ import annotations

import ctypes
import logging
import os
import resource

log = logging.getLogger(__name__)

PRIORITY = 50  # mid-range: above normal tasks, below the kernel's own real-time threads
MCL_CURRENT_AND_FUTURE = 3


def thread_ids() -> list[int]:
    return [int(tid) for tid in os.listdir("/proc/self/task")]


class RealtimeScheduling:
    """A context in which every thread of this process runs SCHED_FIFO at `priority`."""

    def __init__(self, priority: int = PRIORITY):
        self.priority = priority
        self.status = "normal"
        self._previous: dict[int, tuple[int, os.sched_param]] = {}
        self._locked = False

    def __enter__(self) -> RealtimeScheduling:
        try:
            for tid in thread_ids():
                try:
                    previous = (os.sched_getscheduler(tid), os.sched_getparam(tid))
                    os.sched_setscheduler(tid, os.SCHED_FIFO, os.sched_param(self.priority))
                except ProcessLookupError:  # the thread ended meanwhile
                    continue
                self._previous[tid] = previous
        except (AttributeError, OSError) as exc:
            self._restore(started_inside=False)
            self.status = f"normal (real-time scheduling refused: {exc})"
            log.warning("realtime: %s", self.status)
            return self
        self.status = f"SCHED_FIFO {self.priority}"
        why_not = self._lock_memory()
        if why_not:
            self.status += f" (memory not locked: {why_not})"
            log.warning("realtime: %s", self.status)
        return self

    def _lock_memory(self) -> str | None:
        """Lock present and future pages; None if locked, else why not. Only where the lock is
        unbounded (root, or no RLIMIT_MEMLOCK): under a finite limit, future allocations past it
        would fail in the middle of the loop."""
        soft, _ = resource.getrlimit(resource.RLIMIT_MEMLOCK)
        if os.geteuid() != 0 and soft != resource.RLIM_INFINITY:
            return f"RLIMIT_MEMLOCK is {soft} bytes"
        libc = ctypes.CDLL(None, use_errno=True)
        self._locked = libc.mlockall(MCL_CURRENT_AND_FUTURE) == 0
        return None if self._locked else os.strerror(ctypes.get_errno())

    def __exit__(self, *exc_info) -> None:
        self._restore(started_inside=True)
        if self._locked:
            ctypes.CDLL(None).munlockall()
            self._locked = False

    def _restore(self, started_inside: bool) -> None:
        """Every changed thread back to its policy; with started_inside, threads started in the
        context (which inherited SCHED_FIFO) to the policy the process had."""
        if not self._previous:
            return
        default = self._previous.get(os.getpid(), next(iter(self._previous.values())))
        for tid in (set(thread_ids()) if started_inside else set()) | set(self._previous):
            policy, param = self._previous.get(tid, default)
            try:
                os.sched_setscheduler(tid, policy, param)
            except OSError:  # the thread has ended
                pass
        self._previous.clear()
