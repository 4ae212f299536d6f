"""Transports: how encoded messages move between agents.

The in-process bus is deterministic: published messages are queued and
delivered at the end of each system cycle, in publish order, so a run is
lock-stepped with simulation time and repeatable. Topics match exactly or by
a trailing "/*" wildcard.
"""

from __future__ import annotations

from collections import defaultdict
from typing import Callable

Handler = Callable[[bytes], None]


def matches(pattern: str, topic: str) -> bool:
    return pattern == topic or (pattern.endswith("/*") and topic.startswith(pattern[:-1]))


class InProcessBus:
    def __init__(self):
        self._subscribers: dict[str, list[Handler]] = defaultdict(list)
        self._pending: list[tuple[str, bytes]] = []
        self.delivered = 0

    def subscribe(self, pattern: str, handler: Handler) -> None:
        self._subscribers[pattern].append(handler)

    def publish(self, topic: str, data: bytes) -> None:
        self._pending.append((topic, data))

    def deliver(self) -> int:
        """Hand every queued message to its subscribers; returns how many went."""
        pending, self._pending = self._pending, []
        for topic, data in pending:
            for pattern, handlers in self._subscribers.items():
                if matches(pattern, topic):
                    for handler in handlers:
                        handler(data)
                        self.delivered += 1
        return len(pending)
