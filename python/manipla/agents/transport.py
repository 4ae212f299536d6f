"""Transports: how encoded messages move between agents.

The in-process bus is deterministic: published messages are queued and
delivered at the end of each system cycle, in publish order, so a run is
lock-stepped with simulation time and repeatable. Topics match exactly or by
a trailing "/*" wildcard.
"""

from __future__ import annotations

from collections import defaultdict
from typing import Callable, Protocol

Handler = Callable[[bytes], object]


class Receiver(Protocol):
    """What takes a transport's messages: the encoded message and the sender the transport
    vouches for (None where it vouches for none: in-process)."""

    def __call__(self, data: bytes, origin: str | None = None) -> object: ...


class Transport(Protocol):
    """What an agent needs of a transport (the in-process bus, Zenoh)."""

    def subscribe(self, pattern: str, handler: Receiver) -> None: ...

    def publish(self, topic: str, data: bytes, sender: str) -> None: ...


def matches(pattern: str, topic: str) -> bool:
    return pattern == topic or (pattern.endswith("/*") and topic.startswith(pattern[:-1]))


class InProcessBus:
    def __init__(self):
        self._subscribers: dict[str, list[Handler]] = defaultdict(list)
        self._pending: list[tuple[str, bytes]] = []
        self._routes: dict[str, list[Handler]] = {}  # topic ↦ its handlers, in subscription order
        self.delivered = 0

    def subscribe(self, pattern: str, handler: Handler) -> None:
        self._subscribers[pattern].append(handler)
        self._routes.clear()

    def unsubscribe(self, handler: Handler) -> None:
        """Take `handler` off every pattern (an agent replaced by its restarted self)."""
        for handlers in self._subscribers.values():
            while handler in handlers:
                handlers.remove(handler)
        self._routes.clear()

    def publish(self, topic: str, data: bytes, sender: str = "") -> None:
        """Queue for the end of the cycle (the sender is in the envelope; one process trusts itself)."""
        self._pending.append((topic, data))

    def _handlers(self, topic: str) -> list[Handler]:
        route = self._routes.get(topic)
        if route is None:
            route = [h for pattern, handlers in self._subscribers.items() if matches(pattern, topic) for h in handlers]
            self._routes[topic] = route
        return route

    def deliver(self) -> int:
        """Hand every queued message to its subscribers; returns how many went."""
        pending, self._pending = self._pending, []
        for topic, data in pending:
            for handler in self._handlers(topic):
                handler(data)
                self.delivered += 1
        return len(pending)
