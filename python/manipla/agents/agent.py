"""The agent shell: lifecycle, ports, the behaviour loop, faults, logging.

The shell is the same for every agent (the seed's invariant part); the
kernel is the list of behaviours and an optional reaction to lost peers.
Incoming messages are decoded and checked here — unknown type, malformed
payload, a sender other than the one the transport's key names, a topic not
subscribed, a time stamp more than max_skew ahead of the receiver's clock,
or a sequence number not above the last one from that sender's session are
rejected with a logged reason and never reach a behaviour (the same kind
from the same sender on the same topic logged at most once a second, with
the count of those in between). A behaviour that raises is a fault: logged, the agent is
deactivated, and a Report tells the others. Heartbeats carry the lifecycle
state and the current behaviour (what the UI shows); snapshot() is what a
state query answers; a behaviour's notes go to the log and to on_note.
"""

from __future__ import annotations

import base64

import math
from dataclasses import dataclass, field
from enum import Enum
from typing import Callable, TypedDict

from .behaviour import DONE, Behaviour, Context
from .lifecycle import State, next_state
from .messages import Heartbeat, Message, MessageError, Report, decode, encode
from .runlog import RunLog
from .sequence import Sequences
from .transport import Transport, matches

REJECTION_LOG_PERIOD = 1.0  # s: the same kind of rejection from the same sender on the same topic is
# logged at most this often; those in between are counted in the next entry
REJECTION_KEYS = 1024  # (sender, topic, kind) kept apart; beyond that, one shared count
STALL_GRACE = 0.1  # s after its loop stalled that an agent waits for what its peers sent meanwhile
# before it judges their silence again: a process continued after SIGSTOP takes
# in the backlog on Zenoh's threads, which may run after its loop's first cycle
MAX_CLOCK_SKEW = 1.0  # s a message may be stamped ahead of the receiver's clock (the system file's
# max_clock_skew_s): a stamp further ahead would make the sender look alive
# (its heartbeat's age negative) for that long after it froze


class Role(str, Enum):
    UI = "UI"
    MP = "MP"
    ECP = "ECP"
    EDP = "EDP"
    VSP = "VSP"


@dataclass
class Kernel:
    """The replaceable part: behaviours (the first runs first) and reactions."""

    behaviours: list[Behaviour]
    # topic patterns; as a mapping, pattern ↦ the message type(s) accepted there (others are rejected)
    subscriptions: list[str] | dict[str, type | tuple[type, ...]] = field(default_factory=list)
    watch: dict[str, float] = field(default_factory=dict)  # peer ↦ heartbeat deadline (s)
    startup: float = 5.0  # how long a watched peer may take to send its first heartbeat
    on_peer_lost: Callable[[Context, str], str | None] | None = None
    # a lost peer heard again from a new session (its process restarted): the behaviour to switch to, or None
    on_peer_back: Callable[[Context, str], str | None] | None = None

    def __post_init__(self):
        if isinstance(self.subscriptions, dict):
            self.subscriptions = {
                pattern: _message_types(pattern, types) for pattern, types in self.subscriptions.items()
            }

    @property
    def patterns(self) -> list[str]:
        """Every topic pattern the agent listens to: its subscriptions and its peers' heartbeats."""
        return list(self.subscriptions) + [f"heartbeat/{p}" for p in self.watch]

    def expected(self, topic: str) -> tuple[type, ...] | None:
        """The message types accepted on topic (None: any)."""
        if topic.startswith("heartbeat/"):
            return (Heartbeat,)
        if isinstance(self.subscriptions, dict):
            for pattern, types in self.subscriptions.items():
                if matches(pattern, topic):
                    return types if isinstance(types, tuple) else (types,)  # a tuple since __post_init__
        return None


class Watching(TypedDict, total=False):
    """Kernel's arguments for the peers it watches, as a kernel factory passes them on (**)."""

    watch: dict[str, float]
    on_peer_lost: Callable[[Context, str], str | None]


def _message_types(pattern: str, types) -> tuple[type, ...]:
    listed = tuple(types) if isinstance(types, (tuple, list, set, frozenset)) else (types,)
    if not listed or not all(isinstance(t, type) and issubclass(t, Message) for t in listed):
        raise TypeError(f"subscription {pattern!r}: give the Message class(es) carried there, got {types!r}")
    return listed


class Agent:
    def __init__(self, name: str, role: Role, kernel: Kernel, period: float = 0.001, heartbeat_period: float = 0.05):
        names = [b.name for b in kernel.behaviours]
        if not names or len(set(names)) != len(names):
            raise ValueError(f"agent {name}: behaviours need unique names, got {names}")
        self.name, self.role, self.kernel = name, role, kernel
        self.period, self.heartbeat_period = period, heartbeat_period
        self.state = State.UNCONFIGURED
        self.ctx = Context(agent=name, period=period)
        self.current: Behaviour | None = None
        self._by_name = {b.name: b for b in kernel.behaviours}
        self._seq = 0
        self.session = 0  # the process's session (messages.new_session); 0 in-process
        self._sequences = Sequences()
        self.clock: Callable[[], float] = lambda: self.ctx.now  # the receiver's clock, for stamps
        self.max_skew = MAX_CLOCK_SKEW
        self._last_heartbeat = -float("inf")
        self._lost: set[str] = set()
        self._lost_sessions: dict[str, int | None] = {}  # lost peer ↦ the session it was lost in (see _back)
        self._resumed = -float("inf")  # when the loop last ran again after a stall (see stalled)
        self._rejections: dict[tuple[str, str, str], tuple[float, int]] = {}  # key → (logged at, since)
        self._topics: dict[str, tuple[bool, tuple[type, ...] | None]] = {}  # see _topic
        self.started = 0.0
        self.transport: Transport | None = None
        self.log = RunLog()
        self.on_note: Callable[[str], None] | None = None  # where notes are shown besides the log
        self.recording = False  # log every input with each tick (see record_inputs)
        self._inputs: list[list] = []  # inputs since the last tick, while recording

    # --- lifecycle -------------------------------------------------------
    def attach(self, transport: Transport, log: RunLog, clock: Callable[[], float] | None = None) -> None:
        """Take messages from `transport`; `clock` is the time received stamps are checked against
        (the system's time at delivery: an agent's own `now` lags by up to its period)."""
        self.transport, self.log = transport, log
        if clock is not None:
            self.clock = clock
        self._topics.clear()
        for pattern in self.kernel.patterns:
            transport.subscribe(pattern, self.receive)

    def transition(self, name: str) -> State:
        new = next_state(self.state, name)
        self.log.write(
            "lifecycle", self.ctx.now, agent=self.name, transition=name, before=self.state.value, after=new.value
        )
        self.state = new
        if new is State.FINALIZED and self.transport is not None:
            self.publish(f"heartbeat/{self.name}", Heartbeat(new.value))  # leaving, not lost
        if new is State.ACTIVE and self.current is None:
            self.started = self.ctx.now
            self._switch(self.kernel.behaviours[0].name)
        return new

    def record_inputs(self) -> None:
        """From now on, log what this agent takes in — every message as it arrived (with the
        clock its stamp was checked against and the sender the transport vouched for), every
        liveliness loss and stall — with the time of each tick, so that a run on the wall
        clock, whose inputs no other log holds in the order this agent saw them, can be
        replayed (see replay). The first entry says what the replay needs besides."""
        self.recording = True
        self._inputs = []
        self.log.write("recording", self.ctx.now, agent=self.name, session=self.session, max_skew=self.max_skew)

    def _record(self, *item) -> None:
        if self.recording:
            self._inputs.append(list(item))

    # --- input -----------------------------------------------------------
    def receive(self, data: bytes, origin: str | None = None) -> bool:
        """Check and take one encoded message; `origin` is the sender the transport vouches for
        (over Zenoh, the one its key names; None in-process)."""
        at = self.clock()
        if self.recording:
            self._inputs.append(["message", at, origin, base64.b64encode(data).decode("ascii")])
        try:
            envelope, body = decode(data)
        except MessageError as exc:
            self._reject(("", "", str(exc).split(":")[0].split(" from ")[0]), str(exc))
            return False
        reason, kind = self._refusal(envelope, body, origin, at)
        if reason:
            self._reject((envelope.sender, envelope.topic, kind), reason)
            return False
        self._sequences.accept(envelope.sender, envelope.topic, envelope.session, envelope.seq)
        self.ctx.inputs[envelope.topic] = (envelope, body)
        if (
            isinstance(body, Heartbeat)
            and envelope.sender in self._lost_sessions
            and body.state == State.ACTIVE.value
            and envelope.session != self._lost_sessions[envelope.sender]
        ):
            self._back(envelope.sender, envelope.session)
        if (
            isinstance(body, Heartbeat)
            and body.state == State.FINALIZED.value
            and envelope.sender in self.kernel.watch
            and envelope.sender not in self._lost
        ):
            self._lost.add(envelope.sender)  # an orderly departure is not a fault
            self.log.write("departed", self.ctx.now, agent=self.name, peer=envelope.sender)
        return True

    def _refusal(self, envelope, body: Message, origin: str | None, at: float) -> tuple[str | None, str]:
        """(why the message is refused, the kind of refusal), or (None, "") to take it; `at` is the
        receiver's clock, which stamps are checked against."""
        sender, topic = envelope.sender, envelope.topic
        if origin is not None and origin != sender:
            return f"envelope from {sender} on {topic} came under {origin}'s name", "identity"
        listens, expected = self._topic(topic)
        if not listens:
            return f"not subscribed to {topic}", "topic"
        if not math.isfinite(envelope.stamp):
            return f"{sender} on {topic} stamped {envelope.stamp}, not a time", "future"
        if (ahead := envelope.stamp - at) > self.max_skew:
            return (
                f"{sender} on {topic} stamped {ahead:.3f} s ahead of this clock (more than the "
                f"{self.max_skew:g} s max_clock_skew_s)"
            ), "future"
        if not self._sequences.fresh(sender, topic, envelope.session, envelope.seq):
            return f"stale sequence number {envelope.seq} from {sender} on {topic}", "stale"
        if expected and not isinstance(body, expected):
            return (
                f"{type(body).__name__} from {sender} on {topic}, which carries "
                + " or ".join(t.__name__ for t in expected)
            ), "type"
        return None, ""

    def _topic(self, topic: str) -> tuple[bool, tuple[type, ...] | None]:
        """(whether the kernel listens on `topic`, the message types accepted there), worked out
        once per topic: every message is checked, and the patterns do not change once attached."""
        known = self._topics.get(topic)
        if known is None:
            listens = any(matches(p, topic) for p in self.kernel.subscriptions) or topic.startswith("heartbeat/")
            known = self._topics[topic] = (listens, self.kernel.expected(topic))
        return known

    def _reject(self, key: tuple[str, str, str], reason: str) -> None:
        """Log a rejection, the same kind from the same sender at most once per REJECTION_LOG_PERIOD
        (a flood of bad messages must not flood the log); the entry counts those left out since."""
        if key not in self._rejections and len(self._rejections) >= REJECTION_KEYS:
            key = ("*", "*", "*")
        logged, since = self._rejections.get(key, (float("-inf"), 0))
        if self.ctx.now - logged < REJECTION_LOG_PERIOD:
            self._rejections[key] = (logged, since + 1)
            return
        self.log.write(
            "rejected", self.ctx.now, agent=self.name, reason=reason, **({"repeated": since} if since else {})
        )
        self._rejections[key] = (self.ctx.now, 0)

    # --- the loop ----------------------------------------------------------
    def tick(self, now: float) -> None:
        if self.recording:
            self.log.write("tick", now, agent=self.name, **({"inputs": self._inputs} if self._inputs else {}))
            self._inputs = []
        self.ctx.now = now
        if self.state is not State.ACTIVE:
            return
        if now - self._last_heartbeat >= self.heartbeat_period - 1e-12:
            self.publish(f"heartbeat/{self.name}", Heartbeat(self.state.value, self.behaviour))
            self._last_heartbeat = now
        self._check_peers()
        if self.current is not None:
            self._step()
        self._show_notes()

    @property
    def behaviour(self) -> str:
        return "" if self.current is None else self.current.name

    def _step(self) -> None:
        current = self.current
        if current is None:
            return
        try:
            for topic, message in current.step(self.ctx):
                self.publish(topic, message)
            following = current.terminal(self.ctx)
        except Exception as exc:  # a kernel bug must not take the shell down
            self._fault(f"{type(exc).__name__} in {current.name}: {exc}")
            return
        if following is not None:
            self._switch(following)

    def _show_notes(self) -> None:
        if not self.ctx.notes:
            return
        for text in self.ctx.notes:
            self.log.write("note", self.ctx.now, agent=self.name, text=text)
            if self.on_note is not None:
                self.on_note(text)
        self.ctx.notes.clear()

    def snapshot(self) -> dict:
        """What a state query answers: lifecycle, behaviour, the last sequence numbers.

        Built from plain copies (the Zenoh transport calls it from the agent's
        own loop, between ticks), so it is consistent for one instant."""
        return {
            "agent": self.name,
            "role": self.role.value,
            "state": self.state.value,
            "behaviour": self.behaviour,
            "time": self.ctx.now,
            "session": self.session,
            "sent_seq": self._seq,
            "received_seq": {f"{sender} {topic}": seq for (sender, topic), seq in self._sequences.latest().items()},
            "lost": sorted(self._lost),
        }

    def publish(self, topic: str, message: Message) -> None:
        self._seq += 1
        data = encode(self.name, topic, self._seq, self.ctx.now, message, self.session)
        if self.transport is None:
            raise RuntimeError(f"agent {self.name} publishes before it is attached to a transport")
        self.transport.publish(topic, data, self.name)
        self.log.message(self.ctx.now, self.name, topic, self._seq, type(message).__name__, data)

    def _switch(self, name: str) -> None:
        before = None if self.current is None else self.current.name
        if name == DONE:
            self.current = None
        elif name not in self._by_name:
            self._fault(f"behaviour {before} named an unknown successor {name!r}")
            return
        else:
            self.current = self._by_name[name]
            self.current.initialise(self.ctx)
        self.log.write("switch", self.ctx.now, agent=self.name, before=before, after=name)

    def stalled(self, resumed: float, length: float) -> None:
        """The loop could not run this agent for `length` s up to `resumed` (its process was held
        off the CPU or stopped). What peers sent meanwhile may still be on its way in when the loop
        runs again: after a stall of a heartbeat period or more their silence is not judged for
        STALL_GRACE. Without that, an agent whose own process was stopped for longer than a
        deadline took every peer it watches for lost the moment it continued. The grace is short
        and counts from each long stall's end, so a peer that really went silent is found out
        as soon as the loop has run STALL_GRACE without one."""
        self._record("stalled", resumed, length)
        if length >= self.heartbeat_period:
            self._resumed = resumed

    def _check_peers(self) -> None:
        if self.ctx.now - self._resumed < STALL_GRACE:
            return
        for peer, deadline in self.kernel.watch.items():
            if peer in self._lost:
                continue
            age = self.ctx.age(f"heartbeat/{peer}")
            if peer in self._lost or age <= deadline:
                continue
            if age == float("inf"):  # never heard from: it may still be starting
                if self.ctx.now - self.started > self.kernel.startup:
                    self.peer_lost(peer, f"{peer} did not start within {self.kernel.startup:.1f} s")
                continue
            self.peer_lost(peer, f"no heartbeat from {peer} within {deadline * 1000:.0f} ms")

    def token_lost(self, peer: str) -> None:
        """The transport saw `peer`'s liveliness token go (its session closed, or its link)."""
        self._record("token_lost", peer)
        self.peer_lost(peer, f"{peer}'s liveliness token vanished")

    def peer_lost(self, peer: str, reason: str) -> None:
        """A watched peer is gone (deadline missed, or its liveliness token dropped)."""
        if peer in self._lost or peer not in self.kernel.watch:
            return
        self._lost.add(peer)
        heard = self.ctx.inputs.get(f"heartbeat/{peer}")
        self._lost_sessions[peer] = None if heard is None else heard[0].session
        self.log.write("fault", self.ctx.now, agent=self.name, peer=peer, reason=reason)
        if self.kernel.on_peer_lost is not None and self.state is State.ACTIVE:
            following = self.kernel.on_peer_lost(self.ctx, peer)
            if following is not None:
                self._switch(following)

    def _back(self, peer: str, session: int) -> None:
        """A lost peer is active again in a new session: a restarted process, which knows nothing of what
        its predecessor did (the same session heard again is a peer that froze and thawed, still lost: what
        it does next is not to be trusted)."""
        self._lost.discard(peer)
        del self._lost_sessions[peer]
        self.log.write("peer_back", self.ctx.now, agent=self.name, peer=peer, session=session)
        if self.kernel.on_peer_back is not None and self.state is State.ACTIVE:
            following = self.kernel.on_peer_back(self.ctx, peer)
            if following is not None:
                self._switch(following)

    def _fault(self, reason: str) -> None:
        self.log.write("fault", self.ctx.now, agent=self.name, reason=reason)
        self.publish(f"report/{self.name}", Report(self.current.name if self.current else "-", "failed", reason))
        self.transition("deactivate")
