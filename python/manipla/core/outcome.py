"""One way to say how a planner or solver ended: a status enum per family, with `.ok`.

Each family (cube search, closed-chain plan, Rubik plan, fixture plan, a
run) lists its statuses in a subclass of `Status` and names the ones that
succeed in `successes()`. A status is also its string value, so it
compares equal to it, is written as it to JSON, and prints as it; results
carry it beside a reason, their best partial result and statistics.
"""

from __future__ import annotations

from enum import Enum


class Status(str, Enum):
    @classmethod
    def successes(cls) -> frozenset[Status]:
        """The statuses that count as success (each family says which)."""
        raise TypeError(f"{cls.__name__} does not say which of its statuses succeed")

    @property
    def ok(self) -> bool:
        return self in self.successes()

    def __str__(self) -> str:
        return str(self.value)
