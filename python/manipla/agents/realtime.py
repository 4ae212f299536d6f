"""Running agents against the wall clock (one process of a distributed system).

The loop: deliver what arrived, tick each agent whose period has come,
sleep to the next cycle. Agents see the host's clock (time.time()), so
stamps from different processes compare. Lateness of every cycle is recorded, so the loop's
jitter can be reported.
"""

from __future__ import annotations

import time

import numpy as np

from .agent import Agent
from .runlog import RunLog


class RealtimeRunner:
    def __init__(self, agents: list[Agent], transport, cycle: float = 0.001, log: RunLog | None = None):
        self.agents, self.transport, self.cycle = agents, transport, cycle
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

    def run(self, duration: float) -> None:
        t0 = time.perf_counter()
        n = 0
        while not self._stop and n * self.cycle < duration:
            due = t0 + n * self.cycle
            while (wait := due - time.perf_counter()) > 0:
                time.sleep(min(wait, 0.0005) if wait > 0.0002 else 0)
            self.lateness.append(time.perf_counter() - due)
            self.transport.deliver()
            now = time.time()  # one clock for every process on the host
            for a in self.agents:
                if n % max(1, int(round(a.period / self.cycle))) == 0:
                    a.tick(now)
            n += 1

    def jitter(self) -> dict:
        late = np.array(self.lateness[10:]) if len(self.lateness) > 10 else np.array(self.lateness)
        return {"cycles": int(late.size), "p99_ms": float(np.percentile(late, 99) * 1e3),
                "max_ms": float(late.max() * 1e3)} if late.size else {"cycles": 0}
