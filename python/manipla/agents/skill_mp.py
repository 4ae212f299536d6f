"""The stock MP: sequences any skill plan through the arms' ECPs, respecting its parallel branches.

The plan's steps are taken in order, in groups: a step joins the group
before it when it starts before that group's first step ends and its arm
is not already in the group (Turn ∥ Hold; Transfer ∥ Reach). The MP sends
every step of a group to its arm's ECP at once (a SkillOrder, repeated
until the ECP reports, since over Zenoh an order can reach an ECP that is
not yet listening), waits until each has reported, and then goes on: a
step never starts before the steps before it have finished, whatever the
plan's clock says. A step with no arm (Localize) is the MP's own: with a
cube camera VSP in the system it asks the VSP to look and compares what it
reads with what the step expects (the state and the place the plan was made
for), so a cube that is not as planned stops the task before an arm moves;
without one it is done at once.

A Hold runs beside the steps of its group (the partner's Turn): when they
have all reported done, the MP tells the holding arm's ECP the hold is
over ("end_hold"), and the Hold reports in its turn.

A report other than done ends the task (so does an ECP's "monitor" report:
a grasp that slips or loses the cube between steps): the MP tells every ECP to hold
(the safe state), reports the task failed with the step and the reason,
and keeps the record of every step. A lost peer does the same.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .agent import Kernel
from .behaviour import Behaviour, Context, Quiet
from .kernels import HoldStill
from .messages import Command, CubeSeen, Report, SkillOrder


@dataclass
class AwaitPeers(Quiet):
    """Start only once every watched peer has sent a heartbeat (over Zenoh they start one by one)."""

    peers: tuple[str, ...]
    following: str
    name: str = "wait_ready"

    def terminal(self, ctx: Context):
        return self.following if all(ctx.age(f"heartbeat/{p}") < float("inf") for p in self.peers) else None


# s two steps may seem to overlap and still be in sequence: plan files keep times to the microsecond,
# so a step that starts as the one before ends can read as starting 1 µs before it
OVERLAP_TOLERANCE = 1e-4


@dataclass(frozen=True)
class CubeExpectation:
    """What a Localize step expects the cameras to see: the state and the cube's centre (m, world)
    the plan was made for, the centre within `tolerance` (m)."""

    facelets: str
    position: tuple[float, float, float]
    tolerance: float


@dataclass(frozen=True)
class PlanStep:
    """What the MP needs of a plan step: the order to send, its arm and its planned times; for
    the MP's own Localize, what the cameras must see."""

    order: SkillOrder
    arm: int | None
    start: float
    duration: float
    expect: CubeExpectation | None = None


def judge_seen(seen: CubeSeen, expect: CubeExpectation) -> tuple[str, str, dict]:
    """(status, detail, values) of a Localize step from what the cameras read."""
    if seen.status != "ok":
        return "failed", f"the cameras cannot read the cube ({seen.status}: {seen.reason})", {"looks": seen.looks}
    off = math.dist(seen.position, expect.position)
    values = {"position_error_mm": round(off * 1000, 3), "looks": seen.looks, "min_margin": seen.min_margin}
    if seen.facelets != expect.facelets:
        return "failed", f"the cameras read {seen.facelets}, the plan is for {expect.facelets}", values
    if off > expect.tolerance:
        return (
            "failed",
            (
                f"the cube is {off * 1000:.1f} mm from where the plan expects it "
                f"(more than {expect.tolerance * 1000:.1f} mm): it has moved"
            ),
            values,
        )
    return (
        "done",
        (f"the cube is where the plan expects it ({off * 1000:.2f} mm off) and in its state ({seen.looks} look(s))"),
        values,
    )


def groups(steps: list[PlanStep]) -> list[list[int]]:
    """Step indices in groups that run at once."""
    out: list[list[int]] = []
    for i, step in enumerate(steps):
        if out:
            group = out[-1]
            first = steps[group[0]]
            arms = {steps[j].arm for j in group}
            overlaps = step.start < first.start + first.duration - OVERLAP_TOLERANCE
            if overlaps and step.arm not in arms and step.arm is not None:
                group.append(i)
                continue
        out.append([i])
    return out


@dataclass
class Sequence:
    steps: list[PlanStep]
    ecps: dict[int, str]
    me: str = "mp"
    repeat: float = 0.1
    vision: str | None = None  # the cube camera VSP, if the system has one
    name: str = "sequence"

    def initialise(self, ctx: Context) -> None:
        ctx.memory.update(task="plan", groups=groups(self.steps), group=0, sent={}, results={}, group_started=ctx.now)

    def step(self, ctx: Context):
        memory = ctx.memory
        if memory["group"] >= len(memory["groups"]):
            return []
        out = []
        for i in memory["groups"][memory["group"]]:
            if i in memory["results"]:
                continue
            step = self.steps[i]
            if step.arm is None and (self.vision is None or step.expect is None):  # nothing to look with
                memory["results"][i] = (
                    ctx.now,
                    ctx.now,
                    "done",
                    "no camera in this system: the cube is taken to be as planned",
                )
                continue
            if ctx.now - memory["sent"].get(i, -float("inf")) >= self.repeat:
                memory["sent"].setdefault(("first", i), ctx.now)
                memory["sent"][i] = ctx.now
                out.append(
                    (f"{self.vision}/command", Command("look", {"request": float(i + 1)}))
                    if step.arm is None
                    else (f"{self.ecps[step.arm]}/skill", step.order)
                )
        return out + self._end_holds(ctx)

    def _looked(self, ctx: Context, i: int) -> None:
        """Record the MP's own Localize step once the camera has answered it (or has not, in time)."""
        memory, step = ctx.memory, self.steps[i]
        if step.expect is None:  # never asked: step() records a Localize without an expectation at once
            return
        seen, asked = ctx.latest(f"{self.vision}/seen"), memory["sent"][("first", i)]
        if isinstance(seen, CubeSeen) and seen.request == i + 1:
            status, detail, values = judge_seen(seen, step.expect)
            memory["results"][i] = (asked, ctx.now, status, detail)
            memory.setdefault("values", {})[i] = values
        elif ctx.now - asked > step.order.timeout:
            memory["results"][i] = (
                asked,
                ctx.now,
                "failed",
                f"the cameras did not answer in {step.order.timeout:.1f} s",
            )

    def _end_holds(self, ctx: Context) -> list:
        """A Hold lasts while the steps beside it run: once they are all done, tell its arm."""
        memory = ctx.memory
        group = memory["groups"][memory["group"]]
        holds = [i for i in group if self.steps[i].order.skill == "Hold" and i not in memory["results"]]
        if not holds or any(i not in memory["results"] for i in group if i not in holds):
            return []
        if ctx.now - memory["sent"].get(("end", group[0]), -float("inf")) < self.repeat:
            return []
        memory["sent"][("end", group[0])] = ctx.now
        return [(f"{self.ecps[self.steps[i].arm]}/command", Command("end_hold")) for i in holds]

    def terminal(self, ctx: Context):
        memory = ctx.memory
        if memory["group"] >= len(memory["groups"]):
            return "conclude"
        group = memory["groups"][memory["group"]]
        for i in group:
            step = self.steps[i]
            if i in memory["results"] or ("first", i) not in memory["sent"]:
                continue
            if step.arm is None:
                self._looked(ctx, i)
                continue
            report = ctx.latest(f"report/{self.ecps[step.arm]}")
            if isinstance(report, Report) and report.name == f"step {i}":
                memory["results"][i] = (memory["sent"][("first", i)], ctx.now, report.status, report.detail)
                memory.setdefault("values", {})[i] = dict(report.values)
        for arm, ecp in self.ecps.items():
            report = ctx.latest(f"report/{ecp}")
            if isinstance(report, Report) and report.name == "monitor" and report.status != "done":
                memory["why"] = f"{ecp}'s monitor, during step {group[0]}: {report.detail}"
                return "safe"
        failed = [
            (i, memory["results"][i]) for i in group if i in memory["results"] and memory["results"][i][2] != "done"
        ]
        if failed:
            i, (_, _, status, detail) = failed[0]
            memory["why"] = f"step {i} ({self.steps[i].order.skill}) {status}: {detail}"
            return "safe"
        if all(i in memory["results"] for i in group):
            memory["group"] += 1
        return None


@dataclass
class Conclude(Quiet):
    me: str
    name: str = "conclude"

    def step(self, ctx: Context):
        return [(f"report/{self.me}", Report("task", "done", f"{len(ctx.memory['results'])} steps"))]

    def terminal(self, ctx: Context):
        return "finished"


@dataclass
class Safe(Quiet):
    """Every ECP holds; the task is reported failed with why (once)."""

    me: str
    name: str = "safe"

    def initialise(self, ctx: Context) -> None:
        ctx.memory["told"] = False

    def step(self, ctx: Context):
        if ctx.memory["told"]:
            return []
        ctx.memory["told"] = True
        return [("ecp/command", Command("hold")), (f"report/{self.me}", Report("task", "failed", ctx.memory["why"]))]


def plan_sequencer(
    steps: list[PlanStep],
    ecps: dict[int, str],
    watch: list[str],
    deadline: float = 0.2,
    me: str = "mp",
    vision: str | None = None,
) -> Kernel:
    """The MP for a skill plan; `ecps` names the ECP of each arm index, `vision` the cube camera VSP
    (None: the system has none)."""

    def lost(ctx: Context, peer: str) -> str:
        ctx.memory["why"] = f"peer lost: {peer}"
        return "safe"

    behaviours: list[Behaviour] = [
        AwaitPeers(tuple(watch), "sequence"),
        Sequence(steps, ecps, me, vision=vision),
        Conclude(me),
        HoldStill("finished"),
        Safe(me),
    ]
    subscriptions: dict[str, type | tuple[type, ...]] = {"report/*": Report}
    if vision:
        subscriptions[f"{vision}/seen"] = CubeSeen
    return Kernel(behaviours, subscriptions=subscriptions, watch={p: deadline for p in watch}, on_peer_lost=lost)
