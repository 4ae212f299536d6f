"""Running agents against the wall clock (one process of a distributed system).

The loop: deliver what arrived, tick each agent whose period has come,
advance the process's simulated world (if any) by one cycle, wait for the
next cycle. Agents see the host's clock (time.time()), so stamps from
different processes compare. Lateness of every cycle is recorded, so the
loop's jitter can be reported. A loop that overran (a cycle started a whole
period or more late) skips the periods it missed rather than running them
back to back, counts them, logs the overrun (at most once a second, but a
stall of STALL_LOGGED_AT or more at once, as when the process was stopped) and
tells its agents how long they stalled (so that a stall is not taken for
their peers' silence: see Agent.stalled);
messages a full inbox or the per-sender rate limit let go (a flood; see
zenoh_transport) are logged the same way, with the ten senders refused most.

The wait sleeps until SPIN before the due time and spins (yielding) from
there: a sleep overshoots by tens to hundreds of microseconds, a spin does
not. The objects built before the loop are frozen out of the garbage
collector, so a collection in the loop scans only what the loop allocated.
With ``realtime_priority`` the process runs under SCHED_FIFO with its
memory locked while the loop runs (see scheduling); with ``wake_latency_us``
the CPUs' wake-up latency is held down (see wake_latency), so messages from
other processes wake it at once. Where the kernel refuses either, the
runner says so and runs as before.

With ``time_scale`` s the agents' clock runs at s times the wall clock
(their time is s·time.time(), the same in every process of a system) and
each cycle takes cycle/s of wall time: with s < 1 a simulated world that
cannot step in real time still advances one cycle per cycle of the agents;
with s > 1 (at most MAX_TIME_SCALE) one that steps much faster than real
time — a kinematic one — runs ahead of the wall clock, and every deadline
shrinks in wall time by s. Received stamps are checked against the same
scaled clock.
With ``worlds_keep_time`` the worlds also step the cycles an overrun
skipped (at most CATCH_UP_CYCLES at once), so their time keeps up with the
agents' clock — which agents in other processes read — instead of falling
behind it by every overrun.
"""

from __future__ import annotations

import contextlib
import gc
import time
from collections.abc import Sequence

import numpy as np

from .agent import Agent
from .runlog import RunLog
from .scheduling import RealtimeScheduling
from .wake_latency import WakeLatency


SPIN = 0.0002  # s before each due time spent spinning rather than sleeping
OVERRUN_LOG_PERIOD = 1.0  # s between log entries about overruns
STALL_LOGGED_AT = 0.1  # s late: a stall this long is logged at once (a deadline is 0.25 s), whatever the period
CATCH_UP_CYCLES = 50  # most skipped cycles a world steps at once to keep up (worlds_keep_time)
MAX_TIME_SCALE = 100.0  # the fastest clock: a 0.1 s control period then takes 1 ms of wall time, about what
# one process's deliver and ticks take; beyond it every cycle would overrun


class RealtimeRunner:
    def __init__(
        self,
        agents: list[Agent],
        transport,
        cycle: float = 0.001,
        log: RunLog | None = None,
        worlds: Sequence = (),
        realtime_priority: bool = False,
        wake_latency_us: int | None = None,
        time_scale: float = 1.0,
        worlds_keep_time: bool = False,
    ):
        if not 0 < cycle < float("inf"):
            raise ValueError(f"the cycle must be a positive number of seconds, got {cycle}")
        if not 0 < time_scale <= MAX_TIME_SCALE:
            raise ValueError(f"the time scale must be in (0, {MAX_TIME_SCALE:g}], got {time_scale}")
        self.time_scale = time_scale
        self.worlds_keep_time = worlds_keep_time
        self.caught_up = 0  # skipped cycles the worlds stepped anyway (worlds_keep_time)
        for a in agents:
            ratio = a.period / cycle
            if ratio < 1 - 1e-9 or abs(ratio - round(ratio)) > 1e-9:
                raise ValueError(f"agent {a.name}: period {a.period} s is not a multiple of the cycle {cycle} s")
        self.agents, self.transport, self.cycle = agents, transport, cycle
        self.realtime = RealtimeScheduling() if realtime_priority else None
        self.wake_latency = None if wake_latency_us is None else WakeLatency(wake_latency_us)
        self.worlds = list(worlds)
        self.log = log or RunLog()
        self.lateness: list[float] = []
        self.skipped = 0  # cycles skipped after overruns
        self._unlogged = (0, 0.0)  # skipped cycles and the worst lateness since the last overrun entry
        self._logged_at = float("-inf")
        self._drops_logged, self._drops_at = 0, float("-inf")
        self._stop = False
        for a in agents:
            a.attach(transport, self.log, clock=self.clock)

    def clock(self) -> float:
        """The agents' time: the host's clock (one for every process on the host), scaled."""
        return self.time_scale * time.time()

    def start(self) -> None:
        for a in self.agents:
            a.ctx.now = self.clock()  # start-up grace for watched peers counts from here
            a.transition("configure")
            a.transition("activate")

    def stop(self) -> None:
        self._stop = True

    def run(self, duration: float, until=None) -> None:
        """Run for duration seconds, or until until(runner) is true, or stop()."""
        with self.realtime or contextlib.nullcontext(), self.wake_latency or contextlib.nullcontext():
            self.log.write(
                "runner",
                self.clock(),
                agents=[a.name for a in self.agents],
                scheduling=self.scheduling,
                wake_latency="default" if self.wake_latency is None else self.wake_latency.status,
            )
            self._loop(duration, until)

    @property
    def scheduling(self) -> str:
        return "normal" if self.realtime is None else self.realtime.status

    def _loop(self, duration: float, until) -> None:
        gc.collect()
        gc.freeze()
        try:
            self._cycles(duration, until)
        finally:
            gc.unfreeze()

    def _cycles(self, duration: float, until) -> None:
        t0 = time.perf_counter()
        period = self.cycle / self.time_scale  # wall seconds per cycle
        n = 0
        while not self._stop and n * self.cycle < duration:
            due = t0 + n * period
            while (wait := due - time.perf_counter()) > 0:
                time.sleep(wait - SPIN if wait > SPIN else 0)
            late = time.perf_counter() - due
            if late >= period:
                missed = int(late // period)
                self._overran(missed, late)
                n += missed
                if n * self.cycle >= duration:
                    break
                due += missed * period
                self._catch_up(missed)
                for a in self.agents:
                    a.stalled(self.clock(), late * self.time_scale)
            self.lateness.append(time.perf_counter() - due)
            self.transport.deliver()
            now = self.clock()
            self._report_drops(now)
            for a in self.agents:
                if n % max(1, int(round(a.period / self.cycle))) == 0:
                    a.tick(now)
            for world in self.worlds:
                world.step(self.cycle)
            n += 1
            if until is not None and until(self):
                break

    def _catch_up(self, missed: int) -> None:
        """With worlds_keep_time, step the worlds through the cycles just skipped (in one call)."""
        if not self.worlds_keep_time or not self.worlds:
            return
        cycles = min(missed, CATCH_UP_CYCLES)
        for world in self.worlds:
            world.step(cycles * self.cycle)
        self.caught_up += cycles

    def _report_drops(self, now: float) -> None:
        """Log what a full inbox or the per-sender rate limit let go (a flood), at most once a second,
        with the count and, for the rate limit, each sender's share."""
        dropped = getattr(self.transport, "dropped", 0)
        if dropped > self._drops_logged and now - self._drops_at >= OVERRUN_LOG_PERIOD:
            refused = self.transport.refused() if hasattr(self.transport, "refused") else {}
            self.log.write(
                "dropped",
                now,
                agents=[a.name for a in self.agents],
                messages=dropped - self._drops_logged,
                total=dropped,
                rate_limited=dict(sorted(refused.items(), key=lambda kv: -kv[1])[:10]),
            )
            self._drops_logged, self._drops_at = dropped, now

    def _overran(self, missed: int, late: float) -> None:
        self.skipped += missed
        count, worst = self._unlogged
        self._unlogged = (count + missed, max(worst, late))
        now = self.clock()
        if now - self._logged_at >= OVERRUN_LOG_PERIOD or late >= STALL_LOGGED_AT:
            self.log.write(
                "overrun",
                now,
                agents=[a.name for a in self.agents],
                skipped=self._unlogged[0],
                worst_ms=round(self._unlogged[1] * 1e3, 3),
            )
            self._unlogged, self._logged_at = (0, 0.0), now

    def jitter(self) -> dict:
        late = np.array(self.lateness[10:]) if len(self.lateness) > 10 else np.array(self.lateness)
        return (
            {
                "cycles": int(late.size),
                "p99_ms": float(np.percentile(late, 99) * 1e3),
                "max_ms": float(late.max() * 1e3),
                "skipped": self.skipped,
            }
            if late.size
            else {"cycles": 0}
        )
