"""The Zenoh transport: the same agent code, across processes and hosts.

Topics become key expressions under a prefix ("manipla/<topic>"); each local
agent declares a liveliness token ("manipla/alive/<name>"), and an agent that
watches peers subscribes to theirs, so a dead process is seen at once (its
token vanishes with its session), not only when a heartbeat deadline passes.
Zenoh calls back on its own threads; messages and liveliness events are
queued and handed to the agents by deliver(), in the agents' loop, so agent
code stays single-threaded as in-process.
"""

from __future__ import annotations

import queue
from collections.abc import Sequence

import zenoh

from .transport import Handler


def session_config(listen: Sequence[str] = (), connect: Sequence[str] = ()) -> zenoh.Config:
    """Peer mode on explicit endpoints (no router, no multicast needed on one host)."""
    config = zenoh.Config()
    config.insert_json5("mode", '"peer"')
    config.insert_json5("scouting/multicast/enabled", "false")
    if listen:
        config.insert_json5("listen/endpoints", str(list(listen)).replace("'", '"'))
    if connect:
        config.insert_json5("connect/endpoints", str(list(connect)).replace("'", '"'))
    return config


class ZenohTransport:
    def __init__(self, config: zenoh.Config, prefix: str = "manipla"):
        self.prefix = prefix
        self.session = zenoh.open(config)
        self._inbox: queue.SimpleQueue = queue.SimpleQueue()
        self._handles: list = []
        self._tokens: dict[str, object] = {}

    def key(self, topic: str) -> str:
        return f"{self.prefix}/{topic[:-2] + '/**' if topic.endswith('/*') else topic}"

    def publish(self, topic: str, data: bytes) -> None:
        self.session.put(self.key(topic), data)

    def subscribe(self, pattern: str, handler: Handler) -> None:
        def on_sample(sample, handler=handler):
            self._inbox.put((handler, bytes(sample.payload.to_bytes())))

        self._handles.append(self.session.declare_subscriber(self.key(pattern), on_sample))

    def announce(self, name: str) -> None:
        """Declare that agent `name` lives here, for as long as this session does."""
        self._tokens[name] = self.session.liveliness().declare_token(f"{self.prefix}/alive/{name}")

    def watch(self, peers: Sequence[str], on_lost) -> None:
        """Call on_lost(peer) (from deliver) when a peer's liveliness token goes."""
        watched = set(peers)

        def on_change(sample):
            peer = str(sample.key_expr).rsplit("/", 1)[-1]
            if peer in watched and sample.kind == zenoh.SampleKind.DELETE:
                self._inbox.put((on_lost, peer))

        self._handles.append(self.session.liveliness().declare_subscriber(
            f"{self.prefix}/alive/*", on_change, history=True))

    def deliver(self) -> int:
        count = 0
        while True:
            try:
                handler, item = self._inbox.get_nowait()
            except queue.Empty:
                return count
            handler(item)
            count += 1

    def close(self) -> None:
        for token in self._tokens.values():
            token.undeclare()
        for handle in self._handles:
            handle.undeclare()
        self.session.close()
