"""The UI agent (role UI): starts the task, shows the agents' states and progress, stops it.

It starts the MP with a "start" command (repeated until the MP's heartbeat
shows it has moved on: publish/subscribe keeps no history for a late MP),
then writes one line per change — an agent's lifecycle state or behaviour,
from its heartbeats, or a report. The lines are notes: the run log keeps
them, and where the UI has a terminal of its own (its own process on Zenoh)
they are printed. A stop is asked for after `stop_after` seconds or on a
"stop" request (`<me>/request`, which `manipla agents stop` sends over
Zenoh); the UI then tells the MP to stop until the MP reports the task
interrupted. The UI's work ends with the task, and with it an in-process run;
watching the MP, it also ends when the MP is lost, saying so.
"""

from __future__ import annotations

from dataclasses import dataclass

from .agent import Kernel, Watching
from .behaviour import DONE, Context, Quiet
from .messages import Command, Heartbeat, Report
from .registry import kernel_factory


def _line(envelope, body) -> str | None:
    if isinstance(body, Heartbeat):
        return f"{envelope.sender}: {body.state}" + (f", {body.behaviour}" if body.behaviour else "")
    if isinstance(body, Report):
        return f"{envelope.sender} reports {body.name} {body.status}" + (f" ({body.detail})" if body.detail else "")
    return None


def _show(ctx: Context) -> None:
    """Note every agent whose (state, behaviour) changed and every new report."""
    seen = ctx.memory.setdefault("seen", {})  # topic ↦ what was last shown for it
    t0 = ctx.memory.setdefault("t0", ctx.now)
    for topic, (envelope, body) in sorted(ctx.inputs.items()):
        line = _line(envelope, body)
        mark = envelope.seq if isinstance(body, Report) else line  # a report is news even if repeated
        if line is not None and seen.get(topic) != mark:
            seen[topic] = mark
            ctx.note(f"{ctx.now - t0:8.3f} s  {line}")


def _outcome(ctx: Context, mp: str) -> Report | None:
    """The MP's final report (task done, or interrupted), if it has come."""
    report = ctx.latest(f"report/{mp}")
    if isinstance(report, Report) and (
        report.status == "interrupted" or (report.name == "task" and report.status == "done")
    ):
        return report
    return None


@dataclass
class Every:
    """Send `command` to the MP every `repeat` seconds while showing progress."""

    mp: str
    command: str
    repeat: float

    def initialise(self, ctx: Context) -> None:
        ctx.memory["last_sent"] = -float("inf")

    def step(self, ctx: Context):
        _show(ctx)
        if ctx.now - ctx.memory["last_sent"] < self.repeat:
            return []
        ctx.memory["last_sent"] = ctx.now
        return [(f"{self.mp}/command", Command(self.command))]


@dataclass
class StartTask(Every):
    name: str = "start"

    def terminal(self, ctx: Context):
        beat = ctx.latest(f"heartbeat/{self.mp}")
        started = isinstance(beat, Heartbeat) and beat.behaviour not in ("", "wait_start")
        return "monitor" if started or _outcome(ctx, self.mp) else None


@dataclass
class Monitor(Quiet):
    mp: str
    me: str
    stop_after: float | None
    name: str = "monitor"

    def step(self, ctx: Context):
        _show(ctx)
        return []

    def terminal(self, ctx: Context):
        if _outcome(ctx, self.mp):
            return DONE
        request = ctx.latest(f"{self.me}/request")
        asked = isinstance(request, Command) and request.name == "stop"
        late = self.stop_after is not None and ctx.now - ctx.memory["t0"] >= self.stop_after
        return "stopping" if asked or late else None


@dataclass
class Stopping(Every):
    name: str = "stopping"

    def terminal(self, ctx: Context):
        return DONE if _outcome(ctx, self.mp) else None


@dataclass
class LostMP(Quiet):
    """The MP is gone: say so and end the UI's work (the task's end is unknown, so the run fails)."""

    name: str = "mp_lost"

    def initialise(self, ctx: Context) -> None:
        ctx.note(f"{ctx.memory['why']}: the task's end is unknown")

    def terminal(self, ctx: Context):
        return DONE


@kernel_factory
def ui(
    me: str = "ui", mp: str = "mp", stop_after: float | None = None, repeat: float = 0.1, deadline: float | None = None
) -> Kernel:
    """Start the MP's task, show progress, stop it after stop_after s (if given) or on request;
    with `deadline` (s) it watches the MP's heartbeat and ends, saying so, when the MP is lost."""

    def lost(ctx: Context, peer: str) -> str:
        ctx.memory["why"] = f"{me}: lost the MP ({peer})"
        return "mp_lost"

    watching: Watching = {} if deadline is None else {"watch": {mp: deadline}, "on_peer_lost": lost}
    return Kernel(
        [StartTask(mp, "start", repeat), Monitor(mp, me, stop_after), Stopping(mp, "stop", repeat), LostMP()],
        subscriptions={"heartbeat/*": Heartbeat, "report/*": Report, f"{me}/request": Command},
        **watching,
    )
