"""Running agents against the wall clock (one process of a distributed system).

The loop: deliver what arrived, tick each agent whose period has come,
advance the process's simulated world (if any) by one cycle, wait for the
next cycle. Agents see the host's clock (time.time()), so stamps from
different processes compare. Lateness of every cycle is recorded, so the
loop's jitter can be reported.

The wait sleeps until SPIN before the due time and spins (yielding) from
there: a sleep overshoots by tens to hundreds of microseconds, a spin does
not. The objects built before the loop are frozen out of the garbage
collector, so a collection in the loop scans only what the loop allocated.
With ``realtime_priority`` the loop asks the kernel for a real-time
scheduling class (SCHED_FIFO) and locks its memory, as real-time robot
controllers do; where that is not permitted it says so and runs as before.
"""

from __future__ import annotations

import gc
import os
import sys
import time
from collections.abc import Sequence

import numpy as np

from .agent import Agent
from .runlog import RunLog


SPIN = 0.0002  # s before each due time spent spinning rather than sleeping


class RealtimeRunner:
    def __init__(self, agents: list[Agent], transport, cycle: float = 0.001, log: RunLog | None = None,
                 worlds: Sequence = (), realtime_priority: bool = False):
        self.agents, self.transport, self.cycle = agents, transport, cycle
        self.realtime_priority = realtime_priority
        self.scheduling = "normal"
        self.worlds = list(worlds)
        self.log = log or RunLog()
        self.lateness: list[float] = []
        self._stop = False
        for a in agents:
            a.attach(transport, self.log)

    def start(self) -> None:
        for a in self.agents:
            a.ctx.now = time.time()  # start-up grace for watched peers counts from here
            a.transition("configure")
            a.transition("activate")

    def stop(self) -> None:
        self._stop = True

    def run(self, duration: float, until=None) -> None:
        """Run for duration seconds, or until until(runner) is true, or stop()."""
        previous = self._raise_priority() if self.realtime_priority else None
        gc.collect()
        gc.freeze()
        t0 = time.perf_counter()
        n = 0
        while not self._stop and n * self.cycle < duration:
            due = t0 + n * self.cycle
            while (wait := due - time.perf_counter()) > 0:
                time.sleep(wait - SPIN if wait > SPIN else 0)
            self.lateness.append(time.perf_counter() - due)
            self.transport.deliver()
            now = time.time()  # one clock for every process on the host
            for a in self.agents:
                if n % max(1, int(round(a.period / self.cycle))) == 0:
                    a.tick(now)
            for world in self.worlds:
                world.step(self.cycle)
            n += 1
            if until is not None and until(self):
                break
        gc.unfreeze()
        if previous is not None:
            os.sched_setscheduler(0, *previous)

    def _raise_priority(self):
        """SCHED_FIFO at priority 50 and locked memory; the previous policy, or
        None where the kernel refuses (no permission, not Linux)."""
        try:
            previous = (os.sched_getscheduler(0), os.sched_getparam(0))
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(50))
        except (AttributeError, PermissionError, OSError) as exc:
            self.scheduling = f"normal (real-time scheduling refused: {exc})"
            print(f"realtime: {self.scheduling}", file=sys.stderr)
            return None
        self.scheduling = "SCHED_FIFO 50"
        try:
            import ctypes

            ctypes.CDLL(None).mlockall(3)   # MCL_CURRENT | MCL_FUTURE: no page faults in the loop
        except (OSError, AttributeError):
            pass
        return previous

    def jitter(self) -> dict:
        late = np.array(self.lateness[10:]) if len(self.lateness) > 10 else np.array(self.lateness)
        return {"cycles": int(late.size), "p99_ms": float(np.percentile(late, 99) * 1e3),
                "max_ms": float(late.max() * 1e3)} if late.size else {"cycles": 0}
