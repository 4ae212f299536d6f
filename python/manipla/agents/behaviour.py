"""Behaviours as transition functions.

A behaviour reads its inputs (the latest message on each subscribed topic,
in `ctx.inputs`), returns the messages to send this period, and says when
it is done by naming the behaviour that follows (the transition). The
framework owns the loop; a step never blocks.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol, TypeVar

from .messages import Envelope, Message

DONE = "done"  # the name a terminal condition returns to end the agent's work

M = TypeVar("M", bound=Message)


@dataclass
class Context:
    """What a behaviour sees: time, inputs, its agent's memory."""

    agent: str
    now: float = 0.0
    period: float = 0.001
    inputs: dict[str, tuple[Envelope, Message]] = field(default_factory=dict)
    memory: dict = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)

    def note(self, text: str) -> None:
        """Say something for the operator (the UI's lines): the shell logs it, and prints it
        where the agent runs in a terminal of its own; it is not a message to other agents."""
        self.notes.append(text)

    def latest(self, topic: str) -> Message | None:
        got = self.inputs.get(topic)
        return None if got is None else got[1]

    def latest_of(self, topic: str, kind: type[M]) -> M | None:
        """The latest message on topic (None if none yet) as the type the kernel's subscriptions
        accept there (see carried)."""
        got = self.latest(topic)
        return None if got is None else carried(got, kind)

    def age(self, topic: str) -> float:
        """Seconds since the latest message on topic was stamped (inf if none)."""
        got = self.inputs.get(topic)
        return float("inf") if got is None else self.now - got[0].stamp


def carried(message: Message, kind: type[M]) -> M:
    """`message` as the type its topic's subscription accepts: another type is a kernel bug
    (TypeError, the behaviour's fault)."""
    if not isinstance(message, kind):
        raise TypeError(f"expected a {kind.__name__}, got a {type(message).__name__}")
    return message


class Behaviour(Protocol):
    name: str

    def initialise(self, ctx: Context) -> None: ...

    def step(self, ctx: Context) -> list[tuple[str, Message]]:
        """(topic, message) pairs to publish this period."""

    def terminal(self, ctx: Context) -> str | None:
        """None to keep going, else the name of the next behaviour (or DONE)."""


class Quiet:
    """Defaults for behaviours that need them: nothing to set up, nothing to send, never done."""

    def initialise(self, ctx: Context) -> None:
        pass

    def step(self, ctx: Context) -> list[tuple[str, Message]]:
        return []

    def terminal(self, ctx: Context) -> str | None:
        return None
