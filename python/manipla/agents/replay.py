"""A run log read back: its timeline, and one agent's inputs fed again to a fresh kernel.

An in-process run is lock-stepped: what is published in cycle n reaches its
subscribers before cycle n+1, in publish order. The log holds every message
in that order with its encoded envelope, and (first) the system file the
run was built from. So an agent whose only inputs are messages — an MP, an
ECP, a UI — can be built again and fed exactly what it received, cycle by
cycle; if its kernel is deterministic it publishes the same bytes. EDPs and
VSPs read the simulated world as well, which the log does not hold: they
are not replayed. A process of a run over Zenoh runs on the wall clock and
messages arrive between its cycles, so the messages logged by their
senders do not say in what order, or against which clock, an agent took
them; such a process records its agents' inputs in its own log instead
(Agent.record_inputs: each message as it arrived, liveliness losses and
stalls, with the time of every tick), and an agent is replayed from that.
A wall-clock log without that record is refused at once.

The last logged cycle is left out of the comparison: a log cut short by a
crash may hold only part of it.
"""

from __future__ import annotations

import base64
from collections import defaultdict
from dataclasses import dataclass, field

from .agent import Role
from .launcher import build_agent, cycle_of
from .systemfile import normalise
from .runlog import LogFile, RunLog
from .transport import InProcessBus, matches


def _line(e: dict) -> str | None:
    kind = e["kind"]
    if kind == "system":
        return f"system of {len(e['spec']['agents'])} agents: " + ", ".join(a["name"] for a in e["spec"]["agents"])
    if kind == "lifecycle":
        return f"{e['agent']}: {e['transition']} ({e['before']} → {e['after']})"
    if kind == "switch":
        return f"{e['agent']}: behaviour {e['before']} → {e['after']}"
    if kind == "fault":
        return f"FAULT {e['agent']}: " + (f"lost {e['peer']}: " if "peer" in e else "") + e["reason"]
    if kind == "rejected":
        more = f" (and {e['repeated']} more like it since the last such entry)" if e.get("repeated") else ""
        return f"{e['agent']} rejected a message: {e['reason']}{more}"
    if kind == "note":
        return f"{e['agent']} says: {e['text'].strip()}"
    if kind in ("killed", "departed"):
        return f"{e['agent']}: {kind}" + (f" ({e['peer']})" if "peer" in e else "")
    if kind == "message":
        return f"{e['sender']} → {e['topic']} #{e['seq']} {e['type']}"
    if kind == "dropped":
        limited = ", ".join(f"{sender} {count}" for sender, count in e.get("rate_limited", {}).items())
        return (
            f"inbox of {', '.join(e['agents'])} full or rate-limited: {e['messages']} message(s) dropped "
            f"({e['total']} in all)" + (f"; over the rate limit: {limited}" if limited else "")
        )
    if kind == "overrun":
        return (
            f"loop of {', '.join(e['agents'])} overran: {e['skipped']} cycle(s) skipped, up to {e['worst_ms']} ms late"
        )
    if kind == "runner":
        return f"wall-clock loop ({', '.join(e['agents'])}): {e['scheduling']}, wake latency {e['wake_latency']}"
    return None


def timeline(log: LogFile, agent: str | None = None, messages: bool = False) -> list[str]:
    """One line per event (messages only if asked), then message counts and the log's problems."""
    lines: list[str] = []
    counts: defaultdict[tuple[str, str], int] = defaultdict(int)
    for e in log.entries:
        if agent is not None and agent not in (e.get("agent"), e.get("sender")):
            continue
        if e["kind"] == "message":
            counts[(e["sender"], e["topic"])] += 1
            if not messages:
                continue
        text = _line(e)
        if text is not None:
            lines.append(f"{e['t']:10.3f} s  {text}")
    if counts:
        lines.append("messages:")
        lines += [f"  {s} → {t} ×{n}" for (s, t), n in sorted(counts.items())]
    return lines + [f"problem: {p}" for p in log.problems]


class _ReplayBus(InProcessBus):
    """The in-process bus, but what the agent publishes is kept for comparison, not delivered:
    its logged messages are fed back in their logged place instead."""

    def __init__(self):
        super().__init__()
        self.outputs: list[tuple[str, bytes]] = []

    def publish(self, topic: str, data: bytes, sender: str = "") -> None:
        self.outputs.append((topic, data))

    def inject(self, topic: str, data: bytes) -> None:
        self._pending.append((topic, data))


@dataclass
class Replay:
    agent: str
    compared: int = 0
    mismatch: str | None = None  # the first difference, if any
    unlogged_inputs: list[str] = field(default_factory=list)  # inputs too big to have been logged

    @property
    def identical(self) -> bool:
        return self.mismatch is None and not self.unlogged_inputs


def _system(log: LogFile, data: dict | None) -> dict:
    if data is not None:
        return data
    header = next((e for e in log.entries if e["kind"] == "system"), None)
    if header is None:
        raise ValueError("the log does not say which system it ran (no 'system' entry); give the system file")
    return header["spec"]


def replay(log: LogFile, name: str, data: dict | None = None) -> Replay:
    """Feed agent `name` of the logged run its logged inputs again; compare what it publishes."""
    wall_clock = any(e["kind"] == "runner" for e in log.entries)
    recorded = next((e for e in log.entries if e["kind"] == "recording" and e["agent"] == name), None)
    unrecorded = wall_clock and recorded is None
    if unrecorded and data is None and not any(e["kind"] == "system" for e in log.entries):
        raise ValueError(
            f"this log was written by a process on the wall clock (a run over Zenoh) that did not "
            f"record {name}'s inputs: its messages arrived between cycles, in an order no other log "
            "holds; replay --check needs that process's own log (it records its agents' inputs), "
            "or the log of an in-process run, which is lock-stepped"
        )
    data = normalise(_system(log, data), "the logged system")
    spec = next((s for s in data["agents"] if s["name"] == name), None)
    if spec is None:
        raise ValueError(
            f"no agent {name!r} in the logged system; agents: {', '.join(s['name'] for s in data['agents'])}"
        )
    if spec["role"] in (Role.EDP.value, Role.VSP.value):
        raise ValueError(
            f"{name} is an {spec['role']}: it reads the simulated world, which a run log does not "
            "hold; replay an MP, ECP or UI"
        )
    if unrecorded:
        raise ValueError(
            f"this log was written by a process on the wall clock (a run over Zenoh) that did not "
            f"record {name}'s inputs; replay --check needs the log of the process that ran {name}"
        )
    if recorded is not None:
        return _replay_recorded(log, name, spec, recorded)
    cycle = cycle_of(data)
    agent = build_agent(spec)
    bus = _ReplayBus()
    now = [0.0]  # the cycle's time, which the run checked stamps against
    agent.attach(bus, RunLog(), clock=lambda: now[0])
    patterns = agent.kernel.patterns
    by_cycle: dict[int, list[dict]] = defaultdict(list)
    for e in log.entries:
        if e["kind"] == "message":
            by_cycle[round(e["t"] / cycle)].append(e)
    last = round(max((e["t"] for e in log.entries), default=0.0) / cycle)
    result = Replay(name)
    every = max(1, round(agent.period / cycle))
    agent.transition("configure")
    agent.transition("activate")
    produced: list[tuple[float, str, bytes]] = []
    for n in range(last):
        now[0] = n * cycle
        if n % every == 0:
            agent.tick(n * cycle)
        produced += [(n * cycle, topic, d) for topic, d in bus.outputs]
        bus.outputs.clear()
        for e in by_cycle.get(n, []):
            if not any(matches(p, e["topic"]) for p in patterns):
                continue
            if "data" not in e:
                result.unlogged_inputs.append(f"{e['topic']} #{e['seq']} ({e.get('size', '?')} bytes)")
                continue
            bus.inject(e["topic"], base64.b64decode(e["data"]))
        bus.deliver()
    logged = [e for n in range(last) for e in by_cycle.get(n, []) if e["sender"] == name]
    _compare(result, logged, produced)
    return result


def _compare(result: Replay, logged: list[dict], produced: list[tuple[float, str, bytes]]) -> None:
    for i, (e, (t, topic, data)) in enumerate(zip(logged, produced)):
        same = (
            e["topic"] == topic
            and abs(e["t"] - t) < 1e-9
            and (e.get("data") == base64.b64encode(data).decode() if "data" in e else e.get("size") == len(data))
        )
        if not same:
            result.mismatch = (
                f"output {i + 1}: logged {e['topic']} #{e['seq']} at {e['t']:.3f} s, "
                f"replayed {topic} at {t:.3f} s" + (" with other contents" if e["topic"] == topic else "")
            )
            return
        result.compared += 1
    if len(logged) != len(produced):
        result.mismatch = f"logged {len(logged)} outputs, replayed {len(produced)}"


def _replay_recorded(log: LogFile, name: str, spec: dict, recorded: dict) -> Replay:
    """Replay an agent whose process recorded its inputs (Agent.record_inputs): the same
    start, then at each logged tick the inputs it took since the one before — each message
    with the clock its stamp was checked against — and the tick at its logged time; then
    its shutdown, if the log has it."""
    agent = build_agent(spec, wall_clock=True)
    agent.session, agent.max_skew = recorded["session"], recorded["max_skew"]
    bus = _ReplayBus()
    at = [0.0]
    agent.attach(bus, RunLog(), clock=lambda: at[0])
    lifecycle = {e["transition"]: e["t"] for e in log.entries if e["kind"] == "lifecycle" and e["agent"] == name}
    produced: list[tuple[float, str, bytes]] = []
    for transition in ("configure", "activate"):
        agent.ctx.now = lifecycle.get(transition, recorded["t"])
        agent.transition(transition)
    produced += [(agent.ctx.now, topic, d) for topic, d in bus.outputs]
    bus.outputs.clear()
    for e in log.entries:
        if e["kind"] != "tick" or e["agent"] != name:
            continue
        for item in e.get("inputs", ()):
            _feed(agent, item, at)
        agent.tick(e["t"])
        produced += [(e["t"], topic, d) for topic, d in bus.outputs]
        bus.outputs.clear()
    if "shutdown" in lifecycle:  # the goodbye on its heartbeat topic
        agent.transition("shutdown")
        produced += [(agent.ctx.now, topic, d) for topic, d in bus.outputs]
    last_tick = max((e["t"] for e in log.entries if e["kind"] == "tick" and e["agent"] == name), default=0.0)
    logged = [e for e in log.entries if e["kind"] == "message" and e["sender"] == name and e["t"] <= last_tick]
    result = Replay(name)
    _compare(result, logged, produced)
    return result


def _feed(agent, item: list, at: list[float]) -> None:
    """One recorded input, as the live agent took it."""
    kind = item[0]
    if kind == "message":
        at[0] = item[1]
        agent.receive(base64.b64decode(item[3]), item[2])
    elif kind == "token_lost":
        agent.token_lost(item[1])
    elif kind == "stalled":
        agent.stalled(item[1], item[2])
    else:
        raise ValueError(f"the log records an input of unknown kind {kind!r}")
