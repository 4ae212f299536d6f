"""A system of agents run in one process, lock-stepped with simulation time.

Each cycle every active agent whose period has come ticks (in the order
given), then the bus delivers what they published, then the simulated worlds
(if any) advance by one cycle. Nothing depends on the wall clock, so the
same system run twice writes the same log.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from .agent import Agent
from .lifecycle import State
from .messages import new_session
from .runlog import PAYLOAD_LIMIT, RunLog
from .transport import InProcessBus


class System:
    def __init__(
        self,
        agents: list[Agent],
        cycle: float = 0.001,
        log_path: str | Path | None = None,
        worlds: Sequence = (),
        log_messages: bool = True,
        payload_limit: int = PAYLOAD_LIMIT,
    ):
        """`payload_limit`: the largest message body the log keeps whole (see RunLog)."""
        names = [a.name for a in agents]
        if len(set(names)) != len(names):
            raise ValueError(f"agent names must be unique, got {names}")
        for a in agents:
            ratio = a.period / cycle
            if abs(ratio - round(ratio)) > 1e-9 or ratio < 1:
                raise ValueError(f"agent {a.name}: period {a.period} s is not a multiple of the cycle {cycle} s")
        self.agents = {a.name: a for a in agents}
        self.cycle = cycle
        self.worlds = list(worlds)  # anything with step(dt): the agents' shared simulation
        self.bus = InProcessBus()
        self.log = RunLog(log_path, payload_limit=payload_limit, messages=log_messages)
        self.now = 0.0
        self._cycles = 0
        self._stopped: set[str] = set()
        for a in agents:
            a.attach(self.bus, self.log, clock=lambda: self.now)  # what is delivered is checked at the cycle's time

    def start(self) -> None:
        for a in self.agents.values():
            a.transition("configure")
        for a in self.agents.values():
            a.transition("activate")

    def stop(self) -> None:
        for a in self.agents.values():
            if a.state is not State.FINALIZED:
                a.transition("shutdown")
        self.log.close()

    def kill(self, name: str) -> None:
        """Stop an agent dead: no more ticks, no heartbeats, no goodbye."""
        self._stopped.add(name)
        self.log.write("killed", self.now, agent=name)

    def restart(self, agent: Agent) -> None:
        """Replace the (killed) agent of that name by `agent`, a fresh one in a new session, as a restarted
        process would be: it starts from its first behaviour and knows only what it senses and is told."""
        old = self.agents[agent.name]
        self.bus.unsubscribe(old.receive)
        agent.session = new_session()
        agent.ctx.now = self.now
        agent.attach(self.bus, self.log, clock=lambda: self.now)
        self.agents[agent.name] = agent
        self._stopped.discard(agent.name)
        self.log.write("restarted", self.now, agent=agent.name, session=agent.session)
        agent.transition("configure")
        agent.transition("activate")

    def snapshot(self) -> dict[str, dict]:
        """Every agent's state snapshot: in-process, the state query is a direct call."""
        return {name: agent.snapshot() for name, agent in self.agents.items()}

    def run(self, duration: float, until=None) -> float:
        """Advance by duration (or until until(system) is true); returns the time."""
        end = self._cycles + int(round(duration / self.cycle))
        ticking = [(name, agent, int(round(agent.period / self.cycle))) for name, agent in self.agents.items()]
        while self._cycles < end:
            self.now = self._cycles * self.cycle
            for name, agent, every in ticking:
                if self._cycles % every == 0 and name not in self._stopped:
                    agent.tick(self.now)
            self.bus.deliver()
            for world in self.worlds:
                world.step(self.cycle)
            self._cycles += 1
            if until is not None and until(self):
                break
        self.now = self._cycles * self.cycle
        return self.now
