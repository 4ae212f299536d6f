"""The Zenoh transport: the same agent code, across processes and hosts.

A message from agent S on topic T travels on the key "<prefix>/from/S/T":
the sender is part of the key, so Zenoh's access control can grant a
certificate the keys of its own agents only (see access), and a receiver
hands each message to its handler with the sender the key names (`origin`),
for the agent to check against the envelope. A subscription to T is one to
"<prefix>/from/*/T". Each local agent declares a liveliness token
("<prefix>/alive/<name>"), and an agent that watches peers subscribes to
theirs, so a dead process is seen at once (its token vanishes with its
session), not only when a heartbeat deadline passes.
Zenoh calls back on its own threads; messages and liveliness events are
queued and handed to the agents by deliver(), in the agents' loop, so agent
code stays single-threaded as in-process. The queue is bounded: per
subscription and key, the INBOX_PER_KEY newest messages (an agent keeps
only the latest of each topic anyway), for at most INBOX_KEYS keys per
subscription; what a flood pushes past that is dropped and counted
(`dropped`), so memory and the work of one deliver() stay bounded and the
loop keeps its period. Before that, each sender's messages pass a rate
limit of their own, per subscription (rate_limit: a token bucket per
sender, whatever the keys); what it refuses is dropped and counted per
sender (`refused()`). Queries are answered there too:
each served agent has a queryable "<prefix>/agent/<name>/state" (a JSON
snapshot: lifecycle state, behaviour, last sequence numbers) and
".../request" (an encoded message handed to the agent as if published by
the operator).

Each topic gets a declared publisher, made once, with express delivery
(sent at once, not batched with what follows): the messages are small
and latency matters more than throughput here. Congestion control is
BLOCK: when Zenoh's send queue is momentarily full (its sending thread
held off the CPU for a millisecond) a publish waits rather than dropping
the message — nothing sent is lost. It waits at most BLOCK_AT_MOST, not
Zenoh's default five seconds: a peer that takes nothing for that long
(frozen, or its host gone) has its link closed. The bound is below the
shortest heartbeat deadline the shipped systems use (0.1 s), so a
publisher held up by a frozen peer still beats in time for its own
watchers; a link slow enough to need longer for one message (a camera
frame over a congested network) would be closed too.
"""

from __future__ import annotations

import json
import queue
import threading
import time
from collections import deque
from collections.abc import Callable, Sequence

import zenoh

from .rate_limit import SenderRateLimit
from .zenoh_settings import ZenohSettings
from .zenoh_tls import OPERATOR, TlsSettings


BLOCK_AT_MOST = 0.05  # s a publish may wait for room on a peer's link
INBOX_PER_KEY = 16  # newest messages kept per subscription and key until delivered (a legitimate
# sender puts one or two there per cycle)
INBOX_KEYS = 256  # keys one subscription keeps messages for (a wildcard could match without end)


def session_entries(
    listen: Sequence[str] = (),
    connect: Sequence[str] = (),
    mode: str = "peer",
    tls: TlsSettings | None = None,
    identity: str = "",
    access: dict | None = None,
) -> dict:
    """A session on explicit endpoints only, peer, client or router, as Zenoh configuration
    entries (path ↦ value).

    It listens exactly on `listen` — none given, nowhere (Zenoh's own
    default for a peer is every interface) — and connects exactly to
    `connect`: multicast and gossip scouting are off, so it neither
    announces itself nor learns other addresses to connect to. With `tls`
    it presents `identity`'s certificate on TLS links only, and with
    `access` Zenoh enforces that access control on what it receives."""
    entries: dict[str, object] = {
        "mode": mode,
        "scouting/multicast/enabled": False,
        "scouting/gossip/enabled": False,
        "transport/link/tx/queue/congestion_control/block/wait_before_close": int(BLOCK_AT_MOST * 1e6),
        "listen/endpoints": list(listen),
        "connect/endpoints": list(connect),
    }
    if tls is not None:
        entries.update(tls.entries(identity))
    if access is not None:
        entries["access_control"] = access
    return entries


def session_config(
    listen: Sequence[str] = (),
    connect: Sequence[str] = (),
    mode: str = "peer",
    tls: TlsSettings | None = None,
    identity: str = "",
    access: dict | None = None,
) -> zenoh.Config:
    """The Zenoh configuration of session_entries."""
    config = zenoh.Config()
    try:
        for path, value in session_entries(listen, connect, mode, tls, identity, access).items():
            config.insert_json5(path, json.dumps(value))
    except zenoh.ZError as exc:
        raise ValueError(
            f"zenoh rejects the session settings (mode {mode}, listen {list(listen)}, connect {list(connect)}): {exc}"
        ) from None
    return config


def settings_config(settings: ZenohSettings, access: dict | None = None) -> zenoh.Config:
    return session_config(settings.listen, settings.connect, settings.mode, settings.tls, settings.identity, access)


class ZenohTransport:
    def __init__(
        self, config: zenoh.Config, prefix: str = "manipla", rate_limit: Callable[[], SenderRateLimit] = SenderRateLimit
    ):
        """`rate_limit` makes each subscription's per-sender limit (the default: rate_limit's RATE
        and BURST)."""
        self.prefix = prefix
        self._rate_limit = rate_limit
        self.session = zenoh.open(config)
        self._inbox: queue.SimpleQueue = queue.SimpleQueue()  # liveliness events: few, never flooded
        self._pending: dict[int, dict[str, deque]] = {}  # subscription → key → newest messages
        self._handlers: dict[int, Callable[[bytes, str], object]] = {}
        self._lock = threading.Lock()
        self.dropped = 0  # messages a full inbox or the rate limit let go
        self._limits: dict[int, SenderRateLimit] = {}  # subscription → its senders' buckets
        self._handles: list = []
        self._tokens: dict[str, zenoh.LivelinessToken] = {}
        self._publishers: dict[tuple[str, str], zenoh.Publisher] = {}  # (sender, topic) ↦ its publisher
        # (queryable, reply key, answer)
        self._queryables: list[tuple[zenoh.Queryable, str, Callable[[zenoh.Query], bytes]]] = []

    def key(self, topic: str, sender: str = "*") -> str:
        """The key of `sender`'s messages on `topic` (any sender's, by default); a trailing "/*"
        matches every topic below."""
        return f"{self.prefix}/from/{sender}/{topic[:-2] + '/**' if topic.endswith('/*') else topic}"

    def publish(self, topic: str, data: bytes, sender: str) -> None:
        publisher = self._publishers.get((sender, topic))
        if publisher is None:
            publisher = self._publishers[(sender, topic)] = self.session.declare_publisher(
                self.key(topic, sender), express=True, congestion_control=zenoh.CongestionControl.BLOCK
            )
        publisher.put(data)

    def subscribe(self, pattern: str, handler: Callable[[bytes, str], object]) -> None:
        """Call handler(data, origin) from deliver() for each message on a topic `pattern` matches;
        origin is the sender the message's key names."""
        index = len(self._handlers)
        self._handlers[index] = handler
        self._pending[index] = {}
        self._limits[index] = self._rate_limit()
        skip = len(self.prefix) + len("/from/")

        def on_sample(sample, index=index):
            key = str(sample.key_expr)
            self._keep(index, key, (key[skip:].split("/", 1)[0], bytes(sample.payload.to_bytes())))

        self._handles.append(self.session.declare_subscriber(self.key(pattern), on_sample))

    def _keep(self, index: int, key: str, message: tuple[str, bytes]) -> None:
        with self._lock:
            if not self._limits[index].allow(message[0], time.monotonic()):
                self.dropped += 1
                return
            by_key = self._pending[index]
            kept = by_key.get(key)
            if kept is None:
                if len(by_key) >= INBOX_KEYS:
                    self.dropped += 1
                    return
                kept = by_key[key] = deque(maxlen=INBOX_PER_KEY)
            if len(kept) == INBOX_PER_KEY:
                self.dropped += 1
            kept.append(message)

    def refused(self) -> dict[str, int]:
        """Messages the rate limit refused per sender since the last call."""
        refused: dict[str, int] = {}
        with self._lock:
            for limit in self._limits.values():
                for sender, count in limit.take_refused().items():
                    refused[sender] = refused.get(sender, 0) + count
        return refused

    def announce(self, name: str) -> None:
        """Declare that agent `name` lives here, for as long as this session does."""
        self._tokens[name] = self.session.liveliness().declare_token(f"{self.prefix}/alive/{name}")

    def withdraw(self, name: str) -> None:
        """Take back agent `name`'s liveliness token: it has stopped dead, and its watchers learn it at once
        (as when its process dies)."""
        token = self._tokens.pop(name, None)
        if token is not None:
            token.undeclare()

    def watch(self, peers: Sequence[str], on_lost) -> None:
        """Call on_lost(peer) (from deliver) when a peer's liveliness token goes."""
        watched = set(peers)

        def on_change(sample):
            peer = str(sample.key_expr).rsplit("/", 1)[-1]
            if peer in watched and sample.kind == zenoh.SampleKind.DELETE:
                self._inbox.put((on_lost, peer))

        self._handles.append(
            self.session.liveliness().declare_subscriber(f"{self.prefix}/alive/*", on_change, history=True)
        )

    def serve(self, agent) -> None:
        """Answer `agent`'s state queries and requests (from deliver, in the agent's loop)."""
        base = f"{self.prefix}/agent/{agent.name}"

        def state(query: zenoh.Query) -> bytes:
            return json.dumps(agent.snapshot()).encode()

        def request(query: zenoh.Query) -> bytes:
            payload = None if query.payload is None else query.payload.to_bytes()
            accepted = payload is not None and agent.receive(payload, OPERATOR)
            return b"accepted" if accepted else b"rejected (the agent's run log says why)"

        for key, answer in ((f"{base}/state", state), (f"{base}/request", request)):
            self._queryables.append((self.session.declare_queryable(key), key, answer))

    def deliver(self) -> int:
        count = self._answer()
        with self._lock:
            pending = [(index, by_key) for index, by_key in self._pending.items() if by_key]
            for index, _ in pending:
                self._pending[index] = {}
        for index, by_key in pending:
            handler = self._handlers[index]
            for kept in by_key.values():
                for origin, data in kept:
                    handler(data, origin)
                    count += 1
        while True:
            try:
                handler, item = self._inbox.get_nowait()
            except queue.Empty:
                return count
            handler(item)
            count += 1

    def _answer(self) -> int:
        count = 0
        for queryable, key, answer in self._queryables:
            while (query := queryable.try_recv()) is not None:
                with query:
                    query.reply(key, answer(query))
                count += 1
        return count

    def close(self) -> None:
        for token in self._tokens.values():
            token.undeclare()
        for handle in [*self._handles, *self._publishers.values(), *(q for q, _, _ in self._queryables)]:
            handle.undeclare()
        self.session.close()
